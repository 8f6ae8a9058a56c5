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
import pyarrow.compute as pc
import pyarrow.dataset as ds
import pyarrow.parquet as pq

from seqq.atomic import atomic_write, is_temp_file
from seqq.lifetime import release_model
from seqq.params import Param, check_value

__all__ = [
    "MAX_SEED",
    "SEED_MODES",
    "SETTINGS",
    "MissingExtraError",
    "Results",
    "ResultsScan",
    "RunSpec",
    "SweepAbortedError",
    "SweepSummary",
    "dask_executor",
    "derive_seed",
    "load_results",
    "plan_runs",
    "run_sweep",
    "scan_results",
    "system_allocator",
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


def _check_cases(
    model_cls: type, cases: Iterable[Mapping[str, Any]] | None, grid: Mapping[str, list[Any]]
) -> list[dict[str, Any]]:
    """Check the parameter sets that vary together; ``[{}]`` when there are none."""
    if cases is None:
        return [{}]
    if isinstance(cases, str | bytes | Mapping) or not isinstance(cases, Iterable):
        raise TypeError(f"cases must be a list of mappings, actual value: {cases!r}")
    checked: list[dict[str, Any]] = []
    for case in cases:
        if not isinstance(case, Mapping) or not case:
            raise TypeError(
                f"each case must be a non-empty mapping of name to value, actual value: {case!r}"
            )
        if checked and set(case) != set(checked[0]):
            raise ValueError(
                f"every case must set the same parameters ({', '.join(checked[0])}), "
                f"actual value: {', '.join(case)}"
            )
        both = sorted(set(case) & set(grid))
        if both:
            raise ValueError(f"parameter {both[0]!r} is both in parameters and in cases")
        one = _check_grid(model_cls, {name: [value] for name, value in case.items()})
        value = {name: values[0] for name, values in one.items()}
        if value in checked:
            raise ValueError(f"cases lists {value!r} twice; each case must be a distinct run")
        checked.append(value)
    if not checked:
        raise ValueError("cases must hold at least one case, actual value: []")
    return checked


def _iter_runs(
    grid: Mapping[str, list[Any]],
    iterations: int,
    base_seed: int,
    seed_mode: str,
    cases: list[dict[str, Any]] | None = None,
) -> Iterator[RunSpec]:
    names = list(grid)
    for replicate in range(iterations):
        for combo, case in itertools.product(itertools.product(*grid.values()), cases or [{}]):
            params = dict(zip(names, combo, strict=True)) | case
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
    cases: Iterable[Mapping[str, Any]] | None = None,
) -> Iterator[RunSpec]:
    """List the runs of a sweep, with their ids and seeds, without running them.

    Takes the arguments of :func:`run_sweep` that decide the runs; validates them the same
    way. Replicate 0 of every combination comes first, then replicate 1, and so on.
    """
    settings = _check_settings(iterations=iterations, base_seed=base_seed, seed_mode=seed_mode)
    grid = _check_grid(model_cls, parameters)
    return _iter_runs(grid, *settings.values(), _check_cases(model_cls, cases, grid))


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


def _run_head(run: RunSpec, tables: Mapping[str, pd.DataFrame]) -> pa.Table:
    """The run's columns for every row of its tables, a one-row Arrow table.

    The columns are run_id, replicate, seed and the parameters, with pandas' metadata.

    Raises:
        ValueError: When a table has a column of that name.
    """
    added = {"run_id": run.run_id, "replicate": run.replicate, "seed": run.seed}
    # Sorted, so that parts written by calls that listed the parameters in another
    # order still line up.
    added |= dict(sorted(run.model_kwargs.items()))
    for table, frame in tables.items():
        clash = sorted(set(added) & set(frame.columns))
        if clash:
            raise ValueError(
                f"table {table!r} has a column {clash[0]!r}, which run_sweep adds to every "
                f"row (run_id, replicate, seed and the parameters); rename that column"
            )
    # The type comes from the value (pandas' inference), so that a table without rows keeps
    # its types.
    head = pd.DataFrame({k: pd.Series([v]) for k, v in added.items()})
    return pa.Table.from_pandas(head, preserve_index=False)


def _parquet_bytes(head: pa.Table, frame: pd.DataFrame) -> bytes:
    """``frame`` with the run's columns (:func:`_run_head`) in front, as Parquet.

    The same bytes as writing the pandas frame of both (``pd.concat([head, frame],
    axis=1)``), built in Arrow: the one-row head taken ``len(frame)`` times and the
    column lists of pandas' metadata joined, which is several times faster for short runs.
    """
    body = pa.Table.from_pandas(frame, preserve_index=False)
    rows = head.take(np.zeros(len(frame), dtype=np.int64))
    meta = json.loads(body.schema.metadata[b"pandas"])
    meta["columns"] = json.loads(head.schema.metadata[b"pandas"])["columns"] + meta["columns"]
    table = pa.Table.from_arrays(
        [*rows.columns, *body.columns], names=[*rows.column_names, *body.column_names]
    ).replace_schema_metadata({b"pandas": json.dumps(meta).encode()})
    sink = pa.BufferOutputStream()
    pq.write_table(table, sink)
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


