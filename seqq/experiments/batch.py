"""Parameter sweeps that stream to disk, resume after a crash and run on any executor.

:func:`run_sweep` runs a Mesa model over the product of parameter values, like
``mesa.batch_run``, and keeps its argument names where they mean the same thing. It adds
what a long study needs: a distinct, reproducible seed for every replicate; results written
to disk as each run finishes (one Parquet part per table per run, plus a JSON record);
resuming an interrupted sweep; failed runs recorded with their traceback while the sweep
goes on; and any :class:`concurrent.futures.Executor`, from local processes to a Dask
cluster. :func:`load_results` reads a sweep folder back. docs/sweeps.md is the user guide.

Layout of a sweep folder ``OUT``::

    OUT/sweep.json              the sweep's definition and the package versions
    OUT/runs/<run_id>.json      one record per run, written last
    OUT/steps/<run_id>.parquet  the model reporters, one row per kept step
    OUT/<table>/<run_id>.parquet  each DataCollector table (e.g. ``trials``)
    OUT/agents/<run_id>.parquet the agent reporters, only with ``collect_agents=True``
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import multiprocessing
import os
import platform
import re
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
    ThreadPoolExecutor,
    wait,
)
from contextlib import contextmanager
from dataclasses import dataclass, field
from datetime import UTC, datetime
from importlib import metadata
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from seqq.atomic import atomic_write, is_temp_file
from seqq.params import Param, check_value

__all__ = [
    "MAX_SEED",
    "SEED_MODES",
    "SETTINGS",
    "MissingExtraError",
    "Results",
    "RunSpec",
    "SweepAbortedError",
    "SweepSummary",
    "dask_executor",
    "derive_seed",
    "load_results",
    "plan_runs",
    "run_sweep",
]

MAX_SEED = 2**63 - 1
"""Largest seed :func:`run_sweep` gives or accepts, so that seeds fit Parquet's int64."""

SEED_MODES = ("paired", "independent")

SETTINGS: dict[str, Param] = {
    "iterations": Param("iterations", int, 1, "replicates of each parameter combination", low=1),
    "max_steps": Param("max_steps", int, 1000, "most steps one run takes", low=1),
    "data_collection_period": Param(
        "data_collection_period",
        int,
        1,
        "keep every n-th collected row of the steps table; the last row is always kept",
        low=1,
    ),
    "base_seed": Param(
        "base_seed", int, 0, "the seed all run seeds derive from", low=0, high=MAX_SEED
    ),
    "seed_mode": Param(
        "seed_mode",
        str,
        "paired",
        "paired: replicate r has one seed for every combination; independent: per run",
        choices=SEED_MODES,
    ),
    "collect_agents": Param(
        "collect_agents", bool, False, "also write the agent reporters, as table agents"
    ),
    "number_processes": Param(
        "number_processes",
        int,
        None,
        "local worker processes; None for one per CPU, 1 for serial in this process",
        low=1,
        allow_none=True,
    ),
}
"""The sweep's own settings, declared once; the sweep file reuses them."""

SEED = Param("seed", int, None, "a run's seed, given in the parameters", low=0, high=MAX_SEED)

STEPS, AGENTS, RUNS = "steps", "agents", "runs"
_RUN_COLUMNS = ("run_id", "replicate", "seed")
_RESERVED_PARAMS = frozenset({"run_id", "replicate", "seed_given"})
_TABLE_NAME = re.compile(r"^[A-Za-z0-9_][A-Za-z0-9_.-]*$")
_TIMING_FIELDS = ("started", "finished", "wall_seconds", "host", "pid")
_FORMAT = 1


# --------------------------------------------------------------------------------------
# Planning: the grid, run ids and seeds


@dataclass(frozen=True)
class RunSpec:
    """One run of a sweep: a parameter combination and a replicate index.

    Attributes:
        run_id: Stable id, ``r<replicate>-<16 hex digits of sha256>``, the same on every
            machine; it names the run's files.
        replicate: Replicate index, ``0 .. iterations - 1``.
        seed: The seed handed to the model.
        params: The parameter values of this run, in canonical form (a ``seed`` given in
            the parameters is kept here as given).
    """

    run_id: str
    replicate: int
    seed: int
    params: dict[str, Any]

    @property
    def model_kwargs(self) -> dict[str, Any]:
        """The keyword arguments for the model, without the seed."""
        return {k: v for k, v in self.params.items() if k != "seed"}


