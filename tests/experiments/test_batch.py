"""Tests of seqq.experiments.batch: seeds, tables, executors, resume and failures."""

from __future__ import annotations

import contextlib
import json
import os
import signal
import subprocess
import sys
import textwrap
import time
from concurrent.futures import ProcessPoolExecutor, ThreadPoolExecutor
from multiprocessing import get_context
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from seqq.experiments.batch import (
    MAX_SEED,
    Results,
    SweepAbortedError,
    derive_seed,
    load_results,
    plan_runs,
    run_sweep,
)
from seqq.experiments.batch.run import _tables, _Task
from seqq.experiments.batch.store import _parquet_bytes, _run_head
from seqq.mesa_compat import BATCH_RUN_KEEPS_LAST_ROW, batch_run
from tests.experiments.toy_model import CRASH_ENV, ToyModel

ROOT = Path(__file__).resolve().parents[2]
TIMING = ["started", "finished", "wall_seconds", "host", "pid"]
GRID = {"rate": [0.3, 0.6], "label": ["a", "b"]}


def sweep(out: Path, parameters: dict | None = None, **kwargs) -> object:
    """A small serial sweep of the toy model, quiet unless asked."""
    kwargs = {
        "iterations": 2,
        "max_steps": 40,
        "number_processes": 1,
        "display_progress": False,
    } | kwargs
    if kwargs.get("executor") is not None:
        kwargs.pop("number_processes")
    return run_sweep(ToyModel, GRID if parameters is None else parameters, out=out, **kwargs)


def comparable(results: Results) -> dict[str, pd.DataFrame]:
    """Every table of a sweep, without the columns that depend on time or place."""
    tables = dict(results.tables)
    tables["runs"] = results.runs.drop(columns=TIMING)
    return tables


def assert_same_results(a: Results, b: Results) -> None:
    ta, tb = comparable(a), comparable(b)
    assert ta.keys() == tb.keys()
    for name in ta:
        pd.testing.assert_frame_equal(ta[name], tb[name], obj=name)


# --- seeds and run ids ------------------------------------------------------------------


def test_paired_seeds_shared_within_a_replicate_and_distinct_across() -> None:
    runs = list(plan_runs(ToyModel, {"rate": [0.1, 0.5, 0.9]}, iterations=4))
    assert len(runs) == 12
    by_replicate = {r: {run.seed for run in runs if run.replicate == r} for r in range(4)}
    assert all(len(seeds) == 1 for seeds in by_replicate.values())
    assert len(set.union(*by_replicate.values())) == 4
    for run in runs:
        assert type(run.seed) is int and 0 <= run.seed <= MAX_SEED


def test_independent_seeds_distinct_for_every_run() -> None:
    runs = list(
        plan_runs(ToyModel, {"rate": [0.1, 0.5, 0.9]}, iterations=4, seed_mode="independent")
    )
    assert len({run.seed for run in runs}) == 12
    assert len({run.run_id for run in runs}) == 12


@pytest.mark.parametrize("seed_mode", ["paired", "independent"])
def test_seed_of_a_run_does_not_depend_on_order_or_sweep_size(seed_mode: str) -> None:
    small = plan_runs(
        ToyModel, {"rate": [0.1, 0.5], "label": "a"}, iterations=2, seed_mode=seed_mode
    )
    large = plan_runs(
        ToyModel,
        {"label": ["b", "a"], "rate": [0.9, 0.5, 0.1]},
        iterations=5,
        seed_mode=seed_mode,
    )
    seeds = {run.run_id: run.seed for run in large}
    for run in small:
        assert seeds[run.run_id] == run.seed


