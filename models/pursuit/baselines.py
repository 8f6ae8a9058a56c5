"""The paper's method against deep MARL, on the paper's own task, on one budget axis.

``seqq reproduce --experiment baselines`` (the ``deep`` extra) trains, on the paper's settings
(20 predators, 4 preys, the disc rule, 500-step trials):

- **random**: every predator picks a uniform random action (it learns nothing);
- **conventional**, **improved**, **improved, guide_limit 8** and **shared_kb**: seqq's
  learners, as the model runs them (the compiled engine);
- **IPPO**: Stable-Baselines3's PPO with one policy shared by the 20 predators, on the
  model's PettingZoo environment (``models.pursuit.env``: the sector state as observation,
  the approach reward only), with SB3's default settings, and with the learning rate that a
  small search picked (:func:`ippo_search`).

Every method is evaluated at the same checkpoints of environment steps consumed (one step
moves every predator once: 20 agent-steps), on held-out seeds, with learning off:

- a tabular learner's knowledge (its rules R, the robots' tables and expertise) is copied
  into a new model for each evaluation episode, with ``alpha = 0`` (eq. 11 changes nothing),
  one trial (so neither WSS nor epsilon's decay runs) and the epsilon the learner acts with at
  the checkpoint: it acts as it would in training, and learns nothing;
- IPPO's policy samples its actions (``predict(deterministic=False)``; SB3's PPO explores by
  sampling, so that is the policy it trains);
- K, the team's knowledge of where preys are, works inside an evaluation episode as in any
  trial; it starts empty.

The training seeds, the evaluation seeds (held out: no training run meets them) and the
search's own seeds are three disjoint sets. Each training run's CPU time is measured in its
own process, training only. See docs/baselines.md for a full run.
"""

from __future__ import annotations

import json
import math
import os
import sys
import time
from collections.abc import Callable, Sequence
from concurrent.futures import Future, ProcessPoolExecutor
from dataclasses import asdict, dataclass, field, replace
from itertools import pairwise
from multiprocessing import get_context
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from models.pursuit.model import PursuitModel
from seqq.lifetime import release_model

__all__ = [
    "FULL",
    "METHODS",
    "QUICK",
    "REDUCED",
    "Budget",
    "Method",
    "curve_table",
    "evaluate_env",
    "evaluate_tabular",
    "frozen_model",
    "level_table",
    "reproduce_baselines",
    "run_task",
    "search_table",
    "verdict_table",
]

#: The paper's settings (section 5): every other parameter is the model's default.
PAPER = {"n_predators": 20, "n_preys": 4, "surround": "disc"}
#: SB3's PPO default learning rate.
DEFAULT_LR = 3e-4


@dataclass(frozen=True)
class Method:
    """One method of the comparison."""

    name: str
    """Its key in the tables."""
    label: str
    """Its name in the report."""
    kind: str
    """``"random"``, ``"tabular"`` (a seqq learner) or ``"ippo"``."""
    params: dict[str, Any] = field(default_factory=dict)
    """The model's parameters (tabular) or PPO's keyword arguments (ippo)."""


#: The methods, in the report's order; IPPO with the searched learning rate is added by the run.
METHODS: dict[str, Method] = {
    m.name: m
    for m in [
        Method("random", "random", "random"),
        Method("conventional", "conventional", "tabular", {"algorithm": "conventional"}),
        Method("improved", "improved", "tabular", {"algorithm": "improved"}),
        Method(
            "improved_gl8",
            "improved, guide_limit 8",
            "tabular",
            {"algorithm": "improved", "guide_limit": 8},
        ),
        Method("shared_kb", "shared_kb", "tabular", {"algorithm": "shared_kb"}),
        Method("ippo", "IPPO (SB3 defaults)", "ippo", {}),
    ]
}


@dataclass(frozen=True)
class Budget:
    """What one run of the experiment does."""

    checkpoints: tuple[int, ...]
    """Environment steps at which every method is evaluated, from 0 (untrained)."""
    seeds: tuple[int, ...]
    """Training seeds of every method."""
    eval_seeds: tuple[int, ...]
    """The held-out episodes' seeds, the same for every method and checkpoint."""
    search_lrs: tuple[float, ...]
    """IPPO's learning rates searched (SB3's default among them)."""
    search_seeds: tuple[int, ...]
    """Training seeds of the search."""
    search_steps: int
    """Environment steps each searched run trains for."""
    search_eval_seeds: tuple[int, ...]
    """Episodes' seeds the search is judged on (neither trained on nor held out)."""
    max_trial_steps: int = 500
    """The step limit of an episode."""
    ppo: tuple[tuple[str, Any], ...] = ()
    """PPO's settings other than the learning rate (none: SB3's defaults)."""
    levels: tuple[tuple[float, float], ...] = ((200.0, 0.9), (150.0, 0.9))
    """``(execution time, completion)`` levels: the budget each method needs to reach each."""
    planned: str = ""
    """The time it is planned to take, for the report."""
    ippo_steps: int | None = None
    """IPPO's last checkpoint (None: every checkpoint), when its runs cannot go as far as
    the others' in the time at hand."""
    name: str = "full"
    """What the report calls the budget."""

    def __post_init__(self) -> None:
        c = list(self.checkpoints)
        if not c or c[0] != 0 or any(b <= a for a, b in pairwise(c)):
            raise ValueError(f"checkpoints must start at 0 and increase, actual value: {c}")
        for name in ("seeds", "eval_seeds", "search_seeds", "search_eval_seeds"):
            if not getattr(self, name):
                raise ValueError(f"{name} must not be empty, actual value: ()")
        sets = [set(self.seeds), set(self.eval_seeds), set(self.search_seeds),
                set(self.search_eval_seeds)]  # fmt: skip
        if sum(map(len, sets)) != len(set().union(*sets)):
            raise ValueError(
                "seeds, eval_seeds, search_seeds and search_eval_seeds must be disjoint, "
                f"actual value: {[sorted(s) for s in sets]}"
            )
        if self.ippo_steps is not None and self.ippo_steps not in self.checkpoints[1:]:
            raise ValueError(
                f"ippo_steps must be None or a checkpoint after 0 ({list(c[1:])}), actual "
                f"value: {self.ippo_steps}"
            )
        if DEFAULT_LR not in self.search_lrs:
            raise ValueError(
                f"search_lrs must hold SB3's default {DEFAULT_LR}, actual value: {self.search_lrs}"
            )

    @property
    def params(self) -> dict[str, Any]:
        """The task's model parameters."""
        return {**PAPER, "max_trial_steps": self.max_trial_steps}


