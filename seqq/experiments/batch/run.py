"""Running a sweep: one run in a worker, the driver that hands runs to an executor, Dask.

:func:`run_sweep` is the entry point; docs/sweeps.md is the user guide.
"""

from __future__ import annotations

import itertools
import json
import math
import multiprocessing
import os
import signal
import socket
import time
import traceback
from collections.abc import Callable, Iterable, Iterator, Mapping
from concurrent.futures import (
    FIRST_COMPLETED,
    BrokenExecutor,
    Executor,
    Future,
    ProcessPoolExecutor,
    wait,
)
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from seqq.experiments.batch.plan import (
    RunSpec,
    _canonical,
    _check_cases,
    _check_grid,
    _check_settings,
    _iter_runs,
    check_combinations,
)
from seqq.experiments.batch.store import (
    _TABLE_NAME,
    AGENTS,
    RUNS,
    STEPS,
    _class_path,
    _finished_runs,
    _now,
    _Outcome,
    _parquet_bytes,
    _prepare_folder,
    _run_head,
    _store,
)
from seqq.lifetime import release_model
from seqq.params import Param, check_value

__all__ = [
    "MissingExtraError",
    "SweepAbortedError",
    "SweepSummary",
    "dask_executor",
    "local_processes",
    "run_sweep",
]


# --------------------------------------------------------------------------------------
# The worker: one run, in whatever process the executor chose


@dataclass(frozen=True)
class _Task:
    model_cls: type
    run: RunSpec
    max_steps: int
    data_collection_period: int
    collect_agents: bool


def _error(exc: BaseException) -> dict[str, str]:
    return {
        "error_type": type(exc).__qualname__,
        "error_message": str(exc),
        "traceback": "".join(traceback.format_exception(exc)),
    }


def _record(run: RunSpec, status: str, **fields: Any) -> dict[str, Any]:
    base = {
        "run_id": run.run_id,
        "status": status,
        "replicate": run.replicate,
        "seed": run.seed,
        "params": run.params,
        "started": None,
        "finished": None,
        "wall_seconds": None,
        "steps_run": None,
        "running": None,
        "error_type": None,
        "error_message": None,
        "traceback": None,
        "host": socket.gethostname(),
        "pid": os.getpid(),
        "parts": {},
    }
    base.update(fields)
    return base


def _run_task(task: _Task) -> _Outcome:
    """Run one model to its end and return its record and its tables as Parquet bytes.

    Module level and with picklable arguments only, so that any executor can ship it.
    An exception in the model is caught here and becomes a failed record.
    """
    started, t0 = _now(), time.perf_counter()
    model = None
    parts: dict[str, bytes] = {}
    try:
        model = task.model_cls(**task.run.model_kwargs, seed=task.run.seed)
        advance = getattr(model, "advance", None)
        if callable(advance):  # a model that can run many steps per call (the fast engine)
            advance(task.max_steps)
        else:
            while model.running and model.steps < task.max_steps:
                model.step()
        tables = _tables(model, task)
        head = _run_head(task.run, tables)
        for name, frame in tables.items():
            parts[name] = _parquet_bytes(head, frame)
        status, error = "ok", {}
    except Exception as exc:  # any failure of a run is data, not a crash
        parts, status, error = {}, "failed", _error(exc)
    finally:
        # a worker runs many models: Mesa 3.3 would keep every one of them (seqq.lifetime)
        if model is not None:
            release_model(model)
    return _Outcome(
        _record(
            task.run,
            status,
            started=started,
            finished=_now(),
            wall_seconds=time.perf_counter() - t0,
            steps_run=None if model is None else int(model.steps),
            running=None if model is None else bool(model.running),
            **error,
        ),
        parts,
    )


