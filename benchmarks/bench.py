"""Speed and memory of the pursuit model, against Mesa's own boid_flockers (issue 6).

Run from the repository root::

    python -m benchmarks.bench            # every size, 5 repeats; writes docs/performance.md
    python -m benchmarks.bench --quick    # a smoke run: small sizes, few steps, writes nothing

Every size N runs at the paper's density: 24 robots per 100 area units (20 predators and 4
preys in 10 x 10), so the arena's side is ``10 sqrt(N / 24)``, predators and preys stay 5:1 and
the sensing radius is 1. Mesa's ``BoidFlockers`` runs at the same N, arena and density, with
vision 1 and its other defaults. An agent-step is one robot (or boid) activated once; the
figure is the time of ``model.step()``, DataCollector included, divided by the agents stepped.

Method: one model per implementation and size, built with a fixed seed, warmed up, then timed
in blocks of steps. Each repeat times one block of every implementation, in an order rotated
from repeat to repeat, so that drift of the machine cancels in the ratios; the figure is the
median over the repeats. The compiled engine is also timed over the whole first trial, from
placement to the trial's end, once per seed (``whole_trial``): a step's cost changes over a
trial, and the blocks fall in different parts of it at different sizes. Peak memory is the
resident set size of a fresh process that builds one model and runs a fixed number of steps.
"""

from __future__ import annotations

import argparse
import importlib
import inspect
import json
import math
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
import types
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from seqq.atomic import reason
from seqq.experiments.usage import EXIT_BAD_INPUT, Parser, UsageError, output_file

__all__ = [
    "IMPLEMENTATIONS",
    "SIZES",
    "arena_side",
    "build",
    "machine",
    "main",
    "measure",
    "peak_memory",
    "team",
    "whole_trial",
]

ROOT = Path(__file__).resolve().parents[1]

#: The team sizes of issue 6.
SIZES = (24, 240, 2_400, 24_000)
#: What is compared: the pursuit model's two algorithms on the Mesa engine (stepped by
#: ``model.step()``), on the compiled engine stepped the same way (``-fast``: as Mesa users
#: step it) and run whole trials per call by ``model.advance`` (``-fast-run``: as sweeps run
#: it); and Mesa's boid_flockers.
IMPLEMENTATIONS = (
    "improved",
    "conventional",
    "improved-fast",
    "conventional-fast",
    "improved-fast-run",
    "conventional-fast-run",
    "boid_flockers",
)
FAST_SUFFIX = "-fast"
RUN_SUFFIX = "-run"
BASELINE = "boid_flockers"
SEED = 2014
#: A timed block holds about this many agent-steps (at least one model step).
BLOCK_AGENT_STEPS = 24_000
#: Model steps of the memory run (issue 6, target 4).
MEMORY_STEPS = 100
#: boid_flockers' radius query scans every agent: at 24,000 agents one step takes seconds,
#: so its memory run is this short there.
BOIDS_MEMORY_STEPS_LARGE = 3
#: The plot's names of the rows that run the Mesa engine.
PLOT_LABELS = {"improved": "improved (engine=mesa)", "conventional": "conventional (engine=mesa)"}
MARK_START = "<!-- bench:results -->"
MARK_END = "<!-- /bench:results -->"


def arena_side(n: int) -> float:
    """Side of the square arena that holds ``n`` robots at the paper's density."""
    return 10.0 * math.sqrt(n / 24.0)


def team(n: int) -> tuple[int, int]:
    """``(n_predators, n_preys)`` for ``n`` robots, 5:1 as in the paper."""
    n_preys = max(1, round(n / 6))
    return n - n_preys, n_preys


def boid_flockers_class() -> type:
    """Mesa's ``BoidFlockers``, imported even when some other example's dependency is missing.

    ``mesa.examples/__init__`` imports every example, and some need optional packages
    (networkx); boid_flockers needs none, so its package is then imported without that file.
    """
    try:
        from mesa.examples.basic.boid_flockers.model import BoidFlockers
    except ImportError:
        import mesa

        package = types.ModuleType("mesa.examples")
        package.__path__ = [str(Path(mesa.__file__).parent / "examples")]
        sys.modules["mesa.examples"] = package
        from mesa.examples.basic.boid_flockers.model import BoidFlockers
    return BoidFlockers


