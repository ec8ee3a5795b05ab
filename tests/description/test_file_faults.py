"""Faults in robot files that passed silently or ended in a traceback (issue 25): numbers at
the limits of a double, bodies that are wrong before they are merged, numbers that are not
ASCII decimals, declared encodings. Each is refused in one line, or read right."""

from __future__ import annotations

import re
import warnings

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from repo_paths import EXAMPLES
from urdf_arms import urdf_path

from robomodel.description.robot_file import load_robot
from robomodel.description.urdf import parse_urdf, read_urdf
from robomodel.description.validation import LARGEST, SMALLEST, RobotFileError
from robomodel.numeric.newton_euler_numeric import Chain

ARM = """<?xml version="1.0"?>
<robot name="arm">
  <link name="base"><inertial><mass value="{m0}"/>
    <inertia ixx="{i0}" iyy="{i0}" izz="{i0}" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="l1"><inertial><mass value="{m1}"/><origin xyz="{c1} 0 0"/>
    <inertia ixx="{i1}" iyy="{i1}" izz="{i1}" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="l2"><inertial><mass value="{m2}"/><origin xyz="0.2 0 0"/>
    <inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="tool"><inertial><mass value="{m3}"/>
    <inertia ixx="{i3}" iyy="0.001" izz="0.001" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
    <origin xyz="0 0 {d1}"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="50" velocity="2"/>
    <dynamics damping="{damping}" friction="0.1"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/>
    <origin xyz="{a1} 0 0" rpy="{r1} 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-3" upper="3" effort="50" velocity="2"/></joint>
  <joint name="fix" type="fixed"><parent link="l2"/><child link="tool"/>
    <origin xyz="0.4 0 0"/></joint>
</robot>
"""
GOOD = dict(m0=5, i0=0.1, m1=2, c1=0.1, i1=0.02, m2=1.5, m3=0.5, i3=0.001, d1=0.3, a1=0.25,
            r1=0.1, damping=0.2)  # fmt: skip


def _arm(**change) -> str:
    return ARM.format(**(GOOD | change))


def test_the_template_arm_is_read():
    robot = parse_urdf(_arm(), source="arm.urdf")
    assert robot.dof == 2
    assert float(robot.links[1].mass) == pytest.approx(2.0)  # l2 and the merged tool


@pytest.mark.parametrize(
    "change, expected",
    [
        ({"m3": -0.5}, "link 'tool' <mass>: must not be negative"),  # merged into l2
        ({"i3": -0.5}, "link 'tool' <inertia>: not positive semi-definite"),
        ({"i0": -1}, "link 'base' <inertia>: not positive semi-definite"),  # never moves
        ({"m0": -5}, "link 'base' <mass>: must not be negative"),
        ({"m1": "1e308"}, "link 'l1' <mass>: too large (1e+308)"),
        ({"i1": "1e308"}, "<inertia ixx>: too large"),
        ({"d1": "1e308"}, "joint 'j1' <origin xyz>: too large"),
        ({"c1": "1e-300"}, "too small (1e-300)"),
        ({"a1": "1e-300"}, "joint 'j2' <origin xyz>: too small"),
        ({"damping": "1e300"}, "<dynamics damping>: too large"),
        ({"m1": "\u0661"}, "'\u0661' is not a decimal number"),  # Arabic-Indic one
        ({"m1": "1_000"}, "'1_000' is not a decimal number"),
        ({"m1": "inf"}, "'inf' is not a decimal number"),
        ({"a1": "0x10"}, "'0x10' is not a decimal number"),
    ],
    ids=lambda v: str(v)[:40],
)
def test_a_wrong_number_is_refused_in_one_line(change, expected):
    with pytest.raises(RobotFileError) as caught:
        parse_urdf(_arm(**change), source="arm.urdf")
    message = str(caught.value)
    assert "\n" not in message and message.startswith("arm.urdf: ")
    assert expected in message, message


def test_an_inertial_without_mass_is_refused_not_read_as_massless():
    text = _arm().replace('<mass value="2"/>', "")
    with pytest.raises(RobotFileError, match=r"link 'l1' <inertial>: needs <mass value"):
        parse_urdf(text, source="arm.urdf")


def test_a_merged_link_of_the_panda_is_checked_before_merging(tmp_path):
    # panda_hand hangs on panda_link8, fixed to panda_link7: a negative mass there was
    # added into link 7 and passed (link 7's total stayed positive)
    text = urdf_path("panda-hand").read_text(encoding="utf-8")
    hand = re.search(r'<link name="panda_hand">.*?<mass value="([^"]+)"', text, re.S)
    assert hand is not None
    start, end = hand.span(1)
    bad = tmp_path / "panda.urdf"
    bad.write_text(text[:start] + "-0.1" + text[end:], encoding="utf-8")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        with pytest.raises(RobotFileError, match="link 'panda_hand' <mass>: must not be negative"):
            read_urdf(bad, tip="panda_hand")


