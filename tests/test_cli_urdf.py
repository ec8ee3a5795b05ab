"""The command line on URDF files: --base/--tip on every verb, import and export-urdf, and
each mistake of a file on its own line."""

from __future__ import annotations

import json
import tomllib

import numpy as np
import pytest
from cli_runner import run_cli
from repo_paths import EXAMPLES

from robomodel.description.robot_file import load_robot
from robomodel.numeric.newton_euler_numeric import Chain

pytestmark = pytest.mark.slow  # end-to-end: whole commands

ARM = """<robot name="twolink">
  <link name="base"/>
  <link name="upper"><inertial><mass value="2"/><origin xyz="0.25 0 0"/>
    <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.04" iyz="0" izz="0.04"/></inertial></link>
  <link name="fore"><inertial><mass value="1.5"/><origin xyz="0.2 0 0" rpy="0 0 0.3"/>
    <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.02"/></inertial></link>
  <link name="hand"/>
  <link name="flange"/>
  <joint name="shoulder" type="revolute"><parent link="base"/><child link="upper"/>
    <origin xyz="0 0 0.1" rpy="1.5707963267949 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="40" velocity="2"/>
    <dynamics damping="0.1" friction="0.2"/></joint>
  <joint name="elbow" type="continuous"><parent link="upper"/><child link="fore"/>
    <origin xyz="0.5 0 0"/><axis xyz="0 0.6 0.8"/></joint>
  <joint name="wrist" type="fixed"><parent link="fore"/><child link="hand"/>
    <origin xyz="0.4 0 0" rpy="0 0 0.5"/></joint>
  <joint name="flange_joint" type="fixed"><parent link="fore"/><child link="flange"/>
    <origin xyz="0.3 0 0"/></joint>
</robot>
"""


@pytest.fixture
def arm(tmp_path):
    path = tmp_path / "twolink.urdf"
    path.write_text(ARM)
    return path


def test_fk_of_a_urdf_with_a_tip_gives_the_tool_frame_and_named_frames(arm):
    code, out, err = run_cli("fk", arm, "--tip", "hand", "--q", "0.3,-0.7", "--json")
    assert code == 0, err
    data = json.loads(out)
    robot = load_robot(arm, tip="hand")
    frames = Chain.from_robot(robot).frames(np.array([0.3, -0.7]))
    np.testing.assert_allclose(data["frames"], frames, rtol=0, atol=1e-12)
    assert set(data["named_frames"]) == {"hand", "flange"}
    # the tool frame is the hand: 0.4 m along fore's x, turned 0.5 rad about its z
    offset = np.eye(4)
    offset[:2, :2] = [[np.cos(0.5), -np.sin(0.5)], [np.sin(0.5), np.cos(0.5)]]
    offset[0, 3] = 0.4
    np.testing.assert_allclose(data["tool_frame"], frames[-1] @ offset, rtol=0, atol=1e-12)
    np.testing.assert_allclose(data["named_frames"]["hand"], data["tool_frame"], atol=1e-15)
    np.testing.assert_allclose(data["tool"], (frames[-1] @ offset)[:3, 3], atol=1e-12)


def test_every_robot_verb_takes_base_and_tip(arm):
    code, out, err = run_cli("dynamics", arm, "--base", "upper", "--q", "0.2", "--json")
    assert code == 0, err
    assert len(json.loads(out)["M"]) == 1
    code, out, err = run_cli("derive", arm, "--tip", "fore")
    assert code == 0, err
    assert "q2" in out and "elbow" in out  # the joint's URDF name is in the printout


def test_a_branching_tree_without_tip_is_one_line_that_lists_the_tips(tmp_path):
    path = tmp_path / "tree.urdf"
    path.write_text(ARM.replace(
        "</robot>",
        '<link name="side"/><joint name="side_joint" type="revolute"><parent link="upper"/>'
        '<child link="side"/><axis xyz="1 0 0"/><limit lower="-1" upper="1" effort="1" '
        'velocity="1"/></joint></robot>',
    ))  # fmt: skip
    code, _, err = run_cli("fk", path, "--q", "0,0")
    assert code == 2
    (line,) = err.splitlines()
    assert line.startswith("robomodel: error: --tip: tree.urdf: the tree branches at link 'upper'")
    assert "side (2 joints)" in line