def build(implementation: str, n: int, seed: int = SEED) -> Any:
    """A model of ``n`` agents at the paper's density; see the module docstring."""
    side = arena_side(n)
    if implementation == BASELINE:
        cls = boid_flockers_class()
        settings = dict(population_size=n, width=side, height=side, vision=1.0)
        if "scenario" in inspect.signature(cls).parameters:  # Mesa 3.4 and later
            scenario = importlib.import_module(cls.__module__).BoidsScenario
            return cls(scenario=scenario(rng=seed, **settings))
        return cls(**settings, seed=seed)
    from models.pursuit import PursuitModel

    n_predators, n_preys = team(n)
    algorithm, fast, _ = implementation.partition(FAST_SUFFIX)
    model = PursuitModel(
        algorithm=algorithm,
        engine="fast" if fast else "mesa",
        n_predators=n_predators,
        n_preys=n_preys,
        width=side,
        height=side,
        n_trials=10**6,
        seed=seed,
    )
    model.bench_by_trials = implementation.endswith(RUN_SUFFIX)
    return model


#: The clocks a block can be timed with: wall time, or this process's CPU time (steadier on a
#: machine shared with other work; the models are single-threaded).
CLOCKS = {"wall": time.perf_counter, "cpu": time.process_time}


def _advance(model: Any, steps: int) -> None:
    """``steps`` model steps: by ``advance`` for the ``-run`` rows, else one ``step()`` each."""
    if getattr(model, "bench_by_trials", False):
        model.advance(model.steps + steps)
    else:
        for _ in range(steps):
            model.step()


def _time_steps(model: Any, steps: int, clock: str = "wall") -> float:
    now = CLOCKS[clock]
    start = now()
    _advance(model, steps)
    return now() - start


def measure(
    n: int,
    implementations: Sequence[str] = IMPLEMENTATIONS,
    *,
    repeats: int = 5,
    block: int = BLOCK_AGENT_STEPS,
    warmup: int | None = None,
    seed: int = SEED,
    clock: str = "wall",
) -> dict[str, dict[str, float]]:
    """Microseconds per agent-step of each implementation at size ``n``.

    Args:
        n: Number of agents.
        implementations: What to time.
        repeats: Timed blocks per implementation; the median is reported.
        block: Agent-steps per timed block (rounded to whole model steps, at least one).
        warmup: Model steps before timing (default: about 2,400 agent-steps, at least 2).
        seed: Seed of every model.
        clock: ``"wall"`` or ``"cpu"`` (see :data:`CLOCKS`).

    Returns:
        ``{implementation: {"us": median, "min": best, "steps": per block, "build_s": ...}}``.
    """
    steps = max(1, round(block / n))
    warmup = max(2, round(2_400 / n)) if warmup is None else warmup
    models: dict[str, Any] = {}
    results: dict[str, dict[str, Any]] = {}
    for name in implementations:
        start = time.perf_counter()
        models[name] = build(name, n, seed)
        built = time.perf_counter() - start
        # boid_flockers scans every agent per query: keep its warm-up to one step at large N
        _time_steps(models[name], 1 if name == BASELINE and n > 2_400 else warmup)
        results[name] = {"build_s": built, "steps": steps, "samples": []}
    order = list(implementations)
    for r in range(repeats):
        for name in order[r % len(order) :] + order[: r % len(order)]:
            seconds = _time_steps(models[name], steps, clock)
            results[name]["samples"].append(seconds / (steps * n) * 1e6)
    for res in results.values():
        res["us"] = statistics.median(res["samples"])
        res["min"] = min(res["samples"])
    return results


