"""Kinematics: frames against the independent numeric chain, Jacobian against derivatives."""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp
from robots import random_robot

from robomodel.description.robot import Elementary
from robomodel.description.robot_file import load_robot
from robomodel.description.spatial import elementary
from robomodel.numeric.newton_euler_numeric import Chain
from robomodel.symbolic.kinematics import elementary_matrix, frames, jacobian, tool_point


@pytest.mark.parametrize("kind", ["R", "T"])
@pytest.mark.parametrize("axis", ["x", "y", "z"])
def test_elementary_matrices_match_numeric(kind, axis):
    v = 0.7
    sym = np.array(elementary_matrix(Elementary(kind, axis, sp.Float(v))).evalf(), dtype=float)
    assert np.allclose(sym, elementary(kind, axis, v), atol=1e-15)
    if kind == "R":
        r = sym[:3, :3]
        assert np.allclose(r @ r.T, np.eye(3), atol=1e-15)
        assert np.isclose(np.linalg.det(r), 1.0)


@pytest.mark.parametrize("seed", range(6))
def test_frames_match_numeric_chain(seed):
    robot = random_robot(seed, n=3)
    chain = Chain.from_robot(robot)
    q = np.random.default_rng(seed).uniform(-2, 2, 3)
    sub = dict(zip(robot.q, q, strict=True))
    for sym, num in zip(frames(robot), chain.frames(q), strict=True):
        assert np.allclose(np.array(sym.subs(sub).evalf(), dtype=float), num, atol=1e-12)


@pytest.mark.parametrize("seed", range(3))
def test_jacobian_linear_rows_are_the_tool_point_derivative(seed):
    robot = random_robot(seed, n=2)
    j = jacobian(robot)
    p = tool_point(robot)
    diff = j[:3, :] - p.jacobian(robot.q)
    rng = np.random.default_rng(seed)
    for _ in range(3):
        sub = dict(zip(robot.q, rng.uniform(-2, 2, robot.dof), strict=True))
        assert np.abs(np.array(diff.subs(sub).evalf(), dtype=float)).max() < 1e-12


def test_jacobian_angular_rows_give_the_rotation_rate():
    """[ω]× = Ṙ Rᵀ, checked numerically with a central difference along q̇."""
    robot = random_robot(2, n=2)
    j = jacobian(robot)
    a = frames(robot)[-1]
    rng = np.random.default_rng(0)
    q, qd = rng.uniform(-1, 1, (2, 2))
    h = 1e-6

    def rot(x):
        return np.array(a[:3, :3].subs(dict(zip(robot.q, x, strict=True))).evalf(), dtype=float)

    rdot = (rot(q + h * qd) - rot(q - h * qd)) / (2 * h)
    w = rdot @ rot(q).T
    omega = np.array([w[2, 1], w[0, 2], w[1, 0]])
    jn = np.array(j.subs(dict(zip(robot.q, q, strict=True))).evalf(), dtype=float)
    assert np.allclose(jn[3:] @ qd, omega, atol=1e-8)


def test_mp5_gripper_point_is_compact():
    robot = load_robot("mp5", symbolic=["a1", "a2", "a4", "a5"])
    q1, q2, q3, q4, _ = robot.q
    a1, a2, a4, a5 = (sp.Symbol(s, real=True) for s in ("a1", "a2", "a4", "a5"))
    p = tool_point(robot)
    expected = sp.Matrix(
        [
            -a2 * sp.sin(q1) - a5 * sp.sin(q1 + q2 + q4),
            a2 * sp.cos(q1) + a5 * sp.cos(q1 + q2 + q4),
            a1 + a4 + q3,
        ]
    )
    assert p == expected  # the canonical form is unique, so structural equality is meaningful