def _tables(model: Any, task: _Task) -> dict[str, pd.DataFrame]:
    """Read the model's DataCollector into one frame per output table."""
    dc = getattr(model, "datacollector", None)
    if dc is None:
        return {}
    frames: dict[str, pd.DataFrame] = {}
    steps: list[int] = []
    # here, not at the top: reading a sweep's results (the report) imports no Mesa
    from seqq.mesa_compat import reporter_columns

    reported = reporter_columns(dc)
    if reported:
        n = len(next(iter(reported.values())))
        if n != model.steps + 1:
            raise ValueError(
                f"the model collected {n} rows in {model.steps} steps; run_sweep expects "
                "one datacollector.collect(self) at the end of __init__ and one at the "
                "end of each step()"
            )
        # Unlike mesa.batch_run (mesa#2514), the last collected row is always kept.
        steps = sorted(set(range(0, n, task.data_collection_period)) | {n - 1})
        frames[STEPS] = pd.DataFrame(
            {"step": steps} | {name: _column(col, steps, n) for name, col in reported.items()}
        )
    for name, columns in dc.tables.items():
        if not _TABLE_NAME.match(name) or name in (STEPS, RUNS, AGENTS):
            raise ValueError(
                f"DataCollector table name {name!r} cannot name a folder of the sweep; "
                f"use letters, digits and _ and avoid {STEPS!r}, {RUNS!r}, {AGENTS!r}"
            )
        # An empty column gets no type (Arrow's null), which merges with any other run's.
        frame = pd.DataFrame(
            {c: v if len(v) else pd.Series([], dtype=object) for c, v in columns.items()}
        )
        frame.insert(0, "row", range(len(frame)))
        frames[name] = frame
    if task.collect_agents and dc.agent_reporters:
        agents = dc.get_agent_vars_dataframe().reset_index()
        agents = agents.rename(columns={"Step": "step", "AgentID": "agent_id"})
        frames[AGENTS] = agents[agents["step"].isin(steps)].reset_index(drop=True)
    return frames


def _column(values: list[Any], rows: list[int], n: int) -> Any:
    """``values[i] for i in rows``: a numeric column as a numpy array, anything else a list.

    pandas takes in an array several times faster than a list; a column of other values stays
    a list, which pandas infers as it always did.
    """
    array = np.asarray(values)
    if array.dtype.kind not in "biuf":
        return [values[i] for i in rows]
    return array if len(rows) == n else array[rows]


# --------------------------------------------------------------------------------------
# The driver


@dataclass(frozen=True)
class SweepSummary:
    """What a call to :func:`run_sweep` did.

    Attributes:
        total: Runs in the sweep.
        done: Runs finished ok in the folder now, including the resumed ones.
        skipped: Runs finished ok by an earlier call and not run again.
        failed: Runs that failed in this call; their records are in ``out/runs``.
        elapsed: Wall seconds of this call.
        out: The sweep folder.
        first_failure: The first failed run of this call, ``"<run_id>: <Error>: <message>"``
            in one line, or None.
        cut: Runs of this call that ``max_steps`` stopped while their model still ran
            (trials still to run): their results count only the trials they finished.
        max_steps: The sweep's ``max_steps``.
    """

    total: int
    done: int
    skipped: int
    failed: int
    elapsed: float
    out: Path
    first_failure: str | None = None
    cut: int = 0
    max_steps: int | None = None

    @property
    def not_run(self) -> int:
        """Runs neither done nor failed, non-zero only after a :class:`SweepAbortedError`."""
        return self.total - self.done - self.failed

    def __str__(self) -> str:
        text = (
            f"sweep: {self.total} runs, {self.done} ok ({self.skipped} resumed), "
            f"{self.failed} failed"
        )
        if self.not_run:
            text += f", {self.not_run} not run"
        text += f", {self.elapsed:.1f} s -> {self.out}"
        if self.cut:
            text += (
                f"; warning: {self.cut} of the runs stopped at max_steps ({self.max_steps}) "
                "with trials still to run: raise max_steps"
            )
        if self.failed:
            text += f"; failures listed in {self.out / RUNS}"
        if self.first_failure:
            text += f"; the first: {self.first_failure}"
        return text


class SweepAbortedError(RuntimeError):
    """The executor broke (a worker process died); finished runs are saved.

    Attributes:
        summary: The :class:`SweepSummary` up to the break.
    """

    def __init__(self, message: str, summary: SweepSummary) -> None:
        super().__init__(message)
        self.summary = summary


class _BrokenError(Exception):
    """Raised inside the driver loop when the executor breaks."""

    def __init__(self, cause: BaseException) -> None:
        super().__init__(str(cause))
        self.cause = cause


#: How much of the first failure's error the summary line shows.
_FAILURE_CHARS = 300


