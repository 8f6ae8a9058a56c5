"""Specification of seqq.params: one table of allowed values, one helper that checks them."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from seqq.params import Param, check_value, check_values, describe_range

ALPHA = Param("alpha", float, 0.3, "learning rate", low=0.0, high=1.0)
DECAY = Param("decay", float, 0.95, "epsilon decay", low=0.0, high=1.0, low_open=True)
RADIUS = Param("radius", float, 1.0, "sensing radius", low=0.0, low_open=True)
N = Param("n", int, 20, "team size", low=1)
STEPS = Param("steps", int, 500, "step limit", low=1, high=10_000, allow_none=True)
OPEN = Param("x", float, 0.5, "open interval", low=0.0, high=1.0, low_open=True, high_open=True)
ANY = Param("offset", float, 0.0, "any real")
SEED = Param("seed", int, 0, "seed")
FLAG = Param("sequential", bool, True, "sequential learning")
MODE = Param("table", str, "team", "table kind", choices=("private", "shared", "team"))
NAME = Param("label", str, "run", "free text")

TABLE = {p.name: p for p in (ALPHA, N, FLAG, MODE, STEPS)}


# --- describe_range ------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("param", "text"),
    [
        (ALPHA, "a number in [0, 1]"),
        (DECAY, "a number in (0, 1]"),
        (RADIUS, "a number in (0, inf)"),
        (N, "an integer in [1, inf)"),
        (STEPS, "an integer in [1, 10000], or None"),
        (OPEN, "a number in (0, 1)"),
        (ANY, "any float"),
        (SEED, "any int"),
        (FLAG, "True or False"),
        (MODE, "one of 'private', 'shared', 'team'"),
        (NAME, "any str"),
        (Param("y", float, 0.0, "", high=2.5), "a number in (-inf, 2.5]"),
    ],
)
def test_describe_range(param, text):
    assert describe_range(param) == text


# --- accepted values, in canonical form ----------------------------------------------------


@pytest.mark.parametrize(
    ("param", "value", "expected", "kind"),
    [
        (ALPHA, 0.3, 0.3, float),
        (ALPHA, 0, 0.0, float),  # an int is accepted for a float and converted
        (ALPHA, 1, 1.0, float),  # closed ends are allowed
        (DECAY, 1.0, 1.0, float),
        (N, 20, 20, int),
        (N, 1, 1, int),
        (STEPS, None, None, type(None)),
        (STEPS, 10_000, 10_000, int),
        (ANY, -1e300, -1e300, float),
        (FLAG, True, True, bool),
        (FLAG, False, False, bool),
        (MODE, "shared", "shared", str),
        (NAME, "anything at all", "anything at all", str),
    ],
)
def test_accepted_values(param, value, expected, kind):
    result = check_value(param, value)
    assert result == expected
    assert type(result) is kind


@pytest.mark.parametrize(
    "value", [np.int8(3), np.int32(3), np.int64(3), np.uint16(3)], ids=lambda v: type(v).__name__
)
def test_numpy_integers_are_accepted_as_python_int(value):
    assert type(check_value(N, value)) is int
    assert check_value(N, value) == 3
    assert type(check_value(ALPHA, np.int64(1))) is float


@pytest.mark.parametrize(
    "value", [np.float16(0.5), np.float32(0.5), np.float64(0.5)], ids=lambda v: type(v).__name__
)
def test_numpy_floats_are_accepted_as_python_float(value):
    result = check_value(ALPHA, value)
    assert type(result) is float
    assert result == 0.5


def test_numpy_bool_is_accepted_for_a_bool():
    result = check_value(FLAG, np.bool_(False))
    assert result is False


# --- rejected values -----------------------------------------------------------------------


@pytest.mark.parametrize(
    ("param", "value", "message"),
    [
        (ALPHA, -0.1, "alpha must be a number in [0, 1], actual value: -0.1"),
        (ALPHA, 1.5, "alpha must be a number in [0, 1], actual value: 1.5"),
        (ALPHA, 2, "alpha must be a number in [0, 1], actual value: 2.0"),
        (DECAY, 0.0, "decay must be a number in (0, 1], actual value: 0.0"),
        (DECAY, 0, "decay must be a number in (0, 1], actual value: 0.0"),
        (OPEN, 1.0, "x must be a number in (0, 1), actual value: 1.0"),
        (OPEN, 0.0, "x must be a number in (0, 1), actual value: 0.0"),
        (RADIUS, -2.0, "radius must be a number in (0, inf), actual value: -2.0"),
        (N, 0, "n must be an integer in [1, inf), actual value: 0"),
        (STEPS, 10_001, "steps must be an integer in [1, 10000], or None, actual value: 10001"),
        (MODE, "both", "table must be one of 'private', 'shared', 'team', actual value: 'both'"),
    ],
)
def test_out_of_range_is_a_value_error_naming_parameter_range_and_value(param, value, message):
    with pytest.raises(ValueError, match=re.escape(message)):
        check_value(param, value)


@pytest.mark.parametrize(
    ("param", "value", "message"),
    [
        (ALPHA, True, "alpha must be a number in [0, 1], actual value: True"),
        (ALPHA, False, "alpha must be a number in [0, 1], actual value: False"),
        (N, True, "n must be an integer in [1, inf), actual value: True"),
        (N, 2.0, "n must be an integer in [1, inf), actual value: 2.0"),
        (N, np.float64(2.0), "n must be an integer in [1, inf), actual value: "),
        (ALPHA, "0.3", "alpha must be a number in [0, 1], actual value: '0.3'"),
        (ALPHA, None, "alpha must be a number in [0, 1], actual value: None"),
        (FLAG, 1, "sequential must be True or False, actual value: 1"),
        (FLAG, "yes", "sequential must be True or False, actual value: 'yes'"),
        (FLAG, None, "sequential must be True or False, actual value: None"),
        (MODE, 3, "table must be one of 'private', 'shared', 'team', actual value: 3"),
        (NAME, None, "label must be any str, actual value: None"),
        (N, np.bool_(True), "n must be an integer in [1, inf), actual value: "),
    ],
)
def test_wrong_type_is_a_type_error_naming_parameter_range_and_value(param, value, message):
    with pytest.raises(TypeError, match=re.escape(message)):
        check_value(param, value)


@pytest.mark.parametrize("param", [ALPHA, ANY, RADIUS])
def test_nan_is_rejected(param):
    with pytest.raises(ValueError, match=rf"^{param.name} must be .*, actual value: nan$"):
        check_value(param, math.nan)
    with pytest.raises(ValueError, match="actual value: nan"):
        check_value(param, np.float64("nan"))


@pytest.mark.parametrize("value", [math.inf, -math.inf, np.float32("inf")])
def test_infinities_are_rejected_even_without_bounds(value):
    with pytest.raises(ValueError, match=r"offset must be any float, actual value: -?inf"):
        check_value(ANY, value)
    with pytest.raises(ValueError, match=r"radius must be a number in \(0, inf\)"):
        check_value(RADIUS, value)


def test_infinity_is_not_an_integer():
    with pytest.raises(TypeError, match=r"n must be an integer in \[1, inf\), actual value: inf"):
        check_value(N, math.inf)


@settings(max_examples=100, deadline=None)
@given(x=st.floats(allow_nan=False, allow_infinity=False))
def test_closed_and_open_ends_by_comparison(x):
    closed_ok = 0.0 <= x <= 1.0
    open_ok = 0.0 < x < 1.0
    for param, ok in ((ALPHA, closed_ok), (OPEN, open_ok)):
        if ok:
            assert check_value(param, x) == x
        else:
            with pytest.raises(ValueError, match=rf"{param.name} must be a number in"):
                check_value(param, x)


# --- check_values --------------------------------------------------------------------------


def test_check_values_fills_defaults_and_canonicalises():
    out = check_values(TABLE, {"alpha": 1, "table": "private"})
    assert out == {"alpha": 1.0, "n": 20, "sequential": True, "table": "private", "steps": 500}
    assert type(out["alpha"]) is float
    assert list(out) == list(TABLE)


def test_check_values_with_nothing_given_is_the_defaults():
    assert check_values(TABLE, {}) == {p.name: p.default for p in TABLE.values()}


def test_check_values_rejects_an_unknown_name_and_lists_the_known_ones():
    message = "unknown parameter 'beta'; known parameters: alpha, n, sequential, table, steps"
    with pytest.raises(TypeError, match=re.escape(message)):
        check_values(TABLE, {"beta": 1.0, "alpha": 0.1})


def test_check_values_reports_the_first_unknown_name_alphabetically():
    with pytest.raises(TypeError, match="unknown parameter 'a'"):
        check_values(TABLE, {"zz": 1, "a": 2})


def test_check_values_checks_every_value():
    with pytest.raises(ValueError, match=re.escape("n must be an integer in [1, inf), actual")):
        check_values(TABLE, {"n": -3})
    with pytest.raises(TypeError, match="sequential must be True or False"):
        check_values(TABLE, {"sequential": "no"})


def test_a_bad_default_is_caught_too():
    table = {"k": Param("k", int, 0, "must be positive", low=1)}
    with pytest.raises(ValueError, match=re.escape("k must be an integer in [1, inf), actual")):
        check_values(table, {})
