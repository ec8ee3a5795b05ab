"""Pinocchio as an external oracle for the dynamics of random serial robots.

Every robot is rebuilt as a Pinocchio model (one 1-DoF joint per link), and Pinocchio's
CRBA, RNEA, ABA, non-linear effects, generalized gravity, forward kinematics and frame
Jacobian are compared with the symbolic Lagrange model (through
:class:`robomodel.numeric.lambdified_model.NumericModel`) and with the recursive Newton–Euler chain
(:class:`robomodel.numeric.newton_euler_numeric.Chain`), to a relative 1e-9.
"""

from __future__ import annotations

from functools import cache

import numpy as np
import pytest
import sympy as sp

pin = pytest.importorskip("pinocchio")


from pinocchio_builder import _float, pinocchio_model, split_links  # noqa: E402,F401
from robots import random_robot  # noqa: E402

from robomodel.description.robot import Robot  # noqa: E402
from robomodel.description.robot_file import load_robot  # noqa: E402
from robomodel.numeric.lambdified_model import NumericModel  # noqa: E402
from robomodel.numeric.newton_euler_numeric import Chain  # noqa: E402
from robomodel.symbolic.lagrange import SymbolicModel  # noqa: E402

RTOL = 1e-9
STATES = 4  # random states per robot

# (seed, n) of the robots checked against the symbolic model. The symbolic derivation with
# simplify="none" grows quickly with the number of revolute joints, so the sizes are spread
# over 1..7 with joint mixes whose derivation stays cheap (a few seconds at most each).
SYMBOLIC_ROBOTS = [(3, 1), (5, 2), (8, 3), (3, 4), (6, 5), (1, 6), (4, 6), (0, 7)]
# The recursive chain is cheap: many more robots, random sizes 1..7 plus all-seven-link ones.
CHAIN_ROBOTS = [(seed, None) for seed in range(20)] + [(seed, 7) for seed in range(100, 110)]

# -- helpers -----------------------------------------------------------------------------


def assert_close(actual, expected, what: str = "") -> None:
    """``max|a - b| <= RTOL * max(1, max|b|)``, with equal shapes."""
    actual, expected = np.asarray(actual, dtype=float), np.asarray(expected, dtype=float)
    assert actual.shape == expected.shape, f"{what}: shape {actual.shape} != {expected.shape}"
    assert np.all(np.isfinite(actual)) and np.all(np.isfinite(expected)), what
    scale = max(1.0, float(np.max(np.abs(expected), initial=0.0)))
    err = float(np.max(np.abs(actual - expected), initial=0.0))
    assert err <= RTOL * scale, f"{what}: max error {err:.3e} > {RTOL:g} * {scale:.3e}"


def states(robot: Robot, seed: int, count: int = STATES):
    """Random ``(q, qd, qdd, tau)``: revolute angles in (-π, π), prismatic in (-1, 1) m."""
    rng = np.random.default_rng(seed)
    revolute = np.array([j.kind == "revolute" for j in robot.joints])
    for _ in range(count):
        q = np.where(revolute, rng.uniform(-np.pi, np.pi, robot.dof), rng.uniform(-1, 1, robot.dof))
        yield (
            q,
            rng.normal(size=robot.dof),
            rng.normal(size=robot.dof),
            10 * rng.normal(size=robot.dof),
        )


@cache
def _robot(key) -> Robot:
    if key == "mp5":
        return load_robot("mp5").resolved()
    seed, n = key
    return random_robot(seed, n).resolved()


@cache
def _numeric(key) -> NumericModel:
    return NumericModel(SymbolicModel(_robot(key), simplify="none"))


@cache
def _pinocchio(key):
    return pinocchio_model(_robot(key))


def _state_seed(key) -> int:
    return 7919 if key == "mp5" else 1000 * key[0] + (key[1] or 0)


class _Pin:
    """Pinocchio's answers for one model, with a fresh Data per call."""

    def __init__(self, key) -> None:
        self.model, self.frame_id = _pinocchio(key)

    def data(self):
        return self.model.createData()

    def mass_matrix(self, q):
        m = pin.crba(self.model, self.data(), q)
        return np.triu(m) + np.triu(m, 1).T

    def bias(self, q, qd):
        return pin.nonLinearEffects(self.model, self.data(), q, qd)

    def gravity(self, q):
        return pin.computeGeneralizedGravity(self.model, self.data(), q)

    def inverse_dynamics(self, q, qd, qdd):
        return pin.rnea(self.model, self.data(), q, qd, qdd)

    def forward_dynamics(self, q, qd, tau):
        return pin.aba(self.model, self.data(), q, qd, tau)

    def frames(self, q, afters):
        data = self.data()
        pin.forwardKinematics(self.model, data, q)
        return [data.oMi[i + 1].homogeneous @ after for i, (_, after) in enumerate(afters)]

    def tool_and_jacobian(self, q):
        data = self.data()
        jac = pin.computeFrameJacobian(
            self.model, data, q, self.frame_id, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        )
        pin.updateFramePlacements(self.model, data)
        # Pinocchio hands a one-column matrix back as a vector.
        return data.oMf[self.frame_id].translation.copy(), jac.reshape(6, self.model.nv)


ALL_SYMBOLIC = [*SYMBOLIC_ROBOTS, "mp5"]
ALL_CHAIN = [*CHAIN_ROBOTS, "mp5"]


def _id(key) -> str:
    return key if isinstance(key, str) else f"seed{key[0]}-n{key[1] or 'rand'}"


