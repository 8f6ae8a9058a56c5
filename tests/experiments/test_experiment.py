"""The experiment definition: checked at construction, found by name, its sweeps its model's."""

from __future__ import annotations

from dataclasses import replace

import pandas as pd
import pytest

from models.foraging.experiment import EXPERIMENT as FORAGING
from models.pursuit.experiment import EXPERIMENT as PURSUIT
from seqq.experiments.cli import main
from seqq.experiments.experiment import (
    DEFAULT_EXPERIMENT,
    Experiment,
    Figure,
    Quick,
    Table,
    experiment_names,
    experiment_of_model,
    load_experiment,
)
from seqq.experiments.reproduce import reproduce, sweep_spec


def _no_claims(sweeps) -> pd.DataFrame:
    return pd.DataFrame()


def _experiment(**changes) -> Experiment:
    fields = dict(
        name="toy",
        title="Toy",
        model="models.foraging:ForagingModel",
        sweeps={"a": "a.toml", "b": "b.toml"},
        quick=Quick(1, 1, 10),
        trial_end="the toy is done",
        figures=(),
        claims=_no_claims,
    )
    return Experiment(**{**fields, **changes})


def test_main_default_sweeps_and_the_command() -> None:
    toy = _experiment(optional={"b": "the b sweep"})
    assert toy.main == "a"
    assert toy.default_sweeps == ("a",)
    assert toy.command == "seqq reproduce --experiment toy"
    assert PURSUIT.command == "seqq reproduce"
    assert PURSUIT.default_sweeps == ("paper",)
    assert list(PURSUIT.sweeps) == [
        "paper", "paper_hull", "ablation", "scaling", "curve_causes", "guide_limit",
    ]  # fmt: skip
    assert FORAGING.default_sweeps == tuple(FORAGING.sweeps) == ("foraging",)


@pytest.mark.parametrize(
    ("changes", "match"),
    [
        ({"sweeps": {}}, r"^sweeps must name at least one sweep file, actual value: \{\}$"),
        ({"optional": {"a": "x"}}, r"^optional must name sweeps other than the main one \(b\), "
                                   r"actual value: \['a'\]$"),
        ({"optional": {"c": "x"}}, r"actual value: \['c'\]$"),
        ({"tables": (Table("t", ("a", "z"), "t"),)},
         r"^table 't' must stack sweeps among a, b, actual value: \['z'\]$"),
        ({"figures": (Figure("F", "f", lambda s, o: [], table="t"),)},
         r"^figure 'F': table must be one of , actual value: 't'$"),
    ],
)  # fmt: skip
def test_a_bad_definition_is_refused_at_construction(changes: dict, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        _experiment(**changes)


def test_names_find_the_experiments_beside_the_models() -> None:
    names = experiment_names()
    assert names == sorted(names) and {
        "baselines",
        "foraging",
        "pursuit",
        "scaling",
        "sensitivity",
    } <= set(names)
    from models.pursuit.experiment_scaling import EXPERIMENT as SCALING

    assert load_experiment("scaling") is SCALING and SCALING.name == "scaling"
    assert load_experiment("models.pursuit.experiment_scaling:EXPERIMENT") is SCALING
    assert load_experiment("pursuit") is PURSUIT
    assert load_experiment("foraging") is FORAGING
    assert load_experiment("models.foraging.experiment:EXPERIMENT") is FORAGING
    assert load_experiment(DEFAULT_EXPERIMENT) is PURSUIT
    assert experiment_of_model("models.pursuit:PursuitModel") is PURSUIT
    assert experiment_of_model("models.foraging:ForagingModel") is FORAGING
    assert experiment_of_model("tests.experiments.toy_model:ToyModel") is None
    assert experiment_of_model("models.foraging:OtherModel") is None


@pytest.mark.parametrize(
    ("name", "match"),
    [
        ("nope", r"experiment must be one of baselines, foraging, pursuit, (\w+, )*sensitivity or "
                 r"'module:NAME', actual value: 'nope'$"),
        ("seqq_no_such_module:X", r"actual value: 'seqq_no_such_module:X'$"),
        ("models.pursuit.experiment:MOST", r"is not an Experiment, actual value: 0.8$"),
    ],
)  # fmt: skip
def test_an_unknown_experiment_names_the_choices(name: str, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        load_experiment(name)


@pytest.mark.parametrize("experiment", [PURSUIT, FORAGING], ids=lambda e: e.name)
def test_every_sweep_file_runs_the_experiments_model_and_quick_shrinks_it(experiment) -> None:
    for name in experiment.sweeps:
        spec = sweep_spec(experiment, name)
        assert spec.model == experiment.model
        small = sweep_spec(experiment, name, quick=True)
        q = experiment.quick
        assert (small.replicates, small.fixed["n_trials"]) == (q.replicates, q.n_trials)
        assert small.max_steps == q.n_trials * q.max_trial_steps + 1
        assert small.sweep == spec.sweep


def test_a_sweep_file_of_another_model_is_refused() -> None:
    wrong = replace(FORAGING, sweeps={"foraging": "paper.toml"})
    with pytest.raises(ValueError, match=r"^paper.toml: model must be "
                       r"'models.foraging:ForagingModel', the experiment foraging's, actual "
                       r"value: 'models.pursuit:PursuitModel'$"):  # fmt: skip
        sweep_spec(wrong, "foraging")


def test_unknown_sweeps_are_refused_before_any_work(tmp_path) -> None:
    with pytest.raises(ValueError, match=r"^sweeps must be among foraging, actual value: \['x'\]"):
        reproduce(tmp_path / "out", experiment=FORAGING, sweeps=("x",))
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("command", ["reproduce", "report"])
def test_an_unknown_experiment_on_the_command_line_is_one_line(
    command: str, tmp_path, capsys
) -> None:
    args = ["--out", str(tmp_path / "out")] if command == "reproduce" else [str(tmp_path)]
    assert main([command, "--experiment", "nope", *args]) == 2
    err = capsys.readouterr().err
    assert err == (
        f"seqq {command}: error: --experiment must be one of {', '.join(experiment_names())} or "
        "'module:NAME', actual value: 'nope'\n"
    )
    assert not (tmp_path / "out").exists()
