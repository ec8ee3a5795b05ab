"""Writing MJCF: a robot description as a MuJoCo model file, its kinematics, inertias and
drives (no meshes, no geoms).

How a :class:`~robomodel.description.robot.Robot` maps onto MJCF:

- Link ``i`` is a ``<body>`` nested in link ``i-1``'s (link 1 in ``<worldbody>``). Its
  transition is ``A_{i-1,i} = B · J(sign·q + offset) · E``, with ``J`` the joint's own
  factor, ``B`` the factors before it and ``E`` those after it; since
  ``A = (B · J(offset) · E) · E⁻¹ J(sign·q) E``, the body's ``pos``/``quat`` is
  ``B · J(offset) · E`` (the offset folded in, so ``ref`` is 0 and MuJoCo's ``qpos0`` is
  robomodel's ``q = 0``), its joint's ``axis`` is ``sign · R_Eᵀ e_k`` and a hinge's ``pos``
  is ``-R_Eᵀ t_E``, the point of ``O_i`` on the axis. The body frame is then ``O_i`` at
  every ``q``: centres of mass and inertias are written as the robot has them.
- ``<inertial pos mass fullinertia>``: the centre of mass and the inertia about it in the
  axes of ``O_i`` (an ``inertia_frame`` turned into them). MuJoCo refuses a moving body
  whose mass or a principal moment is below 1e-15 (a point mass, a massless link); for such
  a robot ``<compiler boundmass boundinertia>`` raise them to 1e-14 (kg, kg·m²), with a
  :class:`~robomodel.description.validation.RobotFileWarning` naming the links. An inertia
  that breaks the triangle inequality, which MuJoCo refuses, is refused here.
- Joints are ``hinge`` or ``slide``. ``lower``/``upper`` are ``range`` with
  ``limited="true"`` (a one-sided range gets ``∓1e300`` for the missing bound), the rotor's
  ``armature·gear_ratio²`` is ``armature``, viscous friction ``damping``, Coulomb friction
  ``frictionloss`` (a constraint force in MuJoCo, not part of ``qfrc_passive``), a force
  limit ``actuatorfrcrange``. MJCF has no velocity limit: it is written as a comment. Each
  joint has a ``<motor>`` of ``gear="1"``: its ``ctrl`` is the joint's force ``Q``.
- ``<option gravity>`` is the robot's gravity in ``O_0``. Named frames and the tool frame
  are massless ``<site>`` elements (the tool's is ``tool`` unless a frame has that name).
- Names: bodies are the links' names, joints and motors the joints' labels, else their
  variables (each made unique; ``world`` is MuJoCo's); the model is the robot's name.
- Numbers are computed at 40 digits from the exact description and written as ``repr`` of
  the nearest float.

MuJoCo (``MjModel.from_xml_string``) loads the file with robomodel's mass matrix (rotors
included), bias, damping, ranges and frames (tests/description/test_mjcf_export.py).

Examples
--------
>>> from robomodel.description.robot_file import load_robot
>>> text = mjcf_text(load_robot("mp5"))
>>> print("\\n".join(line.strip() for line in text.splitlines() if "<joint" in line))
<joint name="q1" type="hinge" pos="0.0 0.3 0.0" axis="0.0 -1.0 0.0" />
<joint name="q2" type="hinge" axis="1.0 0.0 0.0" />
<joint name="q3" type="slide" axis="1.0 0.0 0.0" />
<joint name="q4" type="hinge" axis="1.0 0.0 0.0" />
<joint name="q5" type="hinge" axis="1.0 0.0 0.0" />
>>> mjcf_names(load_robot("mp5")).tool
'tool'
"""

from __future__ import annotations

import os
import warnings
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import mpmath
import numpy as np
import sympy as sp

from robomodel.core.files import atomic_write_text
from robomodel.core.version import __version__
from robomodel.description.robot import Elementary, Link, Robot, elementary_matrix
from robomodel.description.validation import RobotFileError, RobotFileWarning
from robomodel.description.xml_text import UniqueNames, comment_text, float_text

__all__ = ["mjcf_text", "write_mjcf", "mjcf_names", "MjcfNames"]

