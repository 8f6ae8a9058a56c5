"""The Solara app, rendered without a browser (as Mesa's own tests/test_solara_viz.py does).

Each test renders the page inside ``solara.AppLayout`` (the sidebar needs it), drives Mesa's
controller and the inputs through their widgets, and checks the model the page holds. The
arena is the data sent to its canvas (decoded here and compared with the model); the plots
are SVG text, parsed and compared with the model.
"""

from __future__ import annotations

import json
import pickle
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

import ipyvue
import ipyvuetify as v
import solara
from matplotlib.colors import to_hex
from mesa.visualization.utils import update_counter
from solara.components.datatable import DataTableWidget

from models.pursuit import app
from models.pursuit.model import PARAMETERS, PursuitModel
from seqq.knowledge_file import KnowledgeFileError
from seqq.sharing import wss_weights
from seqq.toolkit import viz
from seqq.toolkit.app import from_text, initial_values

pytestmark = pytest.mark.filterwarnings("ignore::UserWarning")


@pytest.fixture
def page():
    """Render the app around a reactive model the test can read; return (model, rc)."""
    for _, switch in app.PORTRAYAL.switches.values():
        switch.value = True  # outside a server, Solara's reactives are global
    app.PORTRAYAL.trails.value = False
    app.PORTRAYAL.trail_steps.value = 20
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
    """Click a button, then wait for the live world and charts to draw what it did."""
    rc.find(v.Btn, children=[label]).widget.click()
    viz.live.settle()


SVG = "{http://www.w3.org/2000/svg}"


def _figures(rc) -> dict[str, ET.Element]:
    """Every SVG on the shown page, parsed (it must be well-formed XML), by its aria-label."""
    found = {}
    for widget in rc.find(solara.widgets.HTML).widgets:
        text = widget.unsafe_innerHTML or ""
        if "<svg" in text:
            for figure in ET.fromstring(f"<div>{text}</div>").iter(f"{SVG}svg"):
                found[figure.get("aria-label")] = figure
    return found


def _worlds(rc) -> list[dict]:
    """The frames the page's world canvases were last sent (the arena first)."""
    return [w.frame for w in rc.find(ipyvue.VueTemplate).widgets if hasattr(w, "frame")]


def _legends(rc) -> list[str]:
    return [w.legend for w in rc.find(ipyvue.VueTemplate).widgets if hasattr(w, "legend")]


def _arena(rc) -> dict:
    (world,) = _worlds(rc)
    return world


def _xy(frame: dict, encoded: str) -> np.ndarray:
    return viz.world.decode(frame, encoded)


def _looks(frame: dict, name: str) -> list[dict]:
    return [look for look in frame["agents"] if look["name"] == name]


def _layer(frame: dict, name: str) -> dict | None:
    return next((layer for layer in frame["layers"] if layer["name"] == name), None)


#: The most a position moves in the 16-bit encoding of a 10 x 10 arena.
EXACT = 10 / 65535


def _marks(figure: ET.Element, name: str) -> list[ET.Element]:
    return [e for e in figure.iter() if e.get("class") == name]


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


def test_the_page_says_when_the_next_step_compiles_the_engine(monkeypatch, page):
    model, rc = page
    # the fast engine, under pytest --engine mesa too
    model.value = app.PursuitAppModel(**{**_initial(), "engine": "fast"})
    compiling = [False]
    monkeypatch.setattr(app, "will_compile", lambda function=None: compiling[0])
    started: list[bool] = []
    monkeypatch.setattr(app, "warm_up_in_background", lambda: started.append(True))
    _click(rc, "Step")
    assert not rc.find(v.Alert, class_="seqq-notice").widgets
    compiling[0] = True  # as on a machine whose cache does not hold the kernel
    _click(rc, "Step")  # every redraw asks again
    (alert,) = rc.find(v.Alert, class_="seqq-notice").widgets
    assert alert.children == [app.COMPILE_NOTICE] and "1 to 4 minutes" in app.COMPILE_NOTICE
    assert started  # the compile started in the background as the notice showed
    compiling[0] = False  # that step compiled it
    _click(rc, "Step")
    assert not rc.find(v.Alert, class_="seqq-notice").widgets
    assert app.compile_notice(model.value) is None
    compiling[0] = True
    assert app.compile_notice(model.value) == app.COMPILE_NOTICE
    _click(rc, "Step")
    assert rc.find(v.Alert, class_="seqq-notice").widgets
    compiling[0] = False  # the background compile ends between steps: the notice goes
    notices = rc.find(v.Alert, class_="seqq-notice")
    notices.wait_for("detached", timeout=5 * viz.session.NOTICE_POLL)
    mesa_engine = app.PursuitAppModel(**{**_initial(), "engine": "mesa"})
    started.clear()
    assert app.compile_notice(mesa_engine) is None  # the Python step compiles nothing
    assert not started