class _Progress:
    """Counts and the progress bar; the driver keeps nothing else about the runs."""

    def __init__(
        self, out: Path, total: int, skipped: int, display: bool, max_steps: int | None = None
    ) -> None:
        from tqdm.auto import tqdm

        self.out, self.total, self.skipped, self.max_steps = out, total, skipped, max_steps
        self.ok = self.failed = self.cut = 0
        self.first_failure: str | None = None
        self.t0 = time.perf_counter()
        self.bar = tqdm(
            total=total, initial=skipped, disable=not display, unit="run", desc="sweep"
        )
        self.bar.set_postfix(failed=0)

    def add(self, outcome: _Outcome) -> None:
        _store(self.out, outcome)
        if outcome.record["status"] == "ok":
            self.ok += 1
            self.cut += bool(outcome.record.get("running"))
        else:
            self.failed += 1
            if self.first_failure is None:
                r = outcome.record
                error = " ".join(f"{r.get('error_type')}: {r.get('error_message')}".split())
                if len(error) > _FAILURE_CHARS:
                    error = error[: _FAILURE_CHARS - 3] + "..."
                self.first_failure = f"{r['run_id']}: {error}"
            self.bar.set_postfix(failed=self.failed, refresh=False)
        self.bar.update(1)

    def summary(self) -> SweepSummary:
        self.bar.close()
        return SweepSummary(
            total=self.total,
            done=self.skipped + self.ok,
            skipped=self.skipped,
            failed=self.failed,
            elapsed=time.perf_counter() - self.t0,
            out=self.out,
            first_failure=self.first_failure,
            cut=self.cut,
            max_steps=self.max_steps,
        )


def run_sweep(
    model_cls: type,
    parameters: Mapping[str, Any],
    *,
    iterations: int = 1,
    max_steps: int = 1000,
    data_collection_period: int = 1,
    out: str | os.PathLike[str],
    executor: Executor | None = None,
    number_processes: int | None = None,
    base_seed: int = 0,
    seed_mode: str = "paired",
    collect_agents: bool = False,
    display_progress: bool = True,
    cases: Iterable[Mapping[str, Any]] | None = None,
    design: Mapping[str, Any] | None = None,
) -> SweepSummary:
    """Run a model over a grid of parameters, streaming every run's data to ``out``.

    Each run builds ``model_cls(**params, seed=seed)`` and calls ``model.step()`` while
    ``model.running`` and ``model.steps < max_steps``: ``max_steps`` is the number of
    steps (``mesa.batch_run`` takes ``max_steps + 1``). The model must keep a
    ``datacollector`` that collects once at the end of ``__init__`` and once per step.

    Args:
        model_cls: The model class. When it declares ``PARAMETERS`` (name to
            :class:`~seqq.params.Param`), every name and value is checked against it
            before any run starts.
        parameters: Name to a single value or a non-empty iterable of values (a string
            is a single value); the sweep runs the product. A ``seed`` entry gives the
            seeds itself: replicate 0 uses each as given, replicate r > 0 derives one
            from it.
        iterations: Replicates of each combination, each with its own seed.
        max_steps: Most steps a run takes.
        data_collection_period: Keep steps 0, p, 2p, ... of the model reporters; the last
            collected step is always kept too.
        out: The sweep folder. Running the same sweep into it again resumes it.
        executor: Any :class:`concurrent.futures.Executor` (processes, threads, a Dask
            ``Client.get_executor()``); None for the default below.
        number_processes: Without ``executor``: local worker processes, None for one per
            CPU, 1 to run serially in this process.
        base_seed: The seed that all derived seeds come from.
        seed_mode: ``"paired"`` (default): a run's seed depends on
            ``(base_seed, replicate)`` only, so every combination of replicate r shares
            it (common random numbers for paired comparisons). ``"independent"``: the
            seed also depends on the parameter values.
        collect_agents: Also write the agent reporters, as the ``agents`` table, at the
            kept steps. Off by default: agent data grow with agents times steps.
        display_progress: Show a progress bar and print the summary line.
        cases: Parameter sets that vary together, each a mapping of name to one value, all
            with the same names (none of them in ``parameters``); the sweep runs every
            combination of ``parameters`` with every case. For example a team size with
            its arena: ``[{"n_predators": 10, "width": 7.07}, {"n_predators": 40,
            "width": 14.1}]``. None (default): the grid alone.
        design: What drew the cases (a sampling design: its settings and points, JSON
            values), kept in ``sweep.json``'s definition as ``design`` for the analysis; a
            resume must give the same. None (default): nothing is kept.

    Returns:
        The :class:`SweepSummary`.

    Raises:
        TypeError, ValueError: For a bad argument, before any run starts; ValueError also
            when ``out`` holds a different sweep.
        SweepAbortedError: When the executor breaks; the finished runs are saved.
    """
    settings = _check_settings(
        iterations=iterations,
        max_steps=max_steps,
        data_collection_period=data_collection_period,
        base_seed=base_seed,
        seed_mode=seed_mode,
        collect_agents=collect_agents,
        number_processes=number_processes,
    )
    if not isinstance(model_cls, type):
        raise TypeError(f"model_cls must be a class, actual value: {model_cls!r}")
    if executor is not None and number_processes is not None:
        raise ValueError("give executor or number_processes, not both")
    if executor is not None and not isinstance(executor, Executor):
        raise TypeError(
            f"executor must be a concurrent.futures.Executor, actual value: {executor!r}"
        )
    grid = _check_grid(model_cls, parameters)
    checked_cases = _check_cases(model_cls, cases, grid)
    check_combinations(model_cls, grid, checked_cases)
    if design is not None and not isinstance(design, Mapping):
        raise TypeError(f"design must be a mapping (JSON values), actual value: {design!r}")
    out = Path(out)
    settings.pop("number_processes")
    # Through JSON, so that it compares equal to what sweep.json gives back; a sweep
    # without cases keeps the definition it always had
    definition = json.loads(
        _canonical(
            {"model": _class_path(model_cls), "parameters": grid}
            | ({"cases": checked_cases} if cases is not None else {})
            | ({"design": dict(design)} if design is not None else {})
            | settings
        )
    )
    _prepare_folder(out, definition)

    def runs() -> Iterator[RunSpec]:
        return _iter_runs(
            grid,
            settings["iterations"],
            settings["base_seed"],
            settings["seed_mode"],
            checked_cases,
        )

    finished = _finished_runs(out)
    total = math.prod(len(v) for v in grid.values()) * len(checked_cases) * iterations
    skipped = sum(run.run_id in finished for run in runs()) if finished else 0
    tasks = (
        _Task(model_cls, run, max_steps, data_collection_period, settings["collect_agents"])
        for run in runs()
        if run.run_id not in finished
    )
    progress = _Progress(out, total, skipped, display_progress, max_steps)
    try:
        _execute(tasks, total - skipped, executor, number_processes, progress.add)
    except _BrokenError as exc:
        summary = progress.summary()
        raise SweepAbortedError(
            f"the executor broke ({type(exc.cause).__name__}: {exc.cause}); a worker "
            "process probably died (killed, out of memory or crashed). The finished "
            "runs are saved and the runs in flight are recorded as failed; run the "
            f"same sweep into the same folder to resume. {summary}",
            summary,
        ) from exc.cause
    except BaseException:
        progress.bar.close()
        raise
    summary = progress.summary()
    if display_progress:
        print(summary, flush=True)
    return summary


