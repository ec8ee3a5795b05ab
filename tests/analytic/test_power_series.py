"""Truncated power series: Taylor coefficients by arithmetic, checked against sympy."""

from __future__ import annotations

import math
from functools import cache

import numpy as np
import pytest
import sympy as sp
from hypothesis import given, settings
from hypothesis import strategies as st

from robomodel.analytic import power_series as ps
from robomodel.analytic.power_series import NAMESPACE, Algebra, Series, solve_linear

X, Y, Z = sp.symbols("x y z")
SYMBOLS = (X, Y, Z)

# name: (number of variables, f(namespace, *variables), real domain of every variable).
# The same function is built from sympy (``namespace = sp``) for the reference and from
# power_series (``namespace = ps``) for series or plain numbers.
CASES = {
    "product": (1, lambda m, x: (1 + x) * (2 - 3 * x + x**2) * x, (-1.0, 1.0)),
    "quotient": (1, lambda m, x: (1 + 2 * x - x**3) / (2 + x**2), (-1.0, 1.0)),
    "sin": (1, lambda m, x: m.sin(x), (-3.0, 3.0)),
    "cos": (1, lambda m, x: m.cos(3 * x), (-3.0, 3.0)),
    "exp": (1, lambda m, x: m.exp(2 * x) - x, (-1.0, 1.0)),
    "log": (1, lambda m, x: m.log(x), (0.3, 2.0)),
    "sqrt": (1, lambda m, x: m.sqrt(x), (0.3, 2.0)),
    "atan": (1, lambda m, x: m.atan(x), (-1.5, 1.5)),
    "tan": (1, lambda m, x: m.tan(x), (-1.0, 1.0)),
    "integer_powers": (1, lambda m, x: x**7 - (1 + x) ** -3, (0.0, 1.0)),
    "fractional_powers": (1, lambda m, x: x**1.5 + 2 * x**-0.5, (0.3, 2.0)),
    "series_power": (1, lambda m, x: x**x, (0.3, 2.0)),
    "sin_exp_2d": (2, lambda m, x, y: m.sin(x * y) + m.exp(x) / (1 + y**2), (-1.0, 1.0)),
    "sqrt_atan_2d": (2, lambda m, x, y: m.sqrt(x**2 + y**2 + 1) * m.atan(x - y), (-1.0, 1.0)),
    "log_cos_2d": (2, lambda m, x, y: m.log(2 + x * y) * m.cos(x + 2 * y), (-1.0, 1.0)),
    "exp_quotient_3d": (
        3,
        lambda m, x, y, z: m.exp(x * y * z) / (4 + m.sin(x) + m.cos(y * z)),
        (-1.0, 1.0),
    ),
    "mixed_3d": (
        3,
        lambda m, x, y, z: (x + y * z) ** 3 * m.sqrt(1 + x**2) - m.tan(z) / (2 + y),
        (-1.0, 1.0),
    ),
}
ORDER = {1: 6, 2: 5, 3: 4}  # truncation degree used for each number of variables


@cache
def reference(name: str, order: int):
    """``point -> Taylor coefficients`` in the algebra's monomial order, from sympy's exact
    partial derivatives: c_e = ∂^e f(point) / e!."""
    n, build, _ = CASES[name]
    syms = SYMBOLS[:n]
    alg = Algebra(n, order)
    derivs = {(0,) * n: build(sp, *syms)}
    coeffs = []
    for e in alg.exponents.tolist():
        e = tuple(e)
        if e not in derivs:
            v = max(i for i in range(n) if e[i])  # differentiate a known lower derivative
            lower = list(e)
            lower[v] -= 1
            derivs[e] = sp.diff(derivs[tuple(lower)], syms[v])
        coeffs.append(derivs[e] / math.prod(math.factorial(k) for k in e))
    fn = sp.lambdify(syms, coeffs, modules="numpy", cse=True)
    return lambda point: np.array(fn(*point), dtype=complex)


def taylor(name: str, point, order: int) -> Series:
    n, build, _ = CASES[name]
    alg = Algebra(n, order)
    return build(ps, *alg.variables(list(point)))


def point_strategy(name: str, complex_: bool):
    n, _, (lo, hi) = CASES[name]
    re = st.lists(st.floats(lo, hi), min_size=n, max_size=n)
    if not complex_:
        return re
    im = st.lists(st.floats(-0.5, 0.5), min_size=n, max_size=n)
    return st.builds(lambda a, b: [complex(u, w) for u, w in zip(a, b, strict=True)], re, im)


