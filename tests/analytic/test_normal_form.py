"""Poincaré–Dulac normal forms, validated against references computed without the solver:
elliptic integrals, high-accuracy integration (DOP853, rtol = atol = 1e-12), Fourier peaks
of long trajectories and first-order averaging."""

from __future__ import annotations

import json
import math
import zlib
from functools import cache

import numpy as np
import pytest
import sympy as sp
from scipy.integrate import solve_ivp
from scipy.optimize import minimize_scalar
from scipy.special import ellipk

from robomodel.analytic.normal_form import NotApplicable, System, normal_form

x, v, y, w, mu, u = sp.symbols("x v y w mu u")


def integrate(f, x0, t_end, t_eval=None, dense=False):
    sol = solve_ivp(
        f,
        (0.0, t_end),
        list(x0),
        method="DOP853",
        rtol=1e-12,
        atol=1e-12,
        t_eval=t_eval,
        dense_output=dense,
    )
    assert sol.success
    return sol


def duffing(eps) -> System:
    return System.from_sympy([x, v], [v, -x - eps * x**3])


@cache
def pendulum() -> System:
    return System.from_sympy([x, v], [v, -sp.sin(x)])


@cache
def van_der_pol() -> System:
    # mu unfolded: a third state with zero rate, expanded about mu = 0.
    return System.from_sympy([x, v], [v, mu * (1 - x**2) * v - x], parameters={mu: 0.0})


@cache
def critically_damped() -> System:
    return System.from_sympy([x, v], [v, -2 * v - x - sp.Rational(1, 10) * x**2])


OMEGA_FORCING = 0.37


@cache
def forced_duffing() -> System:
    return System.from_sympy(
        [x, v], [v, -x - sp.Rational(1, 10) * x**3 + u], forcing={u: OMEGA_FORCING}
    )


G = 9.81


@cache
def double_pendulum():
    """Equal masses (1 kg) and lengths (1 m), angles from the vertical; the equations come
    from the Lagrangian, with the 2x2 mass matrix inverted symbolically."""
    t1, t2, w1, w2 = sp.symbols("theta1 theta2 omega1 omega2", real=True)
    q, qd = [t1, t2], [w1, w2]
    m, l, g = 1, 1, sp.Float(G)
    p1 = sp.Matrix([l * sp.sin(t1), -l * sp.cos(t1)])
    p2 = p1 + sp.Matrix([l * sp.sin(t2), -l * sp.cos(t2)])

    def rate(e):
        return sum(sp.diff(e, qi) * wi for qi, wi in zip(q, qd, strict=True))

    T = sp.Rational(1, 2) * m * sum(rate(c) ** 2 for c in list(p1) + list(p2))
    U = m * g * (p1[1] + p2[1])
    M = sp.Matrix(2, 2, lambda i, j: sp.trigsimp(sp.diff(T, qd[i], qd[j])))
    # d/dt ∂T/∂q̇ = M q̈ + (∂²T/∂q̇∂q) q̇, so M q̈ = ∂T/∂q − ∂U/∂q − (∂²T/∂q̇∂q) q̇.
    rest = sp.Matrix(
        [sp.diff(T, q[i]) - sp.diff(U, q[i]) - rate(sp.diff(T, qd[i])) for i in range(2)]
    )
    qdd = M.inv() * rest
    rhs = [w1, w2, qdd[0], qdd[1]]
    system = System.from_sympy([t1, t2, w1, w2], rhs)
    f = sp.lambdify([t1, t2, w1, w2], rhs, modules="math", cse=True)
    return system, (lambda t, s: f(*s))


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


def test_transformation_is_real_on_real_states():
    nf = normal_form(pendulum(), 7)
    z = nf.to_normal([0.7, -0.3])
    np.testing.assert_allclose(nf.transform(z), [0.7, -0.3], atol=1e-13)
    pair = nf.structure()["pairs"]
    assert abs(z[pair[0]] - np.conj(z[0])) < 1e-13  # conjugate coordinates
    zz = np.array([0.2 + 0.1j, 0.2 - 0.1j])[[0, 1] if pair[0] == 1 else [1, 0]]
    assert np.max(np.abs(nf.transform(zz).imag)) < 1e-15


# -- 2. amplitude-dependent frequencies against elliptic integrals -------------------------
def duffing_frequency(eps, a):
    m = eps * a**2 / (2 * (1 + eps * a**2))
    return math.pi * math.sqrt(1 + eps * a**2) / (2 * ellipk(m))


def pendulum_frequency(a):
    return math.pi / (2 * ellipk(math.sin(a / 2) ** 2))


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


