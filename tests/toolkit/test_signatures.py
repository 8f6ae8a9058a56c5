"""What editors, ``help()`` and ``--help`` show of a model's parameters is what runs."""

from __future__ import annotations

import argparse
import inspect
import re
from pathlib import Path

import jedi
import pytest

from models.foraging import ForagingModel
from models.pursuit import PursuitModel
from seqq.experiments.cli import add_parameter_flags
from seqq.params import Param
from seqq.toolkit import LEARNING_PARAMETERS, LearningModel

ROOT = Path(__file__).resolve().parents[2]

#: A user's model written as docs/toolkit.md writes one: its own parameters in __init__.
USER_MODEL = """
from seqq.toolkit import LEARNING_PARAMETERS, LearningModel, Param

PARAMETERS = {
    "n_robots": Param("n_robots", int, 6, "number of robots", low=1, high=100),
    "size": Param("size", int, 12, "grid side in cells", low=6, high=200),
    **LEARNING_PARAMETERS,
}


class UserModel(LearningModel):
    PARAMETERS = PARAMETERS

    def __init__(self, *, n_robots: int = 6, size: int = 12, **kwargs) -> None:
        super().__init__(n_robots=n_robots, size=size, **kwargs)
"""


def _jedi_defaults(code: str, path: Path | None = None) -> dict[str, str]:
    """Each parameter jedi shows for the call that ends ``code``, with its default's text."""
    (signature,) = jedi.Script(code, path=path, project=jedi.Project(ROOT)).get_signatures()
    shown = {}
    for param in signature.params:
        name, _, default = param.to_string().partition("=")
        shown[name.split(":")[0].strip()] = default.strip()
    return shown


def _as_written(table: dict, pytestconfig: pytest.Config) -> dict:
    """The table as the source declares it: ``--engine`` replaces the engine's default."""
    if pytestconfig.getoption("--engine") == "auto":
        return table
    return {name: param for name, param in table.items() if name != "engine"}


def _as_source(value: object) -> str:
    return f'"{value}"' if isinstance(value, str) else repr(value)


@pytest.mark.parametrize(
    ("code", "table"),
    [
        ("from models.pursuit import PursuitModel\nPursuitModel(", PursuitModel.PARAMETERS),
        ("from models.foraging import ForagingModel\nForagingModel(", ForagingModel.PARAMETERS),
    ],
)
def test_editors_see_every_parameter_and_its_default(
    code: str, table: dict, pytestconfig: pytest.Config
) -> None:
    shown = _jedi_defaults(code)
    for name, param in _as_written(table, pytestconfig).items():
        assert shown.get(name) == _as_source(param.default), name


def test_editors_see_the_parameters_of_a_users_model(tmp_path: Path) -> None:
    module = tmp_path / "user_model.py"
    module.write_text(USER_MODEL)
    shown = _jedi_defaults(USER_MODEL + "\nUserModel(", module)
    assert shown["n_robots"] == "6" and shown["size"] == "12"
    for name, param in LEARNING_PARAMETERS.items():
        assert shown.get(name) == _as_source(param.default), name


def test_the_toolkits_editor_signature_is_its_table() -> None:
    source = inspect.getsource(LearningModel)
    stub = re.search(r"if TYPE_CHECKING:.*?def __init__\((.*?)\) -> None: \.\.\.", source, re.S)
    assert stub is not None
    defaults = dict(re.findall(r"^\s+(\w+): [^=\n]+ = (.+),$", stub.group(1), re.M))
    assert defaults == {n: _as_source(p.default) for n, p in LEARNING_PARAMETERS.items()}


# -- the docstrings agree with the tables -----------------------------------------------------
def _args(doc: str) -> dict[str, str]:
    """The entries of a Google-style ``Args:`` section, name -> text."""
    section = re.search(r"^Args:\n(.*?)(?:\n\n[A-Z]\w*:|\Z)", inspect.cleandoc(doc), re.S | re.M)
    entries: dict[str, str] = {}
    name = None
    for line in section.group(1).split("\n"):
        entry = re.match(r"^    (\*{0,2}\w+): (.*)", line)
        if entry:
            name = entry.group(1)
            entries[name] = entry.group(2)
        elif name:
            entries[name] += " " + line.strip()
    return entries


def _shown(value: object) -> str:
    if isinstance(value, str):
        return f'``"{value}"``'
    if isinstance(value, float) and value.is_integer():
        return str(int(value))
    return str(value)


@pytest.mark.parametrize(
    ("cls", "table"),
    [
        (PursuitModel, PursuitModel.PARAMETERS),
        (
            ForagingModel,
            {k: v for k, v in ForagingModel.PARAMETERS.items() if k not in LEARNING_PARAMETERS},
        ),
        (LearningModel, LEARNING_PARAMETERS),
    ],
)
def test_the_docstring_names_every_parameter_with_the_tables_default(
    cls, table, pytestconfig: pytest.Config
) -> None:
    entries = _args(cls.__doc__)
    assert [n for n in entries if not n.startswith("*") and n not in table] == []
    for name, param in _as_written(table, pytestconfig).items():
        assert f"(default {_shown(param.default)}" in entries[name], name


# -- a subclass's own defaults ----------------------------------------------------------------
class Small(ForagingModel):
    """Three robots by default, as a Mesa user writes it."""

    def __init__(self, n_robots: int = 3, **kwargs) -> None:
        super().__init__(n_robots=n_robots, **kwargs)


def test_a_subclass_default_holds_for_the_build_the_signature_and_help() -> None:
    assert Small(seed=1).params["n_robots"] == 3
    assert len(Small(seed=1).robots) == 3
    assert Small(seed=1, n_robots=4).params["n_robots"] == 4
    assert inspect.signature(Small).parameters["n_robots"].default == 3
    assert Small.PARAMETERS["n_robots"].default == 3
    assert ForagingModel.PARAMETERS["n_robots"].default == 10
    parser = argparse.ArgumentParser()
    add_parameter_flags(parser, Small.PARAMETERS)
    (flag,) = [a for a in parser._actions if a.dest == "n_robots"]
    assert flag.help.endswith("(default: 3)")


def test_a_subclass_default_out_of_range_is_refused_at_once() -> None:
    with pytest.raises(ValueError, match=r"^Bad.__init__'s default: n_robots must be .*: 0$"):

        class Bad(ForagingModel):
            def __init__(self, n_robots: int = 0, **kwargs) -> None:
                super().__init__(n_robots=n_robots, **kwargs)


def test_a_learning_default_changed_only_in_the_table_is_refused() -> None:
    table = {**LEARNING_PARAMETERS, "n_trials": Param("n_trials", int, 7, "trials", low=1)}
    with pytest.raises(TypeError, match=r"declare n_trials=7 in Seven\.__init__"):

        class Seven(LearningModel):
            PARAMETERS = table


def test_a_table_without_the_learning_parameters_says_so() -> None:
    with pytest.raises(TypeError, match=r"lacks the learning parameters .*LEARNING_PARAMETERS"):

        class Bare(LearningModel):
            PARAMETERS = {"n": Param("n", int, 1, "n", low=1)}  # noqa: RUF012
