"""The result of the solver, :class:`NormalForm`: the transformation and its inverse, the
conjugate pairs, backbones against elliptic integrals, van der Pol's limit cycle against long
integration and its amplitude equation against first-order averaging, the refusal of a start
outside the series' region, and the summary as plain data."""

from __future__ import annotations

import json
import math
from functools import cache

import numpy as np
import pytest
import sympy as sp
from oscillators import (
    double_pendulum,
    duffing,
    duffing_frequency,
    integrate,
    pendulum,
    van_der_pol,
)
from scipy.optimize import minimize_scalar

from robomodel.analytic.normal_form import normal_form
from robomodel.analytic.system import NotApplicable, System


def test_transformation_is_real_on_real_states():
    nf = normal_form(pendulum(), 7)
    z = nf.to_normal([0.7, -0.3])
    np.testing.assert_allclose(nf.transform(z), [0.7, -0.3], atol=1e-13)
    pair = nf.structure()["pairs"]
    assert abs(z[pair[0]] - np.conj(z[0])) < 1e-13  # conjugate coordinates
    zz = np.array([0.2 + 0.1j, 0.2 - 0.1j])[[0, 1] if pair[0] == 1 else [1, 0]]
    assert np.max(np.abs(nf.transform(zz).imag)) < 1e-15


def test_pairs_are_the_conjugate_eigenvalues():
    nf = normal_form(double_pendulum()[0], 3)
    pairs = nf.pairs()
    assert sorted(pairs) == [0, 1, 2, 3]
    for i, j in pairs.items():
        assert pairs[j] == i and i != j
        assert abs(nf.eigenvalues[j] - nf.eigenvalues[i].conjugate()) < 1e-12
    assert pairs == nf.structure()["pairs"]
    # van der Pol's unfolded μ has the real eigenvalue 0: no partner.
    assert 2 not in normal_form(van_der_pol(), 3).pairs()


def test_backbone_matches_elliptic_frequency():
    nf = normal_form(duffing(sp.Rational(1, 10)), 9)
    mode = int(np.argmax(nf.eigenvalues.imag))
    # Measured |Δω|: 2.1e-11, 2.1e-8, 1.9e-6 at amplitudes 0.32, 0.63, 0.99.
    for point, bound in zip(nf.backbone(mode, [0.05, 0.2, 0.5]), [1e-10, 1e-7, 1e-5], strict=True):
        a = point["amplitude"][0]
        assert abs(point["frequency"] - duffing_frequency(0.1, a)) < bound
        assert point["truncation_ratio"] < 1e-4


def test_summary_is_plain_data():
    nf = normal_form(duffing(sp.Rational(1, 10)), 7)
    summary = nf.summary()
    json.dumps(summary)  # plain data
    assert summary["structure"]["conservative"] is True
    assert summary["polar_form"][0]["amplitude"] == "0"


# -- van der Pol: the limit cycle ----------------------------------------------------------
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


def test_solve_refuses_a_start_outside_the_series_region():
    """Duffing with ε = 1 from A = 1 (εA² = 1) is beyond the degree-11 series' reach: there
    Newton found a spurious root and a frequency of 4.87 rad/s against the exact 1.318.
    The truncation-ratio guard refuses it instead of returning that number."""
    x, v = sp.symbols("x v")
    nf = normal_form(System.from_sympy([x, v], [v, -x - x**3]), order=11)
    with pytest.raises(NotApplicable, match="outside the region"):
        nf.solve([1.0, 0.0])
    assert nf.solve([0.5, 0.0]).frequencies[0] == pytest.approx(1.0892, abs=1e-3)
