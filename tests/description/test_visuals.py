"""The meshes a URDF or MJCF names (robomodel.description.visuals): found, placed in the
links that carry them, and kept out of the robot.

The placement is checked against Pinocchio's frames of the URDF (urdfdom's own reading of
the file) and MuJoCo's own geom placements, to 1e-9 m: independent of robomodel's fk."""

from __future__ import annotations

import shutil
import warnings

import numpy as np
import pytest

from robomodel.compiled.frames import LinkFrames
from robomodel.description.robot_file import RobotFileWarning, load_robot
from robomodel.description.visuals import resolve_mesh, robot_file, visuals

TOL = 1e-9
"""m: a mesh vertex placed by the link frames against the oracles' placement."""


def _ur5():
    urdf_arms = pytest.importorskip("urdf_arms")
    path = urdf_arms.urdf_path("ur5")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RobotFileWarning)
        return path, load_robot(str(path))


def test_the_ur5_urdf_names_a_visual_and_a_collision_mesh_per_link():
    path, robot = _ur5()
    found = visuals(robot_file(robot), robot)
    assert robot_file(robot) == path.resolve()
    visual = [p for p in found.parts if p.role == "visual"]
    assert [p.link for p in visual] == list(range(7))  # the base, then links 1..6
    assert all(p.file is not None and p.file.suffix == ".dae" for p in visual)
    assert sum(p.role == "collision" for p in found.parts) == 7
    assert found.missing == () and found.note == "7 of 7 visual meshes found"


def test_a_visual_placed_by_the_link_frames_is_where_pinocchio_puts_its_link():
    pin = pytest.importorskip("pinocchio")
    path, robot = _ur5()
    model = pin.buildModelFromUrdf(str(path))
    data = model.createData()
    rng = np.random.default_rng(29)
    q = rng.uniform(-2.0, 2.0, robot.dof)
    pin.framesForwardKinematics(model, data, q)  # the UR5's six revolute joints, in order
    frames = LinkFrames(robot).frames(q)
    vertex = np.array([0.03, -0.02, 0.05, 1.0])  # a point of each mesh, in its own frame
    for part in visuals(path, robot).parts:
        link = np.eye(4) if part.link == 0 else frames[part.link - 1]
        ours = link @ part.placement @ vertex
        # the URDF link's own frame as urdfdom reads it, then the <visual><origin> (the
        # placement is that origin: each UR5 mesh hangs on a chain link or the base)
        oracle = data.oMf[model.getFrameId(part.part)].homogeneous @ part.placement
        np.testing.assert_allclose(ours, oracle @ vertex, rtol=0, atol=TOL)


def test_visuals_change_nothing_of_the_robot(tmp_path):
    path, robot = _ur5()
    copy = tmp_path / path.name  # the same file, its meshes nowhere to be found
    shutil.copy(path, copy)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RobotFileWarning)
        alone = load_robot(str(copy))
        assert robot_file(alone) == copy.resolve()
        load_robot(str(path))  # the last file loaded under a name is the one looked in
    assert alone == robot and not hasattr(robot, "visuals")
    found = visuals(copy, alone)
    assert found.parts == () and len(found.missing) == 7
    assert found.note.startswith("0 of 7 visual meshes found (7 missing")


def test_package_paths_resolve_up_to_the_package(tmp_path):
    mesh = tmp_path / "my_robot" / "meshes" / "arm.stl"
    mesh.parent.mkdir(parents=True)
    mesh.write_text("solid\nendsolid\n")
    urdf = tmp_path / "my_robot" / "urdf"
    urdf.mkdir()
    assert resolve_mesh("package://my_robot/meshes/arm.stl", urdf) == mesh
    assert resolve_mesh("../meshes/arm.stl", urdf) == urdf / "../meshes/arm.stl"
    assert resolve_mesh(f"file://{mesh}", urdf) == mesh
    assert resolve_mesh("package://my_robot/meshes/none.stl", urdf) is None