def test_import_writes_a_robot_file_with_the_same_model(arm, tmp_path):
    out_path = tmp_path / "twolink.toml"
    code, _, err = run_cli("import", arm, "--tip", "hand", "-o", out_path)
    assert code == 0, err
    text = out_path.read_text(encoding="utf-8")
    data = tomllib.loads(text)
    assert [link.get("joint_name") for link in data["links"]] == ["shoulder", "elbow"]
    assert "0.1" in text and "1.5707963267949" in text  # numbers as the URDF writes them
    ours, theirs = load_robot(out_path), load_robot(arm, tip="hand")
    q, qd, qdd = np.array([0.4, -1.1]), np.array([0.7, 0.2]), np.array([1.0, -2.0])
    a, b = Chain.from_robot(ours), Chain.from_robot(theirs)
    np.testing.assert_allclose(a.mass_matrix(q), b.mass_matrix(q), rtol=0, atol=1e-14)
    np.testing.assert_allclose(
        a.inverse_dynamics(q, qd, qdd), b.inverse_dynamics(q, qd, qdd), rtol=0, atol=1e-13
    )
    assert ours.tool_transform == theirs.tool_transform
    assert [f.name for f in ours.frames] == [f.name for f in theirs.frames]


def test_import_refuses_a_file_that_is_not_urdf():
    code, _, err = run_cli("import", "mp5")
    assert code == 2 and "expected a .urdf or MJCF .xml file" in err


def test_export_urdf_loads_in_pinocchio_with_the_same_dynamics(tmp_path):
    pin = pytest.importorskip("pinocchio")
    out_path = tmp_path / "planar3.urdf"
    code, _, err = run_cli("export-urdf", EXAMPLES / "planar3.toml", "-o", out_path)
    assert code == 0, err
    model = pin.buildModelFromUrdf(str(out_path))
    model.gravity.linear[:] = [0.0, -9.81, 0.0]
    data = model.createData()
    q = np.array([0.3, -0.5, 1.1])
    ours = Chain.from_robot(load_robot(EXAMPLES / "planar3.toml"))
    np.testing.assert_allclose(pin.crba(model, data, q), ours.mass_matrix(q), atol=1e-13)


def test_export_urdf_refuses_symbolic_parameters(tmp_path):
    path = tmp_path / "open.toml"
    path.write_text('[parameters]\nl = "symbolic"\n[[links]]\njoint = "q1"\n'
                    'transform = "Rz(q1) Tx(l)"\nmass = 1\n')  # fmt: skip
    code, _, err = run_cli("export-urdf", path, "-o", tmp_path / "x.urdf")
    assert code == 2 and "give values to l (--set)" in err and not (tmp_path / "x.urdf").exists()


def test_every_mistake_is_its_own_error_line(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text(
        '[[links]]\njoint = "q1"\ntransform = "Rz(q1)"\nmass = -1\n'
        '[[links]]\njoint = "q2"\ntransform = "Rw(q2)"\n'
    )
    code, _, err = run_cli("fk", path, "--q", "0,0")
    assert code == 2
    lines = err.splitlines()
    assert len(lines) == 2 and all(
        line.startswith("robomodel: error: bad.toml: ") for line in lines
    )
    assert "link 1" in lines[0] and "link 2" in lines[1]


def test_a_warning_is_one_line(tmp_path):
    path = tmp_path / "odd.toml"
    path.write_text(
        '[[links]]\njoint = "q1"\ntransform = "Rz(q1) Tx(0.5)"\nmass = 1\n'
        "inertia = [0.1, 0.1, 0.3, 0, 0, 0]\n"
    )
    code, _, err = run_cli("dynamics", path, "--q", "0")
    assert code == 0
    warnings = [line for line in err.splitlines() if "warning" in line]
    assert len(warnings) == 1
    assert warnings[0].startswith("robomodel: warning: odd.toml: link 1 'link1', field 'inertia'")


def test_tip_on_a_toml_file_is_refused():
    code, _, err = run_cli("fk", EXAMPLES / "planar3.toml", "--tip", "hand", "--q", "0,0,0")
    assert code == 2 and "--tip: planar3.toml is a robot file: only a URDF or MJCF file" in err
