"""Forward dynamics with symbols: ``q̈ = FD(q, q̇, τ)`` by the articulated-body algorithm
(:func:`forward_dynamics`), as sympy expressions.

The algorithm is Featherstone's (*Rigid Body Dynamics Algorithms*, 2008, ch. 7), evaluated on
sympy symbols for the joint variables, with every constant of the chain folded in as a float.
It is O(n) in the number of links, and needs neither the n² entries of M nor a
factorization: for a general 7-axis arm it is half the operations of M, h and a Cholesky
solve, which is why the compiled kernels of :mod:`robomodel.compiled.codegen` take the
forward dynamics from here when that is shorter. The joint frames, the naming of
intermediates and the snapping of constants that keep the expressions short are described in
:mod:`robomodel.symbolic.recursive_code`.

Examples
--------
>>> from robomodel.description.robot_file import load_robot
>>> robot = load_robot("mp5")
>>> fd = forward_dynamics(robot, qd=[0] * 5, tau=[0] * 5)  # let go at rest
>>> round(float(fd.expressions()[2].subs({s: 0 for s in robot.q})), 6)  # the lift falls, m/s²
-9.81
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import sympy as sp

from robomodel.core.errors import Error
from robomodel.description.robot import Robot
from robomodel.description.spatial import elementary
from robomodel.symbolic.recursive_code import (
    PLANE,
    SNAP,
    Builder,
    Step,
    add,
    axis_rotation,
    constant,
    cross,
    drives,
    expand,
    gravity_constants,
    joint_steps,
    matvec,
    scale,
    skew_rows,
    unit,
)

__all__ = ["AbaCode", "SingularChainError", "forward_dynamics"]

Spatial = list[sp.Expr]  # (ω, v) or (n, f): six components, angular first
Inertia = list[list[sp.Expr]]  # 6x6, symmetric: [[A, B], [Bᵀ, C]] with 3x3 blocks


class SingularChainError(Error, ValueError):
    """A pivot of the articulated-body algorithm is a constant that is not positive: the
    links beyond a joint have no inertia about its axis, M is singular at every state."""


@dataclass(frozen=True)
class AbaCode:
    """Joint accelerations as a code object: named intermediates, the outputs and the pivots.

    Attributes
    ----------
    definitions : tuple of (sympy.Symbol, sympy.Expr)
        Intermediate results in evaluation order; each expression refers only to the joint
        symbols (positions, velocities, forces) and to names defined before it.
    qdd : tuple of sympy.Expr
        ``q̈_i`` (rad/s² for a revolute joint, m/s² for a prismatic one) in the names.
    pivots : tuple of sympy.Expr
        ``D_i = Sᵢᵀ I^A_i S_i`` (kg·m² | kg), the articulated inertia of the subtree at
        joint i about its own axis, plus the joint's rotor inertia: the pivots of a
        factorization ``M = Lᵀ D L``, so M is positive definite exactly when every one is
        positive. A numeric kernel checks them.
    """

    definitions: tuple[tuple[sp.Symbol, sp.Expr], ...]
    qdd: tuple[sp.Expr, ...]
    pivots: tuple[sp.Expr, ...]

    def expressions(self) -> list[sp.Expr]:
        """``q̈`` with every name replaced by its definition (for checks on small robots)."""
        return expand(self.definitions, self.qdd)


@dataclass(frozen=True)
class _Joint:
    """One joint for the articulated-body pass: the constant ``K_i`` from ``F_{i-1}`` to
    just before the joint as a shift and axis rotations, and the joint's own motion."""

    rotations: tuple[tuple[int, float], ...]  # (axis, angle in rad), parent to child
    shift: tuple[float, ...]  # (3,) m: in F_{i-1} when shift_first, else just before the joint
    shift_first: bool
    offset: float  # added to sign·q: rad | m
    step: Step  # axis, sign, kind and the body's inertia in F_i (shared with the RNEA)


