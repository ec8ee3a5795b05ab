"""The link frames in numpy (what ``robomodel fk`` answers with, nothing compiled) against
Pinocchio on every URDF arm, against the compiled frames kernel, and their edge cases."""

from __future__ import annotations

import warnings

import numpy as np
import pinocchio as pin
import pytest
import sympy as sp
from repo_paths import EXAMPLES
from urdf_arms import ARMS, pinocchio_chain, pinocchio_state, urdf_path
from urdf_arms import relative_error as _rel

from robomodel.compiled.frames import LinkFrames, frame_placements
from robomodel.compiled.model import compile_model
from robomodel.description.robot import DescriptionError
from robomodel.description.robot_file import load_robot

TOL = 1e-12  # relative to the largest entry (at least 1)


@pytest.mark.parametrize("arm", sorted(ARMS))
def test_link_frames_match_pinocchio(arm):
    path, tip = urdf_path(arm), ARMS[arm][1]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # locked fingers, placeholder limits: said elsewhere
        robot = load_robot(path, tip=tip)
    frames = LinkFrames(robot)
    labels = [j.label for j in robot.joints]
    pmodel, data = pinocchio_chain(path, labels)
    rng = np.random.default_rng(len(arm) + 1)
    for _ in range(3):
        q = rng.uniform(-2.0, 2.0, robot.dof)
        pq = pinocchio_state(pmodel, labels, q)[0]
        pin.framesForwardKinematics(pmodel, data, pq)
        ours = frames.frames(q)
        for i, link in enumerate(robot.links):
            placement = data.oMf[pmodel.getFrameId(link.name, pin.FrameType.BODY)]
            assert _rel(ours[i], placement.homogeneous) < TOL, (arm, link.name)
        placements = frame_placements(frames, q)
        assert set(placements) == {f.name for f in robot.frames} | {"tool"}
        body = tip or robot.links[-1].name
        expected = data.oMf[pmodel.getFrameId(body, pin.FrameType.BODY)].homogeneous
        assert _rel(placements["tool"], expected) < TOL
        assert _rel(frames.tool(q), placements["tool"][:3, 3]) < TOL


def test_link_frames_are_the_compiled_kernels_frames():
    robot = load_robot("mp5")
    model, frames = compile_model(robot, progress=False), LinkFrames(robot)
    q = np.random.default_rng(3).uniform(-2, 2, (4, robot.dof))
    assert frames.frames(q).shape == (4, robot.dof, 4, 4)
    np.testing.assert_allclose(frames.frames(q), model.frames(q), rtol=0, atol=1e-14)
    np.testing.assert_allclose(frames.tool(q[0]), model.tool(q[0]), rtol=0, atol=1e-14)


def test_constant_right_angles_are_exact():
    # UR5 as its DH table is published, alpha = pi/2 exactly: at q = 0 every rotation entry
    # is exactly 0 or ±1 (cos(pi/2) taken exactly, not 6e-17 from a float).
    robot = load_robot(EXAMPLES / "ur5_dh.toml")
    rotations = LinkFrames(robot).frames(np.zeros(6))[:, :3, :3]
    assert set(np.unique(rotations).tolist()) <= {-1.0, 0.0, 1.0}
    # and the published geometry: the tool at -(a2 + a3), -(d4 + d6), d1 - d5
    tool = LinkFrames(robot).tool(np.zeros(6))
    np.testing.assert_allclose(tool, [-0.81725, -0.19145, 0.089159 - 0.09465], atol=1e-15)


def test_symbolic_masses_are_fine_a_symbolic_length_is_named():
    robot = load_robot("mp5", symbolic=["m5"])  # kinematics need no mass
    assert LinkFrames(robot).frames(np.zeros(5)).shape == (5, 4, 4)
    with pytest.raises(DescriptionError, match="give values to a2"):
        LinkFrames(load_robot("mp5", symbolic=["a2"]))
    with pytest.raises(ValueError, match="5 entries per state"):
        LinkFrames(robot).frames(np.zeros(4))
    assert sp.Symbol("m5", real=True) in robot.symbolic_parameters
