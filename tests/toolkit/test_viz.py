"""The shared app components of :mod:`seqq.toolkit.viz`, on the foraging model (a toolkit model).

The charts are SVG text: the tests parse it (it must be well-formed XML) and compare what it
draws with the model. The world is the data its canvas is sent, decoded here. Components are
rendered with ``solara.render`` inside ``solara.AppLayout``, as Mesa's own
tests/test_solara_viz.py does.
"""

from __future__ import annotations

import base64
import io
import pickle
import re
import threading
import warnings
import xml.etree.ElementTree as ET
from types import SimpleNamespace

import numpy as np
import pandas as pd
import pytest

pytest.importorskip("solara", reason="the app needs solara, one of seqq's dependencies")

import ipyvue
import ipyvuetify as v
import matplotlib.image
import solara
from mesa.visualization.components import AgentPortrayalStyle

from models.foraging import ForagingModel
from seqq.knowledge import SharedKnowledge
from seqq.learning import mean_action_weights
from seqq.sharing import wss_weights
from seqq.toolkit import viz
from seqq.toolkit.viz import svg

pytestmark = pytest.mark.filterwarnings("ignore::UserWarning")

SVG = "{http://www.w3.org/2000/svg}"


class AppForaging(viz.AppModel, ForagingModel):
    """The foraging model as an app builds it."""


def _small(**kwargs) -> dict:
    return {"n_robots": 4, "width": 10, "height": 10, "n_patches": 2, "seed": 3, **kwargs}


def _marks(figure: ET.Element, name: str) -> list[ET.Element]:
    return [e for e in figure.iter() if e.get("class") == name]


def _at(mark: ET.Element) -> tuple[float, float]:
    x, y = re.fullmatch(r"translate\((\S+) (\S+)\)", mark.get("transform")).groups()
    return float(x), float(y)


def _style(agent, options) -> AgentPortrayalStyle:
    return AgentPortrayalStyle(color="red" if agent.carrying else "blue", marker="s", size=30)


PORTRAYAL = viz.Portrayal(
    _style,
    legend=lambda options: [("robot", viz.agent_mark(_style(SimpleNamespace(carrying=0), {})))],
    switches={"targets": ("targets of K", True)},
    integer_ticks=True,
)


# -- svg -------------------------------------------------------------------------------------
def test_thin_keeps_every_pixel_column_extremes():
    rng = np.random.default_rng(3)
    x = np.arange(10_000, dtype=float)
    y = rng.normal(size=x.size).cumsum()
    tx, ty = svg.thin(x, y, 100)
    assert len(tx) <= 400 and tx[0] == 0 and tx[-1] == x[-1]
    columns = np.minimum((x / x[-1] * 100).astype(int), 99)
    kept = np.minimum((tx / x[-1] * 100).astype(int), 99)
    for c in range(100):
        assert ty[kept == c].max() == y[columns == c].max()
        assert ty[kept == c].min() == y[columns == c].min()
    short = np.arange(50.0)
    assert svg.thin(short, short, 100)[0] is short


def test_a_marker_is_as_wide_as_matplotlib_draws_its_size():
    d, filled = svg.marker_path("s", 100.0)  # a square of 10 points
    xs = [float(v) for v in re.findall(r"-?\d+\.\d+", d)[::2]]
    assert filled and max(xs) - min(xs) == pytest.approx(10 * svg.PX_PER_POINT, abs=0.02)
    assert svg.marker_path((6, 2, 0), 110.0)[1] is False  # an asterisk is drawn, not filled


def test_a_chart_places_its_points_in_its_frame():
    s = svg.Series("a", [0, 10], [0, 5], "red")
    figure = ET.fromstring(svg.chart_svg([s], title="t", xlim=(0, 10), ylim=(0, 5)))
    frame = next(figure.iter(f"{SVG}rect"))
    left, top = float(frame.get("x")), float(frame.get("y"))
    width, height = float(frame.get("width")), float(frame.get("height"))
    (line,) = _marks(figure, "series")
    assert line.get("stroke") == "#ff0000" and line.get("data-series") == "a"
    points = [tuple(map(float, p.split(","))) for p in line.get("points").split()]
    expected = [left, top + height, left + width, top]
    assert [c for p in points for c in p] == pytest.approx(expected, abs=0.06)


# -- the world -------------------------------------------------------------------------------
def _world(model, portrayal=PORTRAYAL, options=None, **kwargs) -> dict:
    return viz.world.world_frame(model, portrayal, options, **kwargs)


def _points(frame: dict, name: str) -> np.ndarray:
    marks = [m for m in frame["agents"] + frame["layers"] if m["name"] == name]
    return np.concatenate([viz.world.decode(frame, m["xy"]) for m in marks]) if marks else None