#: What the whole-trial measurement compares: the compiled engine, stepped by ``model.step()``.
TRIAL_IMPLEMENTATIONS = ("improved-fast", "conventional-fast")
#: The steps of the first trial that :func:`whole_trial` also times on their own: the same
#: part of the trial at every size, the part the blocks of :func:`measure` fall in at 24,000.
EARLY_STEPS = range(3, 9)


def whole_trial(
    n: int,
    implementations: Sequence[str] = TRIAL_IMPLEMENTATIONS,
    *,
    repeats: int = 5,
    clock: str = "wall",
) -> dict[str, dict[str, Any]]:
    """Microseconds per agent-step over the first whole trial, from placement to its end.

    The blocks of :func:`measure` sample a few steps after a short warm-up, and what a step
    costs changes over a trial: at N = 24,000 they are the first steps of a 500-step trial,
    when K has just filled and nearly every predator is guided across the arena to a far
    target, while at N = 240 they span whole trials. This measure takes the same part at every
    size: the first trial, every step of it (its end, the sharing step, included). Repeat r
    builds each model with seed ``SEED + r``; the models step in rotation, a block of about
    :data:`BLOCK_AGENT_STEPS` agent-steps at a time, so drift of the machine spreads over all.

    The steps of :data:`EARLY_STEPS` are also timed on their own (one step per turn in the
    rotation), the same part of the trial at every size.

    Returns:
        ``{implementation: {"us": median, "samples": [...], "steps": [trial lengths],
        "early_us": median over the seeds of the early steps, "early": [...]}}``.
    """
    now = CLOCKS[clock]
    block = max(1, round(BLOCK_AGENT_STEPS / n))
    for name in implementations:  # the process's first kernel call loads it: not timed
        build(name, 24).step()
    results: dict[str, dict[str, Any]] = {
        name: {"samples": [], "steps": [], "early": []} for name in implementations
    }
    for r in range(repeats):
        models = {name: build(name, n, SEED + r) for name in implementations}
        spent = dict.fromkeys(implementations, 0.0)
        early = {name: [0.0, 0] for name in implementations}
        live = list(implementations)
        while live:
            for name in tuple(live):
                model = models[name]
                steps = 1 if model.steps < EARLY_STEPS.stop else block
                start = now()
                for _ in range(steps):
                    model.step()
                    if model.trials_done:
                        break
                took = now() - start
                spent[name] += took
                if steps == 1 and model.steps in EARLY_STEPS:
                    early[name][0] += took
                    early[name][1] += 1
                if model.trials_done:
                    live.remove(name)
        for name, model in models.items():
            results[name]["samples"].append(spent[name] / (model.steps * n) * 1e6)
            results[name]["steps"].append(model.steps)
            seconds, count = early[name]
            if count:
                results[name]["early"].append(seconds / (count * n) * 1e6)
    for res in results.values():
        res["us"] = statistics.median(res["samples"])
        res["early_us"] = statistics.median(res["early"]) if res["early"] else math.nan
    return results


def _peak_rss_mb() -> float:
    """This process's peak resident set, MB.

    Linux's ``VmHWM`` when there is one: ``ru_maxrss`` also counts the parent's memory at the
    fork that started this process, so a child of a large process would report the parent.
    """
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("VmHWM:"):
                return int(line.split()[1]) / 1024.0
    except OSError:
        pass
    import resource

    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def _memory_run(implementation: str, n: int, steps: int) -> None:
    """Child of :func:`peak_memory`: build, step, print the peak RSS as JSON."""
    from models.pursuit import PursuitModel  # noqa: F401  (the imports count as the baseline)

    boid_flockers_class()
    before = _peak_rss_mb()
    model = build(implementation, n)
    _advance(model, steps)
    print(json.dumps({"peak_mb": _peak_rss_mb(), "imports_mb": before}))


