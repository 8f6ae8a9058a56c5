"""The Mesa-facing toolkit: the paper's learning for your own model.

- :class:`LearningModel`: the trial loop, the team's behaviours database and learner, the
  reporters and the ``trials`` table, the parameter table and its signature.
- :class:`LearningRobot`: the robot's sense, act and learn steps; your agent says what it
  senses, what an action does and what it earns.
- State providers: :func:`moore_bits` (the 8 Moore directions of a Mesa grid) and
  :func:`sector_key` (the paper's sectors on a continuous space).
- :func:`model_params`: the inputs of Mesa's ``SolaraViz`` made from the parameter table;
  :mod:`seqq.toolkit.viz`: the app components every model's ``app.py`` is built from (the
  world's drawing, live charts, the knowledge inspector, the comparison page).
- :mod:`seqq.toolkit.env`: a model as a PettingZoo environment (the ``marl`` extra).
- :mod:`seqq.toolkit.marl`: seqq's learners acting and learning in any PettingZoo
  ``ParallelEnv`` with discrete actions (:class:`~seqq.toolkit.marl.EnvLearners`).

docs/toolkit.md builds a model with them step by step; ``models/foraging`` is a full one.
"""

from seqq.knowledge import SharedKnowledge, Target
from seqq.params import Param
from seqq.toolkit.app import model_params
from seqq.toolkit.model import (
    LEARNING_PARAMETERS,
    REPORTERS,
    TRIAL_COLUMNS,
    LearningModel,
    arguments,
)
from seqq.toolkit.robot import LearningRobot
from seqq.toolkit.states import MOORE_OFFSETS, moore_bits, moore_direction, sector_key

__all__ = [
    "LEARNING_PARAMETERS",
    "MOORE_OFFSETS",
    "REPORTERS",
    "TRIAL_COLUMNS",
    "LearningModel",
    "LearningRobot",
    "Param",
    "SharedKnowledge",
    "Target",
    "arguments",
    "model_params",
    "moore_bits",
    "moore_direction",
    "sector_key",
]
