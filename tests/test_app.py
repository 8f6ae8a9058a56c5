"""The Solara app, rendered without a browser (as Mesa's own tests/test_solara_viz.py does).

Each test renders the page inside ``solara.AppLayout`` (the sidebar needs it), drives Mesa's
controller and the inputs through their widgets, and checks the model the page holds.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

pytest.importorskip("solara", reason="the app needs the viz extra: pip install -e .[viz]")
try:
    import mesa.visualization  # noqa: F401  (needs altair and networkx too)
except ImportError as exc:  # pragma: no cover - depends on the environment
    pytest.skip(f"Mesa's visualisation cannot be imported: {exc}", allow_module_level=True)

import ipyvuetify as v
import ipywidgets
import solara
from solara.components.datatable import DataTableWidget

from models.pursuit import app
from models.pursuit.model import PARAMETERS, PursuitModel

pytestmark = pytest.mark.filterwarnings("ignore::UserWarning")


@pytest.fixture
def page():
    """Render the app around a reactive model the test can read; return (model, rc)."""
    model = solara.reactive(app.PursuitAppModel(**app.initial_values()))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        _, rc = solara.render(solara.AppLayout(children=[app.Page(model=model)]),
                              handle_error=False)  # fmt: skip
    yield model, rc
    rc.close()


def _click(rc, label: str) -> None:
    rc.find(v.Btn, children=[label]).widget.click()


def _images(rc) -> list[bytes]:
    return [bytes(w.value) for w in rc.find(ipywidgets.Image).widgets]


def _table_lengths(rc) -> list[int]:
    """Rows of each solara.DataFrame on the page (rules first, then targets)."""
    return [w.total_length for w in rc.find(DataTableWidget).widgets]


def _label(name: str) -> str:
    return app.MODEL_PARAMS[name]["label"]


def test_step_advances_the_counter_and_the_plots(page):
    model, rc = page
    rc.find(children=["Step: 0"]).assert_single()
    before = _images(rc)
    assert len(before) == 3  # arena, Figure 4, execution time per trial
    _click(rc, "Step")
    rc.find(children=["Step: 1"]).assert_single()
    _click(rc, "Step")
    rc.find(children=["Step: 2"]).assert_single()
    assert model.value.steps == 2
    assert len(model.value.datacollector.model_vars["Searching"]) == 3
    changed = [a != b for a, b in zip(_images(rc), before, strict=True)]
    # the arena and Figure 4 are redrawn; no trial has ended, so the execution-time plot is not
    assert sorted(changed) == [False, True, True]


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
    start = len(app.rules_frame(model.value))
    assert start == 1  # R_0 only
    for _ in range(60):
        model.value.step()
    app.update_counter.value += 1
    frame = app.rules_frame(model.value)
    assert len(frame) > start
    assert _table_lengths(rc)[0] == len(frame)
    assert frame.loc[0, "state S"] == "00000000" and frame.loc[0, "best action"] == "any"
    weights = [np.array(w.split(), dtype=float) for w in frame["weights W"]]
    assert all(abs(w.sum() - 1) < 0.05 for w in weights)  # rounded to 2 decimals
    assert int(frame["uses"].sum()) == sum(model.value.knowledge.rules.uses)


def test_rules_frame_names_the_most_likely_action_from_one():
    model = PursuitModel(seed=5)
    rules = model.knowledge.rules
    rule = rules.lookup(0b1)  # a prey in sector 1 only
    rules.q[rule][7] = 5.0  # action 8 is best
    frame = app.rules_frame(model)
    row = frame[frame["rule"] == f"R{rule}"].iloc[0]
    assert row["state S"] == "10000000"
    assert row["best action"] == "8"


def test_targets_frame_lists_the_knowledge_base():
    model = PursuitModel(seed=5)
    model.knowledge.targets.observe(model.n_predators + 1, 2.5, 3.0, 4)
    frame = app.targets_frame(model)
    assert frame.to_dict("records") == [
        {"target": 2, "x": 2.5, "y": 3.0, "moving m": 0, "seen at step": 4}
    ]


def test_every_parameter_has_an_input_with_the_paper_default():
    assert set(app.MODEL_PARAMS) == set(PARAMETERS)
    model = app.PursuitAppModel(**app.initial_values())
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
    assert app.from_text(values) == expected


def test_from_text_names_the_parameter_on_bad_text():
    with pytest.raises(ValueError, match=r"seed must be .* or empty, actual value: 'abc'"):
        app.from_text({"seed": "abc"})


def test_comparison_steps_both_models_on_the_same_seed(page):
    model, rc = page
    app.pair.value = None
    rc.find(v.Tabs).widget.v_model = 2
    current = app.pair.value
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


def test_knowledge_download_is_a_loadable_knowledge_file(tmp_path) -> None:
    from models.pursuit.app import knowledge_bytes
    from seqq.knowledge import SharedKnowledge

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
