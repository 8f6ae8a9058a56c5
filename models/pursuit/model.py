"""The paper's pursuit experiment (section 5) as a Mesa model.

Twenty predators learn to follow and surround four preys in a bounded 10 x 10 arena. Each step,
the predators act one at a time in a fixed order (index order), then the preys flee. A trial ends
when every prey is surrounded or after ``max_trial_steps`` steps; the robots are then placed at
random again and the learned rules carry over (algorithm.md gap 10). After ``n_trials`` trials
the run ends.

Every random number comes from ``model.rng`` (a :class:`numpy.random.Generator` seeded by Mesa):
the placement draws one point per attempt, and every step draws one uniform number per robot
(``rng.random(n_robots)``), used by that robot whatever it does. The same seed gives the same run.

The model is built on the toolkit's :class:`~seqq.toolkit.LearningModel`, which runs the trial
loop, the learner, the reporters every model shares and the ``trials`` table; this module
writes the task (placement, the preys' flight, the surround rule) and its compiled engine
(:mod:`models.pursuit.fast`), which stands in for the agents' Python methods.
"""

from __future__ import annotations

import dataclasses
import math
import os
from typing import Any

import numpy as np
from mesa.experimental.continuous_space import ContinuousSpace

from models.pursuit.agents import Predator, Prey
from models.pursuit.fast import MODES, CompiledSteps, FastEngine, FastPredator, FastPrey
from seqq import knowledge_file, persist
from seqq.arena import Arena, max_random_packing
from seqq.knowledge import SharedKnowledge
from seqq.learners import ALGORITHMS
from seqq.mesa_compat import count_steps, position_array, relink_positions
from seqq.params import Param
from seqq.surround import SURROUND_RULES, inside_hull
from seqq.toolkit.model import LEARNING_PARAMETERS, LearningModel, arguments

__all__ = ["PARAMETERS", "PursuitModel"]

#: Values of the ``engine`` parameter: ``auto`` is ``fast`` unless a step method was changed.
ENGINES = ("auto", "fast", "mesa")
#: Parameters that may differ between a saved run and the model that resumes it.
RESUME_FREE = (
    "seed", "knowledge", "resume", "n_trials", "closing_step", "step_data", "engine",
)  # fmt: skip
#: Settings a warm start needs unchanged: state keys and actions depend on them.
WARM_SAME = ("n_sectors", "frame")

_BIG = 1e9
_P = Param

_L = LEARNING_PARAMETERS

#: Every parameter of :class:`PursuitModel`: type, default, allowed range and meaning. The
#: learning parameters are the toolkit's (:data:`seqq.toolkit.LEARNING_PARAMETERS`), with the
#: paper's 50 trials.
PARAMETERS: dict[str, Param] = {
    p.name: p
    for p in [
        _L["algorithm"],
        _P("n_predators", int, 20, "number of predators", low=1, high=1_000_000),
        _P("n_preys", int, 4, "number of preys", low=1, high=1_000_000),
        _P("width", float, 10.0, "arena width", low=0, high=_BIG, low_open=True),
        _P("height", float, 10.0, "arena height", low=0, high=_BIG, low_open=True),
        _P("sensing_radius", float, 1.0, "sensing radius", low=0, high=_BIG, low_open=True),
        _P("max_step", float, 1.0, "longest predator step", low=0, high=_BIG, low_open=True),
        _P("prey_step", float, 1.0, "longest prey step", low=0, high=_BIG),
        _P("min_distance", float, 0.6, "no two robots come closer than this", low=0, high=_BIG),
        _P("n_sectors", int, 8, "sensing sectors, and actions", low=2, high=16),
        *(_L[name] for name in ("alpha", "gamma", "epsilon", "epsilon_decay", "epsilon_min")),
        _P("reward_approach", float, 0.2, "reward for moving nearer a prey", low=-_BIG, high=_BIG),
        _P("reward_away", float, -0.2, "reward for moving away from a prey", low=-_BIG, high=_BIG),
        _P("surround", str, "disc", "when a prey counts as surrounded", choices=SURROUND_RULES),
        _P(
            "body_radius",
            float,
            None,
            "robot disc radius for the disc rule (None: min_distance / 2)",
            low=0,
            high=_BIG,
            allow_none=True,
        ),
        _P(
            "frame",
            str,
            "egocentric",
            "sectors from the heading or the x axis",
            choices=("egocentric", "world"),
        ),
        dataclasses.replace(_L["n_trials"], default=50),
        *(_L[name] for name in ("max_trial_steps", "share_every", "impressibility", "expertise")),
        _L["guide_limit"],
        _P(
            "target_ttl",
            int,
            None,
            "forget a target unseen for this many steps (None: never by age)",
            low=1,
            high=10_000_000,
            allow_none=True,
        ),
        _L["closing_step"],
        _L["knowledge"],
        _P(
            "resume",
            bool,
            False,
            "continue exactly the run saved in knowledge at a trial boundary",
        ),
        _L["step_data"],
        _P(
            "engine",
            str,
            "auto",
            "fast (compiled), mesa (the agents' Python methods; the same run, bit for bit) or "
            "auto (fast, unless a subclass or patch changed a step method)",
            choices=ENGINES,
        ),
        _L["seed"],
    ]
}