def test_backbone_matches_elliptic_frequency():
    nf = normal_form(duffing(sp.Rational(1, 10)), 9)
    mode = int(np.argmax(nf.eigenvalues.imag))
    # Measured |Δω|: 2.1e-11, 2.1e-8, 1.9e-6 at amplitudes 0.32, 0.63, 0.99.
    for point, bound in zip(nf.backbone(mode, [0.05, 0.2, 0.5]), [1e-10, 1e-7, 1e-5], strict=True):
        a = point["amplitude"][0]
        assert abs(point["frequency"] - duffing_frequency(0.1, a)) < bound
        assert point["truncation_ratio"] < 1e-4


def test_closed_form_expression_and_summary():
    nf = normal_form(duffing(sp.Rational(1, 10)), 7)
    sol = nf.solve([0.5, 0.0])
    t = sp.Symbol("t", real=True)
    fn = sp.lambdify(t, sol.expression(0, digits=17, t=t), modules="numpy")
    ts = np.linspace(0.0, 10.0, 11)
    np.testing.assert_allclose(fn(ts), sol(ts)[:, 0], atol=1e-12)
    assert sol.harmonics(0)[0]["nu"] == pytest.approx(sol.frequencies[0], rel=1e-12)
    # Harmonics of an odd oscillator: ν, 3ν, 5ν, ...
    nus = sorted({h.nu for h in sol.terms})
    np.testing.assert_allclose(np.array(nus) / nus[0], np.arange(1, 2 * len(nus), 2), rtol=1e-12)
    summary = nf.summary()
    json.dumps(summary)  # plain data
    assert summary["structure"]["conservative"] is True
    assert summary["polar_form"][0]["amplitude"] == "0"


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


# -- 3. van der Pol: the limit cycle -------------------------------------------------------
@cache
def van_der_pol_reference(m):
    """Max of x and the frequency on the limit cycle, from a long integration."""
    t_end = 60.0 / m
    sol = integrate(
        lambda _, s: [s[1], m * (1 - s[0] ** 2) * s[1] - s[0]], [2.0, 0.0], t_end, dense=True
    )
    tt = np.linspace(t_end - 5 * math.pi, t_end, 10_000)
    xx = sol.sol(tt)[0]
    peaks = []
    for i in np.flatnonzero((xx[1:-1] > xx[:-2]) & (xx[1:-1] >= xx[2:])) + 1:
        r = minimize_scalar(
            lambda s: -sol.sol(s)[0],
            bounds=(tt[i - 1], tt[i + 1]),
            method="bounded",
            options={"xatol": 1e-12},
        )
        peaks.append((r.x, -r.fun))
    (t_a, _), (t_b, x_b) = peaks[-2], peaks[-1]
    return x_b, 2 * math.pi / (t_b - t_a)


@pytest.mark.parametrize(
    ("m", "bound4", "bound10"),
    [(0.1, 2e-3, 1.5e-4), (0.05, 5e-4, 1e-5)],  # measured 1.3e-3, 8.5e-5; 3.3e-4, 5.3e-6
)
def test_van_der_pol_limit_cycle(m, bound4, bound10):
    peak_ref, freq_ref = van_der_pol_reference(m)
    # The reference itself: the textbook expansion 1 − μ²/16 + 17μ⁴/3072.
    assert freq_ref == pytest.approx(1 - m**2 / 16 + 17 * m**4 / 3072, abs=1e-6)
    errors = {}
    for order in (3, 4, 10):
        nf = normal_form(van_der_pol(), order)
        mode = int(np.flatnonzero(nf.eigenvalues.imag > 0.5)[0])
        assert nf.structure()["constants"] == [2]
        cycles = nf.limit_cycles(mode, parameters={2: m})
        if order == 3:
            # z μ |z|² has degree 4: at N = 3 the amplitude equation has no cubic term.
            assert cycles == []
            continue
        assert len(cycles) == 1 and cycles[0]["stable"]
        c = cycles[0]
        errors[order] = abs(c["peak"][0] - peak_ref)
        assert c["truncation_ratio"] < 0.1
        if order == 10:
            # Measured |Δω| = 0.91 μ⁴ against the integration (incomplete μ⁴ terms at N = 10).
            assert abs(c["frequency"] - freq_ref) < 1.5 * m**4
    assert errors[4] < bound4
    assert errors[10] < bound10
    assert errors[10] < errors[4] / 10


def test_van_der_pol_polar_form_matches_averaging():
    """ȧ = (μ a/2)(1 − a²/4) for x ≈ a cos t, from first-order averaging."""
    nf = normal_form(van_der_pol(), 4)
    (polar,) = nf.polar_form()
    mode = int(polar["mode"][1:]) - 1
    scale = 2 * abs(nf.V[0, mode])  # x ≈ 2 Re(V[0, mode] z): a = scale · r
    r = sp.Symbol(f"r{mode + 1}", nonnegative=True)
    c = sp.Symbol("c3")
    for m, a in [(0.1, 1.0), (0.05, 2.5)]:
        rdot = float(polar["amplitude_expr"].subs({c: m, r: a / scale}))
        assert rdot * scale == pytest.approx(m * a / 2 * (1 - a**2 / 4), rel=1e-9)
    with pytest.raises(NotApplicable, match="limit_cycles"):
        nf.solve([1.0, 0.0, 0.1])


