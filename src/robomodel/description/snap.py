"""Right angles written as decimals, made exact: ``1.57079632679`` as ``pi/2``.

URDF files write a quarter turn as a decimal (``rpy="0 1.570796325 0"``), which robomodel
keeps as the exact rational it is (:func:`~robomodel.description.expressions.exact`): the
model then cannot take the canonical form, and terms such as ``1.01e-24*sin(q2)`` appear in
its equations. :func:`snapped_right_angles` writes every constant rotation angle within a
tolerance of a multiple of π/2 as that exact multiple; it is opt-in (``robomodel import
--snap-angles``), since it changes the geometry by up to the tolerance.

Examples
--------
>>> from robomodel.description.urdf import parse_urdf
>>> robot = parse_urdf('''<robot name="arm"><link name="base"/><link name="upper">
...   <inertial><mass value="1"/><inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/>
...   </inertial></link>
...   <joint name="shoulder" type="continuous"><parent link="base"/><child link="upper"/>
...     <origin rpy="0 1.57079632679 0"/><axis xyz="0 0 1"/></joint></robot>''')
>>> snapped, changes = snapped_right_angles(robot, 1e-9)
>>> [str(f) for f in snapped.links[0].transform]
['Ry(pi/2)', 'Rz(q1)']
>>> print(changes[0])
link 1 (upper): Ry(1.57079632679) -> Ry(pi/2), 4.9e-12 rad
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import sympy as sp

from robomodel.description.expressions import readable_text
from robomodel.description.robot import Link, Robot
from robomodel.description.transforms import DescriptionError, Elementary

__all__ = ["DEFAULT_TOLERANCE", "SnappedAngle", "snapped_right_angles", "right_angle_hint"]

DEFAULT_TOLERANCE = 1e-9
"""rad: ``robomodel import --snap-angles``'s tolerance when none is given. URDF files write a
quarter turn to 7-12 digits: ``1.57079632679`` is 4.9e-12 rad from π/2, ``1.570796325``
1.8e-9, ``1.5708`` 3.7e-6 (those need a larger tolerance, given on purpose)."""


@dataclass(frozen=True)
class SnappedAngle:
    """One constant rotation angle moved onto a multiple of π/2.

    Attributes
    ----------
    where : str
        The place: ``"link 2 (upper_arm_link)"``, ``"link 2 (…) inertia frame"``, ``"frame
        base"``, ``"tool"``.
    before, after : Elementary
        The factor as it was and as it is written now (rad).
    change : float
        ``|after - before|`` of the angle, rad.
    """

    where: str
    before: Elementary
    after: Elementary
    change: float

    def __str__(self) -> str:
        return f"{self.where}: {self.before} -> {self.after}, {self.change:.2g} rad"


def snapped_right_angles(robot: Robot, tolerance: float) -> tuple[Robot, list[SnappedAngle]]:
    """``robot`` with every constant rotation angle within ``tolerance`` of a multiple of π/2
    written as that exact multiple, and the changes made.

    The angles are those of the rotation factors of the links' transforms (the constant part
    of a joint's own factor too: its offset), of their inertia frames, of the named frames
    and of the tool frame. An angle that is already an exact multiple, that holds a
    parameter, or that is farther than ``tolerance`` is left as it is; a constant factor that
    becomes ``0`` is dropped. The factors that spell a joint's general axis (``Ru``) are
    left alone.

    Parameters
    ----------
    robot
        The description.
    tolerance
        The largest change of an angle, rad; ``0 < tolerance < π/4``.

    Returns
    -------
    Robot
        The description with those angles exact (the same object where nothing changed).
    list of SnappedAngle
        One entry per factor changed, in the order of the description.

    Raises
    ------
    DescriptionError
        For a ``tolerance`` that is not a number in ``(0, π/4)``.
    """
    tolerance = _checked(tolerance)
    changes: list[SnappedAngle] = []
    joint_symbols = {j.symbol for j in robot.joints}
    links = []
    for i, link in enumerate(robot.links, 1):
        where = f"link {i} ({link.name})"
        links.append(_snapped_link(link, where, tolerance, joint_symbols, changes))
        frame = _snapped_factors(link.inertia_frame, f"{where} inertia frame", tolerance, changes)
        links[-1] = replace(links[-1], inertia_frame=frame)
    frames = tuple(
        replace(f, transform=_snapped_factors(f.transform, f"frame {f.name}", tolerance, changes))
        for f in robot.frames
    )
    tool = _snapped_factors(robot.tool_transform, "tool", tolerance, changes)
    if not changes:
        return robot, []
    return replace(robot, links=tuple(links), frames=frames, tool_transform=tool), changes


def right_angle_hint(robot: Robot, tolerance: float = 1e-6) -> str:
    """Where a robot's links rotate by a decimal within ``tolerance`` of a multiple of π/2
    and by no other constant angle that is not exact: one phrase naming the angle farthest
    from its multiple and the way to write it exactly; ``""`` otherwise.

    Examples
    --------
    >>> from robomodel.description.urdf import parse_urdf
    >>> robot = parse_urdf('''<robot name="arm"><link name="base"/><link name="upper">
    ...   <inertial><mass value="1"/><inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/>
    ...   </inertial></link>
    ...   <joint name="shoulder" type="continuous"><parent link="base"/><child link="upper"/>
    ...     <origin rpy="0 1.57079632679 0"/><axis xyz="0 0 1"/></joint></robot>''')
    >>> head, tail = right_angle_hint(robot).split(", ")
    >>> head
    '1.57079632679 in link 1 is 4.9e-12 rad from π/2'
    >>> tail
    'and robomodel import --snap-angles writes it as pi/2'
    """
    r = robot.resolved()
    snapped, changes = snapped_right_angles(r, tolerance)
    on_links = [c for c in changes if c.where.startswith("link ") and "inertia" not in c.where]
    if not on_links or not all(_exact_turns(link) for link in snapped.links):
        return ""
    worst = max(on_links, key=lambda c: c.change)
    where = worst.where.split(" (")[0]
    angle = readable_text(_constant(worst.before.value, {j.symbol for j in r.joints}))
    target = readable_text(_constant(worst.after.value, {j.symbol for j in r.joints}))
    quarter = target.replace("pi", "π")
    option = "--snap-angles"  # its default tolerance, 1e-9 rad, or the power of ten it needs
    if worst.change > DEFAULT_TOLERANCE:
        option += f" 1e{math.ceil(math.log10(max(c.change for c in on_links))):03d}"
    return (
        f"{angle} in {where} is {worst.change:.2g} rad from {quarter}, and robomodel import "
        f"{option} writes it as {target}"
    )


def _checked(tolerance: float) -> float:
    try:
        value = float(tolerance)
    except (TypeError, ValueError):
        raise DescriptionError(f"tolerance: expected a number of rad, got {tolerance!r}") from None
    if not 0 < value < math.pi / 4:
        raise DescriptionError(f"tolerance: must lie in (0, π/4) rad, got {value!r}")
    return value


def _constant(value: sp.Expr, joint_symbols: set[sp.Symbol]) -> sp.Expr:
    """The part of a factor's value that holds no joint variable."""
    value = sp.sympify(value)
    return value.xreplace({q: sp.Integer(0) for q in joint_symbols & value.free_symbols})


