"""Sobol' indices of a designed sweep (seqq.experiments.sensitivity) and the sensitivity
experiment's report, every number recomputed from the trials data by hand."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from scipy.stats import norm

from seqq.experiments.cli import main

pytest.importorskip("SALib", reason="the sensitivity extra is not installed")

from models.pursuit.experiment_sensitivity import EXPERIMENT
from seqq.experiments.report import read_sweep
from seqq.experiments.sensitivity import (
    LEVEL,
    MATTERS,
    OUTPUTS,
    RESAMPLES,
    SEED,
    design_outputs,
    dominance,
    noise_share,
    sobol_table,
)
from tests.experiments.test_design import hide_salib


@pytest.fixture(scope="module")
def results(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("sensitivity")
    argv = ["reproduce", "--experiment", "sensitivity", "--quick", "--out", str(out)]
    assert main([*argv, "--no-progress", "--processes", "1"]) == 0
    return out


def _outputs_by_hand(folder: Path) -> tuple[dict, np.ndarray, np.ndarray, np.ndarray]:
    """Each design point's mean over its runs of the mean steps and completion per trial."""
    design = json.loads((folder / "sweep.json").read_text())["definition"]["design"]
    trials = pd.read_parquet(folder / "trials")
    per_run = trials.groupby("run_id").agg(
        steps=("steps", "mean"), completed=("completed", "mean"), seed=("seed", "first")
    )
    params = trials.groupby("run_id")[design["names"]].first()
    runs = per_run.join(params)
    by_point = {}
    for key, group in runs.groupby(design["names"]):
        by_point[tuple(key)] = group
    steps = np.array([by_point[tuple(p)]["steps"].mean() for p in design["points"]])
    done = np.array([by_point[tuple(p)]["completed"].mean() for p in design["points"]])
    return design, steps, done, runs


def _indices_by_hand(y: np.ndarray, d: int, seed: int = SEED) -> tuple[np.ndarray, ...]:
    """Saltelli (2010) first-order and Jansen total estimators, and SALib's intervals."""
    y = (y - y.mean()) / y.std()
    rows = y.reshape(-1, d + 2)
    a, ab, b = rows[:, 0], rows[:, 1 : d + 1], rows[:, -1]
    n = len(a)
    r = np.random.default_rng(seed).integers(n, size=(n, RESAMPLES))
    z = norm.ppf(0.5 + LEVEL / 2)

    def ratio(top, a, b):  # a resample without spread counts 0, as in SALib
        var = np.var(np.r_[a, b], axis=0)
        return np.divide(top, var, out=np.zeros_like(var), where=var > np.finfo(float).eps)

    def s1(a, ab, b):
        return ratio(np.mean(b * (ab - a), axis=0), a, b)

    def st(a, ab, b):
        return ratio(0.5 * np.mean((a - ab) ** 2, axis=0), a, b)

    first = np.array([s1(a, ab[:, j], b) for j in range(d)])
    total = np.array([st(a, ab[:, j], b) for j in range(d)])
    first_conf = np.array([z * s1(a[r], ab[r, j], b[r]).std(ddof=1) for j in range(d)])
    total_conf = np.array([z * st(a[r], ab[r, j], b[r]).std(ddof=1) for j in range(d)])
    return first, first_conf, total, total_conf


def test_the_indices_are_recomputed_from_the_trials(results: Path) -> None:
    folder = results / "sweeps" / "sensitivity"
    design, steps, done, _ = _outputs_by_hand(folder)
    sweep = read_sweep(folder)
    assert design_outputs(sweep, "exec_mean") == pytest.approx(steps)
    table = sobol_table(sweep)
    pd.testing.assert_frame_equal(sobol_table(folder), table)  # the folder itself, read
    d = len(design["names"])
    for label, y in (("execution time", steps), ("completion", done)):
        rows = table[table["output"] == label]
        assert list(rows["parameter"]) == design["names"]
        if np.ptp(y) == 0:
            assert rows["ST"].isna().all()
            continue
        first, first_conf, total, total_conf = _indices_by_hand(y, d)
        assert rows["S1"].to_numpy() == pytest.approx(first)
        assert rows["ST"].to_numpy() == pytest.approx(total)
        assert (rows["S1_high"] - rows["S1"]).to_numpy() == pytest.approx(first_conf)
        assert (rows["ST"] - rows["ST_low"]).to_numpy() == pytest.approx(total_conf)
    csv = pd.read_csv(results / "tables" / "sobol.csv")
    pd.testing.assert_frame_equal(csv, table, check_dtype=False)


