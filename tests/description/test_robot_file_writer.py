"""The robot-file writer: what it writes reads back as the same model, exactly.

Every round trip is read -> write -> read: the two robots' links, factors, masses, inertias,
joints, limits, frames and tool are compared with == on the exact sympy values (no
tolerance: the values are rationals and symbols), and writing the second robot gives the
identical text.
"""

from __future__ import annotations

import tomllib
import warnings
from decimal import Decimal
from pathlib import Path

import pytest
import sympy as sp
from hypothesis import given
from hypothesis import strategies as st
from robots import random_robot
from urdf_arms import ARMS, robots_folder

from robomodel.description.expressions import decimal_text, parse_expression
from robomodel.description.robot import DescriptionError, Elementary, Frame, Robot
from robomodel.description.robot_file import catalog_names, load_robot, parse_robot
from robomodel.description.robot_file_writer import (
    expression_text,
    robot_file_text,
    toml_string,
    toml_value,
    write_robot_file,
)

EXAMPLES = sorted((Path(__file__).parents[2] / "examples").glob("*.toml"))
assert EXAMPLES, "examples/*.toml not found"  # else the parametrized test checks nothing


def _read_text(text: str, source: str = "written.toml") -> Robot:
    return parse_robot(tomllib.loads(text), source=source)


def assert_same_robot(a: Robot, b: Robot) -> None:
    """Field by field, so that a failure names what differs."""
    assert (a.name, a.description) == (b.name, b.description)
    assert a.gravity == b.gravity
    assert a.tool == b.tool
    assert a.tool_transform == b.tool_transform
    assert a.frames == b.frames
    assert dict(a.parameters) == dict(b.parameters)
    assert len(a.links) == len(b.links)
    for k, (la, lb) in enumerate(zip(a.links, b.links, strict=True), start=1):
        assert la.name == lb.name, k
        assert la.transform == lb.transform, (k, la.transform, lb.transform)
        assert la.joint == lb.joint, (k, la.joint, lb.joint)
        assert la.mass == lb.mass, k
        assert la.com == lb.com, k
        assert la.inertia == lb.inertia, k
        assert la.inertia_frame == lb.inertia_frame, k
        assert la.limits == lb.limits, k
    assert a.links == b.links  # and nothing the fields above left out


def round_trip(robot: Robot) -> tuple[Robot, str]:
    """Write, read back, check the model and that writing again gives the same text."""
    text = robot_file_text(robot, header="round trip\nof a test")
    back = _read_text(text)
    assert robot_file_text(back, header="round trip\nof a test") == text
    return back, text


def test_mp5_round_trip_keeps_its_parameters():
    robot = load_robot("mp5")
    back, text = round_trip(robot)
    assert_same_robot(robot, back)
    assert 'mass = "m1"' in text and "[parameters]" in text and "a1 = 0.3" in text
    assert 'transform = "Rz(q1) Tz(a1) Rx(-pi/2)"' in text


def test_symbolic_parameters_are_written_symbolic():
    robot = load_robot("mp5", symbolic=["a2", "m5"])
    back, text = round_trip(robot)
    assert_same_robot(robot, back)
    assert 'a2 = "symbolic"' in text and back.parameters["m5"] is None


@pytest.mark.parametrize("name", catalog_names())
def test_catalog_round_trip(name):
    robot = load_robot(name)
    assert_same_robot(robot, round_trip(robot)[0])


@pytest.mark.parametrize("path", EXAMPLES, ids=lambda p: p.stem)
def test_example_round_trip(path):
    robot = load_robot(path)
    back, text = round_trip(robot)
    assert_same_robot(robot, back)
    numbers = [f.value for link in robot.links for f in link.transform if f.value.is_Rational]
    for number in numbers:  # the files' decimals (1.57079632679), as written
        assert f"({decimal_text(number)})" in text


@pytest.mark.parametrize("seed", range(12))
@pytest.mark.parametrize("digits", [3, None])
def test_random_robot_round_trip(seed, digits):
    # digits=None: every number a 17-digit float repr, the hardest decimals to keep
    robot = random_robot(seed, digits=digits)
    assert_same_robot(robot, round_trip(robot)[0])


@pytest.mark.parametrize("arm", list(ARMS))
def test_urdf_arm_round_trip(arm):
    path, tip = ARMS[arm]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # locked fingers, placeholder limits: said elsewhere
        robot = load_robot(robots_folder() / path, tip=tip)
        back, _ = round_trip(robot)
    assert_same_robot(robot, back)


def test_ur5_file_reads_as_written(tmp_path):
    robot = load_robot(robots_folder() / "ur_description/urdf/ur5_robot.urdf")
    out = write_robot_file(robot, tmp_path / "ur5.toml", header="UR5 from example-robot-data")
    text = out.read_text(encoding="utf-8")
    assert text.startswith("# UR5 from example-robot-data\n")
    assert 'transform = "Tz(0.089159) Rz(q1)"' in text
    assert 'joint_name = "shoulder_pan_joint"' in text
    assert "limits = {lower = -6.28318530718, upper = 6.28318530718, velocity = 3.15" in text
    assert_same_robot(robot, load_robot(out))


