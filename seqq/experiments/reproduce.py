"""Reproduce an experiment: run its sweeps and its recording step, then build its report.

``seqq reproduce [--experiment NAME] [--quick] [--all] [--out DIR]`` (and ``make
reproduce``) runs, into ``DIR`` (``results/<main sweep>`` by default):

1. the experiment's sweeps (:class:`seqq.experiments.experiment.Experiment`), the default
   ones, or with ``--all`` every one; for the paper (the default experiment) that is
   ``batch/paper.toml``, and with ``--all`` also the convex-hull surround rule and the
   ablation;
2. its recording step, if it has one, beside the sweeps (the paper's: one run per algorithm
   that records every robot's position in the first 20 trials, Figure 3);
3. :func:`seqq.experiments.report.build_report` on the folder, which works on the data
   alone, so a sweep run on a cluster can be reported on a laptop with ``seqq report DIR``.

``--quick`` keeps the pipeline and shrinks the work (the experiment's ``quick`` settings; the
paper's: 3 replicates of 4 trials of at most 120 steps) for smoke tests. Runs resume: running
the command again into the same folder skips the runs already done.
"""

from __future__ import annotations

import importlib
import importlib.util
import json
import os
import sys
import time
from collections.abc import Iterator, Mapping
from concurrent.futures import Executor, Future, ThreadPoolExecutor
from contextlib import contextmanager
from dataclasses import replace
from importlib import resources
from pathlib import Path
from typing import Any

from seqq.experiments.batch import MissingExtraError, local_processes
from seqq.experiments.experiment import (
    DEFAULT_EXPERIMENT,
    STANDALONE,
    Experiment,
    Recording,
    Standalone,
    experiment_names,
    load_experiment,
)
from seqq.experiments.sweepfile import SweepSpec, load_sweep

__all__ = ["ReproduceError", "reproduce", "reproduce_command", "sweep_spec"]


class ReproduceError(RuntimeError):
    """Some runs of the reproduction failed; the message says where their records are."""


def sweep_spec(experiment: Experiment, name: str, *, quick: bool = False) -> SweepSpec:
    """The sweep ``name`` of ``experiment``, shrunk by its ``quick`` settings when ``quick``.

    Raises:
        ValueError: When the sweep file runs another model than the experiment's.
    """
    path = resources.files("batch") / experiment.sweeps[name]
    with resources.as_file(path) as file:
        spec = load_sweep(file)
    if spec.model != experiment.model:
        raise ValueError(
            f"{experiment.sweeps[name]}: model must be {experiment.model!r}, the experiment "
            f"{experiment.name}'s, actual value: {spec.model!r}"
        )
    if not quick:
        return spec
    small = experiment.quick
    fixed = {**spec.fixed, "n_trials": small.n_trials, "max_trial_steps": small.max_trial_steps}
    design = spec.design
    if design is not None and small.samples is not None:
        design = replace(design, samples=small.samples)
    return replace(
        spec,
        fixed=fixed,
        design=design,
        replicates=small.replicates,
        max_steps=small.n_trials * small.max_trial_steps + 1,
    )


def _record(recording: Recording, out: Path, spec: SweepSpec) -> tuple[float, Mapping]:
    """Run a recording step; its seconds and the figures it drew."""
    t0 = time.perf_counter()
    drawn = recording.run(out, spec)
    return time.perf_counter() - t0, drawn


def _warm_up(spec: SweepSpec) -> None:
    """Run a tiny model of the sweep first.

    A compiled engine then compiles (or loads its cache) once, here, rather than in every
    worker at the same time.
    """
    params = {**spec.fixed, "n_trials": 1, "max_trial_steps": 2, "seed": 0}
    params = {k: v[0] if isinstance(v, list) else v for k, v in params.items()}
    for algorithm in spec.sweep.get("algorithm", [None]):
        chosen = {} if algorithm is None else {"algorithm": algorithm}
        spec.model_cls(**params, **chosen).step()


