"""The foraging model as a PettingZoo environment (one episode is one trial).

    from models.foraging.env import parallel_env
    env = parallel_env(n_robots=10)
    observations, infos = env.reset(seed=1)

Agents ``robot_0 .. robot_{n-1}``; observation ``Box(0, 1, (9,), int8)`` (food in the 8 Moore
directions, or the nest's direction when carrying, and the carrying bit; ``MultiBinary(9)``
with ``obs_space="multibinary"``); action
``Discrete(8)``, the moves; reward: the model's (approach, pick-up, delivery); termination when
all the food is home, truncation at ``max_trial_steps``. See :mod:`seqq.toolkit.env`;
``vector_env(num_envs, **params)`` is :mod:`seqq.toolkit.vector`'s, at the model's Python speed.
"""

from __future__ import annotations

from models.foraging.model import ForagingModel
from seqq.toolkit.env import constructors
from seqq.toolkit.vector import vector_constructor

__all__ = ["env", "parallel_env", "vector_env"]

parallel_env, env = constructors(ForagingModel)
#: ``num_envs`` copies of ``parallel_env(**params)``, stepped one after another.
vector_env = vector_constructor(parallel_env)
