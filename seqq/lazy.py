"""Package attributes imported on first use, so that importing a package stays light.

A model package (``models.pursuit``) names its model class at the top for users and for sweep
files (``models.pursuit:PursuitModel``), but its submodules that only read results (the
experiment's figures and claims, used by ``seqq report``) should not pay for Mesa, numba and
the compiled kernel. :func:`lazy_exports` gives the package's ``__getattr__`` and ``__dir__``
(PEP 562)::

    __getattr__, __dir__ = lazy_exports(__name__, {"PursuitModel": "models.pursuit.model"})
"""

from __future__ import annotations

import sys
from collections.abc import Callable, Mapping
from importlib import import_module
from typing import Any

__all__ = ["lazy_exports"]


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