_DIGITS = 40  # working precision: each written number is the float nearest the exact value
_BOUND = 1e-14  # kg and kg·m²: MuJoCo's floor for a moving body's mass and moments (its own
# limit is 1e-15); M changes by at most this much, far below any real link's inertia
_FAR = 1e300  # the missing bound of a one-sided range: MJCF's range needs both

Matrix = mpmath.matrix


@dataclass(frozen=True)
class MjcfNames:
    """The MJCF names :func:`mjcf_text` gives.

    Attributes
    ----------
    bodies : tuple of str
        Link ``i``'s body, ``i = 1..n``; its frame is ``O_i``.
    joints : tuple of str
        Each link's joint (and its motor).
    sites : dict
        Named frame -> its site.
    tool : str
        The tool frame's site, on the last body.
    """

    bodies: tuple[str, ...]
    joints: tuple[str, ...]
    sites: dict[str, str]
    tool: str


def mjcf_text(robot: Robot) -> str:
    """The MJCF (MuJoCo XML) text of ``robot``: its links, joints, drives and frames.

    Parameters
    ----------
    robot
        A description whose parameters are all numeric (load it with ``values=``).

    Returns
    -------
    str
        A complete MJCF document (UTF-8 XML, ending in a newline).

    Raises
    ------
    RobotFileError
        One line naming the parameter that is still symbolic (``argument="values"``, the
        parameter as ``item``), the place that is (a symbolic mass), or the link whose
        inertia MuJoCo would refuse.

    Warns
    -----
    RobotFileWarning
        Where MuJoCo's floor of 1e-14 kg and kg·m² raises a link's mass or moments (a
        point mass, a massless link); the message names the links.
    """
    with mpmath.workdps(_DIGITS):
        return _Writer(robot).text()


def write_mjcf(robot: Robot, path: str | os.PathLike) -> Path:
    """Write :func:`mjcf_text` of ``robot`` to ``path`` (atomically: never half a file).

    Returns
    -------
    pathlib.Path
        The path written.

    Raises
    ------
    RobotFileError
        As :func:`mjcf_text`.
    """
    return atomic_write_text(path, mjcf_text(robot))


def mjcf_names(robot: Robot) -> MjcfNames:
    """The MJCF names of the robot's bodies, joints, frames and tool, as :func:`mjcf_text`
    writes them.

    Raises
    ------
    RobotFileError
        For a symbolic parameter, as :func:`mjcf_text`.
    """
    _refuse_symbolic(robot)
    r = robot.resolved()
    bodies, joints, sites = UniqueNames({"world"}), UniqueNames(), UniqueNames()
    frames = {f.name: sites(f.name) for f in r.frames}
    return MjcfNames(
        tuple(bodies(link.name) for link in r.links),
        tuple(joints(j.label or j.name) for j in r.joints),
        frames,
        sites("tool"),
    )


def _refuse_symbolic(robot: Robot) -> None:
    free = robot.symbolic_parameters
    if free:
        name = str(free[0])
        raise RobotFileError(
            f"{robot.source}: parameter '{name}' is symbolic: an MJCF file holds numbers; "
            f"give it a value (load_robot(..., values={{'{name}': ...}}))",
            argument="values",
            item=name,
        )