def test_run_ids_and_seeds_are_the_same_on_every_machine() -> None:
    """Pinned values: sha256 of canonical JSON and numpy's SeedSequence are stable."""
    runs = list(plan_runs(ToyModel, {"rate": 0.25, "label": "b"}, iterations=2))
    assert [run.run_id for run in runs] == ["r0-dece48a83135b2c6", "r1-c555ecd66b494b9b"]
    assert [run.seed for run in runs] == [4334430513956379144, 2440950710608614359]
    assert derive_seed(12345, 3) == 2368522290562657822
    # An int given for a float parameter is the same run.
    assert (
        next(plan_runs(ToyModel, {"rate": 1, "label": "b"})).run_id
        == next(plan_runs(ToyModel, {"rate": 1.0, "label": "b"})).run_id
    )


def test_given_seeds_are_used_and_replicates_derive_new_ones() -> None:
    once = list(plan_runs(ToyModel, {"seed": [5, 7]}))
    assert [run.seed for run in once] == [5, 7]
    thrice = list(plan_runs(ToyModel, {"seed": [5, 7]}, iterations=3))
    assert [run.seed for run in thrice if run.replicate == 0] == [5, 7]
    assert len({run.seed for run in thrice}) == 6


def test_runs_with_given_seeds_match_the_model_run_by_hand(tmp_path: Path) -> None:
    sweep(tmp_path, {"seed": [5, 7], "rate": 0.4}, iterations=1)
    steps = load_results(tmp_path).steps
    for seed in (5, 7):
        model = ToyModel(rate=0.4, seed=seed)
        while model.running and model.steps < 40:
            model.step()
        draws = steps.loc[steps["seed"] == seed, "draw"].tolist()
        assert draws[-1] == model.last_draw
        assert len(draws) == model.steps + 1


# --- what gets written ------------------------------------------------------------------


def test_steps_table_keeps_the_last_collected_row_unlike_batch_run(
    tmp_path: Path,
) -> None:
    sweep(tmp_path, {"rate": 0.3, "seed": 11}, iterations=1, max_steps=100)
    results = load_results(tmp_path)
    run = results.runs.iloc[0]
    assert run["status"] == "ok" and not run["running"]
    assert results.steps["step"].tolist() == list(range(run["steps_run"] + 1))

    rows = batch_run(
        ToyModel,
        {"rate": 0.3, "seed": 11},
        max_steps=100,
        number_processes=1,
        data_collection_period=1,
        display_progress=False,
    )
    batch_steps = [row["Step"] for row in rows]
    # Mesa 3.3 and 3.4 drop the final row (mesa#2514); 3.5 and later keep it
    dropped = 0 if BATCH_RUN_KEEPS_LAST_ROW else 1
    assert max(batch_steps) == run["steps_run"] - dropped
    last = results.steps.iloc[-1]
    model = ToyModel(rate=0.3, seed=11)
    while model.running:
        model.step()
    assert (last["trial"], last["draw"]) == (model.trial, model.last_draw)


def test_data_collection_period_keeps_multiples_and_the_last_step(
    tmp_path: Path,
) -> None:
    sweep(tmp_path, {"rate": 0.0}, iterations=1, max_steps=10, data_collection_period=4)
    results = load_results(tmp_path)
    assert results.steps["step"].tolist() == [0, 4, 8, 10]


def test_max_steps_is_the_number_of_steps(tmp_path: Path) -> None:
    sweep(tmp_path, {"rate": 0.0}, iterations=1, max_steps=7)
    run = load_results(tmp_path).runs.iloc[0]
    assert run["steps_run"] == 7 and run["running"]


def test_tables_carry_the_run_columns(tmp_path: Path) -> None:
    summary = sweep(tmp_path)
    assert (summary.total, summary.done, summary.failed) == (8, 8, 0)
    steps, trials, runs = load_results(tmp_path)
    lead = ["run_id", "replicate", "seed", "label", "rate"]
    assert steps.columns.tolist() == [*lead, "step", "trial", "draw"]
    assert trials.columns.tolist() == [*lead, "row", "trial", "length", "end_step"]
    assert len(runs) == 8 and set(runs["status"]) == {"ok"}
    merged = trials.merge(runs, on="run_id", suffixes=("", "_run"))
    assert (merged["seed"] == merged["seed_run"]).all()
    for _, group in trials.groupby("run_id"):
        assert group["length"].cumsum().tolist() == group["end_step"].tolist()
    assert (steps.groupby("run_id")["step"].max() == runs.set_index("run_id")["steps_run"]).all()


