"""The command line on MJCF files: every verb takes one, --base/--tip name bodies, import
writes a robot file with the same model, export-mjcf writes one MuJoCo loads alike."""

from __future__ import annotations

import json
import tomllib

import numpy as np
import pytest
from cli_runner import run_cli

from robomodel.description.robot_file import load_robot
from robomodel.numeric.newton_euler_numeric import Chain

mujoco = pytest.importorskip("mujoco")
pytestmark = pytest.mark.slow  # end-to-end: whole commands

ARM = """<mujoco model="twolink">
  <compiler angle="radian"/>
  <default><joint damping="0.1" frictionloss="0.2" armature="0.01"/></default>
  <asset><mesh name="shell" file="meshes/shell.stl"/></asset>
  <worldbody>
    <body name="upper" pos="0 0 0.1" quat="1 1 0 0">
      <joint name="shoulder" axis="0 0 1" range="-3 3"/>
      <inertial pos="0.25 0 0" mass="2" diaginertia="0.001 0.04 0.04"/>
      <geom type="mesh" mesh="shell"/>
      <body name="fore" pos="0.5 0 0">
        <joint name="elbow" axis="0 0.6 0.8"/>
        <inertial pos="0.2 0 0" euler="0 0 0.3" mass="1.5" diaginertia="0.001 0.02 0.02"/>
        <body name="hand" pos="0.4 0 0" euler="0 0 0.5"/>
        <body name="finger" pos="0.3 0 0">
          <joint name="pinch" type="slide" axis="1 0 0"/>
          <inertial pos="0 0 0" mass="0.1" diaginertia="1e-5 1e-5 1e-5"/>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator><motor joint="shoulder" gear="50" ctrlrange="-1 1"/></actuator>
</mujoco>
"""


@pytest.fixture
def arm(tmp_path):
    path = tmp_path / "twolink.xml"
    path.write_text(ARM)
    return path


def test_dynamics_of_an_mjcf_file_is_mujocos(arm):
    q, qd = np.array([0.3, -0.7]), np.array([0.5, 0.2])
    code, out, err = run_cli(
        "dynamics", arm, "--tip", "hand", "--q", "0.3,-0.7", "--qd", "0.5,0.2", "--json"
    )
    assert code == 0, err
    data = json.loads(out)
    model = mujoco.MjModel.from_xml_string(
        ARM.replace('<geom type="mesh" mesh="shell"/>', "").replace(
            '<mesh name="shell" file="meshes/shell.stl"/>', ""
        )
    )
    state = mujoco.MjData(model)
    state.qpos[:2], state.qvel[:2] = q, qd
    mujoco.mj_forward(model, state)
    full = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, state, full)
    np.testing.assert_allclose(data["M"], full[:2, :2], rtol=1e-12, atol=1e-14)
    friction = 0.1 * qd + 0.2 * np.sign(qd)  # damping, and frictionloss as Coulomb friction
    np.testing.assert_allclose(data["h"], state.qfrc_bias[:2] + friction, rtol=1e-12, atol=1e-14)


def test_a_branching_mjcf_tree_without_tip_is_one_line_naming_the_flag(tmp_path):
    path = tmp_path / "twofingers.xml"
    path.write_text(ARM.replace(
        '<body name="hand"',
        '<body name="thumb"><joint name="t" type="slide"/><inertial pos="0 0 0" mass="0.1" '
        'diaginertia="1e-5 1e-5 1e-5"/></body><body name="hand"',
    ))  # fmt: skip
    code, _, err = run_cli("fk", path, "--q", "0,0")
    assert code == 2
    (line,) = err.splitlines()
    assert line.startswith("robomodel: error: --tip: twofingers.xml: the tree branches at body")
    assert "finger (3 joints)" in line and "thumb (3 joints)" in line


def test_an_unknown_body_lists_the_bodies(arm):
    code, _, err = run_cli("fk", arm, "--tip", "zzz", "--q", "0,0")
    assert code == 2 and "--tip: twolink.xml: no body 'zzz'; its bodies:" in err


def test_import_writes_a_robot_file_with_the_same_model(arm, tmp_path):
    out_path = tmp_path / "twolink.toml"
    code, _, err = run_cli("import", arm, "--tip", "hand", "-o", out_path)
    assert code == 0, err
    assert "locked at 0" in err and "pinch" in err  # the finger, carried rigidly
    data = tomllib.loads(out_path.read_text(encoding="utf-8"))
    assert [link.get("joint_name") for link in data["links"]] == ["shoulder", "elbow"]
    assert data["links"][0]["limits"]["force"] == 50.0  # ctrlrange 1 × gear 50
    ours, theirs = load_robot(out_path), load_robot(arm, tip="hand")
    q, qd, qdd = np.array([0.4, -1.1]), np.array([0.7, 0.2]), np.array([1.0, -2.0])
    a, b = Chain.from_robot(ours), Chain.from_robot(theirs)
    np.testing.assert_allclose(a.mass_matrix(q), b.mass_matrix(q), rtol=0, atol=1e-14)
    np.testing.assert_allclose(
        a.inverse_dynamics(q, qd, qdd), b.inverse_dynamics(q, qd, qdd), rtol=0, atol=1e-13
    )


def test_export_mjcf_of_an_mjcf_arm_loads_in_mujoco_alike(arm, tmp_path):
    out_path = tmp_path / "again.xml"
    code, _, err = run_cli("export-mjcf", arm, "--tip", "hand", "-o", out_path)
    assert code == 0, err
    model = mujoco.MjModel.from_xml_path(str(out_path))
    state = mujoco.MjData(model)
    q = np.array([0.4, -1.1])
    state.qpos[:] = q
    mujoco.mj_forward(model, state)
    full = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, state, full)
    chain = Chain.from_robot(load_robot(arm, tip="hand"))
    np.testing.assert_allclose(full, chain.mass_matrix(q), rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(model.dof_frictionloss, [0.2, 0.2], rtol=1e-15)