def test_the_background_warm_up_is_one_process_that_a_step_waits_for(monkeypatch) -> None:
    from models.pursuit import warmup

    monkeypatch.setattr(warmup, "_BACKGROUND", [])
    process = warmup.warm_up_in_background()  # the cache holds the kernel: a few seconds
    assert warmup.warm_up_in_background() is process  # not a second compile
    model = app.PursuitAppModel(**_initial())
    model.step()  # waits for the process first
    assert process.returncode == 0 and model.steps == 1


def test_step_advances_the_counter_and_the_plots(page):
    model, rc = page
    rc.find(children=["Step: 0"]).assert_single()
    before = _figures(rc)
    assert {FIGURE4, TRIALS} <= set(before)
    start = _arena(rc)
    assert start["label"] == "arena at step 0"
    assert len(_points(before[FIGURE4], "Searching")) == 1
    _click(rc, "Step")
    rc.find(children=["Step: 1"]).assert_single()
    _click(rc, "Step")
    rc.find(children=["Step: 2"]).assert_single()
    assert model.value.steps == 2
    after = _figures(rc)
    assert _arena(rc)["label"] == "arena at step 2"
    moved = [_xy(_arena(rc), look["xy"]) for look in _looks(_arena(rc), "predator")]
    assert (
        np.concatenate(moved).tolist()
        != np.concatenate([_xy(start, look["xy"]) for look in _looks(start, "predator")]).tolist()
    )
    for name in ("Searching", "S0", "Surrounded"):  # one point per collected row
        points = _points(after[FIGURE4], name)
        assert len(points) == 3 == len(model.value.datacollector.model_vars[name])
    # no trial has ended: the execution-time plot is the same
    assert ET.tostring(after[TRIALS]) == ET.tostring(before[TRIALS])
    assert _marks(after[TRIALS], "point") == []


def test_the_arena_draws_every_agent_as_agent_portrayal_says(page):
    model, rc = page
    arena, m = _arena(rc), model.value
    seen = {}
    for look in arena["agents"]:
        points = _xy(arena, look["xy"])
        for x, y in points:
            (agent,) = [a for a in m.agents if np.hypot(*(a.position - (x, y))) < 2 * EXACT]
            style = app.agent_portrayal(agent, {"modes": True})
            d, filled = viz.svg.marker_path(style.marker, style.size)
            assert (look["path"], look["filled"]) == (d, filled)
            assert look["fill"] == to_hex(style.color)
            assert look["zorder"] == style.zorder
            seen[agent.unique_id] = look["name"]
    assert len(seen) == m.n_predators + m.n_preys == 24  # every agent, once
    assert sorted(seen.values()) == ["predator"] * 20 + ["prey"] * 4
    assert {look["fill"] for look in _looks(arena, "predator")} <= {
        to_hex(c) for c in app.MODE_COLOURS.values()
    }
    sensing = _layer(arena, "sensing")
    assert sensing["size"] == m.sensing_radius and sensing["unit"] == "data"
    np.testing.assert_allclose(_xy(arena, sensing["xy"]), m.space.agent_positions, atol=EXACT)
    assert (arena["xlim"], arena["ylim"]) == ([0.0, 10.0], [0.0, 10.0])
    assert arena["xticks"] == [0, 2, 4, 6, 8, 10]
    (legend,) = _legends(rc)
    texts = [t.text for t in ET.fromstring(legend).iter(f"{SVG}text")]
    assert {"tracking", "guided", "searching", "prey", "surrounded"} <= set(texts)


