"""Package attributes imported on first use, so that importing a package stays light.

A model package (``models.pursuit``) names its model class at the top for users and for sweep
files (``models.pursuit:PursuitModel``), but its submodules that only read results (the
experiment's figures and claims, used by ``seqq report``) should not pay for Mesa, numba and
the compiled kernel. :func:`lazy_exports` gives the package's ``__getattr__`` and ``__dir__``
(PEP 562)::

    __getattr__, __dir__ = lazy_exports(__name__, {"PursuitModel": "models.pursuit.model"})

:func:`moved_names` gives the ``__getattr__`` of a module whose names moved: each still works
for one release and warns (``DeprecationWarning``) with its new place, as PettingZoo does.
"""

from __future__ import annotations

import sys
import warnings
from collections.abc import Callable, Mapping
from importlib import import_module
from typing import Any

__all__ = ["MOVED", "lazy_exports", "moved_names"]

#: Every module's moved names, as :func:`moved_names` was given them: ``{module: {old: new}}``
#: (docs/upgrading.md lists them; a test checks that it lists each).
MOVED: dict[str, dict[str, str]] = {}


def lazy_exports(
    package: str, homes: Mapping[str, str]
) -> tuple[Callable[[str], Any], Callable[[], list[str]]]:
    """``__getattr__`` and ``__dir__`` for ``package``.

    Each name of ``homes`` is imported from its module (``homes[name]``) on first access and
    then kept in the package.
    """

    def __getattr__(name: str) -> Any:  # noqa: N807 (the module hook's own name)
        if name not in homes:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        value = getattr(import_module(homes[name]), name)
        setattr(sys.modules[package], name, value)
        return value

    def __dir__() -> list[str]:  # noqa: N807
        return sorted(set(vars(sys.modules[package])) | set(homes))

    return __getattr__, __dir__


def moved_names(
    module: str, moved: Mapping[str, str], fallback: Callable[[str], Any] | None = None
) -> Callable[[str], Any]:
    """``__getattr__`` for ``module``, whose names ``moved`` (old name to ``"pkg.mod.new"``).

    Each use of an old name warns with a ``DeprecationWarning`` naming the new one (at the
    user's line: ``stacklevel=2``) and gives the object at its new place; nothing is kept in
    ``module``, so every use warns. Other names go to ``fallback`` (another module hook, such
    as :func:`lazy_exports`' own), or raise :class:`AttributeError`. The names are kept in
    :data:`MOVED`.
    """
    MOVED[module] = dict(moved)

    def __getattr__(name: str) -> Any:  # noqa: N807 (the module hook's own name)
        if name not in moved:
            if fallback is not None:
                return fallback(name)
            raise AttributeError(f"module {module!r} has no attribute {name!r}")
        home, _, new = moved[name].rpartition(".")
        warnings.warn(
            f"{module}.{name} is deprecated and will be removed in the next release; "
            f"use {moved[name]}",
            DeprecationWarning,
            stacklevel=2,
        )
        return getattr(import_module(home), new)

    return __getattr__
