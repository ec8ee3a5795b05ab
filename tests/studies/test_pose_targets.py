"""Pose targets on a real 7-axis arm (example-robot-data's Panda, tip panda_hand): the full
pose reached as Pinocchio places the frame, the redundancy rules, orientations as people write
them against Pinocchio's own conversions."""

from __future__ import annotations

import warnings

import numpy as np
import pinocchio as pin
import pytest
from urdf_arms import pinocchio_chain, pinocchio_state, urdf_path

from robomodel.compiled.model import compile_model
from robomodel.core.errors import Error
from robomodel.description.robot_file import load_robot
from robomodel.studies.inverse_kinematics import joint_bounds, solve_ik
from robomodel.studies.orientation import rotation_matrix
from robomodel.studies.redundancy import preferred_configuration

TIP = "panda_hand"


@pytest.fixture(scope="module")
def panda():
    path = urdf_path("panda-hand")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the locked fingers are said, not tested here
        robot = load_robot(path, tip=TIP)
    labels = [j.label for j in robot.joints]
    peer, data = pinocchio_chain(path, labels)
    return compile_model(robot, progress=False), peer, data, labels


def _pinocchio_pose(panda, q) -> pin.SE3:
    _, peer, data, labels = panda
    pq, *_ = pinocchio_state(peer, labels, q)
    pin.framesForwardKinematics(peer, data, pq)
    return data.oMf[peer.getFrameId(TIP)]


def _null_space_gap(model, task_rows: int, q, q_ref) -> float:
    """|N (q − q_ref)| with N the null-space projector of the task Jacobian at q: zero at
    the solution nearest q_ref (to first order) wherever no joint is at a limit."""
    jac = np.asarray(model.jacobian(q))[:task_rows]
    null = np.eye(model.n) - np.linalg.pinv(jac) @ jac
    return float(np.linalg.norm(null @ (q - q_ref)))


def _inside(model, q, margin=1e-3) -> bool:
    lower, upper = joint_bounds(model)
    return bool(np.all(q > lower + margin) and np.all(q < upper - margin))


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_full_pose_is_where_pinocchio_puts_the_hand(panda, seed):
    model = panda[0]
    lower, upper = joint_bounds(model)
    rng = np.random.default_rng(seed)
    centre = (lower + upper) / 2
    q_true = centre + rng.uniform(-0.3, 0.3, model.n) * (upper - lower)
    pose = _pinocchio_pose(panda, q_true)
    q0 = np.clip(q_true + rng.uniform(-0.3, 0.3, model.n), lower, upper)
    result = solve_ik(model, pose.translation, orientation=pose.rotation, q0=q0)
    assert result.reached, result.message
    assert result.redundancy == "start"  # 7 joints, 6 equations
    got = _pinocchio_pose(panda, result.q)
    assert np.linalg.norm(got.translation - pose.translation) <= 1e-9  # m
    assert np.linalg.norm(pin.log3(got.rotation.T @ pose.rotation)) <= 1e-9  # rad
    if _inside(model, result.q):
        assert _null_space_gap(model, 6, result.q, q0) <= 1e-6


def test_redundancy_rules_choose_different_solutions_of_one_point(panda):
    model = panda[0]
    lower, upper = joint_bounds(model)
    q0 = np.array([0.3, 0.2, -0.4, -1.8, 0.2, 1.6, 0.4])
    target = _pinocchio_pose(panda, np.array([0.5, 0.4, -0.2, -1.5, 0.6, 1.9, -0.3])).translation
    start = solve_ik(model, target, q0=q0)
    centred = solve_ik(model, target, q0=q0, redundancy="centre")
    centres = preferred_configuration("centre", q0, lower, upper)
    for result, ref in ((start, q0), (centred, centres)):
        assert result.reached, result.message
        point = _pinocchio_pose(panda, result.q).translation
        assert np.linalg.norm(point - target) <= 1e-9
        if _inside(model, result.q):
            assert _null_space_gap(model, 3, result.q, ref) <= 1e-6
    # each rule's answer is the nearer to what it prefers
    assert np.linalg.norm(start.q - q0) < np.linalg.norm(centred.q - q0)
    assert np.linalg.norm(centred.q - centres) < np.linalg.norm(start.q - centres)
    # the wrist roll q7 does not move the hand's origin: the centre rule takes its centre
    assert centred.q[6] == pytest.approx(centres[6], abs=1e-6)
    assert start.q[6] == pytest.approx(q0[6], abs=1e-6)