def _joints(robot: Robot, steps: list[Step]) -> list[_Joint]:
    """Each ``K_i = after_{i-1} · before_i`` written as one shift and a few axis rotations.

    On a symmetric 6x6 articulated inertia an axis rotation costs 56 operations and a shift
    27 per non-zero component, against some 300 for a general rotation and shift folded
    into one matrix, so the robot's own factors are kept. Shifts commute through rotations
    (with a rotated vector): all of them are gathered into one, put on whichever side has
    fewer non-zero components; before a prismatic joint it joins the joint's own shift.
    Consecutive rotations about one axis are merged, and one about a revolute joint's own
    axis right before it joins the joint angle (like the joint's offset).
    """
    axes = {"x": 0, "y": 1, "z": 2}
    out = []
    after: list = []
    for link, st in zip(robot.links, steps, strict=True):
        j = link.joint
        factors = [*after, *link.transform[: j.position]]
        after = list(link.transform[j.position + 1 :])
        rotations: list[tuple[int, float]] = []
        shift, turned = np.zeros(3), np.eye(3)
        for f in factors:
            axis, value = axes[f.axis], float(sp.sympify(f.value))
            if f.kind == "T":
                shift = shift + turned[:, axis] * value
                continue
            turned = turned @ elementary("R", f.axis, value)[:3, :3]
            if rotations and rotations[-1][0] == axis:
                value += rotations.pop()[1]
            rotations.append((axis, value))
        rotations = [
            (a, t) for a, t in rotations if abs(np.cos(t) - 1) > SNAP or abs(np.sin(t)) > SNAP
        ]
        offset = float(sp.sympify(j.offset))
        back = turned.T @ shift
        # A shift costs about the same per non-zero component, in one factor or several.
        front_cost = int(np.sum(np.abs(shift) > SNAP))
        back_cost = int(np.sum(np.abs(back) > SNAP))
        if st.revolute:
            first = front_cost <= back_cost
            if first and rotations and rotations[-1][0] == st.axis:
                offset += rotations.pop()[1]  # R_k(α) R_k(θ) = R_k(α + θ)
        else:
            back_cost = int(np.sum((np.abs(back) > SNAP) | (np.arange(3) == st.axis)))
            first = front_cost + 1 < back_cost
        out.append(
            _Joint(
                rotations=tuple(rotations),
                shift=tuple(float(x) for x in (shift if first else back)),
                shift_first=first,
                offset=offset,
                step=st,
            )
        )
    return out


class _Turn:
    """A rotation about a coordinate axis, with the products of its cosine and sine that
    rotating an inertia takes (named once for a joint angle, numbers for a constant one)."""

    def __init__(self, b: Builder, axis: int, cos: sp.Expr, sin: sp.Expr) -> None:
        self.axis, self.cos, self.sin = axis, cos, sin
        if isinstance(cos, sp.Number):
            c, s = float(cos), float(sin)
            self.cs, self.ss = constant(c * s), constant(s * s)
            self.s2, self.c2 = constant(2 * c * s), constant(c * c - s * s)
            self.c2h = constant((c * c - s * s) / 2)
        else:
            self.cs, self.ss = b.name(cos * sin), b.name(sin * sin)
            self.s2 = b.name(2 * self.cs)
            self.c2h = b.name(sp.Rational(1, 2) - self.ss)  # cos(2θ)/2
            self.c2 = b.name(2 * self.c2h)

    def motion(self, x: Spatial) -> Spatial:
        """Coordinates in the rotated frame: ``Rᵀ ω, Rᵀ v``."""
        c, s = self.cos, self.sin
        return [
            *axis_rotation(self.axis, c, s, x[:3], inverse=True),
            *axis_rotation(self.axis, c, s, x[3:], inverse=True),
        ]

    def force(self, f: Spatial) -> Spatial:
        """Back to the unrotated frame: ``R n, R f``."""
        c, s = self.cos, self.sin
        return [
            *axis_rotation(self.axis, c, s, f[:3], inverse=False),
            *axis_rotation(self.axis, c, s, f[3:], inverse=False),
        ]

    def inertia(self, b: Builder, m: Inertia) -> Inertia:
        """``Q I Qᵀ`` with ``Q = diag(R, R)``: back to the unrotated frame.

        Written per 2x2 block of the rotated plane through the double angle, 56 operations
        where two plain matrix products take about twice as many: a symmetric block
        ``[a b; b d]`` turns into ``a - t, d + t`` and ``cs (a - d) + cos 2θ b`` with
        ``t = s² (a - d) + sin 2θ b``; a general block also carries its antisymmetric part.
        """
        i, j = PLANE[self.axis]
        k, c, s = self.axis, self.cos, self.sin
        out = [list(row) for row in m]

        def put(r: int, col: int, value: sp.Expr) -> None:
            out[r][col] = out[col][r] = value

        for o in (0, 3):  # one index in the plane, the other on the axis: a rotated vector
            for a in (k, k + 3):
                xi, xj = m[o + i][a], m[o + j][a]
                put(o + i, a, c * xi - s * xj)
                put(o + j, a, s * xi + c * xj)
        for o in (0, 3):  # the symmetric blocks of the plane
            a, bb, d = m[o + i][o + i], m[o + i][o + j], m[o + j][o + j]
            h = b.name(a - d)  # named: a constant would otherwise distribute over it
            t = b.name(self.ss * h + self.s2 * bb)
            put(o + i, o + i, a - t)
            put(o + j, o + j, d + t)
            put(o + i, o + j, self.cs * h + self.c2 * bb)
        p, q, r, u = m[i][3 + i], m[i][3 + j], m[j][3 + i], m[j][3 + j]
        h, sigma, delta = b.name(p - u), b.name(q + r), b.name(q - r)
        t = b.name(self.ss * h + self.cs * sigma)
        even = b.name(self.cs * h + self.c2h * sigma)
        half = b.name(delta / 2)
        put(i, 3 + i, p - t)
        put(j, 3 + j, u + t)
        put(i, 3 + j, even + half)
        put(j, 3 + i, even - half)
        return out