def _show(value: Any, limit: int = 200) -> str:
    text = "absent" if value is None else json.dumps(value)
    # a design's points or many cases would fill the screen: their start says enough
    return text if len(text) <= limit else f"{text[:limit]}... ({len(text)} characters)"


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
    with local_processes(workers) as pool:
        _drain(pool, tasks, workers, handle)


@contextmanager
def local_processes(workers: int) -> Iterator[ProcessPoolExecutor]:
    """``workers`` local worker processes, shut down on exit (at once on an error).

    Started with spawn, as ``import mesa`` does for the whole process anyway; explicit, so
    that results do not depend on the platform's default start method.
    """
    pool = ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("spawn"))
    try:
        yield pool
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


#: A run filter: a column of the runs frame (a parameter, ``replicate``, ``seed``,
#: ``run_id``) to the value, or the list of values, that a run must have.
Where = Mapping[str, Any]


@dataclass(frozen=True)
class ResultsScan:
    """A sweep folder's index, read without its data: the tables are read on demand.

    :func:`scan_results` makes one. Use it for folders too big to hold whole:
    :meth:`iter_runs` gives one run's rows at a time, :meth:`read` only the columns and the
    runs you ask for, :meth:`write` copies a table into one Parquet file part by part.

    Attributes:
        folder: The sweep folder.
        sweep: The content of ``sweep.json``.
        runs: One row per run record, as :attr:`Results.runs`.
        parts: Per table, the Parquet part of every finished run, in ``run_id`` order.
        finished: The ids of the runs finished ok (record and parts), in order.
    """

    folder: Path
    sweep: dict[str, Any]
    runs: pd.DataFrame
    parts: dict[str, dict[str, Path]]
    finished: tuple[str, ...]
    #: Rows of each part read so far (from its Parquet footer), for :meth:`map`'s batches.
    _rows: dict[Path, int] = field(default_factory=dict, repr=False, compare=False)

    @property
    def parameters(self) -> list[str]:
        """The sweep's parameter names: the grid's, then those its cases set."""
        return _parameter_names(self.sweep)

    def run_ids(self, where: Where | None = None) -> list[str]:
        """The finished runs whose columns match ``where`` (all of them by default).

        Raises:
            ValueError: When ``where`` names a column the runs frame lacks.
        """
        ok = self.runs[self.runs["run_id"].isin(self.finished)]
        for name, wanted in (where or {}).items():
            if name not in ok.columns:
                raise ValueError(
                    f"where must name columns of the runs frame ({', '.join(ok.columns)}), "
                    f"actual value: {name!r}"
                )
            values = _values(name, wanted)
            ok = ok[ok[name].isin(values)]
        return ok["run_id"].tolist()

    def columns(self, table: str) -> list[str]:
        """The columns of ``table`` (those of its first part; [] when it has none)."""
        paths = self.parts.get(table, {})
        return pq.read_schema(next(iter(paths.values()))).names if paths else []

    def _paths(self, table: str, where: Where | None) -> list[Path]:
        paths = self.parts.get(table, {})
        if where is None:
            return list(paths.values())
        return [paths[run] for run in self.run_ids(where) if run in paths]

    def iter_runs(
        self,
        table: str = STEPS,
        *,
        columns: list[str] | None = None,
        where: Where | None = None,
    ) -> Iterator[pd.DataFrame]:
        """Each matching run's rows of ``table``, one run at a time, in ``run_id`` order.

        Args:
            table: The table (``steps``, ``trials``, ...).
            columns: Read only these columns (default: every one).
            where: Read only the runs that match (see :data:`Where`).
        """
        order = _order(table)
        for path in self._paths(table, where):
            yield _read_part(path, columns, order)

    def map(
        self,
        function: Callable[[pd.DataFrame], Any],
        table: str = STEPS,
        *,
        columns: list[str] | None = None,
        where: Where | None = None,
        batch_rows: int | None = None,
    ) -> list[Any]:
        """``function`` of each matching run's rows of ``table``, in ``run_id`` order.

        The parts are read and reduced in a few threads (pyarrow reads without the GIL); a
        thread holds one run's rows at a time, so memory stays that of a few runs whatever
        the size of the sweep.

        Args:
            function: Called with one run's rows (a frame), or with several runs' rows when
                ``batch_rows`` is given.
            table: The table (``steps``, ``trials``, ...).
            columns: Read only these columns (default: every one).
            where: Read only the runs that match (see :data:`Where`).
            batch_rows: Hand ``function`` the rows of consecutive runs together, as many
                runs as have at most this many rows in all (at least one run), sorted by
                ``run_id`` and then by step, as :meth:`read` sorts them. For folders of many
                short runs, where reading and reducing each run on its own costs more than
                its rows: ``function`` must then keep the runs apart (group by ``run_id``).
        """
        paths = self._paths(table, where)
        if batch_rows is None:
            order = _order(table)

            def one(path: Path) -> Any:
                return function(_read_part(path, columns, order))

            work: list[Any] = paths
        else:

            def one(batch: list[Path]) -> Any:
                return function(_read_parts(batch, table, self.parameters, columns, threads=1))

            work = _batches(paths, self._row_counts(paths), batch_rows)
        with ThreadPoolExecutor(max_workers=_READERS) as pool:
            results = list(pool.map(one, work))
        _release()
        return results

    def _row_counts(self, paths: list[Path]) -> list[int]:
        """The rows of each part, read from the footers once and then kept."""
        todo = [p for p in paths if p not in self._rows]
        if todo:
            with ThreadPoolExecutor(max_workers=_READERS) as pool:
                counts = pool.map(lambda p: pq.read_metadata(p).num_rows, todo)
                self._rows.update(zip(todo, counts, strict=True))
        return [self._rows[p] for p in paths]

    def read(
        self,
        table: str = STEPS,
        *,
        columns: list[str] | None = None,
        where: Where | None = None,
    ) -> pd.DataFrame:
        """The rows of ``table`` of the matching runs as one frame, as :func:`load_results`."""
        return _read_parts(self._paths(table, where), table, self.parameters, columns)

    def write(self, table: str, path: str | os.PathLike[str]) -> None:
        """Copy ``table`` into one Parquet file, part after part, in ``run_id`` order.

        ``pandas.read_parquet(path)`` gives the frame :func:`load_results` gives.
        """
        paths = list(self.parts.get(table, {}).values())
        if not paths:
            self.read(table).to_parquet(path, index=False)
            return
        schema = pa.unify_schemas(
            [pq.read_schema(p) for p in paths], promote_options="permissive"
        ).remove_metadata()
        # consecutive runs are read together (pyarrow's dataset reader, which gives a part
        # without a column the schema's nulls) and written as one row group: a row group
        # per run made a sweep of many short runs slow to write and to read back
        keys = [(c, "ascending") for c in ["run_id", *_order(table)] if c in schema.names]
        with pq.ParquetWriter(path, schema) as writer:
            for batch in _batches(paths, [p.stat().st_size for p in paths], _WRITE_BYTES):
                data = ds.dataset(batch, schema=schema, format="parquet").to_table()
                if keys:
                    data = data.take(pc.sort_indices(data, sort_keys=keys))
                writer.write_table(data)
        _release()


