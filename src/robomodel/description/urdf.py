"""Reading URDF: the chain of a URDF file as a :class:`~robomodel.description.robot.Robot`.

A URDF file is a tree of links joined by joints; robomodel models one serial chain of it, from
a ``base`` link (default: the root) to a ``tip`` link (default: the tip of the only chain).
How URDF maps onto a robot description:

- Moving joint ``i`` of the chain (``revolute``, ``continuous`` or ``prismatic``) gives link
  ``i``, whose frame ``O_i`` is the joint's child link frame. Its transition matrix is the
  product of the fixed joints' origins since the previous moving link, the joint's own origin
  (``Tx Ty Tz Rz(yaw) Ry(pitch) Rx(roll)``) and the motion about (along) its axis: ``Rz(q)``
  for ``0 0 1``, ``Rz(-q)`` for ``0 0 -1``, and for any other direction the factors of
  :func:`~robomodel.description.robot.axis_factors`. Numbers are the exact decimals written.
- Links fixed to a moving link (``fixed`` joints) are merged into it: masses added, centres of
  mass averaged, inertias moved by the parallel-axis theorem. Their frames stay as named
  frames; the ``tip``, when fixed, is the tool frame. Branches that leave the chain through
  a moving joint (a gripper's fingers) are locked at q = 0 and merged the same way, with a
  warning that names the joints.
- ``<inertial><origin rpy>`` rotates the inertia (kept as ``inertia_frame`` where nothing is
  merged); ``<limit>`` gives the limits (all-zero placeholders are taken as no limit, with a
  warning); ``<dynamics damping friction>`` the viscous and Coulomb friction. Joint names are
  kept as labels; joint variables are ``q1..qn``. Gravity is −9.81 m/s² along the base's z.
- Refused, each with one line naming the element: mimic joints and ``floating`` or ``planar``
  joints on the chain, a link with two parents (a closed chain), several roots, xacro files.
  Meshes (``<visual>``, ``<collision>``) are never read.

The reader is the standard library's XML parser: URDF is a small format, and reading it here
gives one clear message per mistake where the URDF libraries raise their own exceptions (the
evaluation is in docs/architecture.md).

Examples
--------
>>> from robomodel.description.urdf import parse_urdf
>>> robot = parse_urdf('''<robot name="arm">
...   <link name="base"/>
...   <link name="upper"><inertial><mass value="2"/><origin xyz="0.25 0 0"/>
...     <inertia ixx="0" ixy="0" ixz="0" iyy="0.04" iyz="0" izz="0.04"/></inertial></link>
...   <link name="hand"/>
...   <joint name="shoulder" type="continuous"><parent link="base"/><child link="upper"/>
...     <origin xyz="0 0 0.1"/><axis xyz="0 0 1"/></joint>
...   <joint name="wrist" type="fixed"><parent link="upper"/><child link="hand"/>
...     <origin xyz="0.5 0 0" rpy="0 0 1.5707963"/></joint>
... </robot>''', tip="hand")
>>> print(robot)
arm: from <urdf>, chain base → hand
 i  link         joint  type       transform A_(i-1,i)
 1  upper        q1     revolute   Tz(0.1) Rz(q1)
 i  joint name   viscous   coulomb  armature   gear
 1  shoulder           0         0         0      1
    (friction N·m·s/rad and N·m, armature kg·m²; prismatic: N·s/m, N, kg)
frames: hand (on upper)
tool frame: Tx(0.5) Rz(1.5707963)
>>> [str(f) for f in robot.tool_transform], robot.joints[0].label
(['Tx(0.5)', 'Rz(1.5707963)'], 'shoulder')
"""

from __future__ import annotations

import re
import warnings
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import sympy as sp

from robomodel.description.expressions import ExpressionError, exact
from robomodel.description.link_tree import Edge, LinkTree
from robomodel.description.robot import (
    DescriptionError,
    Elementary,
    Frame,
    Joint,
    Limits,
    Link,
    Robot,
    axis_factors,
    transform_matrix,
)
from robomodel.description.spatial import combined_inertia, elementary
from robomodel.description.validation import (
    Mistakes,
    RobotFileError,
    RobotFileWarning,
    check_inertia,
    magnitude_problem,
    validate_values,
)

