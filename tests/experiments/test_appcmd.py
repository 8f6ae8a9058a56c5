"""``seqq app``: which app it serves, and one-line errors before anything starts."""

from __future__ import annotations

import os
import re
import signal
import socket
import subprocess
import sys
from pathlib import Path

import pytest

from seqq.experiments import appcmd
from seqq.experiments.cli import main


class _Server:
    """Stands for the Solara server's process: records its command and the signals sent."""

    def __init__(self, command: list[str], commands: list, kill_me: bool) -> None:
        commands.append(command)
        self.signals: list[int] = []
        self.kill_me = kill_me
        _Server.last = self

    def wait(self) -> int:
        if self.kill_me:  # as `kill PID` of seqq app would, while the server runs
            os.kill(os.getpid(), signal.SIGTERM)
        return 0

    def send_signal(self, signum: int) -> None:
        self.signals.append(signum)


@pytest.fixture
def served(monkeypatch: pytest.MonkeyPatch) -> list[list[str]]:
    """The commands ``seqq app`` would run (none is run)."""
    commands: list[list[str]] = []
    monkeypatch.setattr(
        subprocess, "Popen", lambda command, **kwargs: _Server(command, commands, False)
    )
    monkeypatch.setattr(appcmd, "_check_listen", lambda host, port: None)  # a port in use here
    return commands


#: The real check of the port, which the fixture leaves out.
CHECK_LISTEN = appcmd._check_listen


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
    (tmp_path / "my_pages.py").write_text("app = None\n")  # the module the imports name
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


def test_a_module_of_a_package_in_the_current_folder(served, tmp_path, monkeypatch) -> None:
    monkeypatch.chdir(tmp_path)
    (tmp_path / "mypkg").mkdir()
    (tmp_path / "mypkg" / "__init__.py").write_text("")
    (tmp_path / "mypkg" / "app.py").write_text("page = None\n")
    assert main(["app", "mypkg.app"]) == 0
    assert main(["app", "mypkg"]) == 0
    assert [Path(c[4]) for c in served] == [tmp_path / "mypkg" / "app.py"] * 2


def test_a_busy_port_is_one_line_before_the_app_loads(served, capsys, monkeypatch) -> None:
    monkeypatch.setattr(appcmd, "_check_listen", CHECK_LISTEN)
    with socket.create_server(("localhost", 0)) as taken:
        port = taken.getsockname()[1]
        assert main(["app", "--port", str(port), "--no-open"]) == 2
    err = capsys.readouterr().err
    assert re.search(rf"--port: cannot listen on localhost:{port}: .*choose another --port", err)
    assert err.count("\n") == 1 and not served


def test_a_kill_of_seqq_app_stops_the_server_too(monkeypatch) -> None:
    commands: list = []
    monkeypatch.setattr(
        subprocess, "Popen", lambda command, **kwargs: _Server(command, commands, True)
    )
    monkeypatch.setattr(appcmd, "_check_listen", lambda host, port: None)
    before = signal.getsignal(signal.SIGTERM)
    assert main(["app", "--no-open"]) == 0
    assert _Server.last.signals == [signal.SIGTERM]
    assert signal.getsignal(signal.SIGTERM) is before  # put back


def test_an_app_file_that_imports_what_is_not_there_is_one_line(served, tmp_path, capsys) -> None:
    app = tmp_path / "app.py"
    app.write_text("import solara\nfrom nowhere_such_module.sub import x\npage = None\n")
    assert main(["app", str(app)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and not served
    assert "imports 'nowhere_such_module.sub' (line 2), which is not installed here" in err
    (tmp_path / "helpers.py").write_text("")  # a module beside the file is fine
    app.write_text("import solara\nimport helpers\nfrom . import x\npage = None\n")
    assert main(["app", str(app)]) == 0


def test_the_server_starts_without_mesas_own_hook_warning() -> None:
    env = appcmd._server_env()
    done = subprocess.run(
        [sys.executable, "-c", "import mesa.visualization"],
        env=env, capture_output=True, text=True, timeout=300, check=True,
    )  # fmt: skip
    assert "use_state" not in done.stderr  # Mesa 3.3 warns here without the filter
    assert "solara.validate_hooks" in env["PYTHONWARNINGS"]


def test_the_server_hides_solaras_banner_unless_the_user_set_it(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    monkeypatch.delenv("SOLARA_THEME_SHOW_BANNER", raising=False)
    assert appcmd._server_env()["SOLARA_THEME_SHOW_BANNER"] == "False"
    monkeypatch.setenv("SOLARA_THEME_SHOW_BANNER", "True")
    assert appcmd._server_env()["SOLARA_THEME_SHOW_BANNER"] == "True"
