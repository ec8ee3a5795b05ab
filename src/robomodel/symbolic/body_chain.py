"""The constant chain between the joints, and rigid bodies as ten inertial parameters: what the
backward passes of the symbolic recursive algorithms move from a child's joint frame into
its parent's (:mod:`robomodel.symbolic.composite_bodies`,
:mod:`robomodel.symbolic.spatial_derivatives`).

Three choices keep the code short, beside those of :mod:`robomodel.symbolic.recursive_code`
(the joint frames ``F_i``, named intermediates, snapped constants):

* A body (or a sum of bodies, or such a sum's rate of change) is carried as its ten inertial
  parameters in ``F_i``: the mass, the first moment ``h = m c`` and the rotational inertia
  about ``F_i``'s origin, not as a 6x6 matrix (:class:`Body`). A rotation about a coordinate
  axis changes two entries of ``h`` and five of the inertia (15 operations through the double
  angle), a shift along one axis five. Every map here is linear in the ten parameters.
* The constant transform between two joints is applied factor by factor, as the robot's own
  elementary rotations and shifts (consecutive shifts gathered, consecutive rotations about
  one axis merged): a right angle folds to a permutation, and a rotation that is no right
  angle (an xArm's 1.5708 rad) costs one axis rotation rather than a general one.
* Spatial forces ``(n, f)`` (moment about the origin first) move with the same factors
  (:meth:`Chain.to_parent`).

Examples
--------
>>> point = Body(2, [0, 0, 0], [[0] * 3 for _ in range(3)])  # 2 kg at the origin
>>> moved = Shift([1, 0, 0]).body(Builder("_x"), point)  # seen from 1 m along -x
>>> moved.first, moved.inertia[1][1], moved.inertia[2][2]  # m p (kg·m); m d² (kg·m²)
([2, 0, 0], 2, 2)
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import sympy as sp

from robomodel.description.robot import Robot
from robomodel.symbolic.recursive_code import (
    PLANE,
    Builder,
    Step,
    Vector,
    axis_rotation,
    constant,
    cross,
    snapped,
)

__all__ = ["Body", "Chain", "Shift", "Turn", "add_bodies"]

_AXES = {"x": 0, "y": 1, "z": 2}


@dataclass(frozen=True)
class Body:
    """A rigid body's ten inertial parameters in one frame: mass (kg), first moment
    ``h = m c`` (kg·m) and the rotational inertia about the frame's origin (kg·m², 3x3
    symmetric, both triangles held)."""

    mass: sp.Expr
    first: Vector
    inertia: list


@dataclass(frozen=True)
class Turn:
    """A rotation about coordinate ``axis`` with the products of its cosine and sine that
    rotating an inertia takes (numbers for a constant angle, names for a joint's)."""

    axis: int
    cos: sp.Expr
    sin: sp.Expr
    cs: sp.Expr  # cos·sin
    ss: sp.Expr  # sin²
    s2: sp.Expr  # sin 2θ
    c2: sp.Expr  # cos 2θ

    @classmethod
    def of(cls, b: Builder, axis: int, cos: sp.Expr, sin: sp.Expr) -> Turn:
        if isinstance(cos, sp.Number) and isinstance(sin, sp.Number):
            c, s = float(cos), float(sin)
            return cls(
                axis, cos, sin, constant(c * s), constant(s * s), constant(2 * c * s),
                constant(c * c - s * s),
            )  # fmt: skip
        cs, ss = b.name(cos * sin), b.name(sin * sin)
        return cls(axis, cos, sin, cs, ss, b.name(2 * cs), b.name(1 - 2 * ss))

    @property
    def quarter(self) -> bool:
        """A multiple of a right angle: the rotation only permutes and negates."""
        return self.cs == 0

    def body(self, b: Builder, body: Body) -> Body:
        """``R h`` and ``R I Rᵀ``: into the unrotated frame."""
        i, j = PLANE[self.axis]
        k, c, s, m = self.axis, self.cos, self.sin, body.inertia
        first = b.vector(axis_rotation(k, c, s, body.first, inverse=False))
        out = [list(row) for row in m]
        xi, xj = m[i][k], m[j][k]  # one index in the plane, the other on the axis
        out[i][k] = out[k][i] = b.name(c * xi - s * xj)
        out[j][k] = out[k][j] = b.name(s * xi + c * xj)
        a, bb, d = m[i][i], m[i][j], m[j][j]
        # Named unless the rotation only permutes: a constant would distribute over it.
        h = a - d if self.quarter else b.name(a - d)
        t = b.name(self.ss * h + self.s2 * bb)
        out[i][i] = b.name(a - t)
        out[j][j] = b.name(d + t)
        out[i][j] = out[j][i] = b.name(self.cs * h + self.c2 * bb)
        return Body(body.mass, first, out)

    def force(self, b: Builder, f: tuple[Vector, Vector]) -> tuple[Vector, Vector]:
        """``R n, R f``: a spatial force into the unrotated frame."""
        k, c, s = self.axis, self.cos, self.sin
        return (
            b.vector(axis_rotation(k, c, s, f[0], inverse=False)),
            b.vector(axis_rotation(k, c, s, f[1], inverse=False)),
        )


@dataclass(frozen=True)
class Shift:
    """A change of origin to the point ``p`` (m) of the parent frame, axes unchanged."""

    p: Vector

    def body(self, b: Builder, body: Body) -> Body:
        """``h + m p`` and the parallel-axis theorem about the new origin:
        ``I + 2 (p·u) 1 - p uᵀ - u pᵀ`` with ``u = h + m p / 2``."""
        p, m, h = self.p, body.mass, body.first
        u = [b.name(h[r] + m * p[r] / 2) if p[r] != 0 else h[r] for r in range(3)]
        first = [b.name(h[r] + m * p[r]) if p[r] != 0 else h[r] for r in range(3)]
        out = [list(row) for row in body.inertia]
        for r in range(3):
            others = [2 * p[t] * u[t] for t in range(3) if t != r and p[t] != 0]
            out[r][r] = b.name(sp.Add(body.inertia[r][r], *others))
            for col in range(r + 1, 3):
                value = body.inertia[r][col] - p[r] * u[col] - p[col] * u[r]
                out[r][col] = out[col][r] = b.name(value)
        return Body(m, first, out)

    def force(self, b: Builder, f: tuple[Vector, Vector]) -> tuple[Vector, Vector]:
        """``n + p × f, f``."""
        n, lin = f
        return b.vector([x + y for x, y in zip(n, cross(self.p, lin), strict=True)]), lin


def _angle(value: sp.Expr) -> tuple[sp.Expr, sp.Expr]:
    """``(cos, sin)`` of a constant angle (rad), snapped, or of an expression of the
    parameters."""
    v = sp.sympify(value)
    if v.free_symbols:
        return sp.cos(v), sp.sin(v)
    x = float(v)
    return constant(math.cos(x)), constant(math.sin(x))


def _factors(robot: Robot) -> list[list[tuple[str, int, sp.Expr]]]:
    """Each joint's constant ``K_i = after_{i-1} · before_i`` as the robot's own elementary
    factors, parent to child: ``("R", axis, angle)`` or ``("T", -1, (x, y, z))``.
    Consecutive shifts are gathered into one (they commute), consecutive rotations about
    one axis merged; the joint's offset is the last factor."""
    out = []
    after: list = []
    for link in robot.links:
        j = link.joint
        kind = "R" if j.kind == "revolute" else "T"
        offset = [] if sp.sympify(j.offset) == 0 else [(kind, j.axis, j.offset)]
        raw = [(f.kind, f.axis, f.value) for f in (*after, *link.transform[: j.position])]
        after = list(link.transform[j.position + 1 :])
        merged: list = []
        for kind, axis, value in [*raw, *offset]:
            k = _AXES[axis]
            if kind == "T":
                if merged and merged[-1][0] == "T":
                    shift = list(merged.pop()[2])
                else:
                    shift = [sp.Integer(0)] * 3
                shift[k] = shift[k] + sp.sympify(value)
                merged.append(("T", -1, tuple(shift)))
            elif merged and merged[-1][0] == "R" and merged[-1][1] == k:
                merged.append(("R", k, merged.pop()[2] + sp.sympify(value)))
            else:
                merged.append(("R", k, sp.sympify(value)))
        out.append(merged)
    return out


class Chain:
    """The constant transforms between the joints as turns and shifts, and each joint's
    own motion: what the backward passes apply, child to parent."""

    def __init__(self, robot: Robot, steps: Sequence[Step], q: Sequence[sp.Expr], b: Builder):
        self.links: list[list] = []
        for factors in _factors(robot):
            ops: list = []
            for kind, axis, value in factors:
                if kind == "T":
                    p = [snapped(x) for x in value]
                    if any(x != 0 for x in p):
                        ops.append(Shift(p))
                    continue
                c, s = _angle(value)
                if not (c == 1 and s == 0):
                    ops.append(Turn.of(b, axis, c, s))
            self.links.append(ops)
        self.joints: list = []
        for st, qi in zip(steps, q, strict=True):
            if st.revolute:
                self.joints.append(Turn.of(b, st.axis, sp.cos(qi), st.sign * sp.sin(qi)))
            else:
                shift = [sp.Integer(0)] * 3
                shift[st.axis] = st.sign * qi
                self.joints.append(Shift(shift))

    def to_parent(self, i: int, b: Builder, x, what: str):
        """``x`` (a body or a spatial force) from ``F_i`` into ``F_{i-1}``: through joint
        i's own motion, then ``K_i`` from the child's end."""
        for op in (self.joints[i], *reversed(self.links[i])):
            x = getattr(op, what)(b, x)
        return x


def add_bodies(b: Builder, own: Body, child: Body) -> Body:
    """Two bodies in one frame as one."""
    inertia = [[sp.Integer(0)] * 3 for _ in range(3)]
    for r in range(3):
        for col in range(r, 3):
            value = b.name(own.inertia[r][col] + child.inertia[r][col])
            inertia[r][col] = inertia[col][r] = value
    first = b.vector([x + y for x, y in zip(own.first, child.first, strict=True)])
    return Body(snapped(own.mass + child.mass), first, inertia)
