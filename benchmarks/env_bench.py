"""Speed of seqq's pursuit environment against PettingZoo's SISL pursuit (issue 16).

Run from the repository root::

    python -m benchmarks.env_bench            # 5 repeats; prints the table and the ratios
    python -m benchmarks.env_bench --quick    # a smoke run: tiny blocks, one repeat

What is timed: ``env.step(actions)`` of a ``ParallelEnv`` with random actions, resets
included when an episode ends, divided by the agents stepped (an agent-step is one agent's
action in one step). The actions are drawn beforehand, one block at a time, and each step
builds its dict from them; the same for every environment.

- ``sisl-pursuit``: ``pettingzoo.sisl.pursuit_v6.parallel_env(x_size=10, y_size=10,
  n_evaders=4, n_pursuers=20)``, the baseline;
- ``seqq-24``: ``models.pursuit.env.parallel_env()`` at the paper's size (20 predators, 4
  preys, 10 x 10), on the compiled engine;
- ``seqq-2400``: 2,000 predators and 400 preys at the paper's density (the arena's side is
  ``10 sqrt(N / 24)``, 100 x 100, as :mod:`benchmarks.bench` scales it).

Method: one environment each, reset with a fixed seed and warmed up, then timed in blocks.
Each repeat times one block of every environment, in an order rotated from repeat to repeat,
so that drift of the machine cancels in the ratios; the figure is the median over repeats.
"""

from __future__ import annotations

import argparse
import statistics
import time
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from benchmarks.bench import arena_side, team

#: The baseline every ratio is against.
BASELINE = "sisl-pursuit"
#: Agent-steps per timed block, per environment (whole steps, at least one).
BLOCKS = {"sisl-pursuit": 2_000, "seqq-24": 40_000, "seqq-2400": 200_000}
SEED = 1


def sisl_pursuit() -> Any:
    """PettingZoo's SISL pursuit: 20 pursuers, 4 evaders, 10 x 10."""
    from pettingzoo.sisl import pursuit_v6

    return pursuit_v6.parallel_env(x_size=10, y_size=10, n_evaders=4, n_pursuers=20)


def seqq_pursuit(n: int) -> Any:
    """The pursuit environment of seqq with ``n`` robots at the paper's density."""
    from models.pursuit.env import parallel_env

    n_predators, n_preys = team(n)
    side = arena_side(n)
    return parallel_env(
        n_predators=n_predators, n_preys=n_preys, width=side, height=side, engine="fast"
    )


#: What is timed: name -> constructor.
ENVIRONMENTS: dict[str, Callable[[], Any]] = {
    "sisl-pursuit": sisl_pursuit,
    "seqq-24": lambda: seqq_pursuit(24),
    "seqq-2400": lambda: seqq_pursuit(2_400),
}


class Runner:
    """One environment stepped with random actions, reset whenever an episode ends."""

    def __init__(self, make: Callable[[], Any], seed: int = SEED) -> None:
        self.env = make()
        self.env.reset(seed=seed)
        self.agents = list(self.env.possible_agents)
        self.n_actions = self.env.action_space(self.agents[0]).n
        self.rng = np.random.default_rng(seed)
        self.episodes = 0

    def run(self, steps: int) -> float:
        """Seconds for ``steps`` steps."""
        env = self.env
        actions = self.rng.integers(self.n_actions, size=(steps, len(self.agents))).tolist()
        start = time.perf_counter()
        for row in actions:
            env.step(dict(zip(env.agents, row, strict=False)))
            if not env.agents:
                env.reset()
                self.episodes += 1
        return time.perf_counter() - start


def measure(
    names: Sequence[str] = tuple(ENVIRONMENTS), *, repeats: int = 5, quick: bool = False
) -> dict[str, dict[str, Any]]:
    """Microseconds per agent-step of each environment.

    Returns:
        ``{name: {"us": median, "min": best, "agents": n, "steps": per block, ...}}``.
    """
    if quick:
        repeats = 1
    runners: dict[str, Runner] = {}
    results: dict[str, dict[str, Any]] = {}
    for name in names:
        runner = runners[name] = Runner(ENVIRONMENTS[name])
        n = len(runner.agents)
        steps = 2 if quick else max(1, round(BLOCKS[name] / n))
        runner.run(1 if quick else max(2, steps // 5))  # warm-up
        results[name] = {"agents": n, "steps": steps, "samples": []}
    order = list(names)
    for r in range(repeats):
        for name in order[r % len(order) :] + order[: r % len(order)]:
            res = results[name]
            seconds = runners[name].run(res["steps"])
            res["samples"].append(seconds / (res["steps"] * res["agents"]) * 1e6)
    for res in results.values():
        res["us"] = statistics.median(res["samples"])
        res["min"] = min(res["samples"])
    return results


def report(results: dict[str, dict[str, Any]]) -> str:
    """The results as a markdown table, with each ratio against :data:`BASELINE`."""
    base = results.get(BASELINE)
    rows = [
        "| environment | agents | us per agent-step | agent-steps per s | faster than SISL |",
        "|---|---:|---:|---:|---:|",
    ]
    for name, res in results.items():
        ratio = "" if base is None or name == BASELINE else f"{base['us'] / res['us']:,.0f}x"
        rows.append(
            f"| {name} | {res['agents']:,} | {res['us']:,.2f} | {1e6 / res['us']:,.0f} | {ratio} |"
        )
    return "\n".join(rows)


def main(argv: Sequence[str] | None = None) -> int:
    """The command line: time every environment and print the table."""
    parser = argparse.ArgumentParser(
        prog="python -m benchmarks.env_bench", description=__doc__.split("\n\n")[0]
    )
    parser.add_argument("--quick", action="store_true", help="a smoke run: tiny blocks")
    parser.add_argument("--repeats", type=int, default=5, help="timed blocks per environment")
    args = parser.parse_args(argv)
    results = measure(repeats=args.repeats, quick=args.quick)
    print(report(results))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