__all__ = ["read_urdf", "parse_urdf", "MOVING", "GRAVITY", "MAX_ELEMENTS"]

MAX_ELEMENTS = 10_000
"""The most ``<link>`` and ``<joint>`` elements a URDF may hold (200 000 took minutes)."""

_DECIMAL = re.compile(r"[+-]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?")
"""A number as URDF writes one: ASCII digits, an optional point and exponent."""
_DECLARATION = re.compile(r"\A\s*<\?xml[^>]*\?>")

MOVING = {"revolute": "revolute", "continuous": "revolute", "prismatic": "prismatic"}
"""URDF joint types a chain may hold, and the kind of joint each is."""

GRAVITY = (sp.Integer(0), sp.Integer(0), sp.Rational(-981, 100))
"""URDF says nothing of gravity: −9.81 m/s² along the base link's z axis."""


@dataclass
class _Origin:
    xyz: tuple[str, str, str] = ("0", "0", "0")
    rpy: tuple[str, str, str] = ("0", "0", "0")

    def factors(self) -> list[Elementary]:
        """``Tx Ty Tz Rz(yaw) Ry(pitch) Rx(roll)``, zero factors left out, values exact."""
        (x, y, z), (r, p, w) = self.xyz, self.rpy
        out = [("T", "x", x), ("T", "y", y), ("T", "z", z)]
        out += [("R", "z", w), ("R", "y", p), ("R", "x", r)]
        return [Elementary(k, a, exact(float(v))) for k, a, v in out if float(v) != 0.0]

    def matrix(self) -> np.ndarray:
        """The 4x4 transform, in floating point."""
        return _float_matrix(self.factors())


@dataclass
class _Inertial:
    mass: str = "0"
    origin: _Origin = field(default_factory=_Origin)
    inertia: tuple[str, ...] = ("0",) * 6  # ixx iyy izz ixy ixz iyz, robomodel's order


@dataclass
class _Link:
    name: str
    inertial: _Inertial | None


@dataclass
class _Joint:
    name: str
    type: str
    parent: str
    child: str
    origin: _Origin
    axis: tuple[str, str, str]
    limit: dict[str, str]
    dynamics: dict[str, str]
    mimic: str | None


def read_urdf(path: str | Path, *, base: str | None = None, tip: str | None = None) -> Robot:
    """Read the chain ``base`` → ``tip`` of a URDF file.

    Parameters
    ----------
    path
        The ``.urdf`` file.
    base, tip
        Link names; default the root and the tip of the only chain.

    Raises
    ------
    RobotFileError
        One message per mistake, each naming the file and the element.
    """
    path = Path(path)
    if path.suffix.lower() == ".xacro" or path.name.lower().endswith(".urdf.xacro"):
        raise RobotFileError(
            f"{path.name}: xacro files are not read; expand it first: xacro {path.name} > arm.urdf"
        )
    try:
        data = path.read_bytes()  # as bytes: the XML declaration says the encoding
    except OSError as exc:
        raise RobotFileError(f"{path.name}: cannot read: {exc}") from None
    return parse_urdf(data, base=base, tip=tip, source=path.name)


