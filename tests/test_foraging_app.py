"""The foraging app, rendered without a browser (as Mesa's own tests/test_solara_viz.py does)."""

from __future__ import annotations

import warnings

import pytest

pytest.importorskip("solara", reason="the app needs solara, one of seqq's dependencies")

import ipyvuetify as v
import solara

from models.foraging import PARAMETERS, ForagingModel
from seqq.toolkit import model_params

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


def test_the_page_steps_the_model() -> None:
    from models.foraging import app

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        _, rc = solara.render(solara.AppLayout(children=[app.page]), handle_error=False)
    try:
        rc.find(v.Btn, children=["Step"]).widget.click()
        rc.find(v.Btn, children=["Step"]).widget.click()
        assert app.model.steps == 2
        titles = rc.find(children=["Step: 2"])
        titles.assert_single()
    finally:
        rc.close()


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
