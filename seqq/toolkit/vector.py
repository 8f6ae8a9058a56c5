"""Many copies of a model's environment as one vector environment, numpy arrays in and out.

:class:`ModelVectorEnv` steps ``num_envs`` independent copies of a model's
:class:`~seqq.toolkit.env.ModelParallelEnv` and gives every agent of every copy one row, as
SuperSuit's vector environments do: observations ``(num_envs * n_agents, n_bits)``, actions
``(num_envs * n_agents,)``, rows copy by copy and, inside a copy, in ``possible_agents``
order. ``step`` returns observations, rewards, terminations, truncations and infos, in that
order. A copy whose episode ended starts its next one at once (``reset()`` without a seed, so
its model's generator goes on), and the ended episode's last observation is in the infos of
its rows, under ``"terminal_observation"``. ``reset(seed=s)`` gives copy ``i`` the seed
``s + i``; a list gives each copy its own.

This class runs the copies one after another at the environment's Python speed, for any
toolkit model; ``models.pursuit.env.vector_env`` steps every copy in one compiled call, with
the same interface. :func:`sb3_vec_env` hands either to Stable-Baselines3.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from types import MappingProxyType
from typing import Any

import numpy as np

from seqq.toolkit.env import ModelParallelEnv

__all__ = [
    "ModelVectorEnv",
    "check_num_envs",
    "check_vector_params",
    "copy_seeds",
    "sb3_vec_env",
    "vector_constructor",
]

#: The infos of a row whose copy goes on: one shared mapping that cannot be changed.
NO_INFO = MappingProxyType({})
#: The largest seed a model takes.
MAX_SEED = 2**63 - 1


def check_num_envs(num_envs: Any) -> int:
    """``num_envs``, checked: an integer of at least 1."""
    if isinstance(num_envs, bool) or not isinstance(num_envs, int | np.integer):
        raise TypeError(f"num_envs must be an integer >= 1, actual value: {num_envs!r}")
    if num_envs < 1:
        raise ValueError(f"num_envs must be an integer >= 1, actual value: {num_envs}")
    return int(num_envs)


def check_vector_params(params: dict[str, Any]) -> None:
    """Refuse the parameters a vector environment cannot honour (its copies are not drawn)."""
    if params.get("render_mode") is not None:
        raise ValueError(
            "render_mode must be None in a vector environment (its copies are not drawn; "
            f"draw one with parallel_env(render_mode='rgb_array')), actual value: "
            f"{params['render_mode']!r}"
        )


def copy_seeds(seed: int | Sequence[int] | None, num_envs: int) -> list[int]:
    """Each copy's seed: ``seed + i`` for copy ``i``, a list's own, or random ones for None.

    Raises:
        TypeError: A seed that is not an integer (or a list of them).
        ValueError: A seed out of ``[0, 2 ** 63 - 1]``, or a list of the wrong length.
    """
    if seed is None:
        return np.random.default_rng().integers(0, MAX_SEED, size=num_envs).tolist()
    if isinstance(seed, int | np.integer) and not isinstance(seed, bool):
        seeds = [int(seed) + i for i in range(num_envs)]
    elif isinstance(seed, Sequence | np.ndarray) and not isinstance(seed, str):
        seeds = list(seed)
        if len(seeds) != num_envs:
            raise ValueError(
                f"seed must hold one seed per copy ({num_envs}), actual length: {len(seeds)}"
            )
        for s in seeds:
            if isinstance(s, bool) or not isinstance(s, int | np.integer):
                raise TypeError(f"seed must hold integers, actual value: {s!r}")
        seeds = [int(s) for s in seeds]
    else:
        raise TypeError(f"seed must be an integer, a list of them or None, actual value: {seed!r}")
    for s in seeds:
        if not 0 <= s <= MAX_SEED:
            raise ValueError(
                f"seed must give every copy a seed in [0, {MAX_SEED}], actual value: {s}"
            )
    return seeds


class ModelVectorEnv:
    """``num_envs`` copies of a model's environment, one row per agent (see the module).

    Args:
        num_envs: How many copies (at least 1).
        make_env: Builds one copy's environment (``parallel_env(**params)``).

    Attributes:
        num_envs: The number of copies.
        possible_agents: The agents of one copy; row ``c * n_agents + k`` is agent ``k`` of
            copy ``c``.
        n_agents: Agents per copy.
        num_rows: ``num_envs * n_agents``.
        observation_space: One row's observation space (the copies' agents share it).
        action_space: One row's action space, ``Discrete(n_actions)``.
        state_space: One copy's space of :meth:`states` (its environment's ``state_space``).
    """

    def __init__(self, num_envs: int, make_env: Callable[[], ModelParallelEnv]) -> None:
        self.num_envs = check_num_envs(num_envs)
        self.envs = [make_env() for _ in range(self.num_envs)]
        self._describe(self.envs[0])

    def _describe(self, env: ModelParallelEnv) -> None:
        """The attributes that describe the rows, from one copy's environment."""
        self.possible_agents = list(env.possible_agents)
        self.n_agents = len(self.possible_agents)
        self.num_rows = self.num_envs * self.n_agents
        agent = self.possible_agents[0]
        self.observation_space = env.observation_space(agent)
        self.action_space = env.action_space(agent)
        self.n_actions = int(self.action_space.n)
        self.state_space = env.state_space
        self.metadata = dict(env.metadata)
        self.render_mode = None  # the copies are not drawn
        self._started = False
        self._closed = False

    # -- what a subclass may do faster -----------------------------------------------------
    def reset_copies(self, seeds: list[int]) -> np.ndarray:
        """Start every copy's episode, copy ``c`` seeded with ``seeds[c]``: the observations."""
        first = [env.reset(seed=s)[0] for env, s in zip(self.envs, seeds, strict=True)]
        return np.concatenate([np.stack(list(obs.values())) for obs in first])

    def step_copies(
        self, actions: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Step every copy with ``actions`` (checked; ``(num_envs, n_agents)``).

        Returns:
            ``(observations, rewards, terminated, truncated, final)``: observations and
            rewards one row per agent; whether each copy's episode terminated or was
            truncated in this step (then the observations are its next episode's first);
            and the last observations of each copy, read only for copies that ended.
        """
        names = self.possible_agents
        shape = (self.num_envs, self.n_agents, *self.observation_space.shape)
        observations = np.empty(shape, dtype=self.observation_space.dtype)
        final = np.empty_like(observations)
        rewards = np.empty((self.num_envs, self.n_agents))
        terminated = np.zeros(self.num_envs, dtype=bool)
        truncated = np.zeros(self.num_envs, dtype=bool)
        for c, (env, row) in enumerate(zip(self.envs, actions.tolist(), strict=True)):
            obs, rew, term, trunc, _ = env.step(dict(zip(names, row, strict=True)))
            observations[c] = list(obs.values())
            rewards[c] = list(rew.values())
            terminated[c] = term[names[0]]
            truncated[c] = trunc[names[0]]
            if terminated[c] or truncated[c]:
                final[c] = observations[c]
                observations[c] = list(env.reset()[0].values())
        return (
            observations.reshape(self.num_rows, -1),
            rewards.ravel(),
            terminated,
            truncated,
            final,
        )

    def states_of_copies(self) -> np.ndarray:
        """Every copy's ``state()``, one row per copy."""
        return np.stack([env.state() for env in self.envs])

    # -- the interface -----------------------------------------------------------------------
    def states(self) -> np.ndarray:
        """Each copy's global state now, ``(num_envs, *state_space.shape)``, for a critic.

        Row ``c`` is copy ``c``'s environment's ``state()``: after a step in which a copy's
        episode ended, the state of its next episode's start, as its observations are.

        Raises:
            RuntimeError: Before :meth:`reset`, or after :meth:`close` without one.
        """
        if not self._started:
            raise RuntimeError(
                "states() after close(), before a reset()" if self._closed
                else "states() before reset()"
            )  # fmt: skip
        return self.states_of_copies()

    def reset(
        self, seed: int | Sequence[int] | None = None, options: dict | None = None
    ) -> tuple[np.ndarray, list]:
        """Start every copy's episode: ``(observations, infos)``.

        Args:
            seed: Copy ``i`` gets ``seed + i``; a list gives each copy its own; None gives
                random seeds.
            options: Not used (PettingZoo's signature).
        """
        seeds = copy_seeds(seed, self.num_envs)
        observations = self.reset_copies(seeds)
        self._started = True
        self._closed = False
        return observations, [NO_INFO] * self.num_rows

    def step(self, actions: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, list]:
        """One step of every copy: observations, rewards, terminations, truncations, infos.

        Args:
            actions: ``num_envs * n_agents`` integers in ``[0, n_actions - 1]``, one per row.

        Raises:
            ValueError: Actions of the wrong shape or out of range (also accepted:
                ``(num_envs, n_agents)``, a row per copy).
            TypeError: Actions that are not integers.
            RuntimeError: ``step`` before ``reset``, or after ``close`` without one.
        """
        given = self._check_actions(actions)
        if not self._started:
            raise RuntimeError(
                "step() after close(), before a reset()"
                if self._closed
                else "step() before reset()"
            )
        observations, rewards, terminated, truncated, final = self.step_copies(given)
        n = self.n_agents
        ended = terminated | truncated
        infos: list = [NO_INFO] * self.num_rows
        if ended.any():
            for c in ended.nonzero()[0].tolist():
                for k in range(n):
                    infos[c * n + k] = {"terminal_observation": final[c, k].copy()}
        return observations, rewards, terminated.repeat(n), truncated.repeat(n), infos

    def _check_actions(self, actions: Any) -> np.ndarray:
        """The actions as an ``(num_envs, n_agents)`` int64 array, or a one-line error."""
        given = np.asarray(actions)
        if given.shape not in ((self.num_rows,), (self.num_envs, self.n_agents)):
            raise ValueError(
                f"actions must have shape ({self.num_rows},), one per agent of every copy, or "
                f"({self.num_envs}, {self.n_agents}), actual shape: {given.shape}"
            )
        if given.dtype.kind not in "iu":
            values = given.ravel().tolist()
            odd = [k for k, a in enumerate(values) if not _integral(a)]
            if not odd:  # whole numbers in floats: the dtype is what is wrong
                raise TypeError(
                    f"actions must be integers in [0, {self.n_actions - 1}] of an integer "
                    f"dtype (floats are not truncated), actual dtype: {given.dtype}"
                )
            raise TypeError(
                f"actions must be integers in [0, {self.n_actions - 1}], actual value: "
                f"{values[odd[0]]!r} (row {odd[0]}, dtype {given.dtype})"
            )
        flat = given.astype(np.int64, copy=False).ravel()
        if flat.min() < 0 or flat.max() >= self.n_actions:
            row = int(np.argmax((flat < 0) | (flat >= self.n_actions)))
            raise ValueError(
                f"actions must be integers in [0, {self.n_actions - 1}], actual value: "
                f"{flat[row]} (row {row})"
            )
        return flat.reshape(self.num_envs, self.n_agents)

    def close(self) -> None:
        """Drop the copies' models; a ``step`` needs a ``reset`` again."""
        for env in getattr(self, "envs", ()):
            env.close()
        self._started = False
        self._closed = True


def vector_constructor(
    parallel_env: Callable[..., ModelParallelEnv],
) -> Callable[..., ModelVectorEnv]:
    """A model's ``vector_env(num_envs, **params)``, from its ``parallel_env(**params)``."""

    def vector_env(num_envs: int, **params: Any) -> ModelVectorEnv:
        check_vector_params(params)
        return ModelVectorEnv(num_envs, lambda: parallel_env(**params))

    vector_env.__doc__ = (
        "``num_envs`` copies of ``parallel_env(**params)`` as one vector environment "
        "(seqq.toolkit.vector.ModelVectorEnv)."
    )
    return vector_env


def _integral(value: Any) -> bool:
    """True for a number with an integer value."""
    try:
        return float(value).is_integer()
    except (TypeError, ValueError):
        return False


def sb3_vec_env(vector: ModelVectorEnv) -> Any:
    """``vector`` as a Stable-Baselines3 ``VecEnv``, every row one of its environments.

    SB3's algorithms then train one policy shared by every agent of every copy (parameter
    sharing), with no SuperSuit in between. Needs stable-baselines3.
    """
    from seqq.toolkit.sb3 import SB3VecEnv

    return SB3VecEnv(vector)