def parse_urdf(
    text: str | bytes,
    *,
    base: str | None = None,
    tip: str | None = None,
    source: str = "<urdf>",
) -> Robot:
    """Read the chain ``base`` → ``tip`` of URDF text; see :func:`read_urdf`.

    ``text`` may be the file's bytes, in the encoding its XML declaration names (UTF-8 by
    default; ISO-8859-1, UTF-16 with its byte-order mark…).
    """
    if isinstance(text, str):
        # a declared encoding means nothing to text already decoded (and expat refuses a
        # multi-byte one): drop the declaration
        text = _DECLARATION.sub("", text.lstrip("\ufeff"), count=1)
    raw = text.encode("utf-8", "replace") if isinstance(text, str) else text
    # Before parsing: 200 000 fixed links took 15 s and 0.9 GB to parse only to be refused.
    # (A file in UTF-16 counts 0 here and is counted again once parsed.)
    _check_size(raw.count(b"<link") + raw.count(b"<joint"), source)
    try:
        root = ET.fromstring(text)
    except ET.ParseError as exc:
        raise RobotFileError(f"{source}: not valid XML: {exc}") from None
    except (LookupError, ValueError) as exc:  # an encoding Python does not know
        raise RobotFileError(f"{source}: cannot read its encoding: {exc}") from None
    if any(str(el.tag).startswith("{") and "xacro" in str(el.tag) for el in root.iter()):
        raise RobotFileError(f"{source}: uses xacro macros; expand it first: xacro FILE > arm.urdf")
    if root.tag != "robot":
        raise RobotFileError(f"{source}: the root element is <{root.tag[:40]}>, not <robot>")
    _check_size(sum(1 for el in root if el.tag in ("link", "joint")), source)
    mistakes = Mistakes()
    links: dict[str, _Link] = {}
    for el in root.findall("link"):
        with mistakes.check():
            link = _read_link(el, source)
            if link.name in links:
                raise RobotFileError(f"{source}: link '{link.name}' is defined twice")
            links[link.name] = link
    joints: dict[str, _Joint] = {}
    for el in root.findall("joint"):
        with mistakes.check():
            joint = _read_joint(el, source)
            if joint.name in joints:
                raise RobotFileError(f"{source}: joint '{joint.name}' is defined twice")
            joints[joint.name] = joint
    mistakes.raise_any()
    tree = _Tree(links, joints, source)
    robot = tree.chain(base, tip, root.get("name") or Path(source).stem)
    validate_values(robot)
    return robot


def _check_size(count: int, source: str) -> None:
    if count > MAX_ELEMENTS:
        raise RobotFileError(
            f"{source}: {count:,} links and joints; robomodel reads at most {MAX_ELEMENTS:,} "
            "(a serial arm and its fixed frames have tens; each fixed link becomes a named "
            "frame and is merged)"
        )


def _attr(el: ET.Element, name: str, where: str, default: str | None = None) -> str:
    value = el.get(name, default)
    if value is None:
        raise RobotFileError(f"{where}: needs the attribute {name}")
    return value


def _numbers(text: str, count: int, where: str) -> tuple[str, ...]:
    parts = text.split()
    if len(parts) != count:
        raise RobotFileError(f"{where}: expected {count} numbers, got {text[:60]!r}")
    for p in parts:
        _number(p, where)
    return tuple(parts)


def _number(text: str, where: str, *, in_products: bool = True) -> str:
    """``text`` checked to be a number as URDF writes one: an ASCII decimal (``float``
    alone would also take ``'١'``, an Arabic-Indic one, ``'1_000'`` and ``'inf'``), finite
    and, where it enters the model's products (``in_products``; not a joint limit, which
    files set to ±1e300 for none), within the magnitudes those products keep."""
    if not _DECIMAL.fullmatch(text.strip()):
        raise RobotFileError(f"{where}: {text[:40]!r} is not a decimal number")
    value = float(text)
    problem = magnitude_problem(value) if in_products else None
    if problem is not None:
        raise RobotFileError(f"{where}: {problem}")
    return text.strip()


def _read_origin(el: ET.Element | None, where: str) -> _Origin:
    if el is None:
        return _Origin()
    return _Origin(
        _numbers(el.get("xyz", "0 0 0"), 3, f"{where} <origin xyz>"),
        _numbers(el.get("rpy", "0 0 0"), 3, f"{where} <origin rpy>"),
    )


