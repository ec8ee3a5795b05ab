"""The machinery shared by the symbolic recursive passes, Newton–Euler
(:mod:`robomodel.symbolic.newton_euler`) and the articulated-body algorithm
(:mod:`robomodel.symbolic.articulated_body`): the constant data of each joint in its joint
frame, the builder that names intermediates, and small operations on 3-vectors of sympy
expressions.

Both passes evaluate recursive algorithms on sympy symbols for the joint variables instead
of numbers, with every constant of the chain (transforms, motion axes, inertias, from
:mod:`robomodel.description.spatial`) folded in as a number. Two choices keep the
expressions short:

* Every body's quantities are written in its **joint frame** ``F_i``, the frame right after
  the joint's own factor ``E_i(q_i)`` of the transform (``O_i = F_i · after_i``). There the
  motion subspace is a signed unit axis, the joint's motion is a rotation about (or a shift
  along) a coordinate axis, and everything between two joints folds into one constant
  transform ``K_i = after_{i-1} · before_i`` (:func:`joint_steps`).
* Every intermediate vector component is **named** (a symbol with its definition kept aside,
  a "code object" like :attr:`robomodel.symbolic.lagrange.SymbolicModel.definitions`, see
  :class:`Builder`): nothing is expanded, sizes grow linearly with the chain, and
  ``sympy.cse`` finds what is shared. Constants within :data:`SNAP` of an integer
  (``cos(π/2)`` computed in floats, say) are taken as that integer (:func:`constant`), so
  the products with 0 and ±1 of axis-aligned robots drop out exactly.

Spatial vectors are ``(ω, v)`` (angular first), as in Featherstone's *Rigid Body Dynamics
Algorithms* (2008).

Examples
--------
>>> from robomodel.description.robot_file import load_robot
>>> steps = joint_steps(load_robot("mp5"))
>>> [(s.revolute, "xyz"[s.axis], s.sign) for s in steps[:3]]  # two turns, then the lift
[(True, 'z', 1), (True, 'x', 1), (False, 'x', 1)]
>>> steps[2].mass  # the arm's, kg
30
>>> b = Builder("_x")
>>> q = sp.Symbol("q", real=True)
>>> b.vector(cross([q, 0, 0], [0, sp.cos(q), 0]))  # named unless trivial
[0, 0, _x0]
>>> b.definitions
[(_x0, q*cos(q))]
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import sympy as sp

from robomodel.description import spatial
from robomodel.description.robot import DescriptionError, Robot
from robomodel.description.transforms import Elementary, elementary_matrix, transform_matrix

__all__ = [
    "PLANE",
    "SNAP",
    "Builder",
    "Drive",
    "Step",
    "Vector",
    "add",
    "axis_rotation",
    "constant",
    "constants",
    "cross",
    "drives",
    "expand",
    "forward_motions",
    "Motion",
    "gravity_constants",
    "joint_steps",
    "matvec",
    "scale",
    "skew_rows",
    "snapped",
    "transpose",
    "unit",
]

# A constant this close to an integer is that integer: float products of axis rotations leave
# residues such as 6e-17 for cos(π/2), and an exact 0 or ±1 drops out of the expressions.
SNAP = 1e-13

Vector = list[sp.Expr]

PLANE = [(1, 2), (2, 0), (0, 1)]  # the coordinates a rotation about x, y, z mixes


def constant(x: float) -> sp.Expr:
    """``x`` as a sympy number: an Integer within :data:`SNAP` of one, else a full Float."""
    if not math.isfinite(x):  # the robot's numbers overflow a double: no model to compute
        raise DescriptionError(
            f"a constant of the model ({x}) is beyond double precision: the robot's numbers "
            "are too large; products overflow double precision"
        )
    r = round(x)
    return sp.Integer(r) if abs(x - r) < SNAP else sp.Float(x)  # Float(x): all 53 bits


def constants(a: np.ndarray) -> list:
    """A numeric array as nested lists of sympy numbers (snapped, see :func:`constant`)."""
    if a.ndim == 1:
        return [constant(float(x)) for x in a]
    return [constants(row) for row in a]


def gravity_constants(robot: Robot) -> Vector:
    """The gravity vector ``g`` (3,) of ``robot`` in ``O_0`` as sympy numbers, m/s²."""
    return constants(spatial.gravity(robot))


def expand(
    definitions: Sequence[tuple[sp.Symbol, sp.Expr]], outputs: Sequence[sp.Expr]
) -> list[sp.Expr]:
    """``outputs`` with every name replaced by its definition (for checks on small robots)."""
    full: dict[sp.Symbol, sp.Expr] = {}
    for name, value in definitions:
        full[name] = value.xreplace(full)
    return [sp.sympify(x).xreplace(full) for x in outputs]


@dataclass(frozen=True)
class Step:
    """The constant data of one joint, everything in its joint frame ``F_i``.

    Attributes
    ----------
    rot : list of list of sympy.Expr, 3x3
        ``R`` of ``K_i = [R p; 0 1]``, from ``F_{i-1}`` to ``F_i``.
    pos : list of sympy.Expr, (3,)
        ``p`` of ``K_i``, m.
    revolute : bool
        A revolute joint (else prismatic).
    axis : int
        The joint's coordinate axis in ``F_i``: 0, 1, 2 for x, y, z.
    sign : int
        ±1, the sign of ``q_i`` in the joint's factor.
    mass : sympy.Expr
        kg.
    first_moment : list of sympy.Expr, (3,)
        ``h = m c``, kg·m, with ``c`` the centre of mass in ``F_i``.
    inertia : list of list of sympy.Expr, 3x3
        The rotational inertia about ``F_i``'s origin, kg·m².
    """

    rot: list
    pos: list
    revolute: bool
    axis: int
    sign: int
    mass: sp.Expr
    first_moment: list
    inertia: list

    def spatial_inertia(self) -> list:
        """``[[Ī, [h]×], [[h]×ᵀ, m 1]]`` (6x6) of the body about ``F_i``'s origin, as
        numbers."""
        hx = skew_rows(self.first_moment)
        z = sp.Integer(0)
        out = [[z] * 6 for _ in range(6)]
        for r in range(3):
            for col in range(3):
                out[r][col] = self.inertia[r][col]
                out[r][3 + col] = out[3 + col][r] = hx[r][col]
            out[3 + r][3 + r] = self.mass
        return out


def joint_steps(robot: Robot) -> list[Step]:
    """The constant data of every joint of ``robot`` in its joint frame, base to tip.

    Raises
    ------
    ValueError
        A parameter of the robot is still symbolic.
    """
    if robot.resolved().symbolic_parameters:
        return _parametric_steps(robot)
    steps = []
    after = np.eye(4)
    for b in spatial.bodies(robot):
        k = after @ b.before
        # The spatial inertia moves from O_i to F_i through the constant after_i = [R p]:
        # I_F = Xᵀ I_O X with X the motion transform from F_i to O_i coordinates.
        x = spatial.motion_transform(b.after)
        inertia = x.T @ b.inertia @ x
        hx = inertia[:3, 3:]  # [h]× with h = m c
        h = np.array([hx[2, 1], hx[0, 2], hx[1, 0]])
        steps.append(
            Step(
                rot=constants(k[:3, :3]),
                pos=constants(k[:3, 3]),
                revolute=b.kind == "R",
                axis=b.axis,
                sign=int(b.sign),
                mass=constant(float(inertia[3, 3])),
                first_moment=constants(h),
                inertia=constants((inertia[:3, :3] + inertia[:3, :3].T) / 2),
            )
        )
        after = b.after
    return steps


def snapped(expr: sp.Expr) -> sp.Expr:
    """``expr`` with every float in it snapped (:func:`constant`): a number becomes one,
    an expression of the parameters keeps them."""
    expr = sp.sympify(expr)
    if not expr.free_symbols:
        return constant(float(expr))
    floats = expr.atoms(sp.Float)
    return expr.xreplace({f: constant(float(f)) for f in floats}) if floats else expr


def _parametric_steps(robot: Robot) -> list[Step]:
    """:func:`joint_steps` of a robot whose parameters are left as symbols (the run-time
    parameters of a compiled model): the same constants, as expressions of them.

    The numeric path multiplies the constant factors in floats; here they are multiplied
    exactly (:func:`robomodel.description.transforms.transform_matrix`) and each entry that
    holds no parameter is then snapped like a number. The inertia goes to the joint frame
    directly: with ``O_i = F_i · [R p]``, the centre of mass is ``c_F = R c + p``, the
    inertia about it ``R I_c Rᵀ`` and about ``F_i``'s origin ``R I_c Rᵀ + m [c_F]× [c_F]×ᵀ``
    (the parallel-axis theorem), which is ``Xᵀ I X`` of the numeric path.
    """
    r = robot.resolved()
    steps = []
    after = sp.eye(4)
    for link in r.links:
        j = link.joint
        kind = "R" if j.kind == "revolute" else "T"
        offset = elementary_matrix(Elementary(kind, j.axis, j.offset))
        before = transform_matrix(link.transform[: j.position]) * offset
        k = after * before
        after = transform_matrix(link.transform[j.position + 1 :])
        rot, pos = after[:3, :3], after[:3, 3]
        m = sp.sympify(link.mass)
        c = rot * sp.Matrix([sp.sympify(v) for v in link.com]) + pos
        cx = sp.Matrix(skew_rows(list(c)))
        inertia = rot * link.inertia_matrix * rot.T + m * cx * cx.T
        steps.append(
            Step(
                rot=[[snapped(k[i, col]) for col in range(3)] for i in range(3)],
                pos=[snapped(k[i, 3]) for i in range(3)],
                revolute=kind == "R",
                axis="xyz".index(j.axis),
                sign=int(j.sign),
                mass=snapped(m),
                first_moment=[snapped(m * x) for x in c],
                inertia=[[snapped(inertia[i, col]) for col in range(3)] for i in range(3)],
            )
        )
    return steps


@dataclass(frozen=True)
class Drive:
    """The drive of one joint as numbers: what it adds to the rigid-body equations.

    Attributes
    ----------
    inertia : sympy.Expr
        The rotor inertia the joint sees, ``armature·gear_ratio²`` (kg·m² | kg): it adds to
        the joint's own entry of M, so to ``τ_i`` it adds ``inertia·q̈_i``.
    viscous, coulomb : sympy.Expr
        Friction coefficients, N·m·s/rad and N·m (N·s/m and N for a prismatic joint).
    """

    inertia: sp.Expr
    viscous: sp.Expr
    coulomb: sp.Expr

    def friction(self, qd: sp.Expr) -> sp.Expr:
        """``viscous·q̇ + coulomb·sign(q̇)`` (N·m | N), zero terms left out (``0`` for none)."""
        qd = sp.sympify(qd)
        terms = []
        if self.viscous != 0:
            terms.append(self.viscous * qd)
        if self.coulomb != 0:
            terms.append(self.coulomb * sp.sign(qd))
        return sp.Add(*terms)


def _number(value: sp.Expr, where: str) -> sp.Expr:
    """A numeric constant as a sympy number: an Integer stays one, anything else a Float."""
    v = sp.sympify(value)
    if v.free_symbols:  # a run-time parameter of the compiled model
        return snapped(v)
    return v if v.is_Integer else sp.Float(float(v))


def drives(robot: Robot) -> list[Drive]:
    """The drive terms of every joint of ``robot`` (resolved), base to tip, as numbers (or
    expressions of the parameters left symbolic: a compiled model's run-time parameters).

    Examples
    --------
    >>> from robomodel.description.robot_file import load_robot
    >>> [d.friction(sp.Symbol("v")) for d in drives(load_robot("mp5"))]
    [0, 0, 0, 0, 0]
    """
    out = []
    for j in robot.resolved().joints:
        where = f"joint {j.name}"
        out.append(
            Drive(
                inertia=_number(j.reflected_inertia, where),
                viscous=_number(j.viscous, where),
                coulomb=_number(j.coulomb, where),
            )
        )
    return out


class Builder:
    """Names every non-trivial vector component, so that nothing is copied or expanded.

    Parameters
    ----------
    prefix
        The names are ``{prefix}0, {prefix}1, ...`` in the order they are made.

    Attributes
    ----------
    definitions : list of (sympy.Symbol, sympy.Expr)
        The names made so far and their definitions, in evaluation order.
    """

    def __init__(self, prefix: str) -> None:
        self.prefix = prefix
        self.definitions: list[tuple[sp.Symbol, sp.Expr]] = []

    def name(self, expr: sp.Expr) -> sp.Expr:
        """A new name for ``expr``, or ``expr`` itself where there is nothing to share."""
        expr = sp.sympify(expr)
        if expr.is_Number:  # arithmetic on constants: snap it like the chain's own numbers
            return constant(float(expr))
        if expr.is_Atom or (expr.is_Mul and len(expr.args) == 2 and expr.args[0] == -1):
            return expr  # a number, a symbol or its negative: nothing to share
        symbol = sp.Symbol(f"{self.prefix}{len(self.definitions)}", real=True)
        self.definitions.append((symbol, expr))
        return symbol

    def vector(self, exprs: Sequence[sp.Expr]) -> Vector:
        """Every component named (see :meth:`name`)."""
        return [self.name(e) for e in exprs]


def matvec(m: Sequence[Sequence[sp.Expr]], x: Vector) -> Vector:
    """``m x`` for a 3x3 ``m``, its zero entries skipped."""
    return [sp.Add(*(m[i][j] * x[j] for j in range(3) if m[i][j] != 0)) for i in range(3)]


def unit(axis: int) -> Vector:
    """The unit vector along coordinate ``axis`` (0, 1, 2)."""
    return [sp.Integer(1 if k == axis else 0) for k in range(3)]


def transpose(m: Sequence[Sequence[sp.Expr]]) -> list:
    """The transpose of a 3x3 ``m``."""
    return [[m[j][i] for j in range(3)] for i in range(3)]


def cross(a: Vector, b: Vector) -> Vector:
    """``a × b``."""
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]


def skew_rows(p: Sequence[sp.Expr]) -> list:
    """``[p]×`` as a 3x3 list: ``[p]× x = p × x``."""
    z = sp.Integer(0)
    return [[z, -p[2], p[1]], [p[2], z, -p[0]], [-p[1], p[0], z]]


def add(*vectors: Vector) -> Vector:
    """The sum of vectors of one length."""
    return [sp.Add(*parts) for parts in zip(*vectors, strict=True)]


def scale(c: sp.Expr, x: Vector) -> Vector:
    """``c x``."""
    return [c * e for e in x]


def axis_rotation(axis: int, cos: sp.Expr, sin: sp.Expr, x: Vector, inverse: bool) -> Vector:
    """``Rᵀ x`` (``inverse=True``) or ``R x`` for the rotation by the angle with ``cos`` and
    ``sin`` about coordinate ``axis``: only two components change."""
    i, j = PLANE[axis]
    s = -sin if inverse else sin
    out = list(x)
    out[i] = cos * x[i] - s * x[j]
    out[j] = s * x[i] + cos * x[j]
    return out


@dataclass(frozen=True)
class Motion:
    """The motion of one body in its joint frame ``F_i``, as named expressions.

    Attributes
    ----------
    w, v : Vector
        Angular (rad/s) and linear (m/s) velocity of ``F_i``'s origin.
    dw, a : Vector
        Their spatial accelerations (gravity included as an upward acceleration of the base
        where the caller starts from ``-g``).
    trig : (sympy.Expr, sympy.Expr) or None
        ``(cos q_i, sign·sin q_i)`` of a revolute joint (for the backward pass), ``None``
        for a prismatic one.
    """

    w: Vector
    v: Vector
    dw: Vector
    a: Vector
    trig: tuple[sp.Expr, sp.Expr] | None


def forward_motions(
    steps: Sequence[Step],
    q: Sequence[sp.Expr],
    qd: Sequence[sp.Expr],
    qdd: Sequence[sp.Expr],
    a0: Vector,
    b: Builder,
) -> list[Motion]:
    """The forward pass of the recursive algorithms: every body's velocity and acceleration
    in its joint frame, from the base (at rest, accelerating with ``a0``) to the tip."""
    zero: Vector = [sp.Integer(0)] * 3
    w, v, dw, a = zero, zero, zero, a0
    out = []
    for i, st in enumerate(steps):
        rt = transpose(st.rot)
        # Through the constant K_i: ω' = Rᵀ ω, v' = Rᵀ (v + ω × p), the same for (ω̇, a).
        v = b.vector(matvec(rt, add(v, cross(w, st.pos))))
        w = b.vector(matvec(rt, w))
        a = b.vector(matvec(rt, add(a, cross(dw, st.pos))))
        dw = b.vector(matvec(rt, dw))
        # Through the joint's own motion E_i(q_i), then add the joint's velocity.
        axis = unit(st.axis)
        rate = st.sign * qd[i]
        if st.revolute:
            c, s = sp.cos(q[i]), st.sign * sp.sin(q[i])
            trig = (c, s)
            w = axis_rotation(st.axis, c, s, w, inverse=True)
            v = axis_rotation(st.axis, c, s, v, inverse=True)
            dw = axis_rotation(st.axis, c, s, dw, inverse=True)
            a = axis_rotation(st.axis, c, s, a, inverse=True)
            joint_w = scale(rate, axis)
            w = b.vector(add(w, joint_w))
            v = b.vector(v)
            # a_i = X a_{i-1} + S q̈ + v_i × S q̇ (spatial cross product).
            dw = b.vector(add(dw, scale(st.sign * qdd[i], axis), cross(w, joint_w)))
            a = b.vector(add(a, cross(v, joint_w)))
        else:
            trig = None
            shift = scale(st.sign * q[i], axis)
            w = b.vector(w)
            v = b.vector(add(v, cross(w, shift), scale(rate, axis)))
            dw = b.vector(dw)
            joint_v = scale(rate, axis)
            a = b.vector(add(a, cross(dw, shift), scale(st.sign * qdd[i], axis), cross(w, joint_v)))
        out.append(Motion(w, v, dw, a, trig))
    return out
