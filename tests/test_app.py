"""The Solara app, rendered without a browser (as Mesa's own tests/test_solara_viz.py does).

Each test renders the page inside ``solara.AppLayout`` (the sidebar needs it), drives Mesa's
controller and the inputs through their widgets, and checks the model the page holds. The
arena and the plots are SVG text: the tests parse it and compare it with the model.
"""

from __future__ import annotations

import pickle
import re
import threading
import warnings
import xml.etree.ElementTree as ET

import numpy as np
import pytest

pytest.importorskip("solara", reason="the app needs solara, one of seqq's dependencies")
try:
    import mesa.visualization  # noqa: F401  (needs altair and networkx too)
except ImportError as exc:  # pragma: no cover - depends on the environment
    pytest.skip(f"Mesa's visualisation cannot be imported: {exc}", allow_module_level=True)

import ipyvuetify as v
import solara
from matplotlib.colors import to_hex
from mesa.visualization.utils import update_counter
from solara.components.datatable import DataTableWidget

from models.pursuit import app
from models.pursuit.model import PARAMETERS, PursuitModel
from seqq.sharing import wss_weights
from seqq.toolkit import viz
from seqq.toolkit.app import from_text, initial_values

pytestmark = pytest.mark.filterwarnings("ignore::UserWarning")


@pytest.fixture
def page():
    """Render the app around a reactive model the test can read; return (model, rc)."""
    for _, switch in app.PORTRAYAL.switches.values():
        switch.value = True  # outside a server, Solara's reactives are global
    model = solara.reactive(app.PursuitAppModel(**_initial()))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        _, rc = solara.render(solara.AppLayout(children=[app.Page(model=model)]),
                              handle_error=False)  # fmt: skip
    yield model, rc
    rc.close()


def _initial() -> dict:
    return initial_values(app.MODEL_PARAMS)


def _click(rc, label: str) -> None:
    rc.find(v.Btn, children=[label]).widget.click()


SVG = "{http://www.w3.org/2000/svg}"


def _figures(rc) -> dict[str, ET.Element]:
    """Every SVG on the shown page, parsed (it must be well-formed XML), by its aria-label.

    The label of an arena names its step ("arena at step 2"); arenas are keyed "arena",
    then "arena 2" (the comparison page has two).
    """
    found = {}
    for widget in rc.find(solara.widgets.HTML).widgets:
        text = widget.unsafe_innerHTML or ""
        if "<svg" in text:
            for figure in ET.fromstring(f"<div>{text}</div>").iter(f"{SVG}svg"):
                label = figure.get("aria-label")
                if label.startswith("arena at step"):
                    label = "arena" if "arena" not in found else "arena 2"
                found[label] = figure
    return found


def _marks(figure: ET.Element, name: str) -> list[ET.Element]:
    return [e for e in figure.iter() if e.get("class") == name]


def _at(mark: ET.Element) -> tuple[float, float]:
    """The pixel position of a marker drawn with ``translate(x y)``."""
    x, y = re.fullmatch(r"translate\((\S+) (\S+)\)", mark.get("transform")).groups()
    return float(x), float(y)


def _points(figure: ET.Element, series: str) -> list[tuple[float, float]]:
    (line,) = [e for e in _marks(figure, "series") if e.get("data-series") == series]
    return [tuple(map(float, p.split(","))) for p in line.get("points").split()]


FIGURE4 = "Searching predators and surrounded preys (Figure 4)"
TRIALS = "Execution time per trial (Figure 6; hollow: not completed)"


def _table_lengths(rc) -> list[int]:
    """Rows of each solara.DataFrame on the page (rules first, then targets)."""
    return [w.total_length for w in rc.find(DataTableWidget).widgets]


def _label(name: str) -> str:
    return app.MODEL_PARAMS[name]["label"]


def test_step_advances_the_counter_and_the_plots(page):
    model, rc = page
    rc.find(children=["Step: 0"]).assert_single()
    before = _figures(rc)
    assert set(before) == {"arena", FIGURE4, TRIALS}
    assert before["arena"].get("aria-label") == "arena at step 0"
    assert len(_points(before[FIGURE4], "Searching")) == 1
    _click(rc, "Step")
    rc.find(children=["Step: 1"]).assert_single()
    _click(rc, "Step")
    rc.find(children=["Step: 2"]).assert_single()
    assert model.value.steps == 2
    after = _figures(rc)
    assert after["arena"].get("aria-label") == "arena at step 2"
    moved = [_at(m) for m in _marks(after["arena"], "predator")]
    assert moved != [_at(m) for m in _marks(before["arena"], "predator")]
    for name in ("Searching", "S0", "Surrounded"):  # one point per collected row
        points = _points(after[FIGURE4], name)
        assert len(points) == 3 == len(model.value.datacollector.model_vars[name])
    # no trial has ended: the execution-time plot is the same
    assert ET.tostring(after[TRIALS]) == ET.tostring(before[TRIALS])
    assert _marks(after[TRIALS], "point") == []