def _read_link(el: ET.Element, source: str) -> _Link:
    name = _attr(el, "name", f"{source}: a <link>")
    where = f"{source}: link '{name}'"
    inertial = el.find("inertial")
    if inertial is None:
        return _Link(name, None)
    mass_el = inertial.find("mass")
    if mass_el is None:  # urdfdom refuses such a link; reading it as massless would guess
        raise RobotFileError(f"{where} <inertial>: needs <mass value=...> (kg)")
    mass = _number(_attr(mass_el, "value", f"{where} <mass>"), f"{where} <mass>")
    inertia_el = inertial.find("inertia")
    keys = ("ixx", "iyy", "izz", "ixy", "ixz", "iyz")
    values = ("0",) * 6
    if inertia_el is not None:
        values = tuple(_number(inertia_el.get(k, "0"), f"{where} <inertia {k}>") for k in keys)
    # Each link of the file is checked as written, before fixed links are merged into the
    # moving one that carries them (or dropped with the base): a merged sum can hide it.
    if float(mass) < 0:
        raise RobotFileError(f"{where} <mass>: must not be negative (got {float(mass):g} kg)")
    check_inertia(np.array([float(v) for v in values]), f"{where} <inertia>")
    return _Link(name, _Inertial(mass, _read_origin(inertial.find("origin"), where), values))


def _read_joint(el: ET.Element, source: str) -> _Joint:
    name = _attr(el, "name", f"{source}: a <joint>")
    where = f"{source}: joint '{name}'"
    kind = _attr(el, "type", where)
    parent, child = el.find("parent"), el.find("child")
    if parent is None or child is None:
        raise RobotFileError(f"{where}: needs <parent link=...> and <child link=...>")
    axis_el = el.find("axis")
    axis = (
        ("1", "0", "0")
        if axis_el is None
        else _numbers(axis_el.get("xyz", "1 0 0"), 3, f"{where} <axis xyz>")
    )
    limit_el, dyn_el, mimic_el = el.find("limit"), el.find("dynamics"), el.find("mimic")
    limit = {} if limit_el is None else dict(limit_el.attrib)
    dynamics = {} if dyn_el is None else dict(dyn_el.attrib)
    for what, table in (("limit", limit), ("dynamics", dynamics)):
        for k, v in table.items():
            _number(v, f"{where} <{what} {k}>", in_products=what == "dynamics")
    return _Joint(
        name,
        kind,
        _attr(parent, "link", f"{where} <parent>"),
        _attr(child, "link", f"{where} <child>"),
        _read_origin(el.find("origin"), where),
        axis,
        limit,
        dynamics,
        None if mimic_el is None else mimic_el.get("joint", "?"),
    )


class _Tree:
    """The links and joints of a URDF file, checked to be one tree (a LinkTree's shape)."""

    def __init__(self, links: dict[str, _Link], joints: dict[str, _Joint], source: str):
        self.links, self.joints, self.source = links, joints, source
        edges = [Edge(j.name, j.parent, j.child, j.type != "fixed") for j in joints.values()]
        self.shape = LinkTree(links, edges, source, noun="link", form="URDF")
        self.root = self.shape.root
        self.parent_joint = {k: joints[e.name] for k, e in self.shape.parent_edge.items()}
        self.children = {k: [joints[e.name] for e in es] for k, es in self.shape.children.items()}

    def chain(self, base: str | None, tip: str | None, name: str) -> Robot:
        base = self.shape.checked(base if base is not None else self.root, "base")
        tip = self.shape.checked(tip, "tip") if tip is not None else self.shape.default_tip(base)
        path = [self.joints[e.name] for e in self.shape.path(base, tip)]
        mistakes = Mistakes()
        for j in path:
            with mistakes.check():
                if j.mimic is not None:
                    raise RobotFileError(
                        f"{self.source}: joint '{j.name}' mimics joint '{j.mimic}': mimic "
                        "joints are not modelled; end the chain before it (a tip above it)"
                    )
                if j.type not in MOVING and j.type != "fixed":
                    raise RobotFileError(
                        f"{self.source}: joint '{j.name}' is of type '{j.type[:20]}': a chain "
                        "holds revolute, continuous, prismatic and fixed joints"
                    )
        mistakes.raise_any()
        moving = [j for j in path if j.type in MOVING]
        if not moving:
            raise RobotFileError(f"{self.source}: no moving joint between '{base}' and '{tip}'")
        return _ChainBuilder(self, base, tip, path, moving).robot(name)


