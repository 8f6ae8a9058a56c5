"""Team size, the paper's own motivation: does the improved algorithm's advantage grow with it?

The paper's abstract says that multi-robot reinforcement learning becomes very slow as the
number of robots grows, and that the improved algorithm answers this; the paper measures one
team (20 predators). The team-size sweeps run the algorithms with 5 to 160 predators at the
paper's density and predator-to-prey ratio (the arena's side ``10 sqrt(n / 20)``), and the
paper's team in arenas of other densities:

- ``seqq reproduce --experiment scaling`` (``models/pursuit/experiment_scaling.py``): trials
  long enough that every algorithm completes nearly all of them at every size
  (``batch/scaling-long.toml``), and improved with ``guide_limit`` 8 at every size
  (``batch/scaling-long-guide.toml``);
- ``seqq reproduce --all`` (the paper's report): a smaller version, ``batch/scaling.toml``,
  with 5 to 40 predators and trials of at most 1,000 steps (at 80 and 160 predators that limit
  cuts off most of conventional's trials, and those teams were half of ``--all``'s sweep
  time); its verdict says which sizes it covers.

A trial cut off at the limit has an execution time that is only known to be longer
(right-censored); a mean that counts it at the limit pulls conventional's time down, and the
ratio to it towards 1. So the verdict is read from Kaplan-Meier medians
(:mod:`seqq.experiments.survival`): a cell's median over all its trials, with a bootstrap
interval over its runs, which is beyond the limit (unknown) when fewer than half completed.
From the sweeps:

- :func:`scaling_table`: per case and variant, the completion, the Kaplan-Meier median and its
  ratio to conventional (95% intervals), and, for comparison, the median of the per-run means
  that count a censored trial at the limit and its ratio;
- :func:`trend`: the slope of the log ratio of Kaplan-Meier medians (a variant to
  conventional) on the log team size, over the sizes where both medians are known, with a
  bootstrap 95% interval, and the verdict it gives: the advantage grows, holds or shrinks;
- :func:`figure_scaling` and :func:`scaling_claim`, the report's figure and claims rows.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path

import numpy as np
import pandas as pd

from seqq.experiments.figures import algorithm_color, algorithm_label, pyplot, save_figure
from seqq.experiments.report import Sweep
from seqq.experiments.survival import interval, km_median_boot, km_median_of_runs

__all__ = [
    "PAPER_DENSITY",
    "SWEEPS",
    "figure_scaling",
    "scaling_claim",
    "scaling_table",
    "trend",
]

#: The team-size sweeps by name: every algorithm, and improved with a guide_limit.
SWEEP, GUIDED = "scaling", "scaling_guide"
SWEEPS = (SWEEP, GUIDED)
BASELINE, IMPROVED = "conventional", "improved"
#: Robots per area unit in the paper (20 predators and 4 preys in 10 x 10).
PAPER_DENSITY = 24 / 100
#: The paper's team size, at which the density varies.
PAPER_TEAM = 20
#: Resamples of the bootstrap intervals.
N_BOOT = 2000
#: A cell whose trials completed at least this share has a median far from the limit.
ENOUGH = 0.9


def _variant(algorithm: str, guide_limit: float | None) -> str:
    """A variant's name: the algorithm, with its guide_limit when it has one."""
    if guide_limit is None or pd.isna(guide_limit):
        return algorithm
    return f"{algorithm}, guide_limit {int(guide_limit)}"


def _trials(sweeps: Mapping[str, Sweep]) -> pd.DataFrame:
    """Every trial of the team-size sweeps, with its case, density and variant."""
    frames = []
    for name in SWEEPS:
        sweep = sweeps.get(name)
        if sweep is None:
            continue
        trials = sweep.trials
        limit = trials["guide_limit"] if "guide_limit" in trials.columns else None
        variants = (
            trials["algorithm"].astype(object)
            if limit is None
            else pd.Series(
                [_variant(a, g) for a, g in zip(trials["algorithm"], limit, strict=True)],
                index=trials.index,
            )
        )
        keep = ["run_id", "n_predators", "n_preys", "width", "height", "trial", "steps",
                "completed"]  # fmt: skip
        frames.append(trials[keep].assign(variant=variants, sweep=name))
    trials = pd.concat(frames, ignore_index=True)
    density = (trials["n_predators"] + trials["n_preys"]) / (trials["width"] * trials["height"])
    return trials.assign(
        density=100 * density, paper_density=np.isclose(density, PAPER_DENSITY, rtol=1e-4)
    )


