"""Writing URDF: a robot description as a URDF file, its kinematics and inertias (no meshes).

How a :class:`~robomodel.description.robot.Robot` maps onto URDF:

- Link ``i`` is joined to link ``i-1`` by ``A_{i-1,i} = B · J(sign·q + offset) · E``, with
  ``J`` the joint's own factor, ``B`` the factors before it and ``E`` those after it. Its
  URDF joint has ``origin = B · J(offset) · E`` (``xyz`` and ``rpy``, URDF's fixed-axis
  roll-pitch-yaw, ``R = Rz(yaw) Ry(pitch) Rx(roll)``) and ``axis = sign · R_Eᵀ e_k``, so that
  URDF's joint variable is robomodel's ``q`` and the child link's frame is ``O_i``: centres of
  mass and inertias are written as the robot has them, in ``O_i``.
- A URDF joint turns about an axis through its child's origin. Where ``E`` moves ``O_i`` off
  the joint's axis (a standard DH row with ``a ≠ 0``), the moving URDF link is a massless
  ``<link>_axis`` on the axis, with the axes of ``O_i``, and ``O_i`` is a ``fixed`` child of
  it that carries the link's name and its inertia.
- Named frames become ``fixed`` joints and massless links; the tool frame, when it is not
  ``O_n`` itself, is a massless link ``tool``. Link names are the robot's (made unique, the
  base link is ``base`` unless that is taken); joint names are the joints' labels, else their
  variables.
- Limits: a revolute joint without ``lower``/``upper`` is ``continuous``. URDF's ``<limit>``
  requires ``effort`` and ``velocity``: where the robot has none, they are written as ``0``,
  the placeholder robomodel's URDF reader takes as "no limit" (Pinocchio keeps it as a limit
  of 0). A prismatic joint without ``lower``/``upper`` gets a ``<limit>`` without them, which
  Pinocchio reads as ``[0, 0]`` (URDF's default) and MuJoCo as no limit: a warning says so.
- Viscous and Coulomb friction are ``<dynamics damping friction>``. Rotor inertias and gear
  ratios have no URDF element and are left out with a
  :class:`~robomodel.description.validation.RobotFileWarning`; so is a gravity that is not
  along ``-z`` of the base (URDF has none; readers assume ``-9.81`` m/s² along ``-z``).
- A one-sided range gets ``∓1e300`` for the missing bound (URDF needs both; its default, 0,
  would be a real bound).
- MuJoCo refuses a moving body whose mass or a principal moment is below 1e-15 (a point
  mass, a massless link); for such a robot the file holds MuJoCo's extension
  ``<mujoco><compiler boundmass boundinertia/></mujoco>`` raising them to 1e-14 (kg, kg·m²),
  which other readers ignore. MuJoCo also refuses an inertia that breaks the triangle
  inequality, which robomodel accepts with a warning; it is written as given.
- Numbers are computed at 40 digits from the exact description and written as ``repr`` of
  the nearest float (17 significant digits at most: the file reads back to the same floats).

Pinocchio (``buildModelFromUrdf``) and MuJoCo (``MjModel.from_xml_string``) load the file
with the same dynamics (tests/description/test_urdf_export.py); so does robomodel's own
reader, :func:`robomodel.description.urdf.parse_urdf`, which names the joint variables
``q1..qn`` and merges the fixed links back into the moving ones.

Examples
--------
>>> from robomodel.description.robot_file import load_robot
>>> text = urdf_text(load_robot("pendulum2"))
>>> print("\\n".join(line for line in text.splitlines() if "<joint" in line or "<axis" in line))
  <joint name="q1" type="continuous">
    <axis xyz="1.0 0.0 0.0" />
  <joint name="q2" type="continuous">
    <axis xyz="1.0 0.0 0.0" />
  <joint name="tool_joint" type="fixed">
>>> urdf_names(load_robot("pendulum2")).tip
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
from robomodel.description.robot import Elementary, Link, Robot
from robomodel.description.validation import RobotFileError, RobotFileWarning
from robomodel.description.xml_text import UniqueNames, comment_text, float_text

__all__ = ["urdf_text", "write_urdf", "urdf_names", "UrdfNames"]

_DIGITS = 40  # working precision: far beyond a float's 17 digits, so each written number is
# the float nearest the exact value, whatever the chain of products that led to it
_BOUND = 1e-14  # kg and kg·m²: MuJoCo's floor for a moving body's mass and moments (its
# own limit is 1e-15); M changes by at most this much, far below any real link's inertia
_FLAT = 1e-30  # |cos(pitch)| below this is gimbal lock at 40 digits (exact zeros stay zero)

Matrix = list[list[mpmath.mpf]]  # 4x4, rows


@dataclass(frozen=True)
class UrdfNames:
    """The names a robot's parts get in its URDF file.

    Attributes
    ----------
    base : str
        The root link, frame ``O_0``.
    links : tuple of str
        The URDF link whose frame is ``O_i``, for each link ``1..n``.
    bodies : tuple of str
        The moving URDF link of each joint ``1..n``: ``links[i]`` itself, or ``<link>_axis``
        where ``O_i`` is off the joint's axis.
    joints : tuple of str
        The moving URDF joint of each link ``1..n``.
    frames : dict
        Named frame -> its URDF link.
    tool : str or None
        The URDF link of the tool frame; ``None`` where the tool frame is ``O_n``.
    """

    base: str
    links: tuple[str, ...]
    bodies: tuple[str, ...]
    joints: tuple[str, ...]
    frames: dict[str, str]
    tool: str | None

    @property
    def tip(self) -> str:
        """The chain's last link: the tool's, else ``O_n``'s (``parse_urdf(..., tip=...)``)."""
        return self.tool if self.tool is not None else self.links[-1]