def assert_coefficients(actual: np.ndarray, expected: np.ndarray, rtol: float = 1e-9) -> None:
    scale = max(1.0, float(np.max(np.abs(expected))))
    np.testing.assert_allclose(actual, expected, rtol=rtol, atol=rtol * scale)


@pytest.mark.parametrize("complex_", [False, True], ids=["real", "complex"])
@pytest.mark.parametrize("name", list(CASES))
def test_taylor_coefficients_match_exact_derivatives(name, complex_):
    n = CASES[name][0]
    order = ORDER[n]
    ref = reference(name, order)

    @settings(max_examples=12, deadline=None, derandomize=True)
    @given(point=point_strategy(name, complex_))
    def check(point):
        s = taylor(name, point, order)
        assert isinstance(s, Series) and s.order == order
        if not complex_:
            assert not np.iscomplexobj(s.coeffs) or name == "fractional_powers"
        assert_coefficients(s.coeffs, ref(point))

    check()


def test_real_and_complex_coefficient_types():
    alg = Algebra(2, 3)
    x, y = alg.variables([0.4, -0.2])
    for s in (ps.sin(x) * ps.exp(y), ps.log(1 + x) / ps.sqrt(2 + y), ps.atan(x * y), x**y):
        assert not np.iscomplexobj(s.coeffs)
    xc, yc = alg.variables([0.4 + 0.1j, -0.2])
    for s in (ps.sin(xc) * ps.exp(yc), ps.log(1 + xc), ps.atan(xc * yc), xc * 1j):
        assert np.iscomplexobj(s.coeffs)
    # Numbers go through the numpy functions unchanged.
    assert ps.sin(0.3) == pytest.approx(math.sin(0.3), rel=1e-15)
    assert ps.atan(2.0) == pytest.approx(math.atan(2.0), rel=1e-15)
    assert ps.tan(0.3) == pytest.approx(math.tan(0.3), rel=1e-15)
    assert ps.sqrt(4.0 + 0j) == 2.0


def test_lambdify_namespace_gives_the_same_series():
    expr = (
        sp.sin(sp.pi * X) * sp.exp(Y)
        + sp.sqrt(2 + Y**2)
        + sp.atan(X * Y)
        + sp.log(3 + X)
        + sp.tan(X / 3)
        + sp.E * X**2 / (1 + Y**2)
    )
    fn = sp.lambdify([X, Y], expr, modules=[NAMESPACE])
    point = [0.3, -0.7]
    alg = Algebra(2, 5)
    s = fn(*alg.variables(point))
    syms = (X, Y)
    expected = []
    for e in alg.exponents.tolist():
        d = expr
        for v, k in zip(syms, e, strict=True):
            d = sp.diff(d, v, k) if k else d
        value = d.subs(dict(zip(syms, point, strict=True))) / (
            math.factorial(e[0]) * math.factorial(e[1])
        )
        expected.append(complex(sp.N(value, 20)))
    assert_coefficients(s.coeffs, np.array(expected), rtol=1e-12)
    # With numbers the same function is the ordinary function.
    assert fn(*point) == pytest.approx(float(expr.subs({X: point[0], Y: point[1]})), rel=1e-14)


def test_one_variable_against_sympy_series():
    # sympy's own series (exact rationals) at 0; random points are covered above.
    expr = (
        sp.exp(sp.sin(X)) / (2 + sp.cos(X))
        + sp.sqrt(1 + X) * sp.atan(X)
        + sp.log(1 + X) * sp.tan(X)
    )
    poly = sp.series(expr, X, 0, 9).removeO()
    expected = [complex(poly.coeff(X, k)) for k in range(9)]
    alg = Algebra(1, 8)
    (x,) = alg.variables([0.0])
    s = ps.exp(ps.sin(x)) / (2 + ps.cos(x)) + ps.sqrt(1 + x) * ps.atan(x)
    s = s + ps.log(1 + x) * ps.tan(x)
    assert_coefficients(s.coeffs, np.array(expected), rtol=1e-14)


# -- truncation semantics ------------------------------------------------------------------
coefficient_vectors = st.lists(st.floats(-1, 1), min_size=21, max_size=21)  # Algebra(2, 5)