def derive_seed(base_seed: int, replicate: int, key: int | None = None) -> int:
    """Derive a run's seed with :class:`numpy.random.SeedSequence`.

    Args:
        base_seed: The sweep's base seed (or a seed given in the parameters).
        replicate: The replicate index.
        key: A stable hash of the parameter combination, or None for a seed that depends
            on ``(base_seed, replicate)`` only.

    Returns:
        A non-negative int below ``2**63``.
    """
    spawn_key = (replicate,) if key is None else (replicate, key)
    state = np.random.SeedSequence(entropy=base_seed, spawn_key=spawn_key).generate_state(
        1, np.uint64
    )
    return int(state[0]) >> 1


def _canonical(obj: Any) -> str:
    return json.dumps(obj, sort_keys=True, separators=(",", ":"), allow_nan=False)


def _sha256(obj: Any) -> bytes:
    return hashlib.sha256(_canonical(obj).encode()).digest()


def _run_id(params: Mapping[str, Any], replicate: int) -> str:
    digest = _sha256({"params": params, "replicate": replicate}).hex()
    return f"r{replicate}-{digest[:16]}"


def _seed_for(params: Mapping[str, Any], replicate: int, base_seed: int, seed_mode: str) -> int:
    given = params.get("seed")
    if given is not None and replicate == 0:
        return given
    key = None
    if seed_mode == "independent":
        rest = {k: v for k, v in params.items() if k != "seed"}
        key = int.from_bytes(_sha256(rest)[:16], "big")
    return derive_seed(base_seed if given is None else given, replicate, key)


def _plain(name: str, value: Any) -> Any:
    """Return a parameter value as a JSON scalar, or say why it cannot be one."""
    if isinstance(value, np.generic):
        value = value.item()
    if value is not None and not isinstance(value, bool | int | float | str):
        raise TypeError(
            f"parameter {name!r} must take None, bool, int, float or str values, "
            f"actual value: {value!r}"
        )
    if isinstance(value, float) and not math.isfinite(value):
        raise ValueError(f"parameter {name!r} must be finite, actual value: {value!r}")
    return value


def _values(name: str, values: Any) -> list[Any]:
    """Expand one entry of ``parameters`` the way ``mesa.batch_run`` does."""
    if isinstance(values, str | bytes | Mapping) or not isinstance(values, Iterable):
        return [values]
    items = list(values)
    if not items:
        raise ValueError(f"parameter {name!r} is an empty iterable; give at least one value")
    return items


def _check_grid(model_cls: type, parameters: Mapping[str, Any]) -> dict[str, list[Any]]:
    """Check every parameter value once and return the grid's value lists."""
    if not isinstance(parameters, Mapping):
        raise TypeError(
            f"parameters must be a mapping of name to value(s), actual value: {parameters!r}"
        )
    table: Mapping[str, Param] | None = getattr(model_cls, "PARAMETERS", None)
    grid: dict[str, list[Any]] = {}
    for name, values in parameters.items():
        if not isinstance(name, str) or name in _RESERVED_PARAMS:
            raise ValueError(
                f"parameter name {name!r} is reserved by run_sweep "
                f"({', '.join(sorted(_RESERVED_PARAMS))})"
            )
        if name == "seed":
            param = SEED
        elif table is not None:
            if name not in table:
                raise TypeError(
                    f"unknown parameter {name!r} for {model_cls.__name__}; "
                    f"known parameters: {', '.join(table)}"
                )
            param = table[name]
        else:
            param = None
        checked = []
        for value in _values(name, values):
            if param is not None:
                value = check_value(param, value)
            value = _plain(name, value)
            if any(value == v and type(value) is type(v) for v in checked):
                raise ValueError(
                    f"parameter {name!r} lists the value {value!r} twice; "
                    "each combination must be a distinct run"
                )
            checked.append(value)
        grid[name] = checked
    return grid


def _iter_runs(
    grid: Mapping[str, list[Any]], iterations: int, base_seed: int, seed_mode: str
) -> Iterator[RunSpec]:
    names = list(grid)
    for replicate in range(iterations):
        for combo in itertools.product(*grid.values()):
            params = dict(zip(names, combo, strict=True))
            yield RunSpec(
                run_id=_run_id(params, replicate),
                replicate=replicate,
                seed=_seed_for(params, replicate, base_seed, seed_mode),
                params=params,
            )


