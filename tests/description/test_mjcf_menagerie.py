"""The MJCF reader on real MuJoCo Menagerie arms, against MuJoCo's own numbers.

Each arm of :data:`mjcf_arms.ARMS` is read with ``load_robot(file, base=, tip=)`` from the XML
as shipped (no mesh files) and compared with the independent oracle of tests/mjcf_arms.py at
seeded random states: M with its armature, h = C q̇ + g against ``qfrc_bias``, g, the viscous
friction against ``−qfrc_passive``, inverse dynamics against ``mj_inverse`` and forward
dynamics against ``mj_forward`` (MuJoCo's frictionloss is a constraint, off in the oracle: our
Coulomb friction is set to 0 for those two), the link frames and the tip body's pose.

Tolerance: every quantity to 1e-10 relative to the largest entry of MuJoCo's value (the two
sides are different algorithms in double precision, agreeing to about 1e-14).
"""

from __future__ import annotations

import warnings
from dataclasses import replace

import numpy as np
import pytest
from mjcf_arms import ARMS, MujocoOracle, arm_path, relative_to_scale

from robomodel.numeric.newton_euler_numeric import Chain

TOL = 1e-10
STATES = 5


def _reader():
    return pytest.importorskip(
        "robomodel.description.mjcf", reason="the MJCF reader (issue 26) is not there yet"
    )


def _load(path, spec):
    _reader()
    from robomodel.description.robot_file import RobotFileWarning, load_robot

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RobotFileWarning)  # the locked fingers are named
        return load_robot(path, base=spec.base, tip=spec.tip)


@pytest.fixture(scope="module", params=sorted(ARMS))
def arm(request):
    """(robot, its numeric chain without Coulomb friction, the oracle) for one arm."""
    spec = ARMS[request.param]
    robot = _load(arm_path(request.param), spec)
    return (
        robot,
        _coulomb_free(Chain.from_robot(robot)),
        MujocoOracle(arm_path(request.param), spec.tip, spec.base),
    )


def _coulomb_free(chain: Chain) -> Chain:
    return chain if chain.coulomb is None else replace(chain, coulomb=np.zeros(chain.n))


def _states(oracle: MujocoOracle, seed: int = 26):
    """Seeded (q, q̇, q̈, τ) with q inside the joints' ranges (±π where unlimited)."""
    rng = np.random.default_rng(seed)
    low = np.where(np.isnan(oracle.ranges[:, 0]), -np.pi, oracle.ranges[:, 0])
    high = np.where(np.isnan(oracle.ranges[:, 1]), np.pi, oracle.ranges[:, 1])
    n = oracle.n
    for _ in range(STATES):
        yield (rng.uniform(low, high), rng.uniform(-1.5, 1.5, n), rng.uniform(-2, 2, n),
               rng.uniform(-20, 20, n))  # fmt: skip


def test_the_chain_has_the_files_joints_in_order(arm):
    robot, chain, oracle = arm
    assert robot.dof == oracle.n == chain.n
    assert [j.label for j in robot.joints] == list(oracle.joints)
    np.testing.assert_allclose(
        np.array(robot.gravity, dtype=float), oracle.gravity, rtol=0, atol=1e-15
    )


def test_mass_matrix_bias_and_gravity(arm):
    robot, chain, oracle = arm
    for q, qd, _, _ in _states(oracle):
        assert relative_to_scale(chain.mass_matrix(q), oracle.mass_matrix(q)) < TOL
        h = chain.inverse_dynamics(q, qd, np.zeros(chain.n), friction=False)
        assert relative_to_scale(h, oracle.bias(q, qd)) < TOL
        g = chain.inverse_dynamics(q, np.zeros(chain.n), np.zeros(chain.n), friction=False)
        assert relative_to_scale(g, oracle.gravity_forces(q)) < TOL


def test_damping_is_the_viscous_friction_and_frictionloss_the_coulomb(arm):
    robot, chain, oracle = arm
    viscous = np.array([float(j.viscous) for j in robot.resolved().joints])
    coulomb = np.array([float(j.coulomb) for j in robot.resolved().joints])
    np.testing.assert_allclose(viscous, oracle.damping, rtol=1e-15, atol=0)
    np.testing.assert_allclose(coulomb, oracle.frictionloss, rtol=1e-15, atol=0)
    for q, qd, _, _ in _states(oracle):
        passive = oracle.passive(q, qd)
        np.testing.assert_allclose(chain.friction(qd), -passive, rtol=0, atol=TOL * max(
            1.0, np.abs(passive).max()))  # fmt: skip


def test_inverse_and_forward_dynamics(arm):
    robot, chain, oracle = arm
    for q, qd, qdd, tau in _states(oracle):
        assert (
            relative_to_scale(chain.inverse_dynamics(q, qd, qdd), oracle.inverse(q, qd, qdd)) < TOL
        )
        assert (
            relative_to_scale(chain.forward_dynamics(q, qd, tau), oracle.forward(q, qd, tau)) < TOL
        )