def peak_memory(implementation: str, n: int, steps: int) -> dict[str, float]:
    """Peak resident memory (MB) of a fresh process that builds one model and runs ``steps``.

    Returns:
        ``{"peak_mb": ..., "imports_mb": ...}``; the second is the process after its imports,
        before the model is built.
    """
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(p for p in (env.get("PYTHONPATH"), str(ROOT)) if p)
    args = [sys.executable, "-m", "benchmarks.bench", "--memory-run"]
    done = subprocess.run(
        [*args, implementation, str(n), str(steps)],
        capture_output=True,
        text=True,
        check=True,
        env=env,
        cwd=ROOT,
    )
    return json.loads(done.stdout.strip().splitlines()[-1])


def reproduce_seconds(quick: bool = True) -> float:
    """Wall time of ``seqq reproduce`` (``--quick`` by default) in a fresh process."""
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(p for p in (env.get("PYTHONPATH"), str(ROOT)) if p)
    with tempfile.TemporaryDirectory() as out:
        args = [sys.executable, "-m", "seqq", "reproduce", "--out", out, "--no-progress"]
        start = time.perf_counter()
        subprocess.run(
            [*args, *(["--quick"] if quick else [])],
            check=True,
            env=env,
            cwd=ROOT,
            capture_output=True,
        )
        return time.perf_counter() - start


def _cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def machine() -> dict[str, str]:
    """What the figures were measured on (no paths, no host name)."""
    import mesa
    import numpy

    return {
        "date": time.strftime("%Y-%m-%d"),
        "cpus": str(os.cpu_count()),
        "cpu": _cpu_model(),
        "python": platform.python_version(),
        "numpy": numpy.__version__,
        "mesa": mesa.__version__,
    }


def _row(n: int, name: str, res: dict, base: dict | None, memory: dict | None) -> list[str]:
    us = res["us"]
    ratio = "" if base is None or name == BASELINE else f"{base['us'] / us:.1f}x"
    mem = "" if memory is None else f"{memory['peak_mb']:.0f}"
    return [f"{n:,}", name, f"{1e6 / us:,.0f}", f"{us:.2f}", ratio, mem]


HEADER = [
    "N",
    "implementation",
    "agent-steps/s",
    "us/agent-step",
    "faster than boid_flockers",
    "peak RSS (MB)",
]


def table(results: dict) -> list[list[str]]:
    """The rows of the results table, one per size and implementation."""
    rows = []
    for key, per in results["sizes"].items():
        n = int(key)
        for name, res in per.items():
            memory = results.get("memory", {}).get(key, {}).get(name)
            rows.append(_row(n, name, res, per.get(BASELINE), memory))
    return rows


def _markdown(rows: list[list[str]]) -> str:
    lines = ["| " + " | ".join(HEADER) + " |", "|" + "---|" * len(HEADER)]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(lines)


def _plain(rows: list[list[str]]) -> str:
    widths = [max(len(r[k]) for r in [HEADER, *rows]) for k in range(len(HEADER))]
    return "\n".join("  ".join(c.rjust(w) for c, w in zip(r, widths, strict=True))
                     for r in [HEADER, *rows])  # fmt: skip


def growth(
    results: dict,
    low: int = 240,
    high: int = 24_000,
    part: str = "sizes",
    key: str = "us",
) -> dict[str, float]:
    """Cost per agent-step at ``high`` over that at ``low``, per implementation.

    ``part``: ``"sizes"`` (the blocks of :func:`measure`) or ``"trial"`` (:func:`whole_trial`);
    ``key``: ``"us"``, or ``"early_us"`` for the trial's steps :data:`EARLY_STEPS`.
    """
    sizes = results.get(part, {})
    if str(low) not in sizes or str(high) not in sizes:
        return {}
    return {
        name: sizes[str(high)][name][key] / sizes[str(low)][name][key]
        for name in sizes[str(high)]
        if name in sizes[str(low)] and key in sizes[str(high)][name]
    }


