"""Sampling designs of a sweep file: Sobol' (Saltelli) sampling through SALib.

A sweep file's ``[design]`` section samples named parameters over ranges instead of listing
their values::

    [design]
    method = "sobol"      # Saltelli's sampling for Sobol' indices (SALib)
    samples = 256         # N, a power of two: N * (D + 2) points for D parameters
    seed = 2014           # scrambles the Sobol' sequence; recorded with the sweep
    second_order = false  # true: N * (2 D + 2) points, for the second-order indices too

    [design.ranges]
    alpha = [0.05, 0.6]   # a float parameter: uniform on [low, high)
    guide_limit = [2, 20] # an int parameter: each of low .. high equally likely

Each point of the design is a parameter set that varies together, so the sweep runs it as a
case (``[[cases]]``), crossed with ``[sweep]`` and replicated ``replicates`` times: ``seqq
sweep`` runs it on any executor and resumes it like any other sweep. Points that coincide
(an int parameter's column swapped for one that floors to the same value) run once.
:func:`load_design` checks the section; :class:`SobolDesign` draws the points and is
recorded in ``sweep.json`` (``definition.design``, with every point in design order), from
which :mod:`seqq.experiments.sensitivity` computes the indices.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from seqq.experiments.batch import MissingExtraError
from seqq.params import Param, check_value

__all__ = ["METHODS", "SobolDesign", "load_design", "require_salib"]

#: The design methods a ``[design]`` section can name.
METHODS = ("sobol",)
#: The keys of a ``[design]`` section, besides ``[design.ranges]``.
DESIGN_KEYS: dict[str, Param] = {
    "method": Param("method", str, "sobol", "the sampling design", choices=METHODS),
    "samples": Param(
        "samples", int, None, "N, the base sample (a power of two)", low=2, high=2**20
    ),
    "seed": Param("seed", int, 0, "the design's seed", low=0, high=2**32 - 1),
    "second_order": Param("second_order", bool, False, "also sample for second-order indices"),
}
EXTRA = "sensitivity"


def require_salib() -> Any:
    """Import SALib, or raise :class:`MissingExtraError` saying which extra installs it."""
    try:
        import SALib
    except ImportError:
        raise MissingExtraError(
            f"Sobol' designs need SALib: pip install 'seqq[{EXTRA}]'"
        ) from None
    return SALib


@dataclass(frozen=True)
class SobolDesign:
    """A checked Sobol' design: the parameters, their ranges and the sample size.

    Attributes:
        ranges: Parameter name -> ``(low, high)``, in the file's order.
        kinds: Parameter name -> ``int`` or ``float``.
        samples: N, the base sample, a power of two.
        seed: Scrambles the Sobol' sequence.
        second_order: Sample for the second-order indices too.
    """

    ranges: dict[str, tuple[float, float]]
    kinds: dict[str, type]
    samples: int
    seed: int = 0
    second_order: bool = False

    @property
    def names(self) -> list[str]:
        """The parameters, in order."""
        return list(self.ranges)

    @property
    def size(self) -> int:
        """Points of the design: ``N * (D + 2)``, or ``N * (2 D + 2)`` with second order."""
        d = len(self.ranges)
        return self.samples * ((2 * d if self.second_order else d) + 2)

    def problem(self) -> dict[str, Any]:
        """SALib's problem: the names on the unit cube (the ranges are applied here)."""
        return {"num_vars": len(self.ranges), "names": self.names,
                "bounds": [[0.0, 1.0]] * len(self.ranges)}  # fmt: skip

    def unit_points(self) -> np.ndarray:
        """SALib's Saltelli sample on the unit cube, ``size`` rows by parameter."""
        require_salib()
        from SALib.sample import sobol

        return sobol.sample(
            self.problem(),
            self.samples,
            calc_second_order=self.second_order,
            scramble=True,
            seed=self.seed,
        )

    def points(self) -> list[dict[str, Any]]:
        """Every point of the design, in SALib's order, as parameter values.

        A float parameter is ``low + u (high - low)``; an int parameter
        ``low + floor(u (high - low + 1))``, so each of ``low .. high`` is equally likely.
        """
        unit = self.unit_points()
        columns = {}
        for k, (name, (low, high)) in enumerate(self.ranges.items()):
            u = unit[:, k]
            if self.kinds[name] is int:
                values = np.minimum(low + np.floor(u * (high - low + 1)), high)
                columns[name] = [int(v) for v in values]
            else:
                columns[name] = [float(v) for v in low + u * (high - low)]
        return [
            dict(zip(columns, row, strict=True)) for row in zip(*columns.values(), strict=True)
        ]

    def cases(self) -> list[dict[str, Any]]:
        """The distinct points, in order of first appearance: the sweep's cases."""
        seen: dict[tuple, dict[str, Any]] = {}
        for point in self.points():
            seen.setdefault(tuple(point.values()), point)
        return list(seen.values())

    def record(self) -> dict[str, Any]:
        """What ``sweep.json`` keeps of it: the settings and every point, in design order."""
        require_salib()
        from importlib.metadata import version

        return {
            "method": "sobol",
            "samples": self.samples,
            "seed": self.seed,
            "second_order": self.second_order,
            # the points' columns, in order (the ranges' keys come back sorted from JSON)
            "names": self.names,
            "ranges": {name: list(bounds) for name, bounds in self.ranges.items()},
            "kinds": {name: kind.__name__ for name, kind in self.kinds.items()},
            "salib": version("SALib"),
            "points": [list(p.values()) for p in self.points()],
        }