class _ChainBuilder:
    """Turns a checked path of joints into links, frames and merged inertias."""

    def __init__(self, tree: _Tree, base: str, tip: str, path: list[_Joint], moving):
        self.tree, self.base, self.tip, self.path, self.moving = tree, base, tip, path, moving
        self.source = tree.source
        self.on_path = {base, *(j.child for j in path)}
        self.locked: list[str] = []
        self.placeholders: list[str] = []

    def robot(self, name: str) -> Robot:
        # owner[link] = (moving link index 0..n, factors from that link's frame to it)
        owner: dict[str, tuple[int, list[Elementary]]] = {self.base: (0, [])}
        index, pending = 0, []  # fixed factors since the last moving link
        joints_of: list[tuple[_Joint, list[Elementary]]] = []
        for j in self.path:
            if j.type == "fixed":
                pending = pending + j.origin.factors()
                owner[j.child] = (index, list(pending))
                continue
            index += 1
            joints_of.append((j, pending + j.origin.factors()))
            owner[j.child] = (index, [])
            pending = []
        bodies: dict[int, list[tuple[_Link, np.ndarray]]] = {i: [] for i in range(index + 1)}
        frames: list[Frame] = []
        for link_name in [self.base, *(j.child for j in self.path)]:
            i, factors = owner[link_name]
            placement = _float_matrix(factors)
            bodies[i].append((self.tree.links[link_name], placement))
            if link_name != self.base and self.tree.parent_joint[link_name].type == "fixed":
                frames.append(Frame(link_name, i, tuple(factors)))
            for branch in self.tree.children[link_name]:
                if branch.child not in self.on_path:
                    self._hang(branch, i, factors, placement, bodies, frames)
        if self.locked:
            warnings.warn(
                f"{self.source}: joints off the chain {self.base} → {self.tip} are locked at "
                f"0 and their links carried rigidly: {', '.join(self.locked[:10])}",
                RobotFileWarning,
                stacklevel=4,
            )
        links = [self._link(k, j, f, bodies[k]) for k, (j, f) in enumerate(joints_of, start=1)]
        if self.placeholders:
            warnings.warn(
                f"{self.source}: all-zero <limit> values taken as no limit: "
                f"{', '.join(self.placeholders[:10])}",
                RobotFileWarning,
                stacklevel=4,
            )
        tip_index, tip_factors = owner[self.tip]
        tool_transform = tuple(tip_factors) if tip_index == index else ()
        tool = _translation(tool_transform)
        return Robot(
            name=name,
            links=tuple(links),
            gravity=GRAVITY,
            tool=tool,
            description=f"from {self.source}, chain {self.base} → {self.tip}",
            source=self.source,
            tool_transform=tool_transform,
            frames=tuple(frames),
        )

    def _hang(self, joint: _Joint, owner: int, factors, placement, bodies, frames) -> None:
        """A branch off the chain: carried rigidly by link ``owner`` (moving joints at 0)."""
        if joint.type != "fixed":
            self.locked.append(joint.name)
        own = [*factors, *joint.origin.factors()]
        here = placement @ joint.origin.matrix()
        link = self.tree.links[joint.child]
        bodies[owner].append((link, here))
        frames.append(Frame(joint.child, owner, tuple(own)))
        for branch in self.tree.children[joint.child]:
            self._hang(branch, owner, own, here, bodies, frames)

    def _link(self, k: int, j: _Joint, factors: list[Elementary], bodies) -> Link:
        where = f"{self.source}: joint '{j.name}'"
        kind = MOVING[j.type]
        q = sp.Symbol(f"q{k}", real=True)
        try:
            motion = axis_factors("R" if kind == "revolute" else "T", j.axis, q)
        except DescriptionError as exc:
            raise RobotFileError(f"{where} <axis>: {exc}") from None
        transform = [*factors, *motion]
        position = next(i for i, f in enumerate(transform) if q in f.value.free_symbols)
        sign = int(sp.sympify(transform[position].value).coeff(q))
        joint = Joint(
            name=str(q),
            kind=kind,
            axis=transform[position].axis,
            position=position,
            sign=sign,
            label=j.name,
            viscous=exact(float(j.dynamics.get("damping", "0"))),
            coulomb=exact(float(j.dynamics.get("friction", "0"))),
            direction=tuple(exact(float(c)) for c in j.axis) if len(motion) > 1 else (),
        )
        mass, com, inertia, inertia_frame = _body(bodies)
        return Link(
            name=j.child,
            joint=joint,
            transform=tuple(transform),
            mass=mass,
            com=com,
            inertia=inertia,
            limits=self._limits(j),
            inertia_frame=inertia_frame,
        )

    def _limits(self, j: _Joint) -> Limits:
        raw = {
            k: float(v) for k, v in j.limit.items() if k in ("lower", "upper", "effort", "velocity")
        }
        out: dict[str, float] = {}
        if j.type != "continuous" and ("lower" in raw or "upper" in raw):
            lower, upper = raw.get("lower", 0.0), raw.get("upper", 0.0)
            if lower == 0.0 and upper == 0.0:
                self.placeholders.append(f"{j.name} lower/upper")
            elif lower >= upper:
                raise RobotFileError(
                    f"{self.source}: joint '{j.name}' <limit>: lower ({lower}) must be below "
                    f"upper ({upper})"
                )
            else:
                out.update(lower=lower, upper=upper)
        for key, ours in (("velocity", "velocity"), ("effort", "force")):
            if key in raw:
                if raw[key] > 0:
                    out[ours] = raw[key]
                elif raw[key] == 0:
                    self.placeholders.append(f"{j.name} {key}")
                else:
                    raise RobotFileError(
                        f"{self.source}: joint '{j.name}' <limit {key}>: must not be negative"
                    )
        return Limits(**out)