def _snap(value: sp.Expr, joint_symbols: set[sp.Symbol], tolerance: float):
    """``(new value, change in rad)`` where ``value``'s constant part is a number within
    ``tolerance`` of a multiple of π/2 and not that multiple already; ``None`` otherwise."""
    value = sp.sympify(value)
    const = _constant(value, joint_symbols)
    if const.free_symbols or not const.is_number:
        return None
    angle = float(const)
    k = round(angle / (math.pi / 2))
    target = k * sp.pi / 2
    if (const / (sp.pi / 2)).is_Integer:  # exact already (decided as choose_form decides)
        return None
    change = abs(float(sp.N(const - target, 30)))
    if change > tolerance:
        return None
    return sp.expand(value - const) + target, change


def _snapped_factors(factors, where: str, tolerance: float, changes: list) -> tuple:
    out = []
    for f in factors:
        snapped = _snap(f.value, set(), tolerance) if f.kind == "R" else None
        if snapped is None:
            out.append(f)
            continue
        new = replace(f, value=snapped[0])
        changes.append(SnappedAngle(where, f, new, snapped[1]))
        if new.value != 0:
            out.append(new)
    return tuple(out)


def _snapped_link(link: Link, where: str, tolerance: float, joint_symbols, changes) -> Link:
    joint = link.joint
    spelled = range(joint.position - 2, joint.position + 3) if joint.direction else ()
    out: list[Elementary] = []
    position = joint.position
    for k, f in enumerate(link.transform):
        snapped = _snap(f.value, joint_symbols, tolerance) if f.kind == "R" else None
        if snapped is None or (k in spelled and k != joint.position):
            out.append(f)
            continue
        new = replace(f, value=snapped[0])
        changes.append(SnappedAngle(where, f, new, snapped[1]))
        if k == joint.position:
            joint = replace(joint, offset=_constant(new.value, joint_symbols))
        elif new.value == 0 and k not in spelled:
            position -= k < joint.position
            continue
        out.append(new)
    return replace(link, transform=tuple(out), joint=replace(joint, position=position))


def _exact_turns(link: Link) -> bool:
    """Whether every constant rotation of ``link``'s transform is an exact multiple of π/2
    (the first test of :func:`robomodel.symbolic.form_choice.choose_form`)."""
    symbols = {link.joint.symbol}
    for f in link.transform:
        if f.kind != "R":
            continue
        const = _constant(f.value, symbols)
        if const.free_symbols or not (const / (sp.pi / 2)).is_Integer:
            return False
    return True
