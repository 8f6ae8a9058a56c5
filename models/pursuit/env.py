"""The pursuit model as a PettingZoo environment (one episode is one trial).

    from models.pursuit.env import parallel_env
    env = parallel_env(n_predators=20, n_preys=4)
    observations, infos = env.reset(seed=1)

- **Agents**: ``predator_0 .. predator_{n-1}``. The preys are part of the environment: they
  flee by the model's rule, with the model's random numbers.
- **Observation**: the predator's sector state, ``Box(0, 1, (n_sectors,), int8)`` (or
  ``MultiBinary(n_sectors)`` with ``obs_space="multibinary"``, the same bits): bit k is set when
  a free prey lies in sector k within the sensing radius (sectors from the heading, or from
  the x axis with ``frame="world"``). With ``observe_target=True`` it has ``2 * n_sectors``
  bits: then bit ``n_sectors + k`` is set when the predator senses
  no prey and K holds a target it would head for (the least-claimed, the nearest, as the
  model's guidance picks it, predator after predator) whose stored position lies in sector k.
  K records every sighting as in the model (under an algorithm that uses K).
- **Action**: ``Discrete(n_sectors)``, the paper's move directions: action k moves up to
  ``max_step`` along the centre of sector k, as the model's predators do.
- **Reward**: the model's, ``reward_approach`` (0.2) for a move nearer the prey sensed before
  moving, ``reward_away`` (-0.2) for one farther, 0 otherwise or with nothing sensed. With
  ``team_reward=r``, every predator also gets ``r`` for each prey surrounded in the step.
- **Episodes**: termination when every prey is surrounded, truncation at ``max_trial_steps``.

Every model parameter passes through ``parallel_env(**params)``, with the model's checks. The
step runs on the model's engine: compiled (:func:`models.pursuit.kernel.env_step`, one call per
step) or the Mesa agents' Python methods (:func:`play_python`), the same episode bit for bit.
See :mod:`seqq.toolkit.env` for the adapter.
"""

from __future__ import annotations

from typing import Any

from models.pursuit.parallel import (
    OPTIONS,
    PursuitParallelEnv,
    act_given,
    draw_arena,
    env,
    observe_python,
    parallel_env,
    play_python,
)
from models.pursuit.vector import PursuitVectorEnv

__all__ = [
    "OPTIONS",
    "PursuitParallelEnv",
    "act_given",
    "draw_arena",
    "env",
    "observe_python",
    "parallel_env",
    "play_python",
    "vector_env",
]


def vector_env(num_envs: int, **params: Any) -> PursuitVectorEnv:
    """``num_envs`` copies of ``parallel_env(**params)``, stepped in one compiled call.

    A :class:`models.pursuit.vector.PursuitVectorEnv`: one row per predator of every copy,
    automatic reset, copy ``i`` seeded ``seed + i``, each copy bit for bit the episodes of
    ``parallel_env(**params)``.

    Args:
        num_envs: How many copies (at least 1).
        **params: ``parallel_env``'s parameters and options, and ``num_threads`` (numba
            threads; default None, numba's setting).
    """
    return PursuitVectorEnv(num_envs, **params)