def results_markdown(results: dict, before: dict | None = None) -> str:
    """The generated part of docs/performance.md."""
    m = results["machine"]
    parts = [
        f"Measured on {m['date']}: {m['cpus']} CPUs ({m['cpu']}), Python {m['python']}, "
        f"numpy {m['numpy']}, Mesa {m['mesa']}. Median of {results['repeats']} repeats, "
        f"seed {results['seed']}, DataCollector on, {results.get('clock', 'wall')} clock.",
        "",
        'Rows: `improved` and `conventional` run `engine="mesa"` (the agents\' Python '
        "methods), stepped by `model.step()`; `-fast` is the compiled engine, which the "
        'default `engine="auto"` picks, stepped the same way; `-fast-run` the compiled engine '
        "run by `model.advance()`, whole trials per call.",
        "",
        _markdown(table(results)),
    ]
    g = growth(results)
    if g:
        parts += ["", "Cost per agent-step at N = 24,000 over N = 240: "
                  + ", ".join(f"{k} {v:.2f}x" for k, v in g.items()) + "."]  # fmt: skip
    if results.get("trial"):
        parts += ["", "Over the first whole trial (every step from placement to the trial's "
                  "end, `model.step()`, median over seeds):", "",
                  _trial_markdown(results["trial"])]  # fmt: skip
        g = growth(results, part="trial")
        if g:
            parts += ["", "Whole first trial, cost per agent-step at N = 24,000 over N = 240: "
                      + ", ".join(f"{k} {v:.2f}x" for k, v in g.items()) + "."]  # fmt: skip
        g = growth(results, part="trial", key="early_us")
        if g:
            parts += ["", f"{_early_name().capitalize()} of the first trial, at N = 24,000 over "
                      "N = 240: " + ", ".join(f"{k} {v:.2f}x" for k, v in g.items())
                      + "."]  # fmt: skip
    if "reproduce_quick_s" in results:
        seconds = results["reproduce_quick_s"]
        parts += ["", f"`seqq reproduce --quick` end to end: {seconds:.1f} s."]
    if "reproduce_full_s" in results:
        seconds = results["reproduce_full_s"]
        parts += ["", f"`seqq reproduce` (the whole reproduction) end to end: {seconds:.0f} s."]
    if before is not None:
        parts += ["", "Before this work (same harness, same machine, "
                  f"{before['machine']['date']}):", "", _markdown(table(before))]  # fmt: skip
        if "reproduce_quick_s" in before:
            parts += ["", f"`seqq reproduce --quick` before: {before['reproduce_quick_s']:.1f} s."]
    return "\n".join(parts)


def _early_name() -> str:
    """``"steps 3-8"``: the steps of :data:`EARLY_STEPS`, as the tables and logs name them."""
    return f"steps {EARLY_STEPS.start}-{EARLY_STEPS.stop - 1}"


def _trial_markdown(trial: dict) -> str:
    lines = [
        f"| N | implementation | steps of the trial | us/agent-step | {_early_name()} |",
        "|---|---|---|---|---|",
    ]
    for key, per in trial.items():
        for name, res in per.items():
            steps = "-".join(str(k) for k in sorted({min(res["steps"]), max(res["steps"])}))
            early = res.get("early_us", math.nan)
            lines.append(f"| {int(key):,} | {name} | {steps} | {res['us']:.2f} | {early:.2f} |")
    return "\n".join(lines)


def write_doc(path: Path, block: str) -> None:
    """Put ``block`` between the result markers of ``path`` (creating the file if needed)."""
    text = path.read_text() if path.exists() else f"# Performance\n\n{MARK_START}\n{MARK_END}\n"
    if MARK_START not in text:
        text += f"\n{MARK_START}\n{MARK_END}\n"
    head, rest = text.split(MARK_START, 1)
    _, tail = rest.split(MARK_END, 1)
    path.write_text(f"{head}{MARK_START}\n{block}\n{MARK_END}{tail}")


