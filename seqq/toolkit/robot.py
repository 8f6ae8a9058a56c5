"""A learning robot: section 4.3 of the paper, written once, :class:`LearningRobot`.

A robot of a :class:`~seqq.toolkit.model.LearningModel` is a Mesa agent that also derives from
:class:`LearningRobot` and writes its task in five methods:

- :meth:`~LearningRobot.observe`: the state it senses, as bits (an int key; 0 is ``S_0``,
  nothing sensed). :mod:`seqq.toolkit.states` has two providers: sectors on a continuous
  space and the 8 Moore directions of a grid;
- :meth:`~LearningRobot.perform`: carry out action ``a``;
- :meth:`~LearningRobot.reward`: the reward of the action just performed;
- :meth:`~LearningRobot.where`, its position, and :meth:`~LearningRobot.head_for`, the
  action that takes it towards a target of K;

and, when the task has targets for the knowledge base K, in up to three more:

- :meth:`~LearningRobot.sight`: the targets it sees, which the toolkit records in K when the
  algorithm uses K;
- :meth:`~LearningRobot.tracked`: the target it follows while it senses something (a claim
  on it, so that the robots heading for K spread over the others);
- :meth:`~LearningRobot.arrived`: whether it stands where K says a target is (then, not
  seeing it there, K forgets it: forgetting rule 2 of :mod:`seqq.knowledge`).

The model runs the three steps of every robot in the order the algorithm asks (see
:class:`~seqq.toolkit.model.LearningModel`):

1. sense, steps (3.1)-(3.3): the state (``observe``) and its rule in R (appended if new); with
   K on, the sightings go into K, a target the robot was heading for and finds gone is
   forgotten, and a robot that senses something claims the target it tracks;
2. act, step (3.4): in a state other than ``S_0`` the rule chooses the action (eq. 3, with the
   robot's uniform number of the step). In ``S_0``, with K on and a target in it, the robot
   heads for the least-claimed target, the nearest on ties (``mode="guided"``); otherwise the
   action is uniform at random (``"searching"``). Then ``perform``;
3. learn, step (3.5): the reward, then, after acting from a state other than ``S_0``, the new
   state (``observe`` again) and eq. (11) on ``(s, a, r, s')``; the reward also counts towards
   the robot's expertise (eq. 12). ``R_0`` is never learned, and a reward earned from ``S_0``
   is not credited.

:func:`choose` is step (3.4) on its own; :class:`seqq.toolkit.marl.EnvLearners` uses it too.
"""

from __future__ import annotations

import inspect
import numbers
import warnings
from collections.abc import Callable, Iterable, Mapping, Sequence
from typing import TYPE_CHECKING, Any

from seqq.knowledge import Target
from seqq.learner_store import outside

if TYPE_CHECKING:
    from seqq.guidance import TargetPicker
    from seqq.knowledge import RulesRepository
    from seqq.learners import TeamLearner
    from seqq.toolkit.model import LearningModel

__all__ = [
    "ACT", "GUIDED", "LEARN", "MODES", "SEARCHING", "SENSE", "TRACKING", "TURN", "LearningRobot",
    "choose", "play_robots", "run_turns",
]  # fmt: skip

#: A robot's ``mode``: the rule chose its action (it senses something),
TRACKING = "tracking"
#: it heads for a target of K (it senses nothing, K has a target),
GUIDED = "guided"
#: or it searches at random.
SEARCHING = "searching"
#: The values of ``mode``.
MODES = (TRACKING, GUIDED, SEARCHING)


