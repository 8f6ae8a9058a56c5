"""seqq.lazy: package attributes imported on first use."""

from __future__ import annotations

import sys
import types

import pytest

from seqq.lazy import lazy_exports


def test_a_name_is_imported_on_first_use_and_then_kept(monkeypatch: pytest.MonkeyPatch) -> None:
    package = types.ModuleType("fake_package")
    monkeypatch.setitem(sys.modules, "fake_package", package)
    package.__getattr__, package.__dir__ = lazy_exports("fake_package", {"Fraction": "fractions"})
    assert "Fraction" not in vars(package) and "Fraction" in dir(package)
    from fake_package import Fraction  # type: ignore[import-not-found]

    assert Fraction(1, 2) * 2 == 1
    assert vars(package)["Fraction"] is Fraction


def test_an_unknown_name_is_an_attribute_error(monkeypatch: pytest.MonkeyPatch) -> None:
    package = types.ModuleType("fake_package")
    monkeypatch.setitem(sys.modules, "fake_package", package)
    package.__getattr__, package.__dir__ = lazy_exports("fake_package", {})
    with pytest.raises(AttributeError, match="module 'fake_package' has no attribute 'Model'"):
        package.Model  # noqa: B018
