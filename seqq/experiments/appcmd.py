"""``seqq app``: serve a model's interactive Solara app (the pursuit model's by default).

It runs ``solara run`` on the app's file: ``seqq app`` serves ``models/pursuit/app.py``,
``seqq app foraging`` the foraging model's, found through the installed ``models`` package, so
it works from any folder; ``seqq app my_pkg.app`` or ``seqq app my_app.py`` serves your own
(a module is found in the current folder too, as ``seqq run --model`` finds one). Solara is
one of seqq's dependencies; ``seqq`` checks that it is there before it starts the command
(:data:`seqq.experiments.cli.NEEDS`).
"""

from __future__ import annotations

import importlib.util
import os
import signal
import socket
import subprocess
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from seqq.atomic import reason
from seqq.experiments.usage import Parser, UsageError

__all__ = ["app_command", "app_names", "app_path"]

#: The app ``seqq app`` serves when none is named.
DEFAULT_APP = "pursuit"


def _models_folder() -> Path:
    import models

    return Path(models.__file__).parent


def app_names() -> list[str]:
    """The models of the ``models`` package that have an app (``models/<name>/app.py``)."""
    return sorted(path.parent.name for path in _models_folder().glob("*/app.py"))


def app_path(app: str = DEFAULT_APP) -> Path:
    """The file of ``app``: a model's name, a module, a package's ``app.py``, or a file.

    A model's name is one of :func:`app_names`; a module or package is looked for in the
    current folder too.

    Raises:
        UsageError: One line naming what there is to choose from.
    """
    if app.endswith(".py"):
        file = Path(app)
        if not file.is_file():
            raise UsageError(f"APP: no such file, actual value: {app!r}")
        return file.resolve()
    if app.isidentifier():
        file = _models_folder() / app / "app.py"
        if file.is_file():
            return file
    try:
        spec = _find_module(app)
    except (ImportError, ValueError):
        spec = None
    file = Path(spec.origin) if spec is not None and spec.origin else None
    if file is not None and spec.submodule_search_locations is not None:
        file = file.with_name("app.py")  # a package: its app module, as the models have
    if file is None or file.suffix != ".py" or not file.is_file():
        raise UsageError(
            f"APP must be a model with an app ({', '.join(app_names())}), a module, a package "
            f"with an app.py or a .py file, actual value: {app!r}"
        )
    return file


#: The top-level names Solara serves a module by (``solara.autorouting``).
SERVED_NAMES = ("app", "Page", "page", "routes")


def _check_serves_something(file: Path, app: str) -> None:
    """Refuse a file that binds none of :data:`SERVED_NAMES` at its top level (read, not run).

    Solara would start and show an error page instead; a star import may bring one, so a
    file with one passes.
    """
    import ast

    try:
        tree = ast.parse(file.read_bytes(), filename=str(file))
    except (OSError, SyntaxError, ValueError) as exc:
        raise UsageError(f"APP: cannot read {str(file)!r}: {exc}") from None
    names: set[str] = set()
    for node in tree.body:
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef | ast.ClassDef):
            names.add(node.name)
        elif isinstance(node, ast.Import | ast.ImportFrom):
            for alias in node.names:
                if alias.name == "*":
                    return
                names.add(alias.asname or alias.name.partition(".")[0])
        elif isinstance(node, ast.Assign | ast.AnnAssign | ast.AugAssign):
            targets = node.targets if isinstance(node, ast.Assign) else [node.target]
            for target in targets:
                names.update(n.id for n in ast.walk(target) if isinstance(n, ast.Name))
        elif not isinstance(node, ast.Expr):  # if, try, with, for: names bound inside count
            names.update(
                n.id
                for n in ast.walk(node)
                if isinstance(n, ast.Name) and isinstance(n.ctx, ast.Store)
            )
    if not names & set(SERVED_NAMES):
        raise UsageError(
            f"APP must define a page for Solara (a top-level {', '.join(SERVED_NAMES[:3])} or "
            f"routes; docs/toolkit.md, section 9, builds one), actual value: {app!r} defines "
            "none"
        )
    _check_imports(tree, file)