# -- 4. double pendulum ------------------------------------------------------------------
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


# -- 5. where the method does not apply ----------------------------------------------------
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
    with pytest.raises(ValueError, match="not states: k"):
        System.from_sympy([x, v], [v, -x + sp.Symbol("k")])
    with pytest.raises(ValueError, match="2 states but 1"):
        System.from_sympy([x, v], [v])
    with pytest.raises(ValueError, match="at least 2"):
        normal_form(pendulum(), 1)
    with pytest.raises(ValueError, match="not an oscillating mode"):
        normal_form(van_der_pol(), 3).limit_cycles(2)


# -- 6. Jordan blocks ----------------------------------------------------------------------
def test_critically_damped_oscillator_with_jordan_block():
    nf2 = normal_form(critically_damped(), 2)
    np.testing.assert_allclose(nf2.eigenvalues, [-1, -1], atol=1e-12)
    assert np.count_nonzero(nf2.N) == 1
    st = nf2.structure()
    # Poincaré domain (Re λ < 0 for all): ⟨m, λ⟩ − λ_j = 1 − |m| ≠ 0, no resonance at all.
    assert st["linear"] and st["jordan_blocks"] and st["integrable"]
    assert not nf2.near_resonances
    assert min(d["divisor"] for d in nf2.small_divisors) == pytest.approx(1.0)
    x0 = [0.5, 0.0]
    t = np.linspace(0.0, 10.0, 1001)
    ref = integrate(lambda _, s: [s[1], -2 * s[1] - s[0] - 0.1 * s[0] ** 2], x0, 10.0, t_eval=t).y.T
    errors = []
    for order in (2, 3, 4, 5, 7):
        # At degree 2 the only nonlinear terms are the top ones (half the linear ones at
        # x = 0.5), so the default truncation guard (0.1) would refuse; allow it here.
        sol = normal_form(critically_damped(), order).solve(x0, max_truncation_ratio=1.0)
        assert sol.frequencies == []
        assert any(h.sigma == -1 and h.power == 1 for h in sol.terms)  # t e^{-t}
        assert max(h.power for h in sol.terms) == order  # (t e^{-t})^N at degree N
        errors.append(float(np.max(np.abs(sol(t) - ref))))
    # Measured: 5.3e-3, 1.3e-3, 1.7e-4, 2.0e-5, 1.9e-7.
    assert np.all(np.diff(errors) < 0), errors
    assert errors[-1] < 1e-6


# -- 7. periodic forcing -------------------------------------------------------------------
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


def test_solve_refuses_a_start_outside_the_series_region():
    """Duffing with ε = 1 from A = 1 (εA² = 1) is beyond the degree-11 series' reach: there
    Newton found a spurious root and a frequency of 4.87 rad/s against the exact 1.318.
    The truncation-ratio guard refuses it instead of returning that number."""
    x, v = sp.symbols("x v")
    nf = normal_form(System.from_sympy([x, v], [v, -x - x**3]), order=11)
    with pytest.raises(NotApplicable, match="outside the region"):
        nf.solve([1.0, 0.0])
    assert nf.solve([0.5, 0.0]).frequencies[0] == pytest.approx(1.0892, abs=1e-3)


def test_close_but_distinct_frequencies_are_not_a_jordan_block():
    """Two uncoupled Duffing oscillators with ω₂ = 1 + 1e-5: the eigenvalues fall into one
    loose cluster but have independent eigenvectors; each frequency must be that of its own
    oscillator alone (this used to be refused as 'eigenvalues too close to call')."""
    x, v, y, w = sp.symbols("x v y w")
    omega = 1 + 1e-5
    pair = System.from_sympy([x, v, y, w], [v, -x - 0.1 * x**3, w, -(omega**2) * y - 0.1 * y**3])
    nf = normal_form(pair, 5)
    assert not np.any(nf.N)
    freqs = nf.solve([0.1, 0.0, 0.2, 0.0]).frequencies
    single = [
        normal_form(System.from_sympy([x, v], [v, -(om**2) * x - 0.1 * x**3]), 5)
        .solve([a, 0.0]).frequencies[0]
        for om, a in ((1.0, 0.1), (omega, 0.2))
    ]  # fmt: skip
    np.testing.assert_allclose(sorted(freqs), sorted(single), rtol=1e-12)
