"""Reproduce the paper: run its sweeps, record Figure 3's trajectories, then build the report.

``seqq reproduce [--quick] [--out DIR]`` (and ``make reproduce``) runs, into ``DIR``
(``results/paper`` by default):

1. the paper's experiment, ``batch/paper.toml`` (improved against conventional, 50 replicates
   of 50 trials, the paper's settings, disc surround rule), and with ``--all`` also
   ``paper-hull.toml`` (the same under the convex-hull rule) and ``ablation.toml`` (the steps
   between the two algorithms);
2. one run per algorithm that records every robot's position in the first 20 trials
   (Figure 3);
3. :func:`seqq.experiments.report.build_report` on the folder, which works on the data
   alone, so a sweep run on a cluster can be reported on a laptop with ``seqq report DIR``.

``--quick`` keeps the pipeline and shrinks the work (3 replicates of 4 trials of at most 120
steps) for smoke tests. Runs resume: running the command again into the same folder skips the
runs already done.
"""

from __future__ import annotations

import json
import sys
import time
from concurrent.futures import Executor, ThreadPoolExecutor
from dataclasses import replace
from importlib import resources
from pathlib import Path
from typing import Any

import pandas as pd

from seqq.experiments.sweepfile import SweepSpec, load_sweep

__all__ = [
    "DEFAULT_SWEEPS",
    "QUICK",
    "SWEEPS",
    "ReproduceError",
    "record_trajectories",
    "reproduce",
    "reproduce_command",
]


class ReproduceError(RuntimeError):
    """Some runs of the reproduction failed; the message says where their records are."""


#: The sweeps of the reproduction: name -> file in ``batch/``.
SWEEPS = {"paper": "paper.toml", "paper_hull": "paper-hull.toml", "ablation": "ablation.toml"}
#: What ``seqq reproduce`` runs without ``--all``: the paper's own experiment.
DEFAULT_SWEEPS = ("paper",)

#: What ``--quick`` changes.
QUICK = {"replicates": 3, "n_trials": 4, "max_trial_steps": 120}

#: Figure 3 records the first this many trials.
TRAJECTORY_TRIALS = 20


def sweep_spec(name: str, *, quick: bool = False) -> SweepSpec:
    """The sweep ``name`` of :data:`SWEEPS`, shrunk by :data:`QUICK` when ``quick``."""
    path = resources.files("batch") / SWEEPS[name]
    with resources.as_file(path) as file:
        spec = load_sweep(file)
    if not quick:
        return spec
    fixed = {
        **spec.fixed,
        "n_trials": QUICK["n_trials"],
        "max_trial_steps": QUICK["max_trial_steps"],
    }
    return replace(
        spec,
        fixed=fixed,
        replicates=QUICK["replicates"],
        max_steps=QUICK["n_trials"] * QUICK["max_trial_steps"] + 1,
    )


def record_trajectories(model_cls: type, params: dict[str, Any], n_trials: int) -> pd.DataFrame:
    """Every robot's position after every step of the first ``n_trials`` trials (Figure 3).

    Returns:
        Rows ``trial, step, robot, kind, x, y, surrounded``, where ``step`` counts within the
        trial. Trial 1 starts with its placement (step 0); a later trial's placement happens
        inside its first step, so its rows start at step 1.
    """
    model = model_cls(**{**params, "n_trials": n_trials})
    rows: list[tuple] = []

    def snapshot() -> None:
        caught = {p.index for p in model.preys if p.surrounded}
        # Mesa's position array: the same floats as the arena's, on either engine
        for i, (x, y) in enumerate(model.space.agent_positions.tolist()):
            kind = "predator" if i < model.n_predators else "prey"
            rows.append((model.trial, model.trial_step, i, kind, x, y, i in caught))

    snapshot()
    while model.running:
        model.step()
        snapshot()
    frame = pd.DataFrame(rows, columns=["trial", "step", "robot", "kind", "x", "y", "surrounded"])
    # the closing step moves nothing and would repeat the last snapshot
    return frame.drop_duplicates(["trial", "step", "robot"], keep="first").reset_index(drop=True)


def _write_trajectories(out: Path, quick: bool) -> tuple[float, list[str]]:
    """Record Figure 3's trajectories into ``out/trajectories.parquet``; draw Figure 3.

    A thread of this process runs it while the sweeps run. Returns its seconds and the paths of
    Figure 3 (:func:`seqq.experiments.report.draw_figure3`).
    """
    from seqq.experiments.report import arena_of, draw_figure3

    t0 = time.perf_counter()
    paper = sweep_spec("paper", quick=quick)
    frames = []
    for algorithm in paper.sweep["algorithm"]:
        params = {**paper.fixed, "algorithm": algorithm, "seed": paper.base_seed}
        n = min(TRAJECTORY_TRIALS, params["n_trials"])
        frame = record_trajectories(paper.model_cls, params, n)
        frames.append(frame.assign(algorithm=algorithm))
    pd.concat(frames, ignore_index=True).to_parquet(out / "trajectories.parquet", index=False)
    # from the spec, as the report reads it from sweep.json (which may not be written yet)
    figure3 = draw_figure3(out, arena_of(paper.parameters))
    return time.perf_counter() - t0, figure3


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


