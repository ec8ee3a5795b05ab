"""Trajectory generators, the drives' forces along them, and the shortest feasible duration."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pinocchio as pin
import pytest
from pinocchio_builder import pinocchio_model
from robots import random_robot, random_robot_data

from robomodel.compiled.model import compile_model
from robomodel.description.robot import Limits
from robomodel.description.robot_file import load_robot, parse_robot
from robomodel.studies.drive_forces import drive_report, fastest_duration, required_forces
from robomodel.studies.planning import (
    JointTrajectory,
    cartesian_line,
    quintic,
    synchronized_min_duration,
    trapezoid,
)
from robomodel.studies.tool_acceleration import tool_bias_acceleration


@pytest.fixture(scope="module")
def mp5(mp5_compiled):
    return mp5_compiled


def test_quintic_meets_its_six_boundary_conditions():
    q0, q1 = np.array([0.1, -0.4, 0.2]), np.array([1.3, 0.5, -0.7])
    v0, v1 = np.array([0.5, 0.0, -1.0]), np.array([-0.2, 0.3, 0.0])
    a0, a1 = np.array([1.0, -2.0, 0.0]), np.array([0.0, 0.5, 3.0])
    T = 1.7
    traj = quintic(q0, q1, T, qd_start=v0, qd_goal=v1, qdd_start=a0, qdd_goal=a1, samples=51)
    for got, want in zip(traj.at(0.0), (q0, v0, a0), strict=True):
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-12)
    for got, want in zip(traj.at(T), (q1, v1, a1), strict=True):
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-12)
    np.testing.assert_allclose(traj.q[[0, -1]], [q0, q1], rtol=0, atol=1e-12)
    assert traj.t.shape == (51,) and traj.q.shape == traj.qd.shape == traj.qdd.shape == (51, 3)
    assert traj.duration == pytest.approx(T)
    q, qd, qdd = traj.at(traj.t)
    np.testing.assert_array_equal(q, traj.q)
    np.testing.assert_array_equal(qd, traj.qd)
    np.testing.assert_array_equal(qdd, traj.qdd)
    # between the samples too: velocity and acceleration are the derivatives of q
    tm = np.linspace(0.05, T - 0.05, 37)
    h = 1e-5
    qa, qda, qdda = traj.at(tm)
    np.testing.assert_allclose((traj.at(tm + h)[0] - traj.at(tm - h)[0]) / (2 * h), qda, atol=1e-7)
    np.testing.assert_allclose((traj.at(tm + h)[1] - traj.at(tm - h)[1]) / (2 * h), qdda, atol=1e-6)


def test_quintic_rest_to_rest_peaks_and_hold():
    traj = quintic([0.0], [2.0], 4.0)
    assert traj.at(0.0)[1][0] == 0.0 and abs(traj.at(4.0)[1][0]) < 1e-14
    q, qd, _ = traj.at(2.0)
    assert q[0] == pytest.approx(1.0) and qd[0] == pytest.approx(15 / 8 * 2 / 4)
    q, qd, qdd = traj.at(np.array([-1.0, 5.0]))
    np.testing.assert_allclose(q[:, 0], [0.0, 2.0], atol=1e-12)
    assert np.all(qd == 0) and np.all(qdd == 0)


def test_trapezoid_synchronized_within_limits():
    q0 = np.array([0.0, 1.0, -0.5, 0.2])
    q1 = np.array([2.0, 0.2, 0.5, 0.2])  # the last joint stays
    v_max = np.array([1.0, 0.8, 2.0, 1.0])
    a_max = np.array([2.0, 1.5, 1.0, 1.0])
    traj = trapezoid(q0, q1, v_max=v_max, a_max=a_max, samples=2001)
    T = synchronized_min_duration(q0, q1, v_max, a_max)
    assert traj.duration == pytest.approx(T, rel=1e-14)
    assert abs(T - (2.0 / 1.0 + 1.0 / 2.0)) < 1e-14  # joint 1 cruises: Δq/v + v/a
    assert np.all(np.abs(traj.qd) <= v_max + 1e-12)
    assert np.all(np.abs(traj.qdd) <= a_max + 1e-12)
    # everyone ends at the goal, at rest, at the same time; nobody arrives early
    for got, want in zip(traj.at(T)[:2], (q1, np.zeros(4)), strict=True):
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-12)
    np.testing.assert_allclose(traj.q[0], q0, atol=1e-15)
    moving = q1 != q0
    assert np.all(np.abs(traj.at(0.99 * T)[1][moving]) > 0)
    assert np.all(traj.q[:, 3] == 0.2)
    # exact between samples: the velocity is continuous and piecewise linear
    tt = np.linspace(0, T, 10007)
    q, qd, qdd = traj.at(tt)
    assert np.all(np.abs(qd) <= v_max + 1e-12) and np.all(np.abs(qdd) <= a_max + 1e-12)
    dt = np.diff(tt)[:, None]  # continuous q and q̇ (no jumps at the phase switches)
    assert np.all(np.abs(np.diff(q, axis=0)) <= v_max * dt + 1e-12)
    assert np.all(np.abs(np.diff(qd, axis=0)) <= a_max * dt + 1e-12)
    breaks = traj.pieces.x
    for side in (-1e-12, 1e-12):
        np.testing.assert_allclose(
            traj.at(breaks[1:-1] + side)[0], traj.at(breaks[1:-1])[0], atol=1e-11
        )
        np.testing.assert_allclose(
            traj.at(breaks[1:-1] + side)[1], traj.at(breaks[1:-1])[1], atol=1e-11
        )


def test_trapezoid_triangular_when_short():
    traj = trapezoid([0.0], [0.1], v_max=1.0, a_max=1.0, samples=1001)
    T = 2 * np.sqrt(0.1)
    assert traj.duration == pytest.approx(T, rel=1e-14)
    peak = np.max(np.abs(traj.at(np.linspace(0, T, 100001))[1]))
    assert peak == pytest.approx(np.sqrt(0.1), rel=1e-8) and peak < 1.0  # never cruises
    assert traj.at(T / 2)[1][0] == pytest.approx(np.sqrt(0.1), rel=1e-12)
    assert np.all(np.abs(traj.qdd) <= 1.0 + 1e-12)
    assert traj.at(T)[0][0] == pytest.approx(0.1, abs=1e-14)


def test_trapezoid_given_duration_and_infeasible():
    q0, q1 = np.zeros(2), np.array([1.0, 3.0])
    T_min = synchronized_min_duration(q0, q1, 1.0, 1.0)
    assert T_min == pytest.approx(4.0)  # joint 2: 3/1 + 1/1
    traj = trapezoid(q0, q1, v_max=1.0, a_max=1.0, duration=6.0)
    assert traj.duration == 6.0
    np.testing.assert_allclose(traj.at(6.0)[0], q1, atol=1e-12)
    assert np.all(np.abs(traj.qd) <= 1.0 + 1e-12) and np.all(np.abs(traj.qdd) <= 1.0 + 1e-12)
    with pytest.raises(ValueError, match=r"joint 2 needs at least 4 s.*minimum duration is 4 s"):
        trapezoid(q0, q1, v_max=1.0, a_max=1.0, duration=3.9)


def test_from_samples_reproduces_quintics():
    ref = quintic([0.0, 1.0], [1.0, -1.0], 2.0, qd_start=[0.3, 0.0], samples=9)
    traj = JointTrajectory.from_samples(ref.t, ref.q, ref.qd, ref.qdd)
    tt = np.linspace(0, 2, 101)
    for a, b in zip(traj.at(tt), ref.at(tt), strict=True):
        np.testing.assert_allclose(a, b, atol=1e-12)


def test_required_forces_equal_state_by_state_inverse_dynamics(mp5):
    traj = quintic([0.1, 0.2, 0.3, -0.4, 0.0], [1.0, -0.5, 0.5, 0.6, 1.0], 1.5, samples=41)
    Q = required_forces(mp5, traj)
    assert Q.shape == (41, 5)
    for k in range(41):
        want = mp5.inverse_dynamics(traj.q[k], traj.qd[k], traj.qdd[k])
        np.testing.assert_allclose(Q[k], want, rtol=1e-13, atol=1e-12)


def test_drive_report_figures_and_unlimited(mp5):
    traj = quintic(np.zeros(5), [0.5, 0.2, 0.1, -0.3, 0.4], 1.0)
    Q = required_forces(mp5, traj)
    report = drive_report(mp5, traj, Q)
    assert report["joints"] == ["q1", "q2", "q3", "q4", "q5"]
    assert report["force_units"][2] == "N"
    np.testing.assert_allclose(report["peak_force"], np.max(np.abs(Q), axis=0))
    np.testing.assert_allclose(
        report["peak_velocity"], 15 / 8 * np.abs([0.5, 0.2, 0.1, 0.3, 0.4]), rtol=1e-6
    )
    np.testing.assert_allclose(report["peak_power"], np.max(np.abs(Q * traj.qd), axis=0))
    # q3 is vertical: Q3 = 70 q̈3 + 686.7, and the quintic's q̈3 averages to zero
    assert report["rms_force"][2] > 686.7
    assert report["within_limits"] is True and all(report["force_within_limits"])


def test_drive_report_flags_a_violated_force_limit():
    data = random_robot_data(3, 2)
    data["links"][0]["limits"] = {"force": 1.0}
    model = compile_model(parse_robot(data, source="limited.toml"))
    traj = quintic(np.zeros(2), [1.0, -1.0], 0.5)
    report = drive_report(model, traj, required_forces(model, traj))
    assert report["force_limit"] == [1.0, None]
    assert report["peak_force"][0] > 1.0
    assert report["force_within_limits"] == [False, True]
    assert report["velocity_within_limits"] == [True, True]
    assert report["within_limits"] is False


def _limited_mp5(force3: float, velocity1: float):
    robot = load_robot("mp5").resolved()
    links = list(robot.links)
    links[0] = replace(links[0], limits=Limits(velocity=velocity1))
    links[2] = replace(links[2], limits=Limits(force=force3))
    return compile_model(replace(robot, links=tuple(links)))


def test_fastest_duration_holds_and_shorter_violates():
    model = _limited_mp5(force3=800.0, velocity1=3.0)
    q0, q1 = np.zeros(5), np.array([1.0, 0.3, 0.2, -0.5, 0.0])

    def plan(T):
        return quintic(q0, q1, T, samples=201)

    tol = 1e-4
    T = fastest_duration(model, plan, lo=0.1, hi=5.0, tol=tol)
    assert drive_report(model, plan(T))["within_limits"]
    shorter = drive_report(model, plan(T - tol))
    assert not shorter["within_limits"]
    # the binding limit: Q3 = 70 q̈3 + 686.7 ≤ 800 with peak q̈3 = 10/√3 · 0.2 / T²
    assert abs(T - np.sqrt(70 * 10 / np.sqrt(3) * 0.2 / (800 - 686.7))) < 2 * tol
    with pytest.raises(ValueError, match="q1"):
        fastest_duration(model, plan, lo=0.01, hi=0.2)


def _z_ik(model, target, q0):
    """Exact IK for a vertical move of mp5: only the lift q3 changes (tool z = q3 + const)."""
    q = np.array(q0, dtype=float)
    q[2] += target[2] - model.tool(q)[2]
    return q


def _newton_ik(model, target, q0):
    q = np.array(q0, dtype=float)
    for _ in range(50):
        err = target - model.tool(q)
        if np.linalg.norm(err) < 1e-14:
            break
        q = q + np.linalg.pinv(model.jacobian(q)[:3]) @ err
    return q


def _assert_on_line(model, traj, p0, p1, atol):
    for q in (traj.q, traj.at(np.linspace(0, traj.duration, 777))[0]):
        p = model.tool(q)
        u = (p1 - p0) / np.linalg.norm(p1 - p0)
        off = (p - p0) - np.outer((p - p0) @ u, u)
        assert np.max(np.linalg.norm(off, axis=1)) < atol
        s = (p - p0) @ u / np.linalg.norm(p1 - p0)
        assert np.all(s > -atol) and np.all(s < 1 + atol)


def test_cartesian_line_vertical_follows_the_lift(mp5):
    q_start = np.array([0.3, -0.2, 0.1, 0.5, 0.0])
    p0 = mp5.tool(q_start)
    p1 = p0 + np.array([0.0, 0.0, 0.25])
    traj = cartesian_line(mp5, _z_ik, p0, p1, 2.0, q_start=q_start)
    assert traj.q.shape == (201, 5)
    _assert_on_line(mp5, traj, p0, p1, 1e-9)
    np.testing.assert_allclose(mp5.tool(traj.at(2.0)[0]), p1, atol=1e-12)
    # only q3 moves, along the quintic: q3(t) = q3(0) + 0.25 s(t)
    np.testing.assert_allclose(traj.q[:, [0, 1, 3, 4]], np.tile(q_start[[0, 1, 3, 4]], (201, 1)))
    tau = traj.t / 2.0
    np.testing.assert_allclose(
        traj.q[:, 2], 0.1 + 0.25 * (10 * tau**3 - 15 * tau**4 + 6 * tau**5), atol=1e-12
    )
    np.testing.assert_allclose(traj.qd[:, 2], 0.25 * 30 * tau**2 * (1 - tau) ** 2 / 2, atol=1e-12)
    np.testing.assert_allclose(
        traj.qdd[:, 2], 0.25 * 60 * tau * (1 - 3 * tau + 2 * tau**2) / 4, atol=1e-10
    )
    assert np.all(np.abs(traj.qd[[0, -1]]) < 1e-15) and np.all(np.abs(traj.qdd[[0, -1]]) < 1e-12)


def test_cartesian_line_redundant_horizontal(mp5):
    """A general line for the redundant mp5 (3 horizontal revolute joints for 2 directions):
    rates consistent with the IK path, the task-space velocity exact."""
    q_start = np.array([0.2, 0.7, 0.05, -0.9, 0.0])
    p0 = mp5.tool(q_start)
    p1 = p0 + np.array([0.08, -0.05, 0.03])
    T = 1.5
    traj = cartesian_line(mp5, _newton_ik, p0, p1, T, q_start=q_start)
    _assert_on_line(mp5, traj, p0, p1, 1e-9)
    tau = traj.t / T
    pd = (30 * tau**2 * (1 - tau) ** 2 / T)[:, None] * (p1 - p0)
    jac = mp5.jacobian(traj.q)[:, :3, :]
    np.testing.assert_allclose(np.einsum("kij,kj->ki", jac, traj.qd), pd, atol=1e-12)
    tm = np.linspace(0.01, T - 0.01, 53)
    h = 1e-5
    _, qd, qdd = traj.at(tm)
    np.testing.assert_allclose((traj.at(tm + h)[0] - traj.at(tm - h)[0]) / (2 * h), qd, atol=1e-7)
    np.testing.assert_allclose((traj.at(tm + h)[1] - traj.at(tm - h)[1]) / (2 * h), qdd, atol=1e-5)


def test_cartesian_line_unreachable_is_reported(mp5):
    q_start = np.zeros(5)
    p0 = mp5.tool(q_start)
    with pytest.raises(ValueError, match="leaves the reachable workspace"):
        cartesian_line(
            mp5, _newton_ik, p0, p0 + np.array([5.0, 0.0, 0.0]), 1.0, q_start=q_start, samples=21
        )


def _robot_for_bias(key: str):
    if key == "mp5":
        return load_robot("mp5")
    if key == "puma560":
        return load_robot("examples/puma560.toml")
    return random_robot(11, 6)


def _finite_difference_bias(model, q, qd, step=1e-3):
    """J̇ q̇ as cartesian_line computed it before: central differences of the Jacobian
    along q̇ with one Richardson step."""
    size = np.max(np.abs(qd), axis=1, keepdims=True)
    eps = step / size

    def central(e):
        jp = model.jacobian(q + e * qd)[:, :3, :]
        jm = model.jacobian(q - e * qd)[:, :3, :]
        return np.einsum("kij,kj->ki", jp - jm, qd) / (2 * e)

    return (4 * central(eps / 2) - central(eps)) / 3


@pytest.mark.filterwarnings("ignore::robomodel.description.validation.RobotFileWarning")
@pytest.mark.parametrize("key", ["mp5", "puma560", "random"])
def test_tool_bias_acceleration_is_pinocchios_classical_acceleration(key, mp5):
    robot = _robot_for_bias(key)
    model = mp5 if key == "mp5" else compile_model(robot)
    peer, frame = pinocchio_model(robot)
    data = peer.createData()
    rng = np.random.default_rng(5)
    q = rng.uniform(-2, 2, (20, model.n))
    qd = rng.uniform(-2, 2, (20, model.n))
    got = tool_bias_acceleration(model, q, qd)
    want = []
    for qk, qdk in zip(q, qd, strict=True):
        pin.forwardKinematics(peer, data, qk, qdk, np.zeros(model.n))
        pin.updateFramePlacements(peer, data)
        frame_acceleration = pin.getFrameClassicalAcceleration(
            peer, data, frame, pin.LOCAL_WORLD_ALIGNED
        )
        want.append(frame_acceleration.linear)
    want = np.array(want)
    scale = max(1.0, float(np.max(np.abs(want))))
    assert np.max(np.abs(got - want)) <= 1e-10 * scale
    # the finite differences it replaces agreed to their own error (~1e-12 relative)
    fd = _finite_difference_bias(model, q, qd)
    assert np.max(np.abs(fd - got)) <= 1e-9 * scale
    # one state as (n,) gives the same
    np.testing.assert_allclose(tool_bias_acceleration(model, q[0], qd[0])[0], got[0], atol=0)


def test_cartesian_line_is_the_finite_difference_one_up_to_its_error(mp5, monkeypatch):
    from robomodel.studies import planning

    q_start = np.array([0.2, 0.7, 0.05, -0.9, 0.0])
    p0 = mp5.tool(q_start)
    p1 = p0 + np.array([0.08, -0.05, 0.03])
    exact = cartesian_line(mp5, _newton_ik, p0, p1, 1.5, q_start=q_start)

    def differenced(model, q, qd):
        moving = np.max(np.abs(qd), axis=1) > 0
        out = np.zeros((len(q), 3))
        out[moving] = _finite_difference_bias(model, q[moving], qd[moving])
        return out

    monkeypatch.setattr(planning, "tool_bias_acceleration", differenced)
    before = cartesian_line(mp5, _newton_ik, p0, p1, 1.5, q_start=q_start)
    np.testing.assert_array_equal(exact.q, before.q)
    np.testing.assert_array_equal(exact.qd, before.qd)
    np.testing.assert_allclose(exact.qdd, before.qdd, rtol=0, atol=1e-9)


@pytest.fixture(scope="module")
def ur5_with_friction():
    """examples/ur5.toml (UR5 from its URDF) with Coulomb 1 N·m and viscous 0.3 N·m·s/rad
    on every joint: a real arm whose planned forces at rest depend on sign(0)."""
    import sympy as sp
    from repo_paths import EXAMPLES

    robot = load_robot(EXAMPLES / "ur5.toml")
    joint = {"coulomb": sp.Integer(1), "viscous": sp.Rational(3, 10)}
    links = tuple(replace(link, joint=replace(link.joint, **joint)) for link in robot.links)
    robot = replace(robot, links=links)
    return robot, compile_model(robot)


def _pinocchio_forces_with_friction(robot, traj) -> np.ndarray:
    """Pinocchio's rnea plus the joints' friction ``viscous·q̇ + coulomb·sign(q̇)``, sign(0)
    = 0: the independent value of the forces along a plan."""
    peer, _ = pinocchio_model(robot)
    data = peer.createData()
    viscous = np.array([float(j.viscous) for j in robot.joints])
    coulomb = np.array([float(j.coulomb) for j in robot.joints])
    states = zip(traj.q, traj.qd, traj.qdd, strict=True)
    rigid = np.array([pin.rnea(peer, data, q, qd, qdd) for q, qd, qdd in states])
    return rigid + viscous * traj.qd + coulomb * np.sign(traj.qd)


@pytest.mark.parametrize("planner", ["quintic", "trapezoid", "line"])
def test_planned_motions_end_at_rest_and_friction_is_off_there(ur5_with_friction, planner):
    # A plan's end velocity came out as ±1e-15 rad/s, which switched the whole Coulomb
    # friction on at rest in a direction chosen by round-off (issue 24: a holding torque
    # 1 N·m off). The ends are exactly at rest, and the forces are Pinocchio's at every sample.
    robot, model = ur5_with_friction
    q0 = np.array([0.1, -1.2, 1.0, -0.4, 0.3, 0.2])
    q1 = np.array([0.9, -0.5, 0.4, 0.6, -0.7, 1.1])
    if planner == "quintic":
        traj = quintic(q0, q1, 1.5)
    elif planner == "trapezoid":
        traj = trapezoid(q0, q1, v_max=1.5, a_max=3.0)
    else:  # the tool on a straight line, as reach plans it (IK at every sample)
        from robomodel.studies.reach import reach_forces

        target = model.tool(q1) * 0.9 + model.tool(q0) * 0.1
        _, _, traj, _ = reach_forces(model, target, q_start=q0, duration=1.5, profile="line")
    for k in (0, -1):
        assert np.all(traj.qd[k] == 0.0), traj.qd[k]
        _, qd, _ = traj.at(traj.t[k])
        assert np.all(qd == 0.0), qd
    tau = required_forces(model, traj)
    want = _pinocchio_forces_with_friction(robot, traj)
    scale = float(np.max(np.abs(want)))
    assert np.max(np.abs(tau - want)) <= 1e-10 * scale
    # at rest the drives hold the arm against gravity alone: no friction term
    peer, _ = pinocchio_model(robot)
    hold = pin.rnea(peer, peer.createData(), traj.q[-1], np.zeros(6), np.zeros(6))
    inertial = model.mass_matrix(traj.q[-1]) @ traj.qdd[-1]  # a trapezoid ends decelerating
    np.testing.assert_allclose(tau[-1], hold + inertial, rtol=0, atol=1e-10 * scale)


def test_at_rest_keeps_real_rates():
    from robomodel.studies.planning import ROUNDOFF, at_rest

    rates = np.array([[2.0, 3e-15, -1e-6], [0.0, -2.0 * ROUNDOFF, 5e-12]])
    got = at_rest(rates)
    np.testing.assert_array_equal(got, [[2.0, 0.0, -1e-6], [0.0, 0.0, 5e-12]])
    # a motion that is round-off everywhere is left as it is only when nothing is larger
    np.testing.assert_array_equal(at_rest(np.array([[1e-17]])), [[1e-17]])
