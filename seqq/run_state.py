"""Where a run stood at a trial boundary: what an exact resume needs.

:class:`RunState` holds the toolkit's fields (the trial counters, epsilon, the generators,
the trials table) and, in :attr:`RunState.task`, the model's own (pursuit's: where every robot
stood and which preys were surrounded). A knowledge file writes it as its ``run`` object
(:mod:`seqq.knowledge_file`, docs/knowledge-format.md).
"""

from __future__ import annotations

import inspect
import warnings
from dataclasses import dataclass, field, fields
from typing import Any

__all__ = ["RUN_FIELDS", "RunState"]


@dataclass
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
    task: dict[str, list[Any]] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.task = dict(self.task)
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


#: The fields of every run state, in the order a file writes them; a model's own fields
#: (:attr:`RunState.task`) come after ``epsilon``.
RUN_FIELDS = tuple(f.name for f in fields(RunState) if f.name != "task")
_generated_init = RunState.__init__


def _init(self: RunState, *args: Any, **kwargs: Any) -> None:
    """The dataclass's ``__init__``; pursuit's old keywords (``x=`` ...) go to ``task``."""
    moved = {k: kwargs.pop(k) for k in _MOVED_TO_TASK if k in kwargs}
    if moved:
        _warn_moved(next(iter(moved)))
        kwargs["task"] = {**kwargs.get("task", {}), **moved}
    _generated_init(self, *args, **kwargs)


_init.__signature__ = inspect.signature(_generated_init)  # type: ignore[attr-defined]
RunState.__init__ = _init  # type: ignore[method-assign]


#: Pursuit's fields, which were RunState's own until the task's state moved to ``task``.
_MOVED_TO_TASK = ("x", "y", "heading", "surrounded")


def _warn_moved(name: str) -> None:
    warnings.warn(
        f"RunState.{name} is deprecated and will be removed in the next release; it is the "
        f"task's state now: use RunState.task[{name!r}]",
        DeprecationWarning,
        stacklevel=3,
    )