@contextmanager
def _workers(executor: Executor | None, number_processes: int | None) -> Iterator[Executor | None]:
    """The executor the sweeps share: the one given, or local worker processes.

    None (each run in this process) for one process.
    """
    if executor is not None or number_processes == 1:
        yield executor
        return
    with local_processes(number_processes or os.cpu_count() or 1) as pool:
        yield pool


def reproduce(
    out: str | Path | None = None,
    *,
    experiment: Experiment | str = DEFAULT_EXPERIMENT,
    quick: bool = False,
    sweeps: tuple[str, ...] | None = None,
    number_processes: int | None = None,
    executor: Executor | None = None,
    display_progress: bool = True,
) -> Path:
    """Run the whole reproduction into ``out`` and build its report; return the report's path.

    Args:
        out: The results folder (default ``results/<main sweep>``: ``results/paper``).
        experiment: The experiment, or its name for
            :func:`~seqq.experiments.experiment.load_experiment` (default: the paper's).
        quick: Shrink the work for a smoke test (the experiment's ``quick`` settings).
        sweeps: Names of the experiment's sweeps to run (default: its default sweeps); the
            main sweep always runs.
        number_processes: Local worker processes (default: one per core).
        executor: Any :class:`concurrent.futures.Executor` instead of local processes.
        display_progress: Show progress bars and summaries.

    Raises:
        ValueError: An unknown experiment or sweep name.
        ReproduceError: Some runs failed; no report was built.
    """
    from seqq.experiments.report import build_report

    # recorded, for seqq report DIR to find the experiment again
    name = experiment if isinstance(experiment, str) else experiment.name
    if isinstance(experiment, str):
        experiment = load_experiment(experiment)
    sweeps = experiment.default_sweeps if sweeps is None else sweeps
    unknown = sorted(set(sweeps) - set(experiment.sweeps))
    if unknown:
        raise ValueError(
            f"sweeps must be among {', '.join(experiment.sweeps)}, actual value: {unknown}"
        )
    out = Path(f"results/{experiment.main}" if out is None else out)
    out.mkdir(parents=True, exist_ok=True)
    timings: dict[str, float] = {}
    failed: dict[str, int] = {}
    started = time.time()
    chosen = [n for n in experiment.sweeps if n == experiment.main or n in sweeps]
    main = sweep_spec(experiment, experiment.main, quick=quick)
    _warm_up(main)
    # the recording step goes alongside the sweeps, in a thread of this process, which
    # otherwise only waits for the workers (and has everything imported already); the
    # sweeps share one set of worker processes, which start (and import) once
    with ThreadPoolExecutor(1) as side, _workers(executor, number_processes) as pool:
        recording = experiment.recording
        job: Future | None = None
        if recording is not None:
            job = side.submit(_record, recording, out, main)
        for sweep in chosen:
            spec = sweep_spec(experiment, sweep, quick=quick)
            t0 = time.perf_counter()
            if display_progress:
                print(f"[{sweep}] {spec.description}", file=sys.stderr)
            summary = spec.run(
                out / "sweeps" / sweep,
                executor=pool,
                # the shared workers are sized already; without them, one process
                number_processes=None if pool is not None else number_processes,
                display_progress=display_progress,
            )
            timings[sweep] = time.perf_counter() - t0
            if summary.failed:
                failed[sweep] = summary.failed
        side_timings: dict[str, float] = {}
        drawn: Mapping = {}
        if job is not None and recording is not None:
            seconds, drawn = job.result()
            side_timings[recording.label] = seconds
        if failed:
            where = "; ".join(
                f"{n}: {k} (see {out / 'sweeps' / n / 'runs'})" for n, k in failed.items()
            )
            raise ReproduceError(
                f"runs failed, so no report was built: {where}. Run the same command again "
                "to retry only the failed runs."
            )
        meta = {
            "experiment": name,
            "quick": quick,
            "sweeps": chosen,
            "started": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime(started)),
            "wall_seconds": time.time() - started,
            "stage_seconds": timings,
            "side_seconds": side_timings,
            "number_processes": number_processes,
            "executor": type(executor).__name__ if executor is not None else "local processes",
            "base_seed": main.base_seed,
        }
        (out / "reproduce.json").write_text(json.dumps(meta, indent=2))
        # our own workers, idle now, draw the report's figures (an executor given may run
        # elsewhere, where this folder is not)
        report = build_report(
            out, experiment, drawn=drawn, executor=pool if not executor else None
        )
    if display_progress:
        print(f"report: {report} ({time.time() - started:.0f} s)", file=sys.stderr)
    return report


