"""Small, pure statistics helpers for the report: summaries, bootstrap, rank test, bands."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = [
    "Summary",
    "bootstrap_median_ratio",
    "bootstrap_paired_ratio",
    "mann_whitney",
    "mean_band",
    "summarize",
]


@dataclass(frozen=True)
class Summary:
    """Median, quartiles, mean and count of a sample."""

    n: int
    median: float
    q1: float
    q3: float
    mean: float

    @property
    def iqr(self) -> float:
        """Interquartile range ``q3 - q1``."""
        return self.q3 - self.q1


def summarize(values: np.ndarray) -> Summary:
    """Median, quartiles and mean of ``values`` (nan for an empty sample)."""
    x = np.asarray(values, dtype=float)
    if x.size == 0:
        return Summary(0, math.nan, math.nan, math.nan, math.nan)
    q1, med, q3 = np.percentile(x, [25, 50, 75])
    return Summary(int(x.size), float(med), float(q1), float(q3), float(x.mean()))


def bootstrap_median_ratio(
    a: np.ndarray, b: np.ndarray, *, n_boot: int = 5000, level: float = 0.95, seed: int = 0
) -> tuple[float, float, float]:
    """Ratio of medians ``median(a) / median(b)`` with a percentile bootstrap interval.

    Each resample draws ``a`` and ``b`` independently with replacement.

    Returns:
        ``(ratio, low, high)``; nan when either sample is empty or ``b``'s median is 0.
    """
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    if a.size == 0 or b.size == 0 or np.median(b) == 0:
        return math.nan, math.nan, math.nan
    rng = np.random.default_rng(seed)
    ma = np.median(rng.choice(a, size=(n_boot, a.size)), axis=1)
    mb = np.median(rng.choice(b, size=(n_boot, b.size)), axis=1)
    ratios = ma[mb > 0] / mb[mb > 0]
    tail = (1.0 - level) / 2.0 * 100.0
    low, high = np.percentile(ratios, [tail, 100.0 - tail])
    return float(np.median(a) / np.median(b)), float(low), float(high)


def bootstrap_paired_ratio(
    a: np.ndarray, b: np.ndarray, *, n_boot: int = 5000, level: float = 0.95, seed: int = 0
) -> tuple[float, float, float]:
    """Ratio of means ``mean(a) / mean(b)`` of paired samples, with a bootstrap interval.

    Each resample draws the pairs ``(a[i], b[i])`` with replacement (a replicate's late and
    early trials, say). Sums run in one fixed order (accumulations), so the digits are the
    same on every CPU.

    Returns:
        ``(ratio, low, high)``; nan when the samples are empty or ``b`` sums to 0.
    """
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    if a.size == 0 or a.size != b.size or np.add.accumulate(b)[-1] == 0:
        return math.nan, math.nan, math.nan
    rng = np.random.default_rng(seed)
    pick = rng.integers(0, a.size, size=(n_boot, a.size))
    top = np.add.accumulate(a[pick], axis=1)[:, -1]
    bottom = np.add.accumulate(b[pick], axis=1)[:, -1]
    ratios = top[bottom > 0] / bottom[bottom > 0]
    tail = (1.0 - level) / 2.0 * 100.0
    low, high = np.percentile(ratios, [tail, 100.0 - tail])
    ratio = np.add.accumulate(a)[-1] / np.add.accumulate(b)[-1]
    return float(ratio), float(low), float(high)


def mann_whitney(a: np.ndarray, b: np.ndarray) -> tuple[float, float]:
    """Two-sided Mann-Whitney U test of ``a`` against ``b``: ``(U, p)``.

    Both are nan when a sample is empty or every value is equal.
    """
    from scipy.stats import mannwhitneyu

    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    if a.size == 0 or b.size == 0 or np.ptp(np.concatenate([a, b])) == 0:
        return math.nan, math.nan
    result = mannwhitneyu(a, b, alternative="two-sided")
    return float(result.statistic), float(result.pvalue)


def mean_band(
    samples: np.ndarray, z: float = 1.96, clip: tuple[float, float] | None = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Column means of ``samples`` (replicates x points, nan for missing) with a normal band.

    Args:
        samples: Replicates x points.
        z: Half-width of the band in standard errors (1.96: 95%).
        clip: The range the quantity can take; the band is cut to it.

    Returns:
        ``(mean, low, high)`` per column, ``mean -/+ z * standard error``.
    """
    x = np.asarray(samples, dtype=float)
    count = np.sum(~np.isnan(x), axis=0)
    filled = np.where(np.isnan(x), 0.0, x)
    total = filled.sum(axis=0)
    with np.errstate(invalid="ignore", divide="ignore"):
        mean = np.where(count > 0, total / count, np.nan)
        dev = np.where(np.isnan(x), 0.0, x - mean) ** 2
        var = np.where(count > 1, dev.sum(axis=0) / (count - 1), 0.0)
        se = np.where(count > 1, np.sqrt(var / np.maximum(count, 1)), 0.0)
    low, high = mean - z * se, mean + z * se
    if clip is not None:
        low, high = np.clip(low, *clip), np.clip(high, *clip)
    return mean, low, high