class _Shift:
    """A change of origin to the point ``p`` (m) of the parent frame, axes unchanged."""

    def __init__(self, p: Sequence[sp.Expr]) -> None:
        self.p = list(p)

    def motion(self, x: Spatial) -> Spatial:
        """``ω, v + ω × p``."""
        return [*x[:3], *add(x[3:], cross(x[:3], self.p))]

    def force(self, f: Spatial) -> Spatial:
        """``n + p × f, f``."""
        return [*add(f[:3], cross(self.p, f[3:])), *f[3:]]

    def inertia(self, b: Builder, m: Inertia) -> Inertia:
        """``Xᵀ I X`` for ``X = [1 0; -P 1]``, ``P = [p]×``: ``C`` stays, ``B' = B + P C``
        and ``A' = A - B' P + P Bᵀ`` (zero entries of ``P`` dropped)."""
        pm = skew_rows(self.p)
        nz = [[(t, pm[r][t]) for t in range(3) if pm[r][t] != 0] for r in range(3)]
        cols = [[(t, pm[t][col]) for t in range(3) if pm[t][col] != 0] for col in range(3)]
        out = [list(row) for row in m]
        bp = [[sp.Integer(0)] * 3 for _ in range(3)]
        for r in range(3):
            for col in range(3):
                pc = sp.Add(*(v * m[3 + t][3 + col] for t, v in nz[r]))
                bp[r][col] = b.name(m[r][3 + col] + pc)
                out[r][3 + col] = out[3 + col][r] = bp[r][col]
        for r in range(3):
            for col in range(r, 3):
                value = (
                    m[r][col]
                    - sp.Add(*(bp[r][t] * v for t, v in cols[col]))
                    + sp.Add(*(v * m[col][3 + t] for t, v in nz[r]))
                )
                out[r][col] = out[col][r] = value
        return out


def _named_inertia(b: Builder, m: Inertia) -> Inertia:
    out = [list(row) for row in m]
    for r in range(6):
        for col in range(r, 6):
            out[r][col] = out[col][r] = b.name(m[r][col])
    return out


