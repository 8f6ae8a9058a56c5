"""The foraging app, rendered without a browser (as Mesa's own tests/test_solara_viz.py does)."""

from __future__ import annotations

import warnings

import pytest

pytest.importorskip("solara", reason="the app needs solara, one of seqq's dependencies")

import ipyvue
import ipyvuetify as v
import solara
from solara.components.datatable import DataTableWidget

from models.foraging import PARAMETERS, ForagingModel
from seqq.toolkit import model_params, viz
from seqq.toolkit.app import initial_values

pytestmark = pytest.mark.filterwarnings("ignore::UserWarning")


def test_every_input_is_valid_at_both_ends_of_its_range() -> None:
    from models.foraging import app

    inputs = model_params(PARAMETERS, app.RANGES)
    assert "knowledge" not in inputs and "n_robots" in inputs
    for name, spec in inputs.items():
        if spec["type"] in ("SliderInt", "SliderFloat"):
            for end in (spec["min"], spec["max"]):
                try:
                    ForagingModel(**{name: end, "n_trials": 1, "max_trial_steps": 2})
                except ValueError as exc:  # a crowded grid, or epsilon below epsilon_min
                    assert any(w in str(exc) for w in ("cells", "room", "epsilon_min")), exc
        elif spec["type"] == "Select":
            assert spec["value"] in spec["values"]


def test_the_page_steps_the_model_and_draws_the_grid() -> None:
    import xml.etree.ElementTree as ET

    from models.foraging import app

    model = solara.reactive(app.ForagingAppModel(**initial_values(app.MODEL_PARAMS)))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        page = solara.AppLayout(children=[app.Page(model=model)])
        _, rc = solara.render(page, handle_error=False)
    try:
        rc.find(v.Btn, children=["Step"]).widget.click()
        viz.live.settle()
        rc.find(v.Btn, children=["Step"]).widget.click()
        viz.live.settle()
        m = model.value
        assert m.steps == 2
        rc.find(children=["Step: 2"]).assert_single()
        (grid,) = [w.frame for w in rc.find(ipyvue.VueTemplate).widgets if hasattr(w, "frame")]
        assert grid["label"] == "grid at step 2"
        counts = {}
        for mark in grid["agents"] + grid["layers"]:
            counts[mark["name"]] = counts.get(mark["name"], 0) + len(
                viz.world.decode(grid, mark["xy"])
            )
        assert counts["forager"] == m.n_robots
        assert counts["food"] == int((m.food > 0).sum()) > 0
        assert counts["nest"] == 1 and counts["target"] == m.n_targets
        shown = [w.unsafe_innerHTML for w in rc.find(solara.widgets.HTML).widgets]
        charts = {ET.fromstring(t).get("aria-label") for t in shown if t.startswith("<svg")}
        assert {app.ROBOTS.title, app.FOOD_CHART.title} <= charts
        tabs = [w.children for w in rc.find(v.Tab).widgets]
        assert tabs == [["Grid"], ["Knowledge"], ["Compare"]]
        rc.find(v.Tabs).widget.v_model = 1  # the inspector: the rules of R, then K
        tables = [w.total_length for w in rc.find(DataTableWidget).widgets]
        assert tables[:2] == [len(m.knowledge.rules), len(m.knowledge.targets)]
    finally:
        rc.close()


def test_a_robot_carrying_food_is_orange_and_one_guided_has_a_black_edge() -> None:
    from models.foraging import app

    robot = ForagingModel(seed=2).robots[0]
    robot.carrying, robot.mode = True, "guided"
    style = app.agent_portrayal(robot, {})
    assert (style.color, style.edgecolors) == ("darkorange", "black")


def test_sliders_come_from_the_table() -> None:
    inputs = model_params(PARAMETERS, {"n_robots": (1, 60, 1)})
    robots = inputs["n_robots"]
    assert robots["type"] == "SliderInt" and (robots["min"], robots["max"]) == (1, 60)
    assert robots["value"] == PARAMETERS["n_robots"].default
    assert inputs["algorithm"]["values"] == list(PARAMETERS["algorithm"].choices)
    assert inputs["alpha"]["type"] == "SliderFloat" and inputs["alpha"]["max"] == 1.0
    assert "width" in inputs  # [5, 2000]: the table's own range serves
    decay = model_params(PARAMETERS)["epsilon_decay"]
    assert decay["min"] > 0.0  # the table's bound is open at 0
