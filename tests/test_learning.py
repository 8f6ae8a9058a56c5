"""Specification of seqq.learning: eq. (11), the weights of eqs. (2)-(3), the epsilon schedule."""

from __future__ import annotations

from collections import Counter
from fractions import Fraction

import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from seqq.learning import (
    action_weights,
    epsilon_at,
    mean_action_weights,
    q_update,
    sample_action,
)

# --- eq. (11) ------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("q", "r", "next_max", "alpha", "gamma", "expected"),
    [
        # 0.7 * 0.5 + 0.3 * (0.2 + 0.95 * 1.0) = 0.35 + 0.345
        (0.5, 0.2, 1.0, 0.3, 0.95, 0.695),
        # a new rule, approaching a prey, next state S_0: 0.3 * 0.2
        (0.0, 0.2, 0.0, 0.3, 0.95, 0.06),
        # moving away: 0.7 * 0.1 + 0.3 * (-0.2 + 0.95 * 0.4) = 0.07 + 0.054
        (0.1, -0.2, 0.4, 0.3, 0.95, 0.124),
        # alpha = 0 learns nothing
        (0.42, 0.2, 1.0, 0.0, 0.95, 0.42),
        # alpha = 1 forgets the old value: 0.2 + 0.5 * 2
        (7.0, 0.2, 2.0, 1.0, 0.5, 1.2),
        # gamma = 0 ignores the future: 0.7 * 0.5 + 0.3 * 0.2
        (0.5, 0.2, 100.0, 0.3, 0.0, 0.41),
    ],
)
def test_q_update_by_hand(q, r, next_max, alpha, gamma, expected):
    assert q_update(q, r, next_max, alpha, gamma) == pytest.approx(expected, abs=1e-12)


@settings(max_examples=100, deadline=None)
@given(
    q=st.floats(-10, 10),
    r=st.floats(-1, 1),
    alpha=st.floats(0.01, 1),
    gamma=st.floats(0, 0.99),
)
def test_fixed_point_of_eq_11_is_r_over_one_minus_gamma(q, r, alpha, gamma):
    # repeating a self-transition with reward r converges to r / (1 - gamma)
    star = r / (1 - gamma)
    assert q_update(star, r, star, alpha, gamma) == pytest.approx(star, abs=1e-9)
    # and every update moves q by the fraction alpha of the way to the target
    target = r + gamma * star
    new = q_update(q, r, star, alpha, gamma)
    assert new - q == pytest.approx(alpha * (target - q), abs=1e-9)


# --- eqs. (2)-(3): weights -----------------------------------------------------------------


def test_weights_of_a_single_best_action_by_hand():
    # epsilon 0.4, N = 4: every action 0.1, the best one 0.1 + 0.6
    assert action_weights([0.0, 0.3, 0.1, -1.0], 0.4) == pytest.approx([0.1, 0.7, 0.1, 0.1])


def test_ties_split_the_greedy_share_evenly():
    # epsilon 0.5, N = 8: every action 1/16; three tied best share 0.5 -> 1/16 + 1/6 each
    q = [0.2, 0.0, 0.2, 0.0, 0.0, 0.2, 0.0, -0.1]
    w = action_weights(q, 0.5)
    best = 1 / 16 + 1 / 6
    assert w == pytest.approx([best, 1 / 16, best, 1 / 16, 1 / 16, best, 1 / 16, 1 / 16])


@settings(max_examples=200, deadline=None)
@given(
    rows=st.integers(1, 8).flatmap(
        lambda n: st.lists(
            # few distinct values, so ties are frequent
            st.lists(st.sampled_from([-1.0, 0.0, 0.1, 0.3, 1e-300, 2.5]), min_size=n, max_size=n),
            min_size=1,
            max_size=40,
        )
    ),
    epsilon=st.floats(0.0, 1.0),
)
def test_mean_weights_are_the_weights_added_row_by_row(rows, epsilon):
    total = [0.0] * len(rows[0])
    for row in rows:
        for k, w in enumerate(action_weights(row, epsilon)):
            total[k] += w
    assert mean_action_weights(rows, epsilon) == [w / len(rows) for w in total]  # same bits


def test_a_new_rule_has_uniform_weights_like_r0():
    assert action_weights([0.0] * 8, 0.5) == pytest.approx([1 / 8] * 8)
    assert action_weights([0.0] * 8, 0.0) == pytest.approx([1 / 8] * 8)