#: Threads that read a folder's parts.
_READERS = 4
#: :meth:`ResultsScan.write` reads and writes together runs of up to this many Parquet bytes.
_WRITE_BYTES = 256 * 1024


@contextmanager
def system_allocator() -> Iterator[None]:
    """Within it, Arrow allocates with the C library's ``malloc``, not its own pool.

    Arrow's default allocator (mimalloc or jemalloc) keeps, per thread, the memory of the
    tables it freed for reuse: reading a sweep part by part in a few threads then holds
    100-150 MB more than the data it keeps. The reports read their sweeps inside this. It
    sets a process-wide default, restored on exit: use it from one thread at a time.
    """
    previous = pa.default_memory_pool()
    pa.set_memory_pool(pa.system_memory_pool())
    try:
        yield
    finally:
        pa.set_memory_pool(previous)


def _release() -> None:
    """Give the memory Arrow's pool kept from the parts just read back to the system.

    Its allocator (mimalloc or jemalloc) otherwise keeps it for reuse, which is most of
    what a report holds after reading a sweep part by part.
    """
    pa.default_memory_pool().release_unused()


def scan_results(out: str | os.PathLike[str]) -> ResultsScan:
    """Index a sweep folder written by :func:`run_sweep` without reading its tables.

    Only runs whose record says ok and whose parts exist count as finished; the
    :class:`ResultsScan` reads their tables on demand.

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
    records = []
    finished = []
    parts: dict[str, dict[str, Path]] = {STEPS: {}, "trials": {}}
    for path in sorted((out / RUNS).glob("*.json")) if (out / RUNS).is_dir() else ():
        record = _read_record(path)
        if record is None:
            continue
        records.append(record)
        if _is_finished(out, record):
            finished.append(record["run_id"])
            for name, rel in record["parts"].items():
                parts.setdefault(name, {})[record["run_id"]] = out / rel
    parts = {name: dict(sorted(found.items())) for name, found in sorted(parts.items())}
    runs = _runs_frame(records, _parameter_names(sweep))
    return ResultsScan(out, sweep, runs, parts, tuple(sorted(finished)))


def load_results(
    out: str | os.PathLike[str],
    *,
    columns: Mapping[str, list[str]] | None = None,
    where: Where | None = None,
) -> Results:
    """Read a sweep folder written by :func:`run_sweep`.

    Only runs whose record says ok contribute rows to the data tables; parts left by a
    killed run and temp files are ignored. Tables are sorted by ``run_id``, then by
    ``step`` (and ``agent_id``) or ``row``. For a folder too big to hold whole, read less
    (``columns``, ``where``) or use :func:`scan_results`.

    Args:
        out: The sweep folder.
        columns: Per table, the only columns to read (``{"steps": ["run_id", "step",
            "Searching"]}``); a table not named is read whole.
        where: Read only the rows of the runs that match, e.g. ``{"algorithm":
            "improved"}`` or ``{"replicate": [0, 1]}`` (see :data:`Where`); ``runs`` still
            lists every record.

    Raises:
        FileNotFoundError: When ``out`` is not a sweep folder.
        ValueError: When ``where`` names a column the runs frame lacks.
    """
    scan = scan_results(out)
    chosen = columns or {}
    tables = {name: scan.read(name, columns=chosen.get(name), where=where) for name in scan.parts}
    return Results(
        steps=tables[STEPS],
        trials=tables["trials"],
        runs=scan.runs,
        tables=tables,
        sweep=scan.sweep,
    )


def _parameter_names(sweep: Mapping[str, Any]) -> list[str]:
    definition = sweep.get("definition", {})
    cases = definition.get("cases") or [{}]
    return [*definition.get("parameters", {}), *cases[0]]


def _run_columns(params: list[str]) -> list[str]:
    return [*_RUN_COLUMNS, *(p for p in params if p != "seed")]


def _order(table: str) -> list[str]:
    return {STEPS: ["step"], AGENTS: ["step", "agent_id"]}.get(table, ["row"])


def _read_part(path: Path, columns: list[str] | None, order: list[str]) -> pd.DataFrame:
    """One run's part, sorted by ``order`` (parts are written in order: usually no sort)."""
    read = None if columns is None else list(dict.fromkeys([*columns, *order]))
    if read is not None:
        present = set(pq.read_schema(path).names)
        read = [c for c in read if c in present]
    frame = pq.read_table(path, columns=read).to_pandas()
    keys = [c for c in order if c in frame.columns]
    if keys and not frame[keys[0]].is_monotonic_increasing:
        frame = frame.sort_values(keys, kind="stable", ignore_index=True)
    return frame if columns is None else frame[[c for c in columns if c in frame.columns]]


