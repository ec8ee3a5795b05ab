"""Reading MJCF: what MuJoCo's compiler reads, checked against MuJoCo itself.

Every model here is compiled by MuJoCo from the same text (the oracle) and by robomodel's
reader; M (armature on its diagonal), the bias C q̇ + g, the damping and every link frame
must agree to 1e-12 relative at random states. The mistakes a file can hold each get one
line naming the file, the element and the attribute.
"""

from __future__ import annotations

import time
import warnings

import numpy as np
import pytest

from robomodel.description.mjcf import parse_mjcf, read_mjcf
from robomodel.description.robot_file import load_robot
from robomodel.description.robot_file_writer import robot_file_text
from robomodel.description.validation import RobotFileError, RobotFileWarning
from robomodel.numeric.newton_euler_numeric import Chain

mujoco = pytest.importorskip("mujoco")

TOLERANCE = 1e-12  # relative to the largest entry: both sides are double-precision sums

FEATURES = """<mujoco model="features">
  <compiler angle="degree" eulerseq="zyx"/>
  <option gravity="0.5 0 -9.7"/>
  <default>
    <joint damping="0.3" armature="0.02"/>
    <default class="wrist"><joint damping="0.05" frictionloss="0.1" range="-120 120"/></default>
  </default>
  <worldbody>
    <body name="pedestal" pos="0.1 0 0.2" axisangle="0 0 1 30">
      <body name="l1" pos="0 0 0.3" euler="10 20 30">
        <inertial pos="0.02 0 0.1" mass="3" fullinertia="0.05 0.04 0.03 0.001 -0.002 0.003"/>
        <joint name="j1" axis="0 0 1" ref="15"/>
        <frame pos="0.1 0 0" quat="1 0 0 1">
          <body name="l2" pos="0 0 0.25" xyaxes="0 1 0 -1 0 1">
            <inertial pos="0.1 0 0" quat="0.9 0.1 0.2 0.3" mass="2" diaginertia="0.02 0.03 0.04"/>
            <joint name="j2" axis="1 1 0" pos="0 0 0.05"/>
            <body name="slider" zaxis="1 0 1" childclass="wrist">
              <inertial pos="0 0 0.05" mass="0.7" diaginertia="0.002 0.002 0.001"/>
              <joint name="j3" type="slide" axis="0 0 1" ref="0.01" range="-0.2 0.2"/>
              <body name="twin">
                <inertial pos="0 0.02 0" mass="0.4" diaginertia="0.001 0.001 0.001"/>
                <joint name="j4a" axis="1 0 0"/>
                <joint name="j4b" axis="0 1 0" pos="0.01 0 0"/>
                <body name="flange" pos="0 0 0.08" quat="0.5 0.5 0.5 0.5">
                  <inertial pos="0 0 0.01" mass="0.2" diaginertia="0.0001 0.0001 0.0001"/>
                </body>
              </body>
            </body>
          </body>
        </frame>
      </body>
    </body>
  </worldbody>
</mujoco>
"""


def oracle(text: str):
    model = mujoco.MjModel.from_xml_string(text)
    return model, mujoco.MjData(model)