def test_every_agent_is_drawn_at_its_cell_as_the_portrayal_says():
    model = ForagingModel(**_small())
    model.robots[1].carrying = True
    frame = _world(model)
    assert frame["label"] == "world at step 0"
    assert viz.world.world_limits(model) == ((-0.5, 9.5), (-0.5, 9.5))
    assert (frame["xlim"], frame["ylim"]) == ([-0.5, 9.5], [-0.5, 9.5])
    looks = {
        fill: np.concatenate(
            [viz.world.decode(frame, k["xy"]) for k in frame["agents"] if k["fill"] == fill]
        )
        for fill in ("#ff0000", "#0000ff")
    }
    for robot in model.robots:
        points = looks["#ff0000" if robot.carrying else "#0000ff"]
        assert np.abs(points - robot.cell.coordinate).max(axis=1).min() < 1e-3
    assert sum(len(p) for p in looks.values()) == model.n_robots
    assert {look["name"] for look in frame["agents"]} == {"forager"}
    d, filled = viz.svg.marker_path("s", 30)
    assert {(look["path"], look["filled"]) for look in frame["agents"]} == {(d, filled)}
    assert frame["xticks"] == [0, 2, 4, 6, 8]  # whole numbers on a grid
    texts = {t.text for t in ET.fromstring(viz.world.legend_svg(PORTRAYAL, ())).iter(f"{SVG}text")}
    assert {"robot", "target in K"} <= texts


def test_targets_of_k_follow_their_switch_and_a_style_may_place_an_agent():
    model = ForagingModel(**_small())
    model.knowledge.targets.observe(0, 2.0, 3.0, 0)
    np.testing.assert_allclose(_points(_world(model, options={"targets": True}), "target"),
                               [(2.0, 3.0)], atol=1e-3)  # fmt: skip
    assert _points(_world(model, options={"targets": False}), "target") is None
    hidden = viz.world.legend_svg(PORTRAYAL, (("targets", False),))
    assert "target in K" not in {t.text for t in ET.fromstring(hidden).iter(f"{SVG}text")}
    placed = viz.Portrayal(
        lambda a, o: AgentPortrayalStyle(x=1.0, y=1.0, zorder=-a.unique_id), legend=lambda o: []
    )
    np.testing.assert_allclose(_points(_world(model, placed, {}), "forager"),
                               [(1.0, 1.0)] * model.n_robots, atol=1e-3)  # fmt: skip


def test_layers_cells_and_a_box_are_drawn_where_the_model_says():
    food = np.zeros((10, 10))
    food[2, 3], food[4, 5] = 1, 4
    cells, nest = viz.cells(food, "green", 4, "food"), viz.box((4, 4), (6, 6), "brown", 2)
    assert cells.points.tolist() == [[2, 3], [4, 5]] and cells.alpha.tolist() == [0.25, 1.0]
    assert nest.points.tolist() == [[5, 5]] and nest.size == 2 and nest.fill is None


def test_the_world_limits_of_a_continuous_space_are_its_walls():
    from models.pursuit import PursuitModel

    model = PursuitModel(seed=1, width=8.0, height=5.0)
    assert viz.world.world_limits(model) == ((0.0, 8.0), (0.0, 5.0))
    assert viz.position(model.preys[0]) == tuple(map(float, model.preys[0].position))
    agents, points, names = viz.located(model)
    assert [a.unique_id for a in agents] == [a.unique_id for a in model.agents]
    np.testing.assert_array_equal(points, [a.position for a in agents])
    assert names == ["predator"] * model.n_predators + ["prey"] * model.n_preys


def _canvas(rc) -> dict:
    (widget,) = [w for w in rc.find(ipyvue.VueTemplate).widgets if hasattr(w, "frame")]
    return widget.frame


def test_the_world_component_has_the_portrayals_switches():
    model = ForagingModel(**_small())
    model.knowledge.targets.observe(0, 2.0, 3.0, 0)
    PORTRAYAL.switches["targets"][1].value = True
    world = viz.world.make_world_component(PORTRAYAL)
    _, rc = solara.render(world(model), handle_error=False)
    try:
        assert len(_points(_canvas(rc), "target")) == 1
        rc.find(v.Checkbox, label="targets of K").widget.v_model = False
        assert _points(_canvas(rc), "target") is None
        assert rc.find(v.Checkbox, label="trails").widgets == []  # a plain model records none
    finally:
        PORTRAYAL.switches["targets"][1].value = True
        rc.close()


