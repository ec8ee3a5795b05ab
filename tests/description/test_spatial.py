"""The constant chain data of :mod:`robomodel.description.spatial`: elementary matrices against
the symbolic kinematics, each body's transforms against the link's transition matrix, its
motion subspace against a numeric derivative, its spatial inertia against the parallel-axis
theorem and the kinetic energy of a rigid body, and clear errors for symbolic parameters."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import sympy as sp
from robots import random_robot

from robomodel.description.robot import Elementary
from robomodel.description.robot_file import load_robot
from robomodel.description.spatial import (
    Body,
    bodies,
    elementary,
    gravity,
    motion_transform,
    skew,
)
from robomodel.symbolic.kinematics import elementary_matrix, transition_matrices

SEEDS = [0, 1, 2, 3, 100, 101]  # random sizes, and some seven-link chains below
ROBOTS = [(seed, None) for seed in SEEDS[:4]] + [(seed, 7) for seed in SEEDS[4:]]


def _numbers(values) -> np.ndarray:
    return np.array([float(sp.sympify(v)) for v in values])


def _link_inertia(link) -> tuple[float, np.ndarray, np.ndarray]:
    """``(m, c, I_c)`` of a resolved link, as floats."""
    ic = np.array(link.inertia_matrix.tolist(), dtype=float)
    return float(sp.sympify(link.mass)), _numbers(link.com), ic


@pytest.mark.parametrize("kind", ["R", "T"])
@pytest.mark.parametrize("axis", ["x", "y", "z"])
@pytest.mark.parametrize("value", [-2.5, 0.0, 0.3, np.pi / 2])
def test_elementary_matches_the_symbolic_kinematics(kind, axis, value):
    expected = elementary_matrix(Elementary(kind, axis, sp.Float(value))).evalf()
    assert np.allclose(elementary(kind, axis, value), np.array(expected, dtype=float), atol=1e-15)


def test_elementary_rotations_compose_and_shifts_add():
    for axis in "xyz":
        both = elementary("R", axis, 0.4) @ elementary("R", axis, -1.1)
        assert np.allclose(both, elementary("R", axis, -0.7), atol=1e-15)
        shifts = elementary("T", axis, 0.25) @ elementary("T", axis, 0.5)
        assert np.array_equal(shifts, elementary("T", axis, 0.75))


def test_skew_is_the_cross_product():
    rng = np.random.default_rng(0)
    for _ in range(5):
        a, b = rng.normal(size=(2, 3))
        assert np.allclose(skew(a) @ b, np.cross(a, b), atol=1e-15)
        assert np.array_equal(skew(a), -skew(a).T)


def test_motion_transform_of_a_shift_and_of_a_product():
    rng = np.random.default_rng(1)
    p = rng.normal(size=3)
    w, v = rng.normal(size=(2, 3))
    shift = np.eye(4)
    shift[:3, 3] = p
    moved = motion_transform(shift) @ np.concatenate([w, v])
    assert np.allclose(moved, np.concatenate([w, v + np.cross(w, p)]), atol=1e-14)
    a = elementary("R", "x", 0.3) @ elementary("T", "y", 0.5) @ elementary("R", "z", -1.2)
    b = elementary("T", "z", -0.4) @ elementary("R", "y", 0.8)
    # O_0 -> O_1 -> O_2 in two steps is one step through A_01 A_12.
    assert np.allclose(
        motion_transform(a @ b), motion_transform(b) @ motion_transform(a), atol=1e-14
    )


@pytest.mark.parametrize("key", ROBOTS, ids=str)
def test_bodies_rebuild_the_transition_matrices(key):
    robot = random_robot(*key).resolved()
    chain = bodies(robot)
    assert len(chain) == robot.dof
    rng = np.random.default_rng(2)
    q = rng.uniform(-2, 2, robot.dof)
    symbolic = transition_matrices(robot)
    for i, (b, matrix) in enumerate(zip(chain, symbolic, strict=True)):
        expected = np.array(matrix.subs(robot.q[i], q[i]).evalf(), dtype=float)
        joint = elementary(b.kind, "xyz"[b.axis], b.sign * q[i])
        assert np.allclose(b.before @ joint @ b.after, expected, atol=1e-12), (key, i)
        link = robot.links[i]
        assert b.kind == ("R" if link.joint.kind == "revolute" else "T")
        assert "xyz"[b.axis] == link.joint.axis and b.sign == float(link.joint.sign)


@pytest.mark.parametrize("key", ROBOTS, ids=str)
def test_motion_subspace_is_the_velocity_of_a_unit_joint_rate(key):
    # A_{i-1,i}(q) = [R p]: link i moves relative to i-1 with ω = (Rᵀ dR/dq)^∨ and the
    # velocity of the point at O_i's origin v = Rᵀ dp/dq, both in O_i, at q̇ = 1.
    robot = random_robot(*key).resolved()
    h = 1e-6
    q = np.random.default_rng(3).uniform(-2, 2, robot.dof)
    for b, qi in zip(bodies(robot), q, strict=True):

        def a(x, b=b):
            return b.before @ elementary(b.kind, "xyz"[b.axis], b.sign * x) @ b.after

        rot = a(qi)[:3, :3]
        rate = (a(qi + h) - a(qi - h)) / (2 * h)
        w = rot.T @ rate[:3, :3]
        expected = np.array([w[2, 1], w[0, 2], w[1, 0], *(rot.T @ rate[:3, 3])])
        assert np.allclose(b.motion, expected, atol=1e-8), key
        assert np.isclose(np.linalg.norm(b.motion[:3] if b.kind == "R" else b.motion[3:]), 1)


@pytest.mark.parametrize("key", ROBOTS, ids=str)
def test_inertia_is_the_parallel_axis_theorem(key):
    robot = random_robot(*key).resolved()
    for b, link in zip(bodies(robot), robot.links, strict=True):
        m, c, ic = _link_inertia(link)
        about_origin = ic + m * (c @ c * np.eye(3) - np.outer(c, c))
        assert np.allclose(b.inertia[:3, :3], about_origin, atol=1e-13)
        assert np.allclose(b.inertia[:3, 3:], m * skew(c), atol=1e-13)
        assert np.array_equal(b.inertia[3:, :3], b.inertia[:3, 3:].T)
        assert np.array_equal(b.inertia[3:, 3:], m * np.eye(3))
        assert np.allclose(b.inertia, b.inertia.T, atol=1e-15)
        assert np.linalg.eigvalsh(b.inertia).min() > -1e-12


@pytest.mark.parametrize("key", ROBOTS[:3], ids=str)
def test_inertia_gives_the_kinetic_energy_of_the_body(key):
    # T = ½ m |v_c|² + ½ ωᵀ I_c ω with v_c = v + ω × c the velocity of the centre of mass.
    robot = random_robot(*key).resolved()
    rng = np.random.default_rng(4)
    for b, link in zip(bodies(robot), robot.links, strict=True):
        m, c, ic = _link_inertia(link)
        w, v = rng.normal(size=(2, 3))
        vc = v + np.cross(w, c)
        expected = 0.5 * m * vc @ vc + 0.5 * w @ ic @ w
        spatial_velocity = np.concatenate([w, v])
        assert np.isclose(0.5 * spatial_velocity @ b.inertia @ spatial_velocity, expected)


def test_mp5_gravity_and_axes():
    robot = load_robot("mp5")
    assert gravity(robot).tolist() == [0.0, 0.0, -9.81]
    chain = bodies(robot)
    assert all(isinstance(b, Body) for b in chain)
    # Rz(q1) Tz(a1) Rx(-pi/2) | Rz(-pi/2) Tz(a2) Rx(q2) | Tx(q3) | Tx(a4) Rx(q4) | ... Rx(q5)
    assert [(b.kind, "xyz"[b.axis], b.sign) for b in chain] == [
        ("R", "z", 1.0),
        ("R", "x", 1.0),
        ("T", "x", 1.0),
        ("R", "x", 1.0),
        ("R", "x", 1.0),
    ]
    # The column's Tz(a1) Rx(-pi/2) after its joint, nothing after the arm's Tx(q3).
    assert np.allclose(chain[0].after, elementary("T", "z", 0.3) @ elementary("R", "x", -np.pi / 2))
    assert np.array_equal(chain[2].after, np.eye(4))
    assert chain[2].motion.tolist() == [0.0, 0.0, 0.0, 1.0, 0.0, 0.0]
    with pytest.raises(dataclasses.FrozenInstanceError):
        chain[0].kind = "T"  # type: ignore[misc]


def test_symbolic_parameters_are_refused_by_name():
    with pytest.raises(ValueError, match=r"is symbolic \(a2\); give the parameters values"):
        bodies(load_robot("mp5", symbolic=["a2"]))
    with pytest.raises(ValueError, match=r"mass is symbolic \(m3\)"):
        bodies(load_robot("mp5", symbolic=["m3"]))
    g = sp.Symbol("g", real=True)
    robot = dataclasses.replace(load_robot("mp5"), gravity=(0, 0, -g))
    with pytest.raises(ValueError, match=r"gravity is symbolic \(g\)"):
        gravity(robot)
    bodies(robot)  # the bodies do not need gravity
