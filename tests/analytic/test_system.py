"""Systems ``ẋ = f(x)``: unfolded parameters and forcing oscillators, the Taylor expansion,
the equilibrium and the linear part."""

from __future__ import annotations

import math

import numpy as np
import pytest
import sympy as sp
from oscillators import forced_duffing, mu, pendulum, u, v, x

from robomodel.analytic.system import System, find_equilibrium, linear_part


def test_from_sympy_argument_errors():
    with pytest.raises(ValueError, match="not states: k"):
        System.from_sympy([x, v], [v, -x + sp.Symbol("k")])
    with pytest.raises(ValueError, match="2 states but 1"):
        System.from_sympy([x, v], [v])


def test_parameters_and_forcing_become_states():
    system = System.from_sympy(
        [x, v], [v, -x + mu * v + u], parameters={mu: 0.25}, forcing={u: 2.0}, point=[0.1, 0.0]
    )
    assert system.names == ("x", "v", "mu", "u", "u_s")
    assert system.parameters == (2,)
    assert system.oscillators == ((3, 4, 2.0),)
    np.testing.assert_array_equal(system.point, [0.1, 0.0, 0.25, 0.0, 0.0])
    # ẋ = v, v̇ = −x + μ v + u, μ̇ = 0, u̇ = −Ω u_s, u̇_s = Ω u
    np.testing.assert_allclose(system([1.0, 2.0, 0.5, 3.0, 4.0]), [2.0, 3.0, 0.0, -8.0, 6.0])


def test_taylor_coefficients():
    """sin expanded about x0 = 0.3: f_v = −sin(0.3 + h) = −sin 0.3 − cos 0.3 h + sin 0.3 h²/2 ..."""
    series = pendulum().taylor([0.3, 0.0], 3)
    coeffs = series[1].coeffs
    exps = series[1].algebra.exponents
    expected = {(0, 0): -math.sin(0.3), (1, 0): -math.cos(0.3), (2, 0): math.sin(0.3) / 2,
                (3, 0): math.cos(0.3) / 6}  # fmt: skip
    for k, e in enumerate(exps.tolist()):
        assert coeffs[k] == pytest.approx(expected.get(tuple(e), 0.0), abs=1e-15)


def test_equilibrium_keeps_parameters_and_oscillators_fixed():
    # x'' = −x − 2 + x²/10 + μ: the equilibrium moves with μ, which stays at its value.
    system = System.from_sympy([x, v], [v, -x - 2 + x**2 / 10 + mu], parameters={mu: 0.5})
    x0, residual = find_equilibrium(system, [-1.0, 0.3, 0.5])
    assert residual < 1e-12
    assert x0[2] == 0.5
    assert x0[0] == pytest.approx(5 - math.sqrt(45 - 10 * 0.5), rel=1e-12)
    assert x0[1] == pytest.approx(0.0, abs=1e-12)
    forced = forced_duffing()
    x0, residual = find_equilibrium(forced, [0.2, 0.1, 0.7, 0.4])
    np.testing.assert_allclose(x0, 0.0, atol=1e-12)  # the oscillator's centre is 0
    # No equilibrium: the residual says so, the caller decides.
    _, residual = find_equilibrium(System.from_sympy([x, v], [v, 1 + x**2]))
    assert residual == pytest.approx(1.0, rel=1e-6)


def test_linear_part_is_the_jacobian():
    system = System.from_sympy([x, v], [v, -sp.sin(x) - 0.1 * v * x**2])
    A = linear_part(system, [0.4, 0.2])
    np.testing.assert_allclose(A, [[0.0, 1.0], [-math.cos(0.4) - 0.2 * 0.4 * 0.2, -0.1 * 0.16]],
                               rtol=1e-14)  # fmt: skip
