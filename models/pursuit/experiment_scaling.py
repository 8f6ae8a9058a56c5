"""Team size without the cut-off: ``seqq reproduce --experiment scaling``.

The team-size section of the paper's report (``seqq reproduce --all``) runs 5 to 40 predators
with trials of at most 1,000 steps, which would cut off most of conventional's trials at 80
and 160 predators. This
experiment runs the same question with trials long enough that every variant completes
nearly all of them at every team size (``batch/scaling-long.toml``), and improved with
``guide_limit`` 8 at every size (``batch/scaling-long-guide.toml``, on the same seeds). Its
verdict is read from Kaplan-Meier medians (:mod:`models.pursuit.scaling`); the table beside
the figure shows each cell's completion, so a reader sees that no median is near the limit.
Its runs and report need about 360 CPU seconds, about 4 minutes of two free cores
(docs/performance.md has the measurement).
"""

from __future__ import annotations

from collections.abc import Mapping

import pandas as pd

from models.pursuit.scaling import GUIDED, SWEEP, figure_scaling, scaling_claim, scaling_table
from seqq.experiments.experiment import Experiment, Figure, Quick
from seqq.experiments.report import Sweep

__all__ = ["EXPERIMENT", "cells", "claims"]

#: The columns of the report's table, in order.
COLUMNS = [
    "series", "n_predators", "side", "variant", "runs", "completion", "km_median", "km_low",
    "km_high", "km_ratio_to_conventional", "km_ratio_low", "km_ratio_high", "km_ratio_below",
    "censored_ratio",
]  # fmt: skip


def cells(sweeps: Mapping[str, Sweep]) -> pd.DataFrame:
    """The report's table: every cell's completion and Kaplan-Meier median (inf: beyond)."""
    return scaling_table(sweeps)[COLUMNS]


def claims(sweeps: Mapping[str, Sweep]) -> pd.DataFrame:
    """The team-size verdicts, one per variant compared with conventional."""
    return pd.DataFrame(scaling_claim(sweeps))


EXPERIMENT = Experiment(
    name="scaling",
    title="Team size without the cut-off: does the improved algorithm's advantage grow?",
    model="models.pursuit:PursuitModel",
    sweeps={SWEEP: "scaling-long.toml", GUIDED: "scaling-long-guide.toml"},
    quick=Quick(replicates=3, n_trials=2, max_trial_steps=300),
    trial_end="every prey is surrounded",
    baseline="conventional",
    claims=claims,
    claims_title="Team size",
    figures=(
        Figure(
            "Team size",
            "Team size, the abstract's motivation, with trials long enough to finish. Top: 5 "
            "to 160 predators (preys 1:5) at the paper's density, in an arena of side "
            "10 sqrt(n / 20); bottom: the paper's 20 predators at other densities. The "
            "Kaplan-Meier median execution time of each cell's trials (95% bootstrap "
            "interval over its runs), the share of trials completed (dotted: 90%), and each "
            "variant's ratio of medians to conventional's. The table gives every cell: "
            "`km_median` is inf where fewer than half of the trials completed (the median is "
            "beyond the limit), and the ratio is then unknown, or below `km_ratio_below` when "
            "only conventional's median is beyond the limit; `censored_ratio` is the ratio of "
            "the medians of the per-run means that count a cut-off trial at the limit, the "
            "statistic the verdict no longer uses (numbers in `tables/scaling.csv`).",
            figure_scaling,
            numbers=cells,
        ),
    ),
)
