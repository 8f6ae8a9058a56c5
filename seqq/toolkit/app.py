"""App inputs for a model: SolaraViz's ``model_params`` made from the parameter table.

:func:`model_params` turns a model's ``PARAMETERS`` into the ``model_params`` of Mesa's
``SolaraViz``: a slider per number (its range from the table, or narrowed for the page), a
select per choice, a checkbox per switch, and on request a text input for the rest, so that
labels and ranges are written once. :func:`from_text` turns what was typed back into numbers.
The figures and the inspector that the apps show are in :mod:`seqq.toolkit.viz`.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from typing import Any

from seqq.params import Param, describe_range

__all__ = ["from_text", "initial_values", "model_params"]


def model_params(
    table: Mapping[str, Param],
    ranges: Mapping[str, tuple[float, float, float]] | None = None,
    fixed: Mapping[str, Any] | None = None,
    leave_out: Iterable[str] = ("knowledge",),
    *,
    labels: Mapping[str, str] | None = None,
    order: Iterable[str] = (),
    text: bool = False,
) -> dict[str, Any]:
    """SolaraViz's ``model_params`` for the parameters of ``table``.

    Args:
        table: The model's parameter table.
        ranges: ``name -> (min, max, step)`` for sliders narrower than the table allows (a
            slider over ``[1, 100000]`` is no use on a page). A number whose table range is
            unbounded or wider than a million needs one here, or it is left out.
        fixed: ``name -> value`` for parameters the page does not offer (passed as they are).
        leave_out: Parameters not offered and not passed (they keep their defaults).
        labels: ``name -> label`` (default: the table's one-line meaning, ``Param.help``).
        order: Names shown first, in this order; the rest follow in the table's order.
        text: Give a text input to every number that may be None or has no slider (no entry
            in ``ranges`` and no finite table range), and to every other parameter with no
            input (default False: such numbers are left out). :func:`from_text` reads them.

    Returns:
        ``name -> input``, then the fixed values.
    """
    ranges = dict(ranges or {})
    fixed = dict(fixed or {})
    labels = dict(labels or {})
    skip = set(leave_out) | set(fixed)
    names = [n for n in order if n in table] + [n for n in table if n not in set(order)]
    params: dict[str, Any] = {}
    for name in names:
        param = table[name]
        if name in skip:
            continue
        label = labels.get(name, param.help)
        if param.choices is not None:
            params[name] = {
                "type": "Select",
                "value": param.default,
                "values": list(param.choices),
                "label": label,
            }
        elif param.kind is bool:
            params[name] = {"type": "Checkbox", "value": param.default, "label": label}
        elif text and (param.allow_none or (name not in ranges and _table_range(param) is None)):
            # Solara's text input gives a string; from_text turns it into a number
            hint = " (empty: none)" if param.allow_none else ""
            value = "" if param.default is None else str(param.default)
            params[name] = {"type": "InputText", "value": value, "label": label + hint}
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


def initial_values(params: Mapping[str, Any]) -> dict[str, Any]:
    """The values a page's ``model_params`` start at, as Mesa passes them to the model."""
    return {
        name: spec["value"] if isinstance(spec, Mapping) and "type" in spec else spec
        for name, spec in params.items()
    }


def from_text(table: Mapping[str, Param], values: Mapping[str, Any]) -> dict[str, Any]:
    """Turn the text of numeric inputs into numbers; everything else is passed on as given.

    ``Model(seed="42")`` and ``Model(seed=42)`` give different random streams, so the seed typed
    into the app must become an ``int`` before the model sees it. Empty text (or "none") is
    None where the table allows None.

    Raises:
        ValueError: Text that is not a number, naming the parameter and its range.
    """
    out = dict(values)
    for name, value in values.items():
        param = table.get(name)
        if param is None or not isinstance(value, str) or param.choices is not None:
            continue
        if param.kind is not str:
            out[name] = _parse(param, value)
        elif param.allow_none and value.strip().lower() in ("", "none"):
            out[name] = None
    return out


def _parse(param: Param, text: str) -> int | float | None:
    """One number typed into a text input; empty (or ``None``) is None where allowed."""
    text = text.strip()
    if param.allow_none and text.lower() in ("", "none"):
        return None
    try:
        return int(text) if param.kind is int else float(text)
    except ValueError:
        none = " or empty" if param.allow_none else ""
        raise ValueError(
            f"{param.name} must be {describe_range(param)}{none}, actual value: {text!r}"
        ) from None


def _table_range(param: Param) -> tuple[float, float, float] | None:
    low, high = param.low, param.high
    if low is None or high is None or not math.isfinite(high - low) or high - low > 1e6:
        return None
    if param.kind is int:
        return int(low) + int(param.low_open), int(high) - int(param.high_open), 1
    step = (float(high) - float(low)) / 100.0
    return float(low) + step * param.low_open, float(high) - step * param.high_open, step
