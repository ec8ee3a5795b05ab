"""Inverse dynamics with symbols: ``τ = ID(q, q̇, q̈)`` by recursive Newton–Euler
(:func:`inverse_dynamics`), as sympy expressions.

It is the algorithm of :mod:`robomodel.numeric.newton_euler_numeric`, evaluated on sympy symbols
for the joint variables instead of numbers, with every constant of the chain (transforms,
motion axes, inertias) folded in as a float. Its cost is O(n) in the number of links, where
the Lagrange model's bias ``C q̇ + g`` from Christoffel symbols is O(n³): for a general
7-axis arm it is a few times fewer operations, which is why the compiled kernels of
:mod:`robomodel.compiled.codegen` take the bias and inverse dynamics from here when that is
shorter. The joint frames, the naming of intermediates and the snapping of constants that
keep the expressions short are described in :mod:`robomodel.symbolic.recursive_code`.

Examples
--------
>>> from robomodel.description.robot_file import load_robot
>>> robot = load_robot("mp5")
>>> code = inverse_dynamics(robot, qdd=[0] * 5)  # the bias h(q, q̇) = C q̇ + g
>>> zero = {s: 0 for s in (*robot.q, *robot.qd)}
>>> round(float(code.expressions()[2].subs(zero)), 6)  # holding the lift, N
686.7
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import sympy as sp

from robomodel.description.robot import Robot
from robomodel.symbolic.recursive_code import (
    Builder,
    Vector,
    add,
    axis_rotation,
    cross,
    drives,
    expand,
    forward_motions,
    gravity_constants,
    joint_steps,
    matvec,
    scale,
    unit,
)

__all__ = ["RneaCode", "inverse_dynamics"]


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
        return expand(self.definitions, self.tau)


def inverse_dynamics(
    robot: Robot,
    q: Sequence[sp.Expr] | None = None,
    qd: Sequence[sp.Expr] | None = None,
    qdd: Sequence[sp.Expr] | None = None,
    *,
    gravity: bool = True,
    friction: bool = True,
    prefix: str = "_r",
) -> RneaCode:
    """Generalized forces ``τ = M(q) q̈ + C(q, q̇) q̇ + g(q) + F(q̇)`` by recursive
    Newton–Euler.

    The joints' drives are part of it: M holds each rotor's inertia
    ``armature·gear_ratio²`` on its diagonal, so ``τ_i`` gains that times ``q̈_i``, and
    ``F_i = viscous·q̇_i + coulomb·sign(q̇_i)`` (see
    :class:`~robomodel.symbolic.recursive_code.Drive`); a robot without them gives the
    rigid-body expressions unchanged.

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
    friction
        Include the friction ``F(q̇)``; ``False`` leaves the velocity terms a quadratic form
        in ``q̇`` (what the Coriolis matrix is polarized from).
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
    steps = joint_steps(r)
    g = gravity_constants(r)
    b = Builder(prefix)
    zero: Vector = [sp.Integer(0)] * 3

    # Forward pass: velocity (w, v) and acceleration (dw, a) of each body in its F_i.
    a0 = scale(-1, g) if gravity else zero
    motions = forward_motions(steps, q, qd, qdd, a0, b)
    trig = [m.trig for m in motions]
    forces: list[tuple[Vector, Vector]] = []
    for st, motion in zip(steps, motions, strict=True):
        w, v, dw, a = motion.w, motion.v, motion.dw, motion.a
        # f = I a + v ×* (I v), I = [[Ī, [h]×], [[h]×ᵀ, m]] about F_i's origin.
        h, m, inertia = st.first_moment, st.mass, st.inertia
        p_ang = b.vector(add(matvec(inertia, w), cross(h, v)))
        p_lin = b.vector(add(scale(m, v), cross(w, h)))
        f_ang = add(matvec(inertia, dw), cross(h, a), cross(w, p_ang), cross(v, p_lin))
        f_lin = add(scale(m, a), cross(dw, h), cross(w, p_lin))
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
            f_ang = axis_rotation(st.axis, c, s, f_ang, inverse=False)
            f_lin = axis_rotation(st.axis, c, s, f_lin, inverse=False)
        else:
            shift = scale(st.sign * q[i], unit(st.axis))
            f_ang = add(f_ang, cross(shift, f_lin))
        f_lin = b.vector(matvec(st.rot, b.vector(f_lin)))
        f_ang = add(matvec(st.rot, b.vector(f_ang)), cross(st.pos, f_lin))
        parent_ang, parent_lin = forces[i - 1]
        forces[i - 1] = (b.vector(add(parent_ang, f_ang)), b.vector(add(parent_lin, f_lin)))
    # The drives act on the joint variable alone: rotor inertia times q̈, and friction.
    for i, d in enumerate(drives(r)):
        if d.inertia != 0 and qdd[i] != 0:
            tau[i] = tau[i] + d.inertia * qdd[i]
        if friction:
            tau[i] = tau[i] + d.friction(qd[i])
    return RneaCode(tuple(b.definitions), tuple(tau))
