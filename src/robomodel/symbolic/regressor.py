"""The regressor ``Y(q, q̇, q̈)`` with symbols: τ = Y π as sympy expressions.

It is the recursive Newton–Euler pass of :mod:`robomodel.symbolic.newton_euler` with the
bodies' parameters left out: the forward pass gives each body's velocity and acceleration
(:func:`~robomodel.symbolic.recursive_code.forward_motions`); each body's wrench is linear in
its ten parameters ``π_i = (m, mx, my, mz, Ixx, Ixy, Iyy, Ixz, Iyz, Izz)`` about ``O_i`` in
``O_i``'s axes, so it is a 6 × 10 matrix of expressions times ``π_i``; the backward pass
carries each column to the joints below it, as the forces are carried. The chain's constants
are numbers, intermediates are named (a code object, like the Newton–Euler one), and the
columns are those of :class:`robomodel.numeric.regressor_numeric.Regressor` (per link, then each
joint's viscous and Coulomb friction and rotor armature where the robot has them), which
evaluates the same quantity by a numeric recursion written independently, in ``O_i``.

Examples
--------
>>> from robomodel.description.robot_file import load_robot
>>> y = regressor_matrix(load_robot("pendulum2"))
>>> y.shape
(2, 20)
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction

import numpy as np
import sympy as sp

from robomodel.description import spatial
from robomodel.description.robot import Robot
from robomodel.symbolic.recursive_code import (
    Builder,
    Vector,
    add,
    axis_rotation,
    constants,
    cross,
    expand,
    forward_motions,
    gravity_constants,
    joint_steps,
    matvec,
    scale,
    unit,
)
from robomodel.symbolic.trigonometric import compact

__all__ = ["RegressorCode", "regressor_code", "regressor_matrix"]

Column = tuple[Vector, Vector]  # a wrench per unit parameter: (moment, force)


@dataclass(frozen=True)
class RegressorCode:
    """The regressor as a code object.

    Attributes
    ----------
    definitions : tuple of (sympy.Symbol, sympy.Expr)
        Intermediates in evaluation order.
    rows : tuple of tuple of sympy.Expr
        ``Y[i][k]`` (n rows of p entries) in terms of the names.
    """

    definitions: tuple[tuple[sp.Symbol, sp.Expr], ...]
    rows: tuple[tuple[sp.Expr, ...], ...]

    def expressions(self) -> list[list[sp.Expr]]:
        """``Y`` with every name replaced by its definition."""
        flat = expand(self.definitions, [e for row in self.rows for e in row])
        p = len(self.rows[0]) if self.rows else 0
        return [flat[i * p : (i + 1) * p] for i in range(len(self.rows))]


def _wrench_columns(w: Vector, u: Vector, alpha: Vector, acc: Vector) -> list[Column]:
    """The wrench ``I a + v ×* (I v)`` of a body per unit of each of its ten parameters:
    the columns of ``A(v, a)`` (see :func:`robomodel.numeric.regressor_numeric._wrench_map`, the
    same formulas written on numbers)."""
    zero: Vector = [sp.Integer(0)] * 3
    cols: list[Column] = [(zero, add(acc, cross(w, u)))]  # m
    for k in range(3):  # mx, my, mz: h = e_k
        e = unit(k)
        moment = add(cross(e, acc), cross(w, cross(e, u)), scale(-1, cross(u, cross(e, w))))
        force = add(scale(-1, cross(e, alpha)), scale(-1, cross(w, cross(e, w))))
        cols.append((moment, force))
    # Ī x = L(x) ī with ī = (Ixx, Ixy, Iyy, Ixz, Iyz, Izz)
    pattern = [
        ((0, 0),),
        ((0, 1), (1, 0)),
        ((1, 1),),
        ((0, 2), (2, 0)),
        ((1, 2), (2, 1)),
        ((2, 2),),
    ]
    for entries in pattern:
        inertia = [[sp.Integer(0)] * 3 for _ in range(3)]
        for r, c in entries:
            inertia[r][c] = sp.Integer(1)
        cols.append((add(matvec(inertia, alpha), cross(w, matvec(inertia, w))), zero))
    return cols


def _times(m: list, x: Vector) -> Vector:
    """``m x`` for a 6x6 ``m`` of numbers, its zero entries skipped."""
    return [sp.Add(*[m[r][c] * x[c] for c in range(6) if m[r][c] != 0]) for r in range(6)]


def _to_joint_frame(x: np.ndarray, col: Column) -> Column:
    """A wrench from ``O_i`` to ``F_i`` coordinates: ``Xᵀ f`` with ``X`` the motion transform
    from ``F_i`` to ``O_i`` (numbers)."""
    out = _times(constants(x.T), [*col[0], *col[1]])
    return out[:3], out[3:]


def regressor_code(robot: Robot, *, prefix: str = "_y") -> RegressorCode:
    """``Y(q, q̇, q̈)`` of ``robot`` over its own joint symbols, as a code object.

    Raises
    ------
    ValueError
        A parameter of the robot (a transform, a gear ratio) is still symbolic.
    """
    r = robot.resolved()
    n = r.dof
    q, qd, qdd = list(r.q), list(r.qd), list(r.qdd)
    steps = joint_steps(r)
    bodies = spatial.bodies(r)
    b = Builder(prefix)
    motions = forward_motions(steps, q, qd, qdd, scale(-1, gravity_constants(r)), b)
    blocks: list[list[Column]] = []
    for motion, body in zip(motions, bodies, strict=True):
        # The body's motion in O_i = F_i · after_i, where its parameters are defined.
        x = spatial.motion_transform(body.after)
        vel = _times(constants(x), [*motion.w, *motion.v])
        acc = _times(constants(x), [*motion.dw, *motion.a])
        w, u = b.vector(vel[:3]), b.vector(vel[3:])
        alpha, a = b.vector(acc[:3]), b.vector(acc[3:])
        columns = []
        for col in _wrench_columns(w, u, alpha, a):
            moment, force = _to_joint_frame(x, col)
            columns.append((b.vector(moment), b.vector(force)))
        blocks.append(columns)
    rows: list[list[sp.Expr]] = [[sp.Integer(0)] * (10 * n) for _ in range(n)]
    # Backward: the columns of every body j >= i, in F_i, give row i; then on to F_{i-1}.
    for i in range(n - 1, -1, -1):
        st = steps[i]
        for j in range(i, n):
            for k, (moment, force) in enumerate(blocks[j]):
                rows[i][10 * j + k] = st.sign * (moment if st.revolute else force)[st.axis]
        if i == 0:
            break
        for j in range(i, n):
            moved = []
            for moment, force in blocks[j]:
                if motions[i].trig is not None:
                    c, s = motions[i].trig
                    moment = axis_rotation(st.axis, c, s, moment, inverse=False)
                    force = axis_rotation(st.axis, c, s, force, inverse=False)
                else:
                    shift = scale(st.sign * q[i], unit(st.axis))
                    moment = add(moment, cross(shift, force))
                force = b.vector(matvec(st.rot, b.vector(force)))
                moment = b.vector(add(matvec(st.rot, b.vector(moment)), cross(st.pos, force)))
                moved.append((moment, force))
            blocks[j] = moved
    drives = []
    if r.has_friction:
        drives += [[qd[i] if k == i else 0 for k in range(n)] for i in range(n)]
        drives += [[sp.sign(qd[i]) if k == i else 0 for k in range(n)] for i in range(n)]
    if r.has_armature:
        for i, j in enumerate(r.joints):
            gear = sp.Float(float(sp.sympify(j.gear_ratio)) ** 2)
            drives.append([gear * qdd[i] if k == i else 0 for k in range(n)])
    for column in drives:
        for i in range(n):
            rows[i].append(sp.sympify(column[i]))
    return RegressorCode(tuple(b.definitions), tuple(tuple(row) for row in rows))


def _decimal(x: sp.Float) -> sp.Expr:
    """A float of the chain's constants as the short decimal it came from (0.2, not
    0.2000000000000000111), where it is one to 1e-12."""
    value = float(x)
    for places in range(13):
        rounded = round(value, places)
        if abs(rounded - value) <= 1e-12 * max(1.0, abs(value)):
            return sp.Rational(str(Fraction(repr(rounded))))
    return x


def regressor_matrix(robot: Robot) -> sp.Matrix:
    """``Y(q, q̇, q̈)`` (n × p) as readable expressions: expanded, the chain's constants as
    the decimals they were, each entry in the canonical angle-sum form of
    :func:`~robomodel.symbolic.trigonometric.compact` (for small robots: the expressions of a
    6-7 axis arm are long; generate code from :func:`regressor_code` instead)."""
    r = robot.resolved()
    angles = [j.symbol for j in r.joints if j.kind == "revolute"]
    rows = regressor_code(r).expressions()
    out = []
    for row in rows:
        out.append([compact(e.replace(lambda x: x.is_Float, _decimal), angles) for e in row])
    return sp.Matrix(out)