#: Reporters of the DataCollector: name -> model attribute (strings pickle, lambdas do not).
MODEL_REPORTERS = {
    "Trial": "trial",
    "TrialStep": "trial_step",
    "Searching": "searching",
    "S0": "s0",
    "Surrounded": "n_surrounded",
    "Rules": "n_rules",
    "Targets": "n_targets",
    "Epsilon": "epsilon",
    "TrialsDone": "trials_done",
    "TrialsCompleted": "trials_completed",
    "LastTrialSteps": "last_trial_steps",
    "Sector1": "sector1",
    "Sector4": "sector4",
    "W1_a1": "w1_a1",
    "W1_a8": "w1_a8",
    "W4_a4": "w4_a4",
    "W4_a5": "w4_a5",
}

TRIAL_COLUMNS = ["trial", "steps", "completed", "surrounded", "trial_epsilon", "rules", "end_step"]


class PursuitModel(CompiledSteps, LearningModel):
    """Predators learning to follow and surround preys (Song et al. 2014, section 5).

    Args:
        algorithm: ``"improved"`` (the paper's sequential Q-learning with knowledge sharing) or
            ``"conventional"`` (independent Q-learners), or an ablation step: see
            :data:`seqq.learners.ALGORITHMS` (default ``"improved"``).
        n_predators: Number of predators (default 20).
        n_preys: Number of preys (default 4).
        width: Arena width (default 10).
        height: Arena height (default 10).
        sensing_radius: Sensing radius of every robot (default 1).
        max_step: Longest predator step (default 1).
        prey_step: Longest prey step (default 1).
        min_distance: No two robots ever come closer (default 0.6).
        n_sectors: Sensing sectors, which is also the number of actions (default 8).
        alpha: Learning rate (default 0.3).
        gamma: Discount factor (default 0.95).
        epsilon: Exploration probability in the first trial (default 0.5).
        epsilon_decay: Factor applied to epsilon after each trial (default 0.95).
        epsilon_min: Epsilon never falls below this (default 0.01).
        reward_approach: Reward for a move nearer the prey sensed (default 0.2).
        reward_away: Reward for a move away from it (default -0.2).
        surround: ``"disc"`` (no free sector, robots as discs, walls block) or ``"hull"``
            (inside the convex hull of the predators within the sensing radius) (default
            ``"disc"``).
        body_radius: Disc radius of a robot for the disc rule and the preys' sensing (default
            None, meaning ``min_distance / 2``).
        frame: ``"egocentric"`` (sectors and actions from the robot's heading, the direction of
            its last move) or ``"world"`` (from the x axis) (default ``"egocentric"``).
        n_trials: Trials in the run (default 50).
        max_trial_steps: A trial that has not caught every prey ends after this many steps
            (default 500).
        share_every: The WSS sharing step runs after every this many trials (default 1).
        impressibility: Share of its table a robot takes from more expert robots (default 0.5).
        expertise: Expertise measure, ``"paper"`` (eq. 12), ``"normal"``, ``"absolute"``,
            ``"positive"`` or ``"negative"`` (default ``"paper"``).
        guide_limit: At most this many predators track or head for one target of K; a
            predator that senses nothing while every target has that many searches at random
            instead (default None: no limit, the paper's rule). Not in the paper: it answers
            the jams of the closing phase (models/pursuit/Readme.md, "Why improved gets
            slower").
        target_ttl: Forget a target of K not seen for this many steps (default None: only the
            other forgetting rules of :mod:`seqq.knowledge` apply).
        closing_step: After the last trial, keep ``running`` True for one more step that moves
            nothing and collects the final row again, then stop (default True). This is what
            keeps ``mesa.batch_run``, which drops the last collected row (mesa#2514), from
            losing the last trial.
        knowledge: A knowledge file (str or os.PathLike) saved by ``model.knowledge.save``, or
            a :class:`~seqq.knowledge.SharedKnowledge` (loaded, or another model's), to
            warm-start the team: the shared rules and each robot's table and expertise carry
            over (docs/knowledge-format.md has the team-size rule). It needs the same
            ``n_sectors``, ``frame`` and kind of table (set by ``algorithm``). A path keeps the
            model picklable for sweeps (default None: a cold start).
        resume: With ``knowledge`` saved at a trial boundary, continue that run exactly: the
            trial counter, random generator and trials table are restored too, and every
            parameter but ``n_trials``, ``closing_step``, ``step_data``, ``engine`` and
            ``seed`` must equal the saved one (see :meth:`from_checkpoint`) (default False).
        engine: ``"fast"`` runs the inner loop of each step compiled
            (:mod:`models.pursuit.fast`); ``"mesa"`` runs it through the agents' Python
            methods, tens of times slower (docs/performance.md). Both give the same run to the
            last bit, and the agents, their attributes, the reporters and the DataCollector are
            the same under both. Under ``"fast"``, :meth:`advance` and :meth:`run_model` run
            whole trials in one call. ``"auto"`` is ``"fast"``, unless a subclass or a patch
            changed one of the Python methods the compiled step stands in for
            (:data:`STEP_METHODS`): then it is ``"mesa"``, so that the change takes effect.
            :attr:`engine` tells which one runs (default ``"auto"``).
        step_data: ``"all"`` keeps one row of the model reporters per step, which
            ``mesa.batch_run`` and :mod:`seqq.experiments.batch` need; ``"last"`` keeps only the
            latest row, so a long run's memory stays bounded (the trials table is always
            complete) (default ``"all"``).
        seed: Integer seed, or None for a random one (default None).

    Raises:
        TypeError: A parameter of the wrong type or an unknown parameter.
        ValueError: A value out of range, or a team that cannot be placed.
    """

    PARAMETERS = PARAMETERS
    MODEL_REPORTERS = MODEL_REPORTERS
    TRIAL_COLUMNS = TRIAL_COLUMNS
    UNSAVED = ("seed", "knowledge", "resume", "engine")

    def __init__(
        self,
        *,
        algorithm: str = "improved",
        n_predators: int = 20,
        n_preys: int = 4,
        width: float = 10.0,
        height: float = 10.0,
        sensing_radius: float = 1.0,
        max_step: float = 1.0,
        prey_step: float = 1.0,
        min_distance: float = 0.6,
        n_sectors: int = 8,
        alpha: float = 0.3,
        gamma: float = 0.95,
        epsilon: float = 0.5,
        epsilon_decay: float = 0.95,
        epsilon_min: float = 0.01,
        reward_approach: float = 0.2,
        reward_away: float = -0.2,
        surround: str = "disc",
        body_radius: float | None = None,
        frame: str = "egocentric",
        n_trials: int = 50,
        max_trial_steps: int = 500,
        share_every: int = 1,
        impressibility: float = 0.5,
        expertise: str = "paper",
        guide_limit: int | None = None,
        target_ttl: int | None = None,
        closing_step: bool = True,
        knowledge: str | os.PathLike[str] | SharedKnowledge | None = None,
        resume: bool = False,
        step_data: str = "all",
        engine: str = "auto",
        seed: int | None = None,
        **kwargs: Any,
    ) -> None:
        super().__init__(**arguments(locals()), **kwargs)
        p = self.params
        for name in (
            "n_predators", "n_preys", "sensing_radius", "max_step", "prey_step",
            "min_distance", "n_sectors", "reward_approach", "reward_away", "surround",
            "algorithm",
        ):  # fmt: skip
            setattr(self, name, p[name])
        self.body_radius = (
            p["min_distance"] / 2.0 if p["body_radius"] is None else p["body_radius"]
        )
        self.egocentric = p["frame"] == "egocentric"
        self.sector_width = 2.0 * math.pi / self.n_sectors
        n = self.n_predators + self.n_preys

        self._fast = None
        loaded = self.build_learning(
            self.n_sectors, self.n_sectors, self.n_predators, target_ttl=p["target_ttl"]
        )
        self._run = loaded.saved.run if loaded is not None and p["resume"] else None

        self.space = ContinuousSpace(
            [[0.0, p["width"]], [0.0, p["height"]]], torus=False, random=self.random, n_agents=n
        )
        self.arena = Arena(
            p["width"],
            p["height"],
            n,
            min_distance=p["min_distance"],
            cell_size=self.sensing_radius,
            layer_from=self.n_predators,
        )
        predator, prey = Predator, Prey
        self._engine = _choose_engine(type(self), p["engine"])
        if self._engine == "fast":
            self._fast = FastEngine(self)
            predator, prey = FastPredator, FastPrey
            #: Which preys are still free in this trial (shared with the fast engine).
            self.free_prey = self._fast.free
        else:
            self.free_prey = [True] * self.n_preys
        self.predators = [predator(self, i) for i in range(self.n_predators)]
        self.preys = [prey(self, self.n_predators + j) for j in range(self.n_preys)]
        self.arena.mirror = self.space.agent_positions

        self._weights_cache: dict[int, tuple[int, list[float]]] = {}
        self.count_sector1 = 0
        self.count_sector4 = 0
        self.before_robots()
        self.start(self.predators)

    @property
    def engine(self) -> str:
        """The engine that runs the steps: ``"fast"`` or ``"mesa"`` (``"auto"`` resolved)."""
        return self._engine

    # -- trials ------------------------------------------------------------------------------
    def _first_trial(self) -> None:
        """Start trial 1, or put back the run that ``resume=True`` continues."""
        run, self._run = self._run, None
        if run is None:
            super()._first_trial()
            return
        for values in zip(*(run.trials[c] for c in TRIAL_COLUMNS), strict=True):
            self.datacollector.add_table_row(
                "trials", dict(zip(TRIAL_COLUMNS, values, strict=True))
            )
        self._resume(run)

    @classmethod
    def check_parameters(cls, p: dict[str, Any]) -> None:
        """The learning's checks, then room in the arena for the team (:func:`_check_room`)."""
        super().check_parameters(p)
        n = p["n_predators"] + p["n_preys"]
        _check_room(n, p["width"], p["height"], p["min_distance"])

    def place(self) -> None:
        """Place every robot at random again; the rules carry over (algorithm.md gap 10)."""
        if self._fast is not None:
            self._fast.replace_arena()
        self._arena.place_randomly(self.rng)
        headings = self.rng.uniform(0.0, 2.0 * math.pi, self.arena.n)
        for robot in (*self.predators, *self.preys):
            robot.heading = float(headings[robot.index]) if self.egocentric else 0.0
        for prey in self.preys:
            prey.surrounded = False
        self.free_prey[:] = [True] * self.n_preys

    def trial_done(self) -> bool:
        """Every prey is surrounded."""
        return self.n_surrounded == self.n_preys

    def trial_row(self) -> dict[str, Any]:
        """The trial's ``surrounded`` column: preys surrounded when it ended."""
        return {"surrounded": self.n_surrounded}

    def _update_surrounded(self) -> None:
        """Mark the preys that the surround rule now holds; they stay caught for the trial."""
        targets = self.knowledge.targets
        for prey in self.preys:
            if prey.surrounded:
                continue
            if self.surround == "disc":
                caught = prey.sense() == (1 << self.n_sectors) - 1
            else:
                caught = self._inside_predator_hull(prey.index)
            if caught:
                prey.surrounded = True
                self.free_prey[prey.number] = False
                targets.forget(prey.index)

    def _inside_predator_hull(self, j: int) -> bool:
        arena = self.arena
        near = [k for k in arena.neighbours(j, self.sensing_radius) if k < self.n_predators]
        return inside_hull(
            arena.x[j], arena.y[j], [arena.x[k] for k in near], [arena.y[k] for k in near]
        )

    # -- stepping ----------------------------------------------------------------------------
    def start_counts(self) -> None:
        """Fill the step-0 reporters from what each predator would sense at placement.

        Sensing here has no side effect (no rule is appended, K stays empty), so the initial
        row shows the searching predators that Figure 4 starts from.
        """
        for p in self.predators:
            key = p.observe()
            self.count_s0 += key == 0
            self.count_searching += key == 0
            self.count_sector1 += bool(key & 1)
            self.count_sector4 += bool(key & 8)

    @property
    def n_uniforms(self) -> int:
        """One uniform number per robot each step: the predators', then the preys'."""
        return self.n_predators + self.n_preys

    def target_area(self) -> tuple[float, float, float]:
        """K's targets lie in the arena; the index's cells are at least the sensing radius."""
        p = self.params
        return (p["width"], p["height"], p["sensing_radius"])

    def before_robots(self) -> None:
        """No approach point round a target of K is taken yet in this step."""
        self.taken: set[tuple[int, int]] = set()

    def after_robots(self) -> None:
        """Count the sectors sensed; the preys flee, the surround rule before and after.

        A prey counts as surrounded before and after the preys' flight (section 5.1).
        """
        states = [p.state for p in self.predators]
        self.count_sector1 = sum(state & 1 for state in states)
        self.count_sector4 = sum(state >> 3 & 1 for state in states)
        self._update_surrounded()
        u = self.uniforms
        for prey in self.preys:
            prey.act(u[prey.index])
        self._update_surrounded()
        self.knowledge.targets.expire(self.steps)

    # -- what the app and the reports read ---------------------------------------------------
    def mode_codes(self, predators: np.ndarray) -> np.ndarray:
        """The mode of each predator of ``predators`` (indices), as an index into ``MODES``.

        On either engine; the compiled one answers from its arrays, without a copy.
        """
        if self._fast is not None:
            return self._fast.modes(predators)
        robots = self.predators
        return np.array([MODES.index(robots[i].mode) for i in predators.tolist()], dtype=int)

    def target_positions(self) -> np.ndarray:
        """``(x, y)`` of every target of K, ``(n, 2)``, in prey order.

        The compiled engine answers from its arrays while they hold the newest:
        ``model.knowledge`` would first bring the whole learning state over (130 ms at 2,000
        predators), and the next step would copy it back.
        """
        if self._learning_in_arrays():
            return self._fast.target_positions()
        targets = self.knowledge.targets.targets
        rows = [(targets[key].x, targets[key].y) for key in sorted(targets)]
        return np.array(rows, dtype=float).reshape(len(rows), 2)

    # -- reporters ---------------------------------------------------------------------------
    @property
    def sector1(self) -> int:
        """Predators that sensed a prey in sector 1 this step (Figure 5a)."""
        return self.count_sector1

    @property
    def sector4(self) -> int:
        """Predators that sensed a prey in sector 4 this step (Figure 5b)."""
        return self.count_sector4

    @property
    def n_surrounded(self) -> int:
        """Preys surrounded in the current trial."""
        if self._fast is not None:
            return self.n_preys - int(np.count_nonzero(self.free_prey))
        return self.n_preys - sum(self.free_prey)

    def _weight(self, sector: int, action: int) -> float:
        """Weight of action ``action`` in the rule "a prey in sector ``sector`` only".

        Both are 1-based, as in the paper; nan when the model has fewer sectors.
        """
        if max(sector, action) > self.n_sectors:
            return math.nan
        key = 1 << (sector - 1)
        cached = self._weights_cache.get(key)
        if cached is None or cached[0] != self.steps:
            if self._learning_in_arrays():
                weights = self._fast.weights(key)
            else:
                weights = self.rule_weights(key)
            cached = self._weights_cache[key] = (self.steps, weights)
        return cached[1][action - 1]

    @property
    def w1_a1(self) -> float:
        """Weight of action 1 in the rule "prey in sector 1 only" (Figure 5a)."""
        return self._weight(1, 1)

    @property
    def w1_a8(self) -> float:
        """Weight of action 8 in the rule "prey in sector 1 only" (Figure 5a)."""
        return self._weight(1, 8)

    @property
    def w4_a4(self) -> float:
        """Weight of action 4 in the rule "prey in sector 4 only" (Figure 5b)."""
        return self._weight(4, 4)

    @property
    def w4_a5(self) -> float:
        """Weight of action 5 in the rule "prey in sector 4 only" (Figure 5b)."""
        return self._weight(4, 5)

    # -- saving and resuming -----------------------------------------------------------------
    @classmethod
    def from_checkpoint(cls, path: str | os.PathLike[str], **overrides: Any) -> PursuitModel:
        """Continue the run saved in ``path`` at a trial boundary, exactly.

        The model takes the saved parameters, then ``overrides`` (typically a larger
        ``n_trials``; only ``n_trials``, ``closing_step``, ``step_data`` and ``engine`` may
        change).

        Raises:
            KnowledgeFileError: A file that cannot be read.
            ValueError: A file not saved at a trial boundary, or a changed parameter.
        """
        saved = SharedKnowledge.load(path).saved
        return cls(**{**saved.params, **overrides, "knowledge": path, "resume": True})

    @property
    def at_trial_boundary(self) -> bool:
        """A trial has just ended and the next has not started: a save can resume from here."""
        return self.trial >= 1 and self.trials_done == self.trial

    def read_knowledge(self, n_state_bits: int, n_actions: int) -> SharedKnowledge | None:
        """Read ``knowledge=`` and check it against the parameters, before anything is built."""
        p = self.params
        given = p["knowledge"]
        if given is None:
            if p["resume"]:
                raise ValueError(
                    "resume=True needs knowledge= a file saved at a trial boundary, "
                    "actual value of knowledge: None"
                )
            return None
        algorithm = p["algorithm"]
        task = persist.model_classes(type(self), LearningModel)
        loaded = persist.read_knowledge(given, algorithm, ALGORITHMS[algorithm]["table"], task)
        saved = loaded.saved
        source = saved.source
        persist.require_same(
            source,
            {**saved.params, "n_sectors": loaded.rules.n_sectors},
            p,
            WARM_SAME,
            "the state keys and actions depend on it",
        )
        if p["resume"]:
            self._check_resume(p, saved)
        return loaded

    @staticmethod
    def _check_resume(p: dict[str, Any], saved: knowledge_file.SavedKnowledge) -> None:
        run = saved.run
        source = saved.source
        if run is None:
            raise ValueError(
                f"knowledge {source!r} was not saved at a trial boundary, so resume=True "
                "cannot continue it; it can still warm-start a team (resume=False)"
            )
        names = [name for name in PARAMETERS if name not in RESUME_FREE]
        persist.require_same(
            source,
            saved.params,
            p,
            names,
            "a run resumes only with the parameters it was saved with "
            f"(only {', '.join(RESUME_FREE[3:])} may change)",
        )
        if p["n_trials"] <= run.trial:
            raise ValueError(
                f"n_trials must be greater than the {run.trial} trials already run in "
                f"{source!r} to resume, actual value: {p['n_trials']}"
            )
        if sorted(run.trials) != sorted(TRIAL_COLUMNS):
            raise ValueError(
                f"knowledge {source!r}: run.trials must have the columns "
                f"{', '.join(TRIAL_COLUMNS)}, actual columns: {', '.join(run.trials)}"
            )
        n = p["n_predators"] + p["n_preys"]
        task = run.task
        missing = [name for name in _TASK_STATE if name not in task]
        if missing:
            raise ValueError(f"knowledge {source!r}: field run.{missing[0]} is missing")
        sizes = {
            f"run.{name}": (len(task[name]), p["n_preys"] if flags else n)
            for name, flags in _TASK_STATE.items()
        }
        sizes["robots"] = (len(saved.robots), p["n_predators"])
        for name, (got, want) in sizes.items():
            if got != want:
                raise ValueError(
                    f"knowledge {source!r}: {name} has {got} entries, this model needs {want}"
                )
        for name, flags in _TASK_STATE.items():
            for i, v in enumerate(task[name]):
                if not isinstance(v, int | float) or isinstance(v, bool) != flags:
                    allowed = "true or false" if flags else "a number"
                    raise ValueError(
                        f"knowledge {source!r}: run.{name}[{i}] must be {allowed}, "
                        f"actual value: {v!r}"
                    )
        inside = all(
            0.0 <= x <= p["width"] and 0.0 <= y <= p["height"]
            for x, y in zip(task["x"], task["y"], strict=True)
        )
        if not inside:
            raise ValueError(
                f"knowledge {source!r}: run.x and run.y must lie in the arena "
                f"[0, {p['width']:g}] x [0, {p['height']:g}]"
            )

    def run_state(self) -> knowledge_file.RunState | None:
        """The state a resumed run needs, at a trial boundary; None elsewhere."""
        if not self.at_trial_boundary:
            return None
        trials = self.datacollector.tables["trials"]
        version, internal, gauss = self.random.getstate()
        return knowledge_file.RunState(
            trial=self.trial,
            trial_step=self.trial_step,
            trials_done=self.trials_done,
            trials_completed=self.trials_completed,
            last_trial_steps=self.last_trial_steps,
            steps=int(trials["end_step"][-1]),
            epsilon=float(self.learner.epsilon),
            counts={name: int(getattr(self, f"count_{name}")) for name in _COUNTS},
            rng=self.rng.bit_generator.state,
            random=[version, list(internal), gauss],
            trials={c: [_plain(v) for v in trials[c]] for c in TRIAL_COLUMNS},
            task={
                "x": [float(v) for v in self.arena.x],
                "y": [float(v) for v in self.arena.y],
                "heading": [float(r.heading) for r in (*self.predators, *self.preys)],
                "surrounded": [bool(prey.surrounded) for prey in self.preys],
            },
        )

    def _resume(self, run: knowledge_file.RunState) -> None:
        """Put the model where ``run`` stood, at the end of trial ``run.trial``."""
        arena = self.arena
        task = run.task
        arena.clear()
        for i in range(arena.n):
            arena.set_position(i, task["x"][i], task["y"][i])
        if arena.n > 1 and arena.min_pair_distance() < arena.min_distance - 1e-9:
            raise ValueError(
                f"knowledge file: run.x and run.y put two robots closer than min_distance "
                f"{arena.min_distance}"
            )
        for robot in (*self.predators, *self.preys):
            robot.heading = task["heading"][robot.index]
        for prey, caught in zip(self.preys, task["surrounded"], strict=True):
            prey.surrounded = caught
        self.free_prey[:] = [not caught for caught in task["surrounded"]]
        self.trial = run.trial
        self.trial_step = run.trial_step
        self.trials_done = run.trials_done
        self.trials_completed = run.trials_completed
        self.last_trial_steps = run.last_trial_steps
        count_steps(self, run.steps - self.steps)
        self._trial_over = True
        self.learner.epsilon = run.epsilon
        for name in _COUNTS:
            setattr(self, f"count_{name}", run.counts.get(name, 0))
        self.rng.bit_generator.state = run.rng
        if run.random is not None:
            self.random.setstate((run.random[0], tuple(run.random[1]), run.random[2]))

    # -- pickling ----------------------------------------------------------------------------
    def __setstate__(self, state: dict) -> None:
        """Re-link Mesa's position view after unpickling (it would otherwise read stale data)."""
        self.__dict__.update(state)
        self._arena.mirror = relink_positions(self.space)
        if self._fast is not None:
            self._fast.pos = position_array(self.space)


