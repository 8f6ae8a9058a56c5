"""Live charts: model reporters against steps (:class:`Chart`) and the trials (Figure 6)."""

# ruff: noqa: N802 - Solara components are named like classes, as in Mesa

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd
import solara

from seqq.mesa_compat import reporter_columns
from seqq.toolkit.viz.live import live_html
from seqq.toolkit.viz.session import aligned, reading
from seqq.toolkit.viz.svg import (
    Series,
    chart_svg,
)

__all__ = [
    "CHART_SECONDS",
    "DASHES",
    "MODEL_COLOURS",
    "Chart",
    "TrialsChart",
    "collected",
    "make_chart_component",
    "trials_svg",
]

#: The colour of each model's line where several are drawn in one chart.
MODEL_COLOURS = ("#d62728", "#1f77b4", "#2ca02c", "#9467bd")
#: At most this many seconds between two redraws of a live chart while the model plays: ten a
#: second draw a line smoothly, and a chart of thousands of steps is SVG of up to 40 kB (6 ms
#: to build), which at every step took a quarter of the arena's frames at 2,400 robots after
#: 5,000 steps (docs/app.md). The newest step is always drawn when a period is over.
CHART_SECONDS = 0.1
#: The dash of each reporter's line after the first, where models are told apart by colour.
DASHES = (None, "5 3", "1 2", "8 2 2 2")


@dataclass(frozen=True, eq=False)
class Chart:
    """Model reporters plotted against steps.

    Attributes:
        title: Above the chart.
        reporters: ``reporter -> colour``, in the legend's order (a reporter's name is its
            label).
        ylabel: The y axis's label.
        ylim: ``ylim(model) -> (low, high)`` (None: the data's range from 0).
        legend: Show the legend.
    """

    title: str
    reporters: Mapping[str, str]
    ylabel: str = ""
    ylim: Callable[[Any], tuple[float, float]] | None = None
    legend: bool = True
    size: tuple[float, float] = field(default=(540, 300))

    def svg(self, model: Any, series: list[Series] | None = None) -> str:
        """The chart of ``model`` (or of the ``series`` given, on ``model``'s axes)."""
        if series is None:
            steps, columns = collected(model, self.reporters)
            series = [Series(n, steps, columns[n], c) for n, c in self.reporters.items()]
        return chart_svg(
            series,
            title=self.title,
            xlabel="step",
            ylabel=self.ylabel,
            xlim=(0, max(10, model.steps)),
            ylim=None if self.ylim is None else self.ylim(model),
            legend=self.legend,
            size=self.size,
        )


def collected(model: Any, names: Iterable[str]) -> tuple[np.ndarray, dict[str, list]]:
    """The steps and the collected values of the model reporters ``names``.

    One row is collected at the start and one per step; a collector that keeps only the
    latest rows (the pursuit's ``step_data="last"``) has them placed at their steps.
    """
    columns = aligned({n: reporter_columns(model.datacollector)[n] for n in names})
    rows = len(next(iter(columns.values()), []))
    first = max(0, model.steps + 1 - rows)
    return np.arange(first, first + rows), columns


def make_chart_component(chart: Chart, period: float = CHART_SECONDS) -> Callable:
    """A component that draws ``chart`` after every step (it follows the model by itself).

    ``period``: at least this many seconds between two redraws (the newest step is drawn).
    """

    @solara.component
    def LiveChart(model: Any) -> None:
        def make() -> str:
            with reading(model):
                return chart.svg(model)

        live_html(model, make, period=period)

    return LiveChart


def trials_svg(frames: Mapping[str, pd.DataFrame], max_steps: int) -> str:
    """Execution time (steps) of every finished trial, one line per model (Figure 6).

    A filled point is a trial that was completed; a hollow one hit the step limit.
    """
    series = [
        Series(name, f["trial"], f["steps"], c, filled=f["completed"].astype(bool))
        for (name, f), c in zip(frames.items(), MODEL_COLOURS, strict=False)
    ]
    return chart_svg(
        series,
        title="Execution time per trial (Figure 6; hollow: not completed)",
        xlabel="trial",
        ylabel="steps",
        xlim=(0.5, max(2, *(len(f) for f in frames.values())) + 0.5),
        ylim=(0, max_steps * 1.05),
        hline=max_steps,
    )


@solara.component
def TrialsChart(model: Any) -> None:
    """The learning curve (the ``trials`` table), redrawn when a trial has finished."""

    def make() -> str:
        with reading(model):
            frame = model.trials_frame()
            return trials_svg({model.params["algorithm"]: frame}, model.max_trial_steps)

    live_html(model, make, key=lambda m: m.trials_done)
