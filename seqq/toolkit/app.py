"""App pieces for a toolkit model: SolaraViz inputs made from the parameter table.

:func:`model_params` turns a model's ``PARAMETERS`` into the ``model_params`` of Mesa's
``SolaraViz``: a slider per number (its range from the table, or narrowed for the page), a
select per choice, a checkbox per switch, so that labels and ranges are written once.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from typing import Any

from seqq.params import Param

__all__ = ["model_params"]


def model_params(
    table: Mapping[str, Param],
    ranges: Mapping[str, tuple[float, float, float]] | None = None,
    fixed: Mapping[str, Any] | None = None,
    leave_out: Iterable[str] = ("knowledge",),
) -> dict[str, Any]:
    """SolaraViz's ``model_params`` for the parameters of ``table``.

    Args:
        table: The model's parameter table.
        ranges: ``name -> (min, max, step)`` for sliders narrower than the table allows (a
            slider over ``[1, 100000]`` is no use on a page). A number whose table range is
            unbounded or wider than a million needs one here, or it is left out.
        fixed: ``name -> value`` for parameters the page does not offer (passed as they are).
        leave_out: Parameters not offered and not passed (they keep their defaults).

    Returns:
        ``name -> input`` in the table's order, then the fixed values.
    """
    ranges = dict(ranges or {})
    fixed = dict(fixed or {})
    skip = set(leave_out) | set(fixed)
    params: dict[str, Any] = {}
    for name, param in table.items():
        if name in skip:
            continue
        label = name.replace("_", " ")  # short: a long label squeezes Mesa's slider away
        if param.choices is not None:
            params[name] = {
                "type": "Select",
                "value": param.default,
                "values": list(param.choices),
                "label": label,
            }
        elif param.kind is bool:
            params[name] = {"type": "Checkbox", "value": param.default, "label": label}
        elif param.kind in (int, float):
            bounds = ranges.get(name) or _table_range(param)
            if bounds is None:
                continue
            low, high, step = bounds
            value = param.default if param.default is not None else low
            params[name] = {
                "type": "SliderInt" if param.kind is int else "SliderFloat",
                "value": min(max(value, low), high),
                "min": low,
                "max": high,
                "step": step,
                "label": label,
            }
    params.update(fixed)
    return params


def _table_range(param: Param) -> tuple[float, float, float] | None:
    low, high = param.low, param.high
    if low is None or high is None or not math.isfinite(high - low) or high - low > 1e6:
        return None
    if param.kind is int:
        return int(low) + int(param.low_open), int(high) - int(param.high_open), 1
    step = (float(high) - float(low)) / 100.0
    return float(low) + step * param.low_open, float(high) - step * param.high_open, step
