"""Planning a sweep: the settings, the grid, run ids and seeds.

:func:`plan_runs` lists the runs of a sweep without running them; :func:`run_sweep
<seqq.experiments.batch.run.run_sweep>` runs the same list. A run's id and seed depend only on
what defines it, never on the order, the worker or the executor (docs/sweeps.md, Seeds).
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
from collections.abc import Iterable, Iterator, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from seqq.params import Param, check_value, check_values

__all__ = [
    "MAX_SEED", "SEED", "SEED_MODES", "SETTINGS", "RunSpec", "check_combinations", "derive_seed",
    "plan_runs",
]  # fmt: skip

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

_RESERVED_PARAMS = frozenset({"run_id", "replicate", "seed_given"})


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


def check_combinations(
    model_cls: type, grid: Mapping[str, list[Any]], cases: list[dict[str, Any]]
) -> None:
    """Every run's parameters through the model's ``check_parameters``, before any run starts.

    What depends on several parameters (``epsilon_min <= epsilon``, room for the team) would
    otherwise fail each such run when it starts. Each distinct combination is checked once,
    on the values the run would get (defaults filled in); a model without the hook, or
    without a parameter table, is not checked here.

    Raises:
        ValueError: The first combination refused, its swept values named, and why.
    """
    check = getattr(model_cls, "check_parameters", None)
    table = getattr(model_cls, "PARAMETERS", None)
    if check is None or table is None:
        return
    names = list(grid)
    varied = [name for name in names if len(grid[name]) > 1] + list(cases[0] if cases else [])
    for combo in itertools.product(*grid.values()):
        for case in cases or [{}]:
            params = dict(zip(names, combo, strict=True)) | case
            known = {name: value for name, value in params.items() if name in table}
            try:
                check(check_values(table, known))
            except ValueError as exc:
                which = ", ".join(f"{name}={params[name]!r}" for name in varied)
                raise ValueError(f"the runs with {which or 'these parameters'}: {exc}") from None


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