def _execute(
    tasks: Iterator[_Task],
    todo: int,
    executor: Executor | None,
    number_processes: int | None,
    handle: Callable[[_Outcome], None],
) -> None:
    if todo == 0:
        return
    if executor is None and number_processes == 1:
        for task in tasks:
            handle(_run_task(task))
        return
    if executor is not None:
        _drain(executor, tasks, _executor_width(executor), handle)
        return
    workers = min(number_processes or os.cpu_count() or 1, todo)
    with local_processes(workers) as pool:
        _drain(pool, tasks, workers, handle)


@contextmanager
def local_processes(workers: int) -> Iterator[ProcessPoolExecutor]:
    """``workers`` local worker processes, shut down on exit (at once on an error).

    Started with spawn, as ``import mesa`` does for the whole process anyway; explicit, so
    that results do not depend on the platform's default start method.

    The workers ignore Ctrl-C, which the terminal sends the whole process group: the parent
    alone handles it, cancels what has not started and stops the workers (a worker that took
    the signal itself printed a traceback, and the exit could wait on it for good).
    """
    pool = ProcessPoolExecutor(
        workers, mp_context=multiprocessing.get_context("spawn"), initializer=_ignore_interrupts
    )
    try:
        yield pool
    except BaseException:
        pool.shutdown(wait=False, cancel_futures=True)
        _stop_workers(pool)
        raise
    pool.shutdown(wait=True)


