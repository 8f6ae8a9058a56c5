"""Speed of seqq's pursuit environments against PettingZoo's SISL pursuit and VMAS (issues 16, 26).

Run from the repository root::

    python -m benchmarks.env_bench            # 5 repeats; prints the table and the ratios
    python -m benchmarks.env_bench --quick    # a smoke run: tiny blocks, one repeat

What is timed: one ``step(actions)`` of each environment with random actions, resets included
when an episode ends, divided by the agents stepped (an agent-step is one agent's action in
one step). The actions are drawn beforehand, one block at a time; a ``ParallelEnv`` gets its
dict built from them, a vector environment the array.

- ``sisl-pursuit``: ``pettingzoo.sisl.pursuit_v6.parallel_env(x_size=10, y_size=10,
  n_evaders=4, n_pursuers=20)``, the baseline;
- ``seqq-24``: ``models.pursuit.env.parallel_env()`` at the paper's size (20 predators, 4
  preys, 10 x 10), on the compiled engine;
- ``seqq-2400``: 2,000 predators and 400 preys at the paper's density (the arena's side is
  ``10 sqrt(N / 24)``, 100 x 100, as :mod:`benchmarks.bench` scales it);
- ``seqq-vector-1024-1t`` and ``-2t``: ``models.pursuit.env.vector_env(1024)``, 1,024
  copies of the paper's task in one compiled call, on 1 and on 2 numba threads;
- ``seqq-vector-1024-sb3-1t``: the same on 1 thread through the Stable-Baselines3 adapter
  (``seqq.toolkit.vector.sb3_vec_env``), as SB3's algorithms step it, when
  ``stable_baselines3`` is installed: what the adapter adds to the row two above;
- ``vmas-tag-1024``: VMAS's ``simple_tag`` (20 adversaries chasing 4 agents) with 1,024
  batched environments on the CPU, when ``vmas`` and ``torch`` are installed (else left out).

Method: one environment each, reset with a fixed seed and warmed up, then timed in blocks.
Each repeat times one block of every environment, in an order rotated from repeat to repeat,
so that drift of the machine cancels in the ratios; the figure is the median over repeats.
"""

from __future__ import annotations

import argparse
import importlib.util
import statistics
import time
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from benchmarks.bench import arena_side, team

#: The baseline every ratio is against.
BASELINE = "sisl-pursuit"
#: What the vector environment is also compared with: ``parallel_env`` at the same task.
PARALLEL = "seqq-24"
#: Copies of the task in the batched environments.
BATCH = 1_024
#: Agent-steps per timed block, per environment (whole steps, at least one).
BLOCKS = {
    "sisl-pursuit": 2_000,
    "seqq-24": 40_000,
    "seqq-2400": 200_000,
    "seqq-vector-1024-1t": 400_000,
    "seqq-vector-1024-2t": 400_000,
    "seqq-vector-1024-sb3-1t": 400_000,
    "vmas-tag-1024": 100_000,
}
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


def seqq_vector(threads: int) -> Any:
    """:data:`BATCH` copies of the paper's task, stepped on ``threads`` numba threads."""
    from models.pursuit.env import vector_env

    return vector_env(BATCH, num_threads=threads, engine="fast")


class SB3Vector:
    """:func:`seqq_vector` on 1 thread through the SB3 adapter, stepped as SB3 steps it."""

    def __init__(self) -> None:
        from seqq.toolkit.vector import sb3_vec_env

        vector = seqq_vector(1)
        self.env = sb3_vec_env(vector)
        self.num_rows = vector.num_rows
        self.n_actions = vector.n_actions

    def reset(self, seed: int | None = None) -> None:
        """SB3's ``seed()`` then ``reset()``."""
        self.env.seed(seed)
        self.env.reset()

    def step(self, actions: np.ndarray) -> None:
        """SB3's ``VecEnv.step``: ``step_async`` then ``step_wait``."""
        self.env.step(actions)


class VmasTag:
    """VMAS's ``simple_tag`` with :data:`BATCH` environments, as a vector environment here.

    20 adversaries (the chasers, as seqq's predators) and 4 agents; every one acts, so an
    agent-step is one of 24 per environment and step. Discrete actions, on the CPU.
    """

    def __init__(self) -> None:
        import torch
        import vmas

        self.torch = torch
        self.env = vmas.make_env(
            "simple_tag", num_envs=BATCH, device="cpu", continuous_actions=False,
            num_good_agents=4, num_adversaries=20, seed=SEED,
        )  # fmt: skip
        self.n_agents = len(self.env.agents)
        self.num_rows = BATCH * self.n_agents
        self.n_actions = 5

    def reset(self, seed: int | None = None) -> None:
        """VMAS's reset."""
        self.env.reset()

    def step(self, actions: np.ndarray) -> None:
        """One step of every environment; a done environment is reset, as VMAS's own loop."""
        rows = self.torch.as_tensor(actions.reshape(BATCH, self.n_agents))
        _, _, dones, _ = self.env.step([rows[:, k] for k in range(self.n_agents)])
        if bool(dones.any()):
            for index in self.torch.nonzero(dones).flatten().tolist():
                self.env.reset_at(index)