def compare(text: str, robot, *, states: int = 4, seed: int = 0) -> float:
    """The largest relative difference of M, bias, damping and frames from MuJoCo's."""
    model, data = oracle(text)
    chain = Chain.from_robot(robot)
    ids = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, j.label) for j in robot.joints]
    qpos = [model.jnt_qposadr[j] for j in ids]
    dofs = [model.jnt_dofadr[j] for j in ids]
    bodies = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, link.name) for link in robot.links]
    rng = np.random.default_rng(seed)
    worst = 0.0
    for _ in range(states):
        q, qd = rng.uniform(-1.2, 1.2, (2, len(robot.joints)))
        data.qpos[:], data.qvel[:] = 0.0, 0.0
        data.qpos[qpos], data.qvel[dofs] = q, qd
        mujoco.mj_forward(model, data)
        full = np.zeros((model.nv, model.nv))
        mujoco.mj_fullM(model, data, full)
        ours_m = chain.mass_matrix(q)
        ours_h = chain.bias(q, qd) - chain.friction(qd)
        damping = chain.viscous * qd if chain.viscous is not None else np.zeros(len(robot.joints))
        pairs = [
            (ours_m, full[np.ix_(dofs, dofs)]),
            (ours_h, data.qfrc_bias[dofs]),
            (-damping, data.qfrc_passive[dofs]),
        ]
        for frame, b in zip(chain.frames(q), bodies, strict=True):
            if b >= 0:  # a massless link of a body's first joints has no MuJoCo body
                pairs += [(frame[:3, 3], data.xpos[b]), (frame[:3, :3], data.xmat[b].reshape(3, 3))]
        for ours, theirs in pairs:
            scale = max(1.0, float(np.abs(theirs).max()))
            worst = max(worst, float(np.abs(ours - theirs).max()) / scale)
    return worst


def test_every_orientation_default_class_and_frame_as_mujoco_reads_them():
    robot = parse_mjcf(FEATURES, tip="flange")
    assert [j.label for j in robot.joints] == ["j1", "j2", "j3", "j4a", "j4b"]
    assert [link.name for link in robot.links] == ["l1", "l2", "slider", "twin@j4a", "twin"]
    assert compare(FEATURES, robot) < TOLERANCE


def test_the_terms_mujoco_adds_become_rotors_friction_and_limits():
    robot = parse_mjcf(FEATURES, tip="flange")
    j1, j2, j3 = robot.joints[:3]
    assert float(j1.armature) == pytest.approx(0.02, rel=0, abs=0)
    assert (float(j1.viscous), float(j1.coulomb)) == (0.3, 0.0)
    assert (float(j3.viscous), float(j3.coulomb)) == (0.05, 0.1)  # childclass="wrist"
    assert j3.kind == "prismatic" and j2.direction  # a general axis, spelled out
    assert robot.links[2].limits.lower == pytest.approx(-0.2, abs=1e-15)
    assert robot.links[0].limits.lower is None  # no range given: unlimited
    assert [float(g) for g in robot.gravity] == pytest.approx([0.5, 0, -9.7], abs=1e-15)


def test_ref_is_the_pose_the_file_draws():
    """At q = ref the body sits where the file puts it, as in MuJoCo (qpos0 = ref)."""
    robot = parse_mjcf(FEATURES, tip="flange")
    model, data = oracle(FEATURES)
    data.qpos[:] = model.qpos0
    mujoco.mj_kinematics(model, data)
    q = np.array([np.radians(15), 0, 0.01, 0, 0])
    frame = Chain.from_robot(robot).frames(q)[0]
    assert np.abs(frame[:3, 3] - data.xpos[2]).max() < 1e-15
    assert np.abs(frame[:3, :3] - data.xmat[2].reshape(3, 3)).max() < 1e-15


def test_branches_are_named_and_locked_with_a_warning():
    text = FEATURES.replace(
        '<body name="twin">',
        '<body name="finger" pos="0 0.1 0"><inertial pos="0 0 0" mass="0.1" '
        'diaginertia="1e-5 1e-5 1e-5"/><joint name="f1" axis="0 0 1"/></body><body name="twin">',
    )
    with pytest.raises(RobotFileError, match="the tree branches at body 'slider'") as info:
        parse_mjcf(text)
    assert info.value.argument == "tip" and "finger (4 joints), flange (5 joints)" in str(
        info.value
    )
    with pytest.warns(RobotFileWarning, match="locked at 0.*f1"):
        robot = parse_mjcf(text, tip="flange")
    assert compare(text, robot) < TOLERANCE  # the finger's mass carried at q_f1 = 0


