"""Team size, the paper's own motivation: does the improved algorithm's advantage grow with it?

The paper's abstract says that multi-robot reinforcement learning becomes very slow as the
number of robots grows, and that the improved algorithm answers this; the paper measures one
team (20 predators). ``batch/scaling.toml`` runs every algorithm with 5 to 160 predators at the
paper's density and predator-to-prey ratio (the arena's side ``10 sqrt(n / 20)``), and the
paper's team in arenas of other densities. From its sweep:

- :func:`scaling_table`: per case and algorithm, the median execution time, the completion and
  the ratio of medians to conventional with its bootstrap 95% interval;
- :func:`trend`: the slope of the log ratio (improved to conventional) on the log team size,
  with a bootstrap 95% interval, and the verdict it gives: the advantage grows, holds or
  shrinks with team size;
- :func:`figure_scaling` and :func:`scaling_claim`, the report's figure and claims row.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path

import numpy as np
import pandas as pd

from seqq.experiments.figures import algorithm_color, algorithm_label, pyplot, save_figure
from seqq.experiments.report import Sweep
from seqq.experiments.stats import bootstrap_median_ratio

__all__ = ["PAPER_DENSITY", "figure_scaling", "scaling_claim", "scaling_table", "trend"]

SWEEP = "scaling"
BASELINE, IMPROVED = "conventional", "improved"
#: Robots per area unit in the paper (20 predators and 4 preys in 10 x 10).
PAPER_DENSITY = 24 / 100
#: The paper's team size, at which the density varies.
PAPER_TEAM = 20
#: Resamples of the trend's bootstrap.
N_BOOT = 2000


def _cases(sweep: Sweep) -> pd.DataFrame:
    """Each run's metrics with its case: team size, arena and density (robots per 100 area)."""
    params = sweep.runs.set_index("run_id")[["n_predators", "n_preys", "width", "height"]]
    runs = sweep.per_run.join(params, on="run_id")
    density = (runs["n_predators"] + runs["n_preys"]) / (runs["width"] * runs["height"])
    return runs.assign(
        density=100 * density,
        paper_density=np.isclose(density, PAPER_DENSITY, rtol=1e-4),
    )


def scaling_table(sweep: Sweep) -> pd.DataFrame:
    """The team-size and density series, per case and algorithm.

    ``series`` is ``team`` (team sizes at the paper's density) or ``density`` (the paper's
    team in other arenas); each row has the replicates, the median of the per-replicate mean
    execution time, the completion, and the ratio of medians to conventional with its
    bootstrap 95% interval.
    """
    runs = _cases(sweep)
    series = [
        ("team", runs[runs["paper_density"]]),
        ("density", runs[runs["n_predators"] == PAPER_TEAM]),
    ]
    rows = []
    for name, part in series:
        for (n, width), case in part.groupby(["n_predators", "width"], sort=True):
            base = case.loc[case["algorithm"] == BASELINE, "exec_mean"].to_numpy()
            for algorithm in sweep.algorithms():
                mine = case[case["algorithm"] == algorithm]
                values = mine["exec_mean"].to_numpy()
                ratio, low, high = bootstrap_median_ratio(values, base)
                rows.append(
                    {
                        "series": name,
                        "n_predators": int(n),
                        "n_preys": int(mine["n_preys"].iloc[0]) if len(mine) else math.nan,
                        "side": float(width),
                        "density": float(case["density"].iloc[0]),
                        "algorithm": algorithm,
                        "replicates": len(values),
                        "median": float(np.median(values)) if len(values) else math.nan,
                        "completion": float(mine["completion"].mean()),
                        f"ratio_to_{BASELINE}": ratio,
                        "ratio_low": low,
                        "ratio_high": high,
                    }
                )
    return pd.DataFrame(rows)


def trend(sweep: Sweep, *, n_boot: int = N_BOOT, seed: int = 0) -> dict[str, float | str]:
    """The slope of ``log(median improved / median conventional)`` on ``log(team size)``.

    Over the team sizes at the paper's density, by least squares, with a percentile bootstrap
    95% interval: each resample draws every team size's replicates of both algorithms with
    replacement. A slope below 0 means the ratio falls as teams grow: the advantage grows.

    Returns:
        ``slope``, ``low``, ``high`` and ``verdict``: "grows" when the interval is below 0,
        "shrinks" when above, else "holds".
    """
    runs = _cases(sweep)
    runs = runs[runs["paper_density"]]
    rng = np.random.default_rng(seed)
    sizes, point, boots = [], [], []
    for n, case in runs.groupby("n_predators", sort=True):
        a = case.loc[case["algorithm"] == IMPROVED, "exec_mean"].to_numpy(dtype=float)
        b = case.loc[case["algorithm"] == BASELINE, "exec_mean"].to_numpy(dtype=float)
        if not len(a) or not len(b):
            continue
        sizes.append(math.log(n))
        point.append(math.log(np.median(a) / np.median(b)))
        ma = np.median(a[rng.integers(0, len(a), (n_boot, len(a)))], axis=1)
        mb = np.median(b[rng.integers(0, len(b), (n_boot, len(b)))], axis=1)
        boots.append(np.log(ma / mb))
    if len(sizes) < 2:
        return {"slope": math.nan, "low": math.nan, "high": math.nan, "verdict": "holds"}
    x = np.asarray(sizes) - np.mean(sizes)
    slope = float(np.dot(x, point) / np.dot(x, x))
    slopes = (x @ np.asarray(boots)) / np.dot(x, x)
    low, high = (float(v) for v in np.percentile(slopes, [2.5, 97.5]))
    verdict = "grows" if high < 0 else "shrinks" if low > 0 else "holds"
    return {"slope": slope, "low": low, "high": high, "verdict": verdict}


