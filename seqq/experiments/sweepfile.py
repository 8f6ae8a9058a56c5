"""Sweep files: a parameter sweep written as a small TOML file, and ``seqq sweep``.

A sweep file names the model, its fixed and swept parameters and the sweep's settings::

    model = "models.pursuit:PursuitModel"   # "module:Class"
    replicates = 50                         # iterations of run_sweep
    max_steps = 20000
    data_collection_period = 1
    base_seed = 0
    seed_mode = "paired"

    [fixed]
    n_trials = 50

    [sweep]
    algorithm = ["improved", "conventional"]

    [[cases]]                               # optional: parameters that vary together
    n_predators = 10
    width = 7.0710678

Instead of ``[[cases]]``, a ``[design]`` section samples named parameters over ranges (a
Sobol' design through SALib, :mod:`seqq.experiments.design`); each of its points is run as a
case.

:func:`load_sweep` checks all of it against the model's ``PARAMETERS`` before any run
starts and reports a mistake with the file, the key, the allowed values and the actual
value. :meth:`SweepSpec.run` hands the sweep to :func:`seqq.experiments.batch.run_sweep`.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import re
import sys
import tomllib
from collections.abc import Iterator, Mapping
from concurrent.futures import Executor
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from seqq.experiments.batch import (
    SEED,
    SETTINGS,
    MissingExtraError,
    SweepAbortedError,
    SweepSummary,
    dask_executor,
    run_sweep,
)
from seqq.experiments.batch.plan import check_combinations
from seqq.experiments.design import SobolDesign, load_design
from seqq.experiments.usage import UsageError, import_module_here, output_folder
from seqq.params import Param, check_value

__all__ = [
    "KEYS",
    "SweepFileError",
    "SweepSpec",
    "add_sweep_arguments",
    "load_sweep",
    "sweep_command",
]


class SweepFileError(ValueError):
    """A sweep file that cannot be run; the message names the file and the key."""


KEYS: dict[str, Param] = {
    "replicates": replace(SETTINGS["iterations"], name="replicates"),
    "max_steps": SETTINGS["max_steps"],
    "data_collection_period": SETTINGS["data_collection_period"],
    "base_seed": SETTINGS["base_seed"],
    "seed_mode": SETTINGS["seed_mode"],
    "collect_agents": SETTINGS["collect_agents"],
    "description": Param("description", str, "", "what the sweep is for"),
}
"""The top-level settings of a sweep file, besides ``model``, with their defaults."""

SECTIONS = ("fixed", "sweep")
_TOP_FIRST = "top-level keys must come before the first [section]"
_MODEL_PATH = re.compile(r"^[A-Za-z_][\w.]*:[A-Za-z_][\w.]*$")


@dataclass(frozen=True)
class SweepSpec:
    """A checked sweep file.

    Attributes:
        path: The file it was read from.
        model: The model as written, ``"module:Class"``.
        model_cls: The imported model class.
        fixed: Parameters with one value.
        sweep: Swept parameters, each with its list of values.
        cases: Parameter sets that vary together (``[[cases]]``), each run with every
            combination of ``sweep``; empty for none.
        replicates: Replicates of each combination (``iterations`` of ``run_sweep``).
        max_steps: Most steps one run takes.
        data_collection_period: Keep every n-th step of the model reporters.
        base_seed: The seed all run seeds derive from.
        seed_mode: ``"paired"`` or ``"independent"``; see :func:`seqq.experiments.batch.run_sweep`.
        collect_agents: Also write the agent reporters.
        description: Free text.
        design: A sampling design (``[design]``) whose points are the cases, or None. It is
            recorded in the sweep folder's ``sweep.json``, every point with it.
    """

    path: Path
    model: str
    model_cls: type
    fixed: dict[str, Any] = field(default_factory=dict)
    sweep: dict[str, list[Any]] = field(default_factory=dict)
    cases: list[dict[str, Any]] = field(default_factory=list)
    replicates: int = 1
    max_steps: int = 1000
    data_collection_period: int = 1
    base_seed: int = 0
    seed_mode: str = "paired"
    collect_agents: bool = False
    description: str = ""
    design: SobolDesign | None = None

    @property
    def parameters(self) -> dict[str, Any]:
        """Fixed and swept parameters together, as ``run_sweep`` takes them."""
        return {**self.fixed, **self.sweep}

    def run(
        self,
        out: str | os.PathLike[str],
        executor: Executor | None = None,
        number_processes: int | None = None,
        display_progress: bool = True,
    ) -> SweepSummary:
        """Run the sweep into the folder ``out``; see :func:`seqq.experiments.batch.run_sweep`."""
        return run_sweep(
            self.model_cls,
            self.parameters,
            iterations=self.replicates,
            max_steps=self.max_steps,
            data_collection_period=self.data_collection_period,
            out=out,
            executor=executor,
            number_processes=number_processes,
            base_seed=self.base_seed,
            seed_mode=self.seed_mode,
            collect_agents=self.collect_agents,
            display_progress=display_progress,
            cases=self.cases or (self.design.cases() if self.design else None),
            design=self.design.record() if self.design else None,
        )


def load_sweep(path: str | os.PathLike[str]) -> SweepSpec:
    """Read and check a sweep file.

    Raises:
        SweepFileError: For any mistake, naming the file and the key.
        FileNotFoundError: When the file does not exist.
    """
    path = Path(path)
    try:
        with path.open("rb") as f:
            data = tomllib.load(f)
    except FileNotFoundError:
        raise FileNotFoundError(f"sweep file not found: {path}") from None
    except tomllib.TOMLDecodeError as exc:
        raise SweepFileError(f"{path}: invalid TOML: {exc}") from None

    known = {"model", *KEYS, *SECTIONS, "cases", "design"}
    for key, value in data.items():
        if key not in known:
            kind = "section" if isinstance(value, dict) else "key"
            raise SweepFileError(
                f"{path}: unknown {kind} {key!r}; known keys: model, {', '.join(KEYS)}; "
                f"known sections: {', '.join(f'[{s}]' for s in SECTIONS)}, [[cases]], [design]"
            )
    if "model" not in data:
        inside = [s for s in SECTIONS if isinstance(data.get(s), dict) and "model" in data[s]]
        raise SweepFileError(
            f"{path}: key 'model' is missing"
            + (f" at the top (it is in [{inside[0]}]; {_TOP_FIRST})" if inside else "")
            + '; write model = "module:Class"'
        )
    model_cls = _import_model(path, data["model"])
    settings = {
        key: _check(path, key, param, data.get(key, param.default)) for key, param in KEYS.items()
    }
    fixed, sweep = (_section(path, data, name) for name in SECTIONS)
    both = sorted(set(fixed) & set(sweep))
    if both:
        raise SweepFileError(
            f"{path}: parameter {both[0]!r} is in both [fixed] and [sweep]; keep one"
        )
    table: Mapping[str, Param] | None = getattr(model_cls, "PARAMETERS", None)
    checked_fixed = {
        name: _check_param(path, "fixed", name, value, table, model_cls)
        for name, value in fixed.items()
    }
    checked_sweep = {}
    for name, values in sweep.items():
        if not isinstance(values, list) or not values:
            raise SweepFileError(
                f"{path}: [sweep] key {name!r} must be a non-empty list of values, "
                f"actual value: {values!r}"
            )
        checked_sweep[name] = [
            _check_param(path, "sweep", name, value, table, model_cls) for value in values
        ]
        for k, value in enumerate(checked_sweep[name]):
            if any(value == v and type(value) is type(v) for v in checked_sweep[name][:k]):
                raise SweepFileError(
                    f"{path}: [sweep] key {name!r} lists the value {value!r} twice; each "
                    "combination must be a distinct run"
                )
    cases = _cases(path, data.get("cases", []), {**fixed, **sweep}, table, model_cls)
    grid = {**{name: [value] for name, value in checked_fixed.items()}, **checked_sweep}
    try:  # what depends on several parameters, before any run starts
        check_combinations(model_cls, grid, list(cases or [{}]))
    except ValueError as exc:
        raise SweepFileError(f"{path}: {exc}") from None
    design = (
        _design(path, data, {**fixed, **sweep}, table, model_cls) if "design" in data else None
    )
    return SweepSpec(
        path=path,
        model=data["model"],
        model_cls=model_cls,
        fixed=checked_fixed,
        sweep=checked_sweep,
        cases=cases,
        design=design,
        **settings,
    )


def _design(
    path: Path,
    data: Mapping[str, Any],
    others: Mapping[str, Any],
    table: Mapping[str, Param] | None,
    model_cls: type,
) -> SobolDesign:
    """The ``[design]`` section, checked: alone (no [[cases]]), its parameters nowhere else."""
    if data.get("cases"):
        raise SweepFileError(f"{path}: a sweep file has [design] or [[cases]], not both")
    try:
        design = load_design(data["design"], table, model_cls.__name__)
    except ValueError as exc:
        raise SweepFileError(f"{path}: {exc}") from None
    both = [name for name in design.names if name in others]
    if both:
        raise SweepFileError(
            f"{path}: parameter {both[0]!r} is in [design.ranges] and in [fixed] or [sweep]; "
            "keep one"
        )
    return design


def _cases(
    path: Path,
    cases: Any,
    others: Mapping[str, Any],
    table: Mapping[str, Param] | None,
    model_cls: type,
) -> list[dict[str, Any]]:
    """The ``[[cases]]`` tables, checked: the same keys in each, none in [fixed] or [sweep]."""
    if not isinstance(cases, list) or not all(isinstance(c, dict) and c for c in cases):
        raise SweepFileError(
            f"{path}: 'cases' must be [[cases]] tables of parameters, actual value: {cases!r}"
        )
    checked = []
    for case in cases:
        if set(case) != set(cases[0]):
            raise SweepFileError(
                f"{path}: every [[cases]] table must set {', '.join(cases[0])}, actual "
                f"value: {', '.join(case)}"
            )
        both = sorted(set(case) & set(others))
        if both:
            raise SweepFileError(
                f"{path}: parameter {both[0]!r} is in [[cases]] and in [fixed] or [sweep]; "
                "keep one"
            )
        value = {n: _check_param(path, "cases", n, v, table, model_cls) for n, v in case.items()}
        if value in checked:
            raise SweepFileError(f"{path}: [[cases]] lists {value!r} twice")
        checked.append(value)
    return checked


def _check(path: Path, key: str, param: Param, value: Any, where: str = "") -> Any:
    try:
        return check_value(param, value)
    except (TypeError, ValueError) as exc:
        raise SweepFileError(f"{path}: {where}key {key!r}: {exc}") from None


def _section(path: Path, data: Mapping[str, Any], name: str) -> dict[str, Any]:
    section = data.get(name, {})
    if not isinstance(section, dict):
        raise SweepFileError(
            f"{path}: {name!r} must be a section [{name}] of parameters, actual value: {section!r}"
        )
    return section


def _check_param(
    path: Path,
    section: str,
    name: str,
    value: Any,
    table: Mapping[str, Param] | None,
    model_cls: type,
) -> Any:
    where = f"[{section}] "
    if isinstance(value, list | dict):
        hint = "; a swept parameter goes in [sweep]" if section == "fixed" else ""
        raise SweepFileError(
            f"{path}: {where}key {name!r} must be a single value{hint}, actual value: {value!r}"
        )
    if name == "seed":
        return _check(path, name, SEED, value, where)
    if table is None:
        if not isinstance(value, bool | int | float | str):
            raise SweepFileError(
                f"{path}: {where}key {name!r} must be a bool, int, float or string, "
                f"actual value: {value!r}"
            )
        return value
    if name not in table:
        hint = f" ({_TOP_FIRST})" if name in KEYS else ""
        raise SweepFileError(
            f"{path}: {where}key {name!r} is not a parameter of {model_cls.__name__}; "
            f"known parameters: {', '.join(table)}{hint}"
        )
    return _check(path, name, table[name], value, where)


def _import_model(path: Path, text: Any) -> type:
    """Import ``"module:Class"``; the current folder counts, as with ``python -m``."""
    if not isinstance(text, str) or not _MODEL_PATH.match(text):
        raise SweepFileError(
            f"{path}: key 'model' must be a string \"module:Class\", actual value: {text!r}"
        )
    module_name, _, qualname = text.partition(":")
    try:
        module = import_module_here(module_name)
    except Exception as exc:  # any import failure is the file's problem
        raise SweepFileError(
            f"{path}: key 'model': cannot import module {module_name!r} "
            f"({type(exc).__name__}: {exc})"
        ) from None
    obj: Any = module
    for part in qualname.split("."):
        if not hasattr(obj, part):
            raise SweepFileError(
                f"{path}: key 'model': module {module_name!r} has no {qualname!r}"
            )
        obj = getattr(obj, part)
    if not isinstance(obj, type):
        raise SweepFileError(
            f"{path}: key 'model' must name a class, actual value: {text!r} is a "
            f"{type(obj).__name__}"
        )
    return obj


# --------------------------------------------------------------------------------------
# The command line: seqq sweep FILE


def add_sweep_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the arguments of ``seqq sweep`` to ``parser``."""
    parser.add_argument("file", metavar="FILE", type=Path, help="the sweep file (TOML)")
    parser.add_argument(
        "--out",
        metavar="DIR",
        type=Path,
        default=None,
        help="the sweep folder; running again into it resumes "
        "(default: results/sweeps/<file stem>)",
    )
    where = parser.add_mutually_exclusive_group()
    where.add_argument(
        "--processes",
        metavar="N",
        type=int,
        default=None,
        help="local worker processes; 1 runs serially (default: one per CPU)",
    )
    where.add_argument(
        "--dask-workers",
        metavar="N",
        type=int,
        default=None,
        help="run on a local Dask cluster of N worker processes (needs seqq[dask])",
    )
    where.add_argument(
        "--scheduler",
        metavar="tcp://HOST:PORT",
        default=None,
        help="run on a running Dask scheduler (needs seqq[dask])",
    )
    parser.add_argument(
        "--no-progress",
        action="store_true",
        help="no progress bar, no summary line (without a terminal: no bar, the summary line)",
    )


