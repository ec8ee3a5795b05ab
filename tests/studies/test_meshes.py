"""The view's meshes (robomodel.studies.meshes) and the scenes of reports
(robomodel.studies.scene: thinned motions, point clouds; studies.sweep.view_targets)."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from robomodel.core.extras import MissingExtra
from robomodel.description.robot_file import RobotFileWarning, load_robot
from robomodel.studies import meshes as mesh_module
from robomodel.studies.meshes import MAX_TRIANGLES, decimate, link_meshes
from robomodel.studies.scene import MAX_PAGE_SAMPLES, robot_scene, thinned, workspace_scene
from robomodel.studies.sweep.view_targets import target_loads


def _sphere(rings: int = 200, segments: int = 400) -> tuple[np.ndarray, np.ndarray]:
    """A UV sphere of radius 1 m: rings x segments quads, two triangles each."""
    theta = np.linspace(0, np.pi, rings + 1)
    phi = np.linspace(0, 2 * np.pi, segments, endpoint=False)
    th, ph = np.meshgrid(theta, phi, indexing="ij")
    v = np.stack([np.sin(th) * np.cos(ph), np.sin(th) * np.sin(ph), np.cos(th)], -1)
    idx = np.arange((rings + 1) * segments).reshape(rings + 1, segments)
    a, b = idx[:-1], np.roll(idx[:-1], -1, axis=1)
    c, d = idx[1:], np.roll(idx[1:], -1, axis=1)
    faces = np.concatenate([np.stack([a, c, b], -1), np.stack([b, c, d], -1)]).reshape(-1, 3)
    return v.reshape(-1, 3), faces


def test_decimation_keeps_within_the_budget_and_on_the_surface():
    v, f = _sphere()
    assert len(f) == 160_000
    vv, ff = decimate(v, f, 5_000)
    assert 1_000 < len(ff) <= 5_000
    assert ff.max() < len(vv) and ff.min() >= 0
    radius = np.linalg.norm(vv, axis=1)
    assert np.all(np.abs(radius - 1.0) < 0.05)  # a cell's mean stays near the sphere
    again = decimate(vv, ff, 5_000)  # within the budget: unchanged
    assert again[0] is not None and np.array_equal(again[1], ff)


def _ur5():
    urdf_arms = pytest.importorskip("urdf_arms")
    pytest.importorskip("trimesh")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RobotFileWarning)
        return load_robot(str(urdf_arms.urdf_path("ur5")))


def test_the_ur5_scene_holds_seven_meshes_placed_on_its_links():
    robot = _ur5()
    scene = robot_scene(robot, np.zeros(robot.dof))
    assert [m.link for m in scene.meshes] == list(range(7))
    assert all(m.vertices.dtype == np.float32 and m.faces.dtype == np.uint32 for m in scene.meshes)
    assert 0 < sum(len(m.faces) for m in scene.meshes) <= MAX_TRIANGLES
    assert scene.notes[0].startswith("7 meshes drawn")
    shapes = robot_scene(robot, np.zeros(robot.dof), meshes=False)
    assert shapes.meshes == () and shapes.notes[0].startswith("links drawn as shapes")


def test_without_trimesh_the_scene_draws_shapes_and_says_why(monkeypatch):
    robot = _ur5()

    def missing(part):
        if part.file is not None:
            raise MissingExtra("trimesh")

    monkeypatch.setattr(mesh_module, "_read", missing)
    drawn, note = link_meshes(robot)
    assert drawn == ()
    assert note == (
        "links drawn as shapes: drawing a URDF's meshes in the 3D view needs the package "
        "'trimesh': pip install 'robomodel[view]'"
    )


def test_a_toml_robot_has_no_meshes_to_draw():
    drawn, note = link_meshes(load_robot("mp5"))
    assert drawn == () and note == "links drawn as shapes (a robot file (TOML) names no meshes)"


def test_a_long_motion_is_thinned_to_the_page_bound_with_its_last_sample():
    t = np.linspace(0.0, 10.0, 10_001)
    q = np.outer(t, np.ones(5))
    tt, qq, note = thinned(t, q)
    assert len(tt) <= MAX_PAGE_SAMPLES and tt[0] == 0.0 and tt[-1] == 10.0
    assert np.array_equal(qq[:, 0], tt)
    assert note == f"{len(tt):,} of the motion's 10,001 samples shown (one in 6, and the last)"
    assert thinned(t[:2000], q[:2000])[2] is None


def test_a_workspace_scene_holds_the_points_and_their_values():
    robot = load_robot("mp5")
    points = np.array([[0.3, 0.1, 0.5], [0.2, -0.2, 0.4]])
    scene = workspace_scene(robot, points, [1.5, np.nan], "q1: peak |Q| (N·m)")
    assert scene.samples == 1 and np.array_equal(scene.q[0], np.zeros(5))
    assert scene.points is not None and scene.points.label == "q1: peak |Q| (N·m)"
    np.testing.assert_array_equal(scene.points.points, points)


def test_target_loads_keep_the_largest_over_the_other_parameters():
    robot = load_robot("examples/planar3.toml")  # force limits on every drive
    limits = np.array([link.limits.force for link in robot.links], dtype=float)
    results = {
        "x": np.array([0.5, 0.5, 0.2, 0.1]),
        "y": np.array([0.1, 0.1, 0.3, 0.0]),
        "z": np.zeros(4),
        "status": np.array(["reached", "reached", "reached", "failed"]),
        **{f"peak_Q{j + 1}": np.array([1.0, 2.0, 0.5, 99.0]) * (j + 1) for j in range(3)},
    }
    points, values, label = target_loads(robot, results)
    assert label == "largest drive load: peak |Q| / force limit"
    by_point = {tuple(p): v for p, v in zip(points.tolist(), values, strict=True)}
    share = np.arange(1, 4) / limits
    assert by_point[(0.5, 0.1, 0.0)] == pytest.approx(2.0 * share.max(), rel=1e-12)
    assert by_point[(0.2, 0.3, 0.0)] == pytest.approx(0.5 * share.max(), rel=1e-12)
    assert np.isnan(by_point[(0.1, 0.0, 0.0)])  # not reached