def load_design(section: Any, table: Mapping[str, Param] | None, model: str) -> SobolDesign:
    """Check a ``[design]`` section (the TOML table) against the model's parameters.

    Args:
        section: The section as read from the file.
        table: The model's ``PARAMETERS``.
        model: The model's name, for the messages.

    Raises:
        ValueError: For any mistake, one line naming the key and the actual value.
        MissingExtraError: When SALib is not installed.
    """
    if not isinstance(section, Mapping):
        raise ValueError(f"'design' must be a section [design], actual value: {section!r}")
    known = [*DESIGN_KEYS, "ranges"]
    unknown = [k for k in section if k not in known]
    if unknown:
        raise ValueError(
            f"[design] key {unknown[0]!r} is not known; known keys: {', '.join(known)}"
        )
    if "samples" not in section:
        raise ValueError("[design] key 'samples' is missing; write samples = N (a power of two)")
    values = {}
    for key, param in DESIGN_KEYS.items():
        try:
            values[key] = check_value(param, section.get(key, param.default))
        except (TypeError, ValueError) as exc:
            raise ValueError(f"[design] key {key!r}: {exc}") from None
    n = values["samples"]
    if n & (n - 1):
        raise ValueError(
            "[design] key 'samples' must be a power of two (the Sobol' sequence's balance "
            f"properties need it), actual value: {n}"
        )
    ranges, kinds = _ranges(section.get("ranges"), table, model)
    require_salib()
    return SobolDesign(
        ranges=ranges,
        kinds=kinds,
        samples=n,
        seed=values["seed"],
        second_order=values["second_order"],
    )


def _ranges(
    ranges: Any, table: Mapping[str, Param] | None, model: str
) -> tuple[dict[str, tuple[float, float]], dict[str, type]]:
    if not isinstance(ranges, Mapping) or not ranges:
        raise ValueError(
            "[design.ranges] must name at least one parameter with [low, high], actual "
            f"value: {ranges!r}"
        )
    out: dict[str, tuple[float, float]] = {}
    kinds: dict[str, type] = {}
    for name, bounds in ranges.items():
        where = f"[design.ranges] key {name!r}"
        param = None if table is None else table.get(name)
        if table is not None and param is None:
            raise ValueError(
                f"{where} is not a parameter of {model}; known parameters: {', '.join(table)}"
            )
        kind = param.kind if param is not None else float
        if kind not in (int, float):
            raise ValueError(f"{where} must be a number parameter, actual type: {kind.__name__}")
        ok = (
            isinstance(bounds, list)
            and len(bounds) == 2
            and all(isinstance(b, int | float) and not isinstance(b, bool) for b in bounds)
        )
        if not ok:
            raise ValueError(f"{where} must be [low, high], actual value: {bounds!r}")
        if kind is int and not all(isinstance(b, int) for b in bounds):
            raise ValueError(f"{where} must be [low, high] of integers, actual value: {bounds!r}")
        low, high = bounds
        if not (math.isfinite(low) and math.isfinite(high)) or not low < high:
            raise ValueError(f"{where} must have low < high, actual value: {bounds!r}")
        if param is not None:
            for bound in bounds:
                try:
                    check_value(param, kind(bound))
                except (TypeError, ValueError) as exc:
                    raise ValueError(f"{where}: {exc}") from None
        out[name] = (kind(low), kind(high))
        kinds[name] = kind
    return out, kinds