def reproduce_command(argv: list[str]) -> int:
    """``seqq reproduce``: see the module docstring."""
    from seqq.experiments.usage import Parser, UsageError, output_folder

    parser = Parser(prog="seqq reproduce", description=__doc__.split("\n")[0])
    parser.add_argument(
        "--experiment",
        default=None,
        help="the experiment: a model folder with an experiment.py "
        f"({', '.join(experiment_names())}) or module:NAME (default: pursuit, the paper's); "
        + "; ".join(
            f"{s.name} runs on its own, {s.budget}, with the {s.extra} extra"
            for s in STANDALONE.values()
        ),
    )
    parser.add_argument("--out", type=Path, default=None,
                        help="results folder (default: results/<main sweep>, results/paper "
                        "for the paper)")  # fmt: skip
    parser.add_argument("--quick", action="store_true", help="a small version, for smoke tests")
    parser.add_argument(
        "--all",
        action="store_true",
        help="also the experiment's optional sweeps (the paper's: the convex-hull surround "
        "rule, the ablation and the team-size experiment, about 5 times longer)",
    )
    parser.add_argument("--processes", type=int, default=None,
                        help="local worker processes (default: one per core)")  # fmt: skip
    parser.add_argument("--no-progress", action="store_true", help="no progress bars")
    args = parser.parse_args(argv)
    if args.processes is not None and args.processes < 1:
        raise UsageError(f"--processes must be an integer >= 1, actual value: {args.processes}")
    standalone = STANDALONE.get(args.experiment or "")
    if standalone is not None:
        return run_standalone(standalone, args)
    try:
        experiment = load_experiment(args.experiment or DEFAULT_EXPERIMENT)
    except ValueError as exc:
        raise UsageError(f"--{exc}") from None
    if args.out is not None:
        output_folder(args.out, "--out")
    try:
        reproduce(
            args.out,
            experiment=args.experiment or DEFAULT_EXPERIMENT,
            quick=args.quick,
            sweeps=tuple(experiment.sweeps) if args.all else None,
            number_processes=args.processes,
            display_progress=not args.no_progress,
        )
    except ReproduceError as exc:
        print(f"seqq reproduce: {exc}", file=sys.stderr)
        return 1
    except MissingExtraError as exc:
        raise UsageError(str(exc)) from None
    return 0


def run_standalone(experiment: Standalone, args: Any) -> int:
    """Run a standalone experiment from ``seqq reproduce``'s parsed arguments.

    Without the modules it needs, one line names the extra to install, exit status 2.
    """
    from seqq.experiments.usage import EXIT_BAD_INPUT, UsageError, output_folder

    missing = [name for name in experiment.needs if importlib.util.find_spec(name) is None]
    if missing:
        print(f"seqq reproduce --experiment {experiment.name}: error: needs "
              f"{', '.join(missing)}, which are not installed; install them with: "
              f'pip install "seqq[{experiment.extra}]"', file=sys.stderr)  # fmt: skip
        return EXIT_BAD_INPUT
    if args.all:
        raise UsageError(
            f"--all: experiment {experiment.name} has no optional parts; leave it out"
        )
    if args.out is not None:
        output_folder(args.out, "--out")
    module, _, function = experiment.run.partition(":")
    run = getattr(importlib.import_module(module), function)
    try:
        run(
            args.out,
            quick=args.quick,
            number_processes=args.processes,
            display_progress=not args.no_progress,
        )
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    return 0