def test_a_missing_mesh_is_no_error_where_the_body_has_an_inertial(tmp_path):
    text = FEATURES.replace(
        "<worldbody>", '<asset><mesh name="shell" file="shell.stl"/></asset><worldbody>'
    ).replace('<joint name="j2"', '<geom type="mesh" mesh="shell"/><joint name="j2"')
    path = tmp_path / "arm.xml"
    path.write_text(text)
    robot = read_mjcf(path, tip="flange")
    assert compare(FEATURES, robot) < TOLERANCE


def test_an_inertia_from_a_missing_mesh_is_one_line(tmp_path):
    path = tmp_path / "arm.xml"
    path.write_text(
        '<mujoco><asset><mesh name="shell" file="meshes/shell.stl"/></asset><worldbody>'
        '<body name="a"><joint name="j"/><geom type="mesh" mesh="shell"/></body>'
        "</worldbody></mujoco>"
    )
    with pytest.raises(RobotFileError) as info:
        read_mjcf(path)
    message = str(info.value)
    assert message.startswith("arm.xml: body 'a': its inertia would come from mesh 'shell'")
    assert "meshes/shell.stl" in message and "\n" not in message


def test_include_and_mesh_folder_are_found_beside_the_file(tmp_path):
    (tmp_path / "parts").mkdir()
    body = FEATURES.split("<worldbody>")[1].split("</worldbody>")[0]
    (tmp_path / "parts" / "arm.xml").write_text(f"<mujoco>{body}</mujoco>")
    head = FEATURES.split("<worldbody>")[0]
    (tmp_path / "scene.xml").write_text(
        f'{head}<worldbody><include file="parts/arm.xml"/></worldbody></mujoco>'
    )
    robot = load_robot(tmp_path / "scene.xml", tip="flange")
    assert compare(FEATURES, robot) < TOLERANCE


def test_loose_objects_of_a_scene_are_not_part_of_the_chain():
    text = FEATURES.replace(
        "<worldbody>",
        '<worldbody><body name="cube"><freejoint/><geom size="0.05 0.05 0.05" type="box"/></body>',
    )
    assert parse_mjcf(text).links[-1].name == "twin"  # no branch at the world
    with pytest.raises(RobotFileError, match="hangs on the free joint"):
        parse_mjcf(text, tip="cube")


@pytest.mark.parametrize(
    ("extra", "expected"),
    [
        ('<equality><joint joint1="j1" joint2="j2"/></equality>', "couples the joints 'j1' and"),
        (
            '<equality><connect body1="twin" body2="world" anchor="0 0 0"/></equality>',
            "closes a loop through 'twin' and 'world'",
        ),
        (
            '<tendon><fixed name="t"><joint joint="j1" coef="1"/><joint joint="j2" coef="1"/>'
            "</fixed></tendon>",
            "<tendon> 1 couples the chain's joints j1, j2",
        ),
    ],
)
def test_constraints_on_the_chain_are_refused(extra, expected):
    with pytest.raises(RobotFileError, match=expected):
        parse_mjcf(FEATURES.replace("</worldbody>", f"</worldbody>{extra}"), tip="flange")


def test_a_ball_joint_on_the_chain_is_refused():
    text = FEATURES.replace(
        '<joint name="j1" axis="0 0 1" ref="15"/>', '<joint name="j1" type="ball"/>'
    )
    with pytest.raises(RobotFileError, match="joint 'j1' is a ball joint"):
        parse_mjcf(text, tip="flange")


def test_every_bad_number_in_one_run():
    text = FEATURES.replace('mass="3"', 'mass="\u0661"').replace('pos="0 0 0.3"', 'pos="0 0 1e99"')
    with pytest.raises(RobotFileError) as info:
        parse_mjcf(text, source="arm.xml")
    lines = str(info.value).splitlines()
    assert len(lines) == 2, lines
    assert "arm.xml: <body 'l1'> pos:" in lines[0] and "1e+99" in lines[0]
    assert "arm.xml: <inertial> of body 'l1' mass: '\u0661' is not a decimal" in lines[1]


