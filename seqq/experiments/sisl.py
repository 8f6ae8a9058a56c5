"""seqq's learners on PettingZoo's SISL pursuit: the mapping, and a comparison with a table.

The mapping (:func:`evader_state`, :class:`PursuitSight`, :data:`MOVES`):

- **State**: pursuit_v6 shows each pursuer an ``obs_range x obs_range x 3`` window centred on
  it (channel 0 walls, 1 pursuers, 2 evaders; row ``i`` is ``dy = i - c``, column ``j`` is
  ``dx = j - c``). Bit k of the state is set when an evader lies in Moore direction k
  (:func:`seqq.toolkit.states.moore_direction`; an evader on the pursuer's own cell sets bit 0).
  8 bits, 256 states.
- **Actions**: SISL's five, ``0: x - 1, 1: x + 1, 2: y + 1, 3: y - 1, 4: stay``.
- **K**: the observation does not say where a pursuer is, so :class:`PursuitSight` reads the
  pursuer's grid position from the simulator (``env.unwrapped.env.pursuer_layer``), as the
  paper's robots know theirs; the evaders it sees are that position plus their offsets in the
  window, keyed by cell. No other policy in the comparison gets that position.

The comparison (:func:`compare`, ``seqq sisl`` or ``python -m seqq.experiments.sisl``) trains
``improved``, ``conventional`` and ``shared_table`` and runs a uniform random policy, each on
the same seeds (the same environment seed in every episode of a seed, and the same learner
seed), and writes ``episodes.csv`` (one row per episode), ``table.csv`` and ``table.md``: the
evaders caught and the team's reward per episode, by blocks of training episodes, as the mean
over seeds with a 95% t-interval (each seed's mean over the block is one sample).
"""

from __future__ import annotations

import argparse
import csv
import math
import sys
import time
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np

from seqq.experiments.stats import mean_band
from seqq.experiments.usage import EXIT_BAD_INPUT, Parser, UsageError, output_folder
from seqq.toolkit.marl import EnvLearners, Episode, Sighting
from seqq.toolkit.states import moore_direction

__all__ = [
    "ALGORITHMS",
    "MOVES",
    "PursuitSight",
    "compare",
    "evader_state",
    "evaders_caught",
    "main",
    "make_env",
    "run_one",
]

#: SISL pursuit's actions as ``(dx, dy)`` on its grid (``DiscreteAgent.motion_range``).
MOVES = ((-1, 0), (1, 0), (0, 1), (0, -1), (0, 0))
#: What the comparison runs: three of seqq's algorithms and a uniform random policy.
ALGORITHMS = ("improved", "conventional", "shared_table", "random")
#: The evaders channel of an observation.
EVADERS = 2


def evader_offsets(observation: np.ndarray) -> list[tuple[int, int]]:
    """``(dx, dy)`` of every cell of the window that holds an evader."""
    c = observation.shape[0] // 2
    rows, cols = np.nonzero(observation[:, :, EVADERS])
    return [(int(j) - c, int(i) - c) for i, j in zip(rows, cols, strict=True)]


def evader_state(agent: str, observation: np.ndarray) -> int:
    """The pursuer's 8 state bits: bit k set when an evader lies in Moore direction k."""
    key = 0
    for dx, dy in evader_offsets(observation):
        key |= 1 << moore_direction(dx, dy)
    return key


class PursuitSight:
    """What a pursuer tells K: its grid position (from the simulator) and the evaders it sees.

    Args:
        env: A pursuit_v6 ``parallel_env``.
    """

    def __init__(self, env: Any) -> None:
        self.raw = env.unwrapped

    def __call__(self, agent: str, observation: np.ndarray) -> Sighting:
        """The sighting of ``agent``: targets keyed by cell, ``x * y_size + y``."""
        core = self.raw.env
        at = core.pursuer_layer.get_position(self.raw.agent_name_mapping[agent])
        x, y = int(at[0]), int(at[1])
        seen = [(x + dx, y + dy) for dx, dy in evader_offsets(observation)]
        return Sighting((x, y), [(ex * core.y_size + ey, ex, ey) for ex, ey in seen])


def make_env(max_cycles: int, **params: Any) -> Any:
    """pursuit_v6's ParallelEnv with its defaults, rewards not shared (each pursuer its own).

    The team's reward, summed over pursuers, is the same with ``shared_reward`` on or off.
    """
    import pettingzoo

    params = {"shared_reward": False, **params}
    return pettingzoo.make("parallel", "sisl/pursuit-v6", max_cycles=max_cycles, **params)


