"""The systems and exact references the tests of the normal-form solver share: Duffing, the
pendulum, van der Pol (μ unfolded), a critically damped and a forced oscillator, the double
pendulum from its Lagrangian, elliptic-integral frequencies, and tight integration."""

from __future__ import annotations

import math
from functools import cache

import sympy as sp
from scipy.integrate import solve_ivp
from scipy.special import ellipk

from robomodel.analytic.system import System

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


def duffing_frequency(eps, a):
    m = eps * a**2 / (2 * (1 + eps * a**2))
    return math.pi * math.sqrt(1 + eps * a**2) / (2 * ellipk(m))


def pendulum_frequency(a):
    return math.pi / (2 * ellipk(math.sin(a / 2) ** 2))