def reproduce(
    out: str | Path = "results/paper",
    *,
    quick: bool = False,
    sweeps: tuple[str, ...] = DEFAULT_SWEEPS,
    number_processes: int | None = None,
    executor: Executor | None = None,
    display_progress: bool = True,
) -> Path:
    """Run the whole reproduction into ``out`` and build its report; return the report's path.

    Args:
        out: The results folder.
        quick: Shrink the work for a smoke test (see :data:`QUICK`).
        sweeps: Names of :data:`SWEEPS` to run; ``"paper"`` always runs.
        number_processes: Local worker processes (default: one per core).
        executor: Any :class:`concurrent.futures.Executor` instead of local processes.
        display_progress: Show progress bars and summaries.
    """
    from seqq.experiments.report import build_report

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    timings: dict[str, float] = {}
    failed: dict[str, int] = {}
    started = time.time()
    unknown = sorted(set(sweeps) - set(SWEEPS))
    if unknown:
        raise ValueError(f"sweeps must be among {', '.join(SWEEPS)}, actual value: {unknown}")
    _warm_up(sweep_spec("paper", quick=quick))
    # Figure 3's two recorded runs go alongside the sweeps, in a thread of this process, which
    # otherwise only waits for the workers (and has everything imported already).
    with ThreadPoolExecutor(1) as side:
        trajectories = side.submit(_write_trajectories, out, quick)
        for name in (n for n in SWEEPS if n == "paper" or n in sweeps):
            spec = sweep_spec(name, quick=quick)
            t0 = time.perf_counter()
            if display_progress:
                print(f"[{name}] {spec.description}", file=sys.stderr)
            summary = spec.run(
                out / "sweeps" / name,
                executor=executor,
                number_processes=number_processes,
                display_progress=display_progress,
            )
            timings[name] = time.perf_counter() - t0
            if summary.failed:
                failed[name] = summary.failed
        seconds, figure3 = trajectories.result()
        side_timings = {"trajectories and Figure 3": seconds}
    if failed:
        where = "; ".join(
            f"{n}: {k} (see {out / 'sweeps' / n / 'runs'})" for n, k in failed.items()
        )
        raise ReproduceError(
            f"runs failed, so no report was built: {where}. Run the same command again to "
            "retry only the failed runs."
        )
    meta = {
        "quick": quick,
        "sweeps": [n for n in SWEEPS if n == "paper" or n in sweeps],
        "started": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime(started)),
        "wall_seconds": time.time() - started,
        "stage_seconds": timings,
        "side_seconds": side_timings,
        "number_processes": number_processes,
        "executor": type(executor).__name__ if executor is not None else "local processes",
        "trajectory_seed": sweep_spec("paper", quick=quick).base_seed,
    }
    (out / "reproduce.json").write_text(json.dumps(meta, indent=2))
    report = build_report(out, figure3=figure3)
    if display_progress:
        print(f"report: {report} ({meta['wall_seconds']:.0f} s)", file=sys.stderr)
    return report


def reproduce_command(argv: list[str]) -> int:
    """``seqq reproduce``: see the module docstring."""
    from seqq.experiments.usage import Parser, UsageError

    parser = Parser(prog="seqq reproduce", description=__doc__.split("\n")[0])
    parser.add_argument("--out", type=Path, default=Path("results/paper"),
                        help="results folder (default: results/paper)")  # fmt: skip
    parser.add_argument("--quick", action="store_true", help="a small version, for smoke tests")
    parser.add_argument(
        "--all",
        action="store_true",
        help="also the convex-hull surround rule and the ablation (about 3 times longer)",
    )
    parser.add_argument("--processes", type=int, default=None,
                        help="local worker processes (default: one per core)")  # fmt: skip
    parser.add_argument("--no-progress", action="store_true", help="no progress bars")
    args = parser.parse_args(argv)
    if args.processes is not None and args.processes < 1:
        raise UsageError(f"--processes must be an integer >= 1, actual value: {args.processes}")
    try:
        reproduce(
            args.out,
            quick=args.quick,
            sweeps=tuple(SWEEPS) if args.all else DEFAULT_SWEEPS,
            number_processes=args.processes,
            display_progress=not args.no_progress,
        )
    except ReproduceError as exc:
        print(f"seqq reproduce: {exc}", file=sys.stderr)
        return 1
    return 0
