"""The team-size experiment (models.pursuit.scaling) on a tiny version of batch/scaling.toml:
its table, trend and claims row recomputed from the trials data."""

from __future__ import annotations

import dataclasses
import math
from importlib import resources

import numpy as np
import pandas as pd
import pytest

from models.pursuit.scaling import PAPER_DENSITY, scaling_claim, scaling_table, trend
from seqq.experiments.report import read_sweep
from seqq.experiments.sweepfile import load_sweep


@pytest.mark.parametrize(
    ("file", "sizes"),
    [("scaling-long.toml", [5, 10, 20, 40, 80, 160]), ("scaling.toml", [5, 10, 20, 40])],
)
def test_the_sweep_files_keep_the_papers_density_and_ratio(file: str, sizes: list[int]) -> None:
    with resources.as_file(resources.files("batch") / file) as path:
        spec = load_sweep(path)
    team = [c for c in spec.cases if math.isclose(c["n_predators"] * 1.2 / c["width"] ** 2,
                                                  PAPER_DENSITY, rel_tol=1e-4)]  # fmt: skip
    assert [c["n_predators"] for c in team] == sizes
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
        fixed={**spec.fixed, "n_trials": 2, "max_trial_steps": 150},
        replicates=4,
        max_steps=301,
    )
    out = tmp_path_factory.mktemp("results") / "scaling"
    spec.run(out, number_processes=1, display_progress=False)
    return read_sweep(out)


def _km_median(steps: np.ndarray, completed: np.ndarray) -> float:
    """By hand: every cut-off trial is at the limit, after every completed one, so the
    Kaplan-Meier median is the ceil(n/2)-th smallest time if that trial completed."""
    order = np.lexsort((~completed, steps))
    k = math.ceil(len(steps) / 2) - 1
    return float(steps[order][k]) if completed[order][k] else math.inf


def test_verdict_rows_are_recomputed_from_the_trials(sweep) -> None:
    trials = pd.read_parquet(sweep.scan.folder / "trials")
    team = trials[np.isclose(trials["n_predators"] * 1.2 / trials["width"] ** 2, PAPER_DENSITY)]
    table = scaling_table({"scaling": sweep})
    sizes, logs, unknown = [], [], []
    for n, case in team.groupby("n_predators"):
        medians = {}
        for algorithm in ("improved", "conventional"):
            cell = case[case["algorithm"] == algorithm]
            medians[algorithm] = _km_median(cell["steps"].to_numpy(), cell["completed"].to_numpy())
            row = table.query("series == 'team' and variant == @algorithm and n_predators == @n")
            assert row["km_median"].iloc[0] == medians[algorithm]
            assert row["completion"].iloc[0] == pytest.approx(cell["completed"].mean())
            means = cell.groupby("run_id")["steps"].mean()
            assert row["censored_mean"].iloc[0] == pytest.approx(means.median())
        a, b = medians["improved"], medians["conventional"]
        row = table.query("series == 'team' and variant == 'improved' and n_predators == @n")
        if math.isfinite(a) and math.isfinite(b):
            sizes.append(math.log(n))
            logs.append(math.log(a / b))
            assert row["km_ratio_to_conventional"].iloc[0] == pytest.approx(a / b)
        else:
            unknown.append(int(n))
            assert math.isnan(row["km_ratio_to_conventional"].iloc[0])
    t = trend({"scaling": sweep})
    assert t["unknown"] == unknown
    (claim,) = scaling_claim({"scaling": sweep})
    if len(sizes) >= 2:
        slope = np.polyfit(sizes, logs, 1)[0]
        assert t["slope"] == pytest.approx(slope)
        assert t["low"] <= t["high"]
        expected = "grows" if t["high"] < 0 else "shrinks" if t["low"] > 0 else "holds"
        assert t["verdict"] == expected
        assert claim["verdict"].startswith(f"the advantage {expected} with team size")
        assert "on log team size over" in claim["measured"]
        assert f" {slope:.3f} (95% CI" in claim["measured"]
    else:
        assert claim["verdict"].startswith("cannot say")
    if unknown:
        assert "beyond the" in claim["verdict"] or claim["verdict"].startswith("cannot say")


def test_density_series_is_the_papers_team(sweep) -> None:
    table = scaling_table({"scaling": sweep})
    density = table[table["series"] == "density"]
    assert set(density["n_predators"]) == {20}
    assert sorted(density["density"].unique())[-1] == pytest.approx(100 * 2 * PAPER_DENSITY)
    assert (table["runs"] == 4).all()


def test_the_fair_study_keeps_the_sizes_and_adds_guide_limit_8() -> None:
    from models.pursuit.experiment_scaling import EXPERIMENT

    specs = {}
    for name, file in EXPERIMENT.sweeps.items():
        with resources.as_file(resources.files("batch") / file) as path:
            specs[name] = load_sweep(path)
    main, guided = specs["scaling"], specs["scaling_guide"]
    with resources.as_file(resources.files("batch") / "scaling.toml") as path:
        small = load_sweep(path)
    assert main.cases == guided.cases
    # --all's small version: the same cases up to 40 predators
    assert small.cases == [c for c in main.cases if c["n_predators"] <= 40]
    assert main.replicates >= 30 and guided.replicates == main.replicates
    assert main.base_seed == guided.base_seed and main.seed_mode == guided.seed_mode == "paired"
    assert guided.sweep == {"algorithm": ["improved"], "guide_limit": [8]}
    assert main.fixed["max_trial_steps"] > small.fixed["max_trial_steps"]
    assert main.max_steps == main.fixed["n_trials"] * main.fixed["max_trial_steps"] + 1
