"""Which parameters matter: Sobol' indices of a sweep run over a ``[design]`` section.

A sweep whose cases are the points of a Sobol' design (:mod:`seqq.experiments.design`)
records the design in ``sweep.json``, every point in SALib's order. From the sweep's runs:

- :func:`design_outputs`: each point's output, the mean over its replicates of a per-run
  metric (``exec_mean``: the mean execution time over the run's trials, a trial cut off at the
  step limit counting at the limit; ``completion``: the share of trials completed);
- :func:`sobol_table`: SALib's first-order and total indices of each output, with their
  bootstrap confidence intervals (``S ± conf``, SALib's normal interval from its resamples);
- :func:`noise_share`: how much of an output's variance over the design is the seeds' noise
  (from the spread between a point's replicates), which the indices cannot tell apart from
  interactions;
- :func:`dominance`: the sentence the report gives, computed from the table.

A first-order index ``S1`` is the share of the output's variance that a parameter explains
alone; a total index ``ST`` adds every interaction it takes part in. A parameter with a small
``ST`` can be fixed anywhere in its range without changing the output much.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd

from seqq.experiments.design import require_salib

if TYPE_CHECKING:
    from seqq.experiments.report import Sweep

__all__ = [
    "MATTERS",
    "OUTPUTS",
    "SEED",
    "design_of",
    "design_outputs",
    "dominance",
    "figure_sobol",
    "noise_share",
    "sobol_table",
]

#: The per-run metrics analysed, and their names in the report.
OUTPUTS = {"exec_mean": "execution time", "completion": "completion"}
#: A parameter matters when the lower end of its total index's interval is above this.
MATTERS = 0.05
#: Confidence level of the indices' intervals, SALib's bootstrap resamples and their seed
#: (SALib seeds its bootstrap only with a seed other than 0: 0 would draw unseeded).
LEVEL, RESAMPLES, SEED = 0.95, 1000, 2014


def design_of(sweep: Sweep) -> dict[str, Any]:
    """The design recorded with the sweep (``sweep.json``'s ``definition.design``).

    Raises:
        ValueError: When the sweep was not run over a design.
    """
    design = sweep.definition.get("design")
    if not design:
        raise ValueError(
            f"sweep {sweep.name!r} has no design: its sweep file needs a [design] section"
        )
    return design


def _point_runs(sweep: Sweep, output: str) -> pd.DataFrame:
    """Each run's output with the design's parameters, one row per run."""
    names = design_of(sweep)["names"]
    params = sweep.runs.set_index("run_id")[names]
    return sweep.per_run[["run_id", output]].join(params, on="run_id")


def design_outputs(sweep: Sweep, output: str) -> np.ndarray:
    """The output at every point of the design, in SALib's order.

    Each point's value is the mean of ``output`` over its runs (its replicates, and the
    ``[sweep]`` combinations if there are any); points that coincide share their runs.

    Raises:
        ValueError: When a point has no finished run.
    """
    design = design_of(sweep)
    names = design["names"]
    runs = _point_runs(sweep, output)
    means = runs.groupby(names, sort=False)[output].mean()
    lookup = dict(zip(map(tuple, means.index.to_frame().to_numpy().tolist()), means, strict=True))
    values = []
    for point in design["points"]:
        key = tuple(point)
        if key not in lookup:
            raise ValueError(
                f"sweep {sweep.name!r}: the design point {dict(zip(names, point, strict=True))} "
                "has no finished run; run the sweep again to finish it"
            )
        values.append(lookup[key])
    return np.asarray(values, dtype=float)


def noise_share(sweep: Sweep, output: str) -> float:
    """The seeds' share of the variance of the analysed output over the design's points.

    With ``R`` replicates per point, the noise variance of a point's mean is the mean
    within-point variance (``ddof=1``) over ``R``; the share is that over the variance of the
    points' means. nan with one replicate (no spread to measure) or a constant output.
    """
    names = design_of(sweep)["names"]
    runs = _point_runs(sweep, output)
    groups = runs.groupby(names, sort=False)[output]
    size = groups.size()
    if size.min() < 2:
        return math.nan
    within = float((groups.var(ddof=1) / size).mean())
    total = float(np.var(design_outputs(sweep, output), ddof=1))
    return within / total if total > 0 else math.nan


def sobol_table(
    sweep: Sweep | str | Path,
    outputs: Mapping[str, str] = OUTPUTS,
    *,
    level: float = LEVEL,
    resamples: int = RESAMPLES,
    seed: int = SEED,
) -> pd.DataFrame:
    """First-order and total Sobol' indices of each output, by parameter, with intervals.

    Computed by SALib (``SALib.analyze.sobol.analyze``, its bootstrap seeded with ``seed``)
    from :func:`design_outputs`. An output that does not vary over the design has no indices
    (nan).

    Returns:
        Rows ``output, parameter, S1, S1_low, S1_high, ST, ST_low, ST_high``, each output's
        parameters in the design's order.

    Raises:
        ValueError: When ``seed`` is not a positive integer.
    """
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 1:
        raise ValueError(
            f"seed must be an integer >= 1 (SALib draws unseeded with 0), actual value: {seed!r}"
        )
    require_salib()
    from SALib.analyze import sobol

    if isinstance(sweep, str | Path):  # a sweep's folder
        from seqq.experiments.report import read_sweep

        sweep = read_sweep(sweep)
    design = design_of(sweep)
    names = design["names"]
    problem = {"num_vars": len(names), "names": names, "bounds": [[0.0, 1.0]] * len(names)}
    rows = []
    for output, label in outputs.items():
        y = design_outputs(sweep, output)
        if np.ptp(y) == 0:
            s1 = s1c = st = stc = np.full(len(names), math.nan)
        else:
            result = sobol.analyze(
                problem,
                y,
                calc_second_order=bool(design.get("second_order", False)),
                num_resamples=resamples,
                conf_level=level,
                seed=seed,
            )
            s1, s1c = result["S1"], result["S1_conf"]
            st, stc = result["ST"], result["ST_conf"]
        for k, name in enumerate(names):
            rows.append(
                {
                    "output": label,
                    "parameter": name,
                    "S1": float(s1[k]),
                    "S1_low": float(s1[k] - s1c[k]),
                    "S1_high": float(s1[k] + s1c[k]),
                    "ST": float(st[k]),
                    "ST_low": float(st[k] - stc[k]),
                    "ST_high": float(st[k] + stc[k]),
                }
            )
    return pd.DataFrame(rows)


def _index(row: Any) -> str:
    return f"{row.ST:.2f} [{row.ST_low:.2f}, {row.ST_high:.2f}]"


def dominance(table: pd.DataFrame, output: str, subject: str = "", noise: float = math.nan) -> str:
    """The sentence on what dominates ``output``, from its rows of :func:`sobol_table`.

    Parameters are ranked by their total index. Those whose interval's lower end is above
    :data:`MATTERS` matter; the first of them *dominates* when its interval lies wholly above
    every other's. When the first-order indices sum to less than 1/2, the sentence says that
    most of the variance is in interactions or the seeds' noise; given ``noise``
    (:func:`noise_share`, measured with two or more runs per point) it tells them apart.
    """
    rows = table[table["output"] == output].sort_values("ST", ascending=False)
    what = f"{subject}{output}"
    if rows.empty or rows["ST"].isna().all():
        return f"{what} does not vary over the design: no parameter matters for it here"
    matter = [r for r in rows.itertuples() if r.ST_low > MATTERS]
    rest = [r.parameter for r in rows.itertuples() if r.ST_low <= MATTERS]
    if not matter:
        return (
            f"no parameter's total index is surely above {MATTERS:.2f} for {what}: "
            f"the largest is {rows.iloc[0]['parameter']}'s, {_index(rows.iloc[0:1].iloc[0])}"
        )
    top = matter[0]
    others = rows[rows["parameter"] != top.parameter]
    listed = ", ".join(f"{r.parameter} {_index(r)}" for r in matter)
    if others.empty or top.ST_low > others["ST_high"].max():
        text = f"{top.parameter} dominates {what} (total Sobol' index {_index(top)})"
        if len(matter) > 1:
            text += "; also matter: " + ", ".join(f"{r.parameter} {_index(r)}" for r in matter[1:])
    else:
        text = f"{what} depends most on {listed} (total Sobol' indices)"
    first = float(rows["S1"].sum())
    if first < 0.5 and noise == noise:  # the noise measured
        rest_share = 1.0 - first - noise
        where = "interactions" if rest_share > noise else "the seeds' noise"
        text += (
            f"; the first-order indices sum to {first:.2f} and the seeds' noise is "
            f"{noise:.0%} of the variance, so most of the rest is in {where}"
        )
    elif first < 0.5:
        text += (
            f"; the first-order indices sum to {first:.2f}, so most of the variance is in "
            "interactions or the seeds' noise"
        )
    if len(rest) == 1:
        text += (
            f"; {rest[0]} matters little (its total index's interval reaches down to "
            f"{MATTERS:.2f})"
        )
    elif rest:
        text += (
            f"; {_names(rest)} matter little (their total indices' intervals reach down to "
            f"{MATTERS:.2f})"
        )
    return text


def _names(names: Sequence[str]) -> str:
    names = list(names)
    return names[0] if len(names) == 1 else ", ".join(names[:-1]) + " and " + names[-1]


def figure_sobol(table: pd.DataFrame, path: Path, title: str) -> str:
    """Bars of each output's first-order and total indices with their intervals.

    Returns:
        The figure's path relative to the report's folder.
    """
    from seqq.experiments.figures import pyplot, save_figure

    plt = pyplot()
    outputs = list(dict.fromkeys(table["output"]))
    fig, axes = plt.subplots(1, len(outputs), figsize=(6.2 * len(outputs), 4.6), squeeze=False)
    for ax, output in zip(axes[0], outputs, strict=True):
        rows = table[table["output"] == output].sort_values("ST")
        y = np.arange(len(rows))
        for shift, index, color in ((0.2, "ST", "tab:blue"), (-0.2, "S1", "tab:orange")):
            value = rows[index].to_numpy()
            errors = [value - rows[f"{index}_low"].to_numpy(), rows[f"{index}_high"] - value]
            label = "total (ST)" if index == "ST" else "first order (S1)"
            ax.barh(y + shift, value, height=0.4, color=color, label=label)
            ax.errorbar(value, y + shift, xerr=errors, fmt="none", ecolor="black", capsize=2)
        ax.axvline(MATTERS, color="grey", linestyle=":", label=f"{MATTERS:.2f}")
        ax.set_yticks(y, rows["parameter"])
        ax.set_xlabel("Sobol' index (95% interval)")
        ax.set_title(output)
        ax.grid(alpha=0.3, axis="x")
        ax.legend(fontsize=8, loc="lower right")
    fig.suptitle(title)
    fig.tight_layout()
    return save_figure(fig, path)
