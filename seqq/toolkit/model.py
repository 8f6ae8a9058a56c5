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
  actions.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any, ClassVar

import mesa

from seqq import persist
from seqq.knowledge import SharedKnowledge
from seqq.learners import ALGORITHMS, TeamLearner, settings_for
from seqq.params import Param, check_values, keyword_signature
from seqq.sharing import EXPERTISE_MEASURES

if TYPE_CHECKING:
    from seqq.toolkit.robot import LearningRobot

__all__ = ["LEARNING_PARAMETERS", "REPORTERS", "TRIAL_COLUMNS", "LearningModel"]

_BIG = 1e9
_P = Param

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
        _P("n_trials", int, 20, "trials in a run", low=1, high=10_000_000),
        _P("max_trial_steps", int, 500, "step limit of a trial", low=1, high=10_000_000),
        _P(
            "knowledge",
            str,
            None,
            "knowledge file (or loaded SharedKnowledge) to warm-start the team from",
            allow_none=True,
            accepts=(os.PathLike, SharedKnowledge),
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
}

#: The columns of the ``trials`` table every model gets.
TRIAL_COLUMNS = ("trial", "steps", "completed", "trial_epsilon", "rules", "end_step")

_SETTINGS = (
    "alpha", "gamma", "epsilon", "epsilon_decay", "epsilon_min", "share_every",
    "impressibility", "expertise",
)  # fmt: skip


