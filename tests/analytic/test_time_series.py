"""Taylor series in time: coefficients, radius of convergence, validity against references."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from robomodel.analytic.power_series import sin
from robomodel.analytic.time_series import taylor_in_time


def test_pendulum_series_matches_tight_integration_inside_its_radius():
    ts = taylor_in_time(lambda x: [x[1], -sin(x[0])], [1.0, 0.0], degree=30)
    t = np.linspace(0.0, 1.0, 11)
    ref = solve_ivp(lambda _t, y: [y[1], -np.sin(y[0])], (0, 1), [1.0, 0.0], t_eval=t,
                    method="DOP853", rtol=1e-13, atol=1e-13)  # fmt: skip
    assert np.max(np.abs(ts(t) - ref.y.T)) < 1e-11  # rad, rad/s
    # The derivative of the series is the series of the velocity.
    assert np.max(np.abs(ts(t, derivative=1)[:, 0] - ts(t)[:, 1])) < 1e-11


def test_radius_of_a_pole_at_t_equals_one():
    # x' = x², x(0) = 1  ->  x = 1/(1 - t): every coefficient is 1, radius exactly 1 s.
    ts = taylor_in_time(lambda x: [x[0] * x[0]], [1.0], degree=40)
    assert np.allclose(ts.coeffs[0], 1.0, rtol=1e-12)
    assert ts.radius()["overall"] == pytest.approx(1.0, rel=1e-9)
    t = np.linspace(0.0, 0.95, 96)
    check = ts.valid_until(t, (1 / (1 - t))[:, None], tol=1e-6)
    # Truncation error t^41/(1-t) reaches 1e-6 relative near t = 0.71 s.
    assert not check["whole_span"]
    assert 0.6 < check["t_valid"] < 0.8


def test_polynomial_motion_has_an_infinite_radius_and_is_exact():
    # Constant acceleration 0.19 m/s² from rest: q = 0.095 t² (the paper's q3).
    ts = taylor_in_time(lambda x: [x[1], 0.19], [0.0, 0.0], degree=10)
    assert ts.radius()["overall"] == float("inf")
    t = np.linspace(0, 10, 5)
    assert np.allclose(ts(t)[:, 0], 0.095 * t**2, rtol=0, atol=1e-12)
    assert ts.valid_until(t, np.column_stack([0.095 * t**2, 0.19 * t]))["whole_span"]