def _variants(sweeps: Mapping[str, Sweep], trials: pd.DataFrame) -> list[str]:
    """The variants, in the order of the main sweep's algorithms, the guided ones after."""
    order = sweeps[SWEEP].algorithms() if SWEEP in sweeps else []
    found = list(dict.fromkeys(trials["variant"]))
    return [v for v in order if v in found] + [v for v in found if v not in order]


def _runs(cell: pd.DataFrame) -> list[tuple[np.ndarray, np.ndarray]]:
    """Each run's ``(steps, completed)`` of its trials (the cell sorted by run)."""
    cell = cell.sort_values(["run_id", "trial"], kind="stable")
    cuts = np.flatnonzero(cell["run_id"].to_numpy()[1:] != cell["run_id"].to_numpy()[:-1]) + 1
    steps = np.split(cell["steps"].to_numpy(dtype=float), cuts)
    done = np.split(cell["completed"].to_numpy(dtype=bool), cuts)
    return list(zip(steps, done, strict=True))


def _cells(sweeps: Mapping[str, Sweep]) -> dict[tuple[int, float, str], tuple]:
    """Per cell ``(n_predators, width, variant)``: its runs, median and resampled medians.

    The Kaplan-Meier median and those of :data:`N_BOOT` resamples of the cell's runs, computed
    once for the table, the ratios and the trend (and kept with the sweep). Each cell's
    resamples have their own seed, from its position in the sorted cells.
    """
    key = ("km_cells", tuple(n for n in SWEEPS if n in sweeps))
    store = sweeps[SWEEP]._reduced
    if key not in store:
        trials = _trials(sweeps)
        cells = {}
        groups = trials.groupby(["n_predators", "width", "variant"], sort=True)
        for k, ((n, width, variant), cell) in enumerate(groups):
            runs = _runs(cell)
            rng = np.random.default_rng([k, 27])
            boots = km_median_boot(runs, n_boot=N_BOOT, rng=rng)
            cells[(int(n), float(width), str(variant))] = (runs, km_median_of_runs(runs), boots)
        store[key] = cells
    return store[key]


def _limit(sweeps: Mapping[str, Sweep]) -> int:
    return max(s.max_trial_steps for n, s in sweeps.items() if n in SWEEPS)


def _series(trials: pd.DataFrame) -> list[tuple[str, pd.DataFrame]]:
    return [
        ("team", trials[trials["paper_density"]]),
        ("density", trials[trials["n_predators"] == PAPER_TEAM]),
    ]


