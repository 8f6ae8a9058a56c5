"""A learning robot: the paper's steps (3.1)-(3.5) as three calls, :class:`LearningRobot`.

A robot of a :class:`~seqq.toolkit.model.LearningModel` is a Mesa agent that also derives from
:class:`LearningRobot` and writes four methods of its task:

- :meth:`~LearningRobot.observe`: the state it senses, as bits (an int key; 0 is ``S_0``,
  nothing sensed). :mod:`seqq.toolkit.states` has two providers: sectors on a continuous
  space and the 8 Moore directions of a grid. It may also record what it finds in K;
- :meth:`~LearningRobot.perform`: carry out action ``a``;
- :meth:`~LearningRobot.reward`: the reward of the action just performed;
- :meth:`~LearningRobot.head_for`: the action that takes it towards a target of K, and
  :meth:`~LearningRobot.where`, its position, to pick the nearest one.

The model calls :meth:`~LearningRobot.sense`, :meth:`~LearningRobot.act` and
:meth:`~LearningRobot.learn` in the order the algorithm asks (see
:class:`~seqq.toolkit.model.LearningModel`). What they do:

1. ``sense``: the state and its rule in R (appended if new).
2. ``act``: in a state other than ``S_0`` the rule chooses the action (eq. 3, with the one
   uniform number the model drew for the robot). In ``S_0``, with the knowledge base switched
   on and a target in K, the robot heads for the least-claimed target, the nearest on ties
   (``mode="guided"``); otherwise the action is uniform at random (``"searching"``).
3. ``learn``: after acting from a state other than ``S_0``, eq. (11) on ``(s, a, r, s')``;
   the reward also counts towards the robot's expertise (eq. 12). ``R_0`` is never learned,
   and a reward earned from ``S_0`` is not credited.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from seqq.guidance import pick_target
from seqq.knowledge import Target

if TYPE_CHECKING:
    from seqq.toolkit.model import LearningModel

__all__ = ["LearningRobot"]


class LearningRobot:
    """What a learning robot does each step; mixed into a Mesa agent class.

    Attributes:
        learner_index: Which table of the learner is the robot's (set by the model).
        state: The state key sensed last; 0 is ``S_0``.
        rule: Its rule number in R.
        action: The action of this step, or -1.
        mode: ``"tracking"`` (the rule chose), ``"guided"`` (heading for a target of K) or
            ``"searching"`` (random).
        goal: The key of the target of K it heads for, or -1.
        last_reward: The reward of its last learning step.
    """

    model: LearningModel
    learner_index: int = -1

    def reset(self) -> None:
        """Forget the step's fields (at the start of every trial)."""
        self.state = 0
        self.rule = 0
        self.action = -1
        self.mode = "searching"
        self.goal = -1
        self.last_reward = 0.0

    # -- the task's part ---------------------------------------------------------------------
    def observe(self) -> int:
        """The state key this robot senses now (bit k set: feature k sensed)."""
        raise NotImplementedError(f"{type(self).__name__} must define observe()")

    def perform(self, action: int) -> None:
        """Carry out ``action`` (0 .. n_actions - 1)."""
        raise NotImplementedError(f"{type(self).__name__} must define perform()")

    def reward(self) -> float:
        """The reward of the action just performed (called once, after it)."""
        raise NotImplementedError(f"{type(self).__name__} must define reward()")

    def where(self) -> tuple[float, float]:
        """The robot's position, to pick the nearest target of K."""
        raise NotImplementedError(f"{type(self).__name__} must define where()")

    def head_for(self, target: Target, u: float) -> int:
        """The action that takes the robot towards ``target`` (its ``x`` and ``y``)."""
        raise NotImplementedError(f"{type(self).__name__} must define head_for()")

    # -- the steps of section 4.3 ------------------------------------------------------------
    def sense(self) -> None:
        """Steps (3.1)-(3.3): the state, and its rule in R."""
        model = self.model
        self.state = self.observe()
        self.rule = model.knowledge.rules.lookup(self.state)
        if self.state == 0:
            model.count_s0 += 1

    def act(self, u: float) -> None:
        """Step (3.4): choose an action, from the one uniform number ``u``, and perform it."""
        model = self.model
        learner = model.learner
        n_actions = learner.n_actions
        if self.state != 0:
            self.mode = "tracking"
            self.goal = -1
            self.action = learner.choose(self.learner_index, self.rule, u)
        else:
            target = None
            if learner.settings.knowledge_base and len(model.knowledge.targets):
                x, y = self.where()
                limit = model.params.get("guide_limit")
                target = pick_target(model.knowledge.targets.targets, model.claims, x, y, limit)
            if target is None:
                model.count_searching += 1
                self.mode = "searching"
                self.goal = -1
                self.action = min(int(u * n_actions), n_actions - 1)
            else:
                self.mode = "guided"
                self.goal = target.prey
                model.claims[target.prey] = model.claims.get(target.prey, 0) + 1
                self.action = self.head_for(target, u)
        self.perform(self.action)

    def learn(self) -> None:
        """Step (3.5): the reward and the new state; eq. (11) when the state was not ``S_0``."""
        self.last_reward = reward = self.reward()
        if self.state == 0:  # nothing to learn, nor to count towards expertise (as pursuit)
            return
        model = self.model
        next_rule = model.knowledge.rules.lookup(self.observe())
        model.learner.learn(self.learner_index, self.rule, self.action, reward, next_rule)
