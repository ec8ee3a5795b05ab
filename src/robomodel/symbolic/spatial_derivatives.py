"""Exact derivatives of the inverse dynamics with symbols, by composite bodies:
``∂τ/∂q`` and ``∂τ/∂q̇`` of the recursive Newton–Euler pass in O(n) 6-vectors and one
transformed vector per pair of joints (:func:`inverse_dynamics_derivatives`).

The formulas are those of Carpentier and Mansard's analytical derivatives of the recursive
Newton–Euler algorithm (*Analytical Derivatives of Rigid Body Dynamics Algorithms*, RSS 2018),
derived again here for joint frames. In a fixed frame, moving joint ``j`` turns everything
beyond it: a body's velocity changes by ``S_j × v_k`` less ``u_j = S_j × v_{j-1}`` (the
parent's velocity does not turn), and its acceleration by ``S_j × a_k`` less
``w_j + u_j × v_k`` with ``w_j = S_j × a_{j-1} − u_j × v_{j-1}``. The parts that turn rigidly
change the forces by ``S_j ×* f`` and cancel against the turning axis ``S_i``; what is left
is linear in ``u_j`` and ``w_j`` with each body's inertia ``I_k`` and the rate of change of
its inertia, ``İ_k = v_k ×* I_k − I_k v_k ×``, summed over the bodies beyond a joint. With
the composite inertia ``I^c_i = Σ_{k≥i} I_k``, its rate ``İ^c_i``, the momentum
``H_i = Σ_{k≥i} I_k v_k`` and the force ``F_i = Σ_{k≥i} f_k`` (so ``τ_i = S_i · F_i``)::

    ρ_i = I^c_i S_i,   β_i = İ^c_i S_i − S_i ×* H_i
    j ≤ i:  ∂τ_i/∂q_j = −(ρ_i · w_j + β_i · u_j),   ∂τ_i/∂q̇_j = β_i · S_j − 2 ρ_i · u_j
    j > i:  ∂τ_i/∂q_j = S_i · φ_j,   φ_j = S_j ×* F_j − I^c_j w_j − İ^c_j u_j − u_j ×* H_j
            ∂τ_i/∂q̇_j = S_i · ψ_j,   ψ_j = İ^c_j S_j + S_j ×* H_j − 2 I^c_j u_j

Everything is written in the joint frames ``F_i`` of :mod:`robomodel.symbolic.recursive_code`,
where ``S_i`` is a signed unit axis, so ``S_i · x`` is one component and ``u_j`` a
permutation of ``v_j``. ``İ`` is again of an inertia's form (no mass, first moment
``ω × h + m v``, rotational part ``[ω]× Ī − Ī [ω]× + 2 (h·v) 1 − v hᵀ − h vᵀ``), so the
composites are gathered like the composite-rigid-body algorithm's
(:mod:`robomodel.symbolic.body_chain`). Per pair of joints the cost is one spatial force
moved one joint towards the base (two for ``j < i``) and a dot product, where forward mode
through the pass (:mod:`robomodel.symbolic.derivatives`) differentiates every body's
Newton–Euler equations per pair: for a 7-axis arm about half of its operations.

The conventions are :mod:`robomodel.symbolic.derivatives`'s (row i output i, column j input
j; the rotors' inertia only in M; viscous friction on ``∂τ/∂q̇``'s diagonal; Coulomb
friction's derivative 0).

Examples
--------
>>> import sympy as sp
>>> from robomodel.description.robot_file import load_robot
>>> from robomodel.symbolic import derivatives
>>> robot = load_robot("pendulum2")
>>> ours = inverse_dynamics_derivatives(robot).expressions("q")
>>> forward = derivatives.inverse_dynamics_derivatives(robot).expressions("q")
>>> values = dict(zip((*robot.q, *robot.qd, *robot.qdd), (0.3, -1.1, 0.7, 2.0, -0.5, 1.5)))
>>> float(max(abs(x) for x in (ours - forward).subs(values))) < 1e-12
True
"""

from __future__ import annotations

from collections.abc import Sequence

import sympy as sp

