"""A toolkit model as a PettingZoo ``ParallelEnv``: other people's learners on seqq's tasks.

:class:`ModelParallelEnv` wraps any :class:`~seqq.toolkit.model.LearningModel`. One episode is
one trial: ``reset(seed=...)`` builds the model (``n_trials=1``), which places everything;
``step(actions)`` makes every robot perform its action, in index order, instead of the action
its rule would choose; nothing is learned by seqq's learner.

- **Agents**: ``robot_0 .. robot_{n-1}``, the model's robots in the order they act.
- **Observation**: the robot's state bits (:meth:`~seqq.toolkit.robot.LearningRobot.observe`),
  ``MultiBinary(n_state_bits)``, bit k at index k. Observing may record targets in K, as it
  does in the model.
- **Action**: ``Discrete(n_actions)``.
- **Reward**: the robot's own :meth:`~seqq.toolkit.robot.LearningRobot.reward`.
- **Termination**: when the model's :meth:`~seqq.toolkit.model.LearningModel.trial_done` says
  the task is done; **truncation** after ``max_trial_steps`` steps. Either ends the episode for
  every agent.
- The spaces are built once: the same objects on every call. Every model parameter passes
  through, with the model's own validation and one-line errors.

A model's module gives the PettingZoo constructors with :func:`constructors`, as
``models/foraging/env.py`` does: ``parallel_env(**params)`` and ``env(**params)`` (the AEC form,
through PettingZoo's own conversion).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

try:
    from gymnasium import spaces
    from pettingzoo import ParallelEnv
    from pettingzoo.utils import parallel_to_aec
except ImportError:  # pragma: no cover - depends on the environment
    raise ImportError(
        'seqq.toolkit.env needs PettingZoo 1.28 or later: pip install "seqq[marl]"'
    ) from None

from seqq.toolkit.model import LearningModel

__all__ = ["ModelParallelEnv", "constructors"]


class ModelParallelEnv(ParallelEnv):
    """A PettingZoo ParallelEnv over one trial of a toolkit model.

    Args:
        model_cls: A :class:`~seqq.toolkit.model.LearningModel` subclass.
        render_mode: None (no rendering is offered yet).
        **params: The model's parameters (all but ``seed`` and ``n_trials``, which the
            environment sets); checked by the model now, so a bad value fails here.
    """

    metadata: dict[str, Any] = {"render_modes": [], "is_parallelizable": True}  # noqa: RUF012

    def __init__(
        self, model_cls: type[LearningModel], render_mode: str | None = None, **params: Any
    ) -> None:
        if render_mode is not None:
            raise ValueError(f"render_mode must be None, actual value: {render_mode!r}")
        for name in ("seed", "n_trials"):
            if name in params:
                raise TypeError(
                    f"{name} is set by the environment (reset(seed=...)); leave it out"
                )
        self.model_cls = model_cls
        self.params = params
        self.render_mode = render_mode
        self.metadata = {**type(self).metadata, "name": f"{model_cls.__name__.lower()}_v0"}
        probe = model_cls(**params, n_trials=1, seed=0)  # validates, and sizes the spaces
        n_bits = probe.knowledge.rules.n_sectors
        n_actions = probe.knowledge.rules.n_actions
        self.possible_agents = [f"robot_{i}" for i in range(len(probe.robots))]
        self._observation_space = spaces.MultiBinary(n_bits)
        self._action_space = spaces.Discrete(n_actions)
        self._bits = np.arange(n_bits)
        self.model: LearningModel | None = None
        self.agents: list[str] = []

    def observation_space(self, agent: str) -> spaces.Space:
        """``MultiBinary(n_state_bits)``, the same object on every call."""
        return self._observation_space

    def action_space(self, agent: str) -> spaces.Space:
        """``Discrete(n_actions)``, the same object on every call."""
        return self._action_space

    def _observe(self) -> dict[str, np.ndarray]:
        assert self.model is not None
        return {
            name: ((robot.observe() >> self._bits) & 1).astype(np.int8)
            for name, robot in zip(self.possible_agents, self.model.robots, strict=True)
        }

    def reset(
        self, seed: int | None = None, options: dict | None = None
    ) -> tuple[dict[str, np.ndarray], dict[str, dict]]:
        """Start an episode: a new model (one trial), seeded with ``seed``."""
        self.model = self.model_cls(**self.params, n_trials=1, seed=seed)
        self.agents = list(self.possible_agents)
        return self._observe(), {agent: {} for agent in self.agents}

    def step(self, actions: dict[str, int]) -> tuple[dict, dict, dict, dict, dict]:
        """Every live agent performs its action, in index order; one model step passes."""
        model = self.model
        if model is None or not self.agents:
            raise RuntimeError("step() before reset(), or after the episode ended")
        rewards = {}
        n_actions = int(self._action_space.n)
        for name, robot in zip(self.possible_agents, model.robots, strict=True):
            action = int(actions[name])
            if not 0 <= action < n_actions:
                raise ValueError(
                    f"action of {name} must be an integer in [0, {n_actions - 1}], "
                    f"actual value: {actions[name]!r}"
                )
            robot.action = action
            robot.perform(action)
            rewards[name] = float(robot.reward())
        model.after_robots()
        model.trial_step += 1
        model.steps += 1
        done = bool(model.trial_done())
        truncated = not done and model.trial_step >= model.max_trial_steps
        observations = self._observe()
        terminations = dict.fromkeys(self.agents, done)
        truncations = dict.fromkeys(self.agents, truncated)
        infos = {agent: {} for agent in self.agents}
        if done or truncated:
            self.agents = []
        return observations, rewards, terminations, truncations, infos

    def render(self) -> None:
        """No rendering yet (``render_mode`` is None)."""
        return None

    def close(self) -> None:
        """Drop the model."""
        self.model = None


def constructors(
    model_cls: type[LearningModel],
) -> tuple[Callable[..., ModelParallelEnv], Callable[..., Any]]:
    """PettingZoo's module-level constructors for a model: ``(parallel_env, env)``."""

    def parallel_env(**params: Any) -> ModelParallelEnv:
        return ModelParallelEnv(model_cls, **params)

    def env(**params: Any) -> Any:
        return parallel_to_aec(parallel_env(**params))

    parallel_env.__doc__ = f"{model_cls.__name__} as a PettingZoo ParallelEnv (one trial)."
    env.__doc__ = f"{model_cls.__name__} as a PettingZoo AEC env (parallel_to_aec)."
    return parallel_env, env