def _float_matrix(factors: list[Elementary]) -> np.ndarray:
    out = np.eye(4)
    for f in factors:
        out = out @ elementary(f.kind, f.axis, float(f.value))
    return out


def _translation(factors: tuple[Elementary, ...]) -> tuple[sp.Expr, sp.Expr, sp.Expr]:
    return tuple(transform_matrix(factors)[:3, 3])


def _body(bodies: list[tuple[_Link, np.ndarray]]):
    """Mass, centre of mass, inertia (and its axes) of the links one moving link carries."""
    massive = [(link, at) for link, at in bodies if link.inertial is not None]
    if len(massive) == 1 and np.allclose(massive[0][1], np.eye(4), rtol=0, atol=0):
        inertial = massive[0][0].inertial
        return (
            exact(float(inertial.mass)),
            tuple(exact(float(v)) for v in inertial.origin.xyz),
            tuple(exact(float(v)) for v in inertial.inertia),
            tuple(f for f in inertial.origin.factors() if f.kind == "R"),
        )
    tensors = []
    for link, at in massive:
        inertial = link.inertial
        frame = at @ inertial.origin.matrix()
        ixx, iyy, izz, ixy, ixz, iyz = (float(v) for v in inertial.inertia)
        local = np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
        rot = frame[:3, :3]
        tensors.append((float(inertial.mass), frame[:3, 3], rot @ local @ rot.T))
    total, com, inertia = combined_inertia(tensors)
    six = (inertia[0, 0], inertia[1, 1], inertia[2, 2], inertia[0, 1], inertia[0, 2], inertia[1, 2])
    return (
        _decimal(total),
        tuple(_decimal(c) for c in com),
        tuple(_decimal(v) for v in six),
        (),
    )


def _decimal(value: float) -> sp.Expr:
    """A computed float as the exact decimal of its shortest repr."""
    try:
        return exact(float(value) + 0.0)
    except ExpressionError as exc:  # pragma: no cover - inputs are finite
        raise RobotFileError(str(exc)) from None
