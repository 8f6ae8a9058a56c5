"""What the toolkit itself costs per agent-step, against Mesa's boid_flockers in the same run.

Run from the repository root::

    python -m benchmarks.toolkit_cost            # 7 repeats
    python -m benchmarks.toolkit_cost --quick    # a smoke run

The task does almost nothing: 24 robots on a 10 x 10 grid (Mesa's ``OrthogonalMooreGrid``)
whose ``observe`` returns a random 8-bit state (from the model's own ``random``), or always 0
(``-empty``: every robot in ``S_0``, searching), and whose ``perform`` does nothing. What a
step costs is then what the toolkit adds: the step's uniform numbers, sense (the rule's
lookup, K), choose (eq. 3), learn (eq. 11, the expertise sums), the trial loop and the
DataCollector's reporters. Mesa's ``BoidFlockers`` runs at the same 24 agents, in a 10 x 10
space (``benchmarks.bench``), in the same process, blocks rotated from repeat to repeat; the
figure is the median of the repeats, and the ratio says how many of the toolkit's agent-steps
fit in one of boid_flockers'.

Two rows are floors under the others. ``task-calls``: the same robots' own methods, called as
an improved step calls them (``observe`` twice, ``sight``, ``tracked``, ``perform``,
``reward``), with nothing of the toolkit between them. ``mesa-step``: a Mesa model whose
``step`` does nothing, stepped the same way, per agent-step of 24 agents: what every Mesa model
pays for ``model.step()`` (Mesa 3.5 runs it through its event list). Below the table, what the
toolkit itself adds: the improved row less those two floors.
"""

from __future__ import annotations

import argparse
import statistics
import time
from collections.abc import Sequence
from typing import Any

import mesa
from mesa.discrete_space import CellAgent, OrthogonalMooreGrid

from benchmarks import bench
from benchmarks.bench import BASELINE, SEED
from seqq.toolkit import LEARNING_PARAMETERS, LearningModel, LearningRobot

__all__ = ["IMPLEMENTATIONS", "EmptyModel", "TaskCalls", "build", "main", "measure"]

#: The rows: the task under two algorithms, with random states or always ``S_0``; the task's
#: own calls alone; an empty Mesa model's step; and Mesa's boid_flockers.
IMPLEMENTATIONS = (
    "improved",
    "conventional",
    "improved-empty",
    "task-calls",
    "mesa-step",
    BASELINE,
)
N_AGENTS = 24


class IdleRobot(LearningRobot, CellAgent):
    """A robot that senses a random 8-bit state (or nothing) and whose actions do nothing."""

    def __init__(self, model: IdleModel) -> None:
        super().__init__(model)
        self.bits = model.bits
        self.reset()

    def observe(self) -> int:
        return self.model.random.getrandbits(self.bits) if self.bits else 0

    def perform(self, action: int) -> None:
        pass

    def reward(self) -> float:
        return 0.0

    def where(self) -> tuple[float, float]:
        x, y = self.cell.coordinate
        return float(x), float(y)

    def head_for(self, target: Any) -> int:
        return 0


