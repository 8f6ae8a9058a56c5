"""A toolkit model's signature: its parameter table, and the defaults its ``__init__`` gives.

:class:`~seqq.toolkit.model.LearningModel` checks every parameter against the model's
``PARAMETERS`` table. Editors read the ``__init__`` methods instead (they follow
``**kwargs`` from a model's own ``__init__`` to the toolkit's), so a default written in a
model's ``__init__`` becomes the table's default for that class: the build,
``inspect.signature`` and ``--help`` then agree with what editors show.
:func:`mesa_arguments` turns Mesa's names for a model's settings (``rng=``, ``scenario=``)
into the table's.
"""

from __future__ import annotations

import dataclasses
import inspect
import numbers
from collections.abc import Mapping
from typing import Any

from seqq.params import Param, check_value, keyword_signature

__all__ = ["arguments", "honoured", "mesa_arguments", "signature"]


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
        TypeError, ValueError: A default the table gives fails the table's own check.
    """
    table = cls.PARAMETERS
    missing = [name for name in learning if name not in table]
    if missing:
        raise TypeError(
            f"{cls.__name__}.PARAMETERS lacks the learning parameters ({', '.join(missing)}): "
            "add **LEARNING_PARAMETERS to the table"
        )
    for name, param in table.items():
        if name not in learning or param is not learning[name]:  # the toolkit's are checked
            try:
                check_value(param, param.default)
            except (TypeError, ValueError) as exc:
                raise type(exc)(f"{cls.__name__}.PARAMETERS[{name!r}]'s default: {exc}") from None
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


def mesa_arguments(
    kwargs: dict[str, Any], table: Mapping[str, Param] | None = None
) -> dict[str, Any]:
    """A model's keyword arguments with Mesa's names for its settings turned into seqq's.

    - ``rng=`` (Mesa's name, the only one in Mesa 4) is the model's ``seed``; seqq takes an
      integer, which it records, so that the run can be repeated.
    - ``scenario=`` (a :class:`mesa.experimental.scenarios.Scenario`, Mesa 3.5; its page's
      Reset passes an empty one): its parameters are the model's, and its ``rng`` the seed.
      A parameter also given at its default in ``table`` (as an explicit signature passes
      every one) takes the scenario's value; given with another value, it is refused.

    Raises:
        TypeError: ``rng`` that is not an integer seed.
        ValueError: The same parameter given twice with two values.
    """
    given = dict(kwargs)
    scenario = given.pop("scenario", None)
    if scenario is not None:
        for name, value in vars(scenario).items():
            if name == "rng" and value is None:
                continue
            at_default = (
                table is not None and name in table and given.get(name) == (table[name].default)
            )
            if name in given and given[name] != value and not at_default:
                raise ValueError(
                    f"{name} is given twice, {given[name]!r} and the scenario's {value!r}"
                )
            given[name] = value
    if "rng" in given:
        rng = given.pop("rng")
        if rng is not None:
            if isinstance(rng, bool) or not isinstance(rng, numbers.Integral):
                raise TypeError(
                    "rng must be an integer seed (seqq records it, to repeat the run) or "
                    f"None, actual value: {rng!r}"
                )
            seed = given.get("seed")
            if seed is not None and seed != rng:
                raise ValueError(f"give seed or rng, not both; actual values: {seed}, {rng}")
            given["seed"] = int(rng)
    return given