def _concat_bytes(run: object, frame: pd.DataFrame) -> bytes:
    """The reference for a run's part: the pandas frame of the run columns and the table."""
    added = {"run_id": run.run_id, "replicate": run.replicate, "seed": run.seed}
    added |= dict(sorted(run.model_kwargs.items()))
    take = np.zeros(len(frame), dtype=np.intp)
    head = pd.DataFrame(
        {k: pd.Series([v]).iloc[take].set_axis(frame.index) for k, v in added.items()},
        index=frame.index,
    )
    sink = pa.BufferOutputStream()
    table = pa.Table.from_pandas(pd.concat([head, frame], axis=1), preserve_index=False)
    pq.write_table(table, sink)
    return sink.getvalue().to_pybytes()


@pytest.mark.parametrize(
    "frame",
    [
        pd.DataFrame({"step": [0, 1, 2], "x": [0.5, 1.5, None], "name": ["a", "b", None]}),
        pd.DataFrame({"row": [0, 1], "flag": [True, False], "items": [[1, 2], []]}),
        pd.DataFrame({"row": pd.Series([], dtype="int64"), "empty": pd.Series([], dtype=object)}),
    ],
    ids=["numbers-and-text", "bools-and-lists", "no-rows"],
)
def test_a_runs_parts_are_the_bytes_of_the_pandas_frame(frame: pd.DataFrame) -> None:
    """Parts are built in Arrow for speed; they are byte for byte what pandas would write."""
    grid = {"rate": [0.25], "label": ["b"], "fail_at": [None]}
    run = next(iter(plan_runs(ToyModel, grid, base_seed=7)))
    head = _run_head(run, {"t": frame})
    assert _parquet_bytes(head, frame) == _concat_bytes(run, frame)


def test_real_models_parts_are_the_bytes_of_the_pandas_frame() -> None:
    from models.pursuit import PursuitModel

    params = {"n_trials": [2], "max_trial_steps": [30], "algorithm": ["improved"]}
    for model_cls, grid in ((ToyModel, GRID), (PursuitModel, params)):
        run = next(iter(plan_runs(model_cls, grid, base_seed=3)))
        model = model_cls(**run.model_kwargs, seed=run.seed)
        while model.running and model.steps < 100:
            model.step()
        task = _Task(model_cls, run, 100, 1, True)
        tables = _tables(model, task)
        assert tables
        head = _run_head(run, tables)
        for frame in tables.values():
            assert _parquet_bytes(head, frame) == _concat_bytes(run, frame)


def test_agent_reporters_are_written_only_when_asked(tmp_path: Path) -> None:
    sweep(tmp_path / "plain", {"rate": 0.5}, iterations=1)
    assert "agents" not in load_results(tmp_path / "plain").tables
    sweep(tmp_path / "agents", {"rate": 0.5}, iterations=1, collect_agents=True)
    results = load_results(tmp_path / "agents")
    agents = results.tables["agents"]
    assert len(agents) == 2 * len(results.steps)
    assert agents.columns.tolist()[-3:] == ["step", "agent_id", "value"]


def test_folder_layout_and_records(tmp_path: Path) -> None:
    sweep(tmp_path, {"rate": 0.5}, iterations=2)
    definition = json.loads((tmp_path / "sweep.json").read_text())
    assert definition["definition"]["model"] == "tests.experiments.toy_model:ToyModel"
    assert definition["definition"]["parameters"] == {"rate": [0.5]}
    assert {"seqq", "mesa", "numpy", "pandas", "pyarrow", "python"} <= set(definition["versions"])
    records = sorted((tmp_path / "runs").glob("*.json"))
    assert len(records) == 2
    for path in records:
        record = json.loads(path.read_text())
        assert record["status"] == "ok" and record["run_id"] == path.stem
        assert record["parts"] == {
            "steps": f"steps/{path.stem}.parquet",
            "trials": f"trials/{path.stem}.parquet",
        }
        assert record["wall_seconds"] >= 0 and record["error_type"] is None