def urdf_text(robot: Robot) -> str:
    """The robot as URDF text: links, joints, inertias, limits and friction; no meshes.

    Parameters
    ----------
    robot
        A description whose parameters all have values (m, rad, kg, kg·m²).

    Returns
    -------
    str
        A complete URDF document (UTF-8 XML, ending in a newline).

    Raises
    ------
    RobotFileError
        One line naming the parameter (or the place) that is still symbolic.

    Warns
    -----
    RobotFileWarning
        For what URDF cannot hold: rotor inertias and gear ratios, a gravity that is not along
        ``-z``, a prismatic joint without ``lower``/``upper``; each message names the joints.
    """
    with mpmath.workdps(_DIGITS):  # every product, sum and angle below at 40 digits
        return _Writer(robot).text()


def write_urdf(robot: Robot, path: str | os.PathLike) -> Path:
    """Write :func:`urdf_text` of ``robot`` to ``path`` (atomically: never half a file).

    Returns
    -------
    pathlib.Path
        The path written.
    """
    return atomic_write_text(path, urdf_text(robot))


def urdf_names(robot: Robot) -> UrdfNames:
    """The URDF names of the robot's links, joints, frames and tool, as :func:`urdf_text`
    writes them.

    Raises
    ------
    RobotFileError
        As :func:`urdf_text`.
    """
    with mpmath.workdps(_DIGITS):
        return _Writer(robot, quiet=True).names