@pytest.mark.parametrize("engine", ["fast", "mesa"])
@pytest.mark.parametrize("modes", [True, False])
def test_the_looks_at_once_are_agent_portrayal_for_each(engine, modes):
    m = app.PursuitAppModel(seed=4, engine=engine)
    each = viz.Portrayal(app.agent_portrayal, legend=app.legend, name="arena")
    options = {"circles": False, "modes": modes, "targets": False}
    for _ in range(6):
        m.step()
        at_once = viz.world.world_frame(m, app.PORTRAYAL, options)["agents"]
        one_by_one = viz.world.world_frame(m, each, options)["agents"]
        assert sorted(at_once, key=str) == sorted(one_by_one, key=str)  # the same looks


def test_a_frame_of_2400_robots_is_compact():
    m = app.PursuitAppModel(n_predators=2000, n_preys=400, width=100, height=100, seed=1)
    m.step()
    frame = viz.world.world_frame(
        m, app.PORTRAYAL, {"circles": False, "modes": True, "targets": True}
    )
    assert sum(len(_xy(frame, look["xy"])) for look in frame["agents"]) == 2400
    assert len(json.dumps(frame)) < 40_000  # the SVG it replaces was 837 kB


def test_the_display_switches_change_the_arena(page):
    _, rc = page
    for label in ("sensing circles", "colour by mode"):
        rc.find(v.Checkbox, label=label).widget.v_model = False
    arena = _arena(rc)
    assert _layer(arena, "sensing") is None
    assert {look["fill"] for look in _looks(arena, "predator")} == {"#ff0000"}  # the paper's
    texts = [t.text for t in ET.fromstring(_legends(rc)[0]).iter(f"{SVG}text")]
    assert "predator" in texts and "tracking" not in texts


def test_a_surrounded_prey_gets_a_ring_and_a_target_of_k_a_square(page):
    model, rc = page
    m = model.value
    assert len(_xy(_arena(rc), _layer(_arena(rc), "surrounded")["xy"])) == 0
    assert len(_xy(_arena(rc), _layer(_arena(rc), "target")["xy"])) == 0
    prey = m.preys[1]
    prey.surrounded = True
    m.knowledge.targets.observe(prey.index, 2.5, 7.5, m.steps)
    m.changed()  # edited outside a step: the live arena redraws
    viz.live.settle()
    arena = _arena(rc)
    np.testing.assert_allclose(_xy(arena, _layer(arena, "surrounded")["xy"]), [prey.position],
                               atol=EXACT)  # fmt: skip
    np.testing.assert_allclose(_xy(arena, _layer(arena, "target")["xy"]), [(2.5, 7.5)],
                               atol=EXACT)  # fmt: skip
    assert _layer(arena, "target")["unit"] == "px" and _layer(arena, "target")["dash"]
    rc.find(v.Checkbox, label="targets of K").widget.v_model = False
    assert _layer(_arena(rc), "target") is None


def test_the_trails_are_each_robots_last_k_positions(page):
    model, rc = page
    assert not any(layer["name"].startswith("trail") for layer in _arena(rc)["layers"])
    rc.find(v.Checkbox, label="trails").widget.v_model = True
    rc.find(v.Slider, label="last 20 steps").widget.v_model = 3
    m = model.value
    positions = []
    for _ in range(5):
        _click(rc, "Step")
        positions.append(m.space.agent_positions[: m.n_predators].copy())
    arena = _arena(rc)
    trail = _layer(arena, "trail-predator")
    assert trail["length"] == 3  # the last 3 steps, oldest first
    path = _xy(arena, trail["xy"]).reshape(3, m.n_predators, 2)
    np.testing.assert_allclose(path, positions[-3:], atol=EXACT)
    assert _layer(arena, "trail-prey")["length"] == 3
    assert "trail" in [t.text for t in ET.fromstring(_legends(rc)[0]).iter(f"{SVG}text")]
    rc.find(v.Checkbox, label="trails").widget.v_model = False
    assert _layer(_arena(rc), "trail-predator") is None
    assert m.trails.length == 0  # nothing recorded while they are off