def test_load_results_of_a_missing_folder(tmp_path: Path) -> None:
    with pytest.raises(FileNotFoundError, match=r"nowhere.*does not exist"):
        load_results(tmp_path / "nowhere")


# --- executors --------------------------------------------------------------------------


def test_threads_give_the_same_results_as_serial(tmp_path: Path) -> None:
    sweep(tmp_path / "serial")
    with ThreadPoolExecutor(2) as pool:
        sweep(tmp_path / "threads", executor=pool)
    assert_same_results(load_results(tmp_path / "serial"), load_results(tmp_path / "threads"))


@pytest.mark.slow
def test_processes_give_the_same_results_as_serial(tmp_path: Path) -> None:
    sweep(tmp_path / "serial")
    sweep(tmp_path / "default", number_processes=2)
    with ProcessPoolExecutor(2, mp_context=get_context("spawn")) as pool:
        sweep(tmp_path / "pool", executor=pool)
    serial = load_results(tmp_path / "serial")
    assert_same_results(serial, load_results(tmp_path / "default"))
    assert_same_results(serial, load_results(tmp_path / "pool"))
    assert load_results(tmp_path / "pool").runs["pid"].nunique() >= 1


@pytest.mark.slow
def test_dask_local_cluster_gives_the_same_results_as_serial(tmp_path: Path) -> None:
    pytest.importorskip("distributed", reason="the dask extra is not installed")
    from seqq.experiments.batch import dask_executor

    sweep(tmp_path / "serial")
    with dask_executor(n_workers=2) as executor:
        sweep(tmp_path / "dask", executor=executor)
    dask = load_results(tmp_path / "dask")
    assert_same_results(load_results(tmp_path / "serial"), dask)
    assert os.getpid() not in set(dask.runs["pid"])


# --- failures ---------------------------------------------------------------------------


def test_a_failing_run_is_recorded_and_the_others_complete(tmp_path: Path) -> None:
    summary = sweep(tmp_path, {"rate": 0.0, "fail_at": [None, 3]}, max_steps=5)
    assert (summary.total, summary.done, summary.failed) == (4, 2, 2)
    assert "2 failed" in str(summary) and "failures listed in" in str(summary)
    steps, _, runs = load_results(tmp_path)
    failed = runs[runs["status"] == "failed"]
    assert str(summary).endswith(
        f"; the first: {summary.first_failure}"
    ) and summary.first_failure in {
        f"{run_id}: RuntimeError: toy failure at step 3" for run_id in failed["run_id"]
    }
    assert failed["fail_at"].tolist() == [3, 3]
    for _, row in failed.iterrows():
        assert row["error_type"] == "RuntimeError"
        assert row["error_message"] == "toy failure at step 3"
        assert "Traceback" in row["traceback"] and "toy_model.py" in row["traceback"]
        assert (
            row["steps_run"] == 3
            and not (tmp_path / "steps" / f"{row['run_id']}.parquet").exists()
        )
    assert set(steps["run_id"]) == set(runs.loc[runs["status"] == "ok", "run_id"])
    assert steps.groupby("run_id")["step"].max().tolist() == [5, 5]

    again = sweep(tmp_path, {"rate": 0.0, "fail_at": [None, 3]}, max_steps=5)
    assert (again.skipped, again.done, again.failed) == (2, 2, 2)


def test_a_model_that_does_not_collect_the_mesa_way_fails_clearly(
    tmp_path: Path,
) -> None:
    class NoInitCollect(ToyModel):
        def __init__(self, **kwargs) -> None:
            super().__init__(**kwargs)
            self.datacollector.model_vars = {k: [] for k in self.datacollector.model_vars}

    with ThreadPoolExecutor(1) as pool:  # a local class cannot cross processes
        run_sweep(
            NoInitCollect, {"rate": 0.5}, out=tmp_path, executor=pool, display_progress=False
        )
    run = load_results(tmp_path).runs.iloc[0]
    assert run["status"] == "failed"
    assert "one datacollector.collect(self) at the end of __init__" in run["error_message"]