def _check_room(n: int, width: float, height: float, min_distance: float) -> None:
    """Refuse a team that random placement could fail to place in some later trial.

    Placement draws every robot at random until it keeps ``min_distance`` from the others
    (:meth:`seqq.arena.Arena.place_randomly`). At the jamming bound it always fails; at three
    quarters of it, it failed for 1 to 4% of seeds in small arenas; at half of it, for none in
    600 tries, as the room left for each new robot is then large. A team above half the bound
    is refused here, at build time, instead of failing a later trial (and a sweep's run).
    """
    reliable = max_random_packing(width, height, min_distance) // 2
    if n > reliable:
        raise ValueError(
            f"cannot place {n} robots at min_distance {min_distance} in a {width:g} x "
            f"{height:g} arena in every trial: n_predators + n_preys must be at most "
            f"{reliable} (half of what random placement can ever fit), actual value: {n}; "
            "lower min_distance or the team sizes, or enlarge the arena"
        )


#: The per-step counters that the first row of a resumed run shows again.
_COUNTS = ("s0", "searching", "sector1", "sector4")
#: What a saved run keeps of the task itself (RunState.task), each entry a number per robot
#: or (True) a flag per prey: every robot's place and heading, and which preys are surrounded.
_TASK_STATE = {"x": False, "y": False, "heading": False, "surrounded": True}