def test_the_arena_draws_every_agent_as_agent_portrayal_says(page):
    model, rc = page
    arena = _figures(rc)["arena"]
    m = model.value
    predators, preys = _marks(arena, "predator"), _marks(arena, "prey")
    assert len(predators) == m.n_predators == 20 and len(preys) == m.n_preys == 4
    scale = viz.WORLD_PX / max(m.arena.width, m.arena.height)
    for agent, mark in zip([*m.predators, *m.preys], predators + preys, strict=True):
        style = app.agent_portrayal(agent, {"modes": True})
        d, filled = viz.marker_path(style.marker, style.size)
        assert mark.get("d") == d
        assert mark.get("fill" if filled else "stroke") == to_hex(style.color)
        x, y = agent.position
        px, py = _at(mark)  # the walls are the frame: (0, 0) is at its lower left
        assert px == pytest.approx(36 + x * scale, abs=0.06)
        assert py == pytest.approx(10 + (m.arena.height - y) * scale, abs=0.06)
    assert {mark.get("stroke") for mark in predators} <= {
        to_hex(c) for c in app.MODE_COLOURS.values()
    }
    assert len(_marks(arena, "sensing")) == m.n_predators + m.n_preys
    texts = [t.text for t in arena.iter(f"{SVG}text")]
    assert {"0", "10", "tracking", "guided", "searching", "prey", "surrounded"} <= set(texts)


def test_the_display_switches_change_the_arena(page):
    _, rc = page
    for label in ("sensing circles", "colour by mode"):
        rc.find(v.Checkbox, label=label).widget.v_model = False
    arena = _figures(rc)["arena"]
    assert _marks(arena, "sensing") == []
    assert {m.get("stroke") for m in _marks(arena, "predator")} == {"#ff0000"}  # the paper's
    texts = [t.text for t in arena.iter(f"{SVG}text")]
    assert "predator" in texts and "tracking" not in texts


def test_a_surrounded_prey_gets_a_ring_and_a_target_of_k_a_square(page):
    model, rc = page
    m = model.value
    arena = _figures(rc)["arena"]
    assert _marks(arena, "surrounded") == [] and _marks(arena, "target") == []
    prey = m.preys[1]
    prey.surrounded = True
    m.knowledge.targets.observe(prey.index, 2.5, 7.5, m.steps)
    update_counter.value += 1
    arena = _figures(rc)["arena"]
    (ring,) = _marks(arena, "surrounded")
    assert (float(ring.get("cx")), float(ring.get("cy"))) == _at(_marks(arena, "prey")[1])
    (square,) = _marks(arena, "target")
    side = float(square.get("width"))
    centre = (float(square.get("x")) + side / 2, float(square.get("y")) + side / 2)
    scale = viz.WORLD_PX / m.arena.width
    assert centre == pytest.approx((36 + 2.5 * scale, 10 + 2.5 * scale), abs=0.1)
    rc.find(v.Checkbox, label="targets of K").widget.v_model = False
    assert _marks(_figures(rc)["arena"], "target") == []


def test_the_trials_plot_gains_a_point_when_a_trial_ends(page):
    model, rc = page
    model.value = app.PursuitAppModel(**{**_initial(), "max_trial_steps": 3})
    for _ in range(3):
        _click(rc, "Step")
    m = model.value
    assert m.trials_done == 1
    trials = _figures(rc)[TRIALS]
    (point,) = _marks(trials, "point")
    completed = bool(m.trials_frame()["completed"].iloc[0])
    assert (point.get("fill") == "white") is not completed  # hollow: hit the step limit


def test_play_draws_in_its_own_thread_and_a_step_waits_for_a_reader(page):
    model, rc = page
    assert rc.find(v.Checkbox, label="Use Threads").widget.v_model is True
    m = model.value
    stepped = threading.Event()
    with viz.reading(m):  # as a component drawing the page
        worker = threading.Thread(target=lambda: (m.step(), stepped.set()))
        worker.start()
        assert not stepped.wait(0.5)
    assert stepped.wait(30)
    worker.join()
    assert len(m.datacollector.model_vars["Searching"]) == 2


def test_the_app_model_pickles_and_steps_on_like_the_original():
    model = app.PursuitAppModel(**{**_initial(), "seed": "11"})
    for _ in range(3):
        model.step()
    copy = pickle.loads(pickle.dumps(model))
    for _ in range(3):
        model.step()
        copy.step()
    np.testing.assert_array_equal(copy.space.agent_positions, model.space.agent_positions)
    with viz.reading(copy):  # a lock of its own
        assert viz.world_svg(copy, app.PORTRAYAL) == viz.world_svg(model, app.PORTRAYAL)


