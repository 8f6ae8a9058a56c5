"""Where a run stood at a trial boundary: what an exact resume needs.

:class:`RunState` holds the toolkit's fields (the trial counters, epsilon, the generators,
the trials table) and, in :attr:`RunState.task`, the model's own (pursuit's: where every robot
stood and which preys were surrounded). A knowledge file writes it as its ``run`` object
(:mod:`seqq.knowledge_file`, docs/knowledge-format.md).
"""

from __future__ import annotations

import warnings
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

__all__ = ["RUN_FIELDS", "RunState"]

#: The fields of every run state, in the order a file writes them; a model's own fields
#: (:attr:`RunState.task`) come after ``epsilon``.
RUN_FIELDS = (
    "trial", "trial_step", "trials_done", "trials_completed", "last_trial_steps", "steps",
    "epsilon", "counts", "rng", "random", "trials",
)  # fmt: skip


@dataclass(init=False)
class RunState:
    """Where a run stood at a trial boundary: what it takes to continue it exactly.

    The fields are the toolkit's; what the task itself must restore (where its robots stood,
    which of its targets were done) is the model's, in :attr:`task`, which the model checks
    when it resumes.

    Attributes:
        trial: The trial just finished (1-based); the next step starts trial ``trial + 1``.
        trial_step: Steps of the finished trial.
        trials_done: Trials finished (equals ``trial`` at a boundary).
        trials_completed: Trials that completed the task.
        last_trial_steps: Steps of the last finished trial.
        steps: The model's step counter at the end of that trial.
        epsilon: Exploration probability of the next trial.
        counts: The per-step counters of the last step, by name.
        rng: ``numpy`` bit generator state (``Generator.bit_generator.state``).
        random: The state of the model's :class:`random.Random` (``getstate()``), or None.
        trials: The trials table so far, column -> values.
        task: The model's own state, name -> a list of JSON values (pursuit's: every robot's
            ``x``, ``y`` and ``heading``, and each prey's ``surrounded``).
    """

    trial: int
    trial_step: int
    trials_done: int
    trials_completed: int
    last_trial_steps: int
    steps: int
    epsilon: float
    counts: dict[str, int]
    rng: dict[str, Any]
    random: list[Any] | None
    trials: dict[str, list[Any]]
    task: dict[str, list[Any]]

    def __init__(
        self,
        trial: int,
        trial_step: int,
        trials_done: int,
        trials_completed: int,
        last_trial_steps: int,
        steps: int,
        epsilon: float,
        counts: dict[str, int],
        rng: dict[str, Any],
        random: list[Any] | None,
        trials: dict[str, list[Any]],
        task: Mapping[str, list[Any]] | None = None,
        **moved: list[Any],
    ) -> None:
        self.trial, self.trial_step, self.trials_done = trial, trial_step, trials_done
        self.trials_completed, self.last_trial_steps, self.steps = (
            trials_completed,
            last_trial_steps,
            steps,
        )
        self.epsilon, self.counts, self.rng, self.random = epsilon, counts, rng, random
        self.trials = trials
        self.task = dict(task or {})
        unknown = [k for k in moved if k not in _MOVED_TO_TASK]
        if unknown:
            raise TypeError(f"RunState() got an unexpected keyword argument {unknown[0]!r}")
        if moved:
            _warn_moved(next(iter(moved)))
            self.task.update(moved)
        clash = [k for k in self.task if k in RUN_FIELDS or k == "task"]
        if clash:
            raise ValueError(
                f"RunState.task may not use the name {clash[0]!r}, a field of every run state"
            )

    def __getattr__(self, name: str) -> Any:
        task = self.__dict__.get("task")
        if name in _MOVED_TO_TASK and task is not None and name in task:
            _warn_moved(name)
            return task[name]
        raise AttributeError(f"{type(self).__name__!r} object has no attribute {name!r}")


#: Pursuit's fields, which were RunState's own until the task's state moved to ``task``.
_MOVED_TO_TASK = ("x", "y", "heading", "surrounded")


def _warn_moved(name: str) -> None:
    warnings.warn(
        f"RunState.{name} is deprecated and will be removed in the next release; it is the "
        f"task's state now: use RunState.task[{name!r}]",
        DeprecationWarning,
        stacklevel=3,
    )