def _figures(rc) -> dict[str, ET.Element]:
    found = {}
    for widget in rc.find(solara.widgets.HTML).widgets:
        text = widget.unsafe_innerHTML or ""
        for figure in ET.fromstring(f"<div>{text}</div>").iter(f"{SVG}svg"):
            found.setdefault(figure.get("aria-label"), figure)
    return found


def _figure(rc, label: str) -> ET.Element:
    return _figures(rc)[label]


# -- live charts -----------------------------------------------------------------------------
def test_a_chart_has_a_point_per_collected_row_of_each_reporter():
    model = ForagingModel(**_small())
    for _ in range(4):
        model.step()
    chart = viz.Chart("robots", {"Carrying": "orange", "Searching": "blue"}, ylim=lambda m: (0, 8))
    figure = ET.fromstring(chart.svg(model))
    assert figure.get("aria-label") == "robots"
    for name in chart.reporters:
        (line,) = [e for e in _marks(figure, "series") if e.get("data-series") == name]
        assert len(line.get("points").split()) == 5
    assert {t.text for t in figure.iter(f"{SVG}text")} >= {"Carrying", "Searching", "8"}


def test_collected_places_a_kept_last_row_at_its_step():
    model = SimpleNamespace(steps=7, datacollector=SimpleNamespace(model_vars={"A": [3]}))
    steps, columns = viz.charts.collected(model, ["A"])
    assert steps.tolist() == [7] and columns == {"A": [3]}


def test_the_trials_chart_fills_a_completed_trial_and_rings_one_that_hit_the_limit():
    frame = pd.DataFrame({"trial": [1, 2], "steps": [30, 50], "completed": [True, False]})
    figure = ET.fromstring(viz.charts.trials_svg({"improved": frame}, 50))
    fills = [p.get("fill") for p in _marks(figure, "point")]
    assert fills[0] != "white" and fills[1] == "white"


# -- the knowledge inspector -----------------------------------------------------------------
def test_rule_weights_average_private_tables_and_are_uniform_for_a_state_not_met():
    model = ForagingModel(**_small(algorithm="conventional"))
    for _ in range(30):
        model.step()
    rules, learner = model.knowledge.rules, model.learner
    rule = next(r for r in range(1, len(rules)) if any(r in t for t in learner.tables))
    rows = [t[rule] for t in learner.tables if rule in t]
    weights = viz.inspector.rule_weights(model, rules.keys[rule])
    assert weights == mean_action_weights(rows, learner.epsilon)
    assert viz.inspector.rule_weights(model, 2**9 - 1) == [1 / 8] * 8


def test_rules_frame_names_the_most_likely_action_from_one():
    model = ForagingModel(**_small())
    rule = model.knowledge.rules.lookup(0b10)
    model.knowledge.rules.q[rule][2] = 5.0  # action 3 is best
    frame = viz.inspector.rules_frame(model)
    row = frame[frame["rule"] == f"R{rule}"].iloc[0]
    assert row["state S"] == "010000000" and row["best action"] == "3"
    assert frame.loc[0, "best action"] == "any"
    tie = model.knowledge.rules.lookup(0b11)
    model.knowledge.rules.q[tie][1] = model.knowledge.rules.q[tie][4] = 2e-5  # a small tie
    row = viz.inspector.rules_frame(model).set_index("rule").loc[f"R{tie}"]
    assert row["best action"] == "2 5" and row["max Q"] == 2e-5


def test_targets_frame_numbers_the_targets_from_one():
    model = ForagingModel(**_small())
    model.knowledge.targets.observe(1, 2.0, 3.0, 4)
    expected = [{"target": 2, "x": 2.0, "y": 3.0, "moving m": 0, "seen at step": 4}]
    assert viz.inspector.targets_frame(model).to_dict("records") == expected
    assert (
        viz.inspector.targets_frame(model, lambda m, key: f"patch {key}")["target"][0] == "patch 1"
    )


def test_expertise_and_sharing_are_drawn_only_for_the_algorithms_that_have_them():
    model = ForagingModel(**_small(max_trial_steps=20))
    while model.trial < 3:
        model.step()
    figure = ET.fromstring(viz.inspector.sharing_svg(model))
    n = model.n_robots
    w = np.full((n, n), np.nan)
    for c in _marks(figure, "share"):
        w[int(c.get("data-i")) - 1, int(c.get("data-j")) - 1] = float(c.get("data-w"))
    expected = wss_weights(model.learner.expertise(model.trial), 0.5)
    np.testing.assert_array_equal(w, expected)
    bars = ET.fromstring(f"<div>{viz.inspector.expertise_svg(model)}</div>")
    assert len(_marks(bars, "bar")) == 2 * n  # expertise, then the team weights
    assert viz.inspector.sharing_svg(ForagingModel(**_small(algorithm="conventional"))) is None
    assert viz.inspector.expertise_svg(ForagingModel(**_small(algorithm="shared_table"))) is None


