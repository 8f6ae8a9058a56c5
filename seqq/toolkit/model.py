"""The trial loop of a cooperative-learning Mesa model: :class:`LearningModel`.

A model built on it writes only its task: the world and the robots (in ``__init__``), where
everything goes at the start of a trial (:meth:`LearningModel.place`), what happens after the
robots have moved (:meth:`LearningModel.after_robots`, optional) and when a trial is done
(:meth:`LearningModel.trial_done`). The robots are :class:`~seqq.toolkit.robot.LearningRobot`
agents; they say what they sense, what an action does and what it earns.

The base class supplies the rest, as the paper's section 4.3 runs it:

- the team's behaviours database ``model.knowledge`` (rules R and targets K) and its learner
  ``model.learner`` (:class:`seqq.learners.TeamLearner`: improved, conventional and the
  ablation steps of :data:`seqq.learners.ALGORITHMS`);
- each step, one uniform number per robot from ``model.rng``, and the robots' sense, act and
  learn calls, one robot after another (sequential algorithms) or all sensing, then all
  acting, then all learning (the others);
- trials: a trial ends when :meth:`LearningModel.trial_done` says so or after
  ``max_trial_steps`` steps; its row goes to the ``trials`` table; the learner's end of trial
  runs (expertise, sharing, epsilon's decay); K is cleared and the task places everything
  again; the rules carry over. After ``n_trials`` trials the model stops, one closing step
  later (``mesa.batch_run`` drops the last collected row, mesa#2514);
- a DataCollector with the reporters every model shares (:data:`REPORTERS`) plus the model's
  own (``MODEL_REPORTERS``), and the ``trials`` table (:data:`TRIAL_COLUMNS` plus the model's
  ``TRIAL_COLUMNS``);
- the parameters: :data:`LEARNING_PARAMETERS` plus the model's own, checked once against the
  one table, with an explicit keyword signature (``inspect.signature(ModelClass)``);
- warm starts from a knowledge file (``knowledge=``), which must have the same state bits and
  actions;
- ``step_data="last"`` (only the latest row of the reporters is kept, so a long run's memory
  stays bounded) and ``closing_step`` (see :data:`LEARNING_PARAMETERS`).

A model whose robots need the team's knowledge while they are built (the pursuit model's
compiled engine does) calls :meth:`~LearningModel.build_learning` first, and then
``start(robots)``.
"""

from __future__ import annotations

import math
import numbers
import os
import warnings
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any, ClassVar

import mesa
import pandas as pd

from seqq import persist
from seqq.guidance import TargetPicker
from seqq.knowledge import SharedKnowledge
from seqq.learners import ALGORITHMS, TeamLearner, check_epsilons, settings_for
from seqq.learning import action_weights, mean_action_weights
from seqq.mesa_compat import StepCollector, drop_cell_pickles, reporter_columns
from seqq.params import Param, check_values
from seqq.sharing import EXPERTISE_MEASURES
from seqq.toolkit.robot import ROBOT_HOOKS, LearningRobot, check_hooks, play_robots
from seqq.toolkit.signature import arguments, honoured, mesa_arguments, signature

__all__ = [
    "LEARNING_PARAMETERS",
    "REPORTERS",
    "STEP_DATA",
    "TRIAL_COLUMNS",
    "LastRowCollector",
    "LearningModel",
    "arguments",
]

_P = Param
#: Values of the ``step_data`` parameter.
STEP_DATA = ("all", "last")

