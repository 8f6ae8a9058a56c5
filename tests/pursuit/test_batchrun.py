"""mesa.batch_run on the pursuit model: it runs, in parallel too, and loses no trial."""

from __future__ import annotations

import mesa
import pandas as pd
import pytest

from models.pursuit import PursuitModel

PARAMS = {
    "algorithm": ["improved", "conventional"],
    "n_trials": 3,
    "max_trial_steps": 40,
    "seed": range(2),
}


def direct_trials(algorithm: str, seed: int) -> list[int]:
    model = PursuitModel(algorithm=algorithm, seed=seed, n_trials=3, max_trial_steps=40)
    model.run_model()
    return model.trials_frame()["steps"].tolist()


def trial_times_from_rows(rows: pd.DataFrame) -> list[int]:
    """Each trial's execution time, read back from batch_run's per-step rows alone."""
    rows = rows.sort_values("Step")
    ended = rows["TrialsDone"].diff().fillna(rows["TrialsDone"]) > 0
    return rows.loc[ended, "LastTrialSteps"].tolist()


@pytest.mark.parametrize("processes", [1, pytest.param(2, marks=pytest.mark.slow)])
def test_batch_run_keeps_every_trial(processes: int) -> None:
    results = mesa.batch_run(
        PursuitModel,
        parameters=PARAMS,
        max_steps=10_000,
        number_processes=processes,
        data_collection_period=1,
        display_progress=False,
    )
    frame = pd.DataFrame(results)
    assert {"Searching", "S0", "Surrounded", "Rules", "TrialsDone"} <= set(frame.columns)
    for (algorithm, seed), rows in frame.groupby(["algorithm", "seed"]):
        # batch_run drops the final collected row (mesa#2514); the closing step makes that
        # row a repeat, so every trial's execution time is still there
        assert rows["TrialsDone"].max() == 3
        assert trial_times_from_rows(rows) == direct_trials(algorithm, seed)


def test_without_closing_step_batch_run_loses_the_last_trial() -> None:
    """Documents the quirk the closing step exists for."""
    results = mesa.batch_run(
        PursuitModel,
        parameters={**PARAMS, "algorithm": "conventional", "seed": 0, "closing_step": False},
        max_steps=10_000,
        number_processes=1,
        data_collection_period=1,
        display_progress=False,
    )
    frame = pd.DataFrame(results)
    assert frame["TrialsDone"].max() == 2  # the third trial's row was dropped


def test_distinct_seeds_give_distinct_runs() -> None:
    results = mesa.batch_run(
        PursuitModel,
        parameters={**PARAMS, "algorithm": "improved"},
        max_steps=10_000,
        number_processes=1,
        data_collection_period=1,
        display_progress=False,
    )
    frame = pd.DataFrame(results)
    runs = {seed: rows["Searching"].tolist() for seed, rows in frame.groupby("seed")}
    assert set(runs) == {0, 1}
    assert runs[0] != runs[1]
    assert trial_times_from_rows(frame[frame["seed"] == 1]) == direct_trials("improved", 1)
