"""Recursive dynamics with symbols: ``τ = ID(q, q̇, q̈)`` by Newton–Euler
(:func:`inverse_dynamics`) and ``q̈ = FD(q, q̇, τ)`` by the articulated-body algorithm
(:func:`forward_dynamics`), as sympy expressions.

Newton–Euler is the algorithm of :mod:`robomodel.compiled.newton_euler`, evaluated on sympy symbols
for
the joint variables instead of numbers, with every constant of the chain (transforms,
motion axes, inertias) folded in as a float. Its cost is O(n) in the number of links, where
the Lagrange model's bias ``C q̇ + g`` from Christoffel symbols is O(n³): for a general
7-axis arm it is a few times fewer operations, which is why the compiled kernels of
:mod:`robomodel.compiled.codegen` take the bias and inverse dynamics from here when that is shorter.
The articulated-body algorithm is O(n) too, and needs neither the n² entries of M nor a
factorization: for the same arm it is half the operations of M, h and a Cholesky solve.

Two choices keep the expressions short:

* Every body's quantities are written in its **joint frame** ``F_i``, the frame right after
  the joint's own factor ``E_i(q_i)`` of the transform (``O_i = F_i · after_i``). There the
  motion subspace is a signed unit axis, the joint's motion is a rotation about (or a shift
  along) a coordinate axis, and everything between two joints folds into one constant
  transform ``K_i = after_{i-1} · before_i``.
* Every intermediate vector component is **named** (a symbol with its definition kept aside,
  a "code object" like :attr:`robomodel.symbolic.lagrange.SymbolicModel.definitions`): nothing is
  expanded, sizes grow linearly with the chain, and ``sympy.cse`` finds what is shared.
  Constants within 1e-13 of an integer (``cos(π/2)`` computed in floats, say) are taken as
  that integer, so the products with 0 and ±1 of axis-aligned robots drop out exactly.

Spatial vectors are ``(ω, v)`` (angular first), as in Featherstone's *Rigid Body Dynamics
Algorithms* (2008).

Examples
--------
>>> import numpy as np
>>> from robomodel.description.robot_file import load_robot
>>> robot = load_robot("mp5")
>>> code = inverse_dynamics(robot, qdd=[0] * 5)  # the bias h(q, q̇) = C q̇ + g
>>> zero = {s: 0 for s in (*robot.q, *robot.qd)}
>>> round(float(code.expressions()[2].subs(zero)), 6)  # holding the lift, N
686.7
>>> fd = forward_dynamics(robot, qd=[0] * 5, tau=[0] * 5)  # let go at rest
>>> round(float(fd.expressions()[2].subs({s: 0 for s in robot.q})), 6)  # the lift falls, m/s²
-9.81
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import sympy as sp

from robomodel.compiled.newton_euler import Chain
from robomodel.description.robot import Robot

__all__ = ["AbaCode", "RneaCode", "SingularChainError", "forward_dynamics", "inverse_dynamics"]

# A constant this close to an integer is that integer: float products of axis rotations leave
# residues such as 6e-17 for cos(π/2), and an exact 0 or ±1 drops out of the expressions.
_SNAP = 1e-13

Vector = list[sp.Expr]


@dataclass(frozen=True)
class RneaCode:
    """Generalized forces as a code object: named intermediates and the outputs.

    Attributes
    ----------
    definitions : tuple of (sympy.Symbol, sympy.Expr)
        Intermediate results in evaluation order; each expression refers only to the joint
        symbols and to names defined before it.
    tau : tuple of sympy.Expr
        ``τ_i`` (N·m for a revolute joint, N for a prismatic one) in terms of the names.
    """

    definitions: tuple[tuple[sp.Symbol, sp.Expr], ...]
    tau: tuple[sp.Expr, ...]

    def expressions(self) -> list[sp.Expr]:
        """``τ`` with every name replaced by its definition (large for long chains: for
        checks and small robots; code generation uses :attr:`definitions` directly)."""
        full: dict[sp.Symbol, sp.Expr] = {}
        for name, value in self.definitions:
            full[name] = value.xreplace(full)
        return [sp.sympify(t).xreplace(full) for t in self.tau]


def _constant(x: float) -> sp.Expr:
    r = round(x)
    return sp.Integer(r) if abs(x - r) < _SNAP else sp.Float(x)  # Float(x): all 53 bits


def _constants(a: np.ndarray) -> list:
    """A numeric array as nested lists of sympy numbers (snapped, see ``_SNAP``)."""
    if a.ndim == 1:
        return [_constant(float(x)) for x in a]
    return [_constants(row) for row in a]


@dataclass(frozen=True)
class _Step:
    """The constant data of one joint, everything in its joint frame ``F_i``."""

    rot: list  # R of K_i = [R p; 0 1], F_{i-1} -> F_i (3x3 sympy numbers)
    pos: list  # p of K_i (3,), m
    revolute: bool
    axis: int
    sign: int
    mass: sp.Expr  # kg
    first_moment: list  # h = m c (3,), kg·m, c the centre of mass in F_i
    inertia: list  # 3x3 rotational inertia about F_i's origin, kg·m²


def _steps(chain: Chain) -> list[_Step]:
    steps = []
    after = np.eye(4)
    for b in chain.bodies:
        k = after @ b.before
        # The spatial inertia moves from O_i to F_i through the constant after_i = [R p]:
        # I_F = Xᵀ I_O X with X the motion transform from F_i to O_i coordinates.
        rot, pos = b.after[:3, :3], b.after[:3, 3]
        px = np.array([[0.0, -pos[2], pos[1]], [pos[2], 0.0, -pos[0]], [-pos[1], pos[0], 0.0]])
        x = np.zeros((6, 6))
        x[:3, :3] = x[3:, 3:] = rot.T
        x[3:, :3] = -rot.T @ px
        inertia = x.T @ b.inertia @ x
        hx = inertia[:3, 3:]  # [h]× with h = m c
        h = np.array([hx[2, 1], hx[0, 2], hx[1, 0]])
        steps.append(
            _Step(
                rot=_constants(k[:3, :3]),
                pos=_constants(k[:3, 3]),
                revolute=b.kind == "R",
                axis=b.axis,
                sign=int(b.sign),
                mass=_constant(float(inertia[3, 3])),
                first_moment=_constants(h),
                inertia=_constants((inertia[:3, :3] + inertia[:3, :3].T) / 2),
            )
        )
        after = b.after
    return steps


class _Builder:
    """Names every non-trivial vector component, so that nothing is copied or expanded."""

    def __init__(self, prefix: str) -> None:
        self.prefix = prefix
        self.definitions: list[tuple[sp.Symbol, sp.Expr]] = []

    def name(self, expr: sp.Expr) -> sp.Expr:
        expr = sp.sympify(expr)
        if expr.is_Number:  # arithmetic on constants: snap it like the chain's own numbers
            return _constant(float(expr))
        if expr.is_Atom or (expr.is_Mul and len(expr.args) == 2 and expr.args[0] == -1):
            return expr  # a number, a symbol or its negative: nothing to share
        symbol = sp.Symbol(f"{self.prefix}{len(self.definitions)}", real=True)
        self.definitions.append((symbol, expr))
        return symbol

    def vector(self, exprs: Sequence[sp.Expr]) -> Vector:
        return [self.name(e) for e in exprs]


def _matvec(m: Sequence[Sequence[sp.Expr]], x: Vector) -> Vector:
    return [sp.Add(*(m[i][j] * x[j] for j in range(3) if m[i][j] != 0)) for i in range(3)]


def _unit(axis: int) -> Vector:
    return [sp.Integer(1 if k == axis else 0) for k in range(3)]


def _transpose(m: Sequence[Sequence[sp.Expr]]) -> list:
    return [[m[j][i] for j in range(3)] for i in range(3)]


def _cross(a: Vector, b: Vector) -> Vector:
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]


def _add(*vectors: Vector) -> Vector:
    return [sp.Add(*parts) for parts in zip(*vectors, strict=True)]


def _scale(c: sp.Expr, x: Vector) -> Vector:
    return [c * e for e in x]


def _axis_rotation(axis: int, cos: sp.Expr, sin: sp.Expr, x: Vector, inverse: bool) -> Vector:
    """``Rᵀ x`` (``inverse=True``) or ``R x`` for the rotation by the angle with ``cos`` and
    ``sin`` about coordinate ``axis``: only two components change."""
    i, j = [(1, 2), (2, 0), (0, 1)][axis]
    s = -sin if inverse else sin
    out = list(x)
    out[i] = cos * x[i] - s * x[j]
    out[j] = s * x[i] + cos * x[j]
    return out


def inverse_dynamics(
    robot: Robot,
    q: Sequence[sp.Expr] | None = None,
    qd: Sequence[sp.Expr] | None = None,
    qdd: Sequence[sp.Expr] | None = None,
    *,
    gravity: bool = True,
    prefix: str = "_r",
) -> RneaCode:
    """Generalized forces ``τ = M(q) q̈ + C(q, q̇) q̇ + g(q)`` by recursive Newton–Euler.

    Parameters
    ----------
    robot
        A description with every parameter numeric.
    q, qd, qdd : sequence of sympy.Expr, length n, optional
        Joint positions (rad | m), velocities and accelerations; default the robot's own
        symbols ``robot.q``, ``robot.qd``, ``robot.qdd``. Pass zeros to drop a term:
        ``qdd=[0] * n`` gives the bias ``h(q, q̇)``, ``qd=[0] * n, qdd=[0] * n`` gives ``g``.
    gravity
        Include gravity (the base accelerates upwards with ``-g``).
    prefix
        The intermediates are named ``{prefix}0, {prefix}1, ...``; two results that are used
        together need different prefixes.

    Returns
    -------
    RneaCode
        ``tau`` (n entries) and the definitions of the names it uses.

    Raises
    ------
    ValueError
        A parameter of the robot is still symbolic, or ``q``, ``qd``, ``qdd`` do not have n
        entries each.
    """
    r = robot.resolved()
    n = r.dof
    q = list(r.q if q is None else q)
    qd = list(r.qd if qd is None else qd)
    qdd = list(r.qdd if qdd is None else qdd)
    if not len(q) == len(qd) == len(qdd) == n:
        raise ValueError(f"q, qd and qdd must have {n} entries each")
    q, qd, qdd = ([sp.sympify(x) for x in v] for v in (q, qd, qdd))
    chain = Chain.from_robot(r)
    steps = _steps(chain)
    b = _Builder(prefix)
    zero: Vector = [sp.Integer(0)] * 3

    # Forward pass: velocity (w, v) and acceleration (dw, a) of each body in its F_i.
    w, v, dw = zero, zero, zero
    a = _scale(-1, _constants(chain.gravity)) if gravity else zero
    trig: list[tuple[sp.Expr, sp.Expr] | None] = []
    forces: list[tuple[Vector, Vector]] = []
    for i, st in enumerate(steps):
        rt = _transpose(st.rot)
        # Through the constant K_i: ω' = Rᵀ ω, v' = Rᵀ (v + ω × p), the same for (ω̇, a).
        v = b.vector(_matvec(rt, _add(v, _cross(w, st.pos))))
        w = b.vector(_matvec(rt, w))
        a = b.vector(_matvec(rt, _add(a, _cross(dw, st.pos))))
        dw = b.vector(_matvec(rt, dw))
        # Through the joint's own motion E_i(q_i), then add the joint's velocity.
        unit = _unit(st.axis)
        rate = st.sign * qd[i]
        if st.revolute:
            c, s = sp.cos(q[i]), st.sign * sp.sin(q[i])
            trig.append((c, s))
            w = _axis_rotation(st.axis, c, s, w, inverse=True)
            v = _axis_rotation(st.axis, c, s, v, inverse=True)
            dw = _axis_rotation(st.axis, c, s, dw, inverse=True)
            a = _axis_rotation(st.axis, c, s, a, inverse=True)
            joint_w = _scale(rate, unit)
            w = b.vector(_add(w, joint_w))
            v = b.vector(v)
            # a_i = X a_{i-1} + S q̈ + v_i × S q̇ (spatial cross product).
            dw = b.vector(_add(dw, _scale(st.sign * qdd[i], unit), _cross(w, joint_w)))
            a = b.vector(_add(a, _cross(v, joint_w)))
        else:
            trig.append(None)
            shift = _scale(st.sign * q[i], unit)
            w = b.vector(w)
            v = b.vector(_add(v, _cross(w, shift), _scale(rate, unit)))
            dw = b.vector(dw)
            joint_v = _scale(rate, unit)
            a = b.vector(
                _add(a, _cross(dw, shift), _scale(st.sign * qdd[i], unit), _cross(w, joint_v))
            )
        # f = I a + v ×* (I v), I = [[Ī, [h]×], [[h]×ᵀ, m]] about F_i's origin.
        h, m, inertia = st.first_moment, st.mass, st.inertia
        p_ang = b.vector(_add(_matvec(inertia, w), _cross(h, v)))
        p_lin = b.vector(_add(_scale(m, v), _cross(w, h)))
        f_ang = _add(_matvec(inertia, dw), _cross(h, a), _cross(w, p_ang), _cross(v, p_lin))
        f_lin = _add(_scale(m, a), _cross(dw, h), _cross(w, p_lin))
        forces.append((b.vector(f_ang), b.vector(f_lin)))

    # Backward pass: τ_i = Sᵀ f_i; f_{i-1} += X_iᵀ f_i (n = R n' + p × R f', f = R f').
    tau: list[sp.Expr] = [sp.Integer(0)] * n
    for i in range(n - 1, -1, -1):
        st = steps[i]
        f_ang, f_lin = forces[i]
        tau[i] = st.sign * (f_ang if st.revolute else f_lin)[st.axis]
        if i == 0:
            break
        rotated = trig[i]
        if rotated is not None:
            c, s = rotated
            f_ang = _axis_rotation(st.axis, c, s, f_ang, inverse=False)
            f_lin = _axis_rotation(st.axis, c, s, f_lin, inverse=False)
        else:
            shift = _scale(st.sign * q[i], _unit(st.axis))
            f_ang = _add(f_ang, _cross(shift, f_lin))
        f_lin = b.vector(_matvec(st.rot, b.vector(f_lin)))
        f_ang = _add(_matvec(st.rot, b.vector(f_ang)), _cross(st.pos, f_lin))
        parent_ang, parent_lin = forces[i - 1]
        forces[i - 1] = (b.vector(_add(parent_ang, f_ang)), b.vector(_add(parent_lin, f_lin)))
    return RneaCode(tuple(b.definitions), tuple(tau))


# ---- the articulated-body algorithm ------------------------------------------------------

Spatial = list[sp.Expr]  # (ω, v) or (n, f): six components, angular first
Inertia = list[list[sp.Expr]]  # 6x6, symmetric: [[A, B], [Bᵀ, C]] with 3x3 blocks

_PLANE = [(1, 2), (2, 0), (0, 1)]  # the coordinates a rotation about x, y, z mixes


class SingularChainError(ValueError):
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
        joint i about its own axis: the pivots of a factorization ``M = Lᵀ D L``, so M is
        positive definite exactly when every one is positive. A numeric kernel checks them.
    """

    definitions: tuple[tuple[sp.Symbol, sp.Expr], ...]
    qdd: tuple[sp.Expr, ...]
    pivots: tuple[sp.Expr, ...]

    def expressions(self) -> list[sp.Expr]:
        """``q̈`` with every name replaced by its definition (for checks on small robots)."""
        full: dict[sp.Symbol, sp.Expr] = {}
        for name, value in self.definitions:
            full[name] = value.xreplace(full)
        return [sp.sympify(x).xreplace(full) for x in self.qdd]