@settings(max_examples=40, deadline=None)
@given(
    a=coefficient_vectors,
    b=coefficient_vectors,
    oa=st.integers(0, 5),
    ob=st.integers(0, 5),
    a0=st.floats(0.5, 2.0),
    b0=st.floats(0.5, 2.0),
)
def test_order_of_a_result_is_the_lower_order(a, b, oa, ob, a0, b0):
    alg = Algebra(2, 5)
    a = np.array(a)
    b = np.array(b)
    a[0], b[0] = a0, b0
    full_a, full_b = alg.from_coefficients(a), alg.from_coefficients(b)
    ta, tb = full_a.truncate(oa), full_b.truncate(ob)
    low = min(oa, ob)
    m = int(alg.sizes[low])
    for got, full in [
        (ta + tb, full_a + full_b),
        (ta - tb, full_a - full_b),
        (ta * tb, full_a * full_b),
        (ta / tb, full_a / full_b),
        (ta**tb, full_a**full_b),
    ]:
        assert got.order == low
        assert got.coeffs.shape == (m,)
        assert_coefficients(got.coeffs, full.coeffs[:m], rtol=1e-10)
    for got, full in [
        (ps.sin(ta), ps.sin(full_a)),
        (ps.exp(ta), ps.exp(full_a)),
        (ps.log(ta), ps.log(full_a)),
        (ps.sqrt(ta), ps.sqrt(full_a)),
        (ps.atan(ta), ps.atan(full_a)),
        (2 * ta + 1, 2 * full_a + 1),
        (3 / ta, 3 / full_a),
        (ta**3, full_a**3),
        (ta**-2, full_a**-2),
        (ta**0.5, full_a**0.5),
    ]:
        assert got.order == oa
        assert_coefficients(got.coeffs, full.coeffs[: int(alg.sizes[oa])], rtol=1e-10)
    # Coefficients beyond the truncation read as 0; truncating up keeps the order.
    if oa < 5:
        assert ta.coefficient((oa + 1, 0)) == 0.0
    assert ta.truncate(5).order == oa


def test_constant_and_variable_orders():
    alg = Algebra(3, 4)
    c = alg.constant(2.5, order=2)
    assert c.order == 2 and c.coeffs.shape == (10,)
    x = alg.variable(1, 0.5, order=0)
    assert x.order == 0 and x.coeffs.tolist() == [0.5]  # no room for the linear term
    y = alg.variable(2, 0.5)
    assert y.coefficient((0, 0, 1)) == 1.0 and y.coefficient((0, 1, 0)) == 0.0
    assert (c * y).order == 2
    assert alg.size == math.comb(3 + 4, 4)


@settings(max_examples=30, deadline=None)
@given(n=st.integers(1, 4), order=st.integers(0, 6))
def test_monomial_tables(n, order):
    alg = Algebra(n, order)
    assert alg.size == math.comb(n + order, order)
    e = alg.exponents
    assert len({tuple(r) for r in e.tolist()}) == alg.size
    assert np.all(np.diff(e.sum(axis=1)) >= 0)  # graded
    for d in range(order + 1):
        assert alg.sizes[d] == math.comb(n + d, d)
    for i, r in enumerate(e.tolist()):
        assert alg.index(r) == i
    if order >= 1:
        assert e[1 : 1 + n].tolist() == np.eye(n, dtype=int).tolist()


# -- evaluation ----------------------------------------------------------------------------
@pytest.mark.parametrize("name", ["quotient", "log", "sin_exp_2d", "log_cos_2d", "mixed_3d"])
def test_evaluation_error_scales_like_the_next_power(name):
    n, build, (lo, hi) = CASES[name]
    order = 4
    rng = np.random.default_rng(7)
    point = rng.uniform(lo + 0.1 * (hi - lo), hi - 0.1 * (hi - lo), n)
    direction = rng.normal(size=n)
    direction /= np.linalg.norm(direction)
    s = taylor(name, point, order)
    scales = 0.1 / 2.0 ** np.arange(5)
    errors = []
    for h in scales:
        exact = build(ps, *(point + h * direction))  # plain numbers: numpy functions
        errors.append(abs(s(h * direction) - exact))
    slopes = np.diff(np.log(errors)) / np.diff(np.log(scales))
    assert np.all(slopes > order + 1 - 1.0)  # measured 4.0 .. 5.4 over the range
    assert slopes[-1] == pytest.approx(order + 1, abs=0.15)  # measured 4.99 .. 5.06
    assert errors[0] < 1e-5