def plot(results: dict, path: Path, before: dict | None = None) -> None:
    """Microseconds per agent-step against N, log-log, one line per implementation."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(8.0, 4.4))
    colors = {
        "improved": "C0",
        "conventional": "C1",
        "improved-fast": "C2",
        "conventional-fast": "C3",
        "improved-fast-run": "C4",
        "conventional-fast-run": "C5",
        "boid_flockers": "C7",
    }
    for data, style, suffix in ((results, "-o", ""), (before, "--x", " (before)")):
        if data is None:
            continue
        sizes = sorted(int(k) for k in data["sizes"])
        for name in IMPLEMENTATIONS:
            if name == BASELINE and suffix:
                continue
            pts = [(n, data["sizes"][str(n)][name]["us"]) for n in sizes
                   if name in data["sizes"][str(n)]]  # fmt: skip
            if pts:
                xs, ys = zip(*pts, strict=True)
                label = PLOT_LABELS.get(name, name) + suffix
                ax.plot(xs, ys, style, color=colors.get(name), label=label)
    trial = results.get("trial") or {}
    for name in TRIAL_IMPLEMENTATIONS:
        pts = [(int(k), per[name]["us"]) for k, per in trial.items() if name in per]
        if pts:
            xs, ys = zip(*sorted(pts), strict=True)
            ax.plot(xs, ys, ":s", color=colors.get(name), label=name + " (whole trial)")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("agents N (paper density)")
    ax.set_ylabel("microseconds per agent-step")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)


def run(
    sizes: Sequence[int],
    *,
    repeats: int,
    block: int,
    memory: bool,
    memory_steps: int,
    reproduce: bool,
    reproduce_full: bool = False,
    clock: str = "wall",
    trial: bool = True,
    log: Any = print,
) -> dict:
    """Measure every size (and optionally memory, whole trials and the reproduction)."""
    results: dict[str, Any] = {"machine": machine(), "repeats": repeats, "seed": SEED}
    results["clock"] = clock
    results["sizes"] = {}
    results["memory"] = {}
    results["trial"] = {}
    for n in sizes:
        results["sizes"][str(n)] = per = measure(n, repeats=repeats, block=block, clock=clock)
        log(f"N={n:,}: " + ", ".join(f"{k} {v['us']:.2f} us" for k, v in per.items()))
        if trial:
            results["trial"][str(n)] = whole = whole_trial(n, repeats=repeats, clock=clock)
            log(f"N={n:,} whole first trial: "
                + ", ".join(f"{k} {v['us']:.2f} us ({_early_name()}: {v['early_us']:.2f})"
                            for k, v in whole.items()))  # fmt: skip
        if memory:
            results["memory"][str(n)] = mem = {}
            for name in IMPLEMENTATIONS:
                steps = memory_steps
                if name == BASELINE and n > 2_400:
                    steps = min(steps, BOIDS_MEMORY_STEPS_LARGE)
                mem[name] = {**peak_memory(name, n, steps), "steps": steps}
            log(f"N={n:,} peak RSS: " + ", ".join(f"{k} {v['peak_mb']:.0f} MB"
                                                   for k, v in mem.items()))  # fmt: skip
    if reproduce:
        results["reproduce_quick_s"] = reproduce_seconds(quick=True)
        log(f"seqq reproduce --quick: {results['reproduce_quick_s']:.1f} s")
    if reproduce_full:
        results["reproduce_full_s"] = reproduce_seconds(quick=False)
        log(f"seqq reproduce: {results['reproduce_full_s']:.0f} s")
    return results


def _int_within(low: int, high: int, name: str) -> Any:
    """An argparse type: an integer in ``[low, high]``, else a message naming ``name``."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            value = None
        if value is None or not low <= value <= high:
            raise argparse.ArgumentTypeError(
                f"{name} must be an integer from {low:,} to {high:,}, actual value: {text!r}"
            )
        return value

    return parse


def main(argv: Sequence[str] | None = None, prog: str = "python -m benchmarks.bench") -> int:
    """Command line of the benchmark; see the module docstring.

    Bad input (and a file named by ``--before``, ``--json``, ``--doc`` or ``--plot`` that cannot
    be read or written) is one line and exit status 2, before anything is timed.
    """
    try:
        return _main(argv, prog)
    except UsageError as exc:
        print(f"{prog}: error: {' '.join(str(exc).split())}", file=sys.stderr)
        return EXIT_BAD_INPUT