def forward_dynamics(
    robot: Robot,
    q: Sequence[sp.Expr] | None = None,
    qd: Sequence[sp.Expr] | None = None,
    tau: Sequence[sp.Expr] | None = None,
    *,
    gravity: bool = True,
    prefix: str = "_a",
) -> AbaCode:
    """Joint accelerations ``q̈ = M(q)⁻¹ (τ - C(q, q̇) q̇ - g(q) - F(q̇))`` by the articulated-body
    algorithm (Featherstone 2008, ch. 7), O(n) in the number of links.

    Three passes over the chain: velocities, velocity-product accelerations ``c_i`` and
    bias forces ``p_i`` from the base out; articulated inertias ``I^A_i`` and bias forces
    ``p^A_i`` from the tip in; accelerations from the base out. Every body's quantities are
    written in its joint frame ``F_i`` (see :mod:`robomodel.symbolic.recursive_code`), where
    the motion subspace is a signed unit axis: ``U_i = I^A_i S_i`` is a column of
    ``I^A_i``, ``D_i`` one entry of it, and ``I^a_i = I^A_i - U_i U_iᵀ / D_i`` is zero in
    that row and column. Between joints the constant transform is applied factor by factor
    (a shift and axis rotations, see ``_joints``), which on a 6x6 inertia is several times
    cheaper than one general rotation. Only the 21 independent entries of each symmetric
    inertia are named.

    A joint's drive (see :class:`~robomodel.symbolic.recursive_code.Drive`) enters as
    Featherstone's rotor inertia: its ``armature·gear_ratio²`` adds to ``D_i`` (``U_i``
    unchanged), so ``I^a_i S_i = U_i·inertia/D_i`` no longer vanishes and that joint's row
    and column are carried in full; the friction ``F_i(q̇_i)`` is taken off ``τ_i``.

    Parameters
    ----------
    robot
        A description with every parameter numeric.
    q, qd, tau : sequence of sympy.Expr, length n, optional
        Joint positions (rad | m), velocities (rad/s | m/s) and generalized forces
        (N·m | N); default the robot's symbols ``robot.q``, ``robot.qd``, ``robot.forces``.
    gravity
        Include gravity (the base accelerates upwards with ``-g``).
    prefix
        The intermediates are named ``{prefix}0, {prefix}1, ...``.

    Returns
    -------
    AbaCode
        ``qdd`` (n entries), the pivots ``D_i`` and the definitions of the names they use.

    Raises
    ------
    ValueError
        A parameter of the robot is still symbolic, or ``q``, ``qd``, ``tau`` do not have n
        entries each.
    SingularChainError
        A pivot is a constant that is not positive (massless links at the tip: M is then
        singular at every state, and the algorithm would divide by 0).
    """
    r = robot.resolved()
    q, qd, tau = _checked_inputs(r, q, qd, tau)
    joints = _joints(r, joint_steps(r))
    rotor = [d.inertia for d in drives(r)]
    # What drives the joint's motion: the applied force less the friction.
    tau = [t - d.friction(v) for t, d, v in zip(tau, drives(r), qd, strict=True)]
    b = Builder(prefix)
    path = _transforms(b, joints, q)
    cs, bias = _velocity_pass(b, joints, path, qd)
    pivots, inverse, gains, drive = _inertia_pass(b, joints, path, cs, bias, rotor, tau)
    g = gravity_constants(r)
    base = [_ZERO] * 3 + (scale(-1, g) if gravity else [_ZERO] * 3)
    qdd = _acceleration_pass(b, joints, path, cs, (gains, drive, inverse), rotor, base)
    return AbaCode(tuple(b.definitions), tuple(qdd), tuple(pivots))


_ZERO = sp.Integer(0)


def _checked_inputs(r: Robot, q, qd, tau) -> tuple[list, list, list]:
    """``q``, ``qd``, ``tau`` (default the robot's symbols) sympified, ``n`` entries each;
    the robot numeric."""
    r.require_numeric()  # its factors are gathered and merged as numbers
    n = r.dof
    q = list(r.q if q is None else q)
    qd = list(r.qd if qd is None else qd)
    tau = list(r.forces if tau is None else tau)
    if not len(q) == len(qd) == len(tau) == n:
        raise ValueError(f"q, qd and tau must have {n} entries each")
    q, qd, tau = ([sp.sympify(x) for x in v] for v in (q, qd, tau))
    return q, qd, tau