from robomodel.description.robot import Robot
from robomodel.symbolic.body_chain import Body, Chain, add_bodies
from robomodel.symbolic.derivatives import DerivativeCode
from robomodel.symbolic.recursive_code import (
    Builder,
    Vector,
    add,
    cross,
    drives,
    forward_motions,
    gravity_constants,
    joint_steps,
    matvec,
    scale,
    unit,
)

__all__ = ["coriolis_matrix", "inverse_dynamics_derivatives"]

Spatial = tuple[Vector, Vector]  # (angular, linear): (ω, v) of a motion, (n, f) of a force


def _motion_cross(x: Spatial, y: Spatial) -> Spatial:
    """``x × y`` of two motions."""
    return cross(x[0], y[0]), add(cross(x[0], y[1]), cross(x[1], y[0]))


def _force_cross(x: Spatial, f: Spatial) -> Spatial:
    """``x ×* f``: a motion's cross product with a force."""
    return add(cross(x[0], f[0]), cross(x[1], f[1])), cross(x[0], f[1])


def _dot(f: Spatial, x: Spatial) -> sp.Expr:
    """``f · x``, a force's work rate on a motion."""
    return sp.Add(*(a * b for a, b in zip((*f[0], *f[1]), (*x[0], *x[1]), strict=True)))


def _sum(*vectors: Spatial) -> Spatial:
    return add(*(v[0] for v in vectors)), add(*(v[1] for v in vectors))


def _scaled(c: sp.Expr, x: Spatial) -> Spatial:
    return scale(c, x[0]), scale(c, x[1])


def _named(b: Builder, x: Spatial) -> Spatial:
    return b.vector(x[0]), b.vector(x[1])


def _times(body: Body, x: Spatial) -> Spatial:
    """The body's spatial inertia times a motion: ``(Ī ω + h × v, m v + ω × h)``."""
    w, v = x
    return add(matvec(body.inertia, w), cross(body.first, v)), add(
        scale(body.mass, v), cross(w, body.first)
    )


def _rate(b: Builder, body: Body, x: Spatial) -> Body:
    """``İ = x ×* I − I x×``, the rate of change of the body's inertia under the motion ``x``
    (kept in its frame), as ten parameters: no mass, ``ḣ = ω × h + m v`` and
    ``[ω]× Ī − Ī [ω]× + 2 (h·v) 1 − v hᵀ − h vᵀ``."""
    w, v = x
    h, inertia = body.first, body.inertia
    wi = [cross(w, [inertia[r][c] for r in range(3)]) for c in range(3)]  # column c: ω × Ī_c
    hv = sp.Add(*(a * c for a, c in zip(h, v, strict=True)))
    out = [[sp.Integer(0)] * 3 for _ in range(3)]
    for r in range(3):
        for c in range(r, 3):
            # ([ω]× Ī)_rc − (Ī [ω]×)_rc = (ω × Ī_c)_r + (ω × Ī_r)_c (Ī symmetric)
            value = wi[c][r] + wi[r][c] - v[r] * h[c] - h[r] * v[c]
            if r == c:
                value += 2 * hv
            out[r][c] = out[c][r] = b.name(value)
    first = b.vector(add(cross(w, h), scale(body.mass, v)))
    return Body(sp.Integer(0), first, out)


def _axis(revolute: bool, axis: int, sign: int) -> Spatial:
    """The motion subspace ``S`` of a joint in its frame: a signed unit axis."""
    e, zero = scale(sign, unit(axis)), [sp.Integer(0)] * 3
    return (e, zero) if revolute else (zero, e)


def _pick(revolute: bool, axis: int, sign: int, f: Spatial) -> sp.Expr:
    """``S · f`` for the joint's ``S``: one component."""
    return sign * (f[0] if revolute else f[1])[axis]