class _Writer:
    """One export: the numbers at 40 digits and the XML tree."""

    def __init__(self, robot: Robot) -> None:
        self.names = mjcf_names(robot)
        self.source = robot.source
        self.robot = robot.resolved()
        self.bounds: set[str] = set()  # the compiler's bounds needed, for links low_links
        self.low_links: list[str] = []

    # ---- numbers ---------------------------------------------------------------------------

    def _number(self, expr: sp.Expr, where: str) -> mpmath.mpf:
        value = sp.sympify(expr)
        if value.free_symbols:
            names = ", ".join(sorted(map(str, value.free_symbols)))
            raise RobotFileError(
                f"{self.source}: {where} is symbolic ({names}): an MJCF file holds numbers"
            )
        return mpmath.mpf(sp.N(value, _DIGITS))

    def _factor(self, f: Elementary, where: str) -> Matrix:
        # sympy's exact matrix first: cos(pi/2) is 0 and sin(acos(4/5)) is 3/5, exactly
        exact = elementary_matrix(f)
        return mpmath.matrix(
            [[self._number(exact[r, c], where) for c in range(4)] for r in range(4)]
        )

    def _product(self, factors, where: str) -> Matrix:
        out = mpmath.eye(4)
        for f in factors:
            out = out * self._factor(f, where)
        return out

    def _tool_matrix(self) -> Matrix:
        r = self.robot
        if r.tool_transform:
            return self._product(r.tool_transform, "tool.transform")
        out = mpmath.eye(4)
        for k, v in enumerate(r.tool):
            out[k, 3] = self._number(v, "tool.point")
        return out

    # ---- the document ----------------------------------------------------------------------

    def text(self) -> str:
        r, names = self.robot, self.names
        root = ET.Element("mujoco", model=r.name)
        root.append(ET.Comment(comment_text(self._header())))
        compiler = ET.SubElement(root, "compiler", angle="radian", autolimits="true")
        compiler.set("inertiafromgeom", "false")
        g = " ".join(float_text(self._number(v, "gravity")) for v in r.gravity)
        ET.SubElement(root, "option", gravity=g)
        parent = ET.SubElement(root, "worldbody")
        bodies = [parent]
        for i, link in enumerate(r.links, start=1):
            parent = self._body(parent, i, link)
            bodies.append(parent)
        for f in r.frames:
            m = self._product(f.transform, f"frame '{f.name}', transform")
            _placed(ET.SubElement(bodies[f.parent], "site", name=names.sites[f.name]), m)
        _placed(ET.SubElement(bodies[-1], "site", name=names.tool), self._tool_matrix())
        actuator = ET.SubElement(root, "actuator")
        for joint in names.joints:
            ET.SubElement(actuator, "motor", name=joint, joint=joint, gear="1")
        if self.low_links:
            for attribute in sorted(self.bounds):
                compiler.set(attribute, float_text(_BOUND))
            warnings.warn(
                f"{self.source}: MuJoCo refuses a moving body whose mass or a principal "
                f"moment of inertia is below 1e-15; raised to {_BOUND:g} kg and kg·m² "
                f"(compiler boundmass, boundinertia) for links {', '.join(self.low_links[:10])}",
                RobotFileWarning,
                stacklevel=3,
            )
        ET.indent(root, space="  ")
        return '<?xml version="1.0" encoding="utf-8"?>\n' + ET.tostring(root, "unicode") + "\n"

    def _header(self) -> str:
        return (
            f" {self.robot.name}, written by robomodel {__version__} from {self.source}: "
            "kinematics, inertias and drives (SI units, radians), no meshes or geoms. Each "
            "body's frame is the link's frame O_i; each motor's ctrl is its joint's force. "
        )

    def _body(self, parent: ET.Element, i: int, link: Link) -> ET.Element:
        j, names = link.joint, self.names
        where = f"link {i} '{link.name}', transform"
        at = j.position
        before = self._product(link.transform[:at], where)
        kind = "R" if j.kind == "revolute" else "T"
        offset = self._factor(Elementary(kind, j.axis, j.offset), f"link {i}, joint offset")
        after = self._product(link.transform[at + 1 :], where)
        body = ET.SubElement(parent, "body", name=names.bodies[i - 1])
        _placed(body, before * offset * after)
        self._inertial(body, i, link)
        lim, name = link.limits, names.joints[i - 1]
        if lim.velocity is not None:
            unit = "rad/s" if kind == "R" else "m/s"
            text = f" {name}: velocity limit {float_text(lim.velocity)} {unit}; MJCF has none "
            body.append(ET.Comment(comment_text(text)))
        joint = ET.SubElement(body, "joint", name=name, type="hinge" if kind == "R" else "slide")
        k = "xyz".index(j.axis)
        axis = [j.sign * after[k, c] for c in range(3)]  # sign · R_Eᵀ e_k: row k of R_E
        if kind == "R":
            point = [-sum(after[r, c] * after[r, 3] for r in range(3)) for c in range(3)]
            if any(float(v) != 0 for v in point):
                joint.set("pos", _vector(point))
        joint.set("axis", _vector(axis))
        if lim.lower is not None or lim.upper is not None:
            low = -_FAR if lim.lower is None else lim.lower
            high = _FAR if lim.upper is None else lim.upper
            joint.set("limited", "true")
            joint.set("range", f"{float_text(low)} {float_text(high)}")
        drive = f"link {i} '{link.name}', joint"
        for attribute, value in (
            ("armature", j.reflected_inertia),
            ("damping", j.viscous),
            ("frictionloss", j.coulomb),
        ):
            number = self._number(value, drive)
            if number != 0:
                joint.set(attribute, float_text(number))
        if lim.force is not None:
            joint.set("actuatorfrcrange", f"{float_text(-lim.force)} {float_text(lim.force)}")
        return body

    def _inertial(self, body: ET.Element, i: int, link: Link) -> None:
        where = f"link {i} '{link.name}'"
        mass = self._number(link.mass, f"{where}, mass")
        com = [self._number(c, f"{where}, com") for c in link.com]
        tensor = link.inertia_matrix  # in the axes of O_i, inertia_frame turned in
        six = [tensor[0, 0], tensor[1, 1], tensor[2, 2], tensor[0, 1], tensor[0, 2], tensor[1, 2]]
        six = [self._number(v, f"{where}, inertia") for v in six]
        ixx, iyy, izz, ixy, ixz, iyz = (float(v) for v in six)
        moments = np.linalg.eigvalsh(np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]]))
        a, b, c = moments  # ascending
        if a + b < c * (1 - 1e-12):
            raise RobotFileError(
                f"{self.source}: {where}, inertia: principal moments {a:.6g}, {b:.6g}, "
                f"{c:.6g} kg·m² break the triangle inequality ({a:.6g} + {b:.6g} < {c:.6g}), "
                "which MuJoCo refuses: no rigid body has them"
            )
        low = {"boundmass": mass < _BOUND, "boundinertia": a < _BOUND}
        if any(low.values()):
            self.bounds |= {attribute for attribute, below in low.items() if below}
            self.low_links.append(f"{i} '{link.name}'")
        inertial = ET.SubElement(body, "inertial", pos=_vector(com), mass=float_text(mass))
        inertial.set("fullinertia", " ".join(float_text(v) for v in six))