def _ignore_interrupts() -> None:
    """A worker's start: Ctrl-C is the parent's to handle (:func:`local_processes`)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _stop_workers(pool: ProcessPoolExecutor) -> None:
    """End the pool's worker processes now: their runs are lost, and a resume redoes them."""
    terminate = getattr(pool, "terminate_workers", None)  # Python 3.14
    if terminate is not None:
        terminate()
        return
    processes = list((getattr(pool, "_processes", None) or {}).values())  # CPython's
    for process in processes:
        process.terminate()
    for process in processes:
        process.join(5)


def _executor_width(executor: Executor) -> int:
    """Guess how many runs an executor works on at once."""
    width = getattr(executor, "_max_workers", None)
    client = getattr(executor, "_client", None)  # distributed's ClientExecutor
    if client is not None:
        try:
            width = sum(client.nthreads().values())
        except Exception:  # only a guess; fall back to the CPU count
            width = None
    return max(1, int(width or os.cpu_count() or 1))


def _drain(
    executor: Executor,
    tasks: Iterator[_Task],
    width: int,
    handle: Callable[[_Outcome], None],
) -> None:
    """Submit tasks with at most ``2 * width`` in flight; hand each outcome on."""
    limit = 2 * width
    pending: dict[Future[_Outcome], _Task] = {}
    try:
        while True:
            for task in itertools.islice(tasks, limit - len(pending)):
                try:
                    pending[executor.submit(_run_task, task)] = task
                except BrokenExecutor as exc:
                    # the executor broke between two waits: that task never started (a
                    # resume runs it); record the ones in flight, as below
                    _collect(wait(pending).done, pending, handle)
                    raise _BrokenError(exc) from exc
            if not pending:
                return
            done, _ = wait(pending, return_when=FIRST_COMPLETED)
            broken = _collect(done, pending, handle)
            if broken is not None:
                # Every future still in flight fails the same way; record them all.
                _collect(wait(pending).done, pending, handle)
                raise _BrokenError(broken)
    except BaseException:
        for future in pending:
            future.cancel()
        raise


def _collect(
    done: Iterable[Future[_Outcome]],
    pending: dict[Future[_Outcome], _Task],
    handle: Callable[[_Outcome], None],
) -> BaseException | None:
    """Handle finished futures; return the executor's break, if one shows."""
    broken = None
    for future in done:
        task = pending.pop(future)
        try:
            outcome = future.result()
        except Exception as exc:  # infrastructure failures become records
            if isinstance(exc, BrokenExecutor):
                broken = exc
            outcome = _Outcome(_record(task.run, "failed", **_error(exc)))
        handle(outcome)
    return broken


# --------------------------------------------------------------------------------------
# Dask


#: How long ``dask_executor`` tries to reach a scheduler before it gives up.
SCHEDULER_TIMEOUT = "10s"


class MissingExtraError(ImportError):
    """An optional dependency of seqq is not installed."""


@contextmanager
def dask_executor(
    scheduler: str | None = None, n_workers: int | None = None
) -> Iterator[Executor]:
    """Yield a Dask ``distributed`` executor for :func:`run_sweep`.

    Args:
        scheduler: Address of a running scheduler, e.g. ``"tcp://HOST:8786"``. Its
            workers must be able to import seqq and the model's module.
        n_workers: Without ``scheduler``: start a local cluster of this many worker
            processes (one thread each) on 127.0.0.1, closed on exit.

    Raises:
        MissingExtraError: When ``distributed`` is not installed
            (``pip install seqq[dask]``).
        ValueError: When both or neither of the arguments are given.
    """
    try:
        import distributed
    except ImportError as exc:
        raise MissingExtraError(
            'Dask executors need the dask extra: pip install "seqq[dask]"'
        ) from exc
    if (scheduler is None) == (n_workers is None):
        raise ValueError("give exactly one of scheduler and n_workers")
    if n_workers is not None:
        check_value(Param("n_workers", int, None, "", low=1), n_workers)
        with (
            distributed.LocalCluster(
                n_workers=n_workers,
                threads_per_worker=1,
                processes=True,
                host="127.0.0.1",
                dashboard_address=None,
            ) as cluster,
            distributed.Client(cluster) as client,
        ):
            yield client.get_executor(pure=False)
    else:  # 10 s to reach it (Dask's default, 30 s, is long to wait for a typo's error)
        with distributed.Client(scheduler, timeout=SCHEDULER_TIMEOUT) as client:
            yield client.get_executor(pure=False)