def scaling_table(sweeps: Mapping[str, Sweep]) -> pd.DataFrame:
    """The team-size and density series, per case and variant.

    ``series`` is ``team`` (team sizes at the paper's density) or ``density`` (the paper's
    team in other arenas). Each row has the runs and trials, the share of trials completed,
    the Kaplan-Meier median of the trials' execution times with its bootstrap 95% interval
    over runs (inf: beyond the limit), its ratio to conventional's (``km_ratio``, with its
    interval; nan when a median is beyond the limit, and then ``km_ratio_below`` is the bound
    the ratio is below when only conventional's is: the variant's median over the limit),
    and the statistic that ignores the censoring: the median over runs of each
    run's mean execution time, a cut-off trial counting at the limit (``censored_mean``), with
    its ratio to conventional's (``censored_ratio``).
    """
    trials = _trials(sweeps)
    variants = _variants(sweeps, trials)
    limit = _limit(sweeps)
    cells = _cells(sweeps)
    rows = []
    for name, part in _series(trials):
        for (n, width), case in part.groupby(["n_predators", "width"], sort=True):
            _, base_median, base_boots = cells[(int(n), float(width), BASELINE)]
            base_means = case[case["variant"] == BASELINE].groupby("run_id")["steps"].mean()
            for variant in variants:
                cell = case[case["variant"] == variant]
                if cell.empty:
                    continue
                runs, median, boots = cells[(int(n), float(width), variant)]
                means = cell.groupby("run_id")["steps"].mean().to_numpy()
                low, high = interval(boots)
                with np.errstate(invalid="ignore", divide="ignore"):
                    ratio = median / base_median
                    r_low, r_high = interval(boots / base_boots)
                below = math.nan
                if not math.isfinite(ratio) or ratio == 0:
                    # a median beyond the limit: the ratio is unknown, or only bounded
                    if math.isfinite(median):
                        below = median / limit
                    ratio = r_low = r_high = math.nan
                rows.append(
                    {
                        "series": name,
                        "n_predators": int(n),
                        "n_preys": int(cell["n_preys"].iloc[0]),
                        "side": float(width),
                        "density": float(cell["density"].iloc[0]),
                        "variant": variant,
                        "runs": len(runs),
                        "trials": len(cell),
                        "completion": float(cell["completed"].mean()),
                        "km_median": median,
                        "km_low": low,
                        "km_high": high,
                        f"km_ratio_to_{BASELINE}": ratio,
                        "km_ratio_low": r_low,
                        "km_ratio_high": r_high,
                        "km_ratio_below": below,
                        "censored_mean": float(np.median(means)),
                        "censored_ratio": float(np.median(means) / np.median(base_means)),
                    }
                )
    return pd.DataFrame(rows)


def trend(
    sweeps: Mapping[str, Sweep], variant: str = IMPROVED
) -> dict[str, float | str | list[int]]:
    """The slope of ``log(KM median of variant / KM median of conventional)`` on ``log n``.

    Over the team sizes at the paper's density where both medians are known (below the
    limit), by least squares, with a percentile bootstrap 95% interval: each resample draws
    every cell's runs with replacement (:func:`_cells`; resamples whose median goes beyond
    the limit drop out). A slope below 0 means the ratio falls as teams grow: the advantage grows.

    Returns:
        ``slope``, ``low``, ``high``, ``verdict`` ("grows" when the interval is below 0,
        "shrinks" when above, else "holds"), ``sizes`` (the team sizes it used) and
        ``unknown`` (the sizes left out, a median beyond the limit).
    """
    trials = _trials(sweeps)
    team = trials[trials["paper_density"]].drop_duplicates(["n_predators", "width"])
    team = team.sort_values("n_predators")
    cells = _cells(sweeps)
    sizes, unknown, point, boots = [], [], [], []
    for n, width in zip(team["n_predators"], team["width"], strict=True):
        a = cells.get((int(n), float(width), variant))
        b = cells.get((int(n), float(width), BASELINE))
        if a is None or b is None:
            continue
        (_, ma, ba), (_, mb, bb) = a, b
        if not (math.isfinite(ma) and math.isfinite(mb)):
            unknown.append(int(n))
            continue
        sizes.append(int(n))
        point.append(math.log(ma / mb))
        with np.errstate(invalid="ignore", divide="ignore"):
            boots.append(np.log(ba / bb))
    out: dict[str, float | str | list[int]] = {"sizes": sizes, "unknown": unknown}
    if len(sizes) < 2:
        return out | {"slope": math.nan, "low": math.nan, "high": math.nan, "verdict": "holds"}
    x = np.log(np.asarray(sizes, dtype=float))
    x -= x.mean()
    slope = float(np.dot(x, point) / np.dot(x, x))
    slopes = (x @ np.asarray(boots)) / np.dot(x, x)
    slopes = slopes[np.isfinite(slopes)]
    low, high = (float(v) for v in np.percentile(slopes, [2.5, 97.5]))
    verdict = "grows" if high < 0 else "shrinks" if low > 0 else "holds"
    return out | {"slope": slope, "low": low, "high": high, "verdict": verdict}


def _steps(value: float, limit: int) -> str:
    return f"> {limit}" if math.isinf(value) else f"{value:.0f}"