def _quaternion(m: Matrix) -> list[mpmath.mpf]:
    """``(w, x, y, z)`` of the rotation of ``m``, with its first non-zero entry positive."""
    trace = m[0, 0] + m[1, 1] + m[2, 2]
    if trace > 0:
        s = 2 * mpmath.sqrt(trace + 1)
        q = [s / 4, (m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s]
    elif m[0, 0] >= m[1, 1] and m[0, 0] >= m[2, 2]:
        s = 2 * mpmath.sqrt(1 + m[0, 0] - m[1, 1] - m[2, 2])
        q = [(m[2, 1] - m[1, 2]) / s, s / 4, (m[0, 1] + m[1, 0]) / s, (m[0, 2] + m[2, 0]) / s]
    elif m[1, 1] >= m[2, 2]:
        s = 2 * mpmath.sqrt(1 + m[1, 1] - m[0, 0] - m[2, 2])
        q = [(m[0, 2] - m[2, 0]) / s, (m[0, 1] + m[1, 0]) / s, s / 4, (m[1, 2] + m[2, 1]) / s]
    else:
        s = 2 * mpmath.sqrt(1 + m[2, 2] - m[0, 0] - m[1, 1])
        q = [(m[1, 0] - m[0, 1]) / s, (m[0, 2] + m[2, 0]) / s, (m[1, 2] + m[2, 1]) / s, s / 4]
    first = next(v for v in q if v != 0)
    return [-v for v in q] if first < 0 else q


def _placed(el: ET.Element, m: Matrix) -> None:
    """``pos`` (always) and ``quat`` (where it turns) of the placement ``m`` (4x4)."""
    el.set("pos", _vector([m[k, 3] for k in range(3)]))
    if any(float(m[r, c]) != int(r == c) for r in range(3) for c in range(3)):
        el.set("quat", _vector(_quaternion(m)))


def _vector(values) -> str:
    return " ".join(float_text(v) for v in values)
