"""Drawing for the reports: matplotlib helpers, and the figures every model's report can use.

The generic figures compare the algorithms of one sweep: each replicate's execution time
(:func:`figure_execution`), the learning curve and completion per trial
(:func:`figure_learning`), and per-step reporters over the steps of a trial
(:func:`figure_reporters`). A model's own figures live in its experiment module and draw with
the helpers here.
"""

from __future__ import annotations

import importlib
import math
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from seqq.experiments.labels import LABELS
from seqq.experiments.report import Sweep
from seqq.experiments.stats import mean_band
from seqq.learners import ALGORITHMS

__all__ = [
    "algorithm_color",
    "algorithm_label",
    "declared_reporters",
    "figure_execution",
    "figure_learning",
    "figure_reporters",
    "matrix",
    "pyplot",
    "save_figure",
    "trial_curves",
]

#: The colour of each algorithm of :data:`seqq.learners.ALGORITHMS`, in its order.
PALETTE = ("tab:red", "tab:blue", "tab:cyan", "tab:orange", "tab:purple")
#: Reporters of every toolkit model that say how the run is going, not what the task does.
_BOOKKEEPING = {
    "Trial", "TrialStep", "TrialsDone", "TrialsCompleted", "LastTrialSteps", "Epsilon", "Rules",
}  # fmt: skip


def pyplot() -> Any:
    """Matplotlib's pyplot on the Agg backend (files only, any thread or process)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def save_figure(fig: Any, path: Path) -> str:
    """Save and close ``fig``; its path relative to the report's folder (``figures/NAME``)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110, bbox_inches="tight")
    pyplot().close(fig)
    return f"figures/{path.name}"


def matrix(frame: pd.DataFrame, index: str, column: str, value: str) -> tuple[np.ndarray, Any]:
    """``value`` as an ``index`` x ``column`` matrix (means of duplicates), and its columns."""
    table = frame.pivot_table(index=index, columns=column, values=value, aggfunc="mean")
    return table.to_numpy(dtype=float), table.columns.to_numpy()


def algorithm_label(algorithm: str) -> str:
    """The legend's name of an algorithm."""
    return LABELS.get(algorithm, algorithm)


def algorithm_color(algorithm: str) -> str | None:
    """The colour of an algorithm (None, matplotlib's next, for one the library lacks)."""
    names = list(ALGORITHMS)
    return PALETTE[names.index(algorithm)] if algorithm in names[: len(PALETTE)] else None


def trial_curves(sweep: Sweep, panels: list[tuple[Any, str, tuple[float, float]]]) -> None:
    """Per algorithm, the mean of a trials-table column per trial with its 95% band.

    Args:
        sweep: The sweep.
        panels: ``(axes, column, (low, high))``: where to draw which column, and the range
            its band is cut to.
    """
    for algorithm in sweep.algorithms():
        rows = sweep.trials[sweep.trials["algorithm"] == algorithm]
        for ax, column, clip in panels:
            values = rows.assign(**{column: rows[column].astype(float)})
            m, x = matrix(values, "run_id", "trial", column)
            mean, low, high = mean_band(m, clip=clip)
            ax.plot(x, mean, color=algorithm_color(algorithm), label=algorithm_label(algorithm))
            ax.fill_between(x, low, high, color=algorithm_color(algorithm), alpha=0.2)


def figure_execution(out: Path, sweep: Sweep, name: str, title: str) -> str:
    """Each replicate's mean execution time per trial, per algorithm (box and strip)."""
    plt = pyplot()
    rng = np.random.default_rng(1)
    algorithms = sweep.algorithms()
    fig, ax = plt.subplots(figsize=(9, 4.5))
    data = [sweep.per_run.loc[sweep.per_run["algorithm"] == a, "exec_mean"] for a in algorithms]
    ax.boxplot(data, showfliers=False)
    ax.set_xticks(range(1, len(algorithms) + 1), [algorithm_label(a) for a in algorithms],
                  rotation=12, fontsize=8)  # fmt: skip
    for k, (values, algorithm) in enumerate(zip(data, algorithms, strict=True), start=1):
        ax.plot(k + rng.uniform(-0.12, 0.12, len(values)), values, "o",
                color=algorithm_color(algorithm), alpha=0.6, markersize=4)  # fmt: skip
    ax.set_ylabel("mean execution time per trial (steps)")
    ax.set_title(f"{title}: {len(data[0])} replicates per variant")
    ax.grid(alpha=0.3, axis="y")
    return save_figure(fig, out / "figures" / name)


#: The learning figure's second panel: trials-table column, its range, y label, title.
COMPLETION = ("completed", (0.0, 1.0), "share of trials completed", "(b) completion")