def _ratio(row: pd.Series) -> str:
    ratio = row[f"km_ratio_to_{BASELINE}"]
    if math.isnan(ratio):
        below = row["km_ratio_below"]
        return "unknown" if math.isnan(below) else f"< {below:.2f}"
    return f"{ratio:.2f} ({row['km_ratio_low']:.2f}-{row['km_ratio_high']:.2f})"


def _short(cells: pd.DataFrame) -> str:
    """The cells below :data:`ENOUGH` completed, by variant: ``conventional at 80 (19%)``."""
    parts = []
    for variant, rows in cells.groupby("variant", sort=False):
        sizes = ", ".join(f"{r.n_predators} ({r.completion:.0%})" for r in rows.itertuples())
        parts.append(f"{variant} at {sizes}")
    return "; ".join(parts)


def scaling_claim(sweeps: Mapping[str, Sweep]) -> list[dict[str, str]]:
    """The claims rows of the team-size experiment: improved and its guided variants.

    None when the team-size sweep was not run. The verdict is the trend of the Kaplan-Meier
    medians' ratio; the row says which cells completed fewer than :data:`ENOUGH` of their
    trials, and at which sizes a median is beyond the limit (the verdict cannot speak there).
    """
    if SWEEP not in sweeps:
        return []
    table = scaling_table(sweeps)
    limit = _limit(sweeps)
    team = table[table["series"] == "team"]
    base = team[team["variant"] == BASELINE].set_index("n_predators")
    n_trials = sweeps[SWEEP].value("n_trials", "?")
    rows = []
    compared = [v for v in dict.fromkeys(team["variant"]) if v.split(",")[0] == IMPROVED]
    for variant in compared:
        mine = team[team["variant"] == variant].set_index("n_predators")
        t = trend(sweeps, variant)
        pair = team[team["variant"].isin([variant, BASELINE])]
        low_cells = pair[pair["completion"] < ENOUGH]
        censoring = (
            f"fewer than {ENOUGH:.0%} of the trials completed in: {_short(low_cells)}"
            if len(low_cells)
            else f"every cell of both completed at least {ENOUGH:.0%} of its trials"
        )
        per_size = "; ".join(
            f"{n}: {_steps(r.km_median, limit)} vs {_steps(base.loc[n, 'km_median'], limit)} "
            f"steps, ratio {_ratio(r)}, completed {r.completion:.0%}/"
            f"{base.loc[n, 'completion']:.0%}, ratio of censored means "
            f"{r.censored_ratio:.2f}"
            for n, r in mine.iterrows()
        )
        measured = (
            f"Kaplan-Meier median execution time, {variant} vs conventional, ratio (95% CI), "
            f"completion, by team size: {per_size}; {n_trials} trials of at most {limit} "
            f"steps per run; {censoring}"
        )
        if t["sizes"]:
            measured += (
                f"; slope of log ratio on log team size over {_names(t['sizes'])} predators "
                f"{t['slope']:.3f} (95% CI {t['low']:.3f} to {t['high']:.3f})"
            )
        verdict = f"the advantage {t['verdict']} with team size"
        if len(t["sizes"]) < 2:
            verdict = "cannot say: fewer than two team sizes have both medians below the limit"
        elif t["unknown"]:
            verdict += (
                f" from {min(t['sizes'])} to {max(t['sizes'])} predators; at "
                f"{_names(t['unknown'])} a median is beyond the {limit}-step limit, so the "
                "ratio there is unknown"
            )
        elif GUIDED not in sweeps:
            verdict += f" from {min(t['sizes'])} to {max(t['sizes'])} predators"
        if GUIDED not in sweeps and len(t["sizes"]) >= 2:  # the small version, --all's
            verdict += (
                f" (`--all`'s small version, which stops at {max(team['n_predators'])} "
                "predators; `seqq reproduce --experiment scaling` runs 5 to 160 with trials "
                "long enough for all of them)"
            )
        rows.append(
            {
                "claim": f"the improved algorithm's advantage over conventional Q-learning "
                f"grows with the number of robots ({variant}; the abstract's motivation, the "
                "paper measures one team; Kaplan-Meier medians, so trials cut off at the "
                "limit count as longer, not as the limit)",
                "surround": "disc",
                "measured": measured,
                "verdict": verdict,
            }
        )
    return rows