#: The learning parameters every model built on :class:`LearningModel` has.
LEARNING_PARAMETERS: dict[str, Param] = {
    p.name: p
    for p in [
        _P("algorithm", str, "improved", "learning algorithm", choices=tuple(ALGORITHMS)),
        _P("alpha", float, 0.3, "learning rate (eq. 11)", low=0, high=1),
        _P("gamma", float, 0.95, "discount factor (eq. 11)", low=0, high=1),
        _P("epsilon", float, 0.5, "exploration probability in trial 1", low=0, high=1),
        _P("epsilon_decay", float, 0.95, "epsilon factor per trial", low=0, high=1, low_open=True),
        _P("epsilon_min", float, 0.01, "lowest epsilon", low=0, high=1),
        _P("share_every", int, 1, "WSS sharing step every this many trials", low=1, high=10**6),
        _P("impressibility", float, 0.5, "share a robot takes from experts (WSS)", low=0, high=1),
        _P("expertise", str, "paper", "expertise measure (eq. 12)", choices=EXPERTISE_MEASURES),
        _P(
            "guide_limit",
            int,
            None,
            "at most this many robots track or head for one target of K; the rest search "
            "(None: no limit, the paper's rule)",
            low=1,
            high=10_000_000,
            allow_none=True,
        ),
        _P("n_trials", int, 20, "trials in a run", low=1, high=10_000_000),
        _P("max_trial_steps", int, 500, "step limit of a trial", low=1, high=10_000_000),
        _P(
            "closing_step",
            bool,
            True,
            "after the last trial, one more step that moves nothing and repeats the final row",
        ),
        _P(
            "knowledge",
            str,
            None,
            "knowledge file (or loaded SharedKnowledge) to warm-start the team from",
            allow_none=True,
            accepts=(os.PathLike, SharedKnowledge),
        ),
        _P(
            "step_data",
            str,
            "all",
            "per-step rows kept: all (one per step) or last (only the latest row)",
            choices=STEP_DATA,
        ),
        _P("seed", int, None, "random seed", low=0, high=2**63 - 1, allow_none=True),
    ]
}

#: The reporters every model gets: name -> model attribute.
REPORTERS = {
    "Trial": "trial",
    "TrialStep": "trial_step",
    "Searching": "searching",
    "S0": "s0",
    "Rules": "n_rules",
    "Targets": "n_targets",
    "Epsilon": "epsilon",
    "TrialsDone": "trials_done",
    "TrialsCompleted": "trials_completed",
    "LastTrialSteps": "last_trial_steps",
}

#: The columns of the ``trials`` table every model gets.
TRIAL_COLUMNS = ("trial", "steps", "completed", "trial_epsilon", "rules", "end_step")

#: The parameters a knowledge file does not keep (the run's own, not the team's).
UNSAVED = ("seed", "knowledge")

_SETTINGS = (
    "alpha", "gamma", "epsilon", "epsilon_decay", "epsilon_min", "share_every",
    "impressibility", "expertise",
)  # fmt: skip


class LastRowCollector(StepCollector):
    """A DataCollector that keeps only the latest row of the model reporters.

    ``step_data="last"``: per-step memory stays constant in a long run; the tables (trials)
    keep every row. ``mesa.batch_run`` and :mod:`seqq.experiments.batch` need one row per
    step, so they need ``step_data="all"`` (their ``data_collection_period`` thins what they
    keep).
    """

    def collect(self, model: mesa.Model) -> None:
        """Collect the current row, then drop the older ones."""
        super().collect(model)
        self.keep_last()

    def keep_last(self) -> None:
        """Drop every row of the model reporters but the latest."""
        for column in reporter_columns(self).values():
            del column[:-1]


def _deprecated(old: str, new: str, stacklevel: int = 3) -> None:
    warnings.warn(
        f"{old} is deprecated and will be removed in the next release; use {new}",
        DeprecationWarning,
        stacklevel=stacklevel,
    )


def _in_order(base: Sequence[str], own: Sequence[str]) -> list[str]:
    """The base names then the model's, or the model's order when it lists every base name."""
    if all(name in own for name in base):
        return list(own)
    return [*base, *(name for name in own if name not in base)]


#: What a model must define, and what each one is for (:func:`~seqq.toolkit.robot.check_hooks`).
_MODEL_HOOKS = {"place": "where each trial starts", "trial_done": "when a trial is done"}


class _Started(type):
    """The type of the toolkit's models: a model whose ``__init__`` forgot ``start`` says so."""

    def __call__(cls, *args: Any, **kwargs: Any) -> Any:
        model = super().__call__(*args, **kwargs)
        if not hasattr(model, "datacollector"):
            raise TypeError(
                f"{cls.__name__}.__init__ must end with self.start(robots, n_state_bits=..., "
                "n_actions=...), which builds the learner and starts trial 1"
            )
        return model


