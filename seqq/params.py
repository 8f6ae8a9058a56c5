"""Declared parameters: one table of allowed values, one helper that checks them.

A model declares its parameters once, as a mapping of name to :class:`Param`. The same table
validates constructor arguments, builds the command line's flags, checks sweep files and
gives the app its sliders, so an allowed range is written in exactly one place.
"""

from __future__ import annotations

import inspect
import math
import numbers
import os
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

__all__ = ["Param", "check_value", "check_values", "describe_range", "keyword_signature"]


@dataclass(frozen=True)
class Param:
    """One declared parameter.

    Attributes:
        name: The keyword argument's name.
        kind: ``int``, ``float``, ``bool`` or ``str``. An int is accepted where a float is
            declared; a bool is never accepted as a number.
        default: The default value.
        help: One line saying what the parameter means.
        low: Smallest allowed value for numbers, or None for no bound.
        high: Largest allowed value for numbers, or None for no bound.
        low_open: True when ``low`` itself is excluded.
        high_open: True when ``high`` itself is excluded.
        choices: The allowed values of a ``str`` parameter.
        allow_none: True when None is also allowed.
        accepts: Other types accepted as they are, besides ``kind`` (for example
            ``os.PathLike`` for a file, or a loaded object); the command line and sweep
            files still give a ``kind``.
    """

    name: str
    kind: type
    default: Any
    help: str
    low: float | None = None
    high: float | None = None
    low_open: bool = False
    high_open: bool = False
    choices: tuple[str, ...] | None = None
    allow_none: bool = False
    accepts: tuple[type, ...] = ()


def describe_range(param: Param) -> str:
    """Say in words which values ``param`` allows, for error messages and ``--help``."""
    accepts = param.accepts  # the other types it takes, said after the kind's values
    if param.choices is not None:
        text = "one of " + ", ".join(repr(c) for c in param.choices)
    elif param.kind is bool:
        text = "True or False"
    elif param.low is None and param.high is None:
        if param.accepts:  # "a str, os.PathLike or SharedKnowledge": the others said here
            *first, last = [_type_name(t) for t in (param.kind, *param.accepts)]
            text = f"a {', '.join(first)} or {last}"
            accepts = ()
        else:
            text = f"any {param.kind.__name__}"
    else:
        left = "(" if param.low_open or param.low is None else "["
        right = ")" if param.high_open or param.high is None else "]"
        low = "-inf" if param.low is None else _fmt(param.low)
        high = "inf" if param.high is None else _fmt(param.high)
        noun = "an integer" if param.kind is int else "a number"
        text = f"{noun} in {left}{low}, {high}{right}"
    text += "".join(f" or {_type_name(t)}" for t in accepts)
    if param.allow_none:
        text += ", or None"
    return text


def _type_name(kind: type) -> str:
    return "os.PathLike" if kind is os.PathLike else kind.__name__


def _fmt(x: float) -> str:
    return str(int(x)) if float(x).is_integer() else repr(x)


def check_value(param: Param, value: Any) -> Any:
    """Check one value against its declaration and return it in canonical form.

    Args:
        param: The declaration.
        value: The value given by the user.

    Returns:
        The value, with an int given for a float parameter converted to float.

    Raises:
        TypeError: When the value has the wrong type.
        ValueError: When the value has the right type but lies outside the allowed range.
    """
    if value is None:
        if param.allow_none:
            return None
        raise TypeError(f"{param.name} must be {describe_range(param)}, actual value: None")
    if param.accepts and isinstance(value, param.accepts):
        return value
    expected = describe_range(param)
    if param.kind is bool:
        if not isinstance(value, bool | _np_bool()):
            raise TypeError(f"{param.name} must be {expected}, actual value: {value!r}")
        return bool(value)
    if param.kind is str:
        if not isinstance(value, str):
            raise TypeError(f"{param.name} must be {expected}, actual value: {value!r}")
        if param.choices is not None and value not in param.choices:
            raise ValueError(f"{param.name} must be {expected}, actual value: {value!r}")
        return value
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise TypeError(f"{param.name} must be {expected}, actual value: {value!r}")
    if param.kind is int:
        if not isinstance(value, numbers.Integral):
            raise TypeError(f"{param.name} must be {expected}, actual value: {value!r}")
        value = int(value)
    else:
        value = float(value)
        if math.isnan(value):
            raise ValueError(f"{param.name} must be {expected}, actual value: nan")
    too_low = param.low is not None and (
        value < param.low or (param.low_open and value == param.low)
    )
    too_high = param.high is not None and (
        value > param.high or (param.high_open and value == param.high)
    )
    if too_low or too_high or (param.kind is float and math.isinf(value)):
        raise ValueError(f"{param.name} must be {expected}, actual value: {value!r}")
    return value


def check_values(table: Mapping[str, Param], values: Mapping[str, Any]) -> dict[str, Any]:
    """Check a set of keyword arguments against a table; fill in the defaults.

    Args:
        table: The declared parameters, by name.
        values: The values given; names missing here take their default.

    Returns:
        Every declared parameter with its checked value.

    Raises:
        TypeError: For an unknown name or a value of the wrong type.
        ValueError: For a value out of range.
    """
    unknown = sorted(set(values) - set(table))
    if unknown:
        raise TypeError(f"unknown parameter {unknown[0]!r}; known parameters: {', '.join(table)}")
    return {
        name: check_value(param, values.get(name, param.default)) for name, param in table.items()
    }


def keyword_signature(table: Mapping[str, Param]) -> inspect.Signature:
    """The keyword-only signature of a constructor that takes the parameters of ``table``.

    A model whose ``__init__`` takes ``**kwargs`` sets it as the class's ``__signature__``, so
    that ``help()``, :func:`inspect.signature` and editors that ask at run time list every
    parameter with its default, in the table's order.
    """
    return inspect.Signature(
        [
            inspect.Parameter(name, inspect.Parameter.KEYWORD_ONLY, default=param.default)
            for name, param in table.items()
        ]
    )


def _np_bool() -> type:
    import numpy as np

    return np.bool_
