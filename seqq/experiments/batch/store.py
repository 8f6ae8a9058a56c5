"""A sweep folder: what it holds, how each file is written, what counts as finished.

Layout of a sweep folder ``OUT``::

    OUT/sweep.json              the sweep's definition and the package versions
    OUT/runs/<run_id>.json      one record per run, written last
    OUT/steps/<run_id>.parquet  the model reporters, one row per kept step
    OUT/<table>/<run_id>.parquet  each DataCollector table (e.g. ``trials``)
    OUT/agents/<run_id>.parquet the agent reporters, only with ``collect_agents=True``

Every file is written atomically (:func:`seqq.atomic.atomic_write`); a run is finished when its
record says ok and its parts exist, which is what a resume and the reader both go by.
"""

from __future__ import annotations

import json
import platform
import re
from collections.abc import Mapping
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from datetime import UTC, datetime
from importlib import metadata
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from seqq.atomic import atomic_write, is_temp_file, reason
from seqq.experiments.batch.plan import RunSpec, _canonical

__all__ = ["AGENTS", "RUNS", "STEPS"]

STEPS, AGENTS, RUNS = "steps", "agents", "runs"
_RUN_COLUMNS = ("run_id", "replicate", "seed")
_TABLE_NAME = re.compile(r"^[A-Za-z0-9_][A-Za-z0-9_.-]*$")
_TIMING_FIELDS = ("started", "finished", "wall_seconds", "host", "pid")
_FORMAT = 1


# --------------------------------------------------------------------------------------
# A run's files: its record and its tables as Parquet parts


@dataclass(frozen=True)
class _Outcome:
    record: dict[str, Any]
    parts: dict[str, bytes] = field(default_factory=dict)


def _now() -> str:
    return datetime.now(UTC).isoformat(timespec="milliseconds")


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


def read_sweep_file(out: Path) -> dict[str, Any]:
    """The content of ``out/sweep.json``.

    Raises:
        ValueError: One line naming the file, when it cannot be read or is not JSON.
    """
    try:
        sweep = json.loads((out / "sweep.json").read_text())
    except (OSError, ValueError) as exc:
        raise ValueError(f"{out / 'sweep.json'} cannot be read ({reason(exc)})") from None
    if not isinstance(sweep, dict):
        raise ValueError(f"{out / 'sweep.json'} is not a sweep's definition")
    return sweep


def _prepare_folder(out: Path, definition: dict[str, Any]) -> None:
    """Create the folder or check that it holds the same sweep; clean temp files."""
    sweep_file = out / "sweep.json"
    if out.exists() and not out.is_dir():
        raise NotADirectoryError(f"out must be a folder, actual value: {str(out)!r}")
    if sweep_file.exists():
        old = read_sweep_file(out).get("definition", {})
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


#: :func:`_parts_rows` reads this many footers in turn, the rest in this many threads.
_SERIAL_FOOTERS = 32
_FOOTER_THREADS = 4


def _part_rows(out: Path, part: str) -> int | None:
    """The rows of a run's part, from its Parquet footer; None if it is missing or damaged."""
    try:
        return pq.read_metadata(out / part).num_rows
    except (OSError, pa.ArrowException):
        return None


def _parts_rows(out: Path, parts: list[str]) -> dict[str, int | None]:
    """Each part's rows (:func:`_part_rows`), the first ones in turn and the rest in threads.

    pyarrow reads a footer without the GIL; a pool costs more than a small sweep's footers.
    """
    rows = {part: _part_rows(out, part) for part in parts[:_SERIAL_FOOTERS]}
    rest = parts[_SERIAL_FOOTERS:]
    if rest:
        with ThreadPoolExecutor(max_workers=_FOOTER_THREADS) as pool:
            rows.update(zip(rest, pool.map(lambda part: _part_rows(out, part), rest), strict=True))
    return rows


def _finished_runs(out: Path) -> set[str]:
    """Ids of the runs whose record says ok and whose parts are all there and readable.

    A resume redoes a run whose part was lost or damaged.
    """
    records = []
    for path in (out / RUNS).glob("*.json") if (out / RUNS).is_dir() else ():
        record = _read_record(path)
        if record is not None and record.get("status") == "ok":
            records.append(record)
    rows = _parts_rows(out, [part for r in records for part in r.get("parts", {}).values()])
    return {
        r["run_id"]
        for r in records
        if all(rows[part] is not None for part in r.get("parts", {}).values())
    }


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