class IdleModel(LearningModel):
    """24 idle robots on a 10 x 10 grid; a trial never ends before ``max_trial_steps``."""

    PARAMETERS = LEARNING_PARAMETERS

    def __init__(self, bits: int = 8, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        self.bits = bits
        self.grid = OrthogonalMooreGrid((10, 10), torus=False, random=self.random)
        robots = [IdleRobot(self) for _ in range(N_AGENTS)]
        self.start(robots, n_state_bits=8, n_actions=8)

    def place(self) -> None:
        cells = list(self.grid.all_cells)
        for robot, k in zip(self.robots, self.rng.permutation(len(cells)).tolist(), strict=False):
            robot.cell = cells[k]

    def trial_done(self) -> bool:
        return False


class TaskCalls:
    """The calls an improved step makes into the task's robots, and nothing else."""

    def __init__(self, model: IdleModel) -> None:
        self.robots = model.robots

    def step(self) -> None:
        """Each robot's methods, in the order the toolkit calls them in one step."""
        for robot in self.robots:
            robot.observe()
            robot.sight()
            robot.tracked()
            robot.perform(0)
            robot.reward()
            robot.observe()


class EmptyModel(mesa.Model):
    """A Mesa model whose step does nothing: the cost of ``model.step()`` itself."""

    def step(self) -> None:
        """Nothing: only Mesa's own work around it is timed."""


def build(implementation: str, seed: int = SEED) -> Any:
    """One model of :data:`IMPLEMENTATIONS` (``task-calls``: a :class:`TaskCalls`)."""
    if implementation == BASELINE:  # 24 boids in 10 x 10, vision 1, on every Mesa version
        return bench.build(BASELINE, N_AGENTS, seed)
    if implementation == "task-calls":
        return TaskCalls(build("improved", seed))
    if implementation == "mesa-step":
        return EmptyModel(rng=seed)
    algorithm, _, empty = implementation.partition("-")
    return IdleModel(
        algorithm=algorithm, bits=0 if empty else 8, n_trials=10**6, max_trial_steps=500, seed=seed
    )


def measure(
    implementations: Sequence[str] = IMPLEMENTATIONS,
    *,
    repeats: int = 7,
    steps: int = 1_000,
    warmup: int = 200,
) -> dict[str, dict[str, Any]]:
    """Microseconds per agent-step of each implementation: ``{name: {"us", "samples"}}``."""
    models = {name: build(name) for name in implementations}
    for model in models.values():
        for _ in range(warmup):
            model.step()
    samples: dict[str, list[float]] = {name: [] for name in implementations}
    order = list(implementations)
    for r in range(repeats):
        for name in order[r % len(order) :] + order[: r % len(order)]:
            model = models[name]
            start = time.perf_counter()
            for _ in range(steps):
                model.step()
            samples[name].append((time.perf_counter() - start) / (steps * N_AGENTS) * 1e6)
    return {name: {"us": statistics.median(s), "samples": s} for name, s in samples.items()}


def _paired(results: dict[str, dict[str, Any]], us: Sequence[float]) -> str:
    """boid_flockers over ``us`` repeat by repeat (the same rotation): median (least-most)."""
    ratios = [b / u for b, u in zip(results[BASELINE]["samples"], us, strict=True) if u > 0]
    if not ratios:
        return ""
    return f"{statistics.median(ratios):.1f} ({min(ratios):.1f}-{max(ratios):.1f})"


def report(results: dict[str, dict[str, Any]]) -> str:
    """A Markdown table: us per agent-step, and the ratio to boid_flockers.

    The ratio is of the medians, and, in the last column, repeat by repeat: each repeat times
    every row once, close together, so its ratios are not moved by the machine's drift from
    one repeat to the next; the median of those and their range.
    """
    base = results[BASELINE]["us"]
    rows = [
        "| task | us per agent-step | boid_flockers / this | the same, per repeat |",
        "|---|---|---|---|",
    ]
    for name, figures in results.items():
        paired = "" if name == BASELINE else _paired(results, figures["samples"])
        rows.append(f"| {name} | {figures['us']:.2f} | {base / figures['us']:.1f} | {paired} |")
    floors = ("improved", "task-calls", "mesa-step")
    if all(name in results for name in floors):
        own = results["improved"]["us"] - results["task-calls"]["us"] - results["mesa-step"]["us"]
        columns = (results[name]["samples"] for name in floors)
        per_repeat = [a - b - c for a, b, c in zip(*columns, strict=True)]
        rows.append("")
        rows.append(
            f"What the toolkit adds under improved (improved less task-calls and mesa-step): "
            f"{own:.2f} us per agent-step"
            + (f", boid_flockers / that = {base / own:.1f}" if own > 0 else "")
            + (f"; per repeat {adds}" if (adds := _paired(results, per_repeat)) else "")
        )
    return "\n".join(rows)


def main(argv: Sequence[str] | None = None) -> int:
    """Run the benchmark and print its table."""
    parser = argparse.ArgumentParser(prog="python -m benchmarks.toolkit_cost")
    parser.add_argument("--quick", action="store_true", help="a smoke run (few steps)")
    args = parser.parse_args(argv)
    results = measure(repeats=2, steps=20, warmup=5) if args.quick else measure()
    print(report(results))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