#: The full run: 5 training seeds, checkpoints up to 102,400 environment steps (2,048,000
#: agent-steps, 50 of PPO's default rollouts of 2,048 steps), 10 held-out episodes each.
FULL = Budget(
    checkpoints=(0, 2048, 4096, 8192, 16384, 32768, 65536, 102400),
    seeds=(0, 1, 2, 3, 4),
    eval_seeds=tuple(range(10_000, 10_010)),
    search_lrs=(1e-4, 3e-4, 1e-3, 3e-3),
    search_seeds=(100,),
    search_steps=51200,
    search_eval_seeds=tuple(range(20_000, 20_010)),
    planned="1 to 10 hours of wall time on 2 cores: IPPO's runs dominate, 50 rollouts of "
    "2,048 steps each, which cost 5 to 50 s of CPU a rollout (a quiet machine or a shared one; "
    "docs/baselines.md)",
)
#: What fitted in the time at hand on 2 cores shared with other work, where PPO's default
#: rollout (2,048 steps, 10 epochs of minibatches of 64) cost about 50 s of CPU: seqq's
#: learners and random to the full budget, IPPO to one rollout, 2,048 environment steps
#: (40,960 agent-steps), its search at that budget.
REDUCED = replace(
    FULL, ippo_steps=2048, search_steps=2048, search_lrs=(3e-4, 1e-3, 3e-3), name="reduced",
    planned="about 40 minutes of wall time on 2 cores shared with other work (2 worker "
    "processes)",
)  # fmt: skip
#: A smoke test: a tiny budget, short episodes and PPO's rollouts shrunk to fit.
QUICK = Budget(
    checkpoints=(0, 64, 128),
    seeds=(0, 1),
    eval_seeds=(10_000, 10_001),
    search_lrs=(3e-4, 3e-3, 3e-2),
    search_seeds=(100,),
    search_steps=64,
    search_eval_seeds=(20_000, 20_001),
    max_trial_steps=60,
    ppo=(("n_steps", 32), ("batch_size", 32), ("n_epochs", 2)),
    planned="under a minute",
    name="quick",
)


# -- evaluation --------------------------------------------------------------------------------
def frozen_model(model: PursuitModel, seed: int) -> PursuitModel:
    """One evaluation episode's model: ``model``'s team as it is now, learning nothing.

    A new one-trial model warm-started from a copy of ``model.knowledge`` (rules R, the
    robots' tables and expertise), with ``alpha = 0`` and ``model``'s current epsilon, on
    ``seed``; ``model`` itself is not touched. Its trial ends before anything is shared.
    """
    params = {k: model.params[k] for k in PursuitModel.PARAMETERS if k not in _RUN_OWN}
    epsilon = float(model.learner.epsilon)
    return PursuitModel(
        **params, alpha=0.0, epsilon=epsilon,
        epsilon_min=min(epsilon, model.params["epsilon_min"]),
        knowledge=model.knowledge, n_trials=1, closing_step=False, step_data="last", seed=seed,
    )  # fmt: skip


def evaluate_tabular(model: PursuitModel, eval_seeds: Sequence[int]) -> list[dict[str, Any]]:
    """Episodes on ``eval_seeds`` of ``model``'s team as it is now (:func:`frozen_model`)."""
    rows = []
    for seed in eval_seeds:
        frozen = frozen_model(model, seed)
        frozen.run_model()
        trial = frozen.trials_frame().iloc[0]
        rows.append(_episode(seed, int(trial["steps"]), bool(trial["completed"]),
                             int(trial["surrounded"])))  # fmt: skip
        release_model(frozen)
    return rows


#: Parameters of a training run that an evaluation model sets itself.
_RUN_OWN = ("seed", "knowledge", "resume", "n_trials", "closing_step", "step_data",
            "alpha", "epsilon", "epsilon_min")  # fmt: skip


def _episode(seed: int, steps: int, completed: bool, surrounded: int) -> dict[str, Any]:
    return {"eval_seed": seed, "steps": steps, "completed": completed, "surrounded": surrounded}


