"""Reading a sweep folder back: :func:`load_results` and its lazy :class:`Results`.

:func:`load_results` reads only the folder's records; a table is read when it is first asked
for (``results.steps``, ``results.tables["agents"]``) and then kept. For a folder too big to
hold whole, :meth:`Results.map`, :meth:`Results.iter_runs` and :meth:`Results.write` read it
part by part, and :meth:`Results.read` only the columns and the runs asked for: the report
(:mod:`seqq.experiments.report`) reads every sweep that way.
"""

from __future__ import annotations

import logging
import os
from collections.abc import Callable, Iterator, Mapping
from concurrent.futures import ThreadPoolExecutor
from contextlib import contextmanager
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Any

import pandas as pd
import pyarrow as pa
import pyarrow.compute as pc
import pyarrow.dataset as ds
import pyarrow.parquet as pq

from seqq.experiments.batch.plan import _values
from seqq.experiments.batch.store import (
    _RUN_COLUMNS,
    _TIMING_FIELDS,
    AGENTS,
    RUNS,
    STEPS,
    _parts_rows,
    _read_record,
    read_sweep_file,
)

__all__ = ["Results", "Where", "load_results", "read_sweep_file", "system_allocator"]

_log = logging.getLogger("seqq")

#: A run filter: a column of the runs frame (a parameter, ``replicate``, ``seed``,
#: ``run_id``) to the value, or the list of values, that a run must have.
Where = Mapping[str, Any]

#: Threads that read a folder's parts.
_READERS = 4
#: :meth:`Results.write` reads and writes together runs of up to this many Parquet bytes.
_WRITE_BYTES = 256 * 1024


@dataclass(frozen=True, eq=False)
class Results:
    """A sweep folder read back: its records at once, its tables on demand.

    :func:`load_results` makes one; it unpacks as ``steps, trials, runs = results``. The
    attributes :attr:`steps`, :attr:`trials` and :attr:`tables` read a table whole on first
    use (with the ``columns`` and ``where`` given to :func:`load_results`) and keep it. The
    methods read without keeping: :meth:`iter_runs` one run's rows at a time, :meth:`map` a
    function of each run's rows in a few threads, :meth:`read` only the columns and runs asked
    for, :meth:`write` a table into one Parquet file part by part. The methods' ``where``
    narrows the ``where`` given to :func:`load_results`.

    Attributes:
        folder: The sweep folder.
        sweep: The content of ``sweep.json``.
        runs: One row per run record: ``run_id``, ``status``, ``replicate``, ``seed``, the
            parameters, timings, ``steps_run``, ``running`` and the error fields (every
            record, whatever ``where`` says).
        parts: Per table, the Parquet part of every finished run, in ``run_id`` order.
        finished: The ids of the runs finished ok (record and parts), in order.
        selected: Per table, the only columns that :attr:`tables` reads (a table not named
            is read whole).
        where: The runs whose rows the tables and the methods read (None: every one).
    """

    folder: Path
    sweep: dict[str, Any]
    runs: pd.DataFrame
    parts: dict[str, dict[str, Path]]
    finished: tuple[str, ...]
    selected: Mapping[str, list[str]] = field(default_factory=dict)
    where: Where | None = None
    #: Rows of each part read so far (from its Parquet footer), for :meth:`map`'s batches.
    _rows: dict[Path, int] = field(default_factory=dict, repr=False)

    def __iter__(self) -> Iterator[pd.DataFrame]:
        return iter((self.steps, self.trials, self.runs))

    @cached_property
    def tables(self) -> Mapping[str, pd.DataFrame]:
        """Every table by name, ``steps`` and ``trials`` included; each read on first use."""
        return _Tables(self)

    @property
    def steps(self) -> pd.DataFrame:
        """The model reporters: run columns, ``step``, one column per reporter."""
        return self.tables[STEPS]

    @property
    def trials(self) -> pd.DataFrame:
        """The DataCollector table ``trials``: run columns, ``row``, the table's columns.

        Empty, with the run columns, if the model has none.
        """
        return self.tables["trials"]

    @property
    def parameters(self) -> list[str]:
        """The sweep's parameter names: the grid's, then those its cases set."""
        return _parameter_names(self.sweep)

    def run_ids(self, where: Where | None = None) -> list[str]:
        """The finished runs whose columns match :attr:`where` and ``where`` (all by default).

        Raises:
            ValueError: When ``where`` names a column the runs frame lacks.
        """
        ok = self.runs[self.runs["run_id"].isin(self.finished)]
        for filter_ in (self.where, where):
            for name, wanted in (filter_ or {}).items():
                if name not in ok.columns:
                    raise ValueError(
                        f"where must name columns of the runs frame ({', '.join(ok.columns)}), "
                        f"actual value: {name!r}"
                    )
                ok = ok[ok[name].isin(_values(name, wanted))]
        return ok["run_id"].tolist()

    def columns(self, table: str) -> list[str]:
        """The columns of ``table`` (those of its first part; [] when it has none)."""
        paths = self.parts.get(table, {})
        return pq.read_schema(next(iter(paths.values()))).names if paths else []

    def _paths(self, table: str, where: Where | None) -> list[Path]:
        paths = self.parts.get(table, {})
        if where is None and self.where is None:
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
        """The rows of ``table`` of the matching runs as one frame, sorted as :attr:`tables`.

        Unlike :attr:`tables`, nothing is kept.
        """
        return _read_parts(self._paths(table, where), table, self.parameters, columns)

    def write(self, table: str, path: str | os.PathLike[str]) -> None:
        """Copy ``table`` into one Parquet file, part after part, in ``run_id`` order.

        ``pandas.read_parquet(path)`` gives the frame :meth:`read` gives.
        """
        paths = self._paths(table, None)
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