def test_epsilon_zero_is_greedy_and_epsilon_one_is_uniform():
    q = [0.0, 0.1, 0.5, 0.2]
    assert action_weights(q, 0.0) == [0.0, 0.0, 1.0, 0.0]
    assert action_weights(q, 1.0) == pytest.approx([0.25] * 4)


def test_weight_of_the_best_action_grows_as_epsilon_decays():
    # Figure 5: the weight of the learned action grows towards 1
    q = [0.0, 0.3, 0.1, 0.0, 0.0, 0.0, 0.0, 0.0]
    best = [action_weights(q, eps)[1] for eps in (0.5, 0.3, 0.1, 0.01, 0.0)]
    assert best == sorted(best)
    assert best[0] == pytest.approx(0.5 / 8 + 0.5)
    assert best[-1] == 1.0


q_values = st.lists(
    st.sampled_from([-0.2, -0.1, 0.0, 0.06, 0.1, 0.2]) | st.floats(-5, 5), min_size=1, max_size=12
)


@settings(max_examples=100, deadline=None)
@given(q=q_values, epsilon=st.floats(0, 1))
def test_weights_sum_to_one_and_favour_the_best(q, epsilon):
    w = action_weights(q, epsilon)
    assert len(w) == len(q)
    assert sum(w) == pytest.approx(1.0, abs=1e-12)
    assert min(w) >= epsilon / len(q) - 1e-15
    best = max(q)
    for k in range(len(q)):
        if q[k] == best:
            assert w[k] == pytest.approx(w[q.index(best)])
        else:
            assert w[k] == pytest.approx(epsilon / len(q))


# --- sample_action -------------------------------------------------------------------------


def grid_distribution(q: list[float], epsilon: float, m: int) -> list[Fraction]:
    """The fraction of the grid ``u = (k + 1/2) / m`` that maps to each action."""
    counts = Counter(sample_action(q, epsilon, (k + 0.5) / m) for k in range(m))
    return [Fraction(counts[a], m) for a in range(len(q))]


@pytest.mark.parametrize(
    ("q", "epsilon"),
    [
        ([0.2, 0.0, 0.2, 0.0, 0.0, 0.2, 0.0, -0.1], 0.5),  # 3 ties
        ([0.0, 0.3, 0.1, -1.0, 0.0, 0.0, 0.0, 0.0], 0.5),  # one best
        ([0.0] * 8, 0.5),  # all tied: uniform
        ([0.0, 0.3, 0.1, -1.0, 0.0, 0.0, 0.0, 0.0], 0.0),  # greedy
        ([0.2, 0.0, 0.2, 0.0, 0.0, 0.2, 0.0, -0.1], 0.0),  # greedy over 3 ties
        ([0.2, 0.0, 0.2, 0.0, 0.0, 0.2, 0.0, -0.1], 1.0),  # uniform
        ([0.2, 0.1, 0.2, 0.2], 0.25),  # N = 4, 3 ties
        ([0.5], 0.5),  # N = 1
    ],
)
def test_sample_action_over_a_uniform_grid_reproduces_action_weights_exactly(q, epsilon):
    # every boundary of the inverse CDF (multiples of epsilon / N and epsilon + (1 - epsilon)
    # * j / ties) is a multiple of 1/4800 for these cases, so the grid fractions are exact
    m = 4800
    dist = grid_distribution(q, epsilon, m)
    weights = action_weights(q, epsilon)
    for a in range(len(q)):
        assert float(dist[a]) == pytest.approx(weights[a], abs=1e-12), a


@settings(max_examples=25, deadline=None)
@given(
    q=st.lists(st.sampled_from([0.0, 0.1, 0.2]), min_size=1, max_size=8),
    epsilon=st.sampled_from([0.0, 0.1, 0.25, 0.5, 0.75, 0.9, 1.0]),
)
def test_sample_action_grid_matches_weights_up_to_grid_resolution(q, epsilon):
    m = 2_000
    dist = grid_distribution(q, epsilon, m)
    weights = action_weights(q, epsilon)
    for a in range(len(q)):
        # an action owns at most two intervals of u (one where u < epsilon, one in the greedy
        # part); each holds its length times m grid points, +- 1
        assert abs(float(dist[a]) - weights[a]) <= 2.0 / m + 1e-12