def test_mujoco_compiler_errors_are_one_line():
    with pytest.raises(RobotFileError) as info:
        parse_mjcf(
            '<mujoco><worldbody><body name="a"><joint nmae="x"/></body></worldbody></mujoco>'
        )
    message = str(info.value)
    assert message.startswith("<mjcf>: MuJoCo's compiler:") and "nmae" in message
    assert "\n" not in message


def test_a_large_file_is_read_quickly_or_refused():
    """2 000 bodies an arm carries: read in seconds, not a hang; 10 001 refused; a chain
    nested deeper than MuJoCo's XML parser goes is its one line."""
    parts = "".join(
        f'<body name="b{k}" pos="0 0 {k * 1e-4}"><inertial pos="0 0 0" mass="0.01" '
        'diaginertia="1e-6 1e-6 1e-6"/></body>'
        for k in range(1999)
    )
    text = (
        '<mujoco><worldbody><body name="arm"><joint name="j" axis="0 0 1"/>'
        f"{parts}</body></worldbody></mujoco>"
    )
    start = time.perf_counter()
    robot = parse_mjcf(text, tip="arm")
    assert len(robot.joints) == 1 and len(robot.frames) == 1999
    assert float(robot.links[0].mass) == pytest.approx(19.99, rel=1e-12)
    assert time.perf_counter() - start < 60  # a bound against a hang, not a benchmark
    many = "<mujoco><worldbody>" + '<body pos="0 0 0"/>' * 10_001 + "</worldbody></mujoco>"
    with pytest.raises(RobotFileError, match="10,001 bodies; robomodel reads at most 10,000"):
        parse_mjcf(many)
    deep = "<mujoco><worldbody>" + "<body>" * 2000 + "</body>" * 2000 + "</worldbody></mujoco>"
    with pytest.raises(RobotFileError, match="MuJoCo's compiler: .*nesting is too deep"):
        parse_mjcf(deep)


def test_mjcf_to_toml_to_reader_gives_the_same_model(tmp_path):
    robot = parse_mjcf(FEATURES, tip="flange")
    path = tmp_path / "arm.toml"
    path.write_text(robot_file_text(robot))
    again = load_robot(path)
    q = np.linspace(-1, 1, len(robot.joints))
    one, two = Chain.from_robot(robot), Chain.from_robot(again)
    assert np.abs(one.mass_matrix(q) - two.mass_matrix(q)).max() < 1e-14
    assert np.abs(one.bias(q, q) - two.bias(q, q)).max() < 1e-13


def test_export_mjcf_then_read_gives_mujoco_the_same_model():
    from robomodel.description.mjcf_export import mjcf_text

    robot = parse_mjcf(FEATURES, tip="flange")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RobotFileWarning)
        text = mjcf_text(robot)
    again = parse_mjcf(text)
    q = np.linspace(-1, 1, len(robot.joints))
    one, two = Chain.from_robot(robot), Chain.from_robot(again)
    assert np.abs(one.mass_matrix(q) - two.mass_matrix(q)).max() < 1e-12
    assert compare(text, again) < TOLERANCE


def test_force_limits_come_from_actuators_and_the_joint():
    text = FEATURES.replace(
        "</worldbody>",
        '</worldbody><actuator><general joint="j1" gear="-20" forcerange="-3 5" '
        'gainprm="100" biasprm="0 -100 -10" biastype="affine"/>'
        '<motor joint="j2" gear="2" ctrlrange="-4 4"/><motor joint="j2" gear="1" ctrlrange="-1 1"/>'
        '<position joint="j3" kp="10" ctrlrange="-1 1"/></actuator>',
    ).replace(
        '<joint name="j4a" axis="1 0 0"/>',
        '<joint name="j4a" axis="1 0 0" actuatorfrcrange="-7 7"/>',
    )
    limits = [link.limits.force for link in parse_mjcf(text, tip="flange").links]
    # |gear|·max|forcerange|; two motors add up (2·4 + 1·1); a servo's ctrlrange is a position
    assert limits == [100.0, 9.0, None, 7.0, None]


