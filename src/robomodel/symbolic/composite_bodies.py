"""The mass matrix with symbols: ``M(q)`` by the composite-rigid-body algorithm
(:func:`mass_matrix`), as sympy expressions over named intermediates.

The algorithm is Featherstone's (*Rigid Body Dynamics Algorithms*, 2008, ch. 6), evaluated
on sympy symbols for the joint variables, with every constant of the chain folded in as a
number. A backward pass gathers each subtree into one composite body,
``I^c_i = I_i + X_{i+1}ᵀ I^c_{i+1} X_{i+1}``; then for each joint ``F = I^c_i S_i``,
``M_ii = S_iᵀ F``, and walking towards the base ``F ← X_{j+1}ᵀ F``, ``M_ij = S_jᵀ F``. That
is O(n²) where n Newton–Euler passes (one per column of M) are O(n²) with a larger
constant: for a general 7-axis arm about a quarter of their operations, which is why
:mod:`robomodel.compiled.kernel_plan` takes M from here when that is shorter.

Three choices keep the code short, beside those of :mod:`robomodel.symbolic.recursive_code`
(the joint frames ``F_i``, named intermediates, snapped constants):

* A composite body is carried as its ten inertial parameters in ``F_i``: the mass, the
  first moment ``h = m c`` and the rotational inertia about ``F_i``'s origin, not as a 6x6
  matrix. A rotation about a coordinate axis changes two entries of ``h`` and five of the
  inertia (15 operations through the double angle), a shift along one axis five.
* The constant transform between two joints is applied factor by factor, as the robot's
  own elementary rotations and shifts (consecutive shifts gathered, consecutive rotations
  about one axis merged): a right angle folds to a permutation, and a rotation that is no
  right angle (an xArm's 1.5708 rad) costs one axis rotation rather than a general one.
* The motion subspace ``S_i`` is a signed unit axis in ``F_i``: ``F = I^c_i S_i`` is a
  column of the composite inertia and ``M_ij`` one component of ``F``; only the
  components that a later entry reads are kept (the kernel drops the rest).

Examples
--------
>>> from robomodel.description.robot_file import load_robot
>>> robot = load_robot("mp5")
>>> code = mass_matrix(robot)
>>> len(code.upper)  # the upper triangle, row by row
15
>>> m = code.matrix({s: 0 for s in robot.q})
>>> round(float(m[2][2]), 6)  # the lift moves links 3 to 5: their masses, kg
70.0
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import sympy as sp

from robomodel.description.robot import Robot
from robomodel.symbolic.recursive_code import (
    PLANE,
    SNAP,
    Builder,
    Step,
    Vector,
    axis_rotation,
    constant,
    cross,
    drives,
    expand,
    joint_steps,
    snapped,
)

__all__ = ["CrbaCode", "folds_exactly", "mass_matrix"]

_AXES = {"x": 0, "y": 1, "z": 2}


@dataclass(frozen=True)
class CrbaCode:
    """M(q)'s upper triangle as a code object: named intermediates and the outputs.

    Attributes
    ----------
    n : int
        Joints.
    definitions : tuple of (sympy.Symbol, sympy.Expr)
        Intermediate results in evaluation order; each refers only to the joint positions
        (and run-time parameters) and to names defined before it.
    upper : tuple of ((int, int), sympy.Expr)
        ``((j, k), M_jk)`` for ``k ≥ j``, row by row (kg·m² between revolute joints, kg
        between prismatic ones, kg·m between one of each).
    """

    n: int
    definitions: tuple[tuple[sp.Symbol, sp.Expr], ...]
    upper: tuple[tuple[tuple[int, int], sp.Expr], ...]

    def expressions(self) -> list[sp.Expr]:
        """The upper triangle's entries with every name replaced by its definition (for
        checks on small robots)."""
        return expand(self.definitions, [e for _, e in self.upper])

    def matrix(self, values: Mapping[sp.Symbol, sp.Expr]) -> list[list[sp.Expr]]:
        """M (n x n, symmetric) at ``values`` of the joint positions (and parameters),
        evaluating the names in order."""
        known = {s: sp.sympify(v) for s, v in values.items()}
        for name, value in self.definitions:
            known[name] = value.xreplace(known)
        out = [[sp.Integer(0)] * self.n for _ in range(self.n)]
        for (j, k), e in self.upper:
            out[j][k] = out[k][j] = sp.sympify(e).xreplace(known)
        return out


@dataclass(frozen=True)
class _Body:
    """A rigid body's ten inertial parameters in one frame: mass (kg), first moment
    ``h = m c`` (kg·m) and the rotational inertia about the frame's origin (kg·m², 3x3
    symmetric, both triangles held)."""

    mass: sp.Expr
    first: Vector
    inertia: list


@dataclass(frozen=True)
class _Turn:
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
    def of(cls, b: Builder, axis: int, cos: sp.Expr, sin: sp.Expr) -> _Turn:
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

    def body(self, b: Builder, body: _Body) -> _Body:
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
        return _Body(body.mass, first, out)

    def force(self, b: Builder, f: tuple[Vector, Vector]) -> tuple[Vector, Vector]:
        """``R n, R f``: a spatial force into the unrotated frame."""
        k, c, s = self.axis, self.cos, self.sin
        return (
            b.vector(axis_rotation(k, c, s, f[0], inverse=False)),
            b.vector(axis_rotation(k, c, s, f[1], inverse=False)),
        )


@dataclass(frozen=True)
class _Shift:
    """A change of origin to the point ``p`` (m) of the parent frame, axes unchanged."""

    p: Vector

    def body(self, b: Builder, body: _Body) -> _Body:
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
        return _Body(m, first, out)

    def force(self, b: Builder, f: tuple[Vector, Vector]) -> tuple[Vector, Vector]:
        """``n + p × f, f``."""
        n, lin = f
        return b.vector([x + y for x, y in zip(n, cross(self.p, lin), strict=True)]), lin


def folds_exactly(robot: Robot) -> bool:
    """Whether every number of ``robot`` survives as itself in the recursive passes: none is
    non-zero and below :data:`~robomodel.symbolic.recursive_code.SNAP` in magnitude (which
    the snapping of float residues would take as 0, a 1e-60 m offset say).

    Examples
    --------
    >>> from robomodel.description.robot_file import load_robot
    >>> folds_exactly(load_robot("mp5"))
    True
    """
    r = robot.resolved()
    values: list = []
    for link in r.links:
        values += [link.mass, *link.com, *link.inertia, link.joint.offset]
        values += [f.value for f in link.transform]
        values.append(link.joint.reflected_inertia)
    for value in values:
        v = sp.sympify(value)
        if v.free_symbols:
            continue
        x = abs(float(v))
        if 0 < x < SNAP:
            return False
    return True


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


class _Chain:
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
                        ops.append(_Shift(p))
                    continue
                c, s = _angle(value)
                if not (c == 1 and s == 0):
                    ops.append(_Turn.of(b, axis, c, s))
            self.links.append(ops)
        self.joints: list = []
        for st, qi in zip(steps, q, strict=True):
            if st.revolute:
                self.joints.append(_Turn.of(b, st.axis, sp.cos(qi), st.sign * sp.sin(qi)))
            else:
                shift = [sp.Integer(0)] * 3
                shift[st.axis] = st.sign * qi
                self.joints.append(_Shift(shift))

    def to_parent(self, i: int, b: Builder, x, what: str):
        """``x`` (a body or a spatial force) from ``F_i`` into ``F_{i-1}``: through joint
        i's own motion, then ``K_i`` from the child's end."""
        for op in (self.joints[i], *reversed(self.links[i])):
            x = getattr(op, what)(b, x)
        return x


def _add(b: Builder, own: _Body, child: _Body) -> _Body:
    """Two bodies in one frame as one."""
    inertia = [[sp.Integer(0)] * 3 for _ in range(3)]
    for r in range(3):
        for col in range(r, 3):
            value = b.name(own.inertia[r][col] + child.inertia[r][col])
            inertia[r][col] = inertia[col][r] = value
    first = b.vector([x + y for x, y in zip(own.first, child.first, strict=True)])
    return _Body(snapped(own.mass + child.mass), first, inertia)


def mass_matrix(
    robot: Robot, q: Sequence[sp.Expr] | None = None, *, prefix: str = "_c"
) -> CrbaCode:
    """The joint-space inertia matrix ``M(q)`` by the composite-rigid-body algorithm.

    M holds each joint's rotor inertia ``armature·gear_ratio²`` on its diagonal (see
    :class:`~robomodel.symbolic.recursive_code.Drive`), as the Newton–Euler pass does.

    Parameters
    ----------
    robot
        A description with every parameter numeric, or with the parameters left symbolic
        that a compiled model reads at run time.
    q : sequence of sympy.Expr, length n, optional
        Joint positions (rad | m); default the robot's own symbols ``robot.q``.
    prefix
        The intermediates are named ``{prefix}0, {prefix}1, ...``.

    Returns
    -------
    CrbaCode
        M's upper triangle (``n (n + 1) / 2`` entries) and the definitions of the names it
        uses.

    Raises
    ------
    ValueError
        ``q`` does not have n entries.
    """
    r = robot.resolved()
    n = r.dof
    q = [sp.sympify(x) for x in (r.q if q is None else q)]
    if len(q) != n:
        raise ValueError(f"q must have {n} entries")
    steps = joint_steps(r)
    b = Builder(prefix)
    chain = _Chain(r, steps, q, b)
    # The composite bodies, tip to base: each in its own joint frame F_i.
    composite: list[_Body | None] = [None] * n
    for i in range(n - 1, -1, -1):
        st = steps[i]
        own = _Body(st.mass, list(st.first_moment), [list(row) for row in st.inertia])
        if i == n - 1:
            composite[i] = own
        else:
            composite[i] = _add(b, own, chain.to_parent(i + 1, b, composite[i + 1], "body"))
    upper: dict[tuple[int, int], sp.Expr] = {}
    rotors = drives(r)
    for i in range(n - 1, -1, -1):
        st, body = steps[i], composite[i]
        axis = [sp.Integer(1 if k == st.axis else 0) for k in range(3)]
        if st.revolute:  # F = I^c S for S = (e_k, 0): a column of Ī and e_k × h
            force = ([body.inertia[k][st.axis] for k in range(3)], cross(axis, body.first))
            upper[i, i] = force[0][st.axis] + rotors[i].inertia
        else:  # S = (0, e_k): h × e_k and m e_k
            force = (cross(body.first, axis), [body.mass * x for x in axis])
            upper[i, i] = body.mass + rotors[i].inertia
        for j in range(i - 1, -1, -1):
            force = chain.to_parent(j + 1, b, force, "force")
            sj = steps[j]
            component = (force[0] if sj.revolute else force[1])[sj.axis]
            upper[j, i] = st.sign * sj.sign * component
    rows = tuple(((j, k), upper[j, k]) for j in range(n) for k in range(j, n))
    return CrbaCode(n, tuple(b.definitions), rows)
