"""The foraging model as a PettingZoo environment (one episode is one trial).

    from models.foraging.env import parallel_env
    env = parallel_env(n_robots=10)
    observations, infos = env.reset(seed=1)

Agents ``robot_0 .. robot_{n-1}``; observation ``Box(0, 1, (9,), int8)`` (food in the 8 Moore
directions, or the nest's direction when carrying, and the carrying bit; ``MultiBinary(9)``
with ``obs_space="multibinary"``); action
``Discrete(8)``, the moves; reward: the model's (approach, pick-up, delivery); termination when
all the food is home, truncation at ``max_trial_steps``. See :mod:`seqq.toolkit.env`.
"""

from __future__ import annotations

from models.foraging.model import ForagingModel
from seqq.toolkit.env import constructors

__all__ = ["env", "parallel_env"]

parallel_env, env = constructors(ForagingModel)
