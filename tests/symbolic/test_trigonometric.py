"""The canonical angle-sum form: exact, unique, and never a changed value."""

from __future__ import annotations

import numpy as np
import sympy as sp
from hypothesis import given, settings
from hypothesis import strategies as st

from robomodel.symbolic.trigonometric import basis_coefficients, compact, fourier_terms, readable

q1, q2, q3 = sp.symbols("q1 q2 q3", real=True)
a, b = sp.symbols("a b", real=True)
ANGLES = [q1, q2, q3]


def test_angle_sums_and_pythagoras():
    assert compact(sp.cos(q1) * sp.cos(q2) - sp.sin(q1) * sp.sin(q2), ANGLES) == sp.cos(q1 + q2)
    assert compact(a * sp.sin(q3) ** 2 + a * sp.cos(q3) ** 2, ANGLES) == a
    assert compact(sp.Integer(0), ANGLES) == 0


def test_unique_form_decides_equality():
    e1 = sp.sin(q1 + q2) * sp.cos(q3)
    e2 = (sp.sin(q1) * sp.cos(q2) + sp.cos(q1) * sp.sin(q2)) * sp.cos(q3)
    assert fourier_terms(e1, ANGLES) == fourier_terms(e2, ANGLES)


def test_offsets_and_non_polynomials():
    assert compact(sp.cos(q1 + sp.pi / 2), ANGLES) == -sp.sin(q1)
    assert fourier_terms(sp.cos(q1) / (2 + sp.sin(q2)), ANGLES) is None  # left as it is
    assert fourier_terms(sp.cos(q1**2), ANGLES) is None


def test_basis_coefficients_with_polynomial_variables():
    coeffs = basis_coefficients(3 * a * sp.cos(q1 + q2) * q3 + b, [q1, q2], [q3])
    assert coeffs == {((1, 1), "cos", (1,)): 3 * a, ((0, 0), "cos", (0,)): b}


def test_readable_shortens_half_sums():
    e = compact(sp.sin(q1 + q2) * sp.cos(q3), ANGLES)
    assert sp.count_ops(readable(e)) <= sp.count_ops(e)
    assert sp.simplify(readable(e) - e) == 0


terms = st.lists(
    st.tuples(
        st.integers(-3, 3),
        st.sampled_from([sp.sin, sp.cos]),
        st.integers(-2, 2),
        st.integers(-2, 2),
        st.integers(0, 2),
    ),
    min_size=1,
    max_size=3,
)


@settings(max_examples=30, deadline=None)
@given(terms=terms, point=st.tuples(*[st.floats(-3, 3)] * 3))
def test_compact_never_changes_the_value(terms, point):
    expr = sp.Integer(1)
    for c, f, k1, k2, power in terms:
        expr = expr * (c + f(k1 * q1 + k2 * q2 + sp.Rational(1, 3)) ** power * a) + q3
    result = compact(expr, [q1, q2])
    values = dict(zip([q1, q2, q3, a], [*point, 0.7], strict=True))
    assert np.isclose(float(expr.subs(values)), float(result.subs(values)), rtol=1e-10, atol=1e-10)