def evaluate_env(
    env: Any, act: Callable[[np.ndarray], np.ndarray], eval_seeds: Sequence[int]
) -> list[dict[str, Any]]:
    """Episodes on ``eval_seeds`` of the pursuit environment with the predators' ``act``.

    ``act(observations) -> actions`` gets every predator's observation, one row each, and
    returns their actions. The environment's episode with seed ``s`` is the model's trial with
    seed ``s``: the same placement.
    """
    names = env.possible_agents
    rows = []
    for seed in eval_seeds:
        observations, _ = env.reset(seed=seed)
        done = False
        while env.agents:
            actions = act(np.stack([observations[a] for a in names]))
            observations, _, terminations, _, _ = env.step(
                dict(zip(names, actions.tolist(), strict=True))
            )
            done = bool(terminations[names[0]])
        model = env.model
        rows.append(_episode(seed, int(model.trial_step), done, int(model.n_surrounded)))
    return rows


class RandomPolicy:
    """Uniform random actions, from ``rng``."""

    def __init__(self, n_actions: int, rng: np.random.Generator) -> None:
        self.n_actions = n_actions
        self.rng = rng

    def __call__(self, observations: np.ndarray) -> np.ndarray:
        """One uniform action per row."""
        return self.rng.integers(0, self.n_actions, len(observations))


# -- training runs -------------------------------------------------------------------------
@dataclass(frozen=True)
class Task:
    """One training run: a method on a seed, evaluated at checkpoints."""

    method: Method
    seed: int
    checkpoints: tuple[int, ...]
    eval_seeds: tuple[int, ...]
    params: dict[str, Any]
    ppo: tuple[tuple[str, Any], ...] = ()
    stage: str = "main"
    """``"main"`` or ``"search"``."""

    @property
    def key(self) -> str:
        """Its file's stem under ``runs/``."""
        return f"{self.stage}-{self.method.name}-seed{self.seed}"


def _row_frame(task: Task, point: dict[str, Any], episodes: list[dict[str, Any]]) -> pd.DataFrame:
    frame = pd.DataFrame(episodes)
    n = task.params["n_predators"]
    lr = task.method.params.get("learning_rate", math.nan)
    return frame.assign(
        stage=task.stage, method=task.method.name, learning_rate=lr, seed=task.seed,
        checkpoint=point["checkpoint"], env_steps=point["env_steps"],
        agent_steps=point["env_steps"] * n, cpu_seconds=point["cpu_seconds"],
    )  # fmt: skip


def run_task(task: Task) -> pd.DataFrame:
    """Train ``task``'s method and evaluate it at its checkpoints: one row per episode.

    ``cpu_seconds`` is the training's CPU time up to the checkpoint; ``run_cpu_seconds`` the
    whole run's, evaluations included.
    """
    runners = {"tabular": _run_tabular, "random": _run_random, "ippo": _run_ippo}
    kind = task.method.kind
    if kind not in runners:
        raise ValueError(f"method kind must be random, tabular or ippo, actual value: {kind!r}")
    t0 = time.process_time()
    frame = runners[kind](task)
    return frame.assign(run_cpu_seconds=time.process_time() - t0)


def _run_tabular(task: Task) -> pd.DataFrame:
    model = PursuitModel(**task.params, **task.method.params, n_trials=10_000_000,
                         closing_step=False, step_data="last", seed=task.seed)  # fmt: skip
    cpu = 0.0
    frames = []
    for point in task.checkpoints:
        t0 = time.process_time()
        model.advance(point)
        cpu += time.process_time() - t0
        at = {"checkpoint": point, "env_steps": model.steps, "cpu_seconds": cpu}
        frames.append(_row_frame(task, at, evaluate_tabular(model, task.eval_seeds)))
    release_model(model)
    return pd.concat(frames, ignore_index=True)


def _run_random(task: Task) -> pd.DataFrame:
    from models.pursuit.env import parallel_env

    env = parallel_env(**task.params)
    act = RandomPolicy(env.action_space(env.possible_agents[0]).n,
                       np.random.default_rng(task.seed))  # fmt: skip
    frames = [
        _row_frame(task, {"checkpoint": point, "env_steps": point, "cpu_seconds": 0.0},
                   evaluate_env(env, act, task.eval_seeds))
        for point in task.checkpoints
    ]  # fmt: skip
    env.close()
    return pd.concat(frames, ignore_index=True)


def _run_ippo(task: Task) -> pd.DataFrame:
    from models.pursuit.env import parallel_env
    from seqq.experiments import ippo

    train_env = parallel_env(**task.params)
    eval_env = parallel_env(**task.params)
    checkpoints = iter(task.checkpoints)

    def evaluate(policy: ippo.CheckpointPolicy) -> pd.DataFrame:
        at = {"checkpoint": next(checkpoints), "env_steps": policy.env_steps,
              "cpu_seconds": policy.cpu_seconds}  # fmt: skip
        return _row_frame(task, at, evaluate_env(eval_env, policy.act, task.eval_seeds))

    frames = ippo.train(
        train_env,
        seed=task.seed,
        checkpoints=task.checkpoints,
        evaluate=evaluate,
        eval_seed=task.seed * 1000,
        **{**dict(task.ppo), **task.method.params},
    )
    eval_env.close()
    return pd.concat(frames, ignore_index=True)


def ippo_method(lr: float, *, searched: bool = False) -> Method:
    """IPPO with learning rate ``lr``: SB3's defaults (``ippo``) or a searched one."""
    if lr == DEFAULT_LR and not searched:
        return replace(METHODS["ippo"], params={"learning_rate": lr})
    name = "ippo_tuned" if searched else f"ippo_lr{lr:g}"
    label = f"IPPO (learning rate {lr:g}, searched)" if searched else f"IPPO (lr {lr:g})"
    return Method(name, label, "ippo", {"learning_rate": lr})


