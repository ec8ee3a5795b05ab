"""Poincaré–Dulac normal forms, validated against references computed without the solver:
elliptic integrals, high-accuracy integration (DOP853, rtol = atol = 1e-12), Fourier peaks
of long trajectories. The result object's own methods (limit cycles, backbones, printing) are
tested in test_result.py, the Jordan basis in test_jordan.py, the systems in test_system.py."""

from __future__ import annotations

import math
import zlib

import numpy as np
import pytest
import sympy as sp
from oscillators import (
    OMEGA_FORCING,
    G,
    critically_damped,
    double_pendulum,
    duffing,
    duffing_frequency,
    forced_duffing,
    integrate,
    pendulum,
    pendulum_frequency,
    v,
    van_der_pol,
    w,
    x,
    y,
)
from scipy.optimize import minimize_scalar

from robomodel.analytic.normal_form import normal_form
from robomodel.analytic.system import NotApplicable, System

# -- 1. the conjugacy identity -----------------------------------------------------------
CONJUGACY = {
    "duffing": lambda: duffing(sp.Rational(1, 10)),
    "pendulum": pendulum,
    "van_der_pol": van_der_pol,
    "critically_damped": critically_damped,
    "forced_duffing": forced_duffing,
    "double_pendulum": lambda: double_pendulum()[0],
}


@pytest.mark.parametrize("order", [3, 5, 7])
@pytest.mark.parametrize("name", list(CONJUGACY))
def test_conjugacy_residual_is_of_order_n_plus_1(name, order):
    """f(Y(z)) − DY(z) F(z) = O(|z|^{N+1}) along a random complex direction."""
    system = CONJUGACY[name]()
    nf = normal_form(system, order)
    rng = np.random.default_rng(zlib.crc32(f"{name}-{order}".encode()))
    d = rng.normal(size=system.n) + 1j * rng.normal(size=system.n)
    d /= np.linalg.norm(d)

    def residual(s):
        z = s * d
        r = system(nf.transform(z)) - nf.transform_jacobian(z) @ nf.vector_field(z)
        return float(np.max(np.abs(r)))

    top = 0.4
    while residual(top) < 1e-8 and top < 3:  # start where the residual is well resolved
        top *= 2
    scales = top / 2.0 ** np.arange(5)
    res = np.array([residual(s) for s in scales])
    keep = res > 1e-14  # above round-off
    assert keep.sum() >= 3, res
    slopes = np.diff(np.log(res[keep])) / np.diff(np.log(scales[keep]))
    # Odd systems (Duffing, pendulum, ...) have only odd terms: the slope is N + 2 there.
    # Measured with these directions: N + 1.00 .. N + 1.07 (van der Pol, damped), N + 2.
    assert slopes[-1] >= order + 1 - 0.1, (res, slopes)
    assert np.all(slopes >= order + 1 - 1.0), (res, slopes)


# -- 2. amplitude-dependent frequencies against elliptic integrals -------------------------
ORDERS = (3, 5, 7, 9, 11)
# name: (system, amplitude, exact ω, rhs for integration, bound on |Δω| at N = 11,
#        bound on the 0..20 s trajectory error at N = 11). Measured at N = 11:
#        |Δω| 6.5e-11, 2.8e-7, 7.9e-5, 1.1e-10, 3.9e-7; trajectory 6.4e-10, 5.5e-6, 8.6e-4,
#        1.1e-9, 7.4e-6.
FREQUENCY_CASES = {
    "duffing eps=0.1 A=0.5": (0.1, 0.5, 2e-10, 2e-9),
    "duffing eps=0.1 A=1": (0.1, 1.0, 1e-6, 2e-5),
    "duffing eps=1 A=0.5": (1.0, 0.5, 2.5e-4, 2.5e-3),
    "pendulum A=0.5": (None, 0.5, 4e-10, 4e-9),
    "pendulum A=1": (None, 1.0, 1.2e-6, 2.5e-5),
}