def test_armature_is_on_the_diagonal_and_ranges_are_the_limits(arm):
    robot, chain, oracle = arm
    joints = robot.resolved().joints
    rotor = np.array([float(j.reflected_inertia) for j in joints])
    np.testing.assert_allclose(rotor, oracle.armature, rtol=1e-15, atol=0)
    assert all(float(j.gear_ratio) == 1 for j in joints)
    rigid = replace(chain, rotor=None)
    q = next(_states(oracle))[0]
    np.testing.assert_allclose(
        chain.mass_matrix(q) - rigid.mass_matrix(q), np.diag(oracle.armature), rtol=0, atol=1e-12
    )
    for link, (low, high) in zip(robot.links, oracle.ranges, strict=True):
        lower, upper = link.limits.lower, link.limits.upper
        assert (lower is None) == bool(np.isnan(low)) and (upper is None) == bool(np.isnan(high))
        if lower is not None:
            assert (float(lower), float(upper)) == pytest.approx((low, high), rel=1e-15, abs=0)


def test_link_frames_and_the_tip_pose(arm):
    robot, chain, oracle = arm
    tool = np.array(robot.resolved().tool_matrix(), dtype=float)
    for q, _, _, _ in _states(oracle):
        ours = chain.frames(q)
        for a, theirs in zip(ours, oracle.frames(q), strict=True):
            np.testing.assert_allclose(a, theirs, rtol=0, atol=TOL)
        np.testing.assert_allclose(ours[-1] @ tool, oracle.pose(oracle.tip, q), rtol=0, atol=TOL)


def test_mjcf_to_toml_to_our_reader_keeps_every_number(arm, tmp_path):
    from robomodel.description.robot_file import load_robot
    from robomodel.description.robot_file_writer import write_robot_file

    robot, chain, oracle = arm
    back = load_robot(write_robot_file(robot, tmp_path / "arm.toml"))
    again = _coulomb_free(Chain.from_robot(back))
    assert [j.label for j in back.joints] == list(oracle.joints)
    for q, qd, qdd, _ in _states(oracle):
        assert relative_to_scale(again.mass_matrix(q), oracle.mass_matrix(q)) < TOL
        assert (
            relative_to_scale(again.inverse_dynamics(q, qd, qdd), oracle.inverse(q, qd, qdd)) < TOL
        )
    np.testing.assert_allclose(
        [float(j.coulomb) for j in back.resolved().joints], oracle.frictionloss, rtol=1e-15
    )


def test_export_mjcf_gives_mujoco_the_same_arm(arm, tmp_path):
    """The chain written by export-mjcf, loaded by MuJoCo: the same M, bias, damping and
    link frames as MuJoCo's model of the original file."""
    from robomodel.description.mjcf_export import write_mjcf

    robot, _, oracle = arm
    path = write_mjcf(robot, tmp_path / "again.xml")
    exported = MujocoOracle(path, robot.links[-1].name)
    assert list(exported.joints) == list(oracle.joints)
    for q, qd, _, _ in _states(oracle):
        assert relative_to_scale(exported.mass_matrix(q), oracle.mass_matrix(q)) < TOL
        assert relative_to_scale(exported.bias(q, qd), oracle.bias(q, qd)) < TOL
        assert relative_to_scale(exported.passive(q, qd), oracle.passive(q, qd)) < TOL
        for ours, theirs in zip(exported.frames(q), oracle.frames(q), strict=True):
            assert relative_to_scale(ours, theirs) < TOL


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(ARMS))
def test_the_compiled_model_of_each_arm(name):
    """One compiled build per arm (tens of seconds for seven axes): M, g, h and the inverse
    dynamics without the Coulomb term, at one state."""
    from robomodel.compiled.model import compile_model

    spec = ARMS[name]
    robot = _load(arm_path(name), spec)
    oracle = MujocoOracle(arm_path(name), spec.tip, spec.base)
    model = compile_model(robot)
    coulomb = np.array([float(j.coulomb) for j in robot.resolved().joints])
    q, qd, qdd, _ = next(_states(oracle, seed=5))
    assert relative_to_scale(model.mass_matrix(q), oracle.mass_matrix(q)) < TOL
    assert relative_to_scale(model.gravity(q), oracle.gravity_forces(q)) < TOL
    h = model.bias(q, qd) - coulomb * np.sign(qd) + oracle.passive(q, qd)
    assert relative_to_scale(h, oracle.bias(q, qd)) < TOL
    tau = model.inverse_dynamics(q, qd, qdd) - coulomb * np.sign(qd)
    assert relative_to_scale(tau, oracle.inverse(q, qd, qdd)) < TOL
