"""Specification of seqq.sharing: expertise (eq. 12) and weighted strategy sharing (eqs. 13-15)."""

from __future__ import annotations

import re

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from seqq.sharing import EXPERTISE_MEASURES, expertise, team_weights, wss_mix, wss_weights

# --- eq. (12) ------------------------------------------------------------------------------


def test_paper_expertise_with_a_reward_in_the_current_trial():
    # r_i(T_n) > 0: e_i = sum_{t<T_n} r_i(t) + r_i(T_n) = 1.0 + 0.4
    e = expertise(np.array([1.0]), np.array([0.4]), 3)
    assert e.tolist() == pytest.approx([1.4])


def test_paper_expertise_divides_a_punishment_by_the_trial_and_keeps_its_sign():
    # r_i(T_n) < 0: e_i = 1.0 + (-0.6) / 3 = 0.8 (not 1.0 + |-0.6| / 3 = 1.2 as printed)
    e = expertise(np.array([1.0]), np.array([-0.6]), 3)
    assert e.tolist() == pytest.approx([0.8])
    assert e[0] < 1.0


def test_paper_expertise_for_a_team():
    past = np.array([1.0, 1.0, -0.4, 0.0])
    current = np.array([0.4, -0.6, -0.6, 0.0])
    # [1 + 0.4, 1 - 0.6 / 4, -0.4 - 0.6 / 4, 0 + 0]
    assert expertise(past, current, 4).tolist() == pytest.approx([1.4, 0.85, -0.55, 0.0])
    # in the first trial the punishment counts in full
    assert expertise(past, current, 1).tolist() == pytest.approx([1.4, 0.4, -1.0, 0.0])


def test_the_weight_of_a_punishment_decreases_with_the_trial():
    es = [expertise(np.zeros(1), np.array([-1.0]), t)[0] for t in (1, 2, 5, 10)]
    assert es == pytest.approx([-1.0, -0.5, -0.2, -0.1])


SIGNED = dict(
    past=np.array([1.0, -0.4]),
    current=np.array([0.2, -0.6]),
    past_pos=np.array([1.4, 0.2]),
    past_neg=np.array([0.4, 0.6]),
    current_pos=np.array([0.4, 0.2]),
    current_neg=np.array([0.2, 0.8]),
)


@pytest.mark.parametrize(
    ("measure", "expected"),
    [
        ("paper", [1.0 + 0.2, -0.4 - 0.6 / 2]),
        ("normal", [1.0 + 0.2, -0.4 - 0.6]),
        ("absolute", [1.4 + 0.4 + 0.4 + 0.2, 0.2 + 0.2 + 0.6 + 0.8]),
        ("positive", [1.4 + 0.4, 0.2 + 0.2]),
        ("negative", [0.4 + 0.2, 0.6 + 0.8]),
    ],
)
def test_every_expertise_measure_by_hand(measure, expected):
    s = SIGNED
    e = expertise(
        s["past"],
        s["current"],
        2,
        measure,
        past_pos=s["past_pos"],
        past_neg=s["past_neg"],
        current_pos=s["current_pos"],
        current_neg=s["current_neg"],
    )
    assert e.tolist() == pytest.approx(expected)


def test_measures_are_the_five_documented():
    assert EXPERTISE_MEASURES == ("paper", "normal", "absolute", "positive", "negative")


def test_unknown_measure_is_rejected_with_the_choices():
    message = (
        "measure must be one of paper, normal, absolute, positive, negative, actual value: 'mean'"
    )
    with pytest.raises(ValueError, match=re.escape(message)):
        expertise(np.zeros(2), np.zeros(2), 1, "mean")


# --- eq. (13), normalised ------------------------------------------------------------------


def _wss_weights_by_rows(e: np.ndarray, a: float) -> np.ndarray:
    """Eq. (13) row by row, each row's gains added in index order."""
    n = len(e)
    w = np.zeros((n, n))
    for i in range(n):
        gains = [e[j] - e[i] if e[j] - e[i] > 0.0 else 0.0 for j in range(n)]
        total = 0.0
        for g in gains:
            total += g
        for j in range(n):
            if total > 0.0:
                w[i, j] = a * gains[j] / total
        w[i, i] = 1.0 - a if total > 0.0 else 1.0
    return w


@given(
    st.lists(st.floats(-1e6, 1e6, allow_nan=False), min_size=0, max_size=30),
    st.floats(0.0, 1.0),
)
def test_wss_weights_are_eq_13_row_by_row_to_the_bit(e, a):
    e = np.array(e, dtype=float)
    assert wss_weights(e, a).tobytes() == _wss_weights_by_rows(e, a).tobytes()


