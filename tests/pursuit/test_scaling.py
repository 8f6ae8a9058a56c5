"""The team-size experiment (models.pursuit.scaling) on a tiny version of batch/scaling.toml:
its table, trend and claims row recomputed from the trials data."""

from __future__ import annotations

import dataclasses
import math
from importlib import resources
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from models.pursuit.scaling import PAPER_DENSITY, scaling_claim, scaling_table, trend
from seqq.experiments.report import read_sweep
from seqq.experiments.stats import bootstrap_median_ratio
from seqq.experiments.sweepfile import load_sweep


def test_the_sweep_file_keeps_the_papers_density_and_ratio() -> None:
    with resources.as_file(resources.files("batch") / "scaling.toml") as path:
        spec = load_sweep(path)
    team = [c for c in spec.cases if math.isclose(c["n_predators"] * 1.2 / c["width"] ** 2,
                                                  PAPER_DENSITY, rel_tol=1e-4)]  # fmt: skip
    assert [c["n_predators"] for c in team] == [5, 10, 20, 40, 80, 160]
    assert all(c["n_predators"] == 5 * c["n_preys"] and c["width"] == c["height"] for c in team)
    density = [c for c in spec.cases if c["n_predators"] == 20]
    assert len(density) >= 3 and spec.replicates >= 30
    assert set(spec.sweep["algorithm"]) >= {"improved", "conventional", "shared_kb"}


@pytest.fixture(scope="module")
def sweep(tmp_path_factory: pytest.TempPathFactory):
    with resources.as_file(resources.files("batch") / "scaling.toml") as path:
        spec = load_sweep(path)
    small = [c for c in spec.cases if c["n_predators"] <= 20]
    spec = dataclasses.replace(
        spec,
        cases=small,
        sweep={"algorithm": ["conventional", "improved"]},
        fixed={**spec.fixed, "n_trials": 2, "max_trial_steps": 60},
        replicates=4,
        max_steps=121,
    )
    out = tmp_path_factory.mktemp("results") / "scaling"
    spec.run(out, number_processes=1, display_progress=False)
    return read_sweep(out)


def _exec_means(folder: Path) -> pd.DataFrame:
    trials = pd.read_parquet(next((folder / "trials").glob("*.parquet")).parent)
    keys = ["run_id", "algorithm", "n_predators", "width"]
    return trials.groupby(keys)["steps"].mean().rename("exec").reset_index()


def test_verdict_row_is_recomputed_from_the_trials(sweep) -> None:
    runs = _exec_means(sweep.scan.folder)
    team = runs[np.isclose(runs["n_predators"] * 1.2 / runs["width"] ** 2, PAPER_DENSITY)]
    sizes, logs = [], []
    for n, case in team.groupby("n_predators"):
        a = case.loc[case["algorithm"] == "improved", "exec"].to_numpy()
        b = case.loc[case["algorithm"] == "conventional", "exec"].to_numpy()
        sizes.append(math.log(n))
        logs.append(math.log(np.median(a) / np.median(b)))
        row = scaling_table(sweep).query("series == 'team' and algorithm == 'improved'")
        row = row[row["n_predators"] == n].iloc[0]
        ratio, low, high = bootstrap_median_ratio(a, b)
        assert (row.ratio_to_conventional, row.ratio_low, row.ratio_high) == pytest.approx(
            (ratio, low, high)
        )
    slope = np.polyfit(sizes, logs, 1)[0]
    t = trend(sweep)
    assert t["slope"] == pytest.approx(slope)
    assert t["low"] <= t["high"]
    expected = "grows" if t["high"] < 0 else "shrinks" if t["low"] > 0 else "holds"
    assert t["verdict"] == expected
    (claim,) = scaling_claim({"scaling": sweep})
    assert claim["verdict"] == f"the advantage {expected} with team size"
    assert f"slope of log ratio on log team size {slope:.3f}" in claim["measured"]


def test_density_series_is_the_papers_team(sweep) -> None:
    table = scaling_table(sweep)
    density = table[table["series"] == "density"]
    assert set(density["n_predators"]) == {20}
    assert sorted(density["density"].unique())[-1] == pytest.approx(100 * 2 * PAPER_DENSITY)
    assert (table["replicates"] == 4).all()