def inverse_dynamics_derivatives(
    robot: Robot,
    *,
    qd: Sequence[sp.Expr] | None = None,
    qdd: Sequence[sp.Expr] | None = None,
    gravity: bool = True,
    friction: bool = True,
    wrt: Sequence[str] = ("q", "qd"),
    prefix: str = "_s",
) -> DerivativeCode:
    """``∂τ/∂q`` and ``∂τ/∂q̇`` (``jacobians["q"]``, ``["qd"]``) of ``τ = ID(q, q̇, q̈)`` by the
    composite formulas of the module.

    Parameters
    ----------
    robot
        A description; parameters left symbolic stay symbols of the result.
    qd, qdd
        The velocities and accelerations (zeros drop terms: ``qd=[0]*n, qdd=[0]*n`` gives
        ``∂g/∂q``); default the robot's symbols.
    gravity, friction
        As in :func:`robomodel.symbolic.newton_euler.inverse_dynamics`.
    wrt
        ``"q"``, ``"qd"`` or both: the Jacobians to make.
    prefix
        The intermediates are named ``{prefix}0, {prefix}1, ...``.

    Returns
    -------
    DerivativeCode
        The n × n Jacobians ``wrt`` over named intermediates (N·m/rad, N·m·s/rad ... by the
        joints' kinds).

    Raises
    ------
    ValueError
        ``wrt`` names something else.
    """
    unknown = [w for w in wrt if w not in ("q", "qd")]
    if unknown:
        raise ValueError(f"wrt: {unknown[0]!r} is neither 'q' nor 'qd'")
    r = robot.resolved()
    n = r.dof
    q = list(r.q)
    qd = [sp.sympify(x) for x in (r.qd if qd is None else qd)]
    qdd = [sp.sympify(x) for x in (r.qdd if qdd is None else qdd)]
    steps = joint_steps(r)
    b = Builder(prefix)
    zero: Vector = [sp.Integer(0)] * 3
    a0 = scale(-1, gravity_constants(r)) if gravity else zero
    motions = forward_motions(steps, q, qd, qdd, a0, b)
    chain = Chain(r, steps, q, b)
    joints = [(st.revolute, st.axis, st.sign) for st in steps]
    axes = [_axis(*j) for j in joints]
    # Each body's inertia, its rate, momentum and force, in its joint frame.
    bodies, rates, momenta, forces = [], [], [], []
    for st, m in zip(steps, motions, strict=True):
        body = Body(st.mass, list(st.first_moment), [list(row) for row in st.inertia])
        v, a = (m.w, m.v), (m.dw, m.a)
        momentum = _named(b, _times(body, v))
        bodies.append(body)
        rates.append(_rate(b, body, v))
        momenta.append(momentum)
        forces.append(_named(b, _sum(_times(body, a), _force_cross(v, momentum))))
    # The composites, tip to base.
    for i in range(n - 2, -1, -1):
        up = i + 1
        bodies[i] = add_bodies(b, bodies[i], chain.to_parent(up, b, bodies[up], "body"))
        rates[i] = add_bodies(b, rates[i], chain.to_parent(up, b, rates[up], "body"))
        momenta[i] = _named(b, _sum(momenta[i], chain.to_parent(up, b, momenta[up], "force")))
        forces[i] = _named(b, _sum(forces[i], chain.to_parent(up, b, forces[up], "force")))
    rho, beta, u, w, phi, psi = [], [], [], [], [], []
    for i, (m, s) in enumerate(zip(motions, axes, strict=True)):
        v, a = (m.w, m.v), (m.dw, m.a)
        ui = _motion_cross(s, v)  # a permutation of v's components: nothing to name
        if "q" in wrt:  # the parent's motion in F_i, turned about the axis
            parent_v = _named(b, _sum(v, _scaled(-qd[i], s)))
            parent_a = _named(b, _sum(a, _scaled(-qdd[i], s), _scaled(qd[i], ui)))
            turn = _motion_cross(s, parent_a)
            wi = _named(b, _sum(turn, _scaled(-1, _motion_cross(ui, parent_v))))
        sigma = _named(b, _times(rates[i], s))
        turned = _force_cross(s, momenta[i])
        rho.append(_named(b, _times(bodies[i], s)))
        beta.append(_named(b, _sum(sigma, _scaled(-1, turned))))
        u.append(ui)
        if "q" in wrt:
            w.append(wi)
            moved = [_force_cross(s, forces[i]), _times(bodies[i], wi), _times(rates[i], ui)]
            moved.append(_force_cross(ui, momenta[i]))
            phi.append(_sum(moved[0], *(_scaled(-1, x) for x in moved[1:])))
        psi.append(_sum(sigma, turned, _scaled(-2, _times(bodies[i], ui))))
    dq = [[sp.Integer(0)] * n for _ in range(n)]
    dqd = [[sp.Integer(0)] * n for _ in range(n)]
    for i in range(n):  # j ≤ i: ρ_i and β_i moved down to F_j
        r_i, b_i = rho[i], beta[i]
        for j in range(i, -1, -1):
            if j < i:
                r_i = _named(b, chain.to_parent(j + 1, b, r_i, "force"))
                b_i = _named(b, chain.to_parent(j + 1, b, b_i, "force"))
            if "q" in wrt:
                dq[i][j] = -(_dot(r_i, w[j]) + _dot(b_i, u[j]))
            dqd[i][j] = _pick(*joints[j], b_i) - 2 * _dot(r_i, u[j])
    for j in range(1, n):  # i < j: φ_j and ψ_j moved down to F_i
        s_j = _named(b, psi[j])
        p_j = _named(b, phi[j]) if "q" in wrt else None
        for i in range(j - 1, -1, -1):
            s_j = _named(b, chain.to_parent(i + 1, b, s_j, "force"))
            dqd[i][j] = _pick(*joints[i], s_j)
            if p_j is not None:
                p_j = _named(b, chain.to_parent(i + 1, b, p_j, "force"))
                dq[i][j] = _pick(*joints[i], p_j)
    if friction:
        for i, d in enumerate(drives(r)):
            if d.viscous != 0:
                dqd[i][i] = dqd[i][i] + d.viscous
    rows = {"q": tuple(map(tuple, dq)), "qd": tuple(map(tuple, dqd))}
    return DerivativeCode(tuple(b.definitions), {k: rows[k] for k in wrt})