@pytest.mark.parametrize("encoding", ["iso-8859-1", "utf-16", "utf-8-sig"])
def test_a_declared_encoding_is_read(tmp_path, encoding):
    name = "bras_épaule"  # not ASCII: the encoding matters
    text = _arm().replace('name="arm"', f'name="{name}"')
    declared = "utf-16" if encoding == "utf-16" else encoding.removesuffix("-sig")
    text = text.replace('<?xml version="1.0"?>', f'<?xml version="1.0" encoding="{declared}"?>')
    path = tmp_path / "arm.urdf"
    path.write_bytes(text.encode(encoding))
    robot = read_urdf(path)
    reference = parse_urdf(_arm(), source="arm.urdf")
    assert robot.name == name
    chain, want = Chain.from_robot(robot), Chain.from_robot(reference)
    q = np.array([0.3, -0.4])
    np.testing.assert_array_equal(chain.mass_matrix(q), want.mass_matrix(q))


EXTREME = st.sampled_from(
    ["1e308", "-1e308", "1e300", "1e61", "-1e-61", "1e-300", "5e-324", "1e60", "1e-60"]
)
FIELDS = st.sampled_from(sorted(GOOD))


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(field=FIELDS, value=EXTREME)
def test_an_extreme_urdf_number_is_refused_or_gives_finite_dynamics(field, value):
    """Any numeric field at the edge of a double: one line, or M, h and g all finite."""
    text = _arm(**{field: value})
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            robot = parse_urdf(text, source="arm.urdf")
    except RobotFileError as exc:
        assert "\n" not in str(exc) and str(exc).startswith("arm.urdf: ")
        return
    assert SMALLEST <= abs(float(value)) <= LARGEST  # accepted only within the bounds
    chain = Chain.from_robot(robot)
    q, qd = np.array([0.3, -0.4]), np.array([1.0, -2.0])
    with np.errstate(all="raise"):  # no overflow, no invalid operation on the way either
        m, h = chain.mass_matrix(q), chain.bias(q, qd)
    assert np.all(np.isfinite(m)) and np.all(np.isfinite(h))


TOML_FIELDS = [
    ("gravity = [0, 0, -9.81]", "gravity = [0, 0, {v}]", "gravity"),
    ("mass = 3.7 ", "mass = {v} ", "field 'mass'"),
    ('transform = "Tz(0.089159) Rz(q1)"', 'transform = "Tz({v}) Rz(q1)"', "field 'transform'"),
]


@pytest.mark.parametrize("old, new, field", TOML_FIELDS, ids=[f[2] for f in TOML_FIELDS])
@pytest.mark.parametrize("value", ["1e308", "-1e300", "1e-300"])
def test_an_extreme_toml_number_is_refused_in_one_line(tmp_path, old, new, field, value):
    text = (EXAMPLES / "ur5.toml").read_text(encoding="utf-8")
    assert old in text
    path = tmp_path / "ur5.toml"
    path.write_text(text.replace(old, new.format(v=value), 1), encoding="utf-8")
    with pytest.raises(RobotFileError) as caught:
        load_robot(path)
    message = str(caught.value)
    assert "\n" not in message and field in message and message.startswith("ur5.toml: ")
    assert re.search(r"too (large|small)|must not be negative", message), message


def test_an_extreme_parameter_value_is_refused_in_one_line():
    with pytest.raises(RobotFileError, match=r"field 'transform': Tz: too large \(1e\+308\)"):
        load_robot("mp5", values={"a2": 1e308})


def test_an_unknown_tip_lists_the_links():
    with pytest.raises(RobotFileError) as caught:
        parse_urdf(_arm(), tip="gripper", source="arm.urdf")
    message = str(caught.value)
    assert "no link 'gripper'; its links: tool, base, l1, l2" in message, message
    assert caught.value.argument == "tip"


def test_a_urdf_beyond_the_stated_size_is_refused_in_one_line():
    from robomodel.description.urdf import MAX_ELEMENTS

    fixed = "".join(
        f'<link name="f{k}"/><joint name="fj{k}" type="fixed"><parent link="l2"/>'
        f'<child link="f{k}"/></joint>'
        for k in range(MAX_ELEMENTS // 2)
    )
    text = _arm().replace("</robot>", fixed + "</robot>")
    with pytest.raises(RobotFileError, match=r"links and joints; robomodel reads at most 10,000"):
        parse_urdf(text, source="arm.urdf")


def test_decimals_of_a_real_arm_print_as_written():
    # URDF decimals printed as 157079632679/100000000000 and 267/1000 (issue 24)
    from cli_runner import run_cli

    code, out, err = run_cli("derive", EXAMPLES / "ur5.toml")
    assert code == 0, err
    assert "Ry(1.57079632679)" in out and "Tz(0.089159)" in out
    assert "157079632679/100000000000" not in out and "89159/1000000" not in out
    robot = load_robot(EXAMPLES / "ur5.toml")
    text = " ".join(str(f) for f in robot.links[1].transform)
    assert text == "Ty(0.13585) Ry(1.57079632679) Ry(q2)"


def test_a_written_file_never_holds_a_number_the_reader_refuses(tmp_path):
    # an identified centre of mass of -3.8e-222 m was written as it was, and then refused
    from dataclasses import replace

    import sympy as sp

    from robomodel.description.robot_file_writer import write_robot_file

    robot = load_robot(EXAMPLES / "ur5.toml")
    tiny = sp.Rational("-3.79186064271e-222")
    first = replace(robot.links[0], com=(tiny, sp.Integer(0), sp.Integer(0)))
    robot = replace(robot, links=(first, *robot.links[1:]))
    path = write_robot_file(robot, tmp_path / "ur5.toml")
    again = load_robot(path)
    assert again.links[0].com[0] == 0
