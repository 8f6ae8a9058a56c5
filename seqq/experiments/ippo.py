"""IPPO on a seqq environment: Stable-Baselines3's PPO, one policy shared by every agent.

This is how a MARL user trains on a PettingZoo ``ParallelEnv`` today (the ``deep`` extra:
``pip install "seqq[deep]"``, which brings torch, stable-baselines3 and SuperSuit):

1. SuperSuit's ``pettingzoo_env_to_vec_env_v1`` turns the ParallelEnv into a vector
   environment with one slot per agent, and ``concat_vec_envs_v1(..., base_class=
   "stable_baselines3")`` into SB3's ``VecEnv``; every agent's transitions then train one
   policy (parameter sharing). SuperSuit folds truncation into ``done``, so PPO does not
   bootstrap past the step limit.
2. ``PPO("MlpPolicy", venv, **settings)`` trains it, in chunks of environment steps
   (:func:`train`), so that it can be evaluated at the same checkpoints as other learners.
   An environment step is one call of the ParallelEnv's ``step``: ``n_agents`` agent-steps
   (SB3's ``num_timesteps`` counts agent-steps).
3. The policy is evaluated with learning off: ``policy.predict`` on every agent's
   observation at once, **sampling** its actions (``deterministic=False``) unless told
   otherwise.

Random numbers: the environment's resets draw their seeds from a
:class:`numpy.random.Generator` (:func:`seeded_resets`); PPO's own (network weights, action
sampling, minibatch shuffles) come from torch's and numpy's global generators, which
:func:`train` seeds with SB3's ``set_random_seed``, as ``PPO(seed=...)`` would (SuperSuit's
vector environment has no ``seed()`` for PPO to call). An evaluation runs under a torch seed
of its own and puts torch's generator back afterwards, so evaluating does not change the
training that follows. Torch runs on the CPU with one thread (:func:`require_deep`).
"""

from __future__ import annotations

import importlib.util
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from itertools import pairwise
from typing import Any

import numpy as np

__all__ = [
    "DEEP_MODULES",
    "CheckpointPolicy",
    "missing_deep",
    "require_deep",
    "seeded_resets",
    "train",
]

#: The modules the ``deep`` extra brings (import names).
DEEP_MODULES = ("torch", "stable_baselines3", "supersuit")
#: The install command that brings them.
DEEP_INSTALL = 'pip install "seqq[deep]"'


def missing_deep() -> list[str]:
    """The modules of :data:`DEEP_MODULES` that cannot be imported here."""
    return [name for name in DEEP_MODULES if importlib.util.find_spec(name) is None]


def require_deep() -> None:
    """Check that the ``deep`` extra is installed, and keep torch to one CPU thread.

    Raises:
        ImportError: One line naming the missing modules and the install command.
    """
    missing = missing_deep()
    if missing:
        raise ImportError(
            f"needs {', '.join(missing)}, which are not installed; install them with: "
            f"{DEEP_INSTALL}"
        )
    import torch

    torch.set_num_threads(1)


def seeded_resets(env: Any, rng: np.random.Generator) -> Any:
    """``env``, a ParallelEnv, whose ``reset()`` without a seed draws one from ``rng``.

    SuperSuit's vector environment resets the ParallelEnv without a seed at the end of every
    episode; this keeps those episodes reproducible. Everything else is the wrapped env's
    (PettingZoo's ``BaseParallelWrapper``).

    Raises:
        TypeError: ``rng`` is not a numpy Generator.
    """
    if not isinstance(rng, np.random.Generator):
        raise TypeError(f"rng must be a numpy.random.Generator, actual value: {rng!r}")
    from pettingzoo.utils.wrappers import BaseParallelWrapper

    class SeededResets(BaseParallelWrapper):
        def reset(self, seed: int | None = None, options: dict | None = None) -> Any:
            if seed is None:
                seed = int(rng.integers(0, 2**31 - 1))
            return self.env.reset(seed=seed, options=options)

    return SeededResets(env)


