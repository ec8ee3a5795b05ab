"""The frames a 3D view draws (robomodel.studies.scene): fk's numbers, checked against
Pinocchio (a UR5 URDF) and MuJoCo (a Menagerie Panda) for the joints' origins and axes, and
the trajectory files the view reads."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from robomodel.compiled.frames import LinkFrames, frame_placements
from robomodel.core.errors import Error
from robomodel.description.robot_file import RobotFileWarning, load_robot
from robomodel.studies.scene import TrajectoryFileError, read_trajectory, robot_scene

PANDA = "tests/data/menagerie/franka_emika_panda/panda.xml"


def _quiet_load(*args, **kwargs):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RobotFileWarning)
        return load_robot(*args, **kwargs)


def _motion(n: int, samples: int = 21, seed: int = 29):
    rng = np.random.default_rng(seed)
    t = np.linspace(0.0, 2.0, samples)
    q = rng.uniform(-1, 1, n) + 0.8 * np.sin(np.outer(t, rng.uniform(0.5, 2.0, n)))
    return t, q


@pytest.mark.parametrize("name", ["mp5", "examples/puma560.toml"])
def test_the_scene_holds_fk_at_every_sample(name):
    robot = _quiet_load(name)
    t, q = _motion(robot.dof)
    scene = robot_scene(robot, q, t)
    fk = LinkFrames(robot)
    n = robot.dof
    assert scene.samples == len(t) and scene.dof == n
    assert scene.skeleton.shape == (len(t), 2 * n + 2, 3)
    for k in (0, 7, len(t) - 1):
        np.testing.assert_array_equal(scene.link_frames[k], fk.frames(q[k]))
        np.testing.assert_array_equal(scene.joint_frames[k], fk.joint_frames(q[k]))
        np.testing.assert_array_equal(scene.tool[k], fk.tool(q[k]))
        placements = frame_placements(fk, q[k])
        np.testing.assert_array_equal(scene.tool_frame[k], placements.pop("tool"))
        for frame, value in placements.items():
            np.testing.assert_array_equal(scene.named_frames[frame][k], value)
        np.testing.assert_array_equal(scene.skeleton[k, 0], 0.0)
        np.testing.assert_array_equal(scene.skeleton[k, 1:-1:2], fk.joint_frames(q[k])[:, :3, 3])
        np.testing.assert_array_equal(scene.skeleton[k, 2:-1:2], fk.frames(q[k])[:, :3, 3])
        np.testing.assert_array_equal(scene.skeleton[k, -1], fk.tool(q[k]))
    np.testing.assert_allclose(np.linalg.norm(scene.joint_axes, axis=-1), 1.0, atol=1e-15)


def test_a_dh_joint_turns_about_the_previous_frames_z_through_its_origin():
    # PUMA 560 is a DH table: joint i's origin is O_{i-1}, its axis z_{i-1} (1e-15 m)
    robot = _quiet_load("examples/puma560.toml")
    t, q = _motion(robot.dof)
    scene = robot_scene(robot, q, t)
    previous = np.concatenate(
        [np.broadcast_to(np.eye(4), (len(t), 1, 4, 4)), scene.link_frames[:, :-1]], axis=1
    )
    np.testing.assert_allclose(scene.joint_frames[..., :3, 3], previous[..., :3, 3], atol=1e-15)
    np.testing.assert_allclose(scene.joint_axes, previous[..., :3, 2], atol=1e-15)


def test_ur5_joint_origins_and_axes_are_pinocchios():
    pin = pytest.importorskip("pinocchio")
    import urdf_arms

    path = urdf_arms.urdf_path("ur5")
    robot = _quiet_load(str(path))
    labels = [j.label for j in robot.joints]
    model, data = urdf_arms.pinocchio_chain(path, labels)
    t, q = _motion(robot.dof, samples=5)
    scene = robot_scene(robot, q, t)
    for k in range(len(t)):
        pq, _, _, order = urdf_arms.pinocchio_state(model, labels, q[k])
        pin.computeJointJacobians(model, data, pq)
        for i, label in enumerate(labels):
            joint = model.getJointId(label)
            origin = data.oMi[joint].translation
            np.testing.assert_allclose(scene.joint_origins(k)[i], origin, rtol=0, atol=1e-12)
            jacobian = pin.getJointJacobian(model, data, joint, pin.ReferenceFrame.WORLD)
            np.testing.assert_allclose(
                scene.joint_axes[k, i], jacobian[3:, order[i]], rtol=0, atol=1e-12
            )


def test_panda_joint_anchors_and_axes_are_mujocos():
    mujoco = pytest.importorskip("mujoco")
    from mjcf_arms import ARMS, MujocoOracle, arm_path

    oracle = MujocoOracle(arm_path("panda"), ARMS["panda"].tip)
    robot = _quiet_load(PANDA, tip="hand")
    t, q = _motion(robot.dof, samples=5)
    scene = robot_scene(robot, q, t)
    m, d = oracle.model, oracle.data
    ids = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, j) for j in oracle.joints]
    for k in range(len(t)):
        d.qpos[[m.jnt_qposadr[i] for i in ids]] = q[k]
        mujoco.mj_kinematics(m, d)
        np.testing.assert_allclose(scene.joint_origins(k), d.xanchor[ids], rtol=0, atol=1e-12)
        np.testing.assert_allclose(scene.joint_axes[k], d.xaxis[ids], rtol=0, atol=1e-12)
        hand = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "hand")
        pose = scene.named_frames["hand"][k]  # the tip body, fixed to link7: a named frame
        np.testing.assert_allclose(pose[:3, 3], d.xpos[hand], rtol=0, atol=1e-12)
        np.testing.assert_allclose(pose[:3, :3], d.xmat[hand].reshape(3, 3), atol=1e-12)


def test_one_configuration_is_one_sample_at_t_0():
    scene = robot_scene(load_robot("mp5"), np.zeros(5))
    assert scene.samples == 1 and scene.t.tolist() == [0.0]


@pytest.mark.parametrize(
    ("q", "t", "message"),
    [
        (np.zeros(4), None, "expected 5 joint values per sample"),
        (np.zeros((3, 6)), None, "expected 5 joint values per sample"),
        (np.full(5, np.nan), None, "must be finite"),
        (np.zeros((3, 5)), np.array([0.0, 1.0]), "expected 3 times"),
        (np.zeros((3, 5)), np.array([0.0, 1.0, 1.0]), "increasing"),
    ],
)
def test_bad_joint_values_or_times_are_one_line(q, t, message):
    with pytest.raises(Error, match=message) as caught:
        robot_scene(load_robot("mp5"), q, t)
    assert "\n" not in str(caught.value)


SIMULATE_HEADER = ["t", *(f"{p}{i}" for p in ("q", "qd", "qdd", "Q") for i in range(1, 6))]


def _csv(path, header, rows):
    lines = [",".join(header), *(",".join(map(str, row)) for row in rows)]
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


def test_a_simulate_trajectory_is_read_from_its_file_or_its_folder(tmp_path):
    header = [*SIMULATE_HEADER, "x", "y", "z"]
    rows = [[0.1 * k, *(0.01 * k * (i + 1) for i in range(5)), *[0.5] * 18] for k in range(11)]
    _csv(tmp_path / "trajectory.csv", header, rows)
    for where in (tmp_path, tmp_path / "trajectory.csv"):
        t, q = read_trajectory(where, 5)
        np.testing.assert_array_equal(t, [0.1 * k for k in range(11)])
        np.testing.assert_array_equal(q[:, 2], [0.01 * k * 3 for k in range(11)])
        assert q.shape == (11, 5)


@pytest.mark.parametrize(
    ("header", "rows", "message"),
    [
        (["t", "q1", "q2"], [[0, 0, 0]], r"column 'q3': missing"),
        (["time", *(f"q{i}" for i in range(1, 6))], [[0] * 6], r"column 't': missing"),
        (["t", *(f"q{i}" for i in range(1, 7))], [[0] * 7], r"column 'q6': the robot has 5"),
        (["t", *(f"q{i}" for i in range(1, 6))], [], "no samples"),
        (["t", *(f"q{i}" for i in range(1, 6))], [[0, 0, "a", 0, 0, 0]], r"row 2, column 'q2'"),
        (["t", *(f"q{i}" for i in range(1, 6))], [[0, 0, 0]], r"row 2, column 'q3'"),
        (["t", *(f"q{i}" for i in range(1, 6))], [[0, 0, "inf", 0, 0, 0]], "not a finite"),
        (["t", *(f"q{i}" for i in range(1, 6))], [[0] * 6, [0] * 6], r"row 3, column 't'"),
    ],
)
def test_a_trajectory_file_that_cannot_be_shown_is_one_line(tmp_path, header, rows, message):
    path = _csv(tmp_path / "trajectory.csv", header, rows)
    with pytest.raises(TrajectoryFileError, match=message) as caught:
        read_trajectory(path, 5)
    assert str(caught.value).startswith(str(path)) and "\n" not in str(caught.value)


def test_a_missing_or_empty_trajectory_file_is_one_line(tmp_path):
    with pytest.raises(TrajectoryFileError, match="no such file"):
        read_trajectory(tmp_path / "nothing.csv", 5)
    with pytest.raises(TrajectoryFileError, match="no such file"):
        read_trajectory(tmp_path, 5)  # a folder without trajectory.csv
    (tmp_path / "empty.csv").write_text("", encoding="utf-8")
    with pytest.raises(TrajectoryFileError, match="empty"):
        read_trajectory(tmp_path / "empty.csv", 5)
    (tmp_path / "binary.csv").write_bytes(b"\xff\xfe\x00t")
    with pytest.raises(TrajectoryFileError, match="UTF-8"):
        read_trajectory(tmp_path / "binary.csv", 5)