class _Writer:
    """One export: the names, the numbers at 40 digits and the XML tree."""

    def __init__(self, robot: Robot, *, quiet: bool = False) -> None:
        self.source = robot.source
        free = robot.symbolic_parameters
        if free:
            name = str(free[0])
            raise RobotFileError(
                f"{self.source}: parameter '{name}' is symbolic: a URDF file holds numbers; "
                f"give it a value (load_robot(..., values={{'{name}': ...}}))",
                argument="values",
                item=name,
            )
        self.robot = robot.resolved()
        self.quiet = quiet
        # per link: (URDF origin, axis, O_i's place off the axis or None)
        self.axes = [self._joint_geometry(i, link) for i, link in enumerate(self.robot.links, 1)]
        self.names = self._name_everything()

    # ---- numbers ---------------------------------------------------------------------------

    def _number(self, expr: sp.Expr, where: str) -> mpmath.mpf:
        value = sp.sympify(expr)
        if value.free_symbols:
            names = ", ".join(sorted(map(str, value.free_symbols)))
            raise RobotFileError(
                f"{self.source}: {where} is symbolic ({names}): a URDF file holds numbers"
            )
        return mpmath.mpf(sp.N(value, _DIGITS))

    def _factor(self, f: Elementary, where: str) -> Matrix:
        out = _eye()
        k = "xyz".index(f.axis)
        if f.kind == "T":
            out[k][3] = self._number(f.value, where)
            return out
        v = sp.sympify(f.value)
        # sympy's own cos and sin first: cos(pi/2) is 0 and sin(acos(4/5)) is 3/5, exactly
        c, s = self._number(sp.cos(v), where), self._number(sp.sin(v), where)
        i, j = [(1, 2), (2, 0), (0, 1)][k]
        out[i][i], out[i][j], out[j][i], out[j][j] = c, -s, s, c
        return out

    def _product(self, factors, where: str) -> Matrix:
        out = _eye()
        for f in factors:
            out = _mul(out, self._factor(f, where))
        return out

    def _joint_geometry(self, i: int, link: Link):
        """``(origin, axis, shift)`` of link ``i``'s joint: the URDF origin (4x4), the axis in
        the moving link's frame, and ``O_i``'s place in that frame (``None``: it is ``O_i``)."""
        j = link.joint
        where = f"link {i} '{link.name}', transform"
        at = j.position
        before = self._product(link.transform[:at], where)
        kind = "R" if j.kind == "revolute" else "T"
        offset = self._factor(Elementary(kind, j.axis, j.offset), f"link {i}, joint offset")
        after = self._product(link.transform[at + 1 :], where)
        k = "xyz".index(j.axis)
        axis = [j.sign * after[k][c] for c in range(3)]  # sign · R_Eᵀ e_k: row k of R_E
        shift = None
        if kind == "R":
            # The axis passes through E⁻¹(0); URDF's passes through the child's origin. Keep
            # the part of E's shift along the axis, and hang O_i off the axis by the rest.
            off = [after[r][3] if r != k else mpmath.mpf(0) for r in range(3)]
            if any(v != 0 for v in off):
                shift = [sum(after[r][c] * off[r] for r in range(3)) for c in range(3)]
                after = [row[:] for row in after]
                for r in range(3):
                    after[r][3] = after[r][3] - off[r]
        origin = _mul(_mul(before, offset), after)
        return origin, axis, shift

    # ---- names -----------------------------------------------------------------------------

    def _name_everything(self) -> UrdfNames:
        r = self.robot
        link_names, joint_names = UniqueNames(), UniqueNames()
        links = tuple(link_names(link.name) for link in r.links)
        frames = {f.name: link_names(f.name) for f in r.frames}
        base = link_names("base")
        tool = None if _is_identity(self._tool_matrix()) else link_names("tool")
        bodies = tuple(
            name if shift is None else link_names(f"{name}_axis")
            for name, (_, _, shift) in zip(links, self.axes, strict=True)
        )
        joints = tuple(joint_names(j.label or j.name) for j in r.joints)
        self.fixed_joint = joint_names
        return UrdfNames(base, links, bodies, joints, frames, tool)

    def _tool_matrix(self) -> Matrix:
        r = self.robot
        if r.tool_transform:
            return self._product(r.tool_transform, "tool.transform")
        out = _eye()
        for k, v in enumerate(r.tool):
            out[k][3] = self._number(v, "tool.point")
        return out

    # ---- the document ----------------------------------------------------------------------

    def text(self) -> str:
        self._warn()
        r, names = self.robot, self.names
        root = ET.Element("robot", name=r.name)
        root.append(ET.Comment(self._header()))
        self._mujoco(root)
        ET.SubElement(root, "link", name=names.base)
        frame_of = [names.base, *names.links]  # URDF link of O_0 .. O_n
        for i, link in enumerate(r.links, start=1):
            self._write_link(root, i, link)
        for f in r.frames:
            m = self._product(f.transform, f"frame '{f.name}', transform")
            self._fixed(root, frame_of[f.parent], names.frames[f.name], m)
        if names.tool is not None:
            self._fixed(root, names.links[-1], names.tool, self._tool_matrix())
        ET.indent(root, space="  ")
        return '<?xml version="1.0" encoding="utf-8"?>\n' + ET.tostring(root, "unicode") + "\n"

    def _mujoco(self, root: ET.Element) -> None:
        """MuJoCo's extension, where MuJoCo would refuse the file without it.

        MuJoCo refuses a moving body (with the links fixed to it) whose mass or any principal
        moment of inertia is below 1e-15: a point mass, a massless link. Its compiler raises
        them to a bound instead; other readers ignore the element.
        """
        bounds = {}
        for i, link in enumerate(self.robot.links, start=1):
            where = f"link {i} '{link.name}'"
            if float(self._number(link.mass, f"{where}, mass")) < _BOUND:
                bounds["boundmass"] = float_text(_BOUND)
            if min(self._moments(i, link)) < _BOUND:
                bounds["boundinertia"] = float_text(_BOUND)
        if bounds:
            ET.SubElement(ET.SubElement(root, "mujoco"), "compiler", **dict(sorted(bounds.items())))

    def _moments(self, i: int, link: Link) -> list[float]:
        """The principal moments of inertia of link ``i`` about its centre of mass, kg·m²."""
        where = f"link {i} '{link.name}', inertia"
        ixx, iyy, izz, ixy, ixz, iyz = (float(self._number(v, where)) for v in link.inertia)
        tensor = np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
        return list(np.linalg.eigvalsh(tensor))  # the same in any axes: inertia_frame aside

    def _header(self) -> str:
        g = ", ".join(float_text(self._number(v, "gravity")) for v in self.robot.gravity)
        return comment_text(
            f" {self.robot.name}, written by robomodel {__version__} from {self.source}: "
            f"kinematics and inertias (SI units), no meshes. Gravity in the base frame: "
            f"({g}) m/s^2. Effort and velocity limits of 0 mean none. "
        )

    def _write_link(self, root: ET.Element, i: int, link: Link) -> None:
        names, j = self.names, link.joint
        origin, axis, shift = self.axes[i - 1]
        parent = self.names.base if i == 1 else names.links[i - 2]
        body = names.bodies[i - 1]
        lim = link.limits
        bounded = lim.lower is not None or lim.upper is not None
        kind = j.kind if (j.kind == "prismatic" or bounded) else "continuous"
        joint = ET.SubElement(root, "joint", name=names.joints[i - 1], type=kind)
        _origin(joint, origin)
        ET.SubElement(joint, "parent", link=parent)
        ET.SubElement(joint, "child", link=body)
        ET.SubElement(joint, "axis", xyz=" ".join(float_text(a) for a in axis))
        if kind != "continuous" or lim.velocity is not None or lim.force is not None:
            limit = ET.SubElement(joint, "limit")
            if bounded:
                # one bound only: the other is as far as a float goes the other way
                limit.set("lower", float_text(-1e300 if lim.lower is None else lim.lower))
                limit.set("upper", float_text(1e300 if lim.upper is None else lim.upper))
            limit.set("effort", float_text(lim.force or 0.0))
            limit.set("velocity", float_text(lim.velocity or 0.0))
        where = f"link {i} '{link.name}', friction"
        damping, friction = self._number(j.viscous, where), self._number(j.coulomb, where)
        if damping != 0 or friction != 0:
            ET.SubElement(
                joint, "dynamics", damping=float_text(damping), friction=float_text(friction)
            )
        if shift is None:
            self._inertial(ET.SubElement(root, "link", name=body), i, link)
        else:
            ET.SubElement(root, "link", name=body)
            frame = _eye()
            for k in range(3):
                frame[k][3] = shift[k]
            o_i = self._fixed(root, body, names.links[i - 1], frame)
            self._inertial(o_i, i, link)

    def _inertial(self, el: ET.Element, i: int, link: Link) -> None:
        where = f"link {i} '{link.name}'"
        mass = self._number(link.mass, f"{where}, mass")
        com = [self._number(c, f"{where}, com") for c in link.com]
        six = [self._number(c, f"{where}, inertia") for c in link.inertia]
        if mass == 0 and all(v == 0 for v in six):
            return  # nothing to carry: a link without <inertial> is massless in every reader
        inertial = ET.SubElement(el, "inertial")
        frame = self._product(link.inertia_frame, f"{where}, inertia_frame")
        for k in range(3):
            frame[k][3] = com[k]
        _origin(inertial, frame)
        ET.SubElement(inertial, "mass", value=float_text(mass))
        ixx, iyy, izz, ixy, ixz, iyz = (float_text(v) for v in six)
        ET.SubElement(inertial, "inertia", ixx=ixx, ixy=ixy, ixz=ixz, iyy=iyy, iyz=iyz, izz=izz)

    def _fixed(self, root: ET.Element, parent: str, child: str, m: Matrix) -> ET.Element:
        joint = ET.SubElement(root, "joint", name=self.fixed_joint(f"{child}_joint"))
        joint.set("type", "fixed")
        _origin(joint, m)
        ET.SubElement(joint, "parent", link=parent)
        ET.SubElement(joint, "child", link=child)
        return ET.SubElement(root, "link", name=child)

    def _warn(self) -> None:
        r = self.robot
        names = self.names.joints
        drives = [
            n
            for n, j in zip(names, r.joints, strict=True)
            if sp.sympify(j.armature) != 0 or sp.sympify(j.gear_ratio) != 1
        ]
        if drives:
            self._warning(
                "URDF has no rotor inertia (armature) or gear ratio; left out for joints "
                + ", ".join(drives[:10])
            )
        open_ended = [
            n
            for n, link in zip(names, r.links, strict=True)
            if link.joint.kind == "prismatic"
            and link.limits.lower is None
            and link.limits.upper is None
        ]
        if open_ended:
            self._warning(
                "URDF has no unlimited prismatic joint; written without lower/upper, which "
                "Pinocchio reads as [0, 0], MuJoCo and robomodel as no limit: "
                + ", ".join(open_ended[:10])
            )
        g = [self._number(v, "gravity") for v in r.gravity]
        if g[0] != 0 or g[1] != 0 or not g[2] < 0:
            shown = ", ".join(f"{float(v):g}" for v in g)
            self._warning(
                f"gravity ({shown}) m/s² is not along -z of the base: URDF has no gravity, "
                "and its readers assume -z; set it in the reader"
            )

    def _warning(self, message: str) -> None:
        if not self.quiet:
            warnings.warn(f"{self.source}: {message}", RobotFileWarning, stacklevel=5)