def _run_all(
    tasks: list[Task], runs: Path, pool: ProcessPoolExecutor | None, progress: bool
) -> list[Future | pd.DataFrame]:
    """Start each task not already on disk; a finished one is its frame."""
    found: list[Future | pd.DataFrame] = []
    for task in tasks:
        path = runs / f"{task.key}.csv"
        if path.is_file():
            found.append(pd.read_csv(path))
        elif pool is None:
            found.append(_save(run_task(task), path, progress))
        else:
            future = pool.submit(run_task, task)
            future.add_done_callback(lambda f, p=path: _save(f.result(), p, progress))
            found.append(future)
    return found


def _save(frame: pd.DataFrame, path: Path, progress: bool) -> pd.DataFrame:
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(".tmp")
    frame.to_csv(tmp, index=False)
    os.replace(tmp, path)
    if progress:
        print(f"[baselines] {path.stem} done", file=sys.stderr, flush=True)
    return frame


def _frames(found: list[Future | pd.DataFrame]) -> pd.DataFrame:
    return pd.concat(
        [f.result() if isinstance(f, Future) else f for f in found], ignore_index=True
    )


def _worker_init() -> None:
    """One thread per worker for torch and the BLAS: the machine's cores are shared."""
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    try:
        import torch
    except ImportError:
        return
    torch.set_num_threads(1)


# -- the tables ------------------------------------------------------------------------------
def per_seed(evaluations: pd.DataFrame) -> pd.DataFrame:
    """Each training run's evaluation at each checkpoint: the mean over its episodes."""
    return (
        evaluations.groupby(["method", "seed", "checkpoint"], sort=False)
        .agg(
            env_steps=("env_steps", "first"),
            agent_steps=("agent_steps", "first"),
            cpu_seconds=("cpu_seconds", "first"),
            steps=("steps", "mean"),
            completion=("completed", "mean"),
        )
        .reset_index()
    )


def t_interval(values: np.ndarray, clip: tuple[float, float]) -> tuple[float, float, float]:
    """Mean of ``values`` with a 95% t-interval, cut to ``clip`` (the mean alone for one)."""
    from scipy.stats import t as student

    x = np.asarray(values, dtype=float)
    mean = float(x.mean())
    if x.size < 2:
        return mean, mean, mean
    half = float(student.ppf(0.975, x.size - 1)) * float(x.std(ddof=1)) / math.sqrt(x.size)
    return mean, max(clip[0], mean - half), min(clip[1], mean + half)


def curve_table(evaluations: pd.DataFrame, max_trial_steps: int) -> pd.DataFrame:
    """Per method and checkpoint: execution time and completion, with 95% intervals.

    Each training seed's mean over the held-out episodes is one sample; the table has their
    mean with a t-interval, and the environment steps, agent-steps and CPU seconds of
    training consumed (means over the seeds).
    """
    rows = []
    for (method, point), group in per_seed(evaluations).groupby(["method", "checkpoint"],
                                                                 sort=False):  # fmt: skip
        steps = t_interval(group["steps"].to_numpy(), (1.0, float(max_trial_steps)))
        done = t_interval(group["completion"].to_numpy(), (0.0, 1.0))
        rows.append({
            "method": method, "checkpoint": int(point), "seeds": len(group),
            "env_steps": float(group["env_steps"].mean()),
            "agent_steps": float(group["agent_steps"].mean()),
            "cpu_seconds": float(group["cpu_seconds"].mean()),
            "steps": steps[0], "steps_low": steps[1], "steps_high": steps[2],
            "completion": done[0], "completion_low": done[1], "completion_high": done[2],
        })  # fmt: skip
    return pd.DataFrame(rows)


def level_table(curve: pd.DataFrame, per_run: pd.DataFrame, levels: Sequence) -> pd.DataFrame:
    """For each level and method, the first checkpoint at which the method is at the level.

    At the level: the mean over the seeds of the execution time at most, of the completion
    at least, the level's. The row has the environment steps, agent-steps and CPU seconds
    consumed then, and how many seeds were at it on their own.
    """
    rows = []
    for max_steps, min_completion in levels:
        for method, group in curve.groupby("method", sort=False):
            at = group[(group["steps"] <= max_steps) & (group["completion"] >= min_completion)]
            row: dict[str, Any] = {
                "level": f"<= {max_steps:g} steps, >= {min_completion:.0%} completed",
                "method": method,
                "reached": not at.empty,
            }
            if not at.empty:
                first = at.iloc[0]
                runs = per_run[(per_run["method"] == method)
                               & (per_run["checkpoint"] == first["checkpoint"])]  # fmt: skip
                ok = (runs["steps"] <= max_steps) & (runs["completion"] >= min_completion)
                row.update(
                    checkpoint=int(first["checkpoint"]),
                    env_steps=float(first["env_steps"]),
                    agent_steps=float(first["agent_steps"]),
                    cpu_seconds=float(first["cpu_seconds"]),
                    seeds_at_level=f"{int(ok.sum())}/{len(runs)}",
                )
            rows.append(row)
    return pd.DataFrame(rows)


