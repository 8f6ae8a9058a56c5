"""Why improved gets slower over trials: the report section that answers it from the data.

In the paper's experiment, conventional's execution time falls over the 50 trials, but
improved's rises (from about 85 to 140 steps). Each suspect is turned off on its own, on the
seeds of the paper's sweeps:

- learning: ``alpha = 0`` (every rule stays uniform; K still guides), in
  ``batch/curve-causes.toml``;
- the greedier action choice as epsilon decays: epsilon held at 0.5 (``epsilon_decay = 1``),
  in the same file;
- K's pick rule, which sends every predator that senses nothing to the least-claimed target,
  so that a single target in K draws the whole idle team: ``guide_limit`` 4 and 8 (at most
  that many predators track or head for one target; the others search), in
  ``batch/guide-limit.toml``.

WSS and the sequential order are the ablation's steps (``batch/ablation.toml``): the rise is
there already with K and a shared table alone (``shared_kb``). Forgetting by age
(``target_ttl``) left it as it was in a first look, so it is not swept here.

The section's table gives, per surround rule and variant, the mean execution time of the
first and the last trials, the rise (the ratio of those means, with a bootstrap 95% interval
over the replicates) and the completion; its claims rows say which suspect the rise needs,
computed from that table.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import pandas as pd

from seqq.experiments.figures import pyplot, save_figure
from seqq.experiments.stats import bootstrap_paired_ratio, mean_band

if TYPE_CHECKING:
    from seqq.experiments.report import Sweep

__all__ = ["SWEEPS", "claims_rows", "curve_table", "draw_curves", "variant_curves"]

#: The sweeps this section reads: the paper's (the reference) and the two of the suspects.
SWEEPS = {"curve_causes": "curve-causes.toml", "guide_limit": "guide-limit.toml"}
#: The sweep of each surround rule that holds the paper's settings.
REFERENCE = {"disc": "paper", "hull": "paper_hull"}
#: Trials averaged at each end of the curve (fewer when a run has fewer than twice as many).
ENDS = 5
#: Trials per point of the figure's curves.
BLOCK = 5
_NO_LIMIT = "paper's rule"


def _label(row: pd.Series) -> str:
    """A variant's name, from the parameters its sweep varied."""
    if "guide_limit" in row and not pd.isna(row["guide_limit"]):
        return f"guide_limit {int(row['guide_limit'])}"
    if row.get("alpha", 0.3) == 0.0:
        return "no learning (alpha 0)"
    if row.get("epsilon_decay", 0.95) == 1.0:
        return "epsilon held at 0.5"
    return _NO_LIMIT


def _labels(trials: pd.DataFrame) -> pd.Series:
    """:func:`_label` of every row, computed once per distinct setting of the parameters."""
    keys = [c for c in ("guide_limit", "alpha", "epsilon_decay") if c in trials.columns]
    if not keys:
        return pd.Series(_NO_LIMIT, index=trials.index, dtype=object)
    settings = trials[keys].drop_duplicates()
    settings = settings.assign(variant=settings.apply(_label, axis=1))
    # a left merge keeps the rows' order (and matches missing values to missing values)
    variant = trials[keys].merge(settings, on=keys, how="left")["variant"]
    return variant.set_axis(trials.index)


def variant_curves(sweeps: Mapping[str, Sweep]) -> dict[str, dict[str, np.ndarray]]:
    """Per surround rule and variant: the execution time of each replicate's trials.

    The paper's settings (improved and conventional) come from the paper's sweeps, limited to
    the replicates (seeds) the suspects' sweeps ran; a rule whose sweeps were not run is left
    out.

    Returns:
        ``{surround: {variant: replicates x trials}}``.
    """
    curves: dict[str, dict[str, np.ndarray]] = {}
    ran = [sweeps[name] for name in SWEEPS if name in sweeps]
    if not ran:
        return curves
    replicates = set().union(*(set(s.trials["replicate"]) for s in ran))
    for surround, reference in REFERENCE.items():
        frames = []
        if reference in sweeps:
            trials = sweeps[reference].trials
            trials = trials[trials["replicate"].isin(replicates)]
            for algorithm in ("improved", "conventional"):
                frame = trials[trials["algorithm"] == algorithm].assign(variant=algorithm)
                frames.append(frame)
        for sweep in ran:
            trials = sweep.trials[sweep.trials["surround"] == surround]
            frames.append(trials.assign(variant=_labels(trials)))
        frames = [f for f in frames if len(f)]
        if not frames:
            continue
        curves[surround] = {}
        for variant, group in pd.concat(frames).groupby("variant", sort=False):
            table = group.pivot_table(index="replicate", columns="trial", values="steps")
            curves[surround][_variant_name(variant)] = table.to_numpy(dtype=float)
        curves[surround] = _ordered(curves[surround])
    return curves