def _main(argv: Sequence[str] | None, prog: str) -> int:
    parser = Parser(
        prog=prog,
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument(
        "--quick",
        action="store_true",
        help="smoke run: sizes 24 and 240, 2 repeats, small blocks, no files",
    )
    parser.add_argument(
        "--sizes",
        type=_int_within(6, 10_000_000, "--sizes"),
        nargs="+",
        help="team sizes, at least 6 (default: 24 .. 24,000)",
    )
    parser.add_argument(
        "--repeats",
        type=_int_within(1, 1_000, "--repeats"),
        help="timed blocks per implementation (default 5)",
    )
    parser.add_argument("--no-memory", action="store_true", help="skip the memory runs")
    parser.add_argument("--no-trial", action="store_true", help="skip the whole-trial measurement")
    parser.add_argument(
        "--clock",
        choices=sorted(CLOCKS),
        default="wall",
        help="time blocks by wall time (default) or by this process's CPU time",
    )
    parser.add_argument(
        "--no-reproduce", action="store_true", help="skip timing seqq reproduce --quick"
    )
    parser.add_argument(
        "--full-reproduce", action="store_true", help="also time the whole seqq reproduce"
    )
    parser.add_argument("--json", type=Path, help="also write the raw results here")
    parser.add_argument("--before", type=Path, help="raw results of an earlier run, to compare")
    parser.add_argument(
        "--doc",
        type=Path,
        help="markdown file to update (default with full runs: docs/performance.md)",
    )
    parser.add_argument(
        "--plot", type=Path, help="plot file (default with full runs: docs/img/perf.png)"
    )
    parser.add_argument("--memory-run", nargs=3, metavar=("IMPL", "N", "STEPS"),
                        help=argparse.SUPPRESS)  # fmt: skip
    args = parser.parse_args(argv)
    if args.memory_run:
        name, n, steps = args.memory_run
        _memory_run(name, int(n), int(steps))
        return 0
    before = None
    if args.before is not None:
        try:
            before = json.loads(args.before.read_text())
        except (OSError, ValueError) as exc:
            raise UsageError(
                f"--before: cannot read {str(args.before)!r}: {reason(exc)}"
            ) from None
    for flag, path in (("--json", args.json), ("--doc", args.doc), ("--plot", args.plot)):
        if path is not None:
            output_file(path, flag)
    quick = args.quick
    sizes = args.sizes or ((24, 240) if quick else SIZES)
    results = run(
        sizes,
        repeats=args.repeats or (2 if quick else 5),
        block=2_400 if quick else BLOCK_AGENT_STEPS,
        memory=not args.no_memory,
        memory_steps=5 if quick else MEMORY_STEPS,
        reproduce=not (args.no_reproduce or quick),
        reproduce_full=args.full_reproduce,
        clock=args.clock,
        trial=not args.no_trial,
        log=lambda text: print(text, file=sys.stderr, flush=True),
    )
    print(_plain(table(results)))
    for name, ratio in growth(results).items():
        print(f"growth 240 -> 24,000, {name}: {ratio:.2f}x")
    for name, ratio in growth(results, part="trial").items():
        print(f"growth 240 -> 24,000 over the first whole trial, {name}: {ratio:.2f}x")
    for name, ratio in growth(results, part="trial", key="early_us").items():
        print(
            f"growth 240 -> 24,000 over {_early_name()} of the first trial, {name}: {ratio:.2f}x"
        )
    if args.json:
        args.json.write_text(json.dumps(results, indent=1))
    # a full run updates the checkout's docs; an installed seqq has none to update
    docs = None if quick or not (ROOT / "docs" / "performance.md").is_file() else ROOT / "docs"
    doc = args.doc or (docs / "performance.md" if docs else None)
    if doc is not None:
        write_doc(doc, results_markdown(results, before))
    image = args.plot or (docs / "img" / "perf.png" if docs else None)
    if image is not None:
        plot(results, image, before)
    return 0


if __name__ == "__main__":
    sys.exit(main())