def plan_runs(
    model_cls: type,
    parameters: Mapping[str, Any],
    *,
    iterations: int = 1,
    base_seed: int = 0,
    seed_mode: str = "paired",
) -> Iterator[RunSpec]:
    """List the runs of a sweep, with their ids and seeds, without running them.

    Takes the arguments of :func:`run_sweep` that decide the runs; validates them the same
    way. Replicate 0 of every combination comes first, then replicate 1, and so on.
    """
    settings = _check_settings(iterations=iterations, base_seed=base_seed, seed_mode=seed_mode)
    grid = _check_grid(model_cls, parameters)
    return _iter_runs(grid, *settings.values())


def _check_settings(**values: Any) -> dict[str, Any]:
    return {name: check_value(SETTINGS[name], v) for name, v in values.items()}


# --------------------------------------------------------------------------------------
# The worker: one run, in whatever process the executor chose


@dataclass(frozen=True)
class _Task:
    model_cls: type
    run: RunSpec
    max_steps: int
    data_collection_period: int
    collect_agents: bool


@dataclass(frozen=True)
class _Outcome:
    record: dict[str, Any]
    parts: dict[str, bytes] = field(default_factory=dict)


def _now() -> str:
    return datetime.now(UTC).isoformat(timespec="milliseconds")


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
        for name, frame in _tables(model, task).items():
            parts[name] = _parquet_bytes(_with_run_columns(frame, task.run, name))
        status, error = "ok", {}
    except Exception as exc:  # any failure of a run is data, not a crash
        parts, status, error = {}, "failed", _error(exc)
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
    if dc.model_vars:
        n = len(next(iter(dc.model_vars.values())))
        if n != model.steps + 1:
            raise ValueError(
                f"the model collected {n} rows in {model.steps} steps; run_sweep expects "
                "one datacollector.collect(self) at the end of __init__ and one at the "
                "end of each step()"
            )
        # Unlike mesa.batch_run (mesa#2514), the last collected row is always kept.
        steps = sorted(set(range(0, n, task.data_collection_period)) | {n - 1})
        frames[STEPS] = pd.DataFrame(
            {"step": steps} | {name: _column(col, steps, n) for name, col in dc.model_vars.items()}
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


def _with_run_columns(frame: pd.DataFrame, run: RunSpec, table: str) -> pd.DataFrame:
    added = {"run_id": run.run_id, "replicate": run.replicate, "seed": run.seed}
    # Sorted, so that parts written by calls that listed the parameters in another
    # order still line up.
    added |= dict(sorted(run.model_kwargs.items()))
    clash = sorted(set(added) & set(frame.columns))
    if clash:
        raise ValueError(
            f"table {table!r} has a column {clash[0]!r}, which run_sweep adds to every "
            f"row (run_id, replicate, seed and the parameters); rename that column"
        )
    # The dtype comes from the value, so that a table without rows keeps its types; the
    # column is that one-row Series taken len(frame) times.
    take = np.zeros(len(frame), dtype=np.intp)
    head = pd.DataFrame(
        {k: pd.Series([v]).iloc[take].set_axis(frame.index) for k, v in added.items()},
        index=frame.index,
    )
    return pd.concat([head, frame], axis=1)


def _parquet_bytes(frame: pd.DataFrame) -> bytes:
    sink = pa.BufferOutputStream()
    pq.write_table(pa.Table.from_pandas(frame, preserve_index=False), sink)
    return sink.getvalue().to_pybytes()


# --------------------------------------------------------------------------------------
# The folder: atomic files, the definition, resume


def _remove_temp_files(out: Path) -> None:
    """Delete what a killed driver left half-written; nothing ever reads these."""
    for folder in [out, *(p for p in out.iterdir() if p.is_dir())]:
        for path in folder.iterdir():
            if path.is_file() and is_temp_file(path):
                path.unlink(missing_ok=True)


def _class_path(model_cls: type) -> str:
    return f"{model_cls.__module__}:{model_cls.__qualname__}"


def _versions() -> dict[str, str]:
    import seqq

    versions = {"seqq": seqq.__version__, "python": platform.python_version()}
    for package in ("mesa", "numpy", "pandas", "pyarrow"):
        try:
            versions[package] = metadata.version(package)
        except metadata.PackageNotFoundError:
            versions[package] = "unknown"
    return versions


def _differences(old: Mapping[str, Any], new: Mapping[str, Any]) -> list[str]:
    """Say in words how two sweep definitions differ, ignoring the order of values."""
    diffs = []
    for key in sorted(set(old) | set(new)):
        a, b = old.get(key), new.get(key)
        if key == "parameters" and isinstance(a, dict) and isinstance(b, dict):
            for name in sorted(set(a) | set(b)):
                va, vb = a.get(name), b.get(name)
                if (
                    va is None
                    or vb is None
                    or sorted(map(_canonical, va)) != sorted(map(_canonical, vb))
                ):
                    diffs.append(f"parameter {name!r}: {_show(va)} in the folder, {_show(vb)} now")
        elif a != b:
            diffs.append(f"{key}: {_show(a)} in the folder, {_show(b)} now")
    return diffs


def _show(value: Any) -> str:
    return "absent" if value is None else json.dumps(value)


def _prepare_folder(out: Path, definition: dict[str, Any]) -> None:
    """Create the folder or check that it holds the same sweep; clean temp files."""
    sweep_file = out / "sweep.json"
    if out.exists() and not out.is_dir():
        raise NotADirectoryError(f"out must be a folder, actual value: {str(out)!r}")
    if sweep_file.exists():
        old = json.loads(sweep_file.read_text()).get("definition", {})
        diffs = _differences(old, definition)
        if diffs:
            raise ValueError(
                f"{sweep_file} holds a different sweep ({'; '.join(diffs)}); "
                "resume only runs the same sweep: write this one to a new folder"
            )
    out.mkdir(parents=True, exist_ok=True)
    _remove_temp_files(out)
    if not sweep_file.exists():
        content = {
            "format": _FORMAT,
            "definition": definition,
            "versions": _versions(),
            "created": _now(),
        }
        atomic_write(sweep_file, (json.dumps(content, indent=2) + "\n").encode())


def _read_record(path: Path) -> dict[str, Any] | None:
    try:
        record = json.loads(path.read_text())
    except (OSError, ValueError):
        return None
    return record if isinstance(record, dict) else None


def _is_finished(out: Path, record: Mapping[str, Any]) -> bool:
    return record.get("status") == "ok" and all(
        (out / part).is_file() for part in record.get("parts", {}).values()
    )


def _finished_runs(out: Path) -> set[str]:
    """Ids of the runs whose record says ok and whose parts all exist."""
    finished = set()
    for path in (out / RUNS).glob("*.json") if (out / RUNS).is_dir() else ():
        record = _read_record(path)
        if record is not None and _is_finished(out, record):
            finished.add(record["run_id"])
    return finished


def _store(out: Path, outcome: _Outcome) -> None:
    """Write a run's parts, then its record: the record is what marks it finished."""
    record = dict(outcome.record)
    run_id = record["run_id"]
    parts = {}
    for name, data in outcome.parts.items():
        rel = f"{name}/{run_id}.parquet"
        atomic_write(out / rel, data)
        parts[name] = rel
    record["parts"] = parts
    atomic_write(out / RUNS / f"{run_id}.json", (json.dumps(record) + "\n").encode())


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
    """

    total: int
    done: int
    skipped: int
    failed: int
    elapsed: float
    out: Path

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
        if self.failed:
            text += f"; failures listed in {self.out / RUNS}"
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


class _Progress:
    """Counts and the progress bar; the driver keeps nothing else about the runs."""

    def __init__(self, out: Path, total: int, skipped: int, display: bool) -> None:
        from tqdm.auto import tqdm

        self.out, self.total, self.skipped = out, total, skipped
        self.ok = self.failed = 0
        self.t0 = time.perf_counter()
        self.bar = tqdm(
            total=total, initial=skipped, disable=not display, unit="run", desc="sweep"
        )
        self.bar.set_postfix(failed=0)

    def add(self, outcome: _Outcome) -> None:
        _store(self.out, outcome)
        if outcome.record["status"] == "ok":
            self.ok += 1
        else:
            self.failed += 1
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
    out = Path(out)
    settings.pop("number_processes")
    # Through JSON, so that it compares equal to what sweep.json gives back.
    definition = json.loads(
        _canonical({"model": _class_path(model_cls), "parameters": grid} | settings)
    )
    _prepare_folder(out, definition)

    def runs() -> Iterator[RunSpec]:
        return _iter_runs(
            grid, settings["iterations"], settings["base_seed"], settings["seed_mode"]
        )

    finished = _finished_runs(out)
    total = math.prod(len(v) for v in grid.values()) * iterations
    skipped = sum(run.run_id in finished for run in runs()) if finished else 0
    tasks = (
        _Task(model_cls, run, max_steps, data_collection_period, settings["collect_agents"])
        for run in runs()
        if run.run_id not in finished
    )
    progress = _Progress(out, total, skipped, display_progress)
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
    # Spawn, as `import mesa` does for the whole process anyway; explicit, so that
    # results do not depend on the platform's default start method.
    pool = ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("spawn"))
    try:
        _drain(pool, tasks, workers, handle)
    except BaseException:
        pool.shutdown(wait=False, cancel_futures=True)
        raise
    pool.shutdown(wait=True)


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
    else:
        with distributed.Client(scheduler) as client:
            yield client.get_executor(pure=False)


# --------------------------------------------------------------------------------------
# Reading a sweep folder back


@dataclass(frozen=True)
class Results:
    """The tables of a sweep folder; unpacks as ``steps, trials, runs = results``.

    Attributes:
        steps: The model reporters: run columns, ``step``, one column per reporter.
        trials: The DataCollector table ``trials`` (empty, with the run columns, if the
            model has none): run columns, ``row``, the table's columns.
        runs: One row per run record: ``run_id``, ``status``, ``replicate``, ``seed``,
            the parameters, timings, ``steps_run``, ``running`` and the error fields.
        tables: Every table by name, ``steps`` and ``trials`` included.
        sweep: The content of ``sweep.json``.
    """

    steps: pd.DataFrame
    trials: pd.DataFrame
    runs: pd.DataFrame
    tables: dict[str, pd.DataFrame]
    sweep: dict[str, Any]

    def __iter__(self) -> Iterator[pd.DataFrame]:
        return iter((self.steps, self.trials, self.runs))


def load_results(out: str | os.PathLike[str]) -> Results:
    """Read a sweep folder written by :func:`run_sweep`.

    Only runs whose record says ok contribute rows to the data tables; parts left by a
    killed run and temp files are ignored. Tables are sorted by ``run_id``, then by
    ``step`` (and ``agent_id``) or ``row``.

    Raises:
        FileNotFoundError: When ``out`` is not a sweep folder.
    """
    out = Path(out)
    if not (out / "sweep.json").is_file():
        raise FileNotFoundError(
            f"no sweep results in {out}: "
            + ("it holds no sweep.json" if out.is_dir() else "the folder does not exist")
        )
    sweep = json.loads((out / "sweep.json").read_text())
    params = list(sweep.get("definition", {}).get("parameters", {}))
    records = []
    parts: dict[str, list[Path]] = {STEPS: [], "trials": []}
    for path in sorted((out / RUNS).glob("*.json")) if (out / RUNS).is_dir() else ():
        record = _read_record(path)
        if record is None:
            continue
        records.append(record)
        if _is_finished(out, record):
            for name, rel in record["parts"].items():
                parts.setdefault(name, []).append(out / rel)
    tables = {name: _read_parts(paths, name, params) for name, paths in sorted(parts.items())}
    return Results(
        steps=tables[STEPS],
        trials=tables["trials"],
        runs=_runs_frame(records, params),
        tables=tables,
        sweep=sweep,
    )


def _run_columns(params: list[str]) -> list[str]:
    return [*_RUN_COLUMNS, *(p for p in params if p != "seed")]


def _read_parts(paths: list[Path], name: str, params: list[str]) -> pd.DataFrame:
    order = {STEPS: ["step"], AGENTS: ["step", "agent_id"]}.get(name, ["row"])
    if not paths:
        return pd.DataFrame(columns=[*_run_columns(params), *order])
    # pyarrow reads without the GIL: a few threads overlap the many small files
    with ThreadPoolExecutor(max_workers=4) as pool:
        parts = list(pool.map(pq.read_table, paths))
    table = pa.concat_tables(parts, promote_options="permissive")
    frame = table.to_pandas()
    return frame.sort_values(["run_id", *order], kind="stable", ignore_index=True)


def _runs_frame(records: list[dict[str, Any]], params: list[str]) -> pd.DataFrame:
    rows = []
    for record in records:
        row = {k: v for k, v in record.items() if k not in ("params", "parts")}
        for name, value in record.get("params", {}).items():
            row["seed_given" if name == "seed" else name] = value
        rows.append(row)
    columns = [
        "run_id",
        "status",
        "replicate",
        "seed",
        *(("seed_given" if p == "seed" else p) for p in params),
        "steps_run",
        "running",
        *_TIMING_FIELDS,
        "error_type",
        "error_message",
        "traceback",
    ]
    frame = pd.DataFrame(rows, columns=columns)
    return frame.sort_values("run_id", kind="stable", ignore_index=True)
