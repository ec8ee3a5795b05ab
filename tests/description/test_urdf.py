"""The URDF reader: what each URDF element becomes, checked against Pinocchio's own parser, and
one clear line for each thing it refuses."""

from __future__ import annotations

import warnings
from dataclasses import replace

import numpy as np
import pinocchio as pin
import pytest
import sympy as sp
from urdf_arms import pinocchio_state

from robomodel.description.robot_file import RobotFileError, RobotFileWarning, load_robot
from robomodel.description.urdf import parse_urdf
from robomodel.numeric.newton_euler_numeric import Chain
from robomodel.symbolic.kinematics import frames

TOL = 1e-12

# A 4-joint arm with every feature the reader maps: a rotated base link, a fixed joint in the
# middle whose link has mass, a rotated <inertial>, a general revolute axis, a prismatic joint
# along a general axis, a continuous joint, a gripper finger off the chain (locked), a tool0
# after the last joint, damping and friction, and placeholder limits.
FEATURES = """<?xml version="1.0"?>
<robot name="features">
  <link name="world"/>
  <link name="base_link"><inertial><mass value="5"/>
    <inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>
  <joint name="world_joint" type="fixed"><parent link="world"/><child link="base_link"/>
    <origin xyz="0.1 0 0.05" rpy="0 0 0.3"/></joint>
  <link name="l1"><inertial><mass value="3.2"/><origin xyz="0.01 0.02 0.15" rpy="0.1 0.2 0.3"/>
    <inertia ixx="0.05" ixy="0.001" ixz="-0.002" iyy="0.04" iyz="0.003" izz="0.02"/>
  </inertial></link>
  <joint name="j1" type="revolute"><parent link="base_link"/><child link="l1"/>
    <origin xyz="0 0 0.2"/><axis xyz="0 0 -1"/>
    <limit lower="-2.9" upper="2.9" effort="80" velocity="2.5"/>
    <dynamics damping="0.5" friction="1.25"/></joint>
  <link name="bracket"><inertial><mass value="0.7"/><origin xyz="0.05 0 0"/>
    <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.002" iyz="0" izz="0.002"/></inertial></link>
  <joint name="bracket_fix" type="fixed"><parent link="l1"/><child link="bracket"/>
    <origin xyz="0 0.1 0.3" rpy="1.5707963267949 0 0"/></joint>
  <link name="l2"><inertial><mass value="2.1"/><origin xyz="0.2 0 0" rpy="0 0.4 0"/>
    <inertia ixx="0.004" ixy="0" ixz="0" iyy="0.03" iyz="0" izz="0.03"/></inertial></link>
  <joint name="j2" type="revolute"><parent link="bracket"/><child link="l2"/>
    <origin xyz="0.1 0 0" rpy="0 0.2 0"/><axis xyz="0 0.6 0.8"/>
    <limit lower="0" upper="0" effort="0" velocity="0"/></joint>
  <link name="l3"><inertial><mass value="1.3"/><origin xyz="0 0 0.1"/>
    <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.002"/></inertial></link>
  <joint name="j3" type="prismatic"><parent link="l2"/><child link="l3"/>
    <origin xyz="0.4 0 0"/><axis xyz="0.3 -0.4 0.5"/>
    <limit lower="-0.1" upper="0.2" effort="200" velocity="0.5"/></joint>
  <link name="l4"><inertial><mass value="0.6"/><origin xyz="0 0 0.03"/>
    <inertia ixx="0.0008" ixy="0" ixz="0" iyy="0.0008" iyz="0" izz="0.0005"/></inertial></link>
  <joint name="j4" type="continuous"><parent link="l3"/><child link="l4"/>
    <origin xyz="0 0 0.15" rpy="-1.2 0.1 2.0"/><axis xyz="1 0 0"/></joint>
  <link name="finger"><inertial><mass value="0.2"/><origin xyz="0.01 0 0.05"/>
    <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0001" iyz="0" izz="0.00005"/></inertial></link>
  <joint name="finger_joint" type="prismatic"><parent link="l4"/><child link="finger"/>
    <origin xyz="0 0.02 0.06"/><axis xyz="0 1 0"/>
    <limit lower="0" upper="0.04" effort="20" velocity="0.2"/></joint>
  <link name="tool0"/>
  <joint name="tool_fix" type="fixed"><parent link="l4"/><child link="tool0"/>
    <origin xyz="0 0 0.12" rpy="3.14159 0 0"/></joint>
</robot>
"""


def _read(text: str = FEATURES, **kw):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RobotFileWarning)
        return parse_urdf(text, source="features.urdf", **kw)


def _pinocchio(text: str, labels: list[str]):
    full = pin.buildModelFromXML(text)
    lock = [i for i in range(1, full.njoints) if full.names[i] not in labels]
    model = pin.buildReducedModel(full, lock, pin.neutral(full)) if lock else full
    model.gravity.linear[:] = [0.0, 0.0, -9.81]
    return model, model.createData()