def test_what_robomodel_does_not_model_is_said():
    text = FEATURES.replace('<body name="l2"', '<body name="l2" gravcomp="1"').replace(
        '<joint name="j2" axis="1 1 0"', '<joint name="j2" axis="1 1 0" stiffness="5"'
    )
    with pytest.warns(RobotFileWarning) as record:
        parse_mjcf(text, tip="flange")
    messages = " | ".join(str(w.message) for w in record)
    assert "gravcomp on l2" in messages and "Q includes what gravcomp supplies" in messages
    assert "stiffness (springs) is not modelled: j2" in messages


def test_a_base_below_moving_joints_is_said_and_its_gravity_turned():
    with pytest.warns(RobotFileWarning, match="above the base 'l2' are held at 0 .*: j1, j2"):
        robot = parse_mjcf(FEATURES, base="l2", tip="flange")
    model, data = oracle(FEATURES)
    data.qpos[:] = 0.0
    mujoco.mj_kinematics(model, data)
    expected = data.xmat[3].reshape(3, 3).T @ model.opt.gravity  # body 3 is l2
    assert [float(g) for g in robot.gravity] == pytest.approx(expected.tolist(), abs=1e-14)


def test_geoms_fitted_to_a_missing_mesh_are_dropped_too(tmp_path):
    """Menagerie's piper and arx_l5: a collision capsule sized from a mesh (type from its
    class, size from the mesh) named a mesh that is not there."""
    text = FEATURES.replace(
        "<worldbody>", '<asset><mesh name="shell" file="shell.stl"/></asset><worldbody>'
    ).replace('<joint name="j2"', '<geom type="capsule" mesh="shell"/><joint name="j2"')
    path = tmp_path / "arm.xml"
    path.write_text(text)
    assert compare(FEATURES, read_mjcf(path, tip="flange")) < TOLERANCE


def test_a_bad_number_names_the_body_it_is_in():
    text = FEATURES.replace('mass="3"', 'mass="nan"')
    with pytest.raises(RobotFileError, match="<inertial> of body 'l1' mass: 'nan' is not"):
        parse_mjcf(text)


def test_an_arm_on_a_free_joint_says_which_base_to_take():
    text = FEATURES.replace(
        '<body name="pedestal"',
        '<body name="pedestal"><freejoint name="float"/>'
        '<inertial pos="0 0 0" mass="5" diaginertia="0.1 0.1 0.1"/><body name="mount"',
    ).replace("</worldbody>", "</body></worldbody>")
    with pytest.raises(RobotFileError, match="hangs on the free joint 'float'.*--base pedestal"):
        parse_mjcf(text)
    assert len(parse_mjcf(text, base="pedestal", tip="flange").joints) == 5


def test_an_equality_on_the_chain_names_its_joints():
    extra = '<equality><joint joint1="j3" joint2="j1"/></equality>'
    with pytest.raises(RobotFileError, match="couples the joints 'j3' and 'j1' on the chain"):
        parse_mjcf(FEATURES.replace("</worldbody>", f"</worldbody>{extra}"), tip="flange")


def test_another_arm_beside_the_chain_is_neither_locked_nor_carried():
    other = (
        '<body name="other"><joint name="o1"/>'
        '<inertial pos="0 0 0" mass="1" diaginertia="1 1 1"/></body>'
    )
    text = FEATURES.replace("<worldbody>", f"<worldbody>{other}")
    with warnings.catch_warnings():
        warnings.simplefilter("error", RobotFileWarning)  # no "locked" warning for o1
        robot = parse_mjcf(text, tip="flange")
    assert "other" not in [f.name for f in robot.frames]
    assert compare(FEATURES, robot) < TOLERANCE