def test_with_only_the_last_row_kept_figure_4_shows_it_at_its_step():
    model = app.PursuitAppModel(**{**_initial(), "step_data": "last"})
    for _ in range(3):
        model.step()
    figure = ET.fromstring(app.FIGURE4.svg(model))
    (point,) = _points(figure, "Searching")
    axes = next(figure.iter(f"{SVG}rect"))  # the frame: steps 0 to 10 across it
    left, width = float(axes.get("x")), float(axes.get("width"))
    assert point[0] == pytest.approx(left + 0.3 * width, abs=0.06)


def test_reset_rebuilds_the_model_with_a_changed_slider_and_algorithm(page):
    model, rc = page
    first = model.value
    rc.find(v.Slider, label=_label("n_predators")).widget.v_model = 7
    rc.find(v.Select, label=_label("algorithm")).widget.v_model = "conventional"
    rc.find(v.Slider, label=_label("sensing_radius")).widget.v_model = 1.5
    _click(rc, "Step")
    assert model.value is first  # inputs only take effect on Reset
    _click(rc, "Reset")
    rebuilt = model.value
    assert rebuilt is not first
    assert rebuilt.steps == 0
    assert rebuilt.n_predators == 7 and len(rebuilt.predators) == 7
    assert rebuilt.algorithm == "conventional"
    assert rebuilt.learner.settings.table == "private"
    assert rebuilt.sensing_radius == 1.5
    rc.find(children=["Step: 0"]).assert_single()


def test_seed_typed_as_text_becomes_an_int(page):
    model, rc = page
    field = rc.find(v.TextField, label=_label("seed")).widget
    field.v_model = "42"
    field.fire_event("focusout", None)
    _click(rc, "Reset")
    built = model.value
    assert built.params["seed"] == 42 and type(built.params["seed"]) is int
    reference = PursuitModel(seed=42)
    np.testing.assert_array_equal(built.space.agent_positions, reference.space.agent_positions)
    for _ in range(3):
        built.step()
        reference.step()
    np.testing.assert_array_equal(built.space.agent_positions, reference.space.agent_positions)


def test_knowledge_table_fills_as_rules_are_added(page):
    model, rc = page
    rc.find(v.Tabs).widget.v_model = 1
    assert _table_lengths(rc)[0] == 1  # R_0 only
    start = len(viz.rules_frame(model.value))
    assert start == 1  # R_0 only
    for _ in range(60):
        model.value.step()
    update_counter.value += 1
    frame = viz.rules_frame(model.value)
    assert len(frame) > start
    assert _table_lengths(rc)[0] == len(frame)
    figures = _figures(rc)
    rules = _points(figures["Rules in the shared repository R"], "Rules")
    assert len(rules) == 61  # one point per collected row
    assert rules[-1][1] < rules[0][1]  # more rules: higher up (SVG's y points down)
    n = model.value.n_predators  # improved: the robots' team tables, one bar each
    expertise = figures[f"Expertise (eq. 12, paper) in trial {model.value.trial}"]
    assert len(_marks(expertise, "bar")) == n
    assert len(_marks(figures["Weights of the robots' tables in R"], "bar")) == n
    assert frame.loc[0, "state S"] == "00000000" and frame.loc[0, "best action"] == "any"
    weights = [np.array(w.split(), dtype=float) for w in frame["weights W"]]
    assert all(abs(w.sum() - 1) < 0.05 for w in weights)  # rounded to 2 decimals
    assert int(frame["uses"].sum()) == sum(model.value.knowledge.rules.uses)


def test_sharing_weights_are_eq_13_for_the_algorithms_that_share(page):
    model, rc = page
    rc.find(v.Tabs).widget.v_model = 1
    m = model.value
    while m.trial < 3 and m.steps < 3000:  # two trials ended: the robots' expertise differs
        m.step()
    update_counter.value += 1
    figure = _figures(rc)["Sharing weights W (eq. 13)"]
    cells = _marks(figure, "share")
    n = m.n_predators
    assert len(cells) == n * n
    w = np.full((n, n), np.nan)
    for c in cells:
        w[int(c.get("data-i")) - 1, int(c.get("data-j")) - 1] = float(c.get("data-w"))
    expected = wss_weights(m.learner.expertise(m.trial), m.learner.settings.impressibility)
    np.testing.assert_array_equal(w, expected)
    np.testing.assert_allclose(w.sum(axis=1), 1.0)
    assert (w.diagonal() < 1.0).any()  # someone takes in a more expert robot's table
    opacity = {(c.get("data-i"), c.get("data-j")): float(c.get("fill-opacity")) for c in cells}
    assert opacity[("1", "1")] == pytest.approx(np.sqrt(w[0, 0]), abs=1e-3)
    assert viz.sharing_svg(PursuitModel(algorithm="conventional", seed=1)) is None