def evaders_caught(env: Any) -> int:
    """Evaders removed so far in this episode (from the public ``state()``)."""
    left = round(float(env.state()[:, :, EVADERS].sum()))
    return int(env.unwrapped.env.n_evaders) - left


def episode_seed(seed: int, episode: int) -> int:
    """The environment's seed in ``episode`` of replicate ``seed``: the same for every policy."""
    return int(np.random.SeedSequence([seed, episode]).generate_state(1)[0])


def random_episode(env: Any, rng: np.random.Generator, episode: int, seed: int) -> Episode:
    """One episode of uniform random actions, one number of ``rng`` per agent and step."""
    env.reset(seed=seed)
    agents = list(env.possible_agents)
    n = int(env.action_space(agents[0]).n)
    totals = dict.fromkeys(agents, 0.0)
    steps = 0
    terminated = False
    while env.agents:
        u = rng.random(len(agents))
        actions = {a: min(int(u[k] * n), n - 1) for k, a in enumerate(agents) if a in env.agents}
        _, rewards, terms, _, _ = env.step(actions)
        steps += 1
        for agent, r in rewards.items():
            totals[agent] += float(r)
        terminated = terminated or any(terms.values())
    return Episode(episode, steps, totals, terminated, 1.0)


def run_one(
    algorithm: str, seed: int, episodes: int, max_cycles: int, n_evaders: int = 30
) -> list[dict[str, Any]]:
    """Train (or run) one policy for ``episodes`` episodes; one row per episode."""
    env = make_env(max_cycles, n_evaders=n_evaders)
    rng = np.random.default_rng(seed)
    team = None
    if algorithm != "random":
        team = EnvLearners(
            env,
            evader_state,
            n_state_bits=8,
            rng=rng,
            algorithm=algorithm,
            sight=PursuitSight(env),
            moves=MOVES,
        )
    rows = []
    for e in range(1, episodes + 1):
        s = episode_seed(seed, e)
        ep = random_episode(env, rng, e, s) if team is None else team.run_episode(seed=s)
        agent_steps = max(1, sum(ep.modes.values()))
        rows.append(
            {
                "algorithm": algorithm,
                "seed": seed,
                "episode": e,
                "steps": ep.steps,
                "caught": evaders_caught(env),
                "reward": ep.reward,
                "epsilon": ep.epsilon,
                "tracking": ep.modes.get("tracking", 0) / agent_steps,
                "guided": ep.modes.get("guided", 0) / agent_steps,
                "searching": ep.modes.get("searching", 0) / agent_steps,
                "rules": len(team.knowledge.rules) if team is not None else 0,
            }
        )
    env.close()
    return rows


def _run_task(task: tuple[str, int, int, int, int]) -> list[dict[str, Any]]:
    return run_one(*task)


def blocks_of(episodes: int, n_blocks: int) -> list[tuple[int, int]]:
    """``n_blocks`` consecutive ranges ``(first, last)`` of episodes 1..episodes, near equal."""
    n = max(1, min(n_blocks, episodes))
    edges = np.linspace(0, episodes, n + 1).round().astype(int)
    return [(int(edges[k]) + 1, int(edges[k + 1])) for k in range(n)]


#: The table's measures, with the range each can take (the interval is cut to it).
_MEASURES: dict[str, tuple[float, float] | None] = {
    "caught": (0.0, math.inf),
    "reward": None,
    "searching": (0.0, 1.0),
    "guided": (0.0, 1.0),
}


def summarize(rows: list[dict[str, Any]], episodes: int, n_blocks: int) -> list[dict[str, Any]]:
    """The table: per policy and block, mean over seeds with a 95% t-interval."""
    from scipy.stats import t as student

    seeds = sorted({r["seed"] for r in rows})
    z = float(student.ppf(0.975, len(seeds) - 1)) if len(seeds) > 1 else 0.0
    table = []
    for algorithm in ALGORITHMS:
        mine = [r for r in rows if r["algorithm"] == algorithm]
        for first, last in blocks_of(episodes, n_blocks) if mine else ():
            block = [r for r in mine if first <= r["episode"] <= last]
            row: dict[str, Any] = {"algorithm": algorithm, "episodes": f"{first}-{last}"}
            for measure, clip in _MEASURES.items():
                # one sample per seed: its mean over the block's episodes
                per_seed = [np.mean([r[measure] for r in block if r["seed"] == s]) for s in seeds]
                mean, low, high = mean_band(np.array(per_seed)[:, None], z=z, clip=clip)
                row[measure] = float(mean[0])
                row[f"{measure}_low"] = float(low[0])
                row[f"{measure}_high"] = float(high[0])
            table.append(row)
    return table


