"""Closed-form solutions ``x(t)``: the sympy expression against the evaluated sum, and the
harmonics of an odd oscillator."""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp
from oscillators import duffing

from robomodel.analytic.normal_form import normal_form


def test_closed_form_expression():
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
