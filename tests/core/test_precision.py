"""Results within double precision, or one line (issue 25.1): the check every verb's numbers
pass, numpy's floating-point warnings as that one line, exact constants as doubles."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from robomodel.core.errors import Error
from robomodel.core.precision import (
    TOO_LARGE,
    PrecisionError,
    exact_to_double,
    finite_or_refused,
    floating_point_refused,
    quiet,
)


def test_finite_values_pass_unchanged_and_text_is_skipped():
    values = {"robot": "mp5", "M": np.eye(3), "g": [0.0, -9.81, 1e300]}
    assert finite_or_refused(values, "dynamics") is values


@pytest.mark.parametrize("bad", [np.inf, -np.inf, np.nan])
def test_a_nan_or_inf_anywhere_is_refused_naming_the_quantity(bad):
    m = np.eye(3)
    m[2, 1] = bad
    with pytest.raises(PrecisionError) as caught:
        finite_or_refused({"g": np.zeros(3), "M": m, "qdd": [bad]}, "dynamics")
    message = str(caught.value)
    assert isinstance(caught.value, Error) and "\n" not in message
    assert message.startswith("dynamics: M is ") and TOO_LARGE in message


@given(st.lists(st.floats(allow_nan=True, allow_infinity=True), min_size=1, max_size=8))
@settings(max_examples=200, deadline=None)
def test_refused_exactly_when_something_is_not_finite(values):
    finite = all(np.isfinite(values))
    try:
        finite_or_refused({"h": values}, "dynamics")
    except PrecisionError:
        assert not finite
    else:
        assert finite


def test_numpy_overflow_becomes_one_line_not_a_runtime_warning():
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a RuntimeWarning printed would fail here too
        refused = pytest.raises(PrecisionError, match="reach: the numbers are too large")
        with refused as caught, floating_point_refused("reach"):
            np.array([1e308]) * 10.0
    assert "encountered" not in str(caught.value) and "\n" not in str(caught.value)
    with floating_point_refused("fk"), quiet():  # code that expects an inf says so
        assert np.isinf(np.array([1e308]) * 10.0).all()


def test_other_runtime_warnings_are_left_alone():
    with pytest.warns(RuntimeWarning, match="something else"), floating_point_refused("x"):
        warnings.warn("something else", RuntimeWarning, stacklevel=1)


@given(st.integers(min_value=-(10**400), max_value=10**400), st.integers(1, 10**350))
@settings(max_examples=200, deadline=None)
def test_exact_rationals_are_the_correctly_rounded_double_or_refused(p, q):
    from fractions import Fraction

    exact = Fraction(p, q)
    try:
        value = exact_to_double(p, q)
    except PrecisionError as exc:
        assert abs(exact) > Fraction(1.7976931348623157e308) and TOO_LARGE in str(exc)
        return
    assert value == float(exact)  # Fraction's float() rounds correctly too


def test_huge_numerator_and_denominator_give_their_quotient():
    assert exact_to_double(10**361, 10**180) == 1e181  # float(10**361) would overflow
    with pytest.raises(PrecisionError, match=r"about 1e360"):
        exact_to_double(10**360)