@pytest.mark.slow
def test_a_dead_worker_aborts_clearly_and_keeps_finished_runs(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    params = {"rate": 0.0, "crash_at": [None, 3]}
    monkeypatch.setenv(CRASH_ENV, "1")
    # One worker runs the runs in order: the first finishes, the second kills it.
    with (
        ProcessPoolExecutor(1, mp_context=get_context("spawn")) as pool,
        pytest.raises(SweepAbortedError, match=r"BrokenProcessPool.*resume") as info,
    ):
        sweep(tmp_path / "broken", params, max_steps=5, executor=pool)
    summary = info.value.summary
    assert summary.done == 1 and summary.failed >= 1
    runs = load_results(tmp_path / "broken").runs
    assert set(runs.loc[runs["status"] == "failed", "error_type"]) == {"BrokenProcessPool"}

    monkeypatch.delenv(CRASH_ENV)
    resumed = sweep(tmp_path / "broken", params, max_steps=5)
    assert (resumed.skipped, resumed.done, resumed.failed) == (1, 4, 0)
    sweep(tmp_path / "whole", params, max_steps=5)
    assert_same_results(load_results(tmp_path / "whole"), load_results(tmp_path / "broken"))


class BreaksAfter(ThreadPoolExecutor):
    """An executor whose submit() raises BrokenProcessPool from its n-th call on, as a process
    pool does when a worker died between two waits of the driver."""

    def __init__(self, n: int) -> None:
        super().__init__(1)
        self.left = n

    def submit(self, fn, /, *args, **kwargs):
        from concurrent.futures.process import BrokenProcessPool

        if self.left == 0:
            raise BrokenProcessPool("a worker died (simulated)")
        self.left -= 1
        return super().submit(fn, *args, **kwargs)


def test_an_executor_that_breaks_at_submit_aborts_clearly(tmp_path: Path) -> None:
    params = {"rate": [0.0, 0.5], "crash_at": None}
    with BreaksAfter(2) as pool, pytest.raises(SweepAbortedError, match=r"resume") as info:
        sweep(tmp_path, params, max_steps=5, executor=pool)
    assert info.value.summary.done == 2  # the two submitted runs finished and were kept
    resumed = sweep(tmp_path, params, max_steps=5)
    assert (resumed.skipped, resumed.failed) == (2, 0)
    assert resumed.done == resumed.total


# --- resume -----------------------------------------------------------------------------


def test_resume_skips_finished_runs_and_redoes_missing_ones(tmp_path: Path) -> None:
    sweep(tmp_path)
    before = load_results(tmp_path)
    lost = before.runs["run_id"].iloc[3]
    (tmp_path / "runs" / f"{lost}.json").unlink()  # killed after its parts, before its record
    (tmp_path / "trials" / ".half.parquet.x.tmp").write_bytes(b"PAR1 half")
    interrupted = load_results(tmp_path)
    assert lost not in set(interrupted.steps["run_id"]) | set(interrupted.runs["run_id"])

    summary = sweep(tmp_path, display_progress=True)
    assert (summary.total, summary.skipped, summary.done, summary.failed) == (8, 7, 8, 0)
    assert not list(tmp_path.rglob("*.tmp"))
    assert_same_results(before, load_results(tmp_path))


@pytest.mark.parametrize("serial", [32, 2], ids=["footers-read-in-turn", "in-threads"])
def test_a_damaged_run_is_left_out_with_a_warning_and_redone_by_a_resume(
    tmp_path: Path, caplog: pytest.LogCaptureFixture, monkeypatch, serial: int
) -> None:
    import seqq.experiments.batch.store

    monkeypatch.setattr(seqq.experiments.batch.store, "_SERIAL_FOOTERS", serial)
    sweep(tmp_path)
    before = load_results(tmp_path)
    ids = before.runs["run_id"].tolist()
    (tmp_path / "steps" / f"{ids[1]}.parquet").write_bytes(b"PAR1 cut short")  # bit rot
    (tmp_path / "trials" / f"{ids[2]}.parquet").unlink()  # deleted by hand, and
    (tmp_path / "steps" / f"{ids[2]}.parquet").unlink()  # the same run's other part too
    (tmp_path / "runs" / f"{ids[5]}.json").write_text('{"run_id": "r')  # cut short
    with caplog.at_level("WARNING", logger="seqq"):
        damaged = load_results(tmp_path)
    (message,) = [r.getMessage() for r in caplog.records]
    assert message == (
        f"seqq: runs of {tmp_path} left out: 1 whose record cannot be read (runs/{ids[5]}.json)"
        f" and 2 whose data is missing or damaged (steps/{ids[1]}.parquet, "
        f"steps/{ids[2]}.parquet, trials/{ids[2]}.parquet); running the sweep again into this "
        "folder redoes them"
    )
    assert set(damaged.finished) == set(ids) - {ids[1], ids[2], ids[5]}
    assert set(damaged.steps["run_id"]) == set(damaged.finished)
    caplog.clear()
    summary = sweep(tmp_path)
    assert (summary.skipped, summary.done, summary.failed) == (5, 8, 0)
    with caplog.at_level("WARNING", logger="seqq"):
        assert_same_results(before, load_results(tmp_path))
    assert not caplog.records


def test_a_damaged_sweep_file_is_named_in_one_line(tmp_path: Path) -> None:
    sweep(tmp_path)
    (tmp_path / "sweep.json").write_text('{"format": ')
    message = rf"^{tmp_path / 'sweep.json'} cannot be read \(Expecting value"
    with pytest.raises(ValueError, match=message):
        load_results(tmp_path)
    with pytest.raises(ValueError, match=message):
        sweep(tmp_path)


def test_reordered_values_are_the_same_sweep(tmp_path: Path) -> None:
    sweep(tmp_path)
    summary = sweep(tmp_path, {"label": ["b", "a"], "rate": [0.6, 0.3]})
    assert summary.skipped == summary.total == 8


def test_a_different_sweep_in_the_same_folder_is_refused(tmp_path: Path) -> None:
    sweep(tmp_path)
    with pytest.raises(ValueError, match=r"max_steps: 40 in the folder, 20 now.*new folder"):
        sweep(tmp_path, max_steps=20)
    with pytest.raises(ValueError, match=r"parameter 'rate': \[0.3, 0.6\] in the folder"):
        sweep(tmp_path, {"rate": [0.3], "label": ["a", "b"]})


@pytest.mark.slow
def test_killed_driver_resumes_without_loss_or_duplicates(tmp_path: Path) -> None:
    params = {"rate": [0.2, 0.4], "n_trials": 2, "sleep": 0.03}
    settings = {"iterations": 6, "max_steps": 8}
    script = tmp_path / "driver.py"
    script.write_text(
        textwrap.dedent(
            f"""
            import sys
            from seqq.experiments.batch import run_sweep
            from tests.experiments.toy_model import ToyModel

            if __name__ == "__main__":
                run_sweep(ToyModel, {params!r}, out=sys.argv[1], number_processes=2,
                          display_progress=False, **{settings!r})
            """
        )
    )
    out = tmp_path / "killed"
    env = os.environ | {
        "PYTHONPATH": os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")])
    }
    driver = subprocess.Popen(
        [sys.executable, str(script), str(out)], env=env, start_new_session=True
    )
    try:
        deadline = time.monotonic() + 60
        while len(list((out / "runs").glob("*.json"))) < 3:
            assert driver.poll() is None, "the driver ended before it could be killed"
            assert time.monotonic() < deadline, "the driver finished no run in time"
            time.sleep(0.01)
    finally:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(driver.pid, signal.SIGKILL)  # the driver and its workers
        driver.wait()

    for path in out.rglob("*"):
        if path.is_dir():
            continue
        if path.suffix == ".parquet":
            pq.read_table(path)
        elif path.suffix == ".json":
            json.loads(path.read_text())
        else:
            assert path.name.startswith(".") and path.name.endswith(".tmp"), path
    done_before = len(load_results(out).runs)
    assert 3 <= done_before < 12

    summary = run_sweep(
        ToyModel, params, out=out, number_processes=1, display_progress=False, **settings
    )
    assert (summary.skipped, summary.done, summary.failed) == (done_before, 12, 0)
    resumed = load_results(out)
    assert resumed.runs["run_id"].is_unique and len(resumed.runs) == 12
    assert not resumed.steps.duplicated(["run_id", "step"]).any()
    run_sweep(
        ToyModel,
        params,
        out=tmp_path / "whole",
        number_processes=1,
        display_progress=False,
        **settings,
    )
    assert_same_results(load_results(tmp_path / "whole"), resumed)


# --- validation before any run ----------------------------------------------------------


@pytest.mark.parametrize(
    ("parameters", "kwargs", "error", "match"),
    [
        (
            {"speed": 1},
            {},
            TypeError,
            r"unknown parameter 'speed' for ToyModel; known parameters: rate, n_trials",
        ),
        (
            {"rate": [0.5, 2]},
            {},
            ValueError,
            r"rate must be a number in \[0, 1\], actual value: 2.0",
        ),
        (
            {"n_trials": 1.5},
            {},
            TypeError,
            r"n_trials must be an integer in \[1, inf., actual value: 1.5",
        ),
        ({"label": "c"}, {}, ValueError, r"label must be one of 'a', 'b', actual value: 'c'"),
        ({"rate": []}, {}, ValueError, r"parameter 'rate' is an empty iterable"),
        ({"rate": [0.5, 0.5]}, {}, ValueError, r"lists the value 0.5 twice"),
        (
            {"seed": [-1]},
            {},
            ValueError,
            r"seed must be an integer in \[0, 9223372036854775807\], actual value: -1",
        ),
        ({"seed": 1.5}, {}, TypeError, r"seed must be an integer"),
        ({"replicate": 1}, {}, ValueError, r"parameter name 'replicate' is reserved"),
        (
            {},
            {"iterations": 0},
            ValueError,
            r"iterations must be an integer in \[1, inf., actual value: 0",
        ),
        (
            {},
            {"max_steps": 1.5},
            TypeError,
            r"max_steps must be an integer in \[1, inf., actual value: 1.5",
        ),
        (
            {},
            {"data_collection_period": 0},
            ValueError,
            r"data_collection_period must be an integer in \[1, inf., actual value: 0",
        ),
        (
            {},
            {"seed_mode": "both"},
            ValueError,
            r"seed_mode must be one of 'paired', 'independent', actual value: 'both'",
        ),
        (
            {},
            {"base_seed": -3},
            ValueError,
            r"base_seed must be an integer in \[0, 9223372036854775807\], actual value: -3",
        ),
        (
            {},
            {"number_processes": 0},
            ValueError,
            r"number_processes must be an integer in \[1, inf., or None, actual value: 0",
        ),
        (
            {},
            {"executor": "pool", "number_processes": None},
            TypeError,
            r"executor must be a concurrent.futures.Executor",
        ),
    ],
)
def test_bad_arguments_are_refused_before_any_run(
    tmp_path: Path, parameters: dict, kwargs: dict, error: type, match: str
) -> None:
    arguments = {"out": tmp_path / "out", "display_progress": False} | kwargs
    with pytest.raises(error, match=match):
        run_sweep(ToyModel, {"rate": 0.5} | parameters, **arguments)
    assert not (tmp_path / "out").exists()


def test_executor_and_number_processes_together_are_refused(tmp_path: Path) -> None:
    with ThreadPoolExecutor(1) as pool, pytest.raises(ValueError, match="not both"):
        run_sweep(ToyModel, {}, out=tmp_path, executor=pool, number_processes=2)


def test_strings_and_scalars_are_single_values(tmp_path: Path) -> None:
    assert len(list(plan_runs(ToyModel, {"label": "ab"[0], "rate": 0.5}))) == 1
    assert len(list(plan_runs(ToyModel, {"label": ("a", "b"), "rate": range(0, 2)}))) == 4


@pytest.mark.parametrize("batch_rows", [1, 25, 10**9])
def test_batched_map_gives_the_runs_whole_and_the_same_result(
    tmp_path: Path, batch_rows: int
) -> None:
    sweep(tmp_path)
    scan = load_results(tmp_path)
    whole = scan.read("steps", columns=["run_id", "step", "draw"])

    def means(rows: pd.DataFrame) -> pd.DataFrame:
        return rows.groupby("run_id")[["draw"]].mean().reset_index()

    one_by_one = pd.concat(scan.map(means, columns=["run_id", "draw"]), ignore_index=True)
    frames = scan.map(lambda rows: rows, columns=["run_id", "step", "draw"], batch_rows=batch_rows)
    assert len(frames) == {1: 8, 25: len(frames), 10**9: 1}[batch_rows]
    pd.testing.assert_frame_equal(pd.concat(frames, ignore_index=True), whole)
    counts = whole["run_id"].value_counts().to_dict()
    for frame in frames:  # whole runs only: each run's rows are in one frame
        assert all(counts[r] == n for r, n in frame["run_id"].value_counts().items())
    batched = scan.map(means, columns=["run_id", "draw"], batch_rows=batch_rows)
    pd.testing.assert_frame_equal(pd.concat(batched, ignore_index=True), one_by_one)


INTERRUPTED_SWEEP = """
model = "models.foraging:ForagingModel"
replicates = 40
max_steps = 2000
[fixed]
n_trials = 5
max_trial_steps = 300
[sweep]
algorithm = ["conventional", "improved"]
"""


@pytest.mark.slow
def test_ctrl_c_on_a_parallel_sweep_stops_it_at_once_and_the_same_command_resumes(
    tmp_path: Path,
) -> None:
    import os
    import signal
    import subprocess
    import sys

    spec = tmp_path / "long.toml"
    spec.write_text(INTERRUPTED_SWEEP)
    out = tmp_path / "long"
    command = [sys.executable, "-m", "seqq", "sweep", str(spec), "--out", str(out)]
    command += ["--processes", "2", "--no-progress"]
    # Ctrl-C goes to the terminal's whole process group: the command and its workers
    sweep = subprocess.Popen(
        command, stderr=subprocess.PIPE, text=True, start_new_session=True,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),  # as from a terminal
    )  # fmt: skip
    deadline = time.monotonic() + 240
    while not list((out / "runs").glob("*")) and time.monotonic() < deadline:
        time.sleep(0.2)
    time.sleep(1.0)
    os.killpg(sweep.pid, signal.SIGINT)
    _, err = sweep.communicate(timeout=60)
    assert sweep.returncode == 130
    assert "seqq sweep: interrupted; the finished runs are saved" in err
    assert "Traceback" not in err, err
    deadline = time.monotonic() + 20  # no worker left behind (the group empties)
    with pytest.raises(ProcessLookupError):
        while time.monotonic() < deadline:
            os.killpg(sweep.pid, 0)
            time.sleep(0.2)
    kept = len(load_results(out).runs)
    assert 0 < kept < 80
    done = subprocess.run(command[:-1], capture_output=True, text=True, timeout=600)  # a log
    assert done.returncode == 0, done.stderr
    assert f"80 runs, 80 ok ({kept} resumed)" in done.stdout + done.stderr


def _interrupt_handler() -> str:
    import signal

    return str(signal.getsignal(signal.SIGINT))


def test_the_local_workers_leave_ctrl_c_to_the_sweep() -> None:
    import signal

    from seqq.experiments.batch.run import local_processes

    with local_processes(1) as pool:
        assert pool.submit(_interrupt_handler).result(timeout=120) == str(signal.SIG_IGN)
