"""A tiny Mesa model for the tests of seqq.experiments.batch and seqq.experiments.sweepfile.

Each step draws one number from ``self.rng``; a draw below ``rate`` ends the current
trial, and the model stops after ``n_trials`` trials. It collects the Mesa way: model
reporters, one agent reporter and a ``trials`` table.
"""

from __future__ import annotations

import os
import time
from typing import ClassVar

import mesa

from seqq.params import Param, check_values

CRASH_ENV = "SEQQ_TOY_CRASH"
"""``crash_at`` kills the process only when this environment variable is ``"1"``."""


class ToyAgent(mesa.Agent):
    """An agent that holds the sum of its own draws."""

    def __init__(self, model: ToyModel) -> None:
        super().__init__(model)
        self.value = 0.0

    def step(self) -> None:
        self.value += float(self.model.rng.random())


class ToyModel(mesa.Model):
    """Trials that each end with probability ``rate`` per step.

    Args:
        rate: Chance that a step ends the current trial.
        n_trials: Trials before the model stops running.
        n_agents: Agents, each with an agent reporter ``value``.
        label: A string parameter, only recorded.
        fail_at: Raise a RuntimeError in the step that reaches this step, or None.
        crash_at: Kill the process (``os._exit``) at this step when the environment
            variable ``SEQQ_TOY_CRASH`` is ``"1"``, or None.
        sleep: Seconds to sleep in every step, to make runs slow.
        seed: The seed of ``self.rng``.
    """

    PARAMETERS: ClassVar[dict[str, Param]] = {
        "rate": Param("rate", float, 0.5, "chance that a step ends a trial", low=0, high=1),
        "n_trials": Param("n_trials", int, 3, "trials before the model stops", low=1),
        "n_agents": Param("n_agents", int, 2, "agents", low=0),
        "label": Param("label", str, "a", "a recorded label", choices=("a", "b")),
        "fail_at": Param("fail_at", int, None, "raise at this step", low=1, allow_none=True),
        "crash_at": Param("crash_at", int, None, "kill the process here", low=1, allow_none=True),
        "sleep": Param("sleep", float, 0.0, "seconds of sleep per step", low=0),
    }

    def __init__(
        self,
        rate: float = 0.5,
        n_trials: int = 3,
        n_agents: int = 2,
        label: str = "a",
        fail_at: int | None = None,
        crash_at: int | None = None,
        sleep: float = 0.0,
        *,
        seed: int | None = None,
    ) -> None:
        super().__init__(rng=seed)
        values = check_values(
            self.PARAMETERS,
            {
                "rate": rate,
                "n_trials": n_trials,
                "n_agents": n_agents,
                "label": label,
                "fail_at": fail_at,
                "crash_at": crash_at,
                "sleep": sleep,
            },
        )
        for name, value in values.items():
            setattr(self, name, value)
        self.trial = 0
        self.trial_steps = 0
        self.last_draw = -1.0
        ToyAgent.create_agents(self, self.n_agents)
        self.datacollector = mesa.DataCollector(
            model_reporters={"trial": "trial", "draw": "last_draw"},
            agent_reporters={"value": "value"},
            tables={"trials": ["trial", "length", "end_step"]},
        )
        self.datacollector.collect(self)

    def step(self) -> None:
        """Draw once; end the trial on a draw below ``rate``."""
        if self.fail_at is not None and self.steps >= self.fail_at:
            raise RuntimeError(f"toy failure at step {self.steps}")
        crash = self.crash_at is not None and self.steps >= self.crash_at
        if crash and os.environ.get(CRASH_ENV) == "1":
            os._exit(3)
        if self.sleep:
            time.sleep(self.sleep)
        self.agents.do("step")
        self.last_draw = float(self.rng.random())
        self.trial_steps += 1
        if self.last_draw < self.rate:
            self.datacollector.add_table_row(
                "trials",
                {"trial": self.trial, "length": self.trial_steps, "end_step": self.steps},
            )
            self.trial += 1
            self.trial_steps = 0
            if self.trial >= self.n_trials:
                self.running = False
        self.datacollector.collect(self)
