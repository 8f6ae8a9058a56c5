"""``seqq report DIR``: the report of a reproduction folder, or of one sweep of any model."""

from __future__ import annotations

from pathlib import Path

from seqq.experiments.report import build_report
from seqq.experiments.sweep_report import build_sweep_report
from seqq.experiments.usage import Parser, UsageError

__all__ = ["report_command"]


def report_command(argv: list[str]) -> int:
    """``seqq report DIR``: build the report of a results folder."""
    parser = Parser(prog="seqq report", description="Build the report of a results folder.")
    parser.add_argument(
        "folder",
        type=Path,
        help="a folder written by seqq reproduce, or one sweep's folder (seqq sweep): any "
        "model's comparison of algorithms",
    )
    args = parser.parse_args(argv)
    try:
        if (args.folder / "sweep.json").is_file():
            path = build_sweep_report(args.folder)
        else:
            path = build_report(args.folder, side_process=True)
    except (FileNotFoundError, ValueError) as exc:
        raise UsageError(str(exc)) from None
    print(f"wrote {path} and {path.with_suffix('.html')}")
    return 0
