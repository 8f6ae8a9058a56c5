"""Kaplan-Meier estimates of censored execution times, against numbers computed by hand."""

from __future__ import annotations

import math

import numpy as np
import pytest

from seqq.experiments.survival import (
    kaplan_meier,
    km_median,
    km_median_boot,
    km_median_interval,
    km_median_ratio,
)


def test_the_estimate_by_hand() -> None:
    # times 2, 3, 3, 5+, 7, 9+ (+: cut off): 6 running before 2, one done: 5/6; at 3,
    # 5 running, 2 done: 5/6 * 3/5 = 1/2; the cut-off at 5 leaves 2 running before 7, one
    # done: 1/2 * 1/2 = 1/4
    t, s = kaplan_meier([3, 2, 5, 3, 9, 7], [True, True, False, True, False, True])
    assert t.tolist() == [2, 3, 7]
    assert s == pytest.approx([5 / 6, 1 / 2, 1 / 4])
    # S reaches 1/2 at 3 exactly: the median is 3 (the first time S <= 1/2)
    assert km_median([3, 2, 5, 3, 9, 7], [True, True, False, True, False, True]) == 3.0


def test_a_cut_off_at_a_completion_time_is_still_running_then() -> None:
    # 4 trials: done at 4, cut off at 4, done at 6, done at 8. At 4: 4 running, 1 done (3/4);
    # at 6: 2 running, 1 done (3/8); the median is 6
    _, s = kaplan_meier([4, 4, 6, 8], [True, False, True, True])
    assert s == pytest.approx([3 / 4, 3 / 8, 0.0])
    assert km_median([4, 4, 6, 8], [True, False, True, True]) == 6.0


def test_fewer_than_half_completed_puts_the_median_beyond_the_limit() -> None:
    assert km_median([10, 1000, 1000, 1000], [True, False, False, False]) == math.inf
    # with a step limit only, the median is the plain median when most completed
    times = np.array([12, 30, 7, 1000, 45, 1000, 22])
    done = times < 1000
    assert km_median(times, done) == np.sort(times)[3] == 30
    assert math.isnan(km_median([], []))


def test_it_agrees_with_scipy() -> None:
    from scipy.stats import CensoredData, ecdf

    rng = np.random.default_rng(3)
    times = rng.integers(1, 60, 200).astype(float)
    done = rng.random(200) < 0.7
    t, s = kaplan_meier(times, done)
    data = CensoredData(uncensored=times[done], right=times[~done])
    sf = ecdf(data).sf
    assert s == pytest.approx(sf.evaluate(t))


def test_the_weighted_bootstrap_is_the_median_of_the_resampled_runs() -> None:
    rng = np.random.default_rng(5)
    runs = [(rng.integers(5, 100, 4).astype(float), rng.random(4) < 0.6) for _ in range(6)]
    boots = km_median_boot(runs, n_boot=50, rng=np.random.default_rng(11))
    # the same resamples drawn again, the runs' trials repeated by their counts
    counts = np.random.default_rng(11).multinomial(6, np.full(6, 1 / 6), size=50)
    for k in range(50):
        t = np.concatenate([np.repeat(runs[r][0], c) for r, c in enumerate(counts[k])])
        e = np.concatenate([np.repeat(runs[r][1], c) for r, c in enumerate(counts[k])])
        assert boots[k] == km_median(t, e)


def test_intervals_and_ratios() -> None:
    fast = [(np.array([10.0, 12, 14]), np.ones(3, bool)) for _ in range(5)]
    slow = [(np.array([20.0, 24, 28]), np.ones(3, bool)) for _ in range(5)]
    assert km_median_interval(fast) == (12.0, 12.0, 12.0)
    assert km_median_ratio(fast, slow) == (0.5, 0.5, 0.5)
    never = [(np.array([50.0, 50]), np.zeros(2, bool)) for _ in range(4)]
    ratio, low, high = km_median_ratio(fast, never)
    assert (ratio, low, high) == (0.0, 0.0, 0.0)
    assert km_median_interval(never)[0] == math.inf


def test_bad_input_is_one_line() -> None:
    with pytest.raises(ValueError, match=r"one length, actual value: shapes \(2,\) and \(3,\)"):
        kaplan_meier([1, 2], [True, True, False])
    with pytest.raises(ValueError, match=r"times must be finite and >= 0, actual value"):
        kaplan_meier([1, -2], [True, True])