def test_a_large_teams_sharing_weights_are_one_picture_of_the_block_means():
    model = ForagingModel(**_small(n_robots=300, width=40, height=40, max_trial_steps=5))
    while model.trial < 2:
        model.step()
    text = viz.inspector.sharing_svg(model)
    assert len(text) < 200_000  # a rectangle per cell was 90,000 of them, about 19 MB
    figure = ET.fromstring(text)
    assert not _marks(figure, "share")
    (image,) = _marks(figure, "shares")
    assert image.get("data-n") == "300"
    png = base64.b64decode(image.get("href").split(",", 1)[1])
    picture = matplotlib.image.imread(io.BytesIO(png))[..., :3]
    w = wss_weights(model.learner.expertise(model.trial), 0.5)
    expected = viz.inspector.shares_picture(w, 234)
    assert picture.shape == (234, 234, 3) == expected.shape
    np.testing.assert_array_equal(np.round(picture * 255).astype(np.uint8), expected)


def test_a_y_axis_label_stays_clear_of_long_tick_labels():
    def leftmost(text: str) -> tuple[float, float]:
        figure = ET.fromstring(text)
        label = next(e for e in figure.iter(f"{SVG}text") if e.text == "w")
        ticks = [e for e in figure.iter(f"{SVG}text") if e.get("text-anchor") == "end"]
        widest = max(len(t.text) for t in ticks)
        return float(label.get("x")), min(float(t.get("x")) for t in ticks) - 6 * widest

    short = svg.chart_svg(
        [svg.Series("s", [0, 1], [0, 20], "red")], ylabel="w", xlim=(0, 1), title="t"
    )
    long = svg.chart_svg(
        [svg.Series("s", [0, 1], [0, 0.0005], "red")], ylabel="w", xlim=(0, 1), title="t"
    )
    for text in (short, long):
        label, ticks = leftmost(text)
        assert 0 < label < ticks  # left of the widest tick label, inside the figure
    assert leftmost(short)[0] == 18  # as before, for labels of up to four characters


def test_shares_picture_shades_each_pixel_by_its_blocks_mean_weight():
    w = np.eye(4)
    # blocks of 2 x 2 cells: 0.5 on the diagonal, 0 off
    picture = viz.inspector.shares_picture(w, 2)
    blue, white = np.array([0x1F, 0x77, 0xB4]), np.array([255, 255, 255])
    shade = np.round(255 * (1 - np.sqrt(0.5)) + blue * np.sqrt(0.5)).astype(np.uint8)
    np.testing.assert_array_equal(picture[0, 0], shade)
    np.testing.assert_array_equal(picture[0, 1], white)
    np.testing.assert_array_equal(viz.inspector.shares_picture(w, 4)[2, 2], blue)  # a cell a pixel


def test_the_knowledge_download_loads_and_warm_starts_a_model(tmp_path):
    model = ForagingModel(**_small(n_trials=2, max_trial_steps=20))
    for _ in range(25):
        model.step()
    path = tmp_path / "k.json"
    path.write_bytes(viz.inspector.knowledge_bytes(model))
    assert SharedKnowledge.load(path).rules.q == model.knowledge.rules.q
    warm = ForagingModel(**_small(seed=4, knowledge=str(path)))
    assert warm.knowledge.rules.keys == model.knowledge.rules.keys


def test_settings_frame_lists_every_parameter_of_the_table():
    model = ForagingModel(**_small())
    frame = viz.inspector.settings_frame(model)
    assert frame["parameter"].tolist() == list(ForagingModel.PARAMETERS)
    assert frame.set_index("parameter").loc["n_robots", "value"] == "4"


# -- a model per session ---------------------------------------------------------------------
def test_an_app_model_turns_text_into_numbers_and_pickles_as_its_own_class():
    model = AppForaging(**_small(seed="11"))
    assert model.params["seed"] == 11 and type(model.params["seed"]) is int
    for _ in range(3):
        model.step()
    copy = pickle.loads(pickle.dumps(model))
    assert type(copy.datacollector) is type(model.datacollector)
    for _ in range(3):
        model.step()
        copy.step()
    assert _world(copy, options={}) == _world(model, options={})
    frame = copy.datacollector.get_model_vars_dataframe()
    assert len(frame) == 7


