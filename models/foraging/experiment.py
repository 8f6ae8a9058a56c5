"""The foraging experiment: does the knowledge base help here too?

``seqq reproduce --experiment foraging`` runs ``batch/foraging.toml`` (the five algorithms of
the ablation, 30 paired replicates of 20 trials) into ``results/foraging`` and builds its
report with the same code as the paper's; :data:`EXPERIMENT` declares its figures (execution
time, the learning curve and completion, the model's reporters over a trial's steps) and its
verdicts (:func:`claims`), computed from the data.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import pandas as pd

from seqq.experiments.experiment import Experiment, Figure, Quick, Table
from seqq.experiments.figures import (
    declared_reporters,
    figure_execution,
    figure_learning,
    figure_reporters,
)
from seqq.experiments.report import Sweep, verdicts

__all__ = ["EXPERIMENT", "claims"]

SWEEP = "foraging"


def claims(sweeps: Mapping[str, Sweep]) -> pd.DataFrame:
    """The ablation's questions, each answered from the data.

    Per pair of algorithms: the ratio of the median (over replicates) of the mean steps per
    trial with its bootstrap 95% interval, the Mann-Whitney p, each side's completion rate and
    the answer (:func:`seqq.experiments.report.verdicts`). The step limit censors the slower
    algorithms' trials, so a ratio below 1 understates their difference.
    """
    sweep = sweeps[SWEEP]
    rows = verdicts(sweep, EXPERIMENT.comparisons)
    completion = sweep.per_run.groupby("algorithm")["completion"].mean()
    rows.insert(7, "completion_variant", rows["variant"].map(completion))
    rows.insert(8, "completion_reference", rows["reference"].map(completion))
    return rows


def _execution(sweeps: Mapping[str, Sweep], out: Path) -> list[str]:
    return [figure_execution(out, sweeps[SWEEP], "fig_execution.png", "Execution time")]


def _learning(sweeps: Mapping[str, Sweep], out: Path) -> list[str]:
    return [figure_learning(out, sweeps[SWEEP])]


def _reporters(sweeps: Mapping[str, Sweep], out: Path) -> list[str]:
    names = declared_reporters(sweeps[SWEEP], EXPERIMENT.curves)
    path = figure_reporters(out, sweeps[SWEEP], names)
    return [path] if path else []


EXPERIMENT = Experiment(
    name="foraging",
    title="Foraging: does the knowledge base help here too?",
    model="models.foraging:ForagingModel",
    sweeps={SWEEP: "foraging.toml"},
    quick=Quick(replicates=3, n_trials=3, max_trial_steps=150),
    trial_end="every unit of food is home",
    baseline="conventional",
    curves=("Searching", "Targets"),
    trial_means=("delivered",),
    tables=(Table("execution", (SWEEP,), "execution summaries", "Execution time per replicate:"),),
    claims=claims,
    claims_title="Verdicts",
    figures=(
        Figure(
            "Execution time",
            "Mean steps per trial of each replicate, per algorithm (box and strip). A trial "
            "that reaches the step limit counts at the limit.",
            _execution,
            table="execution",
        ),
        Figure(
            "Learning curve",
            "(a) Steps per trial, mean over the replicates with a 95% band; the dotted line is "
            "the step limit. (b) The share of trials completed.",
            _learning,
        ),
        Figure(
            "Reporters",
            "The model's reporters (robots carrying food, units delivered, food left in the "
            "patches), the searching robots and the targets known in K, by step of the first "
            "and of the last trial: mean over the runs with a 95% band, drawn while at least "
            "half the runs are still in that trial.",
            _reporters,
        ),
    ),
)
