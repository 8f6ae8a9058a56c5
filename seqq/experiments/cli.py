"""The ``seqq`` command line.

``seqq run`` runs one model (the paper's pursuit model by default) and prints a table of its
trials; ``seqq sweep`` runs a sweep file. Every model flag comes from the model's declared
parameter table (:mod:`seqq.params`), so ``--help`` shows each default and allowed range, and a
bad value gets one line naming the parameter, the range and the value, with exit status 2.
"""

from __future__ import annotations

import argparse
import importlib
import importlib.util
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from seqq import __version__
from seqq.atomic import atomic_write, reason
from seqq.experiments.usage import (
    EXIT_BAD_INPUT,
    Parser,
    UsageError,
    import_module_here,
    output_file,
    output_folder,
)
from seqq.params import Param, describe_range

__all__ = ["load_model_class", "main"]

DEFAULT_MODEL = "models.pursuit:PursuitModel"

#: The modules a command imports beyond numpy, pandas and Mesa, checked before it does any work.
#: They are all dependencies of seqq; a missing one means an install made without them.
NEEDS = {
    "reproduce": ("matplotlib", "scipy"),
    "report": ("matplotlib", "scipy"),
    "app": ("solara", "ipyvuetify", "altair"),
    "sisl": ("pettingzoo", "pygame", "pymunk", "scipy"),
}
#: The extra that brings a command's modules, where one does: it is what the message names.
EXTRAS = {"sisl": "sisl"}

#: Short aliases the paper's users reach for first.
ALIASES = {"n_trials": ["--trials"], "knowledge": ["--load-knowledge"]}


def missing_modules(names: Sequence[str]) -> list[str]:
    """The modules of ``names`` that cannot be imported here."""
    return [name for name in names if importlib.util.find_spec(name) is None]


def load_model_class(spec: str) -> type:
    """Import ``"module:Class"`` and return the class.

    Raises:
        UsageError: When the spec is malformed, the module cannot be imported or the name is
            not a class.
    """
    module_name, sep, class_name = spec.partition(":")
    if not sep or not module_name or not class_name:
        raise UsageError(f"--model must look like 'module:Class', actual value: {spec!r}")
    if module_name.endswith(".py"):
        raise UsageError(
            f"--model names a module, not a file: write '{module_name[:-3]}:{class_name}', "
            f"actual value: {spec!r}"
        )
    try:
        module = import_module_here(module_name)
    except ImportError as exc:
        raise UsageError(f"--model: cannot import module {module_name!r}: {exc}") from None
    cls = getattr(module, class_name, None)
    if not isinstance(cls, type):
        raise UsageError(f"--model: {module_name!r} has no class {class_name!r}")
    import mesa

    if not issubclass(cls, mesa.Model):
        kind = "a Mesa Agent, not a Model" if issubclass(cls, mesa.Agent) else "not a Mesa Model"
        raise UsageError(
            "--model must name a model class (a Mesa Model, such as a LearningModel "
            f"subclass), actual value: {spec!r} ({kind})"
        )
    return cls


def _converter(param: Param) -> Callable[[str], Any]:
    """Turn a flag's text into the parameter's type; checks are the model's.

    A text that is no number of the parameter's type stays text, so that the model's check
    says what is wrong in the same words as for a number out of range.
    """

    def convert(text: str) -> Any:
        if param.allow_none and text.lower() == "none":
            return None
        try:
            if param.kind is int:
                return int(text)
            if param.kind is float:
                return float(text)
        except ValueError:
            pass  # stays text: the model's check says what is wrong
        return text

    convert.__name__ = param.kind.__name__
    return convert