def test_a_step_waits_for_a_reader():
    model = AppForaging(**_small())
    stepped = threading.Event()
    with viz.session.reading(model):
        worker = threading.Thread(target=lambda: (model.step(), stepped.set()))
        worker.start()
        assert not stepped.wait(0.3)
    assert stepped.wait(30)
    worker.join()
    # a plain model: no lock
    assert viz.session.reading(ForagingModel(**_small())).__enter__() is None


@pytest.fixture
def page():
    comparison = viz.Comparison(PORTRAYAL, viz.Chart("pair", {"Delivered": "", "Carrying": ""}))
    inputs = {"seed": {"type": "InputText", "value": "5", "label": "seed"}, "n_robots": 4}
    pages = {
        "World": [viz.world.make_world_component(PORTRAYAL), viz.charts.TrialsChart],
        "Knowledge": viz.inspector.inspector_components(),
        "Compare": comparison.components(),
    }
    shown = viz.session.make_page(AppForaging, pages=pages, model_params=inputs, name="t")
    model = solara.reactive(AppForaging(**_small()))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        _, rc = solara.render(solara.AppLayout(children=[shown(model=model)]), handle_error=False)
    yield model, rc, comparison
    rc.close()


def test_a_page_steps_resets_and_inspects_its_model(page):
    model, rc, _ = page
    assert rc.find(v.Checkbox, label="Use Threads").widget.v_model is True
    rc.find(v.Btn, children=["Step"]).widget.click()
    viz.live.settle()
    assert model.value.steps == 1
    assert _canvas(rc)["label"] == "world at step 1"
    assert [w.children for w in rc.find(v.Tab).widgets] == [["World"], ["Knowledge"], ["Compare"]]
    rc.find(v.Btn, children=["Reset"]).widget.click()
    assert model.value.steps == 0 and model.value.params["seed"] == 5
    assert model.value.n_robots == 4
    rc.find(v.Tabs).widget.v_model = 1
    for _ in range(20):
        model.value.step()
    viz.live.settle()  # the rules chart follows the steps by itself
    figures = _figures(rc)
    (line,) = _marks(figures["Rules in the shared repository R"], "series")
    assert len(line.get("points").split()) == 21


def test_the_comparison_steps_both_algorithms_on_one_seed(page):
    model, rc, comparison = page
    rc.find(v.Tabs).widget.v_model = 2
    pair = comparison.pair.value
    assert set(pair.models) == {"improved", "conventional"} and pair.seed == 3
    assert {m.params["seed"] for m in pair.models.values()} == {3}
    rc.find(v.Btn, children=["Step both"]).widget.click()
    assert [m.steps for m in pair.models.values()] == [1, 1] and model.value.steps == 0
    figures = _figures(rc)
    canvases = [w for w in rc.find(ipyvue.VueTemplate).widgets if hasattr(w, "frame")]
    assert [w.frame["label"] for w in canvases] == ["world at step 1"] * 2
    assert sorted(bool(w.legend) for w in canvases) == [False, True]  # one legend for the two
    labels = {e.get("data-series") for e in _marks(figures["pair"], "series")}
    assert labels == {f"{a} {r}" for a in pair.models for r in ("delivered", "carrying")}


def test_a_step_that_fails_stops_the_run_and_the_page_says_why(page, capsys):
    model, rc, _ = page
    broken = model.value

    def fail() -> None:
        raise ValueError("Forager.head_for must return an action in [0, 7], actual value: 9")

    broken.after_robots = fail  # the task's mistake, in the middle of a step
    rc.find(v.Btn, children=["Step"]).widget.click()  # no traceback page: the click returns
    viz.live.settle()
    assert broken.running is False
    (shown,) = rc.find(v.Alert, class_="seqq-step-error").widgets
    assert shown.children == [
        "error in step 1: Forager.head_for must return an action in [0, 7], actual value: 9"
    ]
    assert rc.find(v.Btn, children=["Step"]).widget.disabled
    assert "seqq app: error in step 1" in capsys.readouterr().err
    rc.find(v.Btn, children=["Reset"]).widget.click()
    assert model.value is not broken and not rc.find(v.Alert, class_="seqq-step-error").widgets


def test_the_end_of_a_run_is_said(page):
    model, rc, _ = page
    model.value = AppForaging(**{**_small(), "n_trials": 1, "max_trial_steps": 2})
    assert not rc.find(v.Alert, class_="seqq-run-over").widgets
    while model.value.running:
        rc.find(v.Btn, children=["Step"]).widget.click()
        viz.live.settle()
    (shown,) = rc.find(v.Alert, class_="seqq-run-over").widgets
    assert shown.children == ["The run is over: its last trial has ended. Reset starts a new one."]