def _transforms(b: Builder, joints: list[_Joint], q: list) -> list[list]:
    """The transforms from F_{i-1} to F_i, parent to child: a shift, axis rotations, the
    joint."""
    path: list[list] = []
    for i, jt in enumerate(joints):
        st = jt.step
        angle = st.sign * q[i] + constant(jt.offset)
        parts: list = []
        shift = [constant(x) for x in jt.shift]
        if jt.shift_first and any(x != 0 for x in shift):
            parts.append(_Shift(shift))
        for axis, value in jt.rotations:
            parts.append(_Turn(b, axis, constant(np.cos(value)), constant(np.sin(value))))
        if st.revolute:
            if not jt.shift_first and any(x != 0 for x in shift):
                parts.append(_Shift(shift))
            parts.append(_Turn(b, st.axis, sp.cos(angle), sp.sin(angle)))
        else:
            if jt.shift_first:
                shift = [_ZERO] * 3
            shift[st.axis] = b.name(shift[st.axis] + angle)
            parts.append(_Shift(shift))
        path.append(parts)
    return path


def _to_child(b: Builder, parts: list, x: Spatial) -> Spatial:
    """A motion vector of the parent's frame in the child's, factor by factor, named."""
    for part in parts:
        x = b.vector(part.motion(x))
    return x


def _velocity_pass(b: Builder, joints: list[_Joint], path: list[list], qd: list):
    """Pass 1, base to tip: velocities v_i, ``c_i = v_i × S_i q̇_i`` and bias forces
    ``p_i = v_i ×* I_i v_i``; returns ``(c, p)``."""
    v: Spatial = [_ZERO] * 6
    cs: list[Spatial] = []
    bias: list[Spatial] = []
    for i, jt in enumerate(joints):
        st = jt.step
        rate = st.sign * qd[i]
        idx = st.axis if st.revolute else 3 + st.axis
        v = _to_child(b, path[i], v)
        v[idx] = b.name(v[idx] + rate)
        w, lin = v[:3], v[3:]
        joint = scale(rate, unit(st.axis))
        c = [*cross(w, joint), *cross(lin, joint)] if st.revolute else [_ZERO] * 3 + cross(w, joint)
        cs.append(b.vector(c))
        h, m, inertia = st.first_moment, st.mass, st.inertia
        p_ang = b.vector(add(matvec(inertia, w), cross(h, lin)))
        p_lin = b.vector(add(scale(m, lin), cross(w, h)))
        f_ang = add(cross(w, p_ang), cross(lin, p_lin))
        bias.append(b.vector([*f_ang, *cross(w, p_lin)]))
    return cs, bias


def _inertia_pass(b: Builder, joints, path, cs, bias, rotor, tau):
    """Pass 2, tip to base: ``I^A_i``, ``p^A_i``; the pivots ``D_i``, their inverses,
    the gains ``U_i / D_i`` and the drives ``sign·u_i``; ``I^a_i`` and ``p^a_i`` carried to
    the parent. Returns ``(pivots, inverses, gains, drives)``."""
    n = len(joints)
    inertias = [jt.step.spatial_inertia() for jt in joints]
    pivots: list[sp.Expr] = [_ZERO] * n
    inverse: list[sp.Expr] = [_ZERO] * n
    gains: list[Spatial] = [[]] * n  # U_i / D_i, with 1 at the joint's own entry
    drive: list[sp.Expr] = [_ZERO] * n  # sign·u_i = sign·τ_i - p^A_i[idx]
    for i in range(n - 1, -1, -1):
        st = joints[i].step
        idx = st.axis if st.revolute else 3 + st.axis
        ia = _named_inertia(b, inertias[i])
        pa = b.vector(bias[i])
        col = [ia[rr][idx] for rr in range(6)]
        # The rotor's inertia adds to the pivot only: D = Sᵀ I^A S + armature·gear_ratio².
        pivots[i] = col[idx] + rotor[i] if rotor[i] != 0 else col[idx]
        if isinstance(pivots[i], sp.Number) and not pivots[i] > 0:
            raise SingularChainError(
                f"joint {i + 1}: the links it carries have no inertia about its axis "
                "(the mass matrix is singular at every state)"
            )
        inverse[i] = b.name(1 / pivots[i])
        drive[i] = b.name(st.sign * tau[i] - pa[idx])
        if i == 0:
            gains[i] = col  # the base needs no I^a: q̈_1 = (u - Uᵀ a') / D directly
            break
        # Without a rotor U/D is 1 at the joint's own entry and I^a is zero in its row and
        # column; with one (D > Sᵀ U) neither holds and all six rows are carried.
        gains[i] = [
            sp.Integer(1) if rr == idx and rotor[i] == 0 else b.name(col[rr] * inverse[i])
            for rr in range(6)
        ]
        own_force = st.sign * tau[i] if rotor[i] == 0 else None
        small, child = _articulated(b, ia, pa, col, gains[i], cs[i], drive[i], idx, own_force)
        small, child = _to_parent(b, path[i], small, child)
        parent = inertias[i - 1]
        inertias[i - 1] = [[parent[x][y] + small[x][y] for y in range(6)] for x in range(6)]
        bias[i - 1] = add(bias[i - 1], child)
    return pivots, inverse, gains, drive