def choose(
    learner: TeamLearner,
    picker: TargetPicker,
    i: int,
    rule: int,
    state: int,
    u: float,
    where: Callable[[], tuple[float, float] | None],
    head_for: Callable[[Target], int],
) -> tuple[int, str, Target | None]:
    """Step (3.4) for robot ``i``: ``(action, mode, target of K or None)``.

    Args:
        learner: The team's learner.
        picker: K, and the claims of this step (:class:`seqq.guidance.TargetPicker`).
        i: The robot's table in the learner.
        rule: The rule of its state.
        state: Its state key; 0 is ``S_0``.
        u: Its uniform number of the step, in [0, 1).
        where: Its position (asked only when it may head for K); None: it cannot.
        head_for: The action towards a target of K.
    """
    if state != 0:
        return learner.choose(i, rule, u), TRACKING, None
    if learner.settings.knowledge_base and len(picker.knowledge):
        position = where()
        if position is not None:
            target = picker.guide(*position)
            if target is not None:
                action = head_for(target)
                if action.__class__ is not int or not 0 <= action < learner.n_actions:
                    _bad_action(head_for, action, learner.n_actions)
                return action, GUIDED, target
    n = learner.n_actions
    return min(int(u * n), n - 1), SEARCHING, None


def _renamed(old: str, new: str) -> None:
    warnings.warn(
        f"LearningRobot.{old}() is deprecated: the model calls LearningRobot.{new}() in the "
        "order the algorithm asks; a task writes observe, perform and reward",
        DeprecationWarning,
        stacklevel=3,
    )


def _bad_state(robot: LearningRobot, state: Any, max_key: int) -> None:
    """Raise the error of an ``observe`` that returned no key of ``0 .. max_key``."""
    name = f"{type(robot).__name__}.observe"
    if isinstance(state, numbers.Integral) and not isinstance(state, bool):
        if 0 <= state <= max_key:
            return  # an integer of another type (numpy's), in range
        bits = max_key.bit_length()
        raise ValueError(
            f"{name} must return a state key in [0, {max_key}] (n_state_bits={bits}), actual "
            f"value: {state}; give start() n_state_bits={max(1, int(state).bit_length())} "
            "or more"
        )
    raise TypeError(
        f"{name} must return an int state key in [0, {max_key}], actual value: {state!r}"
    )


_INF = float("inf")

#: What a robot class must define, and what each one is for (:func:`check_hooks`).
ROBOT_HOOKS = {
    "observe": "the state it senses",
    "perform": "what an action does",
    "reward": "what an action earns",
}


def check_hooks(owner: type, base: type, hooks: dict[str, str]) -> None:
    """Refuse, in one line, a subclass of ``base`` that leaves out any of ``hooks``."""
    if not issubclass(owner, base):
        return
    missing = [m for m in hooks if getattr(owner, m, None) is getattr(base, m)]
    if missing:
        raise TypeError(
            f"{owner.__name__} must define "
            + ", ".join(f"{m}() ({hooks[m]})" for m in missing)
            + ": docs/toolkit.md"
        )


def _check_reward(robot: LearningRobot, reward: Any) -> None:
    """Raise the error of a ``reward`` that returned no finite number (an int passes)."""
    name = f"{type(robot).__name__}.reward"
    if not isinstance(reward, numbers.Real) or isinstance(reward, bool):
        raise TypeError(f"{name} must return a number, actual value: {reward!r}")
    if not -_INF < reward < _INF:
        raise ValueError(f"{name} must return a finite number, actual value: {reward!r}")


def _check_sightings(robot: LearningRobot, sighted: Any) -> None:
    """Raise the error of a ``sight`` whose targets are not ``(key, x, y)``, or return.

    A target is an int key and a finite position. Python's own ints and floats in tuples pass
    at once; other numbers (numpy's) are looked at more closely.
    """
    for entry in sighted:
        if entry.__class__ is tuple and len(entry) == 3:
            key, x, y = entry
            if (
                key.__class__ is int
                and x.__class__ in _PLAIN
                and y.__class__ in _PLAIN
                and -_INF < x < _INF
                and -_INF < y < _INF
            ):
                continue
        _bad_sighting(robot, entry, sighted)


def _listed(robot: LearningRobot, sighted: Any) -> list:
    """``sighted`` as a list, or the one-line error of a ``sight`` that gave no sequence."""
    try:
        return list(sighted)
    except TypeError:
        raise TypeError(
            f"{type(robot).__name__}.sight must return a sequence of (key, x, y) tuples, "
            f"actual value: {sighted!r}"
        ) from None