def test_a_new_trial_starts_the_trails_again():
    m = app.PursuitAppModel(seed=2, max_trial_steps=4)
    m.trails.keep(10)
    for _ in range(6):
        m.step()
    (path,) = [p for name, p in m.trails.paths().items() if name == "predator"]
    assert len(path) == 2 * m.n_predators  # steps 5 and 6, in trial 2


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
    with viz.session.reading(m):  # as a component drawing the page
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
    with viz.session.reading(copy):  # a lock of its own
        options = app.PORTRAYAL.options()
        frame = viz.world.world_frame(copy, app.PORTRAYAL, options)
        assert frame == viz.world.world_frame(model, app.PORTRAYAL, options)


def test_with_only_the_last_row_kept_figure_4_shows_it_at_its_step():
    model = app.PursuitAppModel(**{**_initial(), "step_data": "last"})
    for _ in range(3):
        model.step()
    figure = ET.fromstring(app.FIGURE4.svg(model))
    (point,) = _points(figure, "Searching")
    axes = next(figure.iter(f"{SVG}rect"))  # the frame: steps 0 to 10 across it
    left, width = float(axes.get("x")), float(axes.get("width"))
    assert point[0] == pytest.approx(left + 0.3 * width, abs=0.06)


def _fields(rc) -> dict[str, v.TextField]:
    """The typed value of each number in the sidebar, by its label."""
    labels = [label for label, *_ in viz.session.CONTROLS.values()] + [
        spec["label"] for spec in app.MODEL_PARAMS.values() if spec["type"].startswith("Slider")
    ]
    widgets = rc.find(v.TextField, class_="seqq-value").widgets
    assert len(widgets) == len(labels)
    return dict(zip(labels, widgets, strict=True))


def _type(rc, label: str, text: str) -> None:
    field = _fields(rc)[label]
    field.v_model = text
    field.fire_event("keyup.enter", None)


def _messages(rc) -> list[str]:
    return [w.children[0] for w in rc.find(v.Html, class_="seqq-error").widgets]


def test_the_pages_have_names(page):
    _, rc = page
    assert [w.children for w in rc.find(v.Tab).widgets] == [["Arena"], ["Knowledge"], ["Compare"]]


def test_every_number_shows_its_value_and_its_label_and_range_come_from_the_table(page):
    _, rc = page
    fields = _fields(rc)
    assert fields["Play interval (ms)"].v_model == "100"
    for name, spec in app.MODEL_PARAMS.items():
        param = PARAMETERS[name]
        assert spec["label"] == param.help.split(" (None")[0] or spec["label"].startswith(
            param.help
        ), name
        if spec["type"].startswith("Slider"):
            assert fields[spec["label"]].v_model == f"{param.default:g}", name
    # the predators' range, from the table
    assert rc.find(children=["an integer in [1, 1000000]"]).widgets


def test_a_typed_value_takes_effect_on_reset(page):
    model, rc = page
    first = model.value
    _type(rc, "number of predators", "7")
    rc.find(v.Select, label=_label("algorithm")).widget.v_model = "conventional"
    _type(rc, "sensing radius", "1.5")
    assert _fields(rc)["number of predators"].v_model == "7"
    _click(rc, "Step")
    assert model.value is first  # inputs only take effect on Reset
    _click(rc, "Reset")
    rebuilt = model.value
    assert rebuilt is not first and rebuilt.steps == 0
    assert rebuilt.n_predators == 7 and len(rebuilt.predators) == 7
    assert rebuilt.algorithm == "conventional" and rebuilt.learner.settings.table == "private"
    assert rebuilt.sensing_radius == 1.5
    rc.find(children=["Step: 0"]).assert_single()
    assert _messages(rc) == []
    _click(rc, "Reset")  # the inputs outlast a Reset
    assert model.value.n_predators == 7 and _fields(rc)["number of predators"].v_model == "7"


def test_the_slider_sets_the_value_and_shows_it(page):
    model, rc = page
    (slider,) = [
        w for w in rc.find(v.Slider).widgets if w.max == app.MODEL_PARAMS["n_preys"]["max"]
    ]
    slider.v_model = 9
    assert _fields(rc)["number of preys"].v_model == "9"
    _click(rc, "Reset")
    assert model.value.n_preys == 9


