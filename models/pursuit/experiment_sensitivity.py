"""Which parameters matter: ``seqq reproduce --experiment sensitivity``.

``batch/sensitivity.toml`` runs the improved algorithm with the paper's task (20 predators,
4 preys, 10 x 10, the disc rule) over a Sobol' design (Saltelli's sampling, through SALib) of
seven parameters: the learning rate alpha, the discount gamma, epsilon and its decay, the
sensing radius, and two options that are not in the paper, ``guide_limit`` and
``target_ttl``. The report gives each parameter's first-order and total Sobol' indices of
improved's execution time and completion, with their 95% intervals, a figure, and a sentence
per output on what dominates, computed from the indices
(:func:`seqq.experiments.sensitivity.dominance`).

Each point runs twice (two seeds), so the report also gives the seeds' share of the variance.
It needs SALib (``pip install 'seqq[sensitivity]'``). Its runs and report need about 480 CPU
seconds, about 6 minutes of two cores (its budget: 20; docs/performance.md has the
measurement); ``--quick`` a few seconds.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import pandas as pd

from seqq.experiments.experiment import Experiment, Figure, Quick
from seqq.experiments.report import Sweep
from seqq.experiments.sensitivity import (
    OUTPUTS,
    design_of,
    dominance,
    figure_sobol,
    noise_share,
    sobol_table,
)

__all__ = ["EXPERIMENT", "claims", "draw_indices", "indices"]

SWEEP = "sensitivity"
SUBJECT = "improved's "


def indices(sweeps: Mapping[str, Sweep]) -> pd.DataFrame:
    """The Sobol' indices of the sweep (``tables/sobol.csv``), kept with the sweep."""
    sweep = sweeps[SWEEP]
    if "sobol" not in sweep._reduced:
        sweep._reduced["sobol"] = sobol_table(sweep)
    return sweep._reduced["sobol"]


def draw_indices(sweeps: Mapping[str, Sweep], out: Path) -> list[str]:
    """The figure of the indices; also writes ``tables/sobol.csv``."""
    table = indices(sweeps)
    (out / "tables").mkdir(exist_ok=True)
    table.to_csv(out / "tables" / "sobol.csv", index=False)
    design = design_of(sweeps[SWEEP])
    title = (
        f"Sobol' indices of the improved algorithm ({len(design['points'])} design points, "
        f"N = {design['samples']}; {len(sweeps[SWEEP].per_run)} runs)"
    )
    return [figure_sobol(table, out / "figures" / "sobol_indices.png", title)]


def claims(sweeps: Mapping[str, Sweep]) -> pd.DataFrame:
    """One row per output: the indices measured and the sentence on what dominates."""
    sweep = sweeps[SWEEP]
    table = indices(sweeps)
    limit = sweep.max_trial_steps
    rows = []
    for output, label in OUTPUTS.items():
        part = table[table["output"] == label].sort_values("ST", ascending=False)
        measured = "; ".join(
            f"{r.parameter}: S1 {r.S1:.2f} [{r.S1_low:.2f}, {r.S1_high:.2f}], ST {r.ST:.2f} "
            f"[{r.ST_low:.2f}, {r.ST_high:.2f}]"
            for r in part.itertuples()
        )
        noise = noise_share(sweep, output)
        if noise == noise:  # not nan
            measured += f"; the seeds' noise is {noise:.0%} of the variance over the design"
        what = (
            f"mean steps per trial (a trial cut off at {limit} steps counts at the limit)"
            if output == "exec_mean"
            else "share of trials completed"
        )
        rows.append(
            {
                "claim": f"(beyond the paper) which parameters matter for improved's {label}: "
                f"{what}, first-order (S1) and total (ST) Sobol' indices with 95% intervals",
                "surround": str(sweep.parameter("surround")),
                "measured": measured,
                "verdict": dominance(table, label, SUBJECT, noise),
            }
        )
    return pd.DataFrame(rows)


EXPERIMENT = Experiment(
    name="sensitivity",
    title="Which parameters matter: Sobol' indices of the improved algorithm",
    model="models.pursuit:PursuitModel",
    sweeps={SWEEP: "sensitivity.toml"},
    quick=Quick(replicates=2, n_trials=3, max_trial_steps=100, samples=4),
    trial_end="every prey is surrounded",
    baseline="improved",
    claims=claims,
    claims_title="What dominates",
    figures=(
        Figure(
            "Sobol' indices",
            "First-order (S1: the share of the output's variance a parameter explains alone) "
            "and total (ST: with every interaction it takes part in) Sobol' indices of the "
            "improved algorithm's mean execution time per trial and share of trials "
            "completed, over the ranges of `batch/sensitivity.toml`, with SALib's 95% "
            "bootstrap intervals (numbers in `tables/sobol.csv`). Each design point's output "
            "is the mean of its replicates. A parameter whose total index's interval reaches "
            "below the dotted line (0.05) can be set anywhere in its range without changing "
            "the output much.",
            draw_indices,
            numbers=indices,
        ),
    ),
)