#: The types of a sighting's coordinates that :func:`_check_sightings` takes at once.
_PLAIN = frozenset({int, float})


def _bad_sighting(robot: LearningRobot, entry: Any, sighted: Any) -> None:
    """Raise the error of one entry of ``sighted``; return if it is a target after all."""
    try:
        key, x, y = entry
    except (TypeError, ValueError):
        ok = False
    else:
        ok = isinstance(key, numbers.Integral) and not isinstance(key, bool)
        ok = ok and all(isinstance(v, numbers.Real) and not isinstance(v, bool) for v in (x, y))
    if not ok:
        raise TypeError(
            f"{type(robot).__name__}.sight must return (key, x, y) tuples, a target's "
            f"int key and its position, actual value: {entry!r} in {sighted!r}"
        )
    if not (-_INF < x < _INF and -_INF < y < _INF):
        raise ValueError(
            f"{type(robot).__name__}.sight must give finite positions, actual value: "
            f"{entry!r} in {sighted!r}"
        )


def _bad_action(head_for: Callable, action: Any, n_actions: int) -> None:
    """Raise the error of a ``head_for`` that returned no action of ``0 .. n_actions - 1``."""
    owner = getattr(head_for, "__self__", None)
    name = "head_for" if owner is None else f"{type(owner).__name__}.head_for"
    if isinstance(action, bool) or not isinstance(action, numbers.Integral):
        raise TypeError(
            f"{name} must return an int in [0, {n_actions - 1}], actual value: {action!r}"
        )
    if not 0 <= action < n_actions:
        raise ValueError(
            f"{name} must return an action in [0, {n_actions - 1}] (n_actions={n_actions}), "
            f"actual value: {action}"
        )


class LearningRobot:
    """What a learning robot does each step; mixed into a Mesa agent class.

    Attributes:
        learner_index: Which table of the learner is the robot's (set by the model).
        state: The state key sensed last; 0 is ``S_0``.
        rule: Its rule number in R.
        action: The action of this step, or -1.
        mode: One of :data:`MODES`: ``"tracking"`` (the rule chose), ``"guided"`` (heading
            for a target of K) or ``"searching"`` (random).
        goal: The key of the target of K it heads for, or -1.
        last_reward: The reward of its last step.
    """

    model: LearningModel
    learner_index: int = -1

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        head_for = cls.__dict__.get("head_for")
        if head_for is not None and _positional(head_for) == 3:
            warnings.warn(
                f"{cls.__name__}.head_for(target, u) is deprecated: define head_for(target); "
                "a model with a compiled twin reads u as model.uniforms[robot.learner_index]",
                DeprecationWarning,
                stacklevel=2,
            )

            def head_for_target(self: LearningRobot, target: Target) -> int:
                return head_for(self, target, self.model.uniforms[self.learner_index])

            head_for_target.__doc__ = head_for.__doc__
            cls.head_for = head_for_target

    def reset(self) -> None:
        """Forget the step's fields (at the start of every trial)."""
        self.state = 0
        self.rule = 0
        self.action = -1
        self.mode = SEARCHING
        self.goal = -1
        self.last_reward = 0.0

    # -- the task's part ---------------------------------------------------------------------
    def observe(self) -> int:
        """The state key this robot senses now (bit k set: feature k sensed).

        Called before acting (its state) and, when that state was not ``S_0``, after acting
        (the next state of eq. 11).
        """
        raise NotImplementedError(f"{type(self).__name__} must define observe()")

    def perform(self, action: int) -> None:
        """Carry out ``action`` (0 .. n_actions - 1)."""
        raise NotImplementedError(f"{type(self).__name__} must define perform()")

    def reward(self) -> float:
        """The reward of the action just performed (called once a step, after it)."""
        raise NotImplementedError(f"{type(self).__name__} must define reward()")

    def where(self) -> tuple[float, float]:
        """The robot's position, to pick the nearest target of K."""
        raise NotImplementedError(f"{type(self).__name__} must define where()")

    def head_for(self, target: Target) -> int:
        """The action that takes the robot towards ``target`` (its ``x`` and ``y``)."""
        raise NotImplementedError(f"{type(self).__name__} must define head_for()")

    def sight(self) -> Sequence[tuple[int, float, float]]:
        """The targets this robot sees now, ``(key, x, y)`` each; none by default.

        Called once a step, right after the :meth:`observe` before acting, and only when the
        algorithm uses K: the toolkit records them there.
        """
        return ()

    def tracked(self) -> int | None:
        """The key of the target it follows while it senses something (None by default).

        Called in the same place as :meth:`sight`, when the state is not ``S_0``: the target
        counts as claimed, so that robots heading for K prefer the others.
        """
        return None

    def arrived(self, target: Target) -> bool:
        """Whether the robot stands where K says ``target`` is (False by default).

        Asked of a robot heading for ``target`` that does not see it this step: then K
        forgets it (the target moved on).
        """
        return False

    # -- old names of the steps (one release) ------------------------------------------------
    def sense(self) -> None:
        """Deprecated: the model runs the step itself (``_sense``)."""
        _renamed("sense", "_sense")
        self._sense()

    def act(self, u: float) -> None:
        """Deprecated: the model runs the step itself (``_act``)."""
        _renamed("act", "_act")
        self._act(u)

    def learn(self) -> None:
        """Deprecated: the model runs the step itself (``_learn``)."""
        _renamed("learn", "_learn")
        self._learn()

    # -- the steps of section 4.3, one robot's (the model runs them with run_turns) ----------
    def _sense(self) -> None:
        """Steps (3.1)-(3.3): the state and its rule in R; sightings, forgetting, claims."""
        run_turns(self.model, (self,), SENSE)

    def _act(self, u: float) -> None:
        """Step (3.4): choose an action (:func:`choose`) from the uniform ``u``; perform it."""
        run_turns(self.model, (self,), ACT, {self.learner_index: u})

    def _learn(self) -> None:
        """Step (3.5): the reward and the new state; eq. (11) when the state was not ``S_0``."""
        run_turns(self.model, (self,), LEARN)