@pytest.mark.parametrize(
    ("label", "text", "message"),
    [
        ("number of predators", "0", "n_predators must be an integer in [1, 1000000], actual "
         "value: 0"),
        ("number of predators", "many", "number of predators must be an integer in [1, 1000000], "
         "actual value: 'many'"),
        ("lowest epsilon", "0.9", "epsilon_min must be in [0, epsilon=0.5], actual value: 0.9"),
        ("number of predators", "500", "cannot place 504 robots at min_distance 0.6 in a 10 x 10"),
    ],
)  # fmt: skip
def test_a_bad_typed_value_gets_the_models_message_and_reset_still_works(
    page, label, text, message
):
    model, rc = page
    _type(rc, label, text)
    (shown,) = _messages(rc)
    assert shown.startswith(message) and "\n" not in shown
    _click(rc, "Reset")  # builds from the last good values
    assert model.value.n_predators == 20 and model.value.params["epsilon_min"] == 0.01
    _type(rc, label, "3" if "predators" in label else "0.02")
    assert _messages(rc) == []


def test_the_play_interval_can_be_typed(page):
    _, rc = page
    _type(rc, "Play interval (ms)", "21")
    assert _fields(rc)["Play interval (ms)"].v_model == "21"
    _type(rc, "Play interval (ms)", "0")
    assert _messages(rc) == ["Play interval (ms) must be at least 1, actual value: 0"]


def test_seed_typed_as_text_becomes_an_int(page):
    model, rc = page
    field = rc.find(v.TextField, label=_label("seed")).widget
    field.v_model = "42"
    field.fire_event("keyup.enter", None)
    _click(rc, "Reset")
    built = model.value
    assert built.params["seed"] == 42 and type(built.params["seed"]) is int
    reference = PursuitModel(seed=42)
    np.testing.assert_array_equal(built.space.agent_positions, reference.space.agent_positions)
    for _ in range(3):
        built.step()
        reference.step()
    np.testing.assert_array_equal(built.space.agent_positions, reference.space.agent_positions)


def _slider(rc, name: str) -> v.Slider:
    spec = app.MODEL_PARAMS[name]
    (slider,) = [
        w for w in rc.find(v.Slider).widgets if (w.min, w.max) == (spec["min"], spec["max"])
    ]
    return slider


def test_a_typed_value_stays_as_typed_when_the_slider_rounds_it_to_its_step(page):
    model, rc = page
    _type(rc, "sensing radius", "1.23")
    slider = _slider(rc, "sensing_radius")
    step = app.MODEL_PARAMS["sensing_radius"]["step"]
    low = app.MODEL_PARAMS["sensing_radius"]["min"]
    slider.v_model = low + round((1.23 - low) / step) * step  # what the browser's slider sends
    assert _fields(rc)["sensing radius"].v_model == "1.23"
    _click(rc, "Reset")
    assert model.value.sensing_radius == 1.23
    slider.v_model = 1.5  # a move of the slider still sets the value
    _click(rc, "Reset")
    assert model.value.sensing_radius == 1.5 and _fields(rc)["sensing radius"].v_model == "1.5"


def test_a_value_refused_for_the_others_is_taken_once_they_make_room(page):
    model, rc = page
    _type(rc, "number of predators", "2000")
    (shown,) = _messages(rc)
    assert shown.startswith("cannot place 2004 robots")
    _type(rc, _label("width"), "100")
    assert _messages(rc) and _messages(rc)[0].startswith("cannot place 2004 robots")
    _type(rc, _label("height"), "100")
    assert _messages(rc) == []  # the arena has room now: the 2,000 predators are taken
    _click(rc, "Reset")
    assert len(model.value.predators) == 2000 and model.value.params["width"] == 100


def test_an_optional_field_emptied_after_a_bad_value_clears_its_message(page):
    model, rc = page
    field = rc.find(v.TextField, label=_label("seed")).widget
    field.v_model = "-1"
    field.fire_event("keyup.enter", None)
    assert len(_messages(rc)) == 1
    field = rc.find(v.TextField, label=_label("seed")).widget
    assert field.v_model == "-1"  # the field shows what was typed
    field.v_model = ""
    field.fire_event("keyup.enter", None)
    assert _messages(rc) == []
    _click(rc, "Reset")
    assert model.value.params["seed"] is None