def test_panda_hand_keeps_friction_and_tool():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        robot = load_robot(robots_folder() / "panda_description/urdf/panda.urdf", tip="panda_hand")
    back, text = round_trip(robot)
    assert_same_robot(robot, back)
    assert "friction = {viscous = 0.003, coulomb = 0}" in text
    assert 'transform = "Tz(0.107) Rz(-0.7853981633974483)"' in text
    assert back.joints[0].viscous == sp.Rational(3, 1000)


def test_frame_without_factors_reads_back_without_factors():
    # UR5's base_link frame is the base frame itself: Frame('base_link', 0, ()), written
    # without a transform
    robot = load_robot(robots_folder() / "ur_description/urdf/ur5_robot.urdf")
    assert robot.frames[0].transform == ()
    assert _read_text(robot_file_text(robot)).frames[0].transform == ()


GENERAL = r"""
name = "odd \"arm\" \\ v2"
description = "every field a robot file has\nsecond line"
gravity = [0.0, "-9.81*sqrt(2)/2", "-9.81*sqrt(2)/2"]

[parameters]
l1 = 0.45
l2 = "l1/3"
"α1" = "acos(4/5)"
m2 = "symbolic"
tiny = 6.12323e-17

[[links]]
name = "up \"per\""
joint = "q1"
joint_name = "shoulder \\ joint"
transform = "Tz(l1) Ru(q1 + pi/4) Tx(0.1)"
axis = [0, 0.6, 0.8]
mass = 2.5
com = [0.1, "tiny", "-l1/2"]
inertia = [0.05, 0.04, 0.03, 0.001, -0.002, 0.0]
inertia_frame = "Rz(α1) Rx(-1.57079632679)"
limits = {lower = -2.5, upper = 2.5}
friction = {viscous = 0.5, coulomb = "1/3"}
armature = 0.00012
gear_ratio = 100

[[links]]
name = "slide"
joint = "q2"
transform = "Tu(0.25) Tu(0.5 - q2) Rx(pi/2)"
axis = [1, 0, 1]
mass = "m2"
com = [0, 0, 0]
inertia = ["m2*l2^2/12", "m2*l2^2/12", 0, 0, 0, 0]
limits = {velocity = 0.5, force = 200.0}
friction = {coulomb = 2.0}

[[links]]
name = "wrist"
joint = "theta"
dh = {theta = "theta", d = "l2", alpha = "-pi/2"}
mass = 0.75
armature = 0.01

[tool]
transform = "Tz(0.12) Ry(pi/2) Rz(atan2(3, 4))"

[[frames]]
name = "camera \"left\""
link = "up \"per\""
transform = "Tx(0.05) Rz(-pi/3)"

[[frames]]
name = "mount"
link = "base"
transform = "Rz(1.5e-7)"

[[frames]]
name = "flange"
link = "wrist"
"""


def test_general_robot_round_trip(tmp_path):
    source = tmp_path / "general.toml"
    source.write_text(GENERAL, encoding="utf-8")
    robot = load_robot(source, symbolic=["m2"])
    assert robot.links[0].joint.direction and robot.links[1].joint.direction == (1, 0, 1)
    back, text = round_trip(robot)
    assert_same_robot(robot, back)
    assert 'transform = "Tz(l1) Ru(q1 + pi/4) Tx(0.1)"' in text
    assert "axis = [0, 0.6, 0.8]" in text
    # only the joint's own Tu collapses back; the constant one stays spelled out
    assert 'transform = "Rz(0) Ry(pi/4) Tz(0.25) Ry(-pi/4) Rz(0) Tu(0.5 - q2) Rx(pi/2)"' in text
    assert "armature = 0.00012" in text and "gear_ratio = 100" in text
    assert 'inertia_frame = "Rz(α1) Rx(-1.57079632679)"' in text
    assert '"α1" = "acos(0.8)"' in text and "tiny = 6.12323e-17" in text
    assert 'link = "base"' in text and 'transform = "Rz(1.5e-7)"' in text
    assert "limits = {velocity = 0.5, force = 200.0}" in text
    assert "friction = {viscous = 0, coulomb = 2}" in text
    file = write_robot_file(back, tmp_path / "again.toml")
    assert file.read_text(encoding="utf-8") == robot_file_text(back)


def test_awkward_names_are_valid_toml():
    robot = load_robot("pendulum2")
    odd = 'a "quoted" \\ name\twith\ncontrol \x07 chars \x7f and ü'
    robot = Robot(**{**robot.__dict__, "name": odd, "description": odd})
    text = robot_file_text(robot, header=f"header with {odd}\n\nafter a blank line")
    data = tomllib.loads(text)
    assert data["name"] == odd and data["description"] == odd
    assert _read_text(text).name == odd