#: The phases of a robot's turn, for :func:`run_turns`: sense, act, learn, or all three.
SENSE, ACT, LEARN = 1, 2, 4
TURN = SENSE | ACT | LEARN


def play_robots(
    model: LearningModel, robots: Sequence[LearningRobot], u: Sequence[float], sequential: bool
) -> None:
    """Every robot's turn in the algorithm's order (:func:`run_turns`).

    Sequential: each robot senses, acts and learns before the next one senses. Otherwise all
    sense, then all act, then all learn: decisions from the same snapshot.
    """
    if sequential:
        run_turns(model, robots, TURN, u)
    else:
        for phase in (SENSE, ACT, LEARN):
            run_turns(model, robots, phase, u)


def run_turns(
    model: LearningModel,
    robots: Iterable[LearningRobot],
    phases: int,
    u: Sequence[float] | Mapping[int, float] = (),
) -> None:
    """Section 4.3 for ``robots``, one after another: the ``phases`` of each one's turn.

    ``phases=TURN`` is the sequential algorithms' turn (each robot senses, acts and learns
    before the next one senses); the simultaneous ones run ``SENSE`` for every robot, then
    ``ACT``, then ``LEARN``. This is the one place the toolkit's robots do the steps:

    1. sense (``SENSE``): the state (``observe``), checked, and its rule in R (appended if
       new); with K on, the sightings (checked) go into K, a target the robot was heading for
       and finds gone is forgotten, and a robot that senses something claims the target it
       tracks; the step's counts of robots in ``S_0`` and of searchers;
    2. act (``ACT``): the action (:func:`choose`, with the robot's uniform number
       ``u[learner_index]``), its ``mode`` and ``goal``; then ``perform``;
    3. learn (``LEARN``): the reward (checked), and after acting from a state other than
       ``S_0`` the new state and eq. (11) (:meth:`~seqq.learners.TeamLearner.learn`).

    While the learner's arrays are ahead (:mod:`seqq.learner_store`), eqs. (3) and (11) are
    their compiled functions, called directly; the same bits as the learner's methods.
    """
    picker = model.picker
    knowledge = picker.knowledge
    learner = model.learner
    use_k = learner.settings.knowledge_base
    rules = model.knowledge.rules
    rule_of = rules.index.get
    max_key = model._max_key
    n_actions = learner.n_actions
    store = learner._store or _NO_STORE  # its arrays are re-read at each call: R may grow
    choose_compiled, learn_compiled = store.choose, store.learn
    targets = knowledge.targets
    sensing, acting, learning = phases & SENSE, phases & ACT, phases & LEARN
    for robot in robots:
        if sensing:
            robot.state = state = robot.observe()
            rule = rule_of(state)
            if rule is None or state.__class__ is not int:  # new, or to be checked
                rule = _rule(robot, rules, state, max_key)
            robot.rule = rule
            empty = True
            if use_k:
                sighted = robot.sight()
                if sighted:
                    if sighted.__class__ is not list and sighted.__class__ is not tuple:
                        sighted = _listed(robot, sighted)  # read once, as K and the goal
                    _check_sightings(robot, sighted)
                    picker.record(sighted, model.steps)
                goal = robot.goal
                if (
                    goal >= 0
                    and goal in knowledge
                    and all(key != goal for key, _, _ in sighted)
                    and robot.arrived(targets[goal])
                ):
                    picker.forget(goal)
                if state != 0:
                    tracked = robot.tracked()
                    if tracked is not None:
                        picker.claim(tracked)
                empty = not targets
            if state == 0:
                model.count_s0 += 1
                if empty:
                    model.count_searching += 1
        else:  # sensed in an earlier call
            state, rule = robot.state, robot.rule
        i = robot.learner_index
        if acting:
            if state != 0:  # choose()'s first case, without its call
                if store.ahead:  # eq. (3) compiled
                    action = choose_compiled(store.floats, store.ints, i, rule, u[i])
                    if action < 0:
                        outside(learner, i, rule)
                else:
                    action = learner.choose(i, rule, u[i])
                robot.mode = TRACKING
                robot.goal = -1
            else:
                action, robot.mode, target = choose(
                    learner, picker, i, rule, 0, u[i], robot.where, robot.head_for
                )
                robot.goal = -1 if target is None else target.key
            robot.action = action
            robot.perform(action)
        if learning:
            reward = robot.reward()
            if reward.__class__ is not float or not -_INF < reward < _INF:
                _check_reward(robot, reward)
            robot.last_reward = reward
            if state == 0:  # nothing to learn, nor to count towards expertise
                continue
            next_state = robot.observe()
            next_rule = rule_of(next_state)
            if next_rule is None or next_state.__class__ is not int:
                next_rule = _rule(robot, rules, next_state, max_key)
            action = robot.action  # as perform() left it
            if action.__class__ is not int or not 0 <= action < n_actions:
                outside(learner, i, rule, action, next_rule)  # perform() changed it
            if store.ahead:  # eq. (11) compiled
                if learn_compiled(store.floats, store.ints, i, rule, action, reward, next_rule):
                    outside(learner, i, rule, action, next_rule)
            else:
                learner.learn(i, rule, action, reward, next_rule)


def _rule(robot: LearningRobot, rules: RulesRepository, state: Any, max_key: int) -> int:
    """The rule of a state ``observe`` returned that R has not met, or that is no plain int.

    The state is checked first (:func:`_bad_state`); a new one is appended to R.
    """
    if state.__class__ is not int or not 0 <= state <= max_key:
        _bad_state(robot, state, max_key)  # returns for an integer of numpy's, in range
    return rules.lookup(state)


class _NoStore:
    """What :func:`run_turns` reads of a learner without arrays: never ahead."""

    ahead = False
    choose = learn = None


_NO_STORE = _NoStore()


def _positional(function: Callable) -> int:
    """How many positional parameters ``function`` has (``self`` included)."""
    kinds = (inspect.Parameter.POSITIONAL_ONLY, inspect.Parameter.POSITIONAL_OR_KEYWORD)
    return sum(p.kind in kinds for p in inspect.signature(function).parameters.values())