def scaling_claim(sweeps: Mapping[str, Sweep]) -> list[dict[str, str]]:
    """The claims row of the team-size experiment (none when its sweep was not run)."""
    sweep = sweeps.get(SWEEP)
    if sweep is None:
        return []
    table = scaling_table(sweep)
    team = table[(table["series"] == "team") & (table["algorithm"] == IMPROVED)]
    t = trend(sweep)
    ratios = ", ".join(
        f"{r.n_predators}: {r.ratio_to_conventional:.2f} ({r.ratio_low:.2f}-{r.ratio_high:.2f})"
        for r in team.itertuples()
    )
    base = table[(table["series"] == "team") & (table["algorithm"] == BASELINE)]
    completion = ", ".join(
        f"{a.n_predators}: {a.completion:.0%}/{b.completion:.0%}"
        for a, b in zip(team.itertuples(), base.itertuples(), strict=True)
    )
    return [
        {
            "claim": "the improved algorithm's advantage over conventional Q-learning grows "
            "with the number of robots (the abstract's motivation; the paper measures one team)",
            "surround": "disc",
            "measured": f"ratio of median execution times, improved to conventional, by team "
            f"size (95% CI): {ratios}; slope of log ratio on log team size {t['slope']:.3f} "
            f"(95% CI {t['low']:.3f} to {t['high']:.3f}); completion improved/conventional: "
            f"{completion}; {sweep.value('n_trials', '?')} trials of at most "
            f"{sweep.max_trial_steps} steps per run (censored trials count at the limit)",
            "verdict": f"the advantage {t['verdict']} with team size",
        }
    ]


def figure_scaling(sweeps: Mapping[str, Sweep], out: Path) -> list[str]:
    """Execution time, completion and the ratio to conventional against team size and density.

    Also writes the numbers drawn, ``tables/scaling.csv``. None without the scaling sweep.
    """
    sweep = sweeps.get(SWEEP)
    if sweep is None:
        return []
    table = scaling_table(sweep)
    (out / "tables").mkdir(exist_ok=True)
    table.to_csv(out / "tables" / "scaling.csv", index=False)
    plt = pyplot()
    fig, axes = plt.subplots(2, 3, figsize=(15, 8.4))
    for row, (series, x, xlabel) in enumerate(
        (
            ("team", "n_predators", "predators (preys 1:5, the paper's density)"),
            ("density", "density", f"robots per 100 area units ({PAPER_TEAM} predators)"),
        )
    ):
        part = table[table["series"] == series]
        a, b, c = axes[row]
        for algorithm in sweep.algorithms():
            mine = part[part["algorithm"] == algorithm].sort_values(x)
            style = {"color": algorithm_color(algorithm), "label": algorithm_label(algorithm)}
            a.plot(mine[x], mine["median"], "o-", **style)
            b.plot(mine[x], mine["completion"], "o-", **style)
            if algorithm != BASELINE:
                ratio = mine["ratio_to_conventional"]
                errors = [ratio - mine["ratio_low"], mine["ratio_high"] - ratio]
                c.errorbar(mine[x], ratio, yerr=errors, fmt="o-", capsize=3, **style)
        a.axhline(sweep.max_trial_steps, color="grey", linestyle=":", label="step limit")
        c.axhline(1.0, color="grey", linestyle="--")
        a.set_ylabel("median of mean steps per trial")
        b.set_ylabel("share of trials completed")
        b.set_ylim(0, 1.02)
        c.set_ylabel("ratio of medians to conventional (95% CI)")
        for ax in (a, b, c):
            ax.set_xscale("log", base=2)
            ax.set_xlabel(xlabel)
            ax.grid(alpha=0.3)
        a.legend(fontsize=7)
    t = trend(sweep)
    fig.suptitle(
        f"Team size and density ({len(sweep.per_run)} runs): slope of log ratio on log team "
        f"size {t['slope']:.3f} (95% CI {t['low']:.3f} to {t['high']:.3f}): the advantage "
        f"{t['verdict']}"
    )
    fig.tight_layout()
    return [save_figure(fig, out / "figures" / "fig_scaling.png")]