def _batches(paths: list[Path], sizes: list[int], limit: int) -> list[list[Path]]:
    """``paths`` cut, in order, into batches whose ``sizes`` add up to at most ``limit``.

    Each batch has at least one path.
    """
    batches: list[list[Path]] = []
    total = 0
    for path, size in zip(paths, sizes, strict=True):
        if not batches or total + size > limit:
            batches.append([])
            total = 0
        batches[-1].append(path)
        total += size
    return batches


def _read_parts(
    paths: list[Path],
    name: str,
    params: list[str],
    columns: list[str] | None = None,
    *,
    threads: int = _READERS,
) -> pd.DataFrame:
    order = _order(name)
    if not paths:
        empty = [*_run_columns(params), *order]
        return pd.DataFrame(columns=empty if columns is None else columns)
    read = None if columns is None else list(dict.fromkeys(["run_id", *columns, *order]))

    def part(path: Path) -> pa.Table:
        if read is None:
            return pq.read_table(path)
        present = set(pq.read_schema(path).names)
        return pq.read_table(path, columns=[c for c in read if c in present])

    if threads > 1:
        # pyarrow reads without the GIL: a few threads overlap the many small files
        with ThreadPoolExecutor(max_workers=threads) as pool:
            parts = list(pool.map(part, paths))
    else:
        parts = [part(path) for path in paths]
    table = pa.concat_tables(parts, promote_options="permissive")
    frame = table.to_pandas()
    keys = [c for c in ["run_id", *order] if c in frame.columns]
    frame = frame.sort_values(keys, kind="stable", ignore_index=True)
    return frame if columns is None else frame[[c for c in columns if c in frame.columns]]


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