def coriolis_matrix(robot: Robot, *, prefix: str = "_k") -> DerivativeCode:
    """The Coriolis matrix of the Christoffel symbols, ``C(q, q̇) = ½ ∂h/∂q̇`` with ``h`` the
    velocity terms alone (no gravity, no friction), held as ``jacobians["qd"]`` (row i,
    column j: ``C_ij``, N·m·s/rad ...).

    ``h = Σ_jk c_ijk q̇_j q̇_k`` with the Christoffel symbols ``c_ijk`` symmetric in ``j, k``,
    so ``∂h_i/∂q̇_j = 2 Σ_k c_ijk q̇_k = 2 C_ij``: the ``C`` with ``Ṁ − 2C`` skew-symmetric
    (Featherstone's and Pinocchio's ``computeCoriolisMatrix``), the velocity half of the
    derivatives above, where the Lagrange model's is O(n³) and polarizing ``h`` takes 2n
    Newton–Euler passes.

    Examples
    --------
    >>> from robomodel.description.robot_file import load_robot
    >>> robot = load_robot("pendulum2")
    >>> c = coriolis_matrix(robot).expressions("qd")
    >>> values = dict(zip((*robot.q, *robot.qd), (0.3, -1.1, 0.7, 2.0)))
    >>> h = c * sp.Matrix(robot.qd)  # C q̇ is the velocity terms
    >>> from robomodel.symbolic import newton_euler
    >>> ref = newton_euler.inverse_dynamics(
    ...     robot, qdd=[0, 0], gravity=False, friction=False).expressions()
    >>> max(abs(float((h[i] - ref[i]).subs(values))) for i in range(2)) < 1e-12
    True
    """
    zero = [0] * robot.dof
    half = inverse_dynamics_derivatives(
        robot, qdd=zero, gravity=False, friction=False, wrt=("qd",), prefix=prefix
    )
    rows = tuple(tuple(e / 2 for e in row) for row in half.jacobians["qd"])
    return DerivativeCode(half.definitions, {"qd": rows})