def test_an_unreachable_pose_says_both_errors(panda):
    model = panda[0]
    result = solve_ik(model, [2.0, 0.0, 0.5], orientation=np.eye(3), starts=4)
    assert not result.reached
    assert result.error > 0.5 and result.orientation_error is not None
    assert "closest reachable point" in result.message and "orientation off by" in result.message


@pytest.mark.parametrize("angles", [(0.3, -0.7, 1.9), (-2.5, 0.1, 0.4), (0.0, 1.2, -3.0)])
def test_rpy_is_urdfs_convention(angles):
    np.testing.assert_allclose(
        rotation_matrix("rpy", angles), pin.rpy.rpyToMatrix(*angles), rtol=0, atol=1e-14
    )


def test_quaternion_is_scalar_first_and_axis_angle_is_the_exponential():
    rng = np.random.default_rng(3)
    for _ in range(5):
        w, x, y, z = rng.normal(size=4)
        norm = np.sqrt(w * w + x * x + y * y + z * z)
        w, x, y, z = w / norm, x / norm, y / norm, z / norm
        want = pin.Quaternion(w, x, y, z).toRotationMatrix()
        np.testing.assert_allclose(rotation_matrix("quat", [w, x, y, z]), want, atol=1e-14)
        axis, angle = rng.normal(size=3), rng.uniform(-3, 3)
        want = pin.exp3(axis / np.linalg.norm(axis) * angle)
        np.testing.assert_allclose(rotation_matrix("axis", [*axis, angle]), want, atol=1e-14)


@pytest.mark.parametrize(
    "kind, values, message",
    [
        ("euler", [0, 0, 0], "unknown kind"),
        ("rpy", [0, 0], "takes 3 numbers"),
        ("quat", [1, 1, 0, 0], "unit quaternion"),
        ("axis", [0, 0, 0, 1], "axis must not be zero"),
        ("matrix", [1, 0, 0, 0, 1, 0, 0, 0, -1], "not a rotation"),
        ("rpy", [0, float("nan"), 0], "finite"),
    ],
)
def test_orientation_mistakes_name_the_argument(kind, values, message):
    with pytest.raises(Error, match=message) as caught:
        rotation_matrix(kind, values)
    assert caught.value.argument == "orientation"


def test_reach_plans_to_a_pose_and_refuses_a_line_to_one(panda):
    from robomodel.studies.reach import reach_forces

    model = panda[0]
    q0 = np.array([0.0, -0.3, 0.0, -2.0, 0.0, 1.8, 0.8])
    pose = _pinocchio_pose(panda, np.array([0.4, 0.1, -0.3, -1.7, 0.3, 2.0, 0.2]))
    rotation = rotation_matrix("rpy", pin.rpy.matrixToRpy(pose.rotation))
    ik, summary, plan, _ = reach_forces(
        model, pose.translation, q_start=q0, orientation=rotation, duration=1.0
    )
    assert ik.reached and summary["orientation_error"] <= 1e-9
    assert summary["redundancy"] == "start"
    end = _pinocchio_pose(panda, plan.q[-1])
    assert np.linalg.norm(end.translation - pose.translation) <= 1e-9
    assert np.linalg.norm(pin.log3(end.rotation.T @ pose.rotation)) <= 1e-9
    with pytest.raises(Error, match="straight line moves the tool point only"):
        reach_forces(model, pose.translation, orientation=rotation, profile="line")


def test_reach_command_takes_a_pose_and_a_rule(tmp_path):
    import json

    from cli_runner import run_cli

    out = tmp_path / "pose"
    args = ["reach", urdf_path("panda-hand"), "--tip", TIP, "--to", "0.4,0.2,0.5"]
    code, _, err = run_cli(
        *args, "--orientation", "rpy=3.14159,0,0.3", "--redundancy", "centre", "--out", out,
        "--no-plots",
    )  # fmt: skip
    assert code == 0, err
    assert "orientation error" in err
    summary = json.loads((out / "reach.json").read_text())
    assert summary["orientation_error"] <= 1e-9 and summary["redundancy"] == "centre"
    want = rotation_matrix("rpy", [3.14159, 0, 0.3])
    np.testing.assert_allclose(summary["target_orientation"], want, atol=1e-15)
    for bad, message in [
        ("euler=1,2,3", "--orientation: unknown kind 'euler'"),
        ("quat=1,2", "--orientation quat=: expected 4"),
        ("quat=1,1,0,0", "--orientation: quat=: a unit quaternion"),
        ("rpy", "--orientation: expected KIND=VALUES"),
    ]:
        code, _, err = run_cli(*args, "--orientation", bad, "--out", tmp_path / "bad")
        errors = [line for line in err.splitlines() if line.startswith("robomodel: error:")]
        assert code == 2 and len(errors) == 1 and message in errors[0], err