@pytest.mark.parametrize("tip", [None, "tool0", "l3"])
def test_every_feature_gives_pinocchios_dynamics_and_frames(tip):
    robot = _read(tip=tip)
    labels = [j.label for j in robot.joints]
    assert labels == ["j1", "j2", "j3", "j4", "finger_joint"][: robot.dof]
    assert robot.dof == {None: 5, "tool0": 4, "l3": 3}[tip]  # None: the finger ends the chain
    model, data = _pinocchio(FEATURES, labels)
    # Pinocchio's rnea has no joint friction: compare the rigid bodies (friction: see below)
    rigid = replace(robot, links=tuple(
        replace(link, joint=replace(link.joint, viscous=0, coulomb=0)) for link in robot.links
    ))  # fmt: skip
    chain = Chain.from_robot(rigid)
    rng = np.random.default_rng(7)
    for _ in range(5):
        q, qd, qdd = (rng.uniform(-1.5, 1.5, robot.dof) for _ in range(3))
        pq, pv, pa, order = pinocchio_state(model, labels, q, qd, qdd)
        m = pin.crba(model, data, pq)
        m = (np.triu(m) + np.triu(m, 1).T)[np.ix_(order, order)]
        np.testing.assert_allclose(chain.mass_matrix(q), m, rtol=0, atol=TOL * np.abs(m).max())
        tau = pin.rnea(model, data, pq, pv, pa)[order]
        tau_ours = chain.inverse_dynamics(q, qd, qdd)
        np.testing.assert_allclose(tau_ours, tau, rtol=0, atol=TOL * np.abs(tau).max())
        pin.framesForwardKinematics(model, data, pq)
        subs = dict(zip(robot.q, q, strict=True))
        for link, frame in zip(robot.links, frames(robot, compact=False), strict=True):
            ours = np.array(frame.subs(subs).evalf(), dtype=float)
            theirs = data.oMf[model.getFrameId(link.name, pin.FrameType.BODY)].homogeneous
            np.testing.assert_allclose(ours, theirs, rtol=0, atol=TOL)


def test_what_each_element_becomes():
    robot = _read(tip="tool0")
    one, two, three, four = robot.links
    assert [link.name for link in robot.links] == ["l1", "l2", "l3", "l4"]
    assert [j.kind for j in robot.joints] == ["revolute", "revolute", "prismatic", "revolute"]
    # the base link's fixed joint starts the first transform; axis 0 0 -1 is Rz(-q1)
    assert [str(f) for f in one.transform] == ["Tx(0.1)", "Tz(0.05)", "Rz(0.3)", "Tz(0.2)",
                                              "Rz(-q1)"]  # fmt: skip
    assert one.joint.sign == -1 and one.joint.direction == ()
    # a general axis is spelled by five factors and remembered as written
    assert two.joint.direction == (0, sp.Rational(3, 5), sp.Rational(4, 5))
    assert three.joint.direction == (sp.Rational(3, 10), sp.Rational(-2, 5), sp.Rational(1, 2))
    # numbers are the decimals written; a rotated <inertial> is kept as its axes (l3 unmerged)
    assert one.joint.viscous == sp.Rational(1, 2) and one.joint.coulomb == sp.Rational(5, 4)
    assert one.limits.lower == -2.9 and one.limits.force == 80.0
    assert two.limits.lower is None and two.limits.velocity is None  # all-zero placeholders
    assert four.limits.lower is None and four.limits.upper is None  # continuous
    assert three.mass == sp.Rational(13, 10) and three.inertia_frame == ()
    # l1 carries the bracket (merged); l4 carries the locked finger
    assert float(one.mass) == pytest.approx(3.9, abs=1e-15)
    assert float(four.mass) == pytest.approx(0.8, abs=1e-15)
    assert {f.name: f.parent for f in robot.frames} == {
        "base_link": 0, "bracket": 1, "finger": 4, "tool0": 4,
    }  # fmt: skip
    assert [str(f) for f in robot.tool_transform] == ["Tz(0.12)", "Rx(3.14159)"]
    assert robot.tool == (0, 0, sp.Rational(3, 25))


def test_an_unmerged_rotated_inertial_keeps_its_axes():
    robot = _read(tip="tool0")  # l2 carries nothing: j3 is on the chain
    l2 = robot.links[1]
    assert [str(f) for f in l2.inertia_frame] == ["Ry(0.4)"]
    assert l2.inertia == tuple(sp.Rational(v) for v in ("0.004", "0.03", "0.03", "0", "0", "0"))


def test_warnings_name_locked_joints_and_placeholder_limits():
    with pytest.warns(RobotFileWarning) as caught:
        parse_urdf(FEATURES, source="features.urdf", tip="tool0")
    messages = [str(w.message) for w in caught]
    assert any("finger_joint" in m and "locked at 0" in m for m in messages), messages
    assert any("placeholder" in m or "no limit" in m for m in messages), messages
    assert all(m.startswith("features.urdf: ") for m in messages)