def _stl(path) -> None:
    """A closed tetrahedron as a binary STL (MuJoCo reads binary STL only)."""
    v = np.array([[0, 0, 0], [0.1, 0, 0], [0, 0.05, 0], [0, 0, 0.08]], dtype="<f4")
    faces = [(0, 2, 1), (0, 1, 3), (0, 3, 2), (1, 2, 3)]
    body = b"".join(np.zeros(3, "<f4").tobytes() + v[list(f)].tobytes() + b"\0\0" for f in faces)
    path.write_bytes(b"\0" * 80 + np.uint32(len(faces)).tobytes() + body)


_MJCF = """<mujoco model="two">
  <asset><mesh name="part" file="part.stl" scale="2 1 1"/></asset>
  <worldbody>
    <body name="base" pos="0 0 0.1">
      <geom type="mesh" mesh="part" contype="0" conaffinity="0" pos="0.01 0 0"/>
      <body name="upper" pos="0 0 0.2" euler="0 30 0">
        <joint name="a" type="hinge" axis="0 0 1"/>
        <inertial pos="0 0 0.1" mass="1" diaginertia="0.01 0.01 0.01"/>
        <geom type="mesh" mesh="part" contype="0" conaffinity="0" pos="0 0.02 0.1"
              euler="10 0 20"/>
        <geom type="capsule" size="0.02 0.1" fromto="0 0 0 0 0 0.2"/>
        <body name="fore" pos="0.3 0 0">
          <joint name="b" type="hinge" axis="0 1 0" pos="0 0 0.05"/>
          <inertial pos="0.1 0 0" mass="1" diaginertia="0.01 0.01 0.01"/>
          <geom type="mesh" mesh="part" contype="0" conaffinity="0"/>
          <geom type="mesh" mesh="part" pos="0 0 0.3"/>
        </body>
      </body>
    </body>
  </worldbody>
</mujoco>
"""


def test_an_mjcf_mesh_is_where_mujoco_puts_it(tmp_path):
    mujoco = pytest.importorskip("mujoco")
    _stl(tmp_path / "part.stl")
    path = tmp_path / "two.xml"
    path.write_text(_MJCF)
    robot = load_robot(str(path))
    found = visuals(path, robot)
    assert [(p.part, p.link) for p in found.parts] == [("base", 0), ("upper", 1), ("fore", 2)]
    model = mujoco.MjModel.from_xml_path(str(path))
    data = mujoco.MjData(model)
    q = np.array([0.7, -0.4])
    data.qpos[:] = q
    mujoco.mj_kinematics(model, data)
    frames = LinkFrames(robot).frames(q)
    geoms = [g for g in range(model.ngeom) if model.geom_type[g] == mujoco.mjtGeom.mjGEOM_MESH]
    for part, g in zip(found.parts, geoms[:3], strict=True):
        link = np.eye(4) if part.link == 0 else frames[part.link - 1]
        v = part.vertices[:5]  # O_0 is the world's frame; "base" is welded to it
        ours = (link @ part.placement @ np.c_[v, np.ones(len(v))].T)[:3].T
        theirs = v @ data.geom_xmat[g].reshape(3, 3).T + data.geom_xpos[g]
        np.testing.assert_allclose(ours, theirs, rtol=0, atol=TOL)
    assert len(found.parts[0].faces) == 4
    # MuJoCo holds the mesh in its principal frame: its shape, scaled by 2 along x, is kept
    v = found.parts[0].vertices
    scaled = np.array([[0, 0, 0], [0.2, 0, 0], [0, 0.05, 0], [0, 0, 0.08]])
    distances = [sorted(np.linalg.norm(p[:, None] - p[None], axis=-1).ravel()) for p in (v, scaled)]
    np.testing.assert_allclose(*distances, atol=1e-7)  # float32 in the file