def test_wss_weights_three_robots_by_hand():
    # e = [1, 2, 4], a = 0.5
    # robot 0: gains [0, 1, 3], sum 4 -> [1 - a, a * 1/4, a * 3/4]
    # robot 1: gains [0, 0, 2], sum 2 -> [0, 1 - a, a]
    # robot 2: most expert -> keeps its table
    w = wss_weights(np.array([1.0, 2.0, 4.0]), 0.5)
    expected = [[0.5, 0.125, 0.375], [0.0, 0.5, 0.5], [0.0, 0.0, 1.0]]
    np.testing.assert_allclose(w, expected, atol=1e-15)


def test_wss_weights_do_not_depend_on_the_order_of_the_robots():
    # the same team as above, listed as [4, 1, 2]
    w = wss_weights(np.array([4.0, 1.0, 2.0]), 0.5)
    expected = [[1.0, 0.0, 0.0], [0.375, 0.5, 0.125], [0.5, 0.0, 0.5]]
    np.testing.assert_allclose(w, expected, atol=1e-15)


def test_wss_weights_with_negative_expertise():
    # e = [-3, -1, -2], a = 0.2: robot 0 gains [0, 2, 1] -> [0.8, 0.2 * 2/3, 0.2 * 1/3]
    w = wss_weights(np.array([-3.0, -1.0, -2.0]), 0.2)
    expected = [[0.8, 0.4 / 3, 0.2 / 3], [0.0, 1.0, 0.0], [0.0, 0.2, 0.8]]
    np.testing.assert_allclose(w, expected, atol=1e-15)


def test_wss_weights_with_ties_share_between_the_tied_experts():
    # e = [0, 1, 1]: robot 0 gains [0, 1, 1]; the two experts learn from nobody
    w = wss_weights(np.array([0.0, 1.0, 1.0]), 0.5)
    np.testing.assert_allclose(w, [[0.5, 0.25, 0.25], [0, 1, 0], [0, 0, 1]], atol=1e-15)


@pytest.mark.parametrize("e", [[0.0, 0.0, 0.0], [2.5] * 4, [-1.0, -1.0], [7.0]])
def test_equal_expertise_gives_the_identity(e):
    np.testing.assert_array_equal(wss_weights(np.array(e), 0.5), np.eye(len(e)))


def test_impressibility_zero_gives_the_identity_and_one_gives_up_the_own_table():
    e = np.array([1.0, 2.0, 4.0])
    np.testing.assert_array_equal(wss_weights(e, 0.0), np.eye(3))
    w = wss_weights(e, 1.0)
    np.testing.assert_allclose(w, [[0.0, 0.25, 0.75], [0.0, 0.0, 1.0], [0.0, 0.0, 1.0]])


expertise_arrays = hnp.arrays(
    float,
    st.integers(1, 9),
    elements=st.floats(-1e3, 1e3, allow_subnormal=False) | st.sampled_from([-0.2, 0.0, 0.2, 1.0]),
)


@settings(max_examples=100, deadline=None)
@given(e=expertise_arrays, a=st.floats(0, 1))
def test_wss_weights_invariants(e, a):
    w = wss_weights(e, a)
    n = e.size
    assert w.shape == (n, n)
    assert np.all(w >= 0.0)
    np.testing.assert_allclose(w.sum(axis=1), np.ones(n), atol=1e-12)
    for i in range(n):
        above = e > e[i]
        # weight only from more expert robots
        assert np.all(w[i][~above & (np.arange(n) != i)] == 0.0)
        if not above.any():
            # the most expert robots keep their own tables
            assert w[i].tolist() == np.eye(n)[i].tolist()
        else:
            assert w[i, i] == pytest.approx(1.0 - a)
            # in proportion to the difference of expertise
            gains = (e - e[i])[above]
            np.testing.assert_allclose(w[i][above], a * gains / gains.sum(), atol=1e-12)


# --- eqs. (14)-(15): the sharing step ------------------------------------------------------


def test_wss_mix_by_hand():
    # e = [1, 2, 4], a = 0.5, one value per robot: Q = [0, 0.4, 0.8]
    # robot 0: 0.5 * 0 + 0.125 * 0.4 + 0.375 * 0.8 = 0.35
    # robot 1: 0.5 * 0.4 + 0.5 * 0.8 = 0.6; robot 2 keeps 0.8
    out = wss_mix(np.array([0.0, 0.4, 0.8]), np.array([1.0, 2.0, 4.0]), 0.5)
    np.testing.assert_allclose(out, [0.35, 0.6, 0.8], atol=1e-15)


# integer and half-integer expertise makes ties common, as equal reward sums are
small_expertise = st.integers(-40, 40).map(lambda k: k / 2.0)


@st.composite
def teams(draw):
    n = draw(st.integers(1, 7))
    e = np.array(draw(st.lists(small_expertise, min_size=n, max_size=n)))
    tail = draw(st.sampled_from([(), (8,), (3, 8)]))
    tables = draw(hnp.arrays(float, (n, *tail), elements=st.floats(-10, 10)))
    return e, tables