def _compare_dynamics(key, reference) -> None:
    robot = _robot(key)
    oracle = _Pin(key)
    for k, (q, qd, qdd, tau) in enumerate(states(robot, _state_seed(key))):
        where = f"{_id(key)} state {k}"
        assert_close(reference.mass_matrix(q), oracle.mass_matrix(q), f"{where}: M")
        assert_close(reference.bias(q, qd), oracle.bias(q, qd), f"{where}: bias")
        assert_close(
            reference.inverse_dynamics(q, qd, qdd),
            oracle.inverse_dynamics(q, qd, qdd),
            f"{where}: inverse dynamics",
        )
        assert_close(
            reference.forward_dynamics(q, qd, tau),
            oracle.forward_dynamics(q, qd, tau),
            f"{where}: forward dynamics",
        )
        # Gravity alone (the chain has no g(q) of its own: it is the bias at rest).
        if isinstance(reference, NumericModel):
            gravity = reference.gravity(q)
        else:
            gravity = reference.bias(q, np.zeros(robot.dof))
        assert_close(gravity, oracle.gravity(q), f"{where}: gravity")


# -- the oracle model itself ----------------------------------------------------------------


@pytest.mark.parametrize("key", ALL_CHAIN, ids=_id)
def test_pinocchio_model_structure(key):
    robot = _robot(key)
    model, frame_id = _pinocchio(key)
    assert model.njoints == robot.dof + 1
    assert model.nq == model.nv == robot.dof
    assert model.frames[frame_id].parentJoint == robot.dof
    total = sum(_float(link.mass) for link in robot.links)
    assert abs(sum(inertia.mass for inertia in model.inertias) - total) <= 1e-12 * total
    # Positive motion of every joint along (about) sign * e_axis of the frame before it.
    for i, joint in enumerate(robot.joints, start=1):
        qd = np.zeros(robot.dof)
        qd[i - 1] = 1.0
        data = model.createData()
        pin.forwardKinematics(model, data, np.zeros(robot.dof), qd)
        v = data.v[i]
        direction = v.angular if joint.kind == "revolute" else v.linear
        expected = joint.sign * np.eye(3)["xyz".index(joint.axis)]
        assert_close(direction, expected, f"{_id(key)} joint {i} axis")


# -- against the symbolic Lagrange model ----------------------------------------------------


@pytest.mark.parametrize("key", ALL_SYMBOLIC, ids=_id)
def test_lagrange_dynamics_match_pinocchio(key):
    _compare_dynamics(key, _numeric(key))


@pytest.mark.parametrize("key", ALL_SYMBOLIC, ids=_id)
def test_lagrange_kinematics_match_pinocchio(key):
    robot = _robot(key)
    num = _numeric(key)
    oracle = _Pin(key)
    afters = split_links(robot)
    for k, (q, *_) in enumerate(states(robot, _state_seed(key))):
        where = f"{_id(key)} state {k}"
        ours = num.frames(q)
        theirs = oracle.frames(q, afters)
        assert len(ours) == len(theirs) == robot.dof
        for i, (a, b) in enumerate(zip(ours, theirs, strict=True), start=1):
            assert_close(a, b, f"{where}: A_0{i}")
        tool, jac = oracle.tool_and_jacobian(q)
        assert_close(num.tool(q), tool, f"{where}: tool point")
        assert_close(num.jacobian(q), jac, f"{where}: Jacobian")


# -- against the recursive Newton–Euler chain -----------------------------------------------


@pytest.mark.parametrize("key", ALL_CHAIN, ids=_id)
def test_chain_dynamics_match_pinocchio(key):
    _compare_dynamics(key, Chain.from_robot(_robot(key)))


@pytest.mark.parametrize("key", ALL_CHAIN, ids=_id)
def test_chain_frames_match_pinocchio(key):
    robot = _robot(key)
    chain = Chain.from_robot(robot)
    oracle = _Pin(key)
    afters = split_links(robot)
    for k, (q, *_) in enumerate(states(robot, _state_seed(key))):
        ours = chain.frames(q)
        theirs = oracle.frames(q, afters)
        assert len(ours) == len(theirs) == robot.dof
        for i, (a, b) in enumerate(zip(ours, theirs, strict=True), start=1):
            assert_close(a, b, f"{_id(key)} state {k}: A_0{i}")
        # The tool point from the chain's last frame.
        tool, _ = oracle.tool_and_jacobian(q)
        point = ours[-1] @ np.array([*(_float(t) for t in robot.tool), 1.0])
        assert_close(point[:3], tool, f"{_id(key)} state {k}: tool point")


# -- the comparison can fail ------------------------------------------------------------------


def test_oracle_detects_a_wrong_mass():
    """A robot with one mass changed must disagree with the oracle of the original."""
    from dataclasses import replace

    key = (0, 7)
    robot = _robot(key)
    links = list(robot.links)
    links[-1] = replace(links[-1], mass=sp.sympify(links[-1].mass) * 1.01)
    wrong = Chain.from_robot(replace(robot, links=tuple(links)))
    oracle = _Pin(key)
    q, qd, _, _ = next(states(robot, 1))
    with pytest.raises(AssertionError):
        assert_close(wrong.mass_matrix(q), oracle.mass_matrix(q), "M")
    with pytest.raises(AssertionError):
        assert_close(wrong.bias(q, qd), oracle.bias(q, qd), "bias")
