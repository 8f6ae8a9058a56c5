"""``seqq app``: which app it serves, and one-line errors before anything starts."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

from seqq.experiments import appcmd
from seqq.experiments.cli import main


@pytest.fixture
def served(monkeypatch: pytest.MonkeyPatch) -> list[list[str]]:
    """The commands ``seqq app`` would run (none is run)."""
    commands: list[list[str]] = []
    monkeypatch.setattr(subprocess, "call", lambda command: commands.append(command) or 0)
    return commands


def test_the_pursuit_app_by_default_and_the_other_models_by_name(served) -> None:
    assert appcmd.app_names() == ["foraging", "pursuit"]
    assert main(["app", "--no-open"]) == 0
    assert main(["app", "foraging", "--port", "9000", "--host", "0.0.0.0"]) == 0
    pursuit, foraging = served
    assert pursuit[:4] == [sys.executable, "-m", "solara", "run"]
    assert Path(pursuit[4]).parts[-3:] == ("models", "pursuit", "app.py")
    assert pursuit[5:] == ["--host", "localhost", "--port", "8765", "--no-open"]
    assert Path(foraging[4]).parts[-3:] == ("models", "foraging", "app.py")
    assert foraging[5:] == ["--host", "0.0.0.0", "--port", "9000"]


def test_a_users_app_as_a_module_of_the_current_folder_or_a_file(
    served, tmp_path, monkeypatch
) -> None:
    monkeypatch.chdir(tmp_path)
    (tmp_path / "my_app.py").write_text("page = None\n")
    assert main(["app", "my_app"]) == 0
    assert main(["app", "my_app.py"]) == 0
    assert main(["app", "models.foraging.app"]) == 0
    assert main(["app", "models.foraging"]) == 0  # a package: its app.py
    assert [Path(c[4]) for c in served] == [
        tmp_path / "my_app.py",
        tmp_path / "my_app.py",
        appcmd.app_path("foraging"),
        appcmd.app_path("foraging"),
    ]
    assert str(tmp_path) not in sys.path  # looked for there, not left there


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["app", "nothing"], r"APP must be a model with an app \(foraging, pursuit\), a module, "
         r"a package with an app\.py or a \.py file, actual value: 'nothing'$"),
        (["app", "no/such.py"], r"APP: no such file, actual value: 'no/such.py'$"),
        (["app", "seqq"], r"APP must be .*, actual value: 'seqq'$"),  # a package without app.py
        (["app", "--port", "0"], r"--port must be in \[1, 65535\], actual value: 0$"),
        (["app", "--port", "x"], r"argument --port: invalid int value: 'x'$"),
        (["app", "--bogus"], r"unrecognized arguments: --bogus$"),
    ],
)  # fmt: skip
def test_bad_input_is_one_line_with_status_2(served, argv, message, capsys) -> None:
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and err.startswith("seqq app: error: "), err
    assert re.search(message, err), err
    assert not served


@pytest.mark.parametrize(
    ("source", "served_by"),
    [
        ("page = None\n", True),
        ("import solara\n\n@solara.component\ndef Page():\n    pass\n", True),
        ("from my_pages import app\n", True),
        ("from my_pages import *\n", True),  # may bring one: Solara says
        ("if True:\n    page = None\n", True),
        ("x = 1\n\ndef helper():\n    page = 2\n", False),  # inside a function: not served
        ("pages = [1]\n", False),
    ],
)
def test_an_app_file_must_define_what_solara_serves(
    served, tmp_path, monkeypatch, capsys, source: str, served_by: bool
) -> None:
    monkeypatch.chdir(tmp_path)
    (tmp_path / "an_app.py").write_text(source)
    assert main(["app", "an_app.py"]) == (0 if served_by else 2)
    assert bool(served) is served_by
    if not served_by:
        err = capsys.readouterr().err.strip()
        assert err == (
            "seqq app: error: APP must define a page for Solara (a top-level app, Page, page or "
            "routes; docs/toolkit.md, section 9, builds one), actual value: 'an_app.py' defines "
            "none"
        )


def test_an_app_file_that_does_not_parse_is_one_line(served, tmp_path, capsys) -> None:
    (tmp_path / "broken.py").write_text("def page(:\n")
    assert main(["app", str(tmp_path / "broken.py")]) == 2
    (line,) = capsys.readouterr().err.strip().splitlines()
    assert line.startswith("seqq app: error: APP: cannot read ") and "line 1" in line
    assert not served
