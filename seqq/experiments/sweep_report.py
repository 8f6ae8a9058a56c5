"""The report of one sweep of any model that compares algorithms: ``seqq report SWEEP_DIR``.

It serves every model built on :mod:`seqq.toolkit` (and the pursuit model's sweeps): it reads
the sweep folder's ``trials`` and per-step tables and writes, into the folder,

- ``figures/fig_execution.png``: each replicate's mean steps per trial, per algorithm;
- ``figures/fig_learning.png``: steps and completion per trial, mean and 95% band;
- ``figures/fig_reporters.png``: the model's own reporters (the ones its class declares in
  ``MODEL_REPORTERS``), with ``Searching`` and ``Targets``, over the steps of the first and
  the last trial: the curves the experiment is about (a point is drawn while at least half
  the runs are still in that trial);
- ``tables/execution.csv`` and ``tables/verdicts.csv``;
- ``report.md`` and ``report.html``.

Every number comes from the data. The verdicts compare each algorithm with the baseline
(``conventional``) and each ablation step with the one before it, by the ratio of median
execution times (a bootstrap 95% interval) and a Mann-Whitney U test.
"""

from __future__ import annotations

import importlib
import math
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from seqq.experiments.report import (
    ALPHA,
    COLORS,
    LABELS,
    Sweep,
    _html,
    _matrix,
    _md_table,
    _plt,
    _read_sweep,
    _save,
    execution_table,
    figure_ablation,
    trial_curves,
)
from seqq.experiments.stats import bootstrap_median_ratio, mann_whitney, mean_band

__all__ = ["build_sweep_report", "verdicts"]

#: Reporters of every toolkit model that say how the run is going, not what the task does.
_BOOKKEEPING = {"Trial", "TrialStep", "TrialsDone", "TrialsCompleted", "Epsilon", "Rules"}
_EXECUTION_COLUMNS = [
    "algorithm", "replicates", "median", "q1", "q3", "mean", "completion",
    "ratio_to_conventional", "ratio_low", "ratio_high", "mwu_p",
]  # fmt: skip
#: The pairs the verdicts compare, when the sweep has both: (variant, reference, question).
PAIRS = (
    ("improved", "conventional", "Is the improved algorithm faster than conventional?"),
    ("shared_table", "conventional", "Does one shared table help?"),
    ("shared_kb", "shared_table", "Does the knowledge base K help (on a shared table)?"),
    ("shared_kb_wss", "shared_kb", "Does weighted strategy sharing add to K?"),
    ("improved", "shared_kb_wss", "Does the sequential order add to K and WSS?"),
)


def _declared_reporters(sweep: Sweep) -> list[str]:
    """The model's own reporters: its class's ``MODEL_REPORTERS``, else the non-bookkeeping."""
    names: list[str] = []
    spec = sweep.definition.get("model", "")
    module, _, name = str(spec).partition(":")
    try:
        names = list(getattr(importlib.import_module(module), name).MODEL_REPORTERS)
    except (ImportError, AttributeError, TypeError, ValueError):
        names = []
    columns = [c for c in sweep.steps.columns if c[:1].isupper() and c not in _BOOKKEEPING]
    chosen = [c for c in names if c in sweep.steps.columns] or columns
    return [*chosen, *(c for c in ("Searching", "Targets") if c in columns and c not in chosen)]


def verdicts(sweep: Sweep) -> pd.DataFrame:
    """One row per comparison of :data:`PAIRS` the sweep allows: ratio, interval, p, answer."""
    per_run = sweep.per_run
    algorithms = set(sweep.algorithms())
    rows = []
    for variant, reference, question in PAIRS:
        if variant not in algorithms or reference not in algorithms:
            continue
        a = per_run.loc[per_run["algorithm"] == variant, "exec_mean"].to_numpy()
        b = per_run.loc[per_run["algorithm"] == reference, "exec_mean"].to_numpy()
        ratio, low, high = bootstrap_median_ratio(a, b)
        _, p = mann_whitney(a, b)
        significant = not math.isnan(p) and p < ALPHA
        if high < 1.0 and significant:
            answer = f"yes: {1.0 - ratio:.0%} fewer steps"
        elif low > 1.0 and significant:
            answer = f"no: {ratio - 1.0:.0%} more steps"
        else:
            answer = "no measurable difference"
        rows.append(
            {
                "question": question,
                "variant": variant,
                "reference": reference,
                "ratio_of_medians": ratio,
                "ratio_low": low,
                "ratio_high": high,
                "mwu_p": p,
                "answer": answer,
            }
        )
    return pd.DataFrame(rows)


def _figure_learning(out: Path, sweep: Sweep) -> str:
    plt = _plt()
    fig, (a, b) = plt.subplots(1, 2, figsize=(12, 4.2))
    trial_curves(sweep, [(a, "steps", (0, sweep.max_trial_steps)), (b, "completed", (0.0, 1.0))])
    a.axhline(sweep.max_trial_steps, color="grey", linestyle=":", label="step limit (censored)")
    a.set_ylabel("execution time (steps)")
    a.set_title("(a) learning curve")
    b.set_ylabel("share of trials completed")
    b.set_title("(b) completion")
    for ax in (a, b):
        ax.set_xlabel("trial")
        ax.legend(fontsize=8)
        ax.grid(alpha=0.3)
    return _save(fig, out / "figures" / "fig_learning.png")