@settings(max_examples=100, deadline=None)
@given(team=teams(), a=st.sampled_from([0.0, 0.3, 0.5, 1.0]) | st.floats(0, 1))
def test_wss_mix_equals_the_weight_matrix_times_the_tables(team, a):
    e, tables = team
    out = wss_mix(tables, e, a)
    assert out.shape == tables.shape
    dense = np.tensordot(wss_weights(e, a), tables, axes=(1, 0))
    np.testing.assert_allclose(out, dense, atol=1e-9, rtol=1e-9)


def test_wss_mix_of_one_robot_is_its_table():
    tables = np.arange(8.0).reshape(1, 8)
    np.testing.assert_array_equal(wss_mix(tables, np.array([3.0]), 0.5), tables)


def test_wss_mix_does_not_modify_its_arguments():
    tables = np.array([[0.0, 1.0], [2.0, 3.0]])
    e = np.array([2.0, 1.0])
    wss_mix(tables, e, 0.5)
    assert tables.tolist() == [[0.0, 1.0], [2.0, 3.0]]
    assert e.tolist() == [2.0, 1.0]


def test_wss_mix_is_exact_when_expertise_differs_by_rounding_only():
    # Two robots that both earned 0.6, one as 0.2 + 0.2 + 0.2 = 0.6000000000000001.
    # Robot 1 (e = 0.6) is the less expert one: it keeps half its value and takes half of
    # robot 0's: 0.5 * 0.0 + 0.5 * 0.1 = 0.05 (wss_weights agrees). wss_mix gives 0.0625.
    e = np.array([0.2 + 0.2 + 0.2, 0.6])
    tables = np.array([[0.1], [0.0]])
    np.testing.assert_allclose(wss_weights(e, 0.5) @ tables, [[0.1], [0.05]])
    np.testing.assert_allclose(wss_mix(tables, e, 0.5), [[0.1], [0.05]], rtol=1e-9)


def _mix_by_expressions(q: np.ndarray, e: np.ndarray, a: float) -> np.ndarray:
    """wss_mix's walk down the levels, written with whole-array expressions (no in-place)."""
    order = np.argsort(e, kind="stable")
    levels, start = np.unique(e[order], return_index=True)
    bounds = [*start.tolist(), e.size]
    out = q.copy()
    gain, total = np.zeros(q.shape[1]), 0.0
    above_sum, above_count = np.zeros(q.shape[1]), 0
    for k in range(len(levels) - 1, -1, -1):
        members = order[bounds[k] : bounds[k + 1]]
        if k < len(levels) - 1:
            step = levels[k + 1] - levels[k]
            gain = gain + step * above_sum
            total = total + step * above_count
        if total > 0.0:
            out[members] = (1.0 - a) * q[members] + a * (gain / total)
        above_sum = above_sum + np.add.accumulate(q[members], axis=0)[-1]
        above_count += members.size
    return out


@pytest.mark.parametrize("ties", [False, True])
def test_wss_mix_in_place_gives_the_expressions_bits(ties: bool) -> None:
    """The levels of one robot are mixed in place: bit for bit the expressions' result."""
    rng = np.random.default_rng(7 + ties)
    for _ in range(60):
        n, width = int(rng.integers(1, 30)), int(rng.integers(1, 200))
        q = rng.normal(size=(n, width)) * 10.0 ** rng.integers(-6, 7, size=(n, width))
        q[rng.random((n, width)) < 0.3] = 0.0
        e = rng.integers(-2, 3, size=n).astype(float) if ties else rng.normal(size=n)
        a = float(rng.choice([0.0, 0.25, 0.5, 1.0]))
        got, want = wss_mix(q, e, a), _mix_by_expressions(q, e, a)
        assert np.array_equal(got.view(np.int64), want.view(np.int64))


# --- team weights --------------------------------------------------------------------------


def test_team_weights_by_hand():
    # e - min(e) = [0, 1, 3] -> [0, 1/4, 3/4]
    np.testing.assert_allclose(team_weights(np.array([1.0, 2.0, 4.0])), [0.0, 0.25, 0.75])
    # negative expertise: [-2, 0, -1] - (-2) = [0, 2, 1] -> [0, 2/3, 1/3]
    np.testing.assert_allclose(team_weights(np.array([-2.0, 0.0, -1.0])), [0.0, 2 / 3, 1 / 3])


@pytest.mark.parametrize("e", [[0.0] * 5, [-0.7] * 3, [4.0]])
def test_team_weights_are_uniform_when_everyone_is_equally_expert(e):
    np.testing.assert_allclose(team_weights(np.array(e)), np.full(len(e), 1.0 / len(e)))


@settings(max_examples=100, deadline=None)
@given(e=expertise_arrays)
def test_team_weights_are_non_negative_and_sum_to_one(e):
    w = team_weights(e)
    assert w.shape == e.shape
    assert np.all(w >= 0.0)
    assert w.sum() == pytest.approx(1.0, abs=1e-12)
    # more expertise, at least as much weight
    order = np.argsort(e, kind="stable")
    assert np.all(np.diff(w[order]) >= -1e-15)