def _saved(**params) -> bytes:
    model = PursuitModel(seed=3, n_trials=2, max_trial_steps=30, **params)
    for _ in range(40):
        model.step()
    return viz.inspector.knowledge_bytes(model)


def test_a_warm_start_from_an_uploaded_file_builds_the_model_from_it():
    data = _saved()
    values, built = viz.controls.warm_start(app.PursuitAppModel, initial_values(app.MODEL_PARAMS),
                                   "knowledge-improved.json", data)  # fmt: skip
    source = PursuitModel(seed=3, n_trials=2, max_trial_steps=30)
    for _ in range(40):
        source.step()
    assert built.knowledge.rules.q == source.knowledge.rules.q
    assert built.steps == 0 and values["knowledge"].saved.source == "knowledge-improved.json"
    again = app.PursuitAppModel(**values)  # Reset starts from it again
    assert again.knowledge.rules.q == source.knowledge.rules.q
    shown = viz.inspector.settings_frame(built).set_index("parameter").loc["knowledge", "value"]
    assert shown == "knowledge from knowledge-improved.json"


@pytest.mark.parametrize(
    ("data", "message"),
    [
        (b"", "knowledge file 'k.json': the file is empty"),
        (b"{not json", "knowledge file 'k.json': not valid JSON"),
        (b"[]", "knowledge file 'k.json': "),
    ],
)
def test_a_bad_upload_raises_the_knowledge_file_error_naming_the_file(data, message):
    with pytest.raises(KnowledgeFileError) as caught:
        viz.controls.warm_start(
            app.PursuitAppModel, initial_values(app.MODEL_PARAMS), "k.json", data
        )
    assert str(caught.value).startswith(message)


def test_an_incompatible_upload_gets_the_models_message():
    values = {**initial_values(app.MODEL_PARAMS), "n_sectors": 6}
    with pytest.raises(ValueError, match=r"knowledge 'k.json': n_sectors was 8 when it was "):
        viz.controls.warm_start(app.PursuitAppModel, values, "k.json", _saved())


def test_knowledge_table_fills_as_rules_are_added(page):
    model, rc = page
    rc.find(v.Tabs).widget.v_model = 1
    assert _table_lengths(rc)[0] == 1  # R_0 only
    start = len(viz.inspector.rules_frame(model.value))
    assert start == 1  # R_0 only
    for _ in range(60):
        model.value.step()
    update_counter.value += 1  # the tables follow Mesa's redraw, the rules chart the steps
    viz.live.settle()
    frame = viz.inspector.rules_frame(model.value)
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
    viz.live.settle()  # the heat map follows the model by itself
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
    assert viz.inspector.sharing_svg(PursuitModel(algorithm="conventional", seed=1)) is None


def test_rules_frame_names_the_most_likely_action_from_one():
    model = PursuitModel(seed=5)
    rules = model.knowledge.rules
    rule = rules.lookup(0b1)  # a prey in sector 1 only
    rules.q[rule][7] = 5.0  # action 8 is best
    frame = viz.inspector.rules_frame(model)
    row = frame[frame["rule"] == f"R{rule}"].iloc[0]
    assert row["state S"] == "10000000"
    assert row["best action"] == "8"


def test_targets_frame_lists_the_knowledge_base():
    model = PursuitModel(seed=5)
    model.knowledge.targets.observe(model.n_predators + 1, 2.5, 3.0, 4)
    frame = viz.inspector.targets_frame(model, app.prey_number)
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
    assert set(app.MODEL_PARAMS) == set(PARAMETERS) - {"knowledge"}  # the warm start has it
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
    assert [world["label"] for world in _worlds(rc)] == ["arena at step 1"] * 2
    both = figures["Searching predators and surrounded preys (Figure 4a vs 4b)"]
    for name in COMPARED_SERIES:
        assert len(_points(both, name)) == 2
    assert "Execution time per trial (Figure 6; hollow: not completed)" in figures


COMPARED_SERIES = [
    f"{a} {c}" for a in app.COMPARISON.algorithms for c in ("searching", "surrounded")
]


def test_knowledge_download_is_a_loadable_knowledge_file(tmp_path) -> None:
    from seqq.knowledge import SharedKnowledge
    from seqq.toolkit.viz.inspector import knowledge_bytes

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
