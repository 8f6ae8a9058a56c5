"""A toolkit model's signature: its parameter table, and the defaults its ``__init__`` gives.

:class:`~seqq.toolkit.model.LearningModel` checks every parameter against the model's
``PARAMETERS`` table. Editors read the ``__init__`` methods instead (they follow
``**kwargs`` from a model's own ``__init__`` to the toolkit's), so a default written in a
model's ``__init__`` becomes the table's default for that class: the build,
``inspect.signature`` and ``--help`` then agree with what editors show.
"""

from __future__ import annotations

import dataclasses
import inspect
from collections.abc import Mapping
from typing import Any

from seqq.params import Param, check_value, keyword_signature

__all__ = ["arguments", "honoured", "signature"]


def arguments(values: dict[str, Any]) -> dict[str, Any]:
    """A model's own parameters, from ``locals()``, to pass on to ``LearningModel.__init__``.

    Called first thing in an ``__init__`` with keyword parameters and ``**kwargs``:
    ``super().__init__(**arguments(locals()), **kwargs)`` passes every parameter but ``self``
    (editors follow ``**kwargs`` to the toolkit's learning parameters).
    """
    return {k: v for k, v in values.items() if k not in ("self", "__class__", "kwargs")}


def _own_inits(cls: type, base: type) -> list[tuple[type, Any]]:
    """The ``__init__`` methods the classes between ``cls`` and LearningModel define."""
    inits = []
    for klass in cls.__mro__:
        if klass is base:
            break
        init = klass.__dict__.get("__init__")
        if init is not None:
            inits.append((klass, init))
    return inits


_VARIADIC = (inspect.Parameter.VAR_POSITIONAL, inspect.Parameter.VAR_KEYWORD)


def _declared(cls: type, base: type) -> dict[str, Any]:
    """The defaults the subclasses' own ``__init__`` give, the most derived first."""
    declared: dict[str, Any] = {}
    for _, init in _own_inits(cls, base):
        for param in list(inspect.signature(init).parameters.values())[1:]:
            if param.kind not in _VARIADIC and param.default is not param.empty:
                declared.setdefault(param.name, param.default)
    return declared


def honoured(cls: type, base: type, learning: Mapping[str, Param]) -> dict[str, Param]:
    """``cls.PARAMETERS`` with the defaults its ``__init__`` declares; checked once.

    Raises:
        TypeError: The table lacks the learning parameters, or changes a learning default
            that no ``__init__`` of the model declares (editors would show the toolkit's).
        ValueError: A default an ``__init__`` declares is out of the table's range.
    """
    table = cls.PARAMETERS
    missing = [name for name in learning if name not in table]
    if missing:
        raise TypeError(
            f"{cls.__name__}.PARAMETERS lacks the learning parameters ({', '.join(missing)}): "
            "add **LEARNING_PARAMETERS to the table"
        )
    declared = _declared(cls, base)
    changed = {}
    for name, default in declared.items():
        param = table.get(name)
        if param is None or default == param.default:
            continue
        try:
            check_value(param, default)
        except (TypeError, ValueError) as exc:
            raise type(exc)(f"{cls.__name__}.__init__'s default: {exc}") from None
        changed[name] = dataclasses.replace(param, default=default)
    for name, param in learning.items():
        own = changed.get(name, table[name])
        if own.default != param.default and name not in declared:
            raise TypeError(
                f"{cls.__name__}.PARAMETERS gives {name} the default {own.default!r}, the "
                f"toolkit's is {param.default!r}: declare {name}={own.default!r} in "
                f"{cls.__name__}.__init__, so that editors show it"
            )
    if not changed:
        return table
    return {name: changed.get(name, param) for name, param in table.items()}


def signature(cls: type, base: type) -> inspect.Signature:
    """The model's keyword signature: its table, after any other parameter its __init__ takes."""
    table = cls.PARAMETERS
    extra = []
    inits = _own_inits(cls, base)
    if inits:
        params = list(inspect.signature(inits[0][1]).parameters.values())[1:]
        extra = [p for p in params if p.kind not in _VARIADIC and p.name not in table]
    keywords = list(keyword_signature(table).parameters.values())
    return inspect.Signature([*extra, *keywords])
