"""mesa.batch_run on the pursuit model: it runs, in parallel too, and loses no trial.

The runs go through :func:`seqq.mesa_compat.batch_run`, which keeps the seeds swept as a
parameter on every Mesa 3.x (from 3.4, ``mesa.batch_run`` overwrites them, mesa#2841); the
digest of the rows is the same on Mesa 3.3 and the newest 3.x.
"""

from __future__ import annotations

import hashlib

import mesa
import pandas as pd
import pytest

from models.pursuit import PursuitModel
from seqq.mesa_compat import BATCH_RUN_KEEPS_LAST_ROW, BATCH_RUN_TAKES_RNG, batch_run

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
    results = batch_run(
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


def test_without_closing_step_batch_run_loses_the_last_trial_before_mesa_3_5() -> None:
    """Documents the quirk the closing step exists for (mesa#2514, fixed in Mesa 3.5)."""
    results = batch_run(
        PursuitModel,
        parameters={**PARAMS, "algorithm": "conventional", "seed": 0, "closing_step": False},
        max_steps=10_000,
        number_processes=1,
        data_collection_period=1,
        display_progress=False,
    )
    frame = pd.DataFrame(results)
    # Mesa 3.3 and 3.4 drop the third trial's row; from 3.5 batch_run keeps the last row
    assert frame["TrialsDone"].max() == (3 if BATCH_RUN_KEEPS_LAST_ROW else 2)


def test_distinct_seeds_give_distinct_runs() -> None:
    results = batch_run(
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


#: The rows of the sweep below, on every Mesa version (the seeds reach the model on both).
ROWS_DIGEST = "6c890f98d9cda7a84fd43b7a4d4afd2df6699589eef1b5d557d2b66c24bb5975"


def test_batch_run_gives_the_same_rows_on_every_mesa_version() -> None:
    results = batch_run(
        PursuitModel,
        parameters=PARAMS,
        max_steps=10_000,
        number_processes=1,
        data_collection_period=1,
        display_progress=False,
    )
    frame = pd.DataFrame(results).drop(columns=["RunId", "iteration"])
    if BATCH_RUN_KEEPS_LAST_ROW:  # Mesa 3.5 keeps the final row, which 3.3-3.4 drop (mesa#2514)
        last = frame.groupby(["algorithm", "seed"])["Step"].transform("max")
        frame = frame[frame["Step"] < last]
    frame = frame.sort_values(["algorithm", "seed", "Step"]).reset_index(drop=True)
    text = frame.to_csv(index=False, float_format="%.17g")
    assert hashlib.sha256(text.encode()).hexdigest() == ROWS_DIGEST


@pytest.mark.skipif(not BATCH_RUN_TAKES_RNG, reason="Mesa 3.3's batch_run passes seeds through")
def test_plain_mesa_batch_run_overwrites_a_swept_seed_from_mesa_3_4() -> None:
    """Documents the trap that seqq.mesa_compat.batch_run avoids (mesa#2841)."""
    results = mesa.batch_run(
        PursuitModel,
        parameters={**PARAMS, "algorithm": "improved", "seed": 7},
        max_steps=10_000,
        number_processes=1,
        data_collection_period=-1,
        display_progress=False,
    )
    assert {row["seed"] for row in results} == {None}