@dataclass(frozen=True)
class _Joint:
    """One joint for the articulated-body pass: the constant ``K_i`` from ``F_{i-1}`` to
    just before the joint as a shift and axis rotations, and the joint's own motion."""

    rotations: tuple[tuple[int, float], ...]  # (axis, angle in rad), parent to child
    shift: tuple[float, ...]  # (3,) m: in F_{i-1} when shift_first, else just before the joint
    shift_first: bool
    offset: float  # added to sign·q: rad | m
    step: _Step  # axis, sign, kind and the body's inertia in F_i (shared with the RNEA)


def _rotation(axis: int, angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    i, j = _PLANE[axis]
    r = np.eye(3)
    r[i, i] = r[j, j] = c
    r[i, j], r[j, i] = -s, s
    return r


def _joints(robot: Robot, steps: list[_Step]) -> list[_Joint]:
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
            turned = turned @ _rotation(axis, value)
            if rotations and rotations[-1][0] == axis:
                value += rotations.pop()[1]
            rotations.append((axis, value))
        rotations = [
            (a, t) for a, t in rotations if abs(np.cos(t) - 1) > _SNAP or abs(np.sin(t)) > _SNAP
        ]
        offset = float(sp.sympify(j.offset))
        back = turned.T @ shift
        # A shift costs about the same per non-zero component, in one factor or several.
        front_cost = int(np.sum(np.abs(shift) > _SNAP))
        back_cost = int(np.sum(np.abs(back) > _SNAP))
        if st.revolute:
            first = front_cost <= back_cost
            if first and rotations and rotations[-1][0] == st.axis:
                offset += rotations.pop()[1]  # R_k(α) R_k(θ) = R_k(α + θ)
        else:
            back_cost = int(np.sum((np.abs(back) > _SNAP) | (np.arange(3) == st.axis)))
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

    def __init__(self, b: _Builder, axis: int, cos: sp.Expr, sin: sp.Expr) -> None:
        self.axis, self.cos, self.sin = axis, cos, sin
        if isinstance(cos, sp.Number):
            c, s = float(cos), float(sin)
            self.cs, self.ss = _constant(c * s), _constant(s * s)
            self.s2, self.c2 = _constant(2 * c * s), _constant(c * c - s * s)
            self.c2h = _constant((c * c - s * s) / 2)
        else:
            self.cs, self.ss = b.name(cos * sin), b.name(sin * sin)
            self.s2 = b.name(2 * self.cs)
            self.c2h = b.name(sp.Rational(1, 2) - self.ss)  # cos(2θ)/2
            self.c2 = b.name(2 * self.c2h)

    def motion(self, x: Spatial) -> Spatial:
        """Coordinates in the rotated frame: ``Rᵀ ω, Rᵀ v``."""
        c, s = self.cos, self.sin
        return [
            *_axis_rotation(self.axis, c, s, x[:3], inverse=True),
            *_axis_rotation(self.axis, c, s, x[3:], inverse=True),
        ]

    def force(self, f: Spatial) -> Spatial:
        """Back to the unrotated frame: ``R n, R f``."""
        c, s = self.cos, self.sin
        return [
            *_axis_rotation(self.axis, c, s, f[:3], inverse=False),
            *_axis_rotation(self.axis, c, s, f[3:], inverse=False),
        ]

    def inertia(self, b: _Builder, m: Inertia) -> Inertia:
        """``Q I Qᵀ`` with ``Q = diag(R, R)``: back to the unrotated frame.

        Written per 2x2 block of the rotated plane through the double angle, 56 operations
        where two plain matrix products take about twice as many: a symmetric block
        ``[a b; b d]`` turns into ``a - t, d + t`` and ``cs (a - d) + cos 2θ b`` with
        ``t = s² (a - d) + sin 2θ b``; a general block also carries its antisymmetric part.
        """
        i, j = _PLANE[self.axis]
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


def _skew_rows(p: Sequence[sp.Expr]) -> list:
    """``[p]×`` as a 3x3 list: ``[p]× x = p × x``."""
    z = sp.Integer(0)
    return [[z, -p[2], p[1]], [p[2], z, -p[0]], [-p[1], p[0], z]]


class _Shift:
    """A change of origin to the point ``p`` (m) of the parent frame, axes unchanged."""

    def __init__(self, p: Sequence[sp.Expr]) -> None:
        self.p = list(p)

    def motion(self, x: Spatial) -> Spatial:
        """``ω, v + ω × p``."""
        return [*x[:3], *_add(x[3:], _cross(x[:3], self.p))]

    def force(self, f: Spatial) -> Spatial:
        """``n + p × f, f``."""
        return [*_add(f[:3], _cross(self.p, f[3:])), *f[3:]]

    def inertia(self, b: _Builder, m: Inertia) -> Inertia:
        """``Xᵀ I X`` for ``X = [1 0; -P 1]``, ``P = [p]×``: ``C`` stays, ``B' = B + P C``
        and ``A' = A - B' P + P Bᵀ`` (zero entries of ``P`` dropped)."""
        pm = _skew_rows(self.p)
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


def _named_inertia(b: _Builder, m: Inertia) -> Inertia:
    out = [list(row) for row in m]
    for r in range(6):
        for col in range(r, 6):
            out[r][col] = out[col][r] = b.name(m[r][col])
    return out


def _spatial_inertia(st: _Step) -> Inertia:
    """``[[Ī, [h]×], [[h]×ᵀ, m 1]]`` of the body about ``F_i``'s origin, as numbers."""
    hx = _skew_rows(st.first_moment)
    z = sp.Integer(0)
    out = [[z] * 6 for _ in range(6)]
    for r in range(3):
        for col in range(3):
            out[r][col] = st.inertia[r][col]
            out[r][3 + col] = out[3 + col][r] = hx[r][col]
        out[3 + r][3 + r] = st.mass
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
    """Joint accelerations ``q̈ = M(q)⁻¹ (τ - C(q, q̇) q̇ - g(q))`` by the articulated-body
    algorithm (Featherstone 2008, ch. 7), O(n) in the number of links.

    Three passes over the chain: velocities, velocity-product accelerations ``c_i`` and
    bias forces ``p_i`` from the base out; articulated inertias ``I^A_i`` and bias forces
    ``p^A_i`` from the tip in; accelerations from the base out. Every body's quantities are
    written in its joint frame ``F_i`` (see the module notes), where the motion subspace
    is a signed unit axis: ``U_i = I^A_i S_i`` is a column of ``I^A_i``, ``D_i`` one entry
    of it, and ``I^a_i = I^A_i - U_i U_iᵀ / D_i`` is zero in that row and column. Between
    joints the constant transform is applied factor by factor (a shift and axis rotations,
    see ``_joints``), which on a 6x6 inertia is several times cheaper than one general
    rotation. Only the 21 independent entries of each symmetric inertia are named.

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
    n = r.dof
    q = list(r.q if q is None else q)
    qd = list(r.qd if qd is None else qd)
    tau = list(r.forces if tau is None else tau)
    if not len(q) == len(qd) == len(tau) == n:
        raise ValueError(f"q, qd and tau must have {n} entries each")
    q, qd, tau = ([sp.sympify(x) for x in v] for v in (q, qd, tau))
    chain = Chain.from_robot(r)
    joints = _joints(r, _steps(chain))
    b = _Builder(prefix)
    zero = sp.Integer(0)

    # The transforms from F_{i-1} to F_i, parent to child: a shift, axis rotations, the joint.
    path: list[list] = []
    for i, jt in enumerate(joints):
        st = jt.step
        angle = st.sign * q[i] + _constant(jt.offset)
        parts: list = []
        shift = [_constant(x) for x in jt.shift]
        if jt.shift_first and any(x != 0 for x in shift):
            parts.append(_Shift(shift))
        for axis, value in jt.rotations:
            parts.append(_Turn(b, axis, _constant(np.cos(value)), _constant(np.sin(value))))
        if st.revolute:
            if not jt.shift_first and any(x != 0 for x in shift):
                parts.append(_Shift(shift))
            parts.append(_Turn(b, st.axis, sp.cos(angle), sp.sin(angle)))
        else:
            if jt.shift_first:
                shift = [zero] * 3
            shift[st.axis] = b.name(shift[st.axis] + angle)
            parts.append(_Shift(shift))
        path.append(parts)

    def to_child(i: int, x: Spatial) -> Spatial:
        for part in path[i]:
            x = b.vector(part.motion(x))
        return x

    # Pass 1: velocities v_i, c_i = v_i × S_i q̇_i and bias forces p_i = v_i ×* I_i v_i.
    v: Spatial = [zero] * 6
    cs: list[Spatial] = []
    bias: list[Spatial] = []
    for i, jt in enumerate(joints):
        st = jt.step
        rate = st.sign * qd[i]
        idx = st.axis if st.revolute else 3 + st.axis
        v = to_child(i, v)
        v[idx] = b.name(v[idx] + rate)
        w, lin = v[:3], v[3:]
        joint = _scale(rate, _unit(st.axis))
        if st.revolute:
            c = [*_cross(w, joint), *_cross(lin, joint)]
        else:
            c = [zero] * 3 + _cross(w, joint)
        cs.append(b.vector(c))
        h, m, inertia = st.first_moment, st.mass, st.inertia
        p_ang = b.vector(_add(_matvec(inertia, w), _cross(h, lin)))
        p_lin = b.vector(_add(_scale(m, lin), _cross(w, h)))
        f_ang = _add(_cross(w, p_ang), _cross(lin, p_lin))
        bias.append(b.vector([*f_ang, *_cross(w, p_lin)]))

    # Pass 2, tip to base: I^A_i, p^A_i; U_i / D_i, u_i; I^a_i and p^a_i to the parent.
    inertias = [_spatial_inertia(jt.step) for jt in joints]
    pivots: list[sp.Expr] = [zero] * n
    inverse: list[sp.Expr] = [zero] * n
    gains: list[Spatial] = [[]] * n  # U_i / D_i, with 1 at the joint's own entry
    drive: list[sp.Expr] = [zero] * n  # sign·u_i = sign·τ_i - p^A_i[idx]
    for i in range(n - 1, -1, -1):
        st = joints[i].step
        idx = st.axis if st.revolute else 3 + st.axis
        ia = _named_inertia(b, inertias[i])
        pa = b.vector(bias[i])
        col = [ia[rr][idx] for rr in range(6)]
        pivots[i] = col[idx]
        if isinstance(col[idx], sp.Number) and not col[idx] > 0:
            raise SingularChainError(
                f"joint {i + 1}: the links it carries have no inertia about its axis "
                "(the mass matrix is singular at every state)"
            )
        inverse[i] = b.name(1 / col[idx])
        drive[i] = b.name(st.sign * tau[i] - pa[idx])
        if i == 0:
            gains[i] = col  # the base needs no I^a: q̈_1 = (u - Uᵀ a') / D directly
            break
        gain = [sp.Integer(1) if rr == idx else b.name(col[rr] * inverse[i]) for rr in range(6)]
        gains[i] = gain
        rest = [rr for rr in range(6) if rr != idx]
        small = [[zero] * 6 for _ in range(6)]
        for x in rest:
            for y in rest:
                if y >= x:
                    small[x][y] = small[y][x] = b.name(ia[x][y] - col[x] * gain[y])
        c = cs[i]
        child = [zero] * 6
        for x in rest:
            terms = [small[x][y] * c[y] for y in rest if c[y] != 0]
            child[x] = b.name(pa[x] + sp.Add(*terms) + gain[x] * drive[i])
        # Sᵀ p^a = Sᵀ p^A + u = τ: exactly the joint's force, as I^a S = 0 exactly.
        child[idx] = st.sign * tau[i]
        for k, part in enumerate(reversed(path[i])):
            small = part.inertia(b, small)
            child = part.force(child)
            if k < len(path[i]) - 1:  # the last step goes unnamed into the parent's sums,
                small = _named_inertia(b, small)  # where its constants fold with the body's
                child = b.vector(child)
        parent = inertias[i - 1]
        inertias[i - 1] = [[parent[x][y] + small[x][y] for y in range(6)] for x in range(6)]
        bias[i - 1] = _add(bias[i - 1], child)

    # Pass 3, base to tip: a'_i = X_i a_{i-1} + c_i, q̈_i = (u_i - U_iᵀ a'_i) / D_i.
    acc: Spatial = [zero] * 3 + (_scale(-1, _constants(chain.gravity)) if gravity else [zero] * 3)
    qdd: list[sp.Expr] = [zero] * n
    for i, jt in enumerate(joints):
        st = jt.step
        idx = st.axis if st.revolute else 3 + st.axis
        acc = to_child(i, acc)
        acc = b.vector(_add(acc, cs[i]))
        rest = [rr for rr in range(6) if rr != idx]
        if i == 0:
            dot = sp.Add(*(gains[0][rr] * acc[rr] for rr in range(6)))
            x = b.name((drive[0] - dot) * inverse[0])
            qdd[i] = st.sign * x
            acc[idx] = b.name(acc[idx] + x)
        else:
            # a_i = a'_i + S q̈_i: its own entry is u/D - Σ (U/D)_r a'_r over the others.
            dot = sp.Add(*(gains[i][rr] * acc[rr] for rr in rest))
            own = b.name(drive[i] * inverse[i] - dot)
            qdd[i] = st.sign * (own - acc[idx])
            acc[idx] = own
    return AbaCode(tuple(b.definitions), tuple(qdd), tuple(pivots))