def test_a_seed_of_0_is_refused(results: Path) -> None:
    sweep = read_sweep(results / "sweeps" / "sensitivity")
    with pytest.raises(ValueError, match=r"seed must be an integer >= 1 .*, actual value: 0"):
        sobol_table(sweep, seed=0)


def test_the_seeds_noise_share_is_recomputed(results: Path) -> None:
    folder = results / "sweeps" / "sensitivity"
    design, steps, _, runs = _outputs_by_hand(folder)
    groups = runs.groupby(design["names"])["steps"]
    within = (groups.var(ddof=1) / groups.size()).mean()
    want = within / np.var(steps, ddof=1)
    assert noise_share(read_sweep(folder), "exec_mean") == pytest.approx(want)
    assert runs["seed"].nunique() == len(runs)  # every run has its own seed


def test_the_verdicts_are_the_sentences_computed_from_the_table(results: Path) -> None:
    sweep = read_sweep(results / "sweeps" / "sensitivity")
    table = sobol_table(sweep)
    claims = pd.read_csv(results / "tables" / "claims.csv")
    for label, row in zip(("execution time", "completion"), claims.itertuples(), strict=True):
        output = {v: k for k, v in OUTPUTS.items()}[label]
        assert row.verdict == dominance(table, label, "improved's ", noise_share(sweep, output))
        part = table[table["output"] == label]
        for r in part.itertuples():
            assert (
                f"{r.parameter}: S1 {r.S1:.2f} [{r.S1_low:.2f}, {r.S1_high:.2f}]" in row.measured
            )
    md = (results / "report.md").read_text()
    assert "## What dominates" in md and "figures/sobol_indices.png" in md
    assert (results / "figures" / "sobol_indices.png").stat().st_size > 10_000
    assert "points of a Sobol' design" in md and "design seed 2014" in md


def _table(values: dict[str, tuple[float, float, float]]) -> pd.DataFrame:
    rows = [
        {"output": "t", "parameter": k, "S1": v[0], "S1_low": v[0], "S1_high": v[0],
         "ST": v[0], "ST_low": v[1], "ST_high": v[2]}
        for k, v in values.items()
    ]  # fmt: skip
    return pd.DataFrame(rows)


def test_dominance_by_hand() -> None:
    one = _table({"a": (0.7, 0.6, 0.8), "b": (0.2, 0.1, 0.3), "c": (0.02, -0.01, 0.05)})
    assert dominance(one, "t") == (
        "a dominates t (total Sobol' index 0.70 [0.60, 0.80]); also matter: b 0.20 "
        "[0.10, 0.30]; c matters little (its total index's interval reaches down to "
        f"{MATTERS:.2f})"
    )
    two = _table({"a": (0.5, 0.3, 0.7), "b": (0.4, 0.2, 0.6)})
    assert dominance(two, "t") == (
        "t depends most on a 0.50 [0.30, 0.70], b 0.40 [0.20, 0.60] (total Sobol' indices)"
    )
    noisy = _table({"a": (0.2, 0.1, 0.3), "b": (0.2, 0.1, 0.3)})
    assert dominance(noisy, "t").endswith(
        "; the first-order indices sum to 0.40, so most of the variance is in interactions "
        "or the seeds' noise"
    )
    assert dominance(noisy, "t", noise=0.1).endswith(
        "; the first-order indices sum to 0.40 and the seeds' noise is 10% of the variance, so "
        "most of the rest is in interactions"
    )
    assert dominance(noisy, "t", noise=0.4).endswith("so most of the rest is in the seeds' noise")
    none = _table({"a": (0.04, -0.1, 0.2)})
    assert dominance(none, "t").startswith("no parameter's total index is surely above 0.05")


def test_the_experiment_is_found_by_name() -> None:
    from seqq.experiments.experiment import experiment_names, load_experiment

    assert {"scaling", "sensitivity"} <= set(experiment_names())
    assert load_experiment("sensitivity") is EXPERIMENT
    assert EXPERIMENT.command == "seqq reproduce --experiment sensitivity"


def test_without_salib_the_command_names_the_extra(
    results: Path,
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
) -> None:
    hide_salib(monkeypatch)
    argv = ["reproduce", "--experiment", "sensitivity", "--quick", "--out", str(tmp_path)]
    assert main([*argv, "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert re.fullmatch(
        r"seqq reproduce: error: Sobol' designs need SALib: pip install 'seqq\[sensitivity\]'\n",
        err,
    )
    # a folder swept elsewhere: its report needs SALib too, and says so in one line
    assert main(["report", str(results)]) == 2
    err = capsys.readouterr().err
    assert (
        err == "seqq report: error: Sobol' designs need SALib: pip install 'seqq[sensitivity]'\n"
    )