def _eye() -> Matrix:
    return [[mpmath.mpf(int(r == c)) for c in range(4)] for r in range(4)]


def _mul(a: Matrix, b: Matrix) -> Matrix:
    return [[mpmath.fsum(a[r][k] * b[k][c] for k in range(4)) for c in range(4)] for r in range(4)]


def _is_identity(m: Matrix) -> bool:
    return all(m[r][c] == int(r == c) for r in range(4) for c in range(4))


def _rpy(m: Matrix) -> tuple[mpmath.mpf, mpmath.mpf, mpmath.mpf]:
    """URDF's fixed-axis roll, pitch, yaw of the rotation of ``m``: ``R = Rz(y) Ry(p) Rx(r)``."""
    cos_pitch = mpmath.sqrt(m[0][0] ** 2 + m[1][0] ** 2)
    pitch = mpmath.atan2(-m[2][0], cos_pitch)
    if cos_pitch > _FLAT:
        return mpmath.atan2(m[2][1], m[2][2]), pitch, mpmath.atan2(m[1][0], m[0][0])
    # gimbal lock: only roll ∓ yaw is defined; all of it goes to roll
    if m[2][0] < 0:
        return mpmath.atan2(m[0][1], m[1][1]), pitch, mpmath.mpf(0)
    return mpmath.atan2(-m[0][1], m[1][1]), pitch, mpmath.mpf(0)


def _origin(el: ET.Element, m: Matrix) -> None:
    xyz = " ".join(float_text(m[k][3]) for k in range(3))
    rpy = " ".join(float_text(a) for a in _rpy(m))
    ET.SubElement(el, "origin", xyz=xyz, rpy=rpy)