@pytest.mark.parametrize("case", list(FREQUENCY_CASES))
def test_frequency_and_trajectory_converge_with_order(case):
    eps, a, freq_bound, traj_bound = FREQUENCY_CASES[case]
    if eps is None:
        system, exact = pendulum(), pendulum_frequency(a)

        def f(t, s):
            return [s[1], -math.sin(s[0])]
    else:
        system, exact = duffing(sp.Float(eps)), duffing_frequency(eps, a)

        def f(t, s):
            return [s[1], -s[0] - eps * s[0] ** 3]

    t = np.linspace(0.0, 20.0, 2001)
    ref = integrate(f, [a, 0.0], 20.0, t_eval=t).y.T
    freq_err, traj_err = [], []
    for order in ORDERS:
        sol = normal_form(system, order).solve([a, 0.0])
        assert len(sol.frequencies) == 1
        freq_err.append(abs(sol.frequencies[0] - exact))
        traj_err.append(float(np.max(np.abs(sol(t) - ref))))
    assert np.all(np.diff(freq_err) < 0), freq_err
    assert np.all(np.diff(traj_err) < 0), traj_err
    assert freq_err[-1] < freq_bound
    assert traj_err[-1] < traj_bound
    if case == "pendulum A=1":
        # The lead's measurements: 2.7e-3, 2.3e-4, 2.5e-5, 3.0e-6, 3.9e-7.
        measured = [2.7e-3, 2.3e-4, 2.5e-5, 3.0e-6, 3.9e-7]
        np.testing.assert_allclose(freq_err, measured, rtol=0.1)


def test_shifted_equilibrium():
    # x'' = -x - 2 + x²/10: equilibrium at x* = 5 − √45, ω0 = sqrt(1 − x*/5).
    system = System.from_sympy([x, v], [v, -x - 2 + x**2 / 10], point=[-2.0, 0.0])
    nf = normal_form(system, 7)
    xs = 5 - math.sqrt(45)
    np.testing.assert_allclose(nf.equilibrium, [xs, 0.0], atol=1e-12)
    assert max(nf.eigenvalues.imag) == pytest.approx(math.sqrt(1 - xs / 5), rel=1e-12)
    x0 = [xs + 0.3, 0.1]
    t = np.linspace(0.0, 20.0, 401)
    ref = integrate(lambda _, s: [s[1], -s[0] - 2 + s[0] ** 2 / 10], x0, 20.0, t_eval=t).y.T
    assert np.max(np.abs(nf.solve(x0)(t) - ref)) < 1e-9  # measured 9.4e-12


# -- 3. double pendulum ------------------------------------------------------------------
def fourier_peak(t, signal, guess, half_width=0.01):
    window = np.hanning(t.size)

    def magnitude(om):
        return -abs(np.sum(signal * window * np.exp(-1j * om * t)))

    r = minimize_scalar(
        magnitude,
        bounds=(guess - half_width, guess + half_width),
        method="bounded",
        options={"xatol": 1e-11},
    )
    return r.x


def test_double_pendulum_frequencies_and_trajectory():
    system, f = double_pendulum()
    x0 = [0.1, 0.05, 0.0, 0.0]
    nf3, nf5 = normal_form(system, 3), normal_form(system, 5)
    np.testing.assert_allclose(nf5.equilibrium, 0.0, atol=1e-14)
    linear = np.sqrt((2 + np.array([-1.0, 1.0]) * math.sqrt(2)) * G)  # l = 1 m
    positive = np.sort(nf5.eigenvalues.imag[nf5.eigenvalues.imag > 0])
    np.testing.assert_allclose(positive, linear, rtol=1e-12)
    np.testing.assert_allclose(nf5.eigenvalues.real, 0.0, atol=1e-12)
    st = nf5.structure()
    assert st["integrable"] and st["conservative"] and not nf5.near_resonances
    sol3, sol5 = nf3.solve(x0), nf5.solve(x0)
    # Long trajectory: windowed Fourier peaks near each predicted frequency.
    t_end = 400.0
    long = integrate(f, x0, t_end, dense=True)
    t = np.linspace(0.0, t_end, 80_001)
    theta1 = long.sol(t)[0]
    measured = [fourier_peak(t, theta1, om) for om in sol5.frequencies]
    # Measured relative differences (400 s): 2.7e-9 and 5.2e-8.
    np.testing.assert_allclose(sol5.frequencies, measured, rtol=1e-6)
    # Amplitude dependence is resolved: the linear frequencies are off by 3.2e-4 and 1.6e-3.
    assert np.all(np.abs(np.array(measured) / linear - 1) > 1e-4)
    # Trajectory over 0..30 s; measured max errors 1.9e-4 (N = 3) and 2.4e-6 (N = 5).
    ts = np.linspace(0.0, 30.0, 1501)
    ref = long.sol(ts).T
    err3 = np.max(np.abs(sol3(ts) - ref))
    err5 = np.max(np.abs(sol5(ts) - ref))
    assert err3 < 5e-4
    assert err5 < 1e-5
    assert err5 < err3 / 20


# -- 4. where the method does not apply ----------------------------------------------------
def test_no_equilibrium():
    with pytest.raises(NotApplicable, match="no equilibrium") as info:
        normal_form(System.from_sympy([x, v], [v, 1]), 3)
    assert info.value.details["residual"] == pytest.approx(1.0)
    with pytest.raises(NotApplicable, match="no equilibrium"):
        normal_form(System.from_sympy([x, v], [v, 1 + x**2]), 3)