def test_evaluation_at_many_points_and_complex_points():
    alg = Algebra(2, 3)
    x, y = alg.variables([0.0, 0.0])
    s = 1 + 2 * x - y + 3 * x * y - x**3 + 0.5j * y**2
    pts = np.random.default_rng(0).normal(size=(4, 3, 2)) + 1j
    got = s(pts)
    assert got.shape == (4, 3)
    u, v = pts[..., 0], pts[..., 1]
    np.testing.assert_allclose(got, 1 + 2 * u - v + 3 * u * v - u**3 + 0.5j * v**2, rtol=1e-13)


def test_derivative_of_a_series():
    name, order = "log_cos_2d", 5
    point = [0.2, -0.4]
    s = taylor(name, point, order)
    ref = reference(name, order)(point)
    alg = s.algebra
    for i in range(2):
        d = s.derivative(i)
        assert d.order == order - 1
        for k, e in enumerate(alg.exponents[: int(alg.sizes[order - 1])].tolist()):
            up = list(e)
            up[i] += 1
            assert d.coeffs[k] == pytest.approx(
                (e[i] + 1) * ref[alg.index(up)], rel=1e-9, abs=1e-12
            )
    assert s.truncate(0).derivative(0).order == 0


# -- identities ----------------------------------------------------------------------------
@settings(max_examples=40, deadline=None)
@given(
    c=st.lists(st.floats(-1, 1), min_size=10, max_size=10),
    c_im=st.lists(st.floats(-1, 1), min_size=10, max_size=10),
    a0=st.floats(0.3, 1.2),
    complex_=st.booleans(),
)
def test_function_identities(c, c_im, a0, complex_):
    alg = Algebra(3, 2)
    coeffs = np.array(c) + (1j * np.array(c_im) if complex_ else 0)
    coeffs[0] = a0
    s = alg.from_coefficients(coeffs)
    one = np.zeros(alg.size)
    one[0] = 1
    tol = 1e-11
    assert_coefficients((ps.exp(ps.log(s))).coeffs, coeffs, tol)
    assert_coefficients((ps.log(ps.exp(s))).coeffs, coeffs, tol)
    assert_coefficients((ps.sin(s) ** 2 + ps.cos(s) ** 2).coeffs, one, tol)
    assert_coefficients((ps.sqrt(s) * ps.sqrt(s)).coeffs, coeffs, tol)
    assert_coefficients((ps.atan(ps.tan(s))).coeffs, coeffs, tol)
    assert_coefficients((s * (1 / s)).coeffs, one, tol)
    assert_coefficients((s**2.5 / s**0.5).coeffs, (s * s).coeffs, tol)
    assert_coefficients((s**-3 * s**3).coeffs, one, tol)


# -- solve_linear --------------------------------------------------------------------------
def random_series(alg: Algebra, rng, value, scale=0.3, complex_=False) -> Series:
    c = scale * rng.normal(size=alg.size)
    if complex_:
        c = c + 1j * scale * rng.normal(size=alg.size)
    c[0] = value
    return alg.from_coefficients(c)


@pytest.mark.parametrize("complex_", [False, True], ids=["real", "complex"])
@pytest.mark.parametrize("seed", range(4))
def test_solve_linear_on_an_spd_matrix_of_series(seed, complex_):
    rng = np.random.default_rng(seed)
    n = 4
    alg = Algebra(2, 4)
    R = rng.normal(size=(n, n))
    A0 = R @ R.T + n * np.eye(n)  # SPD constant part
    A: list[list[Series]] = [[None] * n for _ in range(n)]  # type: ignore[list-item]
    for i in range(n):
        for j in range(i, n):
            A[i][j] = random_series(alg, rng, A0[i, j], complex_=complex_)
            A[j][i] = A[i][j]
    b = [random_series(alg, rng, rng.normal(), complex_=complex_) for _ in range(n)]
    x = solve_linear(A, b)
    assert all(isinstance(v, Series) and v.order == 4 for v in x)
    b0 = np.array([v.value for v in b])
    np.testing.assert_allclose([v.value for v in x], np.linalg.solve(A0, b0), rtol=1e-12)
    for i in range(n):
        r = sum((A[i][j] * x[j] for j in range(n)), start=-b[i])
        np.testing.assert_allclose(r.coeffs, 0, atol=1e-12)
    # The series solution evaluated near 0 solves the evaluated system.
    h = np.array([0.01, -0.02])
    Ah = np.array([[A[i][j](h) for j in range(n)] for i in range(n)])
    bh = np.array([v(h) for v in b])
    np.testing.assert_allclose([v(h) for v in x], np.linalg.solve(Ah, bh), rtol=1e-8, atol=1e-9)


