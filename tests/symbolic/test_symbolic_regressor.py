"""The symbolic regressor: readable entries, and the same numbers as the numeric recursion."""

from __future__ import annotations

import numpy as np
import sympy as sp

from robomodel.description.robot_file import load_robot
from robomodel.numeric.regressor_numeric import Regressor
from robomodel.symbolic.regressor import regressor_matrix


def test_the_double_pendulum_s_regressor_is_the_textbook_one():
    robot = load_robot("pendulum2")
    y = regressor_matrix(robot)
    q1, q2 = robot.q
    qd1, _ = robot.qd
    qdd1, qdd2 = robot.qdd
    # Row 2 (the elbow, joint about x, the rods along -z, l1 = 1 m), derived by hand: the
    # first moment (0, my2, mz2) feels the elbow's acceleration with gravity as an upward
    # one, a = (0, -qdd1, qd1²) in O_1 plus 9.81 along z_0, turned by q2 about x;
    # τ2 = Ixx2 (q̈1 + q̈2) + my2 a_z - mz2 a_y.
    names = Regressor(robot).names
    row = dict(zip(names, y.row(1), strict=True))
    assert sp.simplify(row["Ixx2"] - (qdd1 + qdd2)) == 0
    a_z = qd1**2 * sp.cos(q2) - qdd1 * sp.sin(q2) + sp.Rational(981, 100) * sp.cos(q1 + q2)
    a_y = qd1**2 * sp.sin(q2) + qdd1 * sp.cos(q2) + sp.Rational(981, 100) * sp.sin(q1 + q2)
    assert sp.simplify(row["my2"] - a_z) == 0
    assert sp.simplify(row["mz2"] + a_y) == 0
    assert all(row[f"{p}1"] == 0 for p in ("m", "mx", "Izz"))  # the elbow does not feel link 1


def test_the_readable_matrix_evaluates_to_the_numeric_regressor():
    robot = load_robot("mp5")
    y = regressor_matrix(robot)
    numeric = Regressor(robot)
    rng = np.random.default_rng(2)
    for q, qd, qdd in rng.uniform(-1.5, 1.5, (3, 3, robot.dof)):
        symbols = [*robot.q, *robot.qd, *robot.qdd]
        values = dict(zip(symbols, [*q, *qd, *qdd], strict=True))
        got = np.array(y.subs(values).evalf(), dtype=float)
        np.testing.assert_allclose(got, numeric(q, qd, qdd), rtol=1e-12, atol=1e-12)
    # the lift (joint 3, prismatic and vertical) carries links 3-5 against gravity
    row = dict(zip(numeric.names, y.row(2), strict=True))
    assert row["m3"] == row["m4"] == row["m5"] == robot.qdd[2] + sp.Rational(981, 100)