def _articulated(b: Builder, ia, pa, col, gain, c, drive, idx: int, own_force):
    """``I^a_i = I^A_i - U_i U_iᵀ / D_i`` and ``p^a_i = p^A_i + I^a_i c_i + U_i u_i / D_i``
    in the joint's frame. ``own_force`` (no rotor): ``Sᵀ p^a``, the joint's own force, and
    the joint's row and column are left out (zero); with a rotor all six are carried."""
    rest = [rr for rr in range(6) if rr != idx]
    rows = list(range(6)) if own_force is None else rest
    small = [[_ZERO] * 6 for _ in range(6)]
    for x in rows:
        for y in rows:
            if y >= x:
                small[x][y] = small[y][x] = b.name(ia[x][y] - col[x] * gain[y])
    child = [_ZERO] * 6
    for x in rows:
        terms = [small[x][y] * c[y] for y in rows if c[y] != 0]
        child[x] = b.name(pa[x] + sp.Add(*terms) + gain[x] * drive)
    if own_force is not None:
        # Sᵀ p^a = Sᵀ p^A + u = τ: exactly the joint's force, as I^a S = 0 exactly.
        child[idx] = own_force
    return small, child


def _to_parent(b: Builder, parts: list, small, child):
    """``I^a`` and ``p^a`` carried from the joint's frame to the parent's, factor by
    factor."""
    for k, part in enumerate(reversed(parts)):
        small = part.inertia(b, small)
        child = part.force(child)
        if k < len(parts) - 1:  # the last step goes unnamed into the parent's sums,
            small = _named_inertia(b, small)  # where its constants fold with the body's
            child = b.vector(child)
    return small, child


def _acceleration_pass(b: Builder, joints, path, cs, solved, rotor, acc: Spatial) -> list:
    """Pass 3, base to tip from the base's acceleration ``acc``: ``a'_i = X_i a_{i-1} +
    c_i``, ``q̈_i = (u_i - U_iᵀ a'_i) / D_i``; ``solved`` is ``(gains, drives, inverses)``."""
    gains, drive, inverse = solved
    qdd: list[sp.Expr] = [_ZERO] * len(joints)
    for i, jt in enumerate(joints):
        st = jt.step
        idx = st.axis if st.revolute else 3 + st.axis
        acc = _to_child(b, path[i], acc)
        acc = b.vector(add(acc, cs[i]))
        rest = [rr for rr in range(6) if rr != idx]
        if i == 0:
            dot = sp.Add(*(gains[0][rr] * acc[rr] for rr in range(6)))
            x = b.name((drive[0] - dot) * inverse[0])
            qdd[i] = st.sign * x
            acc[idx] = b.name(acc[idx] + x)
        elif rotor[i] != 0:
            # q̈_i = u/D - Σ (U/D)_r a'_r over all six: (U/D) is not 1 at the joint's entry.
            dot = sp.Add(*(gains[i][rr] * acc[rr] for rr in range(6)))
            x = b.name(drive[i] * inverse[i] - dot)
            qdd[i] = st.sign * x
            acc[idx] = b.name(acc[idx] + x)
        else:
            # a_i = a'_i + S q̈_i: its own entry is u/D - Σ (U/D)_r a'_r over the others.
            dot = sp.Add(*(gains[i][rr] * acc[rr] for rr in rest))
            own = b.name(drive[i] * inverse[i] - dot)
            qdd[i] = st.sign * (own - acc[idx])
            acc[idx] = own
    return qdd