def verdict_table(curve: pd.DataFrame, per_run: pd.DataFrame) -> pd.DataFrame:
    """Which method wins at the smallest budget and at the largest.

    The smallest is the first checkpoint after 0; the large one the last checkpoint that
    every method reached; when some methods went farther (a budget that stops IPPO early),
    a third row, ``largest``, compares those at the last checkpoint. The winner has the
    lowest mean execution time (ties: the higher completion); it wins clearly when its
    interval lies below the runner-up's. The row gives the Mann-Whitney p of the two over
    the seeds.
    """
    from seqq.experiments.stats import mann_whitney

    points = sorted(curve["checkpoint"].unique())
    common = min(curve.groupby("method")["checkpoint"].max())
    budgets = [("small", points[1] if len(points) > 1 else points[0]), ("large", common)]
    if points[-1] > common:
        budgets.append(("largest", points[-1]))
    rows = []
    for budget, point in budgets:
        at = curve[curve["checkpoint"] == point].sort_values(
            ["steps", "completion"], ascending=[True, False], kind="stable"
        )
        best, second = at.iloc[0], at.iloc[1] if len(at) > 1 else at.iloc[0]

        def seeds(method: str, point: int = point) -> np.ndarray:
            mine = per_run[(per_run["method"] == method) & (per_run["checkpoint"] == point)]
            return mine["steps"].to_numpy()

        _, p = mann_whitney(seeds(best["method"]), seeds(second["method"]))
        clear = bool(best["steps_high"] < second["steps_low"])
        rows.append({
            "budget": budget, "checkpoint": int(point), "methods": len(at),
            "agent_steps": float(best["agent_steps"]),
            "winner": best["method"], "winner_steps": float(best["steps"]),
            "winner_completion": float(best["completion"]),
            "runner_up": second["method"], "runner_up_steps": float(second["steps"]),
            "runner_up_completion": float(second["completion"]),
            "mwu_p": p, "clear": clear,
        })  # fmt: skip
    return pd.DataFrame(rows)


def search_table(search: pd.DataFrame) -> pd.DataFrame:
    """IPPO's learning-rate search: per rate, the result at the end of the search's budget.

    Execution time and completion are means over the search's seeds and episodes; ``chosen``
    marks the fastest (ties: the higher completion).
    """
    last = search[search["checkpoint"] == search["checkpoint"].max()]
    table = (
        last.groupby("learning_rate")
        .agg(
            env_steps=("env_steps", "mean"),
            cpu_seconds=("cpu_seconds", "mean"),
            steps=("steps", "mean"),
            completion=("completed", "mean"),
        )
        .reset_index()
        .sort_values(["steps", "completion"], ascending=[True, False], kind="stable")
    )
    table["chosen"] = False
    table.iloc[0, table.columns.get_loc("chosen")] = True
    return table.sort_values("learning_rate").reset_index(drop=True)


# -- the run ---------------------------------------------------------------------------------
def _tasks(budget: Budget, methods: Sequence[Method], stage: str = "main") -> list[Task]:
    seeds = budget.seeds if stage == "main" else budget.search_seeds
    evals = budget.eval_seeds if stage == "main" else budget.search_eval_seeds
    tasks = []
    for method in methods:
        points = budget.checkpoints
        if stage == "search":
            points = (0, budget.search_steps)
        elif method.kind == "ippo" and budget.ippo_steps is not None:
            points = tuple(c for c in points if c <= budget.ippo_steps)
        tasks += [Task(method, s, points, evals, budget.params, budget.ppo, stage) for s in seeds]
    return tasks


def _pool(processes: int) -> ProcessPoolExecutor | None:
    if processes <= 1:
        return None
    return ProcessPoolExecutor(processes, mp_context=get_context("spawn"),
                               initializer=_worker_init)  # fmt: skip


def run_experiment(
    out: Path, budget: Budget, *, processes: int = 2, progress: bool = True
) -> dict[str, pd.DataFrame]:
    """Run (or resume) every training run into ``out/runs``; the search's and the main rows.

    seqq's learners and random run first (they are cheap), then the search, IPPO with SB3's
    defaults, and IPPO with the chosen learning rate (nothing more when SB3's default was
    chosen).
    """
    runs = out / "runs"
    pool = _pool(processes)
    try:
        # the cheap runs first, so that a run stopped for time has them
        cheap = [m for m in METHODS.values() if m.kind != "ippo"]
        main = _run_all(_tasks(budget, cheap), runs, pool, progress)
        search = _run_all(_tasks(budget, [ippo_method(lr) for lr in budget.search_lrs],
                                 "search"), runs, pool, progress)  # fmt: skip
        main += _run_all(_tasks(budget, [ippo_method(DEFAULT_LR)]), runs, pool, progress)
        searched = _frames(search)
        chosen = float(search_table(searched).query("chosen")["learning_rate"].iloc[0])
        if chosen != DEFAULT_LR:
            main += _run_all(_tasks(budget, [ippo_method(chosen, searched=True)]), runs, pool,
                             progress)  # fmt: skip
        evaluations = _frames(main)
    finally:
        if pool is not None:
            pool.shutdown()
    return {"search": searched, "evaluations": evaluations}


def labels(evaluations: pd.DataFrame) -> dict[str, str]:
    """The report's name of each method in ``evaluations``."""
    found = {m.name: m.label for m in METHODS.values()}
    for method, lr in (
        evaluations[["method", "learning_rate"]].drop_duplicates().itertuples(index=False)
    ):
        if method not in found:
            found[method] = ippo_method(float(lr), searched=method == "ippo_tuned").label
    return found