def sweep_command(args: argparse.Namespace) -> int:
    """Run ``seqq sweep``.

    Returns:
        0 when every run finished ok, 1 when some failed or the executor broke, 2 for
        bad input (a one-line ``seqq sweep: error: ...`` on stderr).
    """
    try:
        spec = load_sweep(args.file)
        out = args.out or Path("results", "sweeps", Path(args.file).stem)
        with _executor(args) as (executor, processes):
            output_folder(out, "--out")  # after the executor's extra is found
            bar = not args.no_progress and sys.stderr.isatty()  # no bar in a log file
            summary = spec.run(
                out, executor=executor, number_processes=processes, display_progress=bar
            )
            printed = not bar and not args.no_progress
            if printed:
                print(summary, flush=True)
    except SweepAbortedError as exc:
        return _fail(exc, 1)
    except (ValueError, TypeError, OSError, MissingExtraError, UsageError) as exc:
        return _fail(exc, 2)
    if (summary.failed or summary.cut) and not printed:  # what the user must know, still
        print(f"seqq {summary}", file=sys.stderr)  # the summary starts "sweep: "
    return 1 if summary.failed else 0


def _fail(exc: BaseException, status: int) -> int:
    message = " ".join(str(exc).split())
    print(f"seqq sweep: error: {message}", file=sys.stderr)
    return status


@contextlib.contextmanager
def _executor(args: argparse.Namespace) -> Iterator[tuple[Executor | None, int | None]]:
    """The executor the arguments ask for, and the process count for run_sweep."""
    chosen = [
        flag
        for flag, value in (
            ("--processes", args.processes),
            ("--dask-workers", args.dask_workers),
            ("--scheduler", args.scheduler),
        )
        if value is not None
    ]
    if len(chosen) > 1:
        raise ValueError(f"{chosen[0]} and {chosen[1]} cannot be combined")
    if args.dask_workers is not None or args.scheduler is not None:
        if args.dask_workers is not None:
            check_value(Param("--dask-workers", int, None, "", low=1), args.dask_workers)
        with dask_executor(args.scheduler, args.dask_workers) as executor:
            yield executor, None
    else:
        yield None, args.processes
