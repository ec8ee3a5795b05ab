"""Recursive Newton–Euler with symbols: ``τ = ID(q, q̇, q̈)`` as sympy expressions.

The same algorithm as :mod:`robomodel.recursive`, evaluated on sympy symbols for the joint
variables instead of numbers, with every constant of the chain (transforms, motion axes,
inertias) folded in as a float. Its cost is O(n) in the number of links, where the Lagrange
model's bias ``C q̇ + g`` from Christoffel symbols is O(n³): for a general 7-axis arm it is
a few times fewer operations, which is why the compiled kernels of :mod:`robomodel.codegen`
take the bias and inverse dynamics from here when that is shorter.

Two choices keep the expressions short:

* Every body's quantities are written in its **joint frame** ``F_i``, the frame right after
  the joint's own factor ``E_i(q_i)`` of the transform (``O_i = F_i · after_i``). There the
  motion subspace is a signed unit axis, the joint's motion is a rotation about (or a shift
  along) a coordinate axis, and everything between two joints folds into one constant
  transform ``K_i = after_{i-1} · before_i``.
* Every intermediate vector component is **named** (a symbol with its definition kept aside,
  a "code object" like :attr:`robomodel.dynamics.SymbolicModel.definitions`): nothing is
  expanded, sizes grow linearly with the chain, and ``sympy.cse`` finds what is shared.
  Constants within 1e-13 of an integer (``cos(π/2)`` computed in floats, say) are taken as
  that integer, so the products with 0 and ±1 of axis-aligned robots drop out exactly.

Spatial vectors are ``(ω, v)`` (angular first), as in Featherstone's *Rigid Body Dynamics
Algorithms* (2008).

Examples
--------
>>> import numpy as np
>>> from robomodel.robotfile import load_robot
>>> robot = load_robot("mp5")
>>> code = inverse_dynamics(robot, qdd=[0] * 5)  # the bias h(q, q̇) = C q̇ + g
>>> zero = {s: 0 for s in (*robot.q, *robot.qd)}
>>> round(float(code.expressions()[2].subs(zero)), 6)  # holding the lift, N
686.7
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import sympy as sp

from robomodel.description import Robot
from robomodel.recursive import Chain

__all__ = ["RneaCode", "inverse_dynamics"]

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