def _figure_reporters(out: Path, sweep: Sweep, names: list[str]) -> str | None:
    steps = sweep.steps
    if not names or "Trial" not in steps.columns or "TrialStep" not in steps.columns:
        return None
    plt = _plt()
    last = int(steps["Trial"].max())
    # rows are kept every `period` steps of the run, so each trial's come at its own offset:
    # binned by the period, the runs' rows line up
    period = max(1, int(sweep.definition.get("data_collection_period", 1)))
    fig, axes = plt.subplots(
        len(names), 2, figsize=(12, 2.6 * len(names)), squeeze=False, sharex="col"
    )
    for row, name in enumerate(names):
        for col, trial in enumerate((1, last)):
            ax = axes[row][col]
            for algorithm in sweep.algorithms():
                rows = sweep.steps_of(algorithm)
                rows = rows[rows["Trial"] == trial].copy()
                if rows.empty:
                    continue
                rows["bin"] = rows["TrialStep"] // period * period
                m, x = _matrix(rows, "run_id", "bin", name)
                mean, low, high = mean_band(m, clip=(0.0, math.inf))
                # where fewer than half the runs are still in the trial, the mean is theirs
                # alone: not drawn
                few = (~np.isnan(m)).sum(axis=0) < max(1, m.shape[0] // 2)
                mean, low, high = (np.where(few, np.nan, v) for v in (mean, low, high))
                color = COLORS.get(algorithm)
                ax.plot(x, mean, color=color, label=LABELS.get(algorithm, algorithm))
                ax.fill_between(x, low, high, color=color, alpha=0.15)
            ax.set_title(f"{name}, trial {trial}", fontsize=9)
            ax.grid(alpha=0.3)
    axes[0][0].legend(fontsize=7)
    for ax in axes[-1]:
        ax.set_xlabel("step of the trial")
    return _save(fig, out / "figures" / "fig_reporters.png")


def _markdown(sweep: Sweep, table: pd.DataFrame, answers: pd.DataFrame, figures: list) -> str:
    d = sweep.definition
    model = d.get("model", "?")
    fixed = {
        k: v[0] if isinstance(v, list) else v
        for k, v in d.get("parameters", {}).items()
        if not isinstance(v, list) or len(v) == 1
    }
    lines = [
        f"# {str(model).rpartition(':')[2]}: the algorithms compared (sweep {sweep.name})",
        "",
        f"Model `{model}`; {len(sweep.per_run)} runs: {len(sweep.algorithms())} algorithms, "
        f"{table['replicates'].max()} replicates each, paired seeds. Fixed parameters: "
        + ", ".join(f"`{k} = {v}`" for k, v in sorted(fixed.items()))
        + ".",
        "",
        "Execution time is the number of steps of a trial; a trial that hits the step limit "
        "counts at the limit (censored), so its mean is a lower bound: completion is shown "
        "beside it.",
        "",
        "## Verdicts",
        "",
        _md_table(answers.drop(columns=["variant", "reference"])) if len(answers) else "",
        "",
        "## Execution time per algorithm",
        "",
        _md_table(table[_EXECUTION_COLUMNS]),
        "",
    ]
    lines += [f"![{path}]({path})" for path in figures if path]
    versions = ", ".join(f"{k} {v}" for k, v in sorted(sweep.versions.items()))
    lines += ["", f"Built from the sweep's data by `seqq report`. Versions: {versions}.", ""]
    return "\n".join(lines)


def build_sweep_report(folder: str | Path) -> Path:
    """Write the figures, tables, ``report.md`` and ``report.html`` of one sweep folder.

    Raises:
        FileNotFoundError: When ``folder`` is not a sweep folder.
        ValueError: When its sweep has no ``conventional`` runs to compare with, or no
            finished run.
    """
    folder = Path(folder)
    sweep = _read_sweep(folder)
    if sweep.per_run.empty:
        raise ValueError(f"the sweep in {folder} has no finished run yet")
    if "conventional" not in sweep.algorithms():
        raise ValueError(
            f"the sweep in {folder} must include algorithm 'conventional', the baseline; "
            f"it has {', '.join(sweep.algorithms())}"
        )
    table = execution_table(sweep)
    answers = verdicts(sweep)
    (folder / "tables").mkdir(exist_ok=True)
    table.to_csv(folder / "tables" / "execution.csv", index=False)
    answers.to_csv(folder / "tables" / "verdicts.csv", index=False)
    figures: list[Any] = [
        figure_ablation(folder, sweep, "fig_execution.png", "Execution time"),
        _figure_learning(folder, sweep),
        _figure_reporters(folder, sweep, _declared_reporters(sweep)),
    ]
    markdown = _markdown(sweep, table, answers, figures)
    path = folder / "report.md"
    path.write_text(markdown)
    path.with_suffix(".html").write_text(_html(markdown))
    return path