def test_rules_frame_names_the_most_likely_action_from_one():
    model = PursuitModel(seed=5)
    rules = model.knowledge.rules
    rule = rules.lookup(0b1)  # a prey in sector 1 only
    rules.q[rule][7] = 5.0  # action 8 is best
    frame = viz.rules_frame(model)
    row = frame[frame["rule"] == f"R{rule}"].iloc[0]
    assert row["state S"] == "10000000"
    assert row["best action"] == "8"


def test_targets_frame_lists_the_knowledge_base():
    model = PursuitModel(seed=5)
    model.knowledge.targets.observe(model.n_predators + 1, 2.5, 3.0, 4)
    frame = viz.targets_frame(model, app.prey_number)
    assert frame.to_dict("records") == [
        {"target": 2, "x": 2.5, "y": 3.0, "moving m": 0, "seen at step": 4}
    ]


def test_every_choice_parameter_is_a_select_of_its_choices(page):
    _, rc = page
    choices = {name: p for name, p in PARAMETERS.items() if p.choices is not None}
    assert "algorithm" in choices
    for name, param in choices.items():
        spec = app.MODEL_PARAMS[name]
        assert (spec["type"], spec["value"]) == ("Select", param.default), name
        select = rc.find(v.Select, label=_label(name)).widget
        assert (select.items, select.v_model) == (list(param.choices), param.default), name


def test_every_parameter_has_an_input_with_the_paper_default():
    assert set(app.MODEL_PARAMS) == set(PARAMETERS)
    model = app.PursuitAppModel(**_initial())
    defaults = PursuitModel().params
    assert {k: v for k, v in model.params.items() if k != "seed"} == {
        k: v for k, v in defaults.items() if k != "seed"
    }
    for name, spec in app.MODEL_PARAMS.items():
        if spec["type"].startswith("Slider"):
            assert spec["min"] <= PARAMETERS[name].default <= spec["max"], name


@pytest.mark.parametrize(
    ("values", "expected"),
    [
        ({"seed": "7"}, {"seed": 7}),
        ({"seed": " "}, {"seed": None}),
        ({"target_ttl": "None"}, {"target_ttl": None}),
        ({"knowledge": " "}, {"knowledge": None}),
        ({"body_radius": "0.25"}, {"body_radius": 0.25}),
        ({"algorithm": "improved", "n_preys": 3}, {"algorithm": "improved", "n_preys": 3}),
    ],
)
def test_from_text_converts_typed_numbers(values, expected):
    assert from_text(PARAMETERS, values) == expected


def test_from_text_names_the_parameter_on_bad_text():
    with pytest.raises(ValueError, match=r"seed must be .* or empty, actual value: 'abc'"):
        from_text(PARAMETERS, {"seed": "abc"})


def test_comparison_steps_both_models_on_the_same_seed(page):
    model, rc = page
    app.COMPARISON.pair.value = None
    rc.find(v.Tabs).widget.v_model = 2
    current = app.COMPARISON.pair.value
    assert current is not None
    assert set(current.models) == {"improved", "conventional"}
    np.testing.assert_array_equal(
        current.models["improved"].space.agent_positions,
        current.models["conventional"].space.agent_positions,
    )
    seeds = {m.params["seed"] for m in current.models.values()}
    assert seeds == {current.seed}
    _click(rc, "Step both")
    assert [m.steps for m in current.models.values()] == [1, 1]
    assert model.value.steps == 0  # the page-0 model is not stepped
    figures = _figures(rc)
    assert figures["arena"].get("aria-label") == figures["arena 2"].get("aria-label")
    assert figures["arena"].get("aria-label") == "arena at step 1"
    both = figures["Searching predators and surrounded preys (Figure 4a vs 4b)"]
    for name in COMPARED_SERIES:
        assert len(_points(both, name)) == 2
    assert "Execution time per trial (Figure 6; hollow: not completed)" in figures


COMPARED_SERIES = [
    f"{a} {c}" for a in app.COMPARISON.algorithms for c in ("searching", "surrounded")
]


def test_knowledge_download_is_a_loadable_knowledge_file(tmp_path) -> None:
    from seqq.knowledge import SharedKnowledge
    from seqq.toolkit.viz import knowledge_bytes

    model = PursuitModel(seed=3, n_trials=2, max_trial_steps=30)
    for _ in range(40):
        model.step()
    path = tmp_path / "k.json"
    path.write_bytes(knowledge_bytes(model))
    loaded = SharedKnowledge.load(path)
    assert loaded.rules.keys == model.knowledge.rules.keys
    assert loaded.rules.q == model.knowledge.rules.q
    warm = PursuitModel(seed=4, knowledge=str(path))
    assert warm.knowledge.rules.q == model.knowledge.rules.q