@settings(max_examples=100, deadline=None)
@given(q=q_values, epsilon=st.floats(0, 1), u=st.floats(0, 1, exclude_max=True))
@example(q=[-0.2, -0.1], epsilon=5e-324, u=0.0)  # epsilon / n underflows to 0
def test_sample_action_returns_a_valid_action_with_positive_weight(q, epsilon, u):
    a = sample_action(q, epsilon, u)
    assert 0 <= a < len(q)
    assert action_weights(q, epsilon)[a] > 0.0


def test_sample_action_by_hand():
    q = [0.0, 0.3, 0.1, 0.3]
    # u < epsilon = 0.4: uniform pick int(u / 0.4 * 4)
    assert sample_action(q, 0.4, 0.0) == 0
    assert sample_action(q, 0.4, 0.15) == 1
    assert sample_action(q, 0.4, 0.39) == 3
    # u >= epsilon: v = (u - 0.4) / 0.6 picks among the ties [1, 3]
    assert sample_action(q, 0.4, 0.4) == 1
    assert sample_action(q, 0.4, 0.69) == 1  # v = 0.483
    assert sample_action(q, 0.4, 0.71) == 3  # v = 0.517
    assert sample_action(q, 0.4, 0.999999) == 3


def test_epsilon_zero_always_picks_the_single_best():
    q = [0.0, 0.0, 0.06, 0.0]
    assert {sample_action(q, 0.0, k / 100) for k in range(100)} == {2}


# --- epsilon schedule ----------------------------------------------------------------------


@pytest.mark.parametrize(
    ("trial", "expected"),
    [
        (1, 0.5),
        (2, 0.475),  # 0.5 * 0.95
        (3, 0.45125),  # 0.5 * 0.95^2
        (10, 0.5 * 0.95**9),  # 0.3151: "still 0.32 after 10 trials" (NOTES)
        (11, 0.29936846961918935),  # 0.5 * 0.95^10
    ],
)
def test_epsilon_at_by_hand(trial, expected):
    assert epsilon_at(trial, 0.5, 0.95, 0.01) == pytest.approx(expected, rel=1e-12)


def test_epsilon_floor_is_respected():
    # 0.5 * 0.5^(T-1): 0.5, 0.25, 0.125, 0.0625 -> floor 0.1 from trial 4 on
    assert [epsilon_at(t, 0.5, 0.5, 0.1) for t in range(1, 7)] == [0.5, 0.25, 0.125, 0.1, 0.1, 0.1]
    assert epsilon_at(10_000, 0.5, 0.95, 0.01) == 0.01


def test_no_decay_keeps_epsilon():
    assert {epsilon_at(t, 0.3, 1.0, 0.0) for t in range(1, 50)} == {0.3}


@settings(max_examples=100, deadline=None)
@given(
    epsilon=st.floats(0, 1),
    decay=st.floats(0.01, 1),
    fraction=st.floats(0, 1),
    trial=st.integers(1, 500),
)
def test_epsilon_is_non_increasing_and_within_floor_and_start(epsilon, decay, fraction, trial):
    minimum = fraction * epsilon
    now = epsilon_at(trial, epsilon, decay, minimum)
    later = epsilon_at(trial + 1, epsilon, decay, minimum)
    assert minimum <= later <= now <= epsilon


def _sample_by_ties(q, epsilon, u):
    """sample_action as first written: the list of the best actions, then the u-th of them."""
    n = len(q)
    if u < epsilon and epsilon / n > 0.0:
        return min(int(u / epsilon * n), n - 1)
    best = max(q)
    ties = [k for k in range(n) if q[k] == best]
    if len(ties) == 1:
        return ties[0]
    v = (u - epsilon) / (1.0 - epsilon)
    return ties[min(int(v * len(ties)), len(ties) - 1)]


@settings(max_examples=300, deadline=None)
@given(
    q=st.lists(st.sampled_from([0.0, -0.0, 0.2, -0.2, 0.3, 1e-300]), min_size=1, max_size=9),
    epsilon=st.floats(0, 1),
    u=st.floats(0, 1, exclude_max=True),
)
def test_sample_action_picks_the_tie_the_list_of_ties_picks(q, epsilon, u):
    assert sample_action(q, epsilon, u) == _sample_by_ties(q, epsilon, u)
    assert sample_action(tuple(q), epsilon, u) == _sample_by_ties(q, epsilon, u)