@dataclass(frozen=True)
class CheckpointPolicy:
    """The policy at one checkpoint, as :func:`train` hands it to the evaluation."""

    env_steps: int
    """Environment steps consumed by training so far."""
    agent_steps: int
    """Agent-steps consumed (SB3's ``num_timesteps``)."""
    cpu_seconds: float
    """CPU time of this process spent training so far (evaluations not counted)."""
    act: Callable[[np.ndarray], np.ndarray]
    """``act(observations) -> actions``: every agent's action, one row of observations each."""
    model: Any = None
    """The SB3 model itself (read it; training goes on after the evaluation)."""


def vector_env(env: Any, seed: int) -> Any:
    """``env`` as SB3's VecEnv, one slot per agent (SuperSuit), its resets seeded by ``seed``."""
    import supersuit

    venv = supersuit.pettingzoo_env_to_vec_env_v1(seeded_resets(env, np.random.default_rng(seed)))
    return supersuit.concat_vec_envs_v1(venv, 1, num_cpus=0, base_class="stable_baselines3")


def _act(model: Any, deterministic: bool) -> Callable[[np.ndarray], np.ndarray]:
    def act(observations: np.ndarray) -> np.ndarray:
        actions, _ = model.predict(observations, deterministic=deterministic)
        return np.asarray(actions, dtype=np.int64)

    return act


def train(
    env: Any,
    *,
    seed: int,
    checkpoints: Sequence[int],
    evaluate: Callable[[CheckpointPolicy], Any],
    deterministic: bool = False,
    eval_seed: int = 0,
    **settings: Any,
) -> list[Any]:
    """Train IPPO on ``env`` and call ``evaluate`` at every checkpoint; its results in order.

    Args:
        env: A PettingZoo ParallelEnv whose agents share their spaces.
        seed: PPO's seed, and the seed of the episodes' seeds.
        checkpoints: Environment steps at which to evaluate, increasing, from 0 (the untrained
            policy). PPO learns in rollouts of ``n_steps`` environment steps, so a checkpoint
            that is not a multiple of it is passed by up to one rollout; the policy handed to
            ``evaluate`` says how many steps it consumed.
        evaluate: Called with each :class:`CheckpointPolicy`.
        deterministic: Evaluate the policy's most likely actions instead of sampling them.
        eval_seed: Torch's seed during each evaluation (plus the checkpoint's index).
        **settings: PPO's keyword arguments (``learning_rate``, ``n_steps``, ...); SB3's
            defaults otherwise.

    Raises:
        ValueError: Checkpoints that are negative or not increasing.
    """
    points = [int(c) for c in checkpoints]
    if not points or points[0] < 0 or any(b <= a for a, b in pairwise(points)):
        raise ValueError(
            f"checkpoints must be increasing environment steps >= 0, actual value: {points}"
        )
    require_deep()
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.logger import Logger
    from stable_baselines3.common.utils import set_random_seed

    n_agents = len(env.possible_agents)
    venv = vector_env(env, seed)
    cpu = 0.0
    t0 = time.process_time()
    # what PPO(seed=seed) does, but SuperSuit's vector env has no seed(): its resets are
    # seeded by seeded_resets instead
    set_random_seed(seed)
    model = PPO("MlpPolicy", venv, device="cpu", verbose=0, **settings)
    # SB3's default logger makes a folder in the temporary directory at every learn(), and
    # writes nothing into it with verbose=0: none
    model.set_logger(Logger(None, []))
    cpu += time.process_time() - t0
    results = []
    try:
        for k, point in enumerate(points):
            todo = point * n_agents - model.num_timesteps
            if todo > 0:
                t0 = time.process_time()
                model.learn(total_timesteps=todo, reset_num_timesteps=False, progress_bar=False)
                cpu += time.process_time() - t0
            state = torch.get_rng_state()
            torch.manual_seed(eval_seed + k)
            try:
                policy = CheckpointPolicy(
                    env_steps=model.num_timesteps // n_agents,
                    agent_steps=int(model.num_timesteps),
                    cpu_seconds=cpu,
                    act=_act(model, deterministic),
                    model=model,
                )
                results.append(evaluate(policy))
            finally:
                torch.set_rng_state(state)
    finally:
        venv.close()
    return results
