"""What a step costs on the Mesa installed here: run it under each Mesa version to compare them.

Run from the repository root, once per environment (Mesa 3.3.1 and the newest Mesa 3.x)::

    python -m benchmarks.mesa_step            # 5 repeats
    python -m benchmarks.mesa_step --json F   # also write the figures as JSON

It times, in microseconds per ``model.step()`` call:

- ``empty``: a ``mesa.Model`` whose ``step`` does nothing (Mesa's own cost: from 3.4 a step is
  an event on the model's event list);
- ``pursuit-mesa``: the paper's model (20 predators, 4 preys) on the agents' Python step;
- ``pursuit-fast``: the same on the compiled step, one ``step()`` at a time;
- ``pursuit-advance``: the compiled engine's ``advance()``, whole trials per call, per step;
- ``boid_flockers``: Mesa's example at the same 24 agents, the baseline of every ratio.

Each repeat times a block of every one, in an order rotated from repeat to repeat; the figure
is the median over the repeats, and each ratio is taken within a repeat, so the machine's drift
cancels. The two environments run in two processes, so compare their ratios, or alternate
runs of the two (A B A B) when comparing the absolute figures.
"""

from __future__ import annotations

import argparse
import json
import platform
import statistics
import sys
import time
from collections.abc import Callable
from typing import Any

import mesa

from benchmarks.bench import build
from seqq.mesa_compat import MESA_VERSION

#: The agents of the paper's experiment: 20 predators and 4 preys.
N = 24
BASELINE = "boid_flockers"


class EmptyModel(mesa.Model):
    """A model whose step does nothing: what Mesa itself costs per step."""

    def __init__(self) -> None:
        super().__init__(rng=1)

    def step(self) -> None:
        """Nothing."""


def _stepper(name: str) -> tuple[Any, Callable[[Any, int], None]]:
    if name == "empty":
        return EmptyModel(), _steps
    if name == BASELINE:
        return build(BASELINE, N), _steps
    engine = {"pursuit-mesa": "mesa", "pursuit-fast": "fast", "pursuit-advance": "fast"}[name]
    from models.pursuit import PursuitModel

    model = PursuitModel(engine=engine, n_trials=10**6, seed=1)
    return model, (_advance if name == "pursuit-advance" else _steps)


def _steps(model: Any, n: int) -> None:
    for _ in range(n):
        model.step()


def _advance(model: Any, n: int) -> None:
    model.advance(model.steps + n)


#: Steps per timed block: about 0.1-0.5 s each on this machine.
BLOCK = {
    "empty": 20_000,
    "pursuit-mesa": 200,
    "pursuit-fast": 3_000,
    "pursuit-advance": 5_000,
    BASELINE: 200,
}


def measure(repeats: int) -> dict[str, Any]:
    """Time every stepper ``repeats`` times; the medians and the ratios to the baseline."""
    names = list(BLOCK)
    steppers = {name: _stepper(name) for name in names}
    for name, (model, run) in steppers.items():
        run(model, max(1, BLOCK[name] // 10))  # warm-up: caches, and numba's first call
    per_step: dict[str, list[float]] = {name: [] for name in names}
    ratios: dict[str, list[float]] = {name: [] for name in names}
    for r in range(repeats):
        order = names[r % len(names) :] + names[: r % len(names)]
        got = {}
        for name in order:
            model, run = steppers[name]
            start = time.perf_counter()
            run(model, BLOCK[name])
            got[name] = (time.perf_counter() - start) / BLOCK[name] * 1e6
        for name in names:
            per_step[name].append(got[name])
            ratios[name].append(got[name] / got[BASELINE])
    return {
        "mesa": ".".join(map(str, MESA_VERSION)),
        "python": platform.python_version(),
        "us_per_step": {name: statistics.median(v) for name, v in per_step.items()},
        "ratio_to_boid_flockers": {name: statistics.median(v) for name, v in ratios.items()},
    }


def main(argv: list[str] | None = None) -> int:
    """Measure and print the table (and the JSON when asked)."""
    parser = argparse.ArgumentParser(prog="python -m benchmarks.mesa_step", description=__doc__)
    parser.add_argument("--repeats", type=int, default=5, help="timed blocks of each (default 5)")
    parser.add_argument("--json", help="also write the figures to this file")
    args = parser.parse_args(argv)
    if args.repeats < 1:
        parser.error(f"--repeats must be at least 1, actual value: {args.repeats}")
    result = measure(args.repeats)
    print(f"Mesa {result['mesa']}, Python {result['python']} (median of {args.repeats})")
    print(f"{'model.step() of':<18} {'us/step':>10} {'/ boid_flockers':>16}")
    for name, value in result["us_per_step"].items():
        print(f"{name:<18} {value:>10.2f} {result['ratio_to_boid_flockers'][name]:>16.4f}")
    if args.json:
        with open(args.json, "w") as f:
            json.dump(result, f, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
