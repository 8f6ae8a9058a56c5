"""Execution times cut off by a step limit: the Kaplan-Meier estimate and its median.

A trial that reaches its step limit has not finished: its execution time is only known to be
longer than the limit (right-censored). Counting it at the limit, as a mean over trials does,
pulls a slow algorithm's time down towards the limit, and so pulls a ratio of two algorithms
towards 1. The Kaplan-Meier estimate of the share of trials still running after ``t`` steps,

    S(t) = prod over completion times t_j <= t of (1 - d_j / n_j)

(``d_j`` trials completed at ``t_j``, ``n_j`` still running just before it; a trial cut off
at the limit stays in ``n_j`` up to the limit), uses a censored trial for what it says: it
had not finished by then. Its median, the first time at which ``S`` is at most 1/2 (the
convention of lifelines' ``median_survival_time_``), is defined whenever at least half of the
trials completed, and is then the same as the median of the trials' times with the censored
ones counted as longer than every completed one; when fewer than half completed, it is only
known to be beyond the limit (:data:`math.inf` here).

The trials of one run are not independent (they share the run's learning), so the interval
of a median is a percentile bootstrap over runs: each resample draws whole runs with
replacement, as weights on their trials (:func:`km_median_boot`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

__all__ = [
    "interval",
    "kaplan_meier",
    "km_median",
    "km_median_boot",
    "km_median_interval",
    "km_median_of_runs",
    "km_median_ratio",
]

#: Survival within this relative distance of 1/2 counts as 1/2 (a product of exact
#: fractions such as 3/4 * 2/3 may land a rounding error above it).
_HALF = 0.5 * (1.0 + 1e-12)


def _sorted(times: np.ndarray, completed: np.ndarray) -> np.ndarray:
    """The order that puts times ascending, a completion before a cut-off at the same time."""
    return np.lexsort((~completed, times))


def _check(times: Sequence[float] | np.ndarray, completed: Sequence[bool] | np.ndarray) -> tuple:
    t = np.asarray(times, dtype=float)
    e = np.asarray(completed, dtype=bool)
    if t.shape != e.shape or t.ndim != 1:
        raise ValueError(
            "times and completed must be 1-d arrays of one length, actual value: "
            f"shapes {t.shape} and {e.shape}"
        )
    if t.size and (not np.all(np.isfinite(t)) or t.min() < 0):
        raise ValueError(f"times must be finite and >= 0, actual value: {t[~(t >= 0)][:3]}")
    return t, e


def kaplan_meier(
    times: Sequence[float] | np.ndarray, completed: Sequence[bool] | np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """The Kaplan-Meier estimate of the share of trials still running.

    Args:
        times: Each trial's steps (its execution time, or the limit it reached).
        completed: Whether it completed (False: cut off at ``times``).

    Returns:
        ``(t, s)``: the distinct completion times, ascending, and the estimate just after
        each; before ``t[0]`` it is 1, and it holds its last value after ``t[-1]``.
    """
    t, e = _check(times, completed)
    at = np.unique(t[e])
    # trials still running just before each time, and trials completed at it
    running = t.size - np.searchsorted(np.sort(t), at, side="left")
    done = np.searchsorted(np.sort(t[e]), at, side="right") - np.searchsorted(
        np.sort(t[e]), at, side="left"
    )
    return at, np.cumprod(1.0 - done / running)


def km_median(
    times: Sequence[float] | np.ndarray, completed: Sequence[bool] | np.ndarray
) -> float:
    """The Kaplan-Meier median: the first time at which at most half are still running.

    Returns:
        That time; :data:`math.inf` when more than half are still running at the last
        completion (the median is beyond what the trials show), nan for no trials.
    """
    t, s = kaplan_meier(times, completed)
    if np.asarray(times).size == 0:
        return math.nan
    below = np.flatnonzero(s <= _HALF)
    return float(t[below[0]]) if below.size else math.inf


def km_median_boot(
    runs: Sequence[tuple[np.ndarray, np.ndarray]],
    *,
    n_boot: int = 2000,
    rng: np.random.Generator,
) -> np.ndarray:
    """Kaplan-Meier medians of ``n_boot`` resamples of whole runs.

    Args:
        runs: Each run's ``(times, completed)`` of its trials.
        n_boot: Resamples.
        rng: Draws the resamples: each picks ``len(runs)`` runs with replacement.

    Returns:
        ``n_boot`` medians (:data:`math.inf` where a resample's median is beyond its trials).
    """
    if not runs:
        return np.full(n_boot, math.nan)
    sizes = [len(np.asarray(t)) for t, _ in runs]
    t = np.concatenate([np.asarray(t, dtype=float) for t, _ in runs])
    e = np.concatenate([np.asarray(c, dtype=bool) for _, c in runs])
    owner = np.repeat(np.arange(len(runs)), sizes)
    order = _sorted(t, e)
    t, e, owner = t[order], e[order], owner[order]
    # how often each run is drawn, as a weight on each of its trials, one row per resample
    counts = rng.multinomial(len(runs), np.full(len(runs), 1.0 / len(runs)), size=n_boot)
    w = counts[:, owner].astype(float)
    # trials in sort order, one at a time: tied completions telescope to (1 - d / n), and a
    # cut-off at a completion's time is still running then (it sorts after)
    running = np.cumsum(w[:, ::-1], axis=1)[:, ::-1]
    with np.errstate(invalid="ignore", divide="ignore"):
        factor = np.where(running > 0, 1.0 - w * e / running, 1.0)
    s = np.cumprod(factor, axis=1)
    hit = s <= _HALF
    first = hit.argmax(axis=1)
    return np.where(hit.any(axis=1), t[first], math.inf)


def interval(values: np.ndarray, level: float = 0.95) -> tuple[float, float]:
    """Percentile interval of resampled values that may be infinite (order statistics).

    nan values (a resample without an answer) drop out.
    """
    values = values[~np.isnan(values)]
    if values.size == 0:
        return math.nan, math.nan
    tail = (1.0 - level) / 2.0
    low, high = np.quantile(values, [tail, 1.0 - tail], method="inverted_cdf")
    return float(low), float(high)


def km_median_interval(
    runs: Sequence[tuple[np.ndarray, np.ndarray]],
    *,
    n_boot: int = 2000,
    level: float = 0.95,
    seed: int = 0,
) -> tuple[float, float, float]:
    """The Kaplan-Meier median of all the runs' trials with a bootstrap interval over runs.

    Returns:
        ``(median, low, high)``; a bound is :data:`math.inf` when that share of the resamples
        has its median beyond the trials.
    """
    if not runs:
        return math.nan, math.nan, math.nan
    boots = km_median_boot(runs, n_boot=n_boot, rng=np.random.default_rng(seed))
    return (km_median_of_runs(runs), *interval(boots, level))


def km_median_ratio(
    a: Sequence[tuple[np.ndarray, np.ndarray]],
    b: Sequence[tuple[np.ndarray, np.ndarray]],
    *,
    n_boot: int = 2000,
    level: float = 0.95,
    seed: int = 0,
) -> tuple[float, float, float]:
    """The ratio of Kaplan-Meier medians, ``a``'s over ``b``'s, with a bootstrap interval.

    Each resample draws ``a``'s runs and ``b``'s independently, with replacement.

    Returns:
        ``(ratio, low, high)``: the ratio is nan when both medians are beyond the trials, 0
        or inf when one is; resamples where both are drop out of the interval.
    """
    if not a or not b:
        return math.nan, math.nan, math.nan
    rng = np.random.default_rng(seed)
    ma = km_median_boot(a, n_boot=n_boot, rng=rng)
    mb = km_median_boot(b, n_boot=n_boot, rng=rng)
    with np.errstate(invalid="ignore", divide="ignore"):
        ratios = ma / mb
        point = km_median_of_runs(a) / km_median_of_runs(b)
    return (float(point), *interval(ratios, level))


def km_median_of_runs(runs: Sequence[tuple[np.ndarray, np.ndarray]]) -> float:
    """:func:`km_median` of the trials of all the runs, each run's ``(times, completed)``."""
    if not runs:
        return math.nan
    t = np.concatenate([np.asarray(t, dtype=float) for t, _ in runs])
    e = np.concatenate([np.asarray(c, dtype=bool) for _, c in runs])
    return km_median(t, e)
