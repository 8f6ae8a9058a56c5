"""``seqq report DIR``: the report of a reproduction folder, or of one sweep of any model."""

from __future__ import annotations

import sys
from pathlib import Path

from seqq.experiments.batch import MissingExtraError
from seqq.experiments.experiment import experiment_names, load_experiment
from seqq.experiments.report import build_report
from seqq.experiments.sweep_report import build_sweep_report, cut_runs_note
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
    parser.add_argument(
        "--experiment",
        default=None,
        help=f"the experiment ({', '.join(experiment_names())} or module:NAME); default: the "
        "one the folder's reproduce.json names, else the paper's (for a sweep folder: the one "
        "beside its model, if any)",
    )
    args = parser.parse_args(argv)
    try:
        experiment = None if args.experiment is None else load_experiment(args.experiment)
    except ValueError as exc:
        raise UsageError(f"--{exc}") from None
    if not args.folder.is_dir():
        raise UsageError(
            f"folder: no such folder: {str(args.folder)!r} (a folder written by seqq reproduce "
            "or seqq sweep)"
        )
    try:
        if (args.folder / "sweep.json").is_file():
            path = build_sweep_report(args.folder, experiment)
        else:
            path = build_report(args.folder, experiment, side_process=True)
    except (FileNotFoundError, ValueError, MissingExtraError) as exc:
        raise UsageError(str(exc)) from None
    print(f"wrote {path} and {path.with_suffix('.html')}")
    note = cut_runs_note(path.parent) if (args.folder / "sweep.json").is_file() else None
    if note:
        print(f"seqq report: warning: {note}", file=sys.stderr)
    return 0
