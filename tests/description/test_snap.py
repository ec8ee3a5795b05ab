"""Snapping decimal right angles to exact multiples of π/2: what is changed, what is left,
and that the model moves only by the snapping error."""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp
from urdf_arms import urdf_path

from robomodel.description.snap import right_angle_hint, snapped_right_angles
from robomodel.description.transforms import DescriptionError
from robomodel.description.urdf import parse_urdf, read_urdf
from robomodel.numeric.newton_euler_numeric import Chain
from robomodel.symbolic.form_choice import choose_form

MASS = '<inertial><mass value="1"/><inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/>'


def _arm(rpy: str, second: str = "0 0 0", axis: str = "0 0 1") -> str:
    return f"""<robot name="arm"><link name="base"/>
      <link name="a">{MASS}</inertial></link><link name="b">{MASS}</inertial></link>
      <joint name="j1" type="continuous"><parent link="base"/><child link="a"/>
        <origin xyz="0 0 0.1" rpy="{rpy}"/><axis xyz="0 0 1"/></joint>
      <joint name="j2" type="continuous"><parent link="a"/><child link="b"/>
        <origin xyz="0.5 0 0" rpy="{second}"/><axis xyz="{axis}"/></joint></robot>"""


def _texts(robot) -> list[list[str]]:
    return [[str(f) for f in link.transform] for link in robot.links]


def test_decimal_quarter_turns_become_exact_and_the_change_is_reported():
    robot = parse_urdf(_arm("1.570796325 0 -3.14159265359"))
    assert len(snapped_right_angles(robot, 1e-9)[1]) == 1  # 1.570796325 is 1.8e-9 from π/2
    snapped, changes = snapped_right_angles(robot, 1e-8)
    assert _texts(snapped)[0] == ["Tz(0.1)", "Rz(-pi)", "Rx(pi/2)", "Rz(q1)"]
    assert [(c.where, str(c.before), str(c.after)) for c in changes] == [
        ("link 1 (a)", "Rz(-3.14159265359)", "Rz(-pi)"),
        ("link 1 (a)", "Rx(1.570796325)", "Rx(pi/2)"),
    ]
    assert changes[1].change == pytest.approx(1.7948966e-09, rel=1e-6)
    assert snapped.links[0].joint.position == 3


def test_an_angle_farther_than_the_tolerance_is_kept_as_written():
    robot = parse_urdf(_arm("1.5707963 0 0"))  # 2.7e-8 rad from π/2
    assert snapped_right_angles(robot, 1e-9) == (robot, [])
    snapped, changes = snapped_right_angles(robot, 1e-6)
    assert "Rx(pi/2)" in _texts(snapped)[0] and len(changes) == 1
    assert changes[0].change == pytest.approx(float(sp.pi / 2) - 1.5707963, rel=1e-9)


def test_an_angle_that_snaps_to_zero_is_dropped_and_the_joint_position_follows():
    robot = parse_urdf(_arm("1e-12 0 0"))
    snapped, changes = snapped_right_angles(robot, 1e-9)
    assert _texts(snapped)[0] == ["Tz(0.1)", "Rz(q1)"]
    assert snapped.links[0].joint.position == 1 and len(changes) == 1
    assert str(snapped.links[0].transform[snapped.links[0].joint.position]) == "Rz(q1)"


def test_a_general_axis_is_left_alone_and_exact_angles_are_not_reported():
    # j2 turns about (0, 0.6, 0.8): its five factors hold acos(0.8), not a right angle
    robot = parse_urdf(_arm("0 0 1.5707963267949", second="0 0 0", axis="0 0.6 0.8"))
    snapped, changes = snapped_right_angles(robot, 1e-9)
    assert _texts(snapped)[1] == _texts(robot)[1]
    assert [c.where for c in changes] == ["link 1 (a)"]
    again, none = snapped_right_angles(snapped, 1e-9)
    assert none == [] and again is snapped


@pytest.mark.parametrize("tolerance", [0, -1e-9, 1.0, float("nan"), "x"])
def test_a_tolerance_outside_zero_to_a_quarter_of_pi_is_refused(tolerance):
    with pytest.raises(DescriptionError, match="tolerance"):
        snapped_right_angles(parse_urdf(_arm("0 0 0")), tolerance)


def test_the_hint_names_the_angle_only_where_snapping_makes_every_rotation_exact():
    assert right_angle_hint(parse_urdf(_arm("1.57079632679 0 0"))) == (
        "1.57079632679 in link 1 is 4.9e-12 rad from π/2, and robomodel import "
        "--snap-angles writes it as pi/2"
    )
    assert right_angle_hint(parse_urdf(_arm("1.570796325 0 0"))).endswith(
        "1.8e-09 rad from π/2, and robomodel import --snap-angles 1e-08 writes it as pi/2"
    )
    # another rotation of 0.3 rad stays inexact after snapping: no hint
    assert right_angle_hint(parse_urdf(_arm("1.57079632679 0 0", second="0.3 0 0"))) == ""
    assert right_angle_hint(parse_urdf(_arm("1.5707 0 0"))) == ""  # 1e-4 away: a real angle
    reason = choose_form(parse_urdf(_arm("1.57079632679 0 0"))).reason
    assert "not an exact multiple of π/2" in reason and "--snap-angles" in reason


def test_ur5_snapped_takes_the_canonical_form_and_keeps_its_dynamics():
    robot = read_urdf(urdf_path("ur5"))
    assert choose_form(robot).simplify == "none"
    snapped, changes = snapped_right_angles(robot, 1e-9)
    # exact right angles: no decimal keeps it general, but its canonical M would expand to
    # 1 556 monomials (3.5 min to derive): the bound keeps it general, without tiny terms
    after = choose_form(snapped)
    assert after.simplify == "none" and "monomials" in after.reason, after.reason
    assert {c.where for c in changes} == {
        "link 2 (upper_arm_link)",
        "link 4 (wrist_1_link)",
        "frame base",
        "frame ee_link",
        "frame tool0",
    }
    largest = max(c.change for c in changes)
    assert 1e-13 < largest < 1e-11  # 1.57079632679 is 4.9e-12 rad from π/2
    before, after = Chain.from_robot(robot), Chain.from_robot(snapped)
    rng = np.random.default_rng(5)
    for _ in range(5):
        q, qd = rng.uniform(-np.pi, np.pi, 6), rng.uniform(-2, 2, 6)
        m0, m1 = before.mass_matrix(q), after.mass_matrix(q)
        h0, h1 = before.bias(q, qd), after.bias(q, qd)
        # the geometry moved by ≤ 5e-12 rad: M and h move by about that, relative
        np.testing.assert_allclose(m1, m0, rtol=0, atol=1e-9 * np.abs(m0).max())
        np.testing.assert_allclose(h1, h0, rtol=0, atol=1e-9 * np.abs(h0).max())