def figure(out: Path, curve: pd.DataFrame, names: dict[str, str], budget: Budget) -> str:
    """Execution time and completion against environment steps, 95% bands over the seeds."""
    from seqq.experiments.figures import pyplot, save_figure

    plt = pyplot()
    fig, (a, b) = plt.subplots(1, 2, figsize=(12, 4.6))
    for method, group in curve.groupby("method", sort=False):
        x = group["checkpoint"].to_numpy()
        style = "--" if method.startswith("ippo") else "-"
        for ax, column in ((a, "steps"), (b, "completion")):
            line, = ax.plot(x, group[column], style, marker="o", markersize=3,
                            label=names.get(method, method))  # fmt: skip
            ax.fill_between(x, group[f"{column}_low"], group[f"{column}_high"],
                            color=line.get_color(), alpha=0.15, linewidth=0)  # fmt: skip
    n = budget.params["n_predators"]
    for ax, title in ((a, "(a) mean episode length (steps)"), (b, "(b) episodes completed")):
        ax.set_xscale("symlog", linthresh=max(budget.checkpoints[1], 1))
        ax.set_xlabel(f"environment steps of training (x {n} agent-steps)")
        ax.set_title(title)
        ax.grid(alpha=0.3)
    a.set_ylim(0, budget.max_trial_steps * 1.02)
    b.set_ylim(-0.02, 1.02)
    b.legend(fontsize=8, loc="lower right")
    fig.suptitle(f"Held-out episodes, learning off: mean over {curve['seeds'].max()} training "
                 "seeds, 95% t-interval")  # fmt: skip
    return save_figure(fig, out / "figures" / "baselines.png")


def _fmt_interval(mean: float, low: float, high: float, pct: bool = False) -> str:
    if pct:
        return f"{mean:.0%} [{low:.0%}, {high:.0%}]"
    return f"{mean:.0f} [{low:.0f}, {high:.0f}]"


def report_markdown(
    curve: pd.DataFrame,
    levels: pd.DataFrame,
    verdict: pd.DataFrame,
    search: pd.DataFrame,
    names: dict[str, str],
    budget: Budget,
    meta: dict[str, Any],
) -> str:
    """The report (``report.md``), every number from the tables."""
    n = budget.params["n_predators"]
    points = sorted(curve["checkpoint"].unique())
    paused = (" (from the last start of the command to its last run's file; the runs of an "
              "earlier, stopped start are not counted)")  # fmt: skip
    lines = [
        "# Baselines: the paper's method against IPPO on the pursuit task",
        "",
        f"Command: `{meta['command']}`. Planned: {budget.planned}; measured: "
        f"{meta['wall_seconds'] / 60:.1f} minutes of wall time"
        + (paused if meta.get("from_files") else "")
        + f", {meta['cpu_seconds'] / 60:.1f} "
        f"minutes of CPU time in the runs (training and evaluation, the search included), "
        f"{meta['processes']} worker process(es).",
        "",
        f"Task: the paper's settings ({n} predators, {budget.params['n_preys']} preys, disc "
        f"rule, {budget.max_trial_steps}-step limit). Training seeds {list(budget.seeds)}; "
        f"{len(budget.eval_seeds)} held-out episodes (seeds {budget.eval_seeds[0]}-"
        f"{budget.eval_seeds[-1]}) at each checkpoint, learning off. One environment step is "
        f"{n} agent-steps.",
        "",
        f"Budget: {budget.name}."
        + (
            f" IPPO trains to {budget.ippo_steps:,} environment steps only "
            f"({budget.ippo_steps * n:,} agent-steps), the others to {points[-1]:,}: the time "
            "at hand allowed no more."
            if budget.ippo_steps is not None
            else ""
        ),
        "",
        "## IPPO's learning-rate search",
        "",
        f"{len(budget.search_seeds)} seed(s) x {budget.search_steps:,} environment steps "
        f"({budget.search_steps * n:,} agent-steps), judged on {len(budget.search_eval_seeds)} "
        "episodes of their own seeds; PPO settings: "
        + (", ".join(f"{k}={v}" for k, v in budget.ppo) or "SB3's defaults")
        + ".",
        "",
        "| learning rate | steps | completed | CPU s | chosen |",
        "|---|---|---|---|---|",
    ]
    for r in search.itertuples():
        lines.append(f"| {r.learning_rate:g} | {r.steps:.1f} | {r.completion:.0%} | "
                     f"{r.cpu_seconds:.0f} | {'yes' if r.chosen else ''} |")  # fmt: skip
    header = "| method | " + " | ".join(f"{p:,}" for p in points) + " |"
    rule = "|---|" + "---|" * len(points)
    for title, column, pct in (
        ("Mean episode length (steps), mean [95% CI] over the seeds", "steps", False),
        ("Episodes completed, mean [95% CI] over the seeds", "completion", True),
        ("CPU seconds of training consumed (mean over the seeds)", "cpu_seconds", None),
    ):
        lines += ["", f"## {title}", "", "Columns: environment steps of training.", "",
                  header, rule]  # fmt: skip
        for method, group in curve.groupby("method", sort=False):
            cells = []
            by_point = {r.checkpoint: r for r in group.itertuples()}
            for point in points:
                r = by_point.get(point)
                if r is None:
                    cells.append("not run")
                elif pct is None:
                    cells.append(f"{r.cpu_seconds:.2f}")
                else:
                    cells.append(_fmt_interval(getattr(r, column), getattr(r, f"{column}_low"),
                                               getattr(r, f"{column}_high"), pct))  # fmt: skip
            lines.append(f"| {names.get(method, method)} | " + " | ".join(cells) + " |")
    lines += ["", "## The budget each method needs to reach a level", "",
              "The first checkpoint at which the mean over the seeds is at the level.", "",
              "| level | method | environment steps | agent-steps | CPU s | seeds at it |",
              "|---|---|---|---|---|---|"]  # fmt: skip
    for r in levels.itertuples():
        if r.reached:
            lines.append(
                f"| {r.level} | {names.get(r.method, r.method)} | {r.env_steps:,.0f} | "
                f"{r.agent_steps:,.0f} | {r.cpu_seconds:.1f} | {r.seeds_at_level} |"
            )
        else:
            lines.append(f"| {r.level} | {names.get(r.method, r.method)} | not reached | | | |")
    lines += ["", "## Verdict", "", "| budget | environment steps | methods compared | winner "
              "| steps | completed | runner-up | steps | completed | Mann-Whitney p | clear |",
              "|---|---|---|---|---|---|---|---|---|---|---|"]  # fmt: skip
    for r in verdict.itertuples():
        lines.append(
            f"| {r.budget} | {r.checkpoint:,} | {r.methods} | {names.get(r.winner, r.winner)} | "
            f"{r.winner_steps:.1f} | {r.winner_completion:.0%} | "
            f"{names.get(r.runner_up, r.runner_up)} | {r.runner_up_steps:.1f} | "
            f"{r.runner_up_completion:.0%} | {r.mwu_p:.2g} | {'yes' if r.clear else 'no'} |"
        )
    if meta.get("unfinished"):
        lines += ["", "Not finished when this report was built (stopped for time): "
                  + ", ".join(f"`{k}`" for k in meta["unfinished"]) + "."]  # fmt: skip
    lines += ["", verdict_sentence(verdict, names), "", "![baselines](figures/baselines.png)",
              ""]  # fmt: skip
    return "\n".join(lines)