def test_branching_tree_lists_the_tips():
    branched = FEATURES.replace(
        "</robot>",
        '<link name="side"/><joint name="side_joint" type="revolute"><parent link="l1"/>'
        '<child link="side"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" '
        'velocity="1"/></joint></robot>',
    )
    with pytest.raises(RobotFileError) as err:
        parse_urdf(branched, source="tree.urdf")
    message = str(err.value)
    assert message.startswith("tip: tree.urdf: the tree branches at link 'l1'")
    assert err.value.argument == "tip"
    for tip in ("side (2 joints)", "finger (5 joints)"):
        assert tip in message
    assert "\n" not in message


def _error(text: str, **kw) -> str:
    with pytest.raises(RobotFileError) as err, warnings.catch_warnings():
        warnings.simplefilter("ignore", RobotFileWarning)
        parse_urdf(text, source="bad.urdf", **kw)
    assert all("\n" not in m and m.startswith("bad.urdf: ") for m in err.value.messages)
    return str(err.value)


@pytest.mark.parametrize(
    ("change", "kw", "expected"),
    [
        (('<axis xyz="0 0 -1"/>', '<axis xyz="0 0 0"/>'), {}, "joint 'j1' <axis>: axis: needs"),
        (('type="continuous"', 'type="floating"'), {"tip": "tool0"}, "'j4' is of type 'floating'"),
        (('<axis xyz="1 0 0"/></joint>', '<axis xyz="1 0 0"/><mimic joint="j3"/></joint>'),
         {"tip": "tool0"}, "joint 'j4' mimics joint 'j3'"),
        (('<child link="l3"/>', '<child link="l2"/>'), {}, "already the child of joint 'j2'"),
        (('<child link="l3"/>', '<child link="l33"/>'), {}, "no link 'l33'"),
        (('xyz="0.4 0 0"', 'xyz="0.4 zero 0"'), {}, "'zero' is not a decimal number"),
        (('<mass value="1.3"/>', '<mass value="nan"/>'), {}, "link 'l3'"),
        (('lower="-0.1" upper="0.2"', 'lower="0.2" upper="-0.1"'), {}, "lower (0.2) must be below"),
        (('<mass value="2.1"/>', '<mass value="-2.1"/>'), {}, "<mass>: must not be negative"),
    ],
)  # fmt: skip
def test_refusals_are_one_line_each(change, kw, expected):
    old, new = change
    assert old in FEATURES
    message = _error(FEATURES.replace(old, new, 1), **kw)
    assert expected in message, message


def test_several_mistakes_are_reported_together():
    text = FEATURES.replace('xyz="0.4 0 0"', 'xyz="0.4 zero 0"').replace(
        '<mass value="1.3"/>', '<mass value="heavy"/>'
    )
    message = _error(text)
    assert "joint 'j3' <origin xyz>" in message and "link 'l3'" in message


def test_not_a_urdf_and_xacro_are_refused(tmp_path):
    assert "not valid XML" in _error("<robot><link name='a'></robot>")
    assert "not <robot>" in _error("<sdf version='1.6'/>")
    two_roots = _error("<robot name='x'><link name='a'/><link name='b'/></robot>")
    assert "a URDF tree has one root link; found a, b" in two_roots
    xacro = '<robot xmlns:xacro="http://www.ros.org/wiki/xacro"><xacro:macro name="m"/></robot>'
    assert "xacro" in _error(xacro)
    path = tmp_path / "arm.urdf.xacro"
    path.write_text(xacro)
    with pytest.raises(RobotFileError, match="xacro files are not read"):
        load_robot(path)


def test_base_and_tip_are_checked(tmp_path):
    assert "tip: bad.urdf: no link 'tol0' (did you mean 'tool0'?)" in _error(FEATURES, tip="tol0")
    assert "does not hang below" in _error(FEATURES, base="l3", tip="l1")
    robot = _read(base="l2", tip="tool0")
    assert [j.label for j in robot.joints] == ["j3", "j4"]
    path = tmp_path / "arm.toml"
    path.write_text('[[links]]\njoint = "q1"\ntransform = "Rz(q1)"\n')
    with pytest.raises(RobotFileError, match="tip: arm.toml is a robot file: only a URDF or MJCF"):
        load_robot(path, tip="x")


def test_a_loop_away_from_the_root_is_refused_not_followed():
    looped = FEATURES.replace(
        "</robot>",
        '<link name="c"/><link name="d"/>'
        '<joint name="jc" type="fixed"><parent link="c"/><child link="d"/></joint>'
        '<joint name="jd" type="fixed"><parent link="d"/><child link="c"/></joint></robot>',
    )
    message = _error(looped, tip="c")
    assert "links c, d do not hang below the root 'world'" in message
    assert "jc, jd form a closed loop" in message
    assert "no <link> elements" in _error("<robot name='empty'/>")


def test_a_huge_file_is_refused_before_it_is_parsed():
    """200 000 fixed links took 15 s and 0.9 GB to parse only to be refused: the count comes
    first (here the file is not even XML past its links: parsing would fail otherwise)."""
    text = b"<robot name='x'>" + b"<link name='a'/>" * 10_001 + b"<<<"
    with pytest.raises(RobotFileError, match="10,001 links and joints; robomodel reads at most"):
        parse_urdf(text)