class LearningModel(mesa.Model, metaclass=_Started):
    """A Mesa model whose robots learn together by the paper's algorithms, trial after trial.

    Subclasses declare ``PARAMETERS`` (:data:`LEARNING_PARAMETERS` and their own), build their
    world and robots in ``__init__`` after calling ``super().__init__(**kwargs)``, and end
    ``__init__`` with :meth:`start`. They implement :meth:`place` and :meth:`trial_done`, and
    may implement :meth:`before_robots`, :meth:`after_robots`, :meth:`trial_row` and
    :meth:`start_counts`.

    Every parameter is checked against the model's ``PARAMETERS`` table (``TypeError`` for a
    wrong type or an unknown name, ``ValueError`` for a value out of range), and the checked
    values are in :attr:`params`. The learning parameters every model has
    (:data:`LEARNING_PARAMETERS`):

    Args:
        algorithm: A key of :data:`seqq.learners.ALGORITHMS`: ``"improved"``,
            ``"conventional"`` or an ablation step (default ``"improved"``).
        alpha: Learning rate of eq. (11) (default 0.3).
        gamma: Discount factor of eq. (11) (default 0.95).
        epsilon: Exploration probability in trial 1 (default 0.5).
        epsilon_decay: Factor applied to epsilon after every trial (default 0.95).
        epsilon_min: Epsilon never decays below this (default 0.01).
        share_every: The WSS sharing step runs after every this many trials (default 1).
        impressibility: Share of its table a robot takes from more expert robots (default
            0.5).
        expertise: Expertise measure of eq. (12): ``"paper"``, ``"normal"``, ``"absolute"``,
            ``"positive"`` or ``"negative"`` (default ``"paper"``).
        guide_limit: At most this many robots track or head for one target of K; the rest
            search (default None: no limit, the paper's rule).
        n_trials: Trials in a run (default 20).
        max_trial_steps: A trial ends after this many steps at the latest (default 500).
        closing_step: After the last trial, one more step that moves nothing and collects the
            final row again, for ``mesa.batch_run`` (mesa#2514) (default True).
        knowledge: A knowledge file, or a loaded :class:`~seqq.knowledge.SharedKnowledge`, to
            warm-start the team from; it needs the same state bits and actions (default
            None: a cold start).
        step_data: ``"all"`` keeps one row of the reporters per step, ``"last"`` only the
            latest (default ``"all"``).
        seed: Integer seed, or None for a random one (default None).
        **kwargs: The model's own parameters (its ``PARAMETERS`` table). Mesa's ``rng=``
            (an integer) stands for ``seed``, and a Mesa ``scenario=`` for its parameters
            (:func:`~seqq.toolkit.signature.mesa_arguments`).

    Attributes:
        params: Every parameter, checked, defaults filled in.
        knowledge: The team's behaviours database (rules R, targets K); set by :meth:`start`.
        learner: The team's learner (each robot's table, expertise, epsilon).
        robots: The learning robots, in the order they act.
        trial: The current trial, from 1.
        trial_step: Steps taken in the current trial.
        trials_done: Trials finished.
        trials_completed: Trials that ended because :meth:`trial_done` said so.
        last_trial_steps: Steps of the last finished trial.
        uniforms: This step's uniform numbers (:meth:`play`).
        claims: How many robots head for each target of K this step (so that robots spread
            over the targets).
    """

    PARAMETERS: ClassVar[dict[str, Param]] = LEARNING_PARAMETERS
    #: The model's reporters (name -> attribute), after :data:`REPORTERS`; listing every
    #: name of :data:`REPORTERS` among them sets the order of all the columns.
    MODEL_REPORTERS: ClassVar[dict[str, str]] = {}
    #: The model's columns of the ``trials`` table, after :data:`TRIAL_COLUMNS` (the same
    #: rule of order).
    TRIAL_COLUMNS: ClassVar[tuple[str, ...]] = ()
    #: Parameters that a saved knowledge file does not keep.
    UNSAVED: ClassVar[tuple[str, ...]] = UNSAVED
    #: The learner holds its state in arrays while the model steps, and eqs. (3) and (11)
    #: run compiled (:mod:`seqq.learner_store`): the same results; False keeps it in Python.
    compiled_learner: ClassVar[bool] = True

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        if "first_trial" in cls.__dict__:  # the hook's old name: still called, for a release
            _deprecated(
                f"overriding {cls.__name__}.first_trial()",
                "place() for where a trial starts and start_counts() for row 0's counters; "
                "the framework starts trial 1 itself",
                stacklevel=3,
            )
            old = cls.__dict__["first_trial"]
            cls._first_trial = old  # type: ignore[method-assign]
        cls.PARAMETERS = honoured(cls, LearningModel, LEARNING_PARAMETERS)
        cls.__signature__ = signature(cls, LearningModel)

    if TYPE_CHECKING:  # what editors read; at run time the class's table (__signature__)

        def __init__(
            self,
            *,
            algorithm: str = "improved",
            alpha: float = 0.3,
            gamma: float = 0.95,
            epsilon: float = 0.5,
            epsilon_decay: float = 0.95,
            epsilon_min: float = 0.01,
            share_every: int = 1,
            impressibility: float = 0.5,
            expertise: str = "paper",
            guide_limit: int | None = None,
            n_trials: int = 20,
            max_trial_steps: int = 500,
            closing_step: bool = True,
            knowledge: str | os.PathLike[str] | SharedKnowledge | None = None,
            step_data: str = "all",
            seed: int | None = None,
            **kwargs: Any,
        ) -> None: ...

    else:

        def __init__(self, **kwargs: Any) -> None:
            table = type(self).PARAMETERS
            given = mesa_arguments(kwargs, table)
            if table is LEARNING_PARAMETERS and not set(given) <= set(table):
                unknown = next(name for name in given if name not in table)
                raise TypeError(
                    f"unknown parameter {unknown!r}: {type(self).__name__} declares no "
                    "PARAMETERS table of its own (PARAMETERS = {**LEARNING_PARAMETERS, ...}: "
                    "docs/toolkit.md, section 1)"
                )
            p = check_values(table, given)
            type(self).check_parameters(p)
            super().__init__(rng=p["seed"])  # Mesa's name: the same streams on 3.3 and 3.5
            self.params = p
            self.n_trials = p["n_trials"]
            self.max_trial_steps = p["max_trial_steps"]
            self.robots: list[LearningRobot] = []
            self.trial = 0
            self.trial_step = 0
            self.trials_done = 0
            self.trials_completed = 0
            self.last_trial_steps = 0
            self.claims: dict[int, int] = {}
            self.uniforms: list[float] = []
            self.count_s0 = 0
            self.count_searching = 0
            self._trial_over = False
            self._closing = False

    # -- what a model writes ---------------------------------------------------------------
    @classmethod
    def check_parameters(cls, p: dict[str, Any]) -> None:
        """What depends on several parameters, on the checked values (defaults filled in).

        Runs before anything is built, and for every run of a sweep before the first starts.
        A subclass adds its own (room for the team, say) after ``super()``'s; a one-line
        ValueError names what to change. Here: ``epsilon_min <= epsilon``.
        """
        check_epsilons(p, cls.PARAMETERS["epsilon_min"].default)

    def place(self) -> None:
        """Put everything where it starts a trial (the robots, the targets of the task)."""
        raise NotImplementedError(f"{type(self).__name__} must define place()")

    def trial_done(self) -> bool:
        """True when the task of the trial is done (checked after every step)."""
        raise NotImplementedError(f"{type(self).__name__} must define trial_done()")

    def before_robots(self) -> None:
        """What happens in a step before the robots move (default: nothing).

        The step's uniform numbers are drawn and its counters reset by then.
        """

    def after_robots(self) -> None:
        """What happens in a step after every robot has moved and learned (default: nothing).

        The step's uniform numbers are in :attr:`uniforms`: one per robot, then any the model
        draws for its other agents (:attr:`n_uniforms`).
        """

    def trial_row(self) -> dict[str, Any]:
        """The model's own columns of a trial's row (its ``TRIAL_COLUMNS``), at the trial's end."""
        return {}

    def start_counts(self) -> None:
        """Fill the counters that row 0 shows, from what the robots sense at placement.

        Default: nothing (the pursuit model counts the predators that start searching).
        """

    @property
    def n_uniforms(self) -> int:
        """Uniform numbers drawn each step from ``model.rng``: one per robot by default."""
        return len(self.robots)

    # -- set-up ------------------------------------------------------------------------------
    def start(
        self,
        robots: Sequence[LearningRobot],
        n_state_bits: int | None = None,
        n_actions: int | None = None,
    ) -> None:
        """Build the behaviours database and the learner, start trial 1 and collect row 0.

        A model whose robots need the learner while they are built calls
        :meth:`build_learning` first; ``start(robots)`` then only starts trial 1.

        Args:
            robots: The learning robots, in the order they act; robot ``i`` learns into
                table ``i`` of the learner.
            n_state_bits: How many bits a robot's state has (keys ``0 .. 2 ** bits - 1``);
                may be left out after :meth:`build_learning`.
            n_actions: How many actions a robot chooses from; likewise.
        """
        name = type(self).__name__
        check_hooks(type(self), LearningModel, _MODEL_HOOKS)
        for kind in dict.fromkeys(map(type, robots)):
            check_hooks(kind, LearningRobot, ROBOT_HOOKS)
        # built by build_learning() and not started yet; else (re)build it here
        if getattr(self, "learner", None) is None or hasattr(self, "datacollector"):
            if n_state_bits is None or n_actions is None:
                raise TypeError(
                    f"{name}.start(robots, n_state_bits=..., n_actions=...) needs both numbers "
                    "(or call self.build_learning(...) before it)"
                )
            self.build_learning(n_state_bits, n_actions, len(robots))
        else:
            rules = self.knowledge.rules
            built = {"n_state_bits": rules.n_sectors, "n_actions": rules.n_actions}
            for key, value in (("n_state_bits", n_state_bits), ("n_actions", n_actions)):
                if value is not None and value != built[key]:
                    raise ValueError(
                        f"{key} must be {built[key]}, as build_learning() was given, "
                        f"actual value: {value}"
                    )
            if len(robots) != self.learner.n:
                raise ValueError(
                    f"{name}.start: build_learning() was given {self.learner.n} "
                    f"robots, start() got {len(robots)}"
                )
        self._start(robots)

    def build_learning(
        self,
        n_state_bits: int,
        n_actions: int,
        n_robots: int,
        *,
        target_ttl: int | None = None,
    ) -> SharedKnowledge | None:
        """Build ``model.knowledge`` and ``model.learner``, warm-started from ``knowledge=``.

        Args:
            n_state_bits: How many bits a robot's state has.
            n_actions: How many actions a robot chooses from.
            n_robots: How many robots learn (one table each).
            target_ttl: Forget a target of K not seen for this many steps (None: never by
                age; :class:`~seqq.knowledge.KnowledgeBase`).

        Returns:
            The knowledge file read (``knowledge=``), or None for a cold start.
        """
        p = self.params
        bounds = (("n_state_bits", n_state_bits, 30), ("n_actions", n_actions, 2**20))
        for name, value, high in bounds:
            if isinstance(value, bool) or not isinstance(value, numbers.Integral):
                raise TypeError(f"{name} must be an integer, actual value: {value!r}")
            if not 1 <= value <= high:
                raise ValueError(f"{name} must be in [1, {high}], actual value: {value}")
        #: The largest state key a robot may sense.
        self._max_key = (1 << n_state_bits) - 1
        loaded = self.read_knowledge(n_state_bits, n_actions)
        self.knowledge = SharedKnowledge(n_state_bits, target_ttl, n_actions)
        settings = settings_for(p["algorithm"], **{k: p[k] for k in _SETTINGS})
        self.learner = TeamLearner(settings, n_robots, self.knowledge.rules)
        if self.compiled_learner:
            self.learner.use_store()
        if loaded is not None:
            persist.transfer(loaded, self.knowledge, self.learner)
        saved = {k: v for k, v in p.items() if k not in type(self).UNSAVED}
        self.knowledge.attach(
            self.learner, saved, self.run_state, persist.model_classes(type(self), LearningModel)
        )
        #: K with this step's claims: how robots record sightings, forget and pick targets.
        self.picker = TargetPicker(self.knowledge.targets, self.target_area(), p["guide_limit"])
        return loaded

    def target_area(self) -> tuple[float, float, float] | None:
        """Where K's targets lie, ``(width, height, cell side)`` from ``(0, 0)``, or None.

        With an area, picking a target among thousands in K searches a grid instead of
        scanning K (:class:`seqq.guidance.TargetPicker`); the choice is the same.
        """
        return None

    def read_knowledge(self, n_state_bits: int, n_actions: int) -> SharedKnowledge | None:
        """Read ``knowledge=`` and check that its state bits and actions are the model's."""
        p = self.params
        if p["knowledge"] is None:
            return None
        algorithm = p["algorithm"]
        loaded = persist.read_knowledge(
            p["knowledge"],
            algorithm,
            ALGORITHMS[algorithm]["table"],
            persist.model_classes(type(self), LearningModel),
        )
        persist.require_same(
            loaded.saved.source,
            {"n_state_bits": loaded.rules.n_sectors, "n_actions": loaded.rules.n_actions},
            {"n_state_bits": n_state_bits, "n_actions": n_actions},
            ("n_state_bits", "n_actions"),
            "the state keys and actions depend on it",
        )
        return loaded

    def run_state(self) -> persist.RunState | None:
        """The state an exact resume needs (None: the model saves the team, not the run)."""
        return None

    def _start(self, robots: Sequence[LearningRobot], trials: Sequence[dict] = ()) -> None:
        """Number the robots, build the DataCollector, start trial 1, collect row 0.

        ``trials``: rows to put in the ``trials`` table first (a resumed run's). A second
        ``start`` (a subclass that swaps its parent's robots) replaces the robots: the earlier
        ones leave the model (Mesa's ``Agent.remove``; a ``CellAgent`` leaves its cell too).
        """
        kept = {id(robot) for robot in robots}
        for robot in getattr(self, "robots", ()):
            if id(robot) not in kept:
                robot.remove()
        self.robots = list(robots)
        for i, robot in enumerate(self.robots):
            robot.learner_index = i
        cls = type(self)
        collector = StepCollector if self.params["step_data"] == "all" else LastRowCollector
        reporters = {**REPORTERS, **cls.MODEL_REPORTERS}
        self.datacollector = collector(
            model_reporters={n: reporters[n] for n in _in_order(REPORTERS, cls.MODEL_REPORTERS)},
            tables={"trials": _in_order(TRIAL_COLUMNS, cls.TRIAL_COLUMNS)},
        )
        for row in trials:
            self.datacollector.add_table_row("trials", row)
        self.trial = 0  # a second start begins trial 1 again, not trial 2
        self._first_trial()
        self.datacollector.collect(self)

    def _first_trial(self) -> None:
        """Start trial 1 (a model that resumes a saved run puts it back here instead)."""
        self._start_trial()
        self.start_counts()

    def begin(self, robots: Sequence[LearningRobot], trials: Sequence[dict] = ()) -> None:
        """Deprecated: call ``start(robots)`` after :meth:`build_learning`."""
        _deprecated("LearningModel.begin(robots)", "LearningModel.start(robots)")
        self._start(robots, trials)

    def first_trial(self) -> None:
        """Deprecated: the framework starts trial 1 itself."""
        _deprecated("LearningModel.first_trial()", "LearningModel.start(robots)")
        LearningModel._first_trial(self)

    # -- the loop ----------------------------------------------------------------------------
    def step(self) -> None:
        """One step: every robot senses, acts and learns; then the trial's bookkeeping."""
        if self._closing:
            self._closing = False
            self.running = False
            self.datacollector.collect(self)
            return
        if self._trial_over:
            self._start_trial()
        self.play()
        done = self.trial_done()
        if done or self.trial_step >= self.max_trial_steps:
            self._end_trial(done)
        self.datacollector.collect(self)

    def play(self) -> None:
        """The moves of one step (section 4.3), and ``trial_step`` counted on.

        It draws :attr:`n_uniforms` uniform numbers from ``model.rng``, one per robot first
        (used by that robot whatever it does), resets the step's counters, runs
        :meth:`before_robots`, the robots' sense, act and learn, one robot after another
        (sequential algorithms) or all sensing, then all acting, then all learning (the
        others), and :meth:`after_robots`.
        """
        u = self.uniforms = self.rng.random(self.n_uniforms).tolist()
        self.claims = claims = {}
        self.count_s0 = 0
        self.count_searching = 0
        picker = self.picker
        picker.reset(claims)
        self.before_robots()
        play_robots(self, self.robots, u, self.learner.settings.sequential)
        picker.reset(claims)  # the task may change K directly from here on
        self.after_robots()
        self.trial_step += 1

    def _start_trial(self) -> None:
        self.trial += 1
        self.trial_step = 0
        self._trial_over = False
        self._clear_targets()
        for robot in self.robots:
            robot.reset()
        self.place()

    def _clear_targets(self) -> None:
        """K holds one trial's targets: empty it (an engine that holds K elsewhere overrides)."""
        self.knowledge.targets.clear()

    def _end_trial(self, completed: bool) -> None:
        self.trials_done += 1
        self.trials_completed += int(completed)
        self.last_trial_steps = self.trial_step
        row = {
            "trial": self.trial,
            "steps": self.trial_step,
            "completed": completed,
            "trial_epsilon": self.epsilon,
            "rules": self.n_rules,
            "end_step": self.steps,
            **self.trial_row(),
        }
        self.datacollector.add_table_row("trials", row)
        self._learner_end_trial()
        if self.trial < self.n_trials:
            self._trial_over = True
        elif self.params["closing_step"]:
            self._closing = True
        else:
            self.running = False

    def _learner_end_trial(self) -> None:
        """The learner's end of trial: expertise, WSS and epsilon's decay."""
        self.learner.end_trial(self.trial)

    def advance(self, max_steps: float = math.inf) -> None:
        """Step while ``running`` and ``steps < max_steps``."""
        while self.running and self.steps < max_steps:
            self.step()

    def run_model(self) -> None:
        """Run until the last trial has ended."""
        self.advance()

    def trials_frame(self) -> pd.DataFrame:
        """The ``trials`` table as a pandas DataFrame, one row per finished trial."""
        return self.datacollector.get_table_dataframe("trials")

    # -- reporters ---------------------------------------------------------------------------
    @property
    def s0(self) -> int:
        """Robots that sensed nothing this step (state ``S_0``)."""
        return self.count_s0

    @property
    def searching(self) -> int:
        """Robots that sensed nothing and had no target of K: they searched at random."""
        return self.count_searching

    @property
    def n_rules(self) -> int:
        """Rules in the shared repository, ``R_0`` included."""
        return len(self.knowledge.rules)

    @property
    def n_targets(self) -> int:
        """Targets in the knowledge base K."""
        return len(self.knowledge.targets)

    @property
    def epsilon(self) -> float:
        """The exploration probability of the current trial."""
        return self.learner.epsilon

    def rule_weights(self, key: int) -> list[float]:
        """The weight vector (eq. 3) the team acts on in state ``key``.

        Under private tables it is the mean over the robots that have met the state. A state
        nobody has met has uniform weights.
        """
        rules = self.knowledge.rules
        rule = rules.get(key)
        learner = self.learner
        store = learner._store if learner._store is not None and learner._store.ahead else None
        if rule is not None and learner.settings.table != "private":
            values = rules.q[rule] if store is None else store.q[rule].tolist()
            return action_weights(values, learner.epsilon)
        if rule is None:
            met = []
        elif store is None:
            met = [table[rule] for table in learner.tables if rule in table]
        else:  # the arrays' rows, robot by robot, without bringing every table over
            met = store.weights_rows(rule)
        if not met:
            return [1.0 / rules.n_actions] * rules.n_actions
        return mean_action_weights(met, learner.epsilon)

    def __getstate__(self) -> dict[str, Any]:
        """Pickle without Mesa's cached cell neighbourhoods (deep, and rebuilt on demand)."""
        drop_cell_pickles(getattr(self, "grid", None))
        return self.__dict__.copy()