def figure_learning(
    out: Path,
    sweep: Sweep,
    name: str = "fig_learning.png",
    panel: tuple[str, tuple[float, float], str, str] = COMPLETION,
) -> str:
    """The learning curve (steps per trial) beside another trials-table column per trial.

    Args:
        out: The report's folder.
        sweep: The sweep.
        name: The file's name in ``out/figures``.
        panel: The second panel: ``(column, (low, high), y label, title)``; by default the
            share of trials completed.
    """
    plt = pyplot()
    column, clip, ylabel, title = panel
    fig, (a, b) = plt.subplots(1, 2, figsize=(12, 4.2))
    trial_curves(sweep, [(a, "steps", (0, sweep.max_trial_steps)), (b, column, clip)])
    a.axhline(sweep.max_trial_steps, color="grey", linestyle=":", label="step limit (censored)")
    a.set_ylabel("execution time (steps)")
    a.set_title("(a) learning curve")
    b.set_ylabel(ylabel)
    b.set_title(title)
    for ax in (a, b):
        ax.set_xlabel("trial")
        ax.legend(fontsize=8)
        ax.grid(alpha=0.3)
    return save_figure(fig, out / "figures" / name)


def declared_reporters(sweep: Sweep, curves: tuple[str, ...]) -> list[str]:
    """The reporters a one-sweep report draws.

    The model's own (its class's ``MODEL_REPORTERS``, else every column that is not
    bookkeeping), then the experiment's ``curves`` that are not among them.
    """
    spec = sweep.definition.get("model", "")
    module, _, name = str(spec).partition(":")
    try:
        names = list(getattr(importlib.import_module(module), name).MODEL_REPORTERS)
    except (ImportError, AttributeError, TypeError, ValueError):
        names = []
    present = sweep.step_columns
    columns = [c for c in present if c[:1].isupper() and c not in _BOOKKEEPING]
    chosen = [c for c in names if c in present and c not in _BOOKKEEPING] or columns
    return [*chosen, *(c for c in curves if c in columns and c not in chosen)]


def figure_reporters(out: Path, sweep: Sweep, names: list[str]) -> str | None:
    """Per-step reporters over the steps of the first and the last trial.

    A point is drawn while at least half the runs are still in that trial. None when there is
    nothing to draw.
    """
    if not names or not {"Trial", "TrialStep"} <= set(sweep.step_columns):
        return None
    plt = pyplot()
    # rows are kept every `period` steps of the run, so each trial's come at its own offset:
    # binned by the period, the runs' rows line up
    period = max(1, int(sweep.definition.get("data_collection_period", 1)))

    def binned(rows: pd.DataFrame) -> pd.DataFrame:
        # the first trial and the run's last: the sweep's last trial is some runs' last
        last = rows.groupby("run_id")["Trial"].transform("max")
        rows = rows[(rows["Trial"] == 1) | (rows["Trial"] == last)]
        rows = rows.assign(bin=rows["TrialStep"] // period * period)
        return rows.groupby(["run_id", "algorithm", "Trial", "bin"])[names].mean().reset_index()

    columns = ["Trial", "TrialStep", *names]
    means = sweep.reduce_steps(binned, columns, ("reporters", period), batched=True)
    last = int(means["Trial"].max())
    fig, axes = plt.subplots(
        len(names), 2, figsize=(12, 2.6 * len(names)), squeeze=False, sharex="col"
    )
    for row, name in enumerate(names):
        for col, trial in enumerate((1, last)):
            ax = axes[row][col]
            for algorithm in sweep.algorithms():
                rows = means[(means["algorithm"] == algorithm) & (means["Trial"] == trial)]
                if rows.empty:
                    continue
                m, x = matrix(rows, "run_id", "bin", name)
                mean, low, high = mean_band(m, clip=(0.0, math.inf))
                # where fewer than half the runs are still in the trial, the mean is theirs
                # alone: not drawn
                few = (~np.isnan(m)).sum(axis=0) < max(1, m.shape[0] // 2)
                mean, low, high = (np.where(few, np.nan, v) for v in (mean, low, high))
                ax.plot(
                    x, mean, color=algorithm_color(algorithm), label=algorithm_label(algorithm)
                )
                ax.fill_between(x, low, high, color=algorithm_color(algorithm), alpha=0.15)
            ax.set_title(f"{name}, trial {trial}", fontsize=9)
            ax.grid(alpha=0.3)
    axes[0][0].legend(fontsize=7)
    for ax in axes[-1]:
        ax.set_xlabel("step of the trial")
    return save_figure(fig, out / "figures" / "fig_reporters.png")