#: The Python methods whose work ``engine="fast"`` does compiled (:mod:`models.pursuit.kernel`): a
#: subclass or a patch that changes one of them runs on the Mesa engine under ``"auto"``.
STEP_METHODS: dict[type, tuple[str, ...]] = {
    CompiledSteps: ("play",),
    PursuitModel: (
        "before_robots",
        "after_robots",
        "_update_surrounded",
        "_inside_predator_hull",
    ),
    Predator: (
        "_sense", "_act", "_learn", "_go", "observe", "sight", "tracked", "arrived", "where",
        "head_for", "perform", "_keep_scan", "reward",
    ),
    Prey: ("sense", "act", "_go"),
}  # fmt: skip
_ORIGINAL_STEP = {(cls, name): getattr(cls, name) for cls, names in STEP_METHODS.items()
                  for name in names}  # fmt: skip


def changed_step_methods(model_class: type[PursuitModel]) -> list[str]:
    """The methods of :data:`STEP_METHODS` that ``model_class`` overrides or a patch replaced."""
    changed = []
    for (cls, name), original in _ORIGINAL_STEP.items():
        owner = model_class if cls in (PursuitModel, CompiledSteps) else cls
        if getattr(owner, name) is not original:
            changed.append(f"{owner.__name__}.{name}")
    return changed


def _choose_engine(model_class: type[PursuitModel], engine: str) -> str:
    """The engine ``engine`` stands for in a model of class ``model_class``."""
    if engine == "mesa":
        return engine
    changed = changed_step_methods(model_class)
    if not changed:
        return "fast"
    if engine == "auto":
        return "mesa"
    raise ValueError(
        "engine='fast' runs the step compiled and would skip the change to "
        f"{', '.join(changed)}; use engine='mesa' or 'auto' (which then runs the Python methods)"
    )


def _plain(value: Any) -> Any:
    """A numpy scalar as the Python value (for JSON)."""
    return value.item() if hasattr(value, "item") else value