def _positive_int(flag: str) -> Callable[[str], int]:
    def convert(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            value = 0
        if value < 1:
            raise argparse.ArgumentTypeError(
                f"{flag} must be an integer >= 1, actual value: {text!r}"
            )
        return value

    convert.__name__ = "int"
    return convert


def add_parameter_flags(parser: argparse.ArgumentParser, table: dict[str, Param]) -> None:
    """Add one ``--flag`` per declared parameter, with its default and range in the help."""
    group = parser.add_argument_group("model parameters")
    for name, param in table.items():
        flags = [f"--{name.replace('_', '-')}", *ALIASES.get(name, [])]
        help_text = f"{param.help}; {describe_range(param)} (default: {param.default})"
        if param.kind is bool:
            flag = flags[0]
            help_text = f"{param.help}; {flag} or --no-{flag[2:]} (default: {param.default})"
            group.add_argument(
                *flags, dest=name, action=argparse.BooleanOptionalAction, default=None,
                help=help_text,
            )  # fmt: skip
        else:
            group.add_argument(
                *flags, dest=name, type=_converter(param), default=None, help=help_text,
                metavar=name.upper(),
            )  # fmt: skip


def _model_kwargs(args: argparse.Namespace, table: dict[str, Param]) -> dict[str, Any]:
    return {n: getattr(args, n) for n in table if getattr(args, n, None) is not None}


def _write_frame(frame: Any, path: Path) -> None:
    if path.suffix == ".parquet":
        atomic_write(path, frame.to_parquet(index=False))
    else:
        atomic_write(path, frame.to_csv(index=False).encode())


# -- seqq run ------------------------------------------------------------------------------
def _run_parser(table: dict[str, Param]) -> Parser:
    parser = Parser(
        prog="seqq run",
        description="Run one model and print its trials (steps, completed) and a summary.",
    )
    parser.add_argument(
        "--model", default=DEFAULT_MODEL, help=f"model as module:Class (default: {DEFAULT_MODEL})"
    )
    parser.add_argument(
        "--out", type=Path, default=None,
        help="folder for steps and trials data (written atomically)",
    )  # fmt: skip
    parser.add_argument(
        "--format", choices=("csv", "parquet"), default="csv",
        help="file format for --out (default: csv)",
    )  # fmt: skip
    parser.add_argument(
        "--max-steps", type=_positive_int("--max-steps"), default=None,
        help="stop after this many steps even if trials remain (default: run all trials)",
    )  # fmt: skip
    parser.add_argument(
        "--save-knowledge", type=Path, default=None, metavar="FILE",
        help="after the run, save the team's knowledge to FILE (JSON, atomic; .gz compresses)",
    )  # fmt: skip
    parser.add_argument(
        "--progress", action=argparse.BooleanOptionalAction, default=None,
        help="show a progress bar (default: when stderr is a terminal)",
    )  # fmt: skip
    add_parameter_flags(parser, table)
    return parser


def run_command(argv: Sequence[str]) -> int:
    """``seqq run``: build the model from flags, run it, print and optionally save the data."""
    pre = Parser(add_help=False)
    pre.add_argument("--model", default=DEFAULT_MODEL)
    known, _ = pre.parse_known_args(argv)
    model_cls = load_model_class(known.model)
    table = getattr(model_cls, "PARAMETERS", {})
    args = _run_parser(table).parse_args(argv)
    kwargs = _model_kwargs(args, table)
    save_to = args.save_knowledge
    if save_to is not None:
        output_file(save_to, "--save-knowledge")
    resume = kwargs.get("resume") and kwargs.get("knowledge") is not None
    try:
        if resume and hasattr(model_cls, "from_checkpoint"):
            # the saved parameters, then the flags given (such as a larger --trials)
            others = {k: v for k, v in kwargs.items() if k not in ("knowledge", "resume")}
            model = model_cls.from_checkpoint(kwargs["knowledge"], **others)
        else:
            model = model_cls(**kwargs)
    except (TypeError, ValueError) as exc:
        raise UsageError(str(exc)) from None
    if save_to is not None and not hasattr(getattr(model, "knowledge", None), "save"):
        raise UsageError(f"--save-knowledge: {known.model} has no knowledge to save")
    if args.out is not None:  # before the run, so that no run's data is lost to it
        output_folder(args.out, "--out")
    progress = sys.stderr.isatty() if args.progress is None else args.progress
    start = time.perf_counter()
    _drive(model, args.max_steps, progress)
    elapsed = time.perf_counter() - start
    _print_summary(model, elapsed)
    if model.running:  # --max-steps stopped it, which the trials table does not show
        where = ""
        trial, n_trials = getattr(model, "trial", None), getattr(model, "n_trials", None)
        if trial is not None and n_trials is not None:
            ended = getattr(model, "trials_done", 0)
            where = f", in trial {trial} of {n_trials} ({ended} ended)"
        print(f"stopped by --max-steps {args.max_steps}{where}; the run had not finished")
    if args.out is not None:
        dc = model.datacollector
        steps = dc.get_model_vars_dataframe().rename_axis("Step").reset_index()
        frames = {"steps": steps, **{name: dc.get_table_dataframe(name) for name in dc.tables}}
        for name, frame in frames.items():
            path = args.out / f"{name}.{args.format}"
            try:
                _write_frame(frame, path)
            except OSError as exc:
                raise UsageError(f"--out: cannot write {str(path)!r}: {reason(exc)}") from None
        print(f"wrote {args.out}/steps.{args.format} and the tables {', '.join(dc.tables)}")
    if save_to is not None:
        try:
            model.knowledge.save(save_to)
        except (OSError, ValueError) as exc:
            where = str(save_to)
            raise UsageError(f"--save-knowledge: cannot write {where!r}: {reason(exc)}") from None
        print(f"wrote the knowledge to {save_to}")
    return 0


def _drive(model: Any, max_steps: int | None, progress: bool) -> None:
    """Step ``model`` until it stops (or ``max_steps``), with a progress bar over trials."""
    from tqdm import tqdm

    total = getattr(model, "n_trials", None)
    bar = tqdm(total=total, unit="trial", disable=not progress, file=sys.stderr)
    done = 0
    try:
        advance = getattr(model, "advance", None)
        chunk = getattr(model, "max_trial_steps", 1)
        while model.running and (max_steps is None or model.steps < max_steps):
            if callable(advance):  # up to a trial's length per call, then the bar moves
                limit = model.steps + chunk
                advance(limit if max_steps is None else min(limit, max_steps))
            else:
                model.step()
            now = getattr(model, "trials_done", 0)
            if now != done:
                bar.update(now - done)
                done = now
    finally:
        bar.close()


#: Columns of a trials table that the summary leaves out: the learner's and the clock's.
_BOOKKEEPING = ("trial_epsilon", "rules", "end_step")


def _print_summary(model: Any, elapsed: float) -> None:
    dc = model.datacollector
    if "trials" not in dc.tables:
        print(f"{model.steps} steps in {elapsed:.2f} s")
        return
    trials = dc.get_table_dataframe("trials")
    if len(trials):
        common = ("trial", "steps", "completed")
        own = [c for c in trials.columns if c not in (*common, *_BOOKKEEPING)]
        print(trials[[*common, *own]].to_string(index=False))
    done = int(trials["completed"].sum()) if len(trials) else 0
    line = f"{len(trials)} trials, {done} completed"
    if done:
        steps = trials.loc[trials["completed"], "steps"]
        line += f"; steps of completed trials: median {steps.median():g}, mean {steps.mean():.1f}"
    rules = getattr(model, "n_rules", None)
    if rules is not None:
        line += f"; {rules} rules"
    print(f"{line}; {model.steps} steps in {elapsed:.2f} s")


# -- entry point ---------------------------------------------------------------------------
def _commands() -> dict[str, tuple[str, Callable[[Sequence[str]], int]]]:
    return {
        "run": ("run one model and print its trials", run_command),
        "sweep": ("run a sweep file (TOML) into a results folder", _sweep_command),
        "reproduce": ("reproduce the paper: sweeps, figures, report", _reproduce_command),
        "report": ("build the report of a results folder", _report_command),
        "bench": (
            "benchmarks: speed, scaling and memory against Mesa's boid_flockers",
            lambda argv: importlib.import_module("benchmarks.bench").main(argv, prog="seqq bench"),
        ),
        "sisl": (
            "seqq's learners and a random policy on PettingZoo's SISL pursuit",
            lambda argv: importlib.import_module("seqq.experiments.sisl").main(argv),
        ),
        "app": (
            "serve the interactive Solara app",
            lambda argv: importlib.import_module("seqq.experiments.appcmd").app_command(argv),
        ),
    }


def _reproduce_command(argv: Sequence[str]) -> int:
    from seqq.experiments.reproduce import reproduce_command

    return reproduce_command(list(argv))


def _report_command(argv: Sequence[str]) -> int:
    from seqq.experiments.reportcmd import report_command

    return report_command(list(argv))


def _sweep_command(argv: Sequence[str]) -> int:
    from seqq.experiments.sweepfile import add_sweep_arguments, sweep_command

    parser = Parser(prog="seqq sweep", description="Run a sweep file into a results folder.")
    add_sweep_arguments(parser)
    return sweep_command(parser.parse_args(argv))


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``seqq`` console script; returns the exit status."""
    argv = list(sys.argv[1:] if argv is None else argv)
    commands = _commands()
    width = max(map(len, commands))
    usage = (
        "usage: seqq {"
        + ",".join(commands)
        + "} ...\n\n"
        + "\n".join(f"  {name:{width}s}  {text}" for name, (text, _) in commands.items())
    )
    if not argv or argv[0] in ("-h", "--help"):
        print(usage)
        print("\nRun 'seqq COMMAND --help' for a command's options.")
        return 0 if argv else EXIT_BAD_INPUT
    if argv[0] == "--version":
        print(f"seqq {__version__}")
        return 0
    name, rest = argv[0], argv[1:]
    if name not in commands:
        print(f"seqq: error: unknown command {name!r}; choose from {', '.join(commands)}",
              file=sys.stderr)  # fmt: skip
        return EXIT_BAD_INPUT
    missing = missing_modules(NEEDS.get(name, ()))
    if missing:
        extra = EXTRAS.get(name)
        fix = f'"seqq[{extra}]"' if extra else " ".join(missing)
        print(f"seqq {name}: error: needs {', '.join(missing)}, which are not installed; "
              f"install them with: pip install {fix}", file=sys.stderr)  # fmt: skip
        return EXIT_BAD_INPUT
    try:
        return commands[name][1](rest)
    except UsageError as exc:
        # one line even when the message quotes an argument with a line break in it
        print(f"seqq {name}: error: {' '.join(str(exc).split())}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        kept = (
            "; the finished runs are saved, and the same command again resumes from them"
            if name in ("sweep", "reproduce")
            else ""
        )
        print(f"seqq {name}: interrupted{kept}", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
