"""The description of a serial robot: links joined by products of elementary transforms.

A robot is a chain of links ``1..n``. Link ``i`` carries frame ``O_i`` and is joined to link
``i-1`` by the transition matrix ``A_{i-1,i}``, a product of elementary 4x4 transforms
``Rx Ry Rz`` (rotations, rad) and ``Tx Ty Tz`` (shifts, m). Exactly one factor of each product
holds the link's joint variable: in a rotation the joint is revolute, in a shift it is
prismatic. ``A_{i-1,i}`` maps coordinates in ``O_i`` to ``O_{i-1}``: ``R_{i-1} = A_{i-1,i} R_i``.

The classes here are immutable values; :mod:`robomodel.description.robot_file` builds them from
TOML files; the factors themselves and their matrices live in
:mod:`robomodel.description.transforms` (re-exported here).

Examples
--------
>>> import sympy as sp
>>> q1, a1 = sp.symbols("q1 a1")
>>> factors = parse_transform("Rz(q1) Tz(a1) Rx(-pi/2)", {"q1": q1, "a1": a1})
>>> [str(f) for f in factors]
['Rz(q1)', 'Tz(a1)', 'Rx(-pi/2)']
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from typing import Literal

import sympy as sp

from robomodel.description.expressions import ExpressionError, parse_expression
from robomodel.description.transforms import (
    Axis,
    DescriptionError,
    Elementary,
    axis_factors,
    dh_transform,
    elementary_matrix,
    mdh_transform,
    parse_transform,
    rotation_matrix,
    transform_matrix,
)

__all__ = [
    "elementary_matrix",
    "transform_matrix",
    "rotation_matrix",
    "Elementary",
    "Frame",
    "Joint",
    "Limits",
    "Link",
    "Robot",
    "DescriptionError",
    "parse_transform",
    "axis_factors",
    "dh_transform",
    "mdh_transform",
    "joint_symbols",
]


@dataclass(frozen=True)
class Joint:
    """The joint that moves a link: its variable, type and where it sits in the transform.

    The factor at ``position`` of the link's transform is ``kind+axis(sign*q + offset)``.
    """

    name: str
    kind: Literal["revolute", "prismatic"]
    axis: Axis
    position: int
    sign: int = 1
    offset: sp.Expr = sp.Integer(0)
    label: str = ""
    viscous: sp.Expr = sp.Integer(0)
    coulomb: sp.Expr = sp.Integer(0)
    armature: sp.Expr = sp.Integer(0)
    gear_ratio: sp.Expr = sp.Integer(1)
    direction: tuple[sp.Expr, ...] = ()

    # direction: the joint's axis (x, y, z) where it is none of a frame's axes, as written
    # (``Ru``/``Tu`` with ``axis``, a URDF ``<axis>``); the five factors around ``position``
    # spell it out (see axis_factors), and writers collapse them back into ``Ru(q)``.
    # label: the joint's own name where the source has one (a URDF joint name); the variable
    # keeps the short name q_i so that the equations stay readable.
    # viscous: friction torque per joint speed, N·m·s/rad (N·s/m); coulomb: dry friction,
    # N·m (N), opposing the motion: friction force viscous·q̇ + coulomb·sign(q̇).
    # armature: the rotor's inertia about its own axis, kg·m² (kg for a linear drive), and
    # gear_ratio: motor turns per joint turn; the joint sees armature·gear_ratio².

    @property
    def reflected_inertia(self) -> sp.Expr:
        """The rotor inertia the joint sees, ``armature·gear_ratio²`` (kg·m², or kg)."""
        return sp.sympify(self.armature) * sp.sympify(self.gear_ratio) ** 2

    @property
    def has_friction(self) -> bool:
        """Whether any friction coefficient is not exactly zero."""
        return sp.sympify(self.viscous) != 0 or sp.sympify(self.coulomb) != 0

    def friction_force(self) -> sp.Expr:
        """The friction the joint's drive must overcome, ``viscous·q̇ + coulomb·sign(q̇)``."""
        qd = self.velocity
        return sp.sympify(self.viscous) * qd + sp.sympify(self.coulomb) * sp.sign(qd)

    def subs(self, values: Mapping[sp.Symbol, sp.Expr]) -> Joint:
        """Return the joint with ``values`` substituted into its constants."""
        values = dict(values)
        x = lambda e: sp.sympify(e).xreplace(values)  # noqa: E731
        return replace(
            self,
            offset=x(self.offset),
            viscous=x(self.viscous),
            coulomb=x(self.coulomb),
            armature=x(self.armature),
            gear_ratio=x(self.gear_ratio),
        )

    @property
    def symbol(self) -> sp.Symbol:
        """The joint variable q (rad or m)."""
        return sp.Symbol(self.name, real=True)

    @property
    def velocity(self) -> sp.Symbol:
        """The joint velocity symbol q̇ (rad/s or m/s)."""
        return sp.Symbol(_derived_name(self.name, "d"), real=True)

    @property
    def acceleration(self) -> sp.Symbol:
        """The joint acceleration symbol q̈ (rad/s² or m/s²)."""
        return sp.Symbol(_derived_name(self.name, "dd"), real=True)

    @property
    def force(self) -> sp.Symbol:
        """The generalized force symbol Q (N·m for a revolute joint, N for a prismatic one)."""
        match = re.fullmatch(r"q(\w*)", self.name)
        return sp.Symbol(f"Q{match.group(1)}" if match else f"Q_{self.name}", real=True)

    @property
    def unit(self) -> str:
        """The SI unit of the joint variable."""
        return "rad" if self.kind == "revolute" else "m"

    @property
    def force_unit(self) -> str:
        """The SI unit of the generalized force."""
        return "N·m" if self.kind == "revolute" else "N"