def test_unwritable_values_name_link_and_field():
    robot = load_robot("pendulum2").with_symbolic_inertia()
    # m1 is a parameter of pendulum2, but with_symbolic_inertia's m1 is another (positive)
    # symbol: written as "m1" it would read back as the parameter, a different model
    with pytest.raises(DescriptionError, match=r"link 1 'upper', field 'mass': 'm1' is a symbol"):
        robot_file_text(robot)
    robot = random_robot(1).with_symbolic_inertia()  # no parameters at all
    with pytest.raises(DescriptionError, match=r"link 1 'link1', field 'mass': 'm1' is neither"):
        robot_file_text(robot)
    robot = load_robot("pendulum2")
    link = robot.links[1]
    cot = type(link)(**{**link.__dict__, "mass": sp.cot(sp.Rational(1, 2))})
    with pytest.raises(DescriptionError, match=r"link 2 'lower', field 'mass': no robot-file"):
        robot_file_text(Robot(**{**robot.__dict__, "links": (robot.links[0], cot)}))


def test_frame_on_a_link_called_base_is_refused():
    robot = load_robot("pendulum2")
    first = type(robot.links[0])(**{**robot.links[0].__dict__, "name": "base"})
    frames = (Frame("probe", 1, (Elementary("T", "x", sp.Integer(1)),)),)
    robot = Robot(**{**robot.__dict__, "links": (first, robot.links[1]), "frames": frames})
    with pytest.raises(DescriptionError, match="frame 1 'probe': its link 1 is called 'base'"):
        robot_file_text(robot)


@pytest.mark.parametrize(
    ("value", "text"),
    [
        (sp.Rational(89159, 1000000), "0.089159"),
        (sp.Rational("1.57079632679"), "1.57079632679"),
        (sp.Rational("6.12323e-17"), "6.12323e-17"),
        (sp.Rational(-123, 1000000), "-0.000123"),
        (sp.Rational(1, 3), "1/3"),
        (sp.Rational(1, 2**70), f"1/{2**70}"),  # terminates, but no float keeps it
        (sp.pi / 2, "pi/2"),
        (-3 * sp.pi / 4, "-3*pi/4"),
        (sp.sqrt(2) / 2, "sqrt(2)/2"),
        (sp.acos(sp.Rational(4, 5)), "acos(0.8)"),
        (sp.E, "exp(1)"),
        (sp.Integer(10) ** 30, str(10**30)),
    ],
)
def test_expression_text(value, text):
    assert expression_text(value) == text
    assert parse_expression(text, {}) == value


SAMPLES = [
    "m1*i^2/2", "m5*0.005", "a2 + 0.05", "3*pi/4 - q1", "pi - q2", "-q3 + 0.1", "x^(3/2)",
    "2^x^y", "(x^y)^z", "(-2)^x", "-x^2", "1/(x*y)", "x/(y + 1)", "1/sqrt(x)", "abs(x - y)",
    "sign(x)*exp(x)", "log(x)/log(2)", "atan2(y, x) + asin(0.25)", "sinh(x)*cosh(y)*tanh(z)",
    "sin(x)^2 + cos(x)^2*tan(y)", "6.12323e-17*x", "x*1.5e-30 + y*1e20", "(x + y)*(x - y)/7",
    "0.089159*x*y/z", "sqrt(x^2 + y^2)", "-(x + 1)/3", "exp(-x/2)", "x^-2",
]  # fmt: skip


@pytest.mark.parametrize("source", SAMPLES)
def test_expressions_read_back_identically(source):
    names = {n: sp.Symbol(n, real=True) for n in ("x", "y", "z", "i", "m1", "m5", "a2")}
    names |= {n: sp.Symbol(n, real=True) for n in ("q1", "q2", "q3")}
    value = parse_expression(source, names)
    text = expression_text(value)
    assert parse_expression(text, names) == value, text


@st.composite
def decimal_strings(draw) -> str:
    """Decimals as files and URDFs write them: "-0.000123", "1.57079632679", "6.12323e-17"."""
    digits = draw(st.integers(1, 17))
    mantissa = draw(st.integers(0, 10**digits - 1))
    scale = draw(st.integers(-20, 25))
    sign = draw(st.sampled_from(["", "-"]))
    if draw(st.booleans()):
        return f"{sign}{format(Decimal(mantissa).scaleb(-scale), 'f')}"
    return f"{sign}{mantissa}e{-scale}"


@given(decimal_strings())
def test_decimal_printer_round_trips_exactly(text):
    value = sp.Rational(text)
    written = expression_text(value)
    assert parse_expression(written, {}) == value
    as_toml = tomllib.loads(f"v = {toml_value(value)}")["v"]
    assert parse_expression(as_toml, {}) == value
    significant = len(text.split("e")[0].strip("-").replace(".", "").strip("0"))
    if significant <= 15:  # every such decimal survives a float: written as one, not p/q
        assert decimal_text(value) is not None and "/" not in written
        assert float(written) == float(text)
        if value.q != 1:  # and no longer than Python's shortest repr of the float
            assert len(written) <= len(repr(float(text))), (written, repr(float(text)))


def test_toml_string_escapes():
    for text in ["plain", 'a "q"', "back\\slash", "tab\tnew\nline", "\x00\x1f\x7f", "ü→"]:
        assert tomllib.loads(f"k = {toml_string(text)}")["k"] == text