def markdown(table: list[dict[str, Any]], n_seeds: int, setting: str) -> str:
    """The table as Markdown: mean [95% CI] over ``n_seeds`` seeds, under ``setting``."""
    lines = [
        f"{setting}; mean over {n_seeds} seeds [95% t-interval over the seeds' block means].",
        "",
        "| policy | episodes | evaders caught / episode | team reward / episode | "
        "in S_0, guided by K (%) | in S_0, searching (%) |",
        "|---|---|---|---|---|---|",
    ]
    for r in table:
        lines.append(
            f"| {r['algorithm']} | {r['episodes']} "
            f"| {r['caught']:.2f} [{r['caught_low']:.2f}, {r['caught_high']:.2f}] "
            f"| {r['reward']:.1f} [{r['reward_low']:.1f}, {r['reward_high']:.1f}] "
            + (
                "| - | - |"
                if r["algorithm"] == "random"
                else f"| {100 * r['guided']:.1f} | {100 * r['searching']:.1f} |"
            )
        )
    return "\n".join(lines) + "\n"


def _write_csv(path: Path, rows: list[dict[str, Any]]) -> None:
    with path.open("w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)


def compare(
    *,
    episodes: int,
    seeds: int,
    max_cycles: int,
    out: Path,
    n_evaders: int = 30,
    jobs: int = 1,
    n_blocks: int = 4,
    algorithms: Sequence[str] = ALGORITHMS,
) -> list[dict[str, Any]]:
    """Run every policy on seeds ``0 .. seeds - 1`` and write the episodes and the table.

    Returns:
        The table's rows.
    """
    tasks = [(a, s, episodes, max_cycles, n_evaders) for a in algorithms for s in range(seeds)]
    if jobs > 1:
        with ProcessPoolExecutor(max_workers=jobs) as pool:
            results = list(pool.map(_run_task, tasks))
    else:
        results = [_run_task(t) for t in tasks]
    rows = [r for result in results for r in result]
    table = summarize(rows, episodes, n_blocks)
    out.mkdir(parents=True, exist_ok=True)
    _write_csv(out / "episodes.csv", rows)
    _write_csv(out / "table.csv", table)
    setting = (
        f"SISL pursuit_v6, 8 pursuers, {n_evaders} evaders, max_cycles={max_cycles}, "
        f"{episodes} training episodes"
    )
    (out / "table.md").write_text(markdown(table, seeds, setting))
    return table


def _positive(name: str, high: int) -> Any:
    def convert(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            value = None
        if value is None or not 1 <= value <= high:
            raise argparse.ArgumentTypeError(
                f"{name} must be an integer in [1, {high}], actual value: {text!r}"
            )
        return value

    return convert


def main(argv: Sequence[str] | None = None) -> int:
    """``seqq sisl``: the comparison on SISL pursuit; returns the exit status."""
    parser = Parser(
        prog="seqq sisl",
        description="Train seqq's learners and a random policy on PettingZoo's SISL pursuit "
        "on the same seeds; write episodes.csv, table.csv and table.md.",
    )
    parser.add_argument("--episodes", type=_positive("episodes", 10**6), default=20)
    parser.add_argument("--seeds", type=_positive("seeds", 10**4), default=4)
    parser.add_argument("--max-cycles", type=_positive("max_cycles", 10**6), default=100)
    parser.add_argument("--evaders", type=_positive("evaders", 10**4), default=30)
    parser.add_argument("--blocks", type=_positive("blocks", 1000), default=4)
    parser.add_argument("--jobs", type=_positive("jobs", 256), default=2)
    parser.add_argument("--out", type=Path, default=Path("results/sisl"))
    try:
        args = parser.parse_args(argv)
        output_folder(args.out, "--out")
    except UsageError as exc:
        print(f"seqq sisl: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    start = time.perf_counter()
    compare(
        episodes=args.episodes,
        seeds=args.seeds,
        max_cycles=args.max_cycles,
        out=args.out,
        n_evaders=args.evaders,
        jobs=args.jobs,
        n_blocks=args.blocks,
    )
    print((args.out / "table.md").read_text(), end="")
    print(f"wrote {args.out / 'table.md'} in {time.perf_counter() - start:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
