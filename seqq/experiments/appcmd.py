"""``seqq app``: serve the pursuit model's interactive Solara app.

It runs ``solara run`` on ``models/pursuit/app.py``, found through the installed ``models``
package, so it works from any folder. Solara is one of seqq's dependencies; ``seqq`` checks
that it is there before it starts the command (:data:`seqq.experiments.cli.NEEDS`).
"""

from __future__ import annotations

import argparse
import subprocess
import sys
from collections.abc import Sequence
from pathlib import Path

from seqq.experiments.usage import EXIT_BAD_INPUT

__all__ = ["app_command", "app_path"]


def app_path() -> Path:
    """The file of the pursuit model's app."""
    import models.pursuit

    return Path(models.pursuit.__file__).with_name("app.py")


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="seqq app", description="Serve the pursuit model's interactive Solara app."
    )
    parser.add_argument("--port", type=int, default=8765, help="port to serve on (default: 8765)")
    parser.add_argument(
        "--host", default="localhost", help="host to listen on (default: localhost)"
    )
    parser.add_argument("--no-open", action="store_true", help="do not open a browser window")
    return parser


def app_command(argv: Sequence[str]) -> int:
    """Run ``solara run <app.py> --host H --port N``; return its exit status."""
    args = _parser().parse_args(list(argv))
    if not 0 < args.port < 65536:
        print(
            f"seqq app: error: --port must be in [1, 65535], actual value: {args.port}",
            file=sys.stderr,
        )
        return EXIT_BAD_INPUT
    command = [
        sys.executable,
        "-m",
        "solara",
        "run",
        str(app_path()),
        "--host",
        args.host,
        "--port",
        str(args.port),
    ]
    if args.no_open:
        command.append("--no-open")
    try:
        return subprocess.call(command)
    except KeyboardInterrupt:
        return 130
