"""The learning-curve section (models/pursuit/curves.py): its numbers recomputed from the data."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from models.pursuit import curves
from models.pursuit.experiment import EXPERIMENT
from seqq.experiments.report import read_sweep
from seqq.experiments.sweepfile import load_sweep

ROOT = Path(__file__).resolve().parents[2]
SMALL = {"n_trials": 4, "max_trial_steps": 60}


@pytest.fixture(scope="module")
def sweeps(tmp_path_factory: pytest.TempPathFactory) -> dict:
    """Tiny runs of the paper's two sweeps and the suspects' two, on the same seeds."""
    out = tmp_path_factory.mktemp("curves")
    files = {
        "paper": "paper.toml",
        "paper_hull": "paper-hull.toml",
        **curves.SWEEPS,
    }
    loaded = {}
    for name, file in files.items():
        spec = load_sweep(ROOT / "batch" / file)
        spec = dataclasses.replace(
            spec,
            replicates=2,
            max_steps=SMALL["n_trials"] * SMALL["max_trial_steps"] + 1,
            fixed={**spec.fixed, **SMALL},
        )
        spec.run(out / name, number_processes=1, display_progress=False)
        loaded[name] = read_sweep(out / name)
    return loaded


def test_the_suspects_sweeps_are_the_experiments() -> None:
    for name, file in curves.SWEEPS.items():
        assert EXPERIMENT.sweeps[name] == file
        assert name in EXPERIMENT.optional


def test_every_variant_has_its_curve(sweeps: dict) -> None:
    found = curves.variant_curves(sweeps)
    assert set(found) == {"disc", "hull"}
    for variants in found.values():
        assert list(variants)[:3] == ["improved", "no learning (alpha 0)", "epsilon held at 0.5"]
        assert {"guide_limit 4", "guide_limit 8", "conventional"} <= set(variants)
        for steps in variants.values():
            assert steps.shape == (2, SMALL["n_trials"])
            assert np.all((steps >= 1) & (steps <= SMALL["max_trial_steps"]))


def test_the_table_is_recomputed_from_the_trials(sweeps: dict) -> None:
    table = curves.curve_table(sweeps)
    k = 2  # half of the 4 trials
    for _, row in table.iterrows():
        if row["variant"] in ("improved", "conventional"):
            source = sweeps["paper" if row["surround"] == "disc" else "paper_hull"].trials
            mine = source[source["algorithm"] == row["variant"]]
        elif row["variant"].startswith("guide_limit"):
            source = sweeps["guide_limit"].trials
            limit = int(row["variant"].split()[-1])
            rule = source["surround"] == row["surround"]
            mine = source[rule & (source["guide_limit"] == limit)]
        else:
            source = sweeps["curve_causes"].trials
            alpha = 0.0 if "alpha" in row["variant"] else 0.3
            mine = source[(source["surround"] == row["surround"]) & (source["alpha"] == alpha)]
        steps = mine.pivot_table(index="replicate", columns="trial", values="steps").to_numpy()
        first, last = steps[:, :k].mean(axis=1), steps[:, -k:].mean(axis=1)
        assert row[f"first_{k}_trials"] == pytest.approx(first.mean())
        assert row[f"last_{k}_trials"] == pytest.approx(last.mean())
        assert row["rise"] == pytest.approx(last.sum() / first.sum())
        assert row["rise_ci_low"] <= row["rise"] + 1e-12 <= row["rise_ci_high"] + 2e-12
        assert row["completed"] == pytest.approx(mine["completed"].mean())


def test_the_claims_rows_follow_the_table(sweeps: dict) -> None:
    table = curves.curve_table(sweeps)
    rows = curves.claims_rows(sweeps)
    assert [r["surround"] for r in rows] == ["disc", "disc", "hull", "hull"]
    for row in rows[::2]:
        base = table[(table["surround"] == row["surround"]) & (table["variant"] == "improved")]
        rises = base.iloc[0]["rise_ci_low"] > 1.0
        if not rises:
            assert row["verdict"] == "no rise to explain here"
        else:
            assert row["verdict"].startswith(("the rise goes away", "no suspect"))
        assert f"{base.iloc[0]['rise']:.2f}" in row["measured"]
    for row in rows[1::2]:
        assert row["verdict"].startswith("guide_limit ")


def test_no_rows_and_no_figure_without_the_suspects(sweeps: dict, tmp_path: Path) -> None:
    paper_only = {"paper": sweeps["paper"]}
    assert curves.claims_rows(paper_only) == []
    assert curves.draw_curves(paper_only, tmp_path) == []


def test_the_figure_is_drawn(sweeps: dict, tmp_path: Path) -> None:
    (path,) = curves.draw_curves(sweeps, tmp_path)
    assert (tmp_path / path).stat().st_size > 10_000