@pytest.mark.parametrize("rhs", [[v, x**2], [v, 0], [v, -(v**3)]], ids=["x2", "free", "v3"])
def test_nilpotent_linear_part(rhs):
    with pytest.raises(NotApplicable, match="nilpotent") as info:
        normal_form(System.from_sympy([x, v], rhs), 3)
    assert "drifts" in info.value.reason
    assert np.allclose(info.value.details["eigenvalues"], 0.0)


def test_jordan_block_at_zero_eigenvalue():
    # An oscillator plus a free particle: not nilpotent overall, but a secular drift.
    system = System.from_sympy([x, v, y, w], [v, 0, w, -y])
    with pytest.raises(NotApplicable, match="Jordan block at eigenvalue 0"):
        normal_form(system, 3)


def two_oscillators(omega2):
    return System.from_sympy([x, v, y, w], [v, -x - x * y, w, -(omega2**2) * y - x**2])


def test_internal_resonance_one_to_two():
    nf = normal_form(two_oscillators(2), 3)
    np.testing.assert_allclose(np.sort(np.abs(nf.eigenvalues.imag)), [1, 1, 2, 2], atol=1e-12)
    st = nf.structure()
    assert st["integrable"] is False
    monomials = {(r["component"], tuple(r["monomial"])) for r in st["resonances"]}
    i1 = int(np.argmin(np.abs(nf.eigenvalues - 1j)))
    i2 = int(np.argmin(np.abs(nf.eigenvalues - 2j)))
    mono1 = [0] * 4
    mono1[st["pairs"][i1]] += 1  # z̄1 z2 in ż1
    mono1[i2] += 1
    mono2 = [0] * 4
    mono2[i1] = 2  # z1² in ż2
    assert (i1, tuple(mono1)) in monomials
    assert (i2, tuple(mono2)) in monomials
    with pytest.raises(NotApplicable, match="internal resonance"):
        nf.solve([0.1, 0.0, 0.05, 0.0])
    with pytest.raises(NotApplicable, match="not integrable"):
        nf.limit_cycles(i1)


def test_near_resonance_is_reported_and_kept():
    omega2 = 2.0005
    nf = normal_form(two_oscillators(sp.Float(omega2)), 3, near_resonance=1e-3)
    assert nf.near_resonances
    for r in nf.near_resonances:
        assert r["degree"] == 2
        assert abs(complex(*r["divisor"])) == pytest.approx(omega2 - 2, rel=1e-6)
    assert nf.structure()["integrable"] is False
    with pytest.raises(NotApplicable):
        nf.solve([0.1, 0.0, 0.05, 0.0])
    # With a tighter threshold the same divisors are divided by, and listed as the smallest.
    tight = normal_form(two_oscillators(sp.Float(omega2)), 3, near_resonance=1e-5)
    assert not tight.near_resonances and tight.structure()["integrable"]
    assert tight.small_divisors[0]["divisor"] == pytest.approx(omega2 - 2, rel=1e-6)


def test_argument_errors():
    with pytest.raises(ValueError, match="at least 2"):
        normal_form(pendulum(), 1)
    with pytest.raises(ValueError, match="not an oscillating mode"):
        normal_form(van_der_pol(), 3).limit_cycles(2)


# -- 5. periodic forcing -------------------------------------------------------------------
def test_forced_duffing():
    F, x_init = 0.05, 0.2
    system = forced_duffing()
    assert system.names == ("x", "v", "u", "u_s")
    assert system.oscillators == ((2, 3, OMEGA_FORCING),)
    t = np.linspace(0.0, 30.0, 1501)
    ref = integrate(
        lambda tt, s: [s[1], -s[0] - 0.1 * s[0] ** 3 + F * math.cos(OMEGA_FORCING * tt)],
        [x_init, 0.0],
        30.0,
        t_eval=t,
    ).y.T
    errors = []
    for order in (3, 5, 7):
        nf = normal_form(system, order)
        st = nf.structure()
        assert st["integrable"] and st["conservative"] and not nf.near_resonances
        sol = nf.solve([x_init, 0.0, F, 0.0])  # u(0) = F, u_s(0) = 0
        X = sol(t)
        np.testing.assert_allclose(X[:, 2], F * np.cos(OMEGA_FORCING * t), atol=1e-14)
        assert sol.frequencies[0] == pytest.approx(OMEGA_FORCING, rel=1e-12)
        errors.append(float(np.max(np.abs(X[:, :2] - ref))))
    # Measured: 1.2e-5, 6.6e-8, 4.5e-10.
    assert np.all(np.diff(errors) < 0), errors
    assert errors[0] < 5e-5
    assert errors[-1] < 2e-9