class _Tables(Mapping[str, pd.DataFrame]):
    """A folder's tables by name, each read whole on first use and then kept."""

    def __init__(self, results: Results) -> None:
        self._results = results
        self._read: dict[str, pd.DataFrame] = {}

    def __getitem__(self, name: str) -> pd.DataFrame:
        if name not in self._read:
            if name not in self._results.parts:
                raise KeyError(name)
            columns = self._results.selected.get(name)
            self._read[name] = self._results.read(name, columns=columns)
        return self._read[name]

    def __iter__(self) -> Iterator[str]:
        return iter(self._results.parts)

    def __len__(self) -> int:
        return len(self._results.parts)

    def __repr__(self) -> str:
        return f"<tables {', '.join(self)} of {self._results.folder}>"


def load_results(
    out: str | os.PathLike[str],
    *,
    columns: Mapping[str, list[str]] | None = None,
    where: Where | None = None,
) -> Results:
    """Read a sweep folder written by :func:`~seqq.experiments.batch.run_sweep`.

    Only the records are read here; each table when it is first asked for. Only runs whose
    record says ok and whose parts exist contribute rows to the data tables; parts left by a
    killed run and temp files are ignored. Tables are sorted by ``run_id``, then by ``step``
    (and ``agent_id``) or ``row``. For a folder too big to hold whole, read less
    (``columns``, ``where``) or a run at a time (:meth:`Results.map`, :meth:`Results.iter_runs`).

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
    out = Path(out)
    if not (out / "sweep.json").is_file():
        raise FileNotFoundError(
            f"no sweep results in {out}: "
            + ("it holds no sweep.json" if out.is_dir() else "the folder does not exist")
        )
    sweep = read_sweep_file(out)
    records = []
    finished = []
    parts: dict[str, dict[str, Path]] = {STEPS: {}, "trials": {}}
    rows: dict[Path, int] = {}
    unreadable: list[str] = []
    damaged: list[list[str]] = []  # the lost parts, run by run
    for path in sorted((out / RUNS).glob("*.json")) if (out / RUNS).is_dir() else ():
        record = _read_record(path)
        if record is None:
            unreadable.append(f"{RUNS}/{path.name}")
            continue
        records.append(record)
    ok = [r for r in records if r.get("status") == "ok"]
    named = [rel for r in ok for rel in r.get("parts", {}).values()]
    footer = _parts_rows(out, named)
    for record in ok:
        lost = [rel for rel in record.get("parts", {}).values() if footer[rel] is None]
        if lost:
            damaged.append(lost)
            continue
        finished.append(record["run_id"])
        for name, rel in record["parts"].items():
            parts.setdefault(name, {})[record["run_id"]] = out / rel
            rows[out / rel] = footer[rel]
    if unreadable or damaged:
        _warn_left_out(out, unreadable, damaged)
    parts = {name: dict(sorted(found.items())) for name, found in sorted(parts.items())}
    runs = _runs_frame(records, _parameter_names(sweep))
    results = Results(
        out, sweep, runs, parts, tuple(sorted(finished)), dict(columns or {}), where, rows
    )
    results.run_ids()  # a bad ``where`` is refused here, not at the first read
    return results


def _warn_left_out(out: Path, unreadable: list[str], damaged: list[list[str]]) -> None:
    """One line on the ``seqq`` logger: the runs left out, and how to get them back.

    ``damaged`` holds, run by run, the parts each run lost: a run counts once, however many.
    """
    what = []
    if unreadable:
        what.append(f"{len(unreadable)} whose record cannot be read ({', '.join(unreadable)})")
    if damaged:
        lost = ", ".join(rel for run in damaged for rel in run)
        what.append(f"{len(damaged)} whose data is missing or damaged ({lost})")
    _log.warning(
        "seqq: runs of %s left out: %s; running the sweep again into this folder redoes them",
        out,
        " and ".join(what),
    )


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
