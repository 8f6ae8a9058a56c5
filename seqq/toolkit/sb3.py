"""A seqq vector environment as a Stable-Baselines3 ``VecEnv`` (needs stable-baselines3).

Every row of the vector environment (one agent of one copy) is one of SB3's environments, so
an SB3 algorithm trains one policy that every agent shares. A row whose copy's episode ended
is ``done`` (SB3 folds termination and truncation into it); its infos hold the ended
episode's last observation (``"terminal_observation"``) and, for a truncation,
``"TimeLimit.truncated"``, which SB3's algorithms read to bootstrap.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

try:
    from stable_baselines3.common.vec_env.base_vec_env import VecEnv
except ImportError:  # pragma: no cover - depends on the environment
    raise ImportError(
        "seqq.toolkit.sb3 needs stable-baselines3: pip install stable-baselines3"
    ) from None

if TYPE_CHECKING:
    from seqq.toolkit.vector import ModelVectorEnv

__all__ = ["SB3VecEnv"]


class SB3VecEnv(VecEnv):
    """``vector`` (a :class:`~seqq.toolkit.vector.ModelVectorEnv`) as SB3's ``VecEnv``.

    Args:
        vector: The vector environment; each of its rows is one of SB3's environments.
    """

    def __init__(self, vector: ModelVectorEnv) -> None:
        self.vector = vector
        super().__init__(vector.num_rows, vector.observation_space, vector.action_space)
        self._actions: np.ndarray | None = None

    def reset(self) -> np.ndarray:
        """Start every copy; the seed given to ``seed()`` before, if any (copy i: seed + i)."""
        seed = self._seeds[0] if self._seeds else None
        observations, _ = self.vector.reset(seed=seed)
        self._reset_seeds()
        return observations

    def step_async(self, actions: np.ndarray) -> None:
        """Keep the actions for :meth:`step_wait`."""
        self._actions = actions

    def step_wait(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[dict]]:
        """Step every copy: observations, rewards, dones, infos (one per row)."""
        observations, rewards, terminations, truncations, infos = self.vector.step(self._actions)
        dones = terminations | truncations
        # a dict of its own for every row (SB3's wrappers write into them)
        out = [dict(info) if info else {} for info in infos]
        for row in np.flatnonzero(dones).tolist():
            out[row]["TimeLimit.truncated"] = bool(truncations[row] and not terminations[row])
        return observations, rewards.astype(np.float32), dones, out

    def close(self) -> None:
        """Close the vector environment."""
        self.vector.close()

    def get_attr(self, attr_name: str, indices: Any = None) -> list[Any]:
        """The vector environment's attribute, once per row asked for."""
        return [getattr(self.vector, attr_name)] * len(self._rows(indices))

    def set_attr(self, attr_name: str, value: Any, indices: Any = None) -> None:
        """Set the vector environment's attribute (the rows share it)."""
        setattr(self.vector, attr_name, value)

    def env_method(
        self, method_name: str, *method_args: Any, indices: Any = None, **method_kwargs: Any
    ) -> list[Any]:
        """Call the vector environment's method once, its result for every row asked for."""
        result = getattr(self.vector, method_name)(*method_args, **method_kwargs)
        return [result] * len(self._rows(indices))

    def env_is_wrapped(self, wrapper_class: type, indices: Any = None) -> list[bool]:
        """No row is a Gymnasium environment, so none is wrapped."""
        return [False] * len(self._rows(indices))

    def _rows(self, indices: int | Iterable[int] | None) -> Sequence[int]:
        if indices is None:
            return range(self.num_envs)
        if isinstance(indices, int):
            return [indices]
        return list(indices)
