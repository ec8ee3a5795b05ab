"""Exact reductions: the closed forms must solve the equations they come from."""

from __future__ import annotations

import numpy as np
import sympy as sp
from scipy.integrate import solve_ivp

from robomodel.description.robot_file import load_robot
from robomodel.numeric.lambdified_model import NumericModel
from robomodel.symbolic.lagrange import SymbolicModel
from robomodel.symbolic.reductions import (
    TIME,
    closed_forms,
    constant_inertia_combinations,
    cyclic_directions,
)

PAPER_FORCES = [6000, 1000, 700, 900, 0.01]
MODEL = SymbolicModel(load_robot("mp5"))


def test_paper_closed_forms():
    forms = {str(eq.lhs): eq.rhs for eq in closed_forms(MODEL, PAPER_FORCES)}
    t = TIME
    assert sp.simplify(forms["q3"] - sp.Rational(95, 1000) * t**2) == 0
    assert sp.simplify(forms["q5"] - sp.Rational(5, 100) * t**2) == 0


def test_directions_found_for_mp5():
    cyc = {tuple(m.direction) for m in cyclic_directions(MODEL)}
    assert cyc == {(1, 0, 0, 0, 0), (0, 1, 0, -1, 0), (0, 0, 0, 0, 1)}
    comb = {tuple(c.direction): c for c in constant_inertia_combinations(MODEL)}
    assert set(comb) == {(0, 0, 1, 0, 0), (0, 1, 0, -1, 0), (0, 0, 0, 0, 1)}
    assert list(comb[(0, 1, 0, -1, 0)].row) == [sp.Rational(9, 20), sp.Rational(9, 20), 0, 0, 0]


def test_closed_forms_hold_along_an_integrated_motion():
    """Integrate the full coupled equations from a non-rest start and check every reduction."""
    num = NumericModel(MODEL)
    q0 = np.array([0.1, -0.2, 0.05, 0.3, -0.4])
    qd0 = np.array([0.5, -0.3, 0.1, 0.2, 0.7])
    tau = np.array([2.0, 1.0, 700.0, 0.5, 0.01])

    def rhs(_t, x):
        return np.concatenate([x[5:], num.forward_dynamics(x[:5], x[5:], tau)])

    t_end = 1.0
    sol = solve_ivp(rhs, (0, t_end), np.concatenate([q0, qd0]), rtol=1e-11, atol=1e-12)
    q, qd = sol.y[:5, -1], sol.y[5:, -1]
    values = {
        **dict(zip(MODEL.q, q, strict=True)),
        **dict(zip(MODEL.qd, qd, strict=True)),
        TIME: t_end,
    }
    eqs = closed_forms(MODEL, tau, q0, qd0)
    assert len(eqs) == 6
    for eq in eqs:
        lhs, rhs_ = float(eq.lhs.subs(values)), float(eq.rhs.subs(values))
        assert abs(lhs - rhs_) < 1e-7 * max(1.0, abs(rhs_)), eq


def test_symbolic_closed_form_of_the_lift():
    model = SymbolicModel(load_robot("mp5", symbolic=["m3", "m4", "m5"]))
    forms = {str(eq.lhs): eq.rhs for eq in closed_forms(model)}
    m3, m4, m5 = (sp.Symbol(s, real=True) for s in ("m3", "m4", "m5"))
    q3_expected = TIME**2 / 2 * (model.tau[2] / (m3 + m4 + m5) - sp.Rational(981, 100))
    assert sp.simplify(forms["q3"] - q3_expected) == 0