def _variant_name(variant: str) -> str:
    return "improved" if variant == _NO_LIMIT else variant


def _ordered(variants: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    order = ["improved", "no learning (alpha 0)", "epsilon held at 0.5"]
    first = [v for v in order if v in variants]
    limits = sorted((v for v in variants if v.startswith("guide_limit")), key=_limit_of)
    rest = [v for v in variants if v not in first and v not in limits]
    return {v: variants[v] for v in [*first, *limits, *rest]}


def _limit_of(variant: str) -> int:
    return int(variant.split()[-1])


def _ends(n_trials: int) -> int:
    return max(1, min(ENDS, n_trials // 2))


def curve_table(sweeps: Mapping[str, Sweep], completed: bool = True) -> pd.DataFrame:
    """The section's table: per surround rule and variant, the curve's ends and its rise."""
    rows = []
    curves = variant_curves(sweeps)
    done = _completion(sweeps) if completed else {}
    for surround, variants in curves.items():
        for variant, steps in variants.items():
            k = _ends(steps.shape[1])
            first = steps[:, :k].mean(axis=1)
            last = steps[:, -k:].mean(axis=1)
            rise, low, high = bootstrap_paired_ratio(last, first)
            rows.append(
                {
                    "surround": surround,
                    "variant": variant,
                    "replicates": steps.shape[0],
                    f"first_{k}_trials": float(first.mean()),
                    f"last_{k}_trials": float(last.mean()),
                    "all_trials": float(steps.mean()),
                    "rise": rise,
                    "rise_ci_low": low,
                    "rise_ci_high": high,
                    "completed": done.get((surround, variant), math.nan),
                }
            )
    return pd.DataFrame(rows)


def _completion(sweeps: Mapping[str, Sweep]) -> dict[tuple[str, str], float]:
    """The share of trials completed, per surround rule and variant."""
    out: dict[tuple[str, str], float] = {}
    ran = [sweeps[name] for name in SWEEPS if name in sweeps]
    if not ran:
        return out
    replicates = set().union(*(set(s.trials["replicate"]) for s in ran))
    for surround, reference in REFERENCE.items():
        if reference in sweeps:
            trials = sweeps[reference].trials
            trials = trials[trials["replicate"].isin(replicates)]
            for algorithm, group in trials.groupby("algorithm", sort=False):
                out[(surround, algorithm)] = float(group["completed"].mean())
        for sweep in ran:
            trials = sweep.trials[sweep.trials["surround"] == surround]
            for variant, group in trials.groupby(_labels(trials), sort=False):
                out[(surround, _variant_name(variant))] = float(group["completed"].mean())
    return out


def draw_curves(sweeps: Mapping[str, Sweep], out: Path) -> list[str]:
    """The figure: execution time per trial of every variant, one panel per surround rule."""
    curves = variant_curves(sweeps)
    if not curves:
        return []
    plt = pyplot()
    fig, axes = plt.subplots(1, len(curves), figsize=(6.2 * len(curves), 4.2), squeeze=False)
    styles = {"improved": ("C0", "-"), "conventional": ("C3", "-")}
    block = BLOCK
    others = iter([("C2", "--"), ("C4", "--"), ("C1", ":"), ("C5", ":"), ("C6", "-.")])
    for ax, (surround, variants) in zip(axes[0], curves.items(), strict=True):
        for variant, steps in variants.items():
            if variant not in styles:
                styles[variant] = next(others, ("C7", "-."))
            color, line = styles[variant]
            n = steps.shape[1] // block * block or steps.shape[1]
            size = block if n >= block else 1
            blocks = steps[:, :n].reshape(steps.shape[0], -1, size).mean(axis=2)
            mean, low, high = mean_band(blocks, clip=(1.0, math.inf))
            middle = np.arange(blocks.shape[1]) * size + (size + 1) / 2
            ax.plot(middle, mean, color=color, linestyle=line, marker=".", label=variant)
            ax.fill_between(middle, low, high, color=color, alpha=0.12, linewidth=0)
        ax.set_title(f"{surround} surround rule")
        ax.set_xlabel(f"trial (means of blocks of {block})")
        ax.set_ylabel("execution time (steps, log scale)")
        ax.set_yscale("log")
        ax.grid(alpha=0.3)
    axes[0][0].legend(fontsize=8)
    fig.tight_layout()
    tables = out / "tables"
    tables.mkdir(parents=True, exist_ok=True)
    curve_table(sweeps).to_csv(tables / "learning_curve.csv", index=False)
    return [save_figure(fig, out / "figures" / "learning_curve_causes.png")]


def _row(table: pd.DataFrame, surround: str, variant: str) -> pd.Series | None:
    hit = table[(table["surround"] == surround) & (table["variant"] == variant)]
    return None if hit.empty else hit.iloc[0]


def _rise_text(row: pd.Series) -> str:
    return f"{row['rise']:.2f} [{row['rise_ci_low']:.2f}, {row['rise_ci_high']:.2f}]"


def _trend(row: pd.Series) -> str:
    if row["rise_ci_low"] > 1.0:
        return "rises"
    if row["rise_ci_high"] < 1.0:
        return "falls"
    return "flat"


def claims_rows(sweeps: Mapping[str, Sweep]) -> list[dict[str, str]]:
    """The section's rows of the claims table, each verdict computed from :func:`curve_table`.

    Empty when the suspects' sweeps were not run.
    """
    if not any(name in sweeps for name in SWEEPS):
        return []
    table = curve_table(sweeps)
    rows = []
    for surround in REFERENCE:
        base = _row(table, surround, "improved")
        if base is None:
            continue
        suspects = [
            (variant, _row(table, surround, variant))
            for variant in table[table["surround"] == surround]["variant"]
            if variant not in ("improved", "conventional")
        ]
        suspects = [(v, r) for v, r in suspects if r is not None]
        measured = [f"improved (paper's settings): rise {_rise_text(base)}, {_trend(base)}"]
        measured += [f"{v}: rise {_rise_text(r)}, {_trend(r)}" for v, r in suspects]
        removes = [v for v, r in suspects if _trend(r) != "rises"]
        if _trend(base) != "rises":
            verdict = "no rise to explain here"
        elif removes:
            verdict = "the rise goes away with: " + "; ".join(removes)
        else:
            verdict = "no suspect removes the rise"
        rows.append(
            {
                "claim": "(beyond the paper) why improved's execution time changes over trials: "
                f"the rise is the mean of the last {ENDS} trials over the first {ENDS}, with a "
                "95% bootstrap interval",
                "surround": surround,
                "measured": "; ".join(measured),
                "verdict": verdict,
            }
        )
        limited = [(v, r) for v, r in suspects if v.startswith("guide_limit")]
        conventional = _row(table, surround, "conventional")
        if limited:
            best_v, best = min(limited, key=lambda item: item[1]["all_trials"])
            text = (
                f"improved {base['all_trials']:.0f} steps, {base['completed']:.0%} completed; "
                f"{best_v}: {best['all_trials']:.0f} steps, {best['completed']:.0%} completed"
            )
            if conventional is not None:
                text += (
                    f"; conventional {conventional['all_trials']:.0f} steps, "
                    f"{conventional['completed']:.0%} completed"
                )
            better = best["all_trials"] < base["all_trials"]
            more = best["completed"] >= base["completed"]
            rows.append(
                {
                    "claim": "(beyond the paper) guide_limit, an option compatible with the "
                    "paper: mean execution time over all trials and trials completed",
                    "surround": surround,
                    "measured": text,
                    "verdict": f"{best_v} is "
                    + ("faster" if better else "not faster")
                    + (" and completes as many or more" if more else " but completes fewer"),
                }
            )
    return rows
