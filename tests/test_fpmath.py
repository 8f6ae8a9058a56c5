from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import models.pursuit.kernel as kernel
from seqq import fpmath

angles = st.floats(-fpmath.MAX_ANGLE * 0.999, fpmath.MAX_ANGLE * 0.999, allow_nan=False)
small = st.floats(-20.0, 20.0, allow_nan=False)
coordinates = st.floats(-1e6, 1e6, allow_nan=False) | st.floats(allow_nan=False)


def ulps(a: float, b: float) -> float:
    """How many units in the last place of ``b`` separate ``a`` from it."""
    return abs(a - b) / math.ulp(b) if b != 0.0 else abs(a) / math.ulp(0.0)


@given(angles | small)
@settings(max_examples=400, deadline=None)
def test_sine_and_cosine_are_within_two_ulps_of_the_c_library(x: float) -> None:
    assert ulps(fpmath.sin(x), math.sin(x)) <= 2.0
    assert ulps(fpmath.cos(x), math.cos(x)) <= 2.0


@given(coordinates, coordinates)
@settings(max_examples=400, deadline=None)
def test_atan2_is_within_two_ulps_of_the_c_library(y: float, x: float) -> None:
    assert ulps(fpmath.atan2(y, x), math.atan2(y, x)) <= 2.0


@given(angles | small, coordinates, coordinates)
@settings(max_examples=300, deadline=None)
def test_the_compiled_functions_give_the_same_bits(x: float, y: float, z: float) -> None:
    assert kernel._sin(x) == fpmath.sin(x)
    assert kernel._cos(x) == fpmath.cos(x)
    assert kernel._sincos(x) == fpmath.sincos(x) == (fpmath.sin(x), fpmath.cos(x))
    got, want = kernel._atan2(y, z), fpmath.atan2(y, z)
    assert got == want and math.copysign(1.0, got) == math.copysign(1.0, want)


SPECIAL = [0.0, -0.0, 1.0, -1.0, 2.5, -3.0, 1e-300, -1e-310, 1e300, math.inf, -math.inf]


@pytest.mark.parametrize("y", SPECIAL)
@pytest.mark.parametrize("x", SPECIAL)
def test_atan2_special_cases_are_ieee(y: float, x: float) -> None:
    got, want = fpmath.atan2(y, x), math.atan2(y, x)
    assert ulps(got, want) <= 2.0
    if want == 0.0 or abs(want) in (math.pi, math.pi / 2, math.pi / 4, 3 * math.pi / 4):
        assert got == want and math.copysign(1.0, got) == math.copysign(1.0, want)


@pytest.mark.parametrize("x", [0.0, -0.0, 1e-9, -1e-9, 0.7853981633974483, 2.0, -2.0, 4.0, 5.0,
                               1e5, math.pi, -math.pi, 2 * math.pi])  # fmt: skip
def test_sincos_is_sin_and_cos_in_every_quadrant(x: float) -> None:
    for got, want in zip(fpmath.sincos(x), (fpmath.sin(x), fpmath.cos(x)), strict=True):
        assert got == want and math.copysign(1.0, got) == math.copysign(1.0, want)
    for got, want in zip(kernel._sincos(x), fpmath.sincos(x), strict=True):
        assert got == want and math.copysign(1.0, got) == math.copysign(1.0, want)


def test_the_compiled_frexp_reads_the_exponent_from_the_bits() -> None:
    values = [1.0, 0.5, 3.0, -7.25, 1e-300, 1e300, 2.2250738585072014e-308, 5e-324, 0.0, -0.0]
    for x in values:
        assert kernel.frexp(x) == math.frexp(x)


def test_exact_values() -> None:
    assert fpmath.sin(0.0) == 0.0 and math.copysign(1.0, fpmath.sin(-0.0)) == -1.0
    assert fpmath.cos(0.0) == 1.0
    assert fpmath.atan2(1.0, 1.0) == math.pi / 4
    assert fpmath.atan2(0.0, -1.0) == math.pi
    assert fpmath.atan2(-1.0, 0.0) == -math.pi / 2
    assert math.isnan(fpmath.sin(math.nan)) and math.isnan(fpmath.atan2(math.nan, 1.0))


@pytest.mark.parametrize("x", [fpmath.MAX_ANGLE, -1e7, math.inf])
def test_arguments_out_of_range_are_refused(x: float) -> None:
    with pytest.raises(ValueError, match=r"\|x\| below"):
        fpmath.sincos(x)
    with pytest.raises(ValueError, match=r"\|x\| below"):
        fpmath.sin(x)
    with pytest.raises(ValueError, match=r"\|x\| below"):
        fpmath.cos(x)


def test_ordered_sum_adds_in_index_order() -> None:
    values = np.array([1e16, 1.0, -1e16, 1.0, 3.0])
    total = 0.0
    for v in values.tolist():
        total += v
    assert fpmath.ordered_sum(values) == total == 4.0  # pairwise or fsum give 5.0
    rows = np.random.default_rng(0).normal(size=(7, 3, 2))
    want = rows[0].copy()
    for row in rows[1:]:
        want = want + row
    assert np.array_equal(fpmath.ordered_sum(rows), want)
    assert fpmath.ordered_sum(np.zeros(0)) == 0.0
    assert fpmath.ordered_sum(np.zeros((0, 4))).shape == (4,)


@pytest.mark.parametrize("shape", [(1, 300), (2, 128), (24, 256, 8), (9, 127), (300, 2)])
def test_ordered_sum_of_wide_rows_is_the_accumulation(shape: tuple[int, ...]) -> None:
    """Rows of 128 values or more are added row by row: the same bits as numpy's accumulate."""
    rng = np.random.default_rng(sum(shape))
    rows = rng.normal(size=shape) * 10.0 ** rng.integers(-8, 17, size=shape)
    rows.reshape(-1)[::7] = -0.0  # signed zeros stay as the accumulation leaves them
    got = fpmath.ordered_sum(rows)
    want = np.add.accumulate(rows, axis=0)[-1]
    assert got.shape == want.shape
    assert np.array_equal(got.view(np.int64), want.view(np.int64))
    column = rows.reshape(shape[0], -1)[:, 0].tolist()
    total = column[0]
    for v in column[1:]:
        total += v
    assert got.reshape(-1)[0] == total