def _derived_name(name: str, suffix: str) -> str:
    match = re.fullmatch(r"q(\w*)", name)
    return f"q{suffix}{match.group(1)}" if match else f"{name}_{suffix}"


@dataclass(frozen=True)
class Limits:
    """Optional joint limits; ``None`` means unlimited. SI units of the joint."""

    lower: float | None = None
    upper: float | None = None
    velocity: float | None = None
    force: float | None = None


@dataclass(frozen=True)
class Link:
    """One link of the chain.

    Attributes
    ----------
    name : str
    joint : Joint
    transform : tuple of Elementary
        The factors of ``A_{i-1,i}``, left to right.
    mass : sympy.Expr
        kg.
    com : tuple of 3 sympy.Expr
        Centre of mass in ``O_i``, m.
    inertia : tuple of 6 sympy.Expr
        ``Ixx Iyy Izz Ixy Ixz Iyz`` about the centre of mass, in the axes of ``O_i``, kg·m².
        Products are the tensor's off-diagonal entries (``Ixy = -∫xy dm``).
    limits : Limits
    inertia_frame : tuple of Elementary
        Rotations (``Rx Ry Rz``, constant) from the axes of ``O_i`` to the axes ``inertia`` is
        given in, as URDF's ``<inertial><origin rpy>``; empty when it is given in ``O_i``.
    """

    name: str
    joint: Joint
    transform: tuple[Elementary, ...]
    mass: sp.Expr
    com: tuple[sp.Expr, sp.Expr, sp.Expr]
    inertia: tuple[sp.Expr, sp.Expr, sp.Expr, sp.Expr, sp.Expr, sp.Expr]
    limits: Limits = field(default_factory=Limits)
    inertia_frame: tuple[Elementary, ...] = ()

    @property
    def inertia_matrix(self) -> sp.Matrix:
        """The 3x3 inertia tensor about the centre of mass in the axes of ``O_i``, kg·m²."""
        ixx, iyy, izz, ixy, ixz, iyz = self.inertia
        tensor = sp.Matrix([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
        if not self.inertia_frame:
            return tensor
        rot = rotation_matrix(self.inertia_frame)
        return rot * tensor * rot.T

    def subs(self, values: Mapping[sp.Symbol, sp.Expr]) -> Link:
        """Return the link with ``values`` substituted into every expression."""
        values = dict(values)
        return replace(
            self,
            transform=tuple(f.subs(values) for f in self.transform),
            mass=sp.sympify(self.mass).xreplace(values),
            com=tuple(sp.sympify(c).xreplace(values) for c in self.com),
            inertia=tuple(sp.sympify(c).xreplace(values) for c in self.inertia),
            inertia_frame=tuple(f.subs(values) for f in self.inertia_frame),
            joint=self.joint.subs(values),
        )


@dataclass(frozen=True)
class Frame:
    """A named frame fixed to a link (or to the base): a URDF fixed link, a sensor, a tool.

    Attributes
    ----------
    name : str
    parent : int
        The link it is fixed to, ``1..n``; ``0`` is the base frame ``O_0``.
    transform : tuple of Elementary
        Constant factors from the parent's frame to this one (m, rad).
    """

    name: str
    parent: int
    transform: tuple[Elementary, ...]

    def subs(self, values: Mapping[sp.Symbol, sp.Expr]) -> Frame:
        """Return the frame with ``values`` substituted into its factors."""
        return replace(self, transform=tuple(f.subs(values) for f in self.transform))


@dataclass(frozen=True)
class Robot:
    """An immutable robot description.

    Attributes
    ----------
    name, description : str
    links : tuple of Link
    gravity : tuple of 3 sympy.Expr
        Gravitational acceleration in ``O_0``, m/s².
    tool : tuple of 3 sympy.Expr
        The gripper point in the last frame ``O_n``, m: the origin of the tool frame.
    tool_transform : tuple of Elementary
        Constant factors from ``O_n`` to the tool frame, when the tool has an orientation;
        empty when only its point is given (the tool frame is then ``O_n`` shifted).
    frames : tuple of Frame
        Named frames fixed to links, in the order given.
    parameters : dict
        Named constants: name -> value (a sympy number or expression), or ``None`` where the
        parameter is left symbolic. Link fields refer to parameters by symbol.
    source : str
        Where the description came from (a file name), for messages.
    """

    name: str
    links: tuple[Link, ...]
    gravity: tuple[sp.Expr, sp.Expr, sp.Expr] = (
        sp.Integer(0),
        sp.Integer(0),
        sp.Rational(-981, 100),  # -9.81 m/s², exactly as a robot file's decimal reads
    )
    tool: tuple[sp.Expr, sp.Expr, sp.Expr] = (sp.Integer(0), sp.Integer(0), sp.Integer(0))
    parameters: Mapping[str, sp.Expr | None] = field(default_factory=dict)
    description: str = ""
    source: str = "<robot>"
    tool_transform: tuple[Elementary, ...] = ()
    frames: tuple[Frame, ...] = ()

    @property
    def has_friction(self) -> bool:
        """Whether any joint has viscous or Coulomb friction."""
        return any(j.has_friction for j in self.joints)

    @property
    def has_armature(self) -> bool:
        """Whether any joint has a rotor inertia."""
        return any(sp.sympify(j.armature) != 0 for j in self.joints)

    def tool_matrix(self) -> sp.Matrix:
        """The 4x4 transform from ``O_n`` to the tool frame (m, rad)."""
        if self.tool_transform:
            return transform_matrix(self.tool_transform)
        out = sp.eye(4)
        out[:3, 3] = sp.Matrix(self.tool)
        return out

    def frame(self, name: str) -> Frame:
        """The named frame ``name``.

        Raises
        ------
        DescriptionError
            If the robot has no frame of that name.
        """
        for f in self.frames:
            if f.name == name:
                return f
        from robomodel.description.expressions import did_you_mean

        hint = did_you_mean(name, [f.name for f in self.frames])
        raise DescriptionError(f"{self.source}: no frame '{name}'{hint}")

    @property
    def dof(self) -> int:
        """Number of joints n."""
        return len(self.links)

    @property
    def joints(self) -> tuple[Joint, ...]:
        return tuple(link.joint for link in self.links)

    @property
    def q(self) -> tuple[sp.Symbol, ...]:
        """Joint variables (q_1..q_n)."""
        return tuple(j.symbol for j in self.joints)

    @property
    def qd(self) -> tuple[sp.Symbol, ...]:
        """Joint velocity symbols."""
        return tuple(j.velocity for j in self.joints)

    @property
    def qdd(self) -> tuple[sp.Symbol, ...]:
        """Joint acceleration symbols."""
        return tuple(j.acceleration for j in self.joints)

    @property
    def forces(self) -> tuple[sp.Symbol, ...]:
        """Generalized force symbols Q_1..Q_n."""
        return tuple(j.force for j in self.joints)

    @property
    def symbolic_parameters(self) -> tuple[sp.Symbol, ...]:
        """The parameters left symbolic, as symbols."""
        return tuple(sp.Symbol(n, real=True) for n, v in self.parameters.items() if v is None)

    def symbols_left(self) -> tuple[sp.Symbol, ...]:
        """Every symbol other than the joint variables that a model of this robot would hold:
        the parameters left symbolic and any symbol in the gravity, the tool point, a link's
        mass, centre of mass, inertia or transform, or a joint's friction, armature or gear
        ratio once the other parameters are resolved (``with_symbolic_inertia``'s ``m1``...),
        sorted by name."""
        r = self.resolved()
        exprs = [*r.gravity, *r.tool]
        for link in r.links:
            exprs += [link.mass, *link.com, *link.inertia, *(f.value for f in link.transform)]
            j = link.joint
            exprs += [j.viscous, j.coulomb, j.armature, j.gear_ratio]
        found = set().union(*(sp.sympify(e).free_symbols for e in exprs))
        found = (found | set(r.symbolic_parameters)) - set(r.q)
        return tuple(sorted(found, key=str))

    def require_numeric(self, runtime: Iterable[str | sp.Symbol] = ()) -> None:
        """Refuse a robot that still has symbolic parameters: the one check of every model
        that computes numbers (kernels, the lambdify fallback, exports, the regressor).

        Parameters
        ----------
        runtime
            Parameters (names or symbols) that may stay symbolic: those the compiled
            kernels read at run time.

        Raises
        ------
        ValueError
            Naming every symbol left (:meth:`symbols_left`) other than ``runtime``.
        """
        allowed = {str(s) for s in runtime}
        left = [str(s) for s in self.symbols_left() if str(s) not in allowed]
        if left:
            raise DescriptionError(
                f"give values for the symbolic parameters first: {', '.join(left)}"
            )

    def runtime_parameters(self, names: Sequence[str]) -> tuple[Robot, list[float]]:
        """This robot with the parameters ``names`` left symbolic, for kernels that read them
        at run time, and their values in the file (one per name, its units).

        Raises
        ------
        DescriptionError
            A name is given twice, is no parameter of the robot, or has no numeric value.
        """
        names = list(names)
        repeated = sorted({k for k in names if names.count(k) > 1})
        if repeated:
            raise DescriptionError(f"run-time parameter '{repeated[0]}' is named twice")
        template = self.with_parameters(symbolic=names)  # an unknown name: DescriptionError
        known = self.parameter_values()
        values = []
        for k in names:
            value = sp.sympify(known.get(sp.Symbol(k, real=True), sp.nan))
            if value.free_symbols or not value.is_finite:
                raise DescriptionError(
                    f"run-time parameter '{k}' needs a numeric value in the robot file"
                )
            values.append(float(value))
        return template, values

    def parameter_values(self) -> dict[sp.Symbol, sp.Expr]:
        """Values of the non-symbolic parameters, each resolved to the symbolic ones only.

        Raises
        ------
        DescriptionError
            If the parameters refer to each other in a cycle.
        """
        raw = {sp.Symbol(n, real=True): v for n, v in self.parameters.items() if v is not None}
        resolved: dict[sp.Symbol, sp.Expr] = {}
        for _ in range(len(raw) + 1):
            pending = {s: v.xreplace(resolved) for s, v in raw.items() if s not in resolved}
            done = {s: v for s, v in pending.items() if not (v.free_symbols & set(raw))}
            if not pending:
                return resolved
            if not done:
                names = ", ".join(sorted(str(s) for s in pending))
                raise DescriptionError(f"{self.source}: parameters refer to each other: {names}")
            resolved.update(done)
        return resolved

    def resolved(self) -> Robot:
        """The same robot with every non-symbolic parameter replaced by its value."""
        values = self.parameter_values()
        if not values:
            return self
        return replace(
            self,
            links=tuple(link.subs(values) for link in self.links),
            gravity=tuple(sp.sympify(g).xreplace(values) for g in self.gravity),
            tool=tuple(sp.sympify(t).xreplace(values) for t in self.tool),
            tool_transform=tuple(f.subs(values) for f in self.tool_transform),
            frames=tuple(f.subs(values) for f in self.frames),
            parameters={n: v for n, v in self.parameters.items() if v is None},
        )

    def with_parameters(
        self,
        *,
        symbolic: tuple[str, ...] | list[str] = (),
        values: Mapping[str, float | sp.Expr] | None = None,
    ) -> Robot:
        """Return a copy with some parameters made symbolic and others set.

        Parameters
        ----------
        symbolic
            Parameter names to leave symbolic; ``["all"]`` makes every parameter symbolic.
        values
            Parameter name -> new value.

        Raises
        ------
        DescriptionError
            For a name that is not a parameter of this robot.
        """
        params = dict(self.parameters)
        names = list(params) if list(symbolic) == ["all"] else list(symbolic)
        for name in [*names, *(values or {})]:
            if name not in params:
                from robomodel.description.expressions import did_you_mean

                hint = did_you_mean(name, list(params))
                raise DescriptionError(f"{self.source}: no parameter '{name}'{hint}")
        for name in names:
            params[name] = None
        symbols = {p: sp.Symbol(p, real=True) for p in params}
        for name, value in (values or {}).items():
            if isinstance(value, sp.Expr):
                params[name] = value
                continue
            try:  # the same exact, eval-free reading as values in files (0.1 is 1/10)
                params[name] = parse_expression(value, symbols)
            except ExpressionError as exc:
                raise DescriptionError(f"{self.source}: parameter '{name}': {exc}") from None
        return replace(self, parameters=params)

    def with_symbolic_inertia(self) -> Robot:
        """Return a copy whose masses, centres of mass and inertias are all symbols.

        Link ``i`` gets ``m_i``, ``x_i, y_i, z_i`` and ``Ixx_i .. Iyz_i``; useful to see the
        full structure of the equations, as in the paper.
        """
        links = []
        for i, link in enumerate(self.links, start=1):
            sym = lambda s, i=i: sp.Symbol(f"{s}{i}", real=True)  # noqa: E731
            links.append(
                replace(
                    link,
                    mass=sp.Symbol(f"m{i}", positive=True),
                    com=(sym("x"), sym("y"), sym("z")),
                    inertia=tuple(sym(n) for n in ("Ixx", "Iyy", "Izz", "Ixy", "Ixz", "Iyz")),
                    inertia_frame=(),
                )
            )
        return replace(self, links=tuple(links))

    def __repr__(self) -> str:
        kinds = "".join("R" if j.kind == "revolute" else "P" for j in self.joints)
        free = self.symbolic_parameters
        tail = f", symbolic {', '.join(map(str, free))}" if free else ""
        return f"<Robot {self.name}: {self.dof} joints {kinds}{tail}>"

    def __str__(self) -> str:
        rows = [f"{self.name}: {self.description}" if self.description else self.name]
        w = max([12, *(len(link.name) for link in self.links)])
        v = max([6, *(len(j.name) for j in self.joints)])
        rows.append(f"{'i':>2}  {'link':<{w}} {'joint':<{v}} {'type':<10} transform A_(i-1,i)")
        for i, link in enumerate(self.links, start=1):
            factors = " ".join(str(f) for f in link.transform)
            j = link.joint
            rows.append(f"{i:>2}  {link.name:<{w}} {j.name:<{v}} {j.kind:<10} {factors}")
        if self.has_friction or self.has_armature or any(j.label for j in self.joints):
            wl = max([10, *(len(j.label) for j in self.joints)])
            rows.append(
                f"{'i':>2}  {'joint name':<{wl}} {'viscous':>9} {'coulomb':>9} "
                f"{'armature':>9} {'gear':>6}"
            )
            for i, j in enumerate(self.joints, start=1):
                cells = [_short(x) for x in (j.viscous, j.coulomb, j.armature, j.gear_ratio)]
                rows.append(
                    f"{i:>2}  {j.label or '-':<{wl}} {cells[0]:>9} {cells[1]:>9} "
                    f"{cells[2]:>9} {cells[3]:>6}"
                )
            rows.append("    (friction N·m·s/rad and N·m, armature kg·m²; prismatic: N·s/m, N, kg)")
        if self.frames:
            names = ", ".join(f"{f.name} (on {self._frame_parent(f)})" for f in self.frames)
            rows.append(f"frames: {names}")
        if self.tool_transform:
            rows.append(f"tool frame: {' '.join(str(f) for f in self.tool_transform)}")
        return "\n".join(rows)

    def _frame_parent(self, frame: Frame) -> str:
        return "base" if frame.parent == 0 else self.links[frame.parent - 1].name


def _short(value: sp.Expr) -> str:
    """A table cell: a number to 6 significant digits, an expression as written."""
    value = sp.sympify(value)
    return f"{float(value):.6g}" if value.is_number else sp.sstr(value)


def joint_symbols(robot: Robot) -> dict[str, sp.Symbol]:
    """Joint name -> joint variable symbol."""
    return {j.name: j.symbol for j in robot.joints}