def test_solve_linear_pivots_numbers_and_singular_matrices():
    alg = Algebra(1, 3)
    (t,) = alg.variables([0.0])
    # A zero (constant) first pivot needs a row exchange.
    A = [[t, 1 + t], [2 + t, 0.5 * t]]
    b = [1.0, alg.constant(2.0)]
    x = solve_linear(A, b)
    for i in range(2):
        r = A[i][0] * x[0] + A[i][1] * x[1] - b[i]
        np.testing.assert_allclose(r.coeffs, 0, atol=1e-13)
    M = np.array([[4.0, 1.0, 0.5], [1.0, 3.0, 0.2], [0.5, 0.2, 2.0]])
    v = np.array([1.0, -2.0, 0.5])
    np.testing.assert_allclose(solve_linear(M.tolist(), v.tolist()), np.linalg.solve(M, v))
    with pytest.raises(ZeroDivisionError, match="singular"):
        solve_linear([[1.0, 2.0], [2.0, 4.0]], [1.0, 1.0])
    with pytest.raises(ZeroDivisionError, match="singular"):
        solve_linear([[t, t], [t, t]], [1.0, 1.0])


# -- errors --------------------------------------------------------------------------------
def test_errors():
    alg = Algebra(2, 3)
    x, y = alg.variables()
    with pytest.raises(ZeroDivisionError, match="1/series with zero constant term"):
        1 / x
    with pytest.raises(ZeroDivisionError, match="1/series with zero constant term"):
        (1 + y) / (x * y)
    with pytest.raises(ZeroDivisionError, match="1/series with zero constant term"):
        x**-2
    with pytest.raises(ZeroDivisionError, match="log of a series with zero constant term"):
        ps.log(x + y)
    with pytest.raises(ZeroDivisionError, match="power of a series with zero constant term"):
        ps.sqrt(x)
    with pytest.raises(ZeroDivisionError, match="power of a series with zero constant term"):
        x**1.5
    with pytest.raises(ValueError, match="different algebras"):
        x + Algebra(2, 3).variable(0)
    with pytest.raises(ValueError, match="no monomial"):
        x.coefficient((4, 0))
    with pytest.raises(ValueError, match="expected 10 coefficients"):
        alg.from_coefficients(np.zeros(9))
    with pytest.raises(ValueError, match="nvars >= 1"):
        Algebra(0, 3)
    with pytest.raises(ValueError, match="order >= 0"):
        Algebra(2, -1)
    with pytest.raises(TypeError):
        x + "a"


def test_numpy_scalars_defer_to_series():
    alg = Algebra(1, 2)
    (x,) = alg.variables([2.0])
    for r in (np.float64(3) * x, x * np.float64(3), np.float64(3) + x, np.float64(3) / x):
        assert isinstance(r, Series)
    assert (np.float64(3) / x).coeffs.tolist() == pytest.approx([1.5, -0.75, 0.375])
    assert (np.complex128(1j) * x).coeffs.tolist() == [2j, 1j, 0]


@pytest.mark.parametrize("fn", ["sqrt", "log", "power"])
def test_real_branch_of_a_negative_constant_term_is_refused(fn):
    """sqrt, log and fractional powers of a real series at a negative value have no real
    expansion: a clear error, never the real part of the complex one."""
    alg = Algebra(1, 3)
    (x,) = alg.variables([-4.0])
    with pytest.raises(ValueError, match="negative constant term"):
        x**0.5 if fn == "power" else getattr(ps, fn)(x)
    # The complex branch is there for complex coefficients: sqrt(-4 + h) = 2i (1 - h/8 ...).
    (z,) = alg.variables([-4.0 + 0j])
    c = ps.sqrt(z).coeffs
    assert c[0] == pytest.approx(2j, abs=1e-15) and c[1] == pytest.approx(-0.25j, abs=1e-15)


def test_zero_dimensional_arrays_act_as_numbers():
    alg = Algebra(1, 2)
    (x,) = alg.variables([2.0])
    assert np.array_equal((np.array(2.0) * x).coeffs, (2.0 * x).coeffs)
    assert np.array_equal((x + np.array(1.0)).coeffs, (x + 1.0).coeffs)