def verdict_sentence(verdict: pd.DataFrame, names: dict[str, str]) -> str:
    """The verdict in one sentence, from the verdict table."""
    parts = []
    for r in verdict.itertuples():
        how = "clearly" if r.clear else "but its interval overlaps the runner-up's"
        parts.append(f"at the {r.budget} budget ({r.checkpoint:,} environment steps) "
                     f"{names.get(r.winner, r.winner)} wins, {how} "
                     f"({r.winner_steps:.0f} steps against {r.runner_up_steps:.0f} for "
                     f"{names.get(r.runner_up, r.runner_up)})")  # fmt: skip
    return "Verdict: " + "; ".join(parts) + "."


def write_report(out: Path, data: dict[str, pd.DataFrame], budget: Budget,
                 meta: dict[str, Any]) -> Path:  # fmt: skip
    """Tables, figure and ``report.md`` in ``out``, from the rows of :func:`run_experiment`."""
    evaluations, search = data["evaluations"], data["search"]
    tables = out / "tables"
    tables.mkdir(parents=True, exist_ok=True)
    evaluations.to_csv(out / "evaluations.csv", index=False)
    search.to_csv(out / "search.csv", index=False)
    runs = per_seed(evaluations)
    curve = curve_table(evaluations, budget.max_trial_steps)
    levels = level_table(curve, runs, budget.levels)
    verdict = verdict_table(curve, runs)
    searched = search_table(search)
    for name, table in (("curve", curve), ("levels", levels), ("verdict", verdict),
                        ("search", searched)):  # fmt: skip
        table.to_csv(tables / f"{name}.csv", index=False)
    names = labels(evaluations)
    figure(out, curve, names, budget)
    path = out / "report.md"
    path.write_text(report_markdown(curve, levels, verdict, searched, names, budget, meta))
    return path


def budget_of(out: Path) -> Budget:
    """The budget a results folder was run with (its ``budget.json``)."""
    given = json.loads((out / "budget.json").read_text())
    for name, value in given.items():
        if isinstance(value, list):
            given[name] = tuple(tuple(x) if isinstance(x, list) else x for x in value)
    return Budget(**given)


def report_from_runs(out: Path, *, command: str) -> Path:
    """The report of the training runs finished in ``out/runs``, the others named as missing.

    For a run stopped before its end: the wall time is from the start (``budget.json``
    written) to the last run's file.
    """
    budget = budget_of(out)
    found = {p.stem: p for p in sorted((out / "runs").glob("*.csv"))}
    frames = {stage: [pd.read_csv(p) for k, p in found.items() if k.startswith(f"{stage}-")]
              for stage in ("search", "main")}  # fmt: skip
    search = pd.concat(frames["search"], ignore_index=True)
    methods = [m for m in METHODS.values() if m.kind != "ippo"] + [ippo_method(DEFAULT_LR)]
    expected = _tasks(budget, [ippo_method(lr) for lr in budget.search_lrs], "search")
    expected += _tasks(budget, methods)
    if len(frames["search"]) == len(budget.search_lrs) * len(budget.search_seeds):
        chosen = float(search_table(search).query("chosen")["learning_rate"].iloc[0])
        if chosen != DEFAULT_LR:
            expected += _tasks(budget, [ippo_method(chosen, searched=True)])
    start = (out / "budget.json").stat().st_mtime
    data = {"search": search, "evaluations": pd.concat(frames["main"], ignore_index=True)}
    started = out / "started.json"
    meta = {
        "command": command,
        "wall_seconds": max(p.stat().st_mtime for p in found.values()) - start,
        "from_files": True,
        "cpu_seconds": _cpu_seconds(data),
        "processes": json.loads(started.read_text())["processes"] if started.is_file() else 2,
        "unfinished": [t.key for t in expected if t.key not in found],
    }
    return write_report(out, data, budget, meta)