class LearningModel(mesa.Model):
    """A Mesa model whose robots learn together by the paper's algorithms, trial after trial.

    Subclasses declare ``PARAMETERS`` (:data:`LEARNING_PARAMETERS` and their own), build their
    world and robots in ``__init__`` after calling ``super().__init__(**kwargs)``, and end
    ``__init__`` with :meth:`start`. They implement :meth:`place` and :meth:`trial_done`, and
    may implement :meth:`after_robots` and :meth:`trial_row`.

    Args:
        **kwargs: The parameters of the subclass's ``PARAMETERS`` table; each is checked
            against it (``TypeError`` for a wrong type or an unknown name, ``ValueError`` for
            a value out of range), and the checked values are in :attr:`params`.

    Attributes:
        params: Every parameter, checked, defaults filled in.
        knowledge: The team's behaviours database (rules R, targets K); set by :meth:`start`.
        learner: The team's learner (each robot's table, expertise, epsilon).
        robots: The learning robots, in the order they act.
        trial: The current trial, from 1.
        trial_step: Steps taken in the current trial.
        trials_done: Trials finished.
        trials_completed: Trials that ended because :meth:`trial_done` said so.
        claims: How many robots head for each target of K this step (so that robots spread
            over the targets).
    """

    PARAMETERS: ClassVar[dict[str, Param]] = LEARNING_PARAMETERS
    MODEL_REPORTERS: ClassVar[dict[str, str]] = {}
    TRIAL_COLUMNS: ClassVar[tuple[str, ...]] = ()

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        cls.__signature__ = keyword_signature(cls.PARAMETERS)

    def __init__(self, **kwargs: Any) -> None:
        p = check_values(type(self).PARAMETERS, kwargs)
        if p["epsilon_min"] > p["epsilon"]:
            raise ValueError(
                f"epsilon_min must be in [0, epsilon={p['epsilon']}], "
                f"actual value: {p['epsilon_min']}"
            )
        super().__init__(seed=p["seed"])
        self.params = p
        self.n_trials = p["n_trials"]
        self.max_trial_steps = p["max_trial_steps"]
        self.robots: list[LearningRobot] = []
        self.trial = 0
        self.trial_step = 0
        self.trials_done = 0
        self.trials_completed = 0
        self.claims: dict[int, int] = {}
        self.count_s0 = 0
        self.count_searching = 0
        self._trial_over = False
        self._closing = False

    # -- what a model writes ---------------------------------------------------------------
    def place(self) -> None:
        """Put everything where it starts a trial (the robots, the targets of the task)."""
        raise NotImplementedError(f"{type(self).__name__} must define place()")

    def trial_done(self) -> bool:
        """True when the task of the trial is done (checked after every step)."""
        raise NotImplementedError(f"{type(self).__name__} must define trial_done()")

    def after_robots(self) -> None:
        """What happens in a step after every robot has moved and learned (default: nothing)."""

    def trial_row(self) -> dict[str, Any]:
        """The model's own columns of a trial's row (its ``TRIAL_COLUMNS``), at the trial's end."""
        return {}

    # -- set-up ------------------------------------------------------------------------------
    def start(self, robots: Sequence[LearningRobot], n_state_bits: int, n_actions: int) -> None:
        """Build the behaviours database and the learner, start trial 1 and collect row 0.

        Args:
            robots: The learning robots, in the order they act; robot ``i`` learns into
                table ``i`` of the learner.
            n_state_bits: How many bits a robot's state has (keys ``0 .. 2 ** bits - 1``).
            n_actions: How many actions a robot chooses from.
        """
        p = self.params
        self.robots = list(robots)
        for i, robot in enumerate(self.robots):
            robot.learner_index = i
        loaded = None
        if p["knowledge"] is not None:
            algorithm = p["algorithm"]
            loaded = persist.read_knowledge(
                p["knowledge"], algorithm, ALGORITHMS[algorithm]["table"]
            )
            persist.require_same(
                loaded.saved.source,
                {"n_state_bits": loaded.rules.n_sectors, "n_actions": loaded.rules.n_actions},
                {"n_state_bits": n_state_bits, "n_actions": n_actions},
                ("n_state_bits", "n_actions"),
                "the state keys and actions depend on it",
            )
        self.knowledge = SharedKnowledge(n_state_bits, None, n_actions)
        settings = settings_for(p["algorithm"], **{k: p[k] for k in _SETTINGS})
        self.learner = TeamLearner(settings, len(self.robots), self.knowledge.rules)
        if loaded is not None:
            persist.transfer(loaded, self.knowledge, self.learner)
        saved = {k: v for k, v in p.items() if k not in ("seed", "knowledge")}
        self.knowledge.attach(self.learner, saved)
        self._start_trial()
        self.datacollector = mesa.DataCollector(
            model_reporters={**REPORTERS, **type(self).MODEL_REPORTERS},
            tables={"trials": [*TRIAL_COLUMNS, *type(self).TRIAL_COLUMNS]},
        )
        self.datacollector.collect(self)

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
        u = self.rng.random(len(self.robots)).tolist()
        self.claims = {}
        self.count_s0 = 0
        self.count_searching = 0
        robots = self.robots
        if self.learner.settings.sequential:
            for robot in robots:
                robot.sense()
                robot.act(u[robot.learner_index])
                robot.learn()
        else:
            for robot in robots:
                robot.sense()
            for robot in robots:
                robot.act(u[robot.learner_index])
            for robot in robots:
                robot.learn()
        self.after_robots()
        self.trial_step += 1
        done = self.trial_done()
        if done or self.trial_step >= self.max_trial_steps:
            self._end_trial(done)
        self.datacollector.collect(self)

    def _start_trial(self) -> None:
        self.trial += 1
        self.trial_step = 0
        self._trial_over = False
        self.knowledge.targets.clear()
        for robot in self.robots:
            robot.reset()
        self.place()

    def _end_trial(self, completed: bool) -> None:
        self.trials_done += 1
        self.trials_completed += int(completed)
        row = {
            "trial": self.trial,
            "steps": self.trial_step,
            "completed": completed,
            "trial_epsilon": self.learner.epsilon,
            "rules": self.n_rules,
            "end_step": self.steps,
            **self.trial_row(),
        }
        self.datacollector.add_table_row("trials", row)
        self.learner.end_trial(self.trial)
        if self.trial >= self.n_trials:
            self._closing = True
        else:
            self._trial_over = True

    def run_model(self) -> None:
        """Run until the last trial has ended."""
        while self.running:
            self.step()

    def trials_frame(self):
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

    def __getstate__(self) -> dict[str, Any]:
        """Pickle without Mesa's cached cell neighbourhoods (deep, and rebuilt on demand)."""
        grid = getattr(self, "grid", None)
        for cell in getattr(grid, "all_cells", ()):
            cell.__dict__.pop("neighborhood", None)
        return self.__dict__.copy()