def _names(values: list[int]) -> str:
    text = [str(v) for v in values]
    return text[0] if len(text) == 1 else ", ".join(text[:-1]) + " and " + text[-1]


def figure_scaling(sweeps: Mapping[str, Sweep], out: Path) -> list[str]:
    """Completion, Kaplan-Meier medians and their ratio to conventional, by size and density.

    Also writes the numbers drawn, ``tables/scaling.csv``. None without the team-size sweep.
    """
    if SWEEP not in sweeps:
        return []
    table = scaling_table(sweeps)
    (out / "tables").mkdir(exist_ok=True)
    table.to_csv(out / "tables" / "scaling.csv", index=False)
    limit = _limit(sweeps)
    plt = pyplot()
    fig, axes = plt.subplots(2, 3, figsize=(15, 8.4))
    guided = iter(("tab:green", "tab:olive", "tab:pink"))
    colors = {}
    for variant in dict.fromkeys(table["variant"]):
        algorithm = variant.split(",")[0]
        colors[variant] = algorithm_color(algorithm) if variant == algorithm else next(guided)
    for row, (series, x, xlabel) in enumerate(
        (
            ("team", "n_predators", "predators (preys 1:5, the paper's density)"),
            ("density", "density", f"robots per 100 area units ({PAPER_TEAM} predators)"),
        )
    ):
        part = table[table["series"] == series]
        a, b, c = axes[row]
        for variant in dict.fromkeys(part["variant"]):
            mine = part[part["variant"] == variant].sort_values(x)
            label = algorithm_label(variant) if "," not in variant else variant
            style = {"color": colors[variant], "label": label}
            known = mine[np.isfinite(mine["km_median"])]
            high = known["km_high"].clip(upper=limit)
            a.errorbar(known[x], known["km_median"],
                       yerr=[known["km_median"] - known["km_low"], high - known["km_median"]],
                       fmt="o-", capsize=3, **style)  # fmt: skip
            beyond = mine[~np.isfinite(mine["km_median"])]
            a.plot(beyond[x], [limit] * len(beyond), "^", color=colors[variant])
            b.plot(mine[x], mine["completion"], "o-", **style)
            if variant != BASELINE:
                ok = mine[np.isfinite(mine["km_ratio_high"])]
                ratio = ok["km_ratio_to_conventional"]
                errors = [ratio - ok["km_ratio_low"], ok["km_ratio_high"] - ratio]
                c.errorbar(ok[x], ratio, yerr=errors, fmt="o-", capsize=3, **style)
                c.plot(mine[x], mine["km_ratio_below"], "v", color=colors[variant])
        a.axhline(limit, color="grey", linestyle=":", label=f"step limit ({limit}; ^ beyond)")
        b.axhline(ENOUGH, color="grey", linestyle=":")
        c.axhline(1.0, color="grey", linestyle="--")
        a.set_ylabel("Kaplan-Meier median steps per trial (95% CI)")
        b.set_ylabel("share of trials completed")
        b.set_ylim(0, 1.02)
        c.set_ylabel("ratio of KM medians to conventional (95% CI; v: below)")
        for ax in (a, b, c):
            ax.set_xscale("log", base=2)
            ax.set_xlabel(xlabel)
            ax.grid(alpha=0.3)
        a.set_yscale("log")
        a.legend(fontsize=7)
    t = trend(sweeps)
    sizes = f" over {_names(t['sizes'])}" if t["sizes"] else ""
    fig.suptitle(
        f"Team size and density ({table['runs'].sum()} runs, trials of at most {limit} steps)"
        f"\nimproved's slope of log KM-median ratio on log team size{sizes}: "
        f"{t['slope']:.3f} (95% CI {t['low']:.3f} to {t['high']:.3f}), the advantage "
        f"{t['verdict']}"
    )
    fig.tight_layout()
    return [save_figure(fig, out / "figures" / "fig_scaling.png")]