def _check_imports(tree: Any, file: Path) -> None:
    """Refuse a file whose top-level imports name a module that is not there.

    Looked up, not imported: the usual reason an app fails to start, for which Solara would
    print a long traceback. A module beside the file counts (Solara runs it from there).
    """
    import ast

    for node in tree.body:
        if isinstance(node, ast.Import):
            modules = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom) and not node.level and node.module:
            modules = [node.module]
        else:
            continue
        for module in modules:
            top = module.partition(".")[0]
            beside = (file.parent / top).is_dir() or (file.parent / f"{top}.py").is_file()
            found = beside or _find_module(top) is not None
            if not found:
                raise UsageError(
                    f"APP: {str(file)!r} imports {module!r} (line {node.lineno}), which is not "
                    "installed here, nor beside the file"
                )


def _find_module(name: str) -> importlib.machinery.ModuleSpec | None:
    """``name``'s spec, looked for in the current folder too."""
    try:
        spec = importlib.util.find_spec(name)
    except ModuleNotFoundError:  # a dotted name whose package is only in the current folder
        spec = None
    if spec is None and os.getcwd() not in sys.path:
        sys.path.insert(0, os.getcwd())
        try:
            spec = importlib.util.find_spec(name)
        finally:
            sys.path.remove(os.getcwd())
    return spec


def _parser() -> Parser:
    parser = Parser(prog="seqq app", description="Serve a model's interactive Solara app.")
    parser.add_argument(
        "app",
        nargs="?",
        default=DEFAULT_APP,
        metavar="APP",
        help=f"a model with an app ({', '.join(app_names())}), a module such as my_pkg.app, "
        f"a package with an app.py, or an app file (default: {DEFAULT_APP})",
    )
    parser.add_argument("--port", type=int, default=8765, help="port to serve on (default: 8765)")
    parser.add_argument(
        "--host", default="localhost", help="host to listen on (default: localhost)"
    )
    parser.add_argument("--no-open", action="store_true", help="do not open a browser window")
    return parser


def app_command(argv: Sequence[str]) -> int:
    """Run ``solara run <app file> --host H --port N``; return its exit status.

    Raises:
        UsageError: Bad input (``seqq`` prints it in one line, exit status 2).
    """
    args = _parser().parse_args(list(argv))
    if not 0 < args.port < 65536:
        raise UsageError(f"--port must be in [1, 65535], actual value: {args.port}")
    file = app_path(args.app)
    _check_serves_something(file, args.app)
    _check_listen(args.host, args.port)
    command = [sys.executable, "-m", "solara", "run", str(file)]
    command += ["--host", args.host, "--port", str(args.port)]
    if args.no_open:
        command.append("--no-open")
    server = subprocess.Popen(command, env=_server_env())

    def forward(signum: int, frame: Any) -> None:  # a kill of seqq app stops the server too
        server.send_signal(signum)

    before = signal.signal(signal.SIGTERM, forward)
    try:
        return server.wait()
    except KeyboardInterrupt:  # the server got the terminal's SIGINT as well
        server.wait()
        return 130
    finally:
        signal.signal(signal.SIGTERM, before)


def _server_env() -> dict[str, str]:
    """The server's environment: Mesa 3.3's own rules-of-hooks warning and Solara's banner off.

    ``seqq`` filters it on import (``seqq/__init__.py``), but an app file imports Mesa's
    visualization before seqq; the filter goes in through ``PYTHONWARNINGS``, whose message
    field matches the warning's start, the path of Mesa's ``solara_viz.py`` (only warnings
    about Mesa's own components start so). Mesa 3.4 and later do not warn.

    Solara's "This website runs on Solara" banner is off unless the user set
    ``SOLARA_THEME_SHOW_BANNER``: it sits over the page's bottom right corner, where the
    apps draw a chart's axis.
    """
    env = dict(os.environ)
    env.setdefault("SOLARA_THEME_SHOW_BANNER", "False")
    spec = importlib.util.find_spec("mesa.visualization.solara_viz")
    origin = spec.origin if spec is not None else None
    if origin and "," not in origin and ":" not in origin:
        mesa_filter = f"ignore:{origin}:UserWarning:solara.validate_hooks"
        env["PYTHONWARNINGS"] = ",".join(filter(None, [env.get("PYTHONWARNINGS"), mesa_filter]))
    return env


def _check_listen(host: str, port: int) -> None:
    """One line, before the app loads, when ``host:port`` cannot be listened on (busy, say)."""
    try:
        with socket.create_server((host, port)):
            pass
    except OSError as exc:
        raise UsageError(
            f"--port: cannot listen on {host}:{port}: {reason(exc)} (another server there? "
            "choose another --port)"
        ) from None