def _cpu_seconds(data: dict[str, pd.DataFrame]) -> float:
    """The CPU seconds of every run in ``data`` (search and main), evaluations included."""
    return sum(
        float(frame.groupby(["method", "seed"])["run_cpu_seconds"].first().sum())
        for frame in data.values()
    )


#: The budgets by name, for ``python -m models.pursuit.baselines --budget NAME``.
BUDGETS = {"full": FULL, "reduced": REDUCED, "quick": QUICK}


def reproduce_baselines(
    out: str | Path | None = None,
    *,
    quick: bool = False,
    number_processes: int | None = None,
    display_progress: bool = True,
    budget: Budget | None = None,
    command: str | None = None,
) -> Path:
    """``seqq reproduce --experiment baselines``: run (or resume) it and write its report.

    Args:
        out: The results folder (default ``results/baselines``).
        quick: The tiny :data:`QUICK` budget instead of :data:`FULL`.
        number_processes: Worker processes (default 2).
        display_progress: Print a line as each training run ends.
        budget: Another budget (:data:`REDUCED`, tests); overrides ``quick``.
        command: The command line, for the report (default: ``seqq reproduce``'s).

    Raises:
        ImportError: The ``deep`` extra is missing (one line).
        ValueError: ``out`` holds a run of another budget.
    """
    from seqq.experiments.ippo import require_deep

    require_deep()
    budget = budget or (QUICK if quick else FULL)
    out = Path("results/baselines" if out is None else out)
    processes = 2 if number_processes is None else number_processes
    stamp = out / "budget.json"
    given = json.loads(json.dumps(asdict(budget)))
    if stamp.is_file() and json.loads(stamp.read_text()) != given:
        raise ValueError(f"out must be a new folder or one of the same budget, actual value: "
                         f"{out} holds a run of another budget ({stamp})")  # fmt: skip
    out.mkdir(parents=True, exist_ok=True)
    stamp.write_text(json.dumps(given, indent=2))
    (out / "started.json").write_text(json.dumps({"processes": processes}))
    started = time.time()
    data = run_experiment(out, budget, processes=processes, progress=display_progress)
    wall = time.time() - started
    cpu = _cpu_seconds(data)
    if command is None:
        command = "seqq reproduce --experiment baselines" + (" --quick" if quick else "")
    meta = {"command": command, "wall_seconds": wall, "cpu_seconds": cpu, "processes": processes,
            "started": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime(started))}  # fmt: skip
    (out / "reproduce.json").write_text(json.dumps({"experiment": "baselines", **meta},
                                                   indent=2))  # fmt: skip
    report = write_report(out, data, budget, meta)
    if display_progress:
        print(f"report: {report} ({wall:.0f} s)", file=sys.stderr)
    return report


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m models.pursuit.baselines [--budget NAME] [--out DIR] [--processes N]``."""
    import argparse

    from seqq.experiments.ippo import missing_deep
    from seqq.experiments.usage import UsageError, output_folder

    parser = argparse.ArgumentParser(prog="python -m models.pursuit.baselines",
                                     description=__doc__.split("\n")[0])  # fmt: skip
    parser.add_argument("--budget", choices=list(BUDGETS), default="full",
                        help="full (seqq reproduce's), reduced or quick")  # fmt: skip
    parser.add_argument("--out", type=Path, default=None, help="results folder")
    parser.add_argument("--processes", type=int, default=2, help="worker processes (default 2)")
    parser.add_argument("--no-progress", action="store_true", help="no progress lines")
    parser.add_argument("--report-only", action="store_true",
                        help="the report of the runs finished in --out, run no more")  # fmt: skip
    args = parser.parse_args(argv)
    missing = missing_deep()
    if missing:
        print(f"{parser.prog}: error: needs {', '.join(missing)}, which are not installed; "
              'install them with: pip install "seqq[deep]"', file=sys.stderr)  # fmt: skip
        return 2
    if args.processes < 1:
        parser.error(f"--processes must be an integer >= 1, actual value: {args.processes}")
    if args.out is not None and not args.report_only:
        try:
            output_folder(args.out, "--out")
        except UsageError as exc:
            parser.error(str(exc))
    command = f"python -m models.pursuit.baselines --budget {args.budget}"
    if args.out is not None:
        command += f" --out {args.out}"
    # this module's own functions, not __main__'s, so that the tasks pickle by their module
    from models.pursuit import baselines

    if args.report_only:
        out = Path("results/baselines" if args.out is None else args.out)
        if not (out / "budget.json").is_file():
            parser.error(f"--report-only needs a results folder, actual value: {out}")
        baselines.report_from_runs(out, command=command)
        return 0

    try:
        baselines.reproduce_baselines(
            args.out,
            budget=baselines.BUDGETS[args.budget],
            number_processes=args.processes,
            display_progress=not args.no_progress,
            command=command,
        )
    except ValueError as exc:
        print(f"{parser.prog}: error: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