def vmas_available() -> bool:
    """VMAS and torch are installed."""
    return all(importlib.util.find_spec(m) is not None for m in ("vmas", "torch"))


def sb3_available() -> bool:
    """Stable-Baselines3 is installed."""
    return importlib.util.find_spec("stable_baselines3") is not None


#: What is timed: name -> constructor.
ENVIRONMENTS: dict[str, Callable[[], Any]] = {
    "sisl-pursuit": sisl_pursuit,
    "seqq-24": lambda: seqq_pursuit(24),
    "seqq-2400": lambda: seqq_pursuit(2_400),
    "seqq-vector-1024-1t": lambda: seqq_vector(1),
    "seqq-vector-1024-2t": lambda: seqq_vector(2),
    "seqq-vector-1024-sb3-1t": SB3Vector,
    "vmas-tag-1024": VmasTag,
}
#: The environments that take every row's action in one array.
VECTORS = (
    "seqq-vector-1024-1t", "seqq-vector-1024-2t", "seqq-vector-1024-sb3-1t", "vmas-tag-1024",
)  # fmt: skip
#: What each optional environment needs installed.
OPTIONAL = {"seqq-vector-1024-sb3-1t": sb3_available, "vmas-tag-1024": vmas_available}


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


class VectorRunner:
    """A vector environment stepped with random actions (it resets its copies itself)."""

    def __init__(self, make: Callable[[], Any], seed: int = SEED) -> None:
        self.env = make()
        self.env.reset(seed=seed)
        self.agents = range(self.env.num_rows)
        self.n_actions = self.env.n_actions
        self.rng = np.random.default_rng(seed)

    def run(self, steps: int) -> float:
        """Seconds for ``steps`` steps."""
        env = self.env
        actions = self.rng.integers(self.n_actions, size=(steps, env.num_rows))
        start = time.perf_counter()
        for row in actions:
            env.step(row)
        return time.perf_counter() - start


def default_names() -> tuple[str, ...]:
    """Every environment, the optional ones (SB3's adapter, VMAS) where they are installed."""
    return tuple(n for n in ENVIRONMENTS if n not in OPTIONAL or OPTIONAL[n]())


def measure(
    names: Sequence[str] | None = None, *, repeats: int = 5, quick: bool = False
) -> dict[str, dict[str, Any]]:
    """Microseconds per agent-step of each environment.

    Returns:
        ``{name: {"us": median, "min": best, "agents": n, "steps": per block, ...}}``.
    """
    names = default_names() if names is None else tuple(names)
    if quick:
        repeats = 1
    runners: dict[str, Runner | VectorRunner] = {}
    results: dict[str, dict[str, Any]] = {}
    for name in names:
        kind = VectorRunner if name in VECTORS else Runner
        runner = runners[name] = kind(ENVIRONMENTS[name])
        n = len(runner.agents)
        steps = (1 if name in VECTORS else 2) if quick else max(1, round(BLOCKS[name] / n))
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
    """The results as a markdown table, with each ratio against :data:`BASELINE`.

    The last column compares with ``parallel_env`` (:data:`PARALLEL`) in the same run; below
    the table, the gain of the vector environment from 1 to 2 threads.
    """
    base = results.get(BASELINE)
    parallel = results.get(PARALLEL)
    rows = [
        "| environment | agents per step | us per agent-step | agent-steps per s "
        "| faster than SISL | faster than parallel_env |",
        "|---|---:|---:|---:|---:|---:|",
    ]
    for name, res in results.items():
        ratio = "" if base is None or name == BASELINE else f"{base['us'] / res['us']:,.0f}x"
        against = ""
        if parallel is not None and name != PARALLEL and name.startswith("seqq-vector"):
            against = f"{parallel['us'] / res['us']:,.1f}x"
        rows.append(
            f"| {name} | {res['agents']:,} | {res['us']:,.2f} | {1e6 / res['us']:,.0f} "
            f"| {ratio} | {against} |"
        )
    one, two = results.get("seqq-vector-1024-1t"), results.get("seqq-vector-1024-2t")
    if one is not None and two is not None:
        rows.append("")
        rows.append(f"vector environment, 1 -> 2 threads: {one['us'] / two['us']:.2f}x faster")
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
