"""Statistics helpers of the report, by hand."""

from __future__ import annotations

import math

import numpy as np
import pytest

from seqq.experiments.stats import bootstrap_median_ratio, mann_whitney, mean_band, summarize


def test_summarize_by_hand() -> None:
    s = summarize(np.array([1.0, 2.0, 3.0, 4.0, 100.0]))
    assert (s.n, s.median, s.q1, s.q3, s.mean) == (5, 3.0, 2.0, 4.0, 22.0)
    assert s.iqr == 2.0
    assert math.isnan(summarize(np.array([])).median)


def test_bootstrap_ratio_brackets_the_point_estimate() -> None:
    rng = np.random.default_rng(0)
    a, b = rng.normal(50, 5, 40), rng.normal(100, 10, 40)
    ratio, low, high = bootstrap_median_ratio(a, b)
    assert ratio == pytest.approx(np.median(a) / np.median(b))
    assert low < ratio < high < 1.0
    assert bootstrap_median_ratio(a, b) == (ratio, low, high)  # seeded: reproducible
    assert all(math.isnan(v) for v in bootstrap_median_ratio(a, np.array([])))


def test_mann_whitney_separated_and_equal_samples() -> None:
    u, p = mann_whitney(np.arange(10.0), np.arange(10.0) + 100)
    assert u == 0.0 and p < 0.001
    assert all(math.isnan(v) for v in mann_whitney(np.ones(5), np.ones(5)))


def test_mean_band_with_missing_values_and_clip() -> None:
    x = np.array([[1.0, 2.0, np.nan], [3.0, np.nan, np.nan]])
    mean, low, high = mean_band(x)
    assert mean[0] == 2.0 and mean[1] == 2.0 and math.isnan(mean[2])
    se = math.sqrt(2.0) / math.sqrt(2.0)  # sd of [1, 3] is sqrt(2), n = 2
    assert low[0] == pytest.approx(2.0 - 1.96 * se) and high[0] == pytest.approx(2.0 + 1.96 * se)
    assert low[1] == high[1] == 2.0  # one value: no band
    _, low, _ = mean_band(x, clip=(1.5, 10.0))
    assert low[0] == 1.5
