"""Exact derivatives of the dynamics with symbols: ``∂τ/∂q``, ``∂τ/∂q̇``, ``∂g/∂q`` and
``M = ∂τ/∂q̈``, by forward-mode differentiation of the symbolic recursive Newton–Euler pass
(:mod:`robomodel.symbolic.newton_euler`).

The pass is a code object: named intermediates ``s = f(x, ...)`` in evaluation order, then
the outputs ``τ_i``. Forward mode carries, for every name and every input ``x_j`` it depends
on, the name's derivative ``ds/dx_j = Σ_y ∂f/∂y · dy/dx_j`` (the sum over the names and
inputs ``y`` that ``f`` reads), itself a new named intermediate. Only the pairs that are not
structurally zero are made: a body's velocity depends on ``q_1..q_i`` and ``q̇_1..q̇_i``
alone, so the derivatives of the forward pass are a triangle, and the backward pass adds
the bodies beyond ``i``; the result is ``O(n²)`` names, each a few operations, ready for
:class:`robomodel.compiled.kernel_plan.Kernel` with ``regroup=False`` and ``sympy.cse``.

Conventions: ``dtau_dq[i][j] = ∂τ_i/∂q_j`` (row i: output i, column j: input j), in
N·m/rad, N·m/m, N/rad or N/m by the joints' kinds, and ``∂τ_i/∂q̇_j`` per rad/s | m/s.
The joints' drives are in it as in the pass: the rotor inertia adds to M's diagonal (it
multiplies ``q̈_i``, so it is in ``∂τ/∂q̈`` only), viscous friction adds its coefficient to
``∂τ_i/∂q̇_i``, and Coulomb friction ``c·sign(q̇_i)`` has derivative 0: its derivative is
zero away from ``q̇_i = 0`` and undefined at it (a step), where it is taken as 0 as well.

Examples
--------
>>> from robomodel.description.robot_file import load_robot
>>> code = inverse_dynamics_derivatives(load_robot("pendulum2"))
>>> sorted(code.jacobians), len(code.jacobians["q"]), len(code.jacobians["q"][0])
(['q', 'qd'], 2, 2)
>>> dg = gravity_derivative(load_robot("pendulum2")).expressions("q")
>>> sp.simplify(dg - dg.T) == sp.zeros(2, 2)  # ∂g/∂q is the potential's Hessian: symmetric
True
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import sympy as sp

from robomodel.description.robot import Robot
from robomodel.symbolic import newton_euler
from robomodel.symbolic.recursive_code import Builder, expand

__all__ = [
    "DerivativeCode",
    "WITH_RESPECT_TO",
    "forward_mode",
    "gravity_derivative",
    "inverse_dynamics_derivatives",
    "mass_matrix",
    "rnea_derivatives",
]

WITH_RESPECT_TO = ("q", "qd", "qdd")

Definitions = Sequence[tuple[sp.Symbol, sp.Expr]]


@dataclass(frozen=True)
class DerivativeCode:
    """Jacobians of the generalized forces as a code object.

    Attributes
    ----------
    definitions : tuple of (sympy.Symbol, sympy.Expr)
        Intermediates in evaluation order (the pass's own, then their derivatives,
        interleaved); each refers to the joint symbols and to names before it.
    jacobians : dict of str to tuple of tuple of sympy.Expr
        ``jacobians["q"][i][j] = ∂τ_i/∂q_j`` (n × n), likewise ``"qd"`` and ``"qdd"``, for
        the inputs asked for, over the names.
    """

    definitions: tuple[tuple[sp.Symbol, sp.Expr], ...]
    jacobians: dict[str, tuple[tuple[sp.Expr, ...], ...]] = field(default_factory=dict)

    def outputs(self, which: str, array: str = "out") -> list[tuple[tuple[str, int], sp.Expr]]:
        """``((array, i*n + j), ∂τ_i/∂x_j)`` for ``x = which``, row-major, zeros left out
        (the caller zeroes the array): the outputs of a
        :class:`~robomodel.compiled.kernel_plan.Kernel`."""
        rows = self.jacobians[which]
        n = len(rows)
        pairs = [((i, j), e) for i, row in enumerate(rows) for j, e in enumerate(row)]
        return [((array, i * n + j), e) for (i, j), e in pairs if e != 0]

    def expressions(self, which: str) -> sp.Matrix:
        """The Jacobian ``which`` with every name replaced by its definition (for checks on
        small robots)."""
        rows = self.jacobians[which]
        flat = expand(self.definitions, [e for row in rows for e in row])
        n = len(rows)
        return sp.Matrix(n, len(flat) // max(n, 1), flat)


def _partial(f: sp.Expr, y: sp.Symbol) -> sp.Expr:
    """``∂f/∂y``, with the derivative of ``sign`` taken as 0 (Coulomb friction: 0 away from
    ``y = 0``, undefined at it)."""
    d = sp.diff(f, y)
    if d.has(sp.DiracDelta):
        d = d.replace(sp.DiracDelta, lambda *args: sp.Integer(0))
    return d


def forward_mode(
    definitions: Definitions,
    outputs: Sequence[sp.Expr],
    inputs: Sequence[sp.Symbol],
    prefix: str = "_d",
) -> tuple[list[tuple[sp.Symbol, sp.Expr]], list[list[sp.Expr]]]:
    """The Jacobian ``d outputs_i / d inputs_j`` of a code object, by forward mode.

    Parameters
    ----------
    definitions
        Named intermediates in evaluation order (``s = f(...)``).
    outputs
        Expressions over the names and the inputs.
    inputs
        The symbols to differentiate with respect to (every other symbol is a constant).
    prefix
        The derivatives are named ``{prefix}0, {prefix}1, ...``.

    Returns
    -------
    (list of (sympy.Symbol, sympy.Expr), list of list of sympy.Expr)
        ``definitions`` with the derivatives' names interleaved (each right after the name
        it differentiates), and the Jacobian (len(outputs) × len(inputs)) over them.
    """
    b = Builder(prefix)
    # tangent[s] = {j: ds/dx_j} for the j where it is not structurally zero.
    tangent: dict[sp.Symbol, dict[int, sp.Expr]] = {
        x: {j: sp.Integer(1)} for j, x in enumerate(inputs)
    }

    def derivative(f: sp.Expr) -> dict[int, sp.Expr]:
        terms: dict[int, list[sp.Expr]] = {}
        for y in sorted((s for s in f.free_symbols if s in tangent), key=str):
            p = _partial(f, y)
            if p == 0:
                continue
            for j, t in tangent[y].items():
                terms.setdefault(j, []).append(p * t)
        return {j: sp.Add(*terms[j]) for j in sorted(terms)}

    out: list[tuple[sp.Symbol, sp.Expr]] = []
    for s, f in definitions:
        out.append((s, f))
        start = len(b.definitions)
        named = {j: b.name(e) for j, e in derivative(f).items()}
        named = {j: e for j, e in named.items() if e != 0}
        out.extend(b.definitions[start:])
        if named:
            tangent[s] = named
    jacobian = []
    for e in outputs:
        d = derivative(sp.sympify(e))
        jacobian.append([d.get(j, sp.Integer(0)) for j in range(len(inputs))])
    return out, jacobian


def rnea_derivatives(
    robot: Robot,
    wrt: Sequence[str] = ("q", "qd"),
    *,
    qd: Sequence[sp.Expr] | None = None,
    qdd: Sequence[sp.Expr] | None = None,
    gravity: bool = True,
    friction: bool = True,
    prefix: str = "_d",
) -> DerivativeCode:
    """The Jacobians of ``τ = ID(q, q̇, q̈)`` (the recursive Newton–Euler pass of
    :func:`robomodel.symbolic.newton_euler.inverse_dynamics`) with respect to ``wrt``.

    Parameters
    ----------
    robot
        A description; parameters left symbolic stay symbols of the result (constants of
        the differentiation).
    wrt
        Any of ``"q"``, ``"qd"``, ``"qdd"`` (:data:`WITH_RESPECT_TO`).
    qd, qdd
        Passed to the pass (zeros drop terms: ``qd=[0]*n, qdd=[0]*n`` is gravity); default
        the robot's symbols.
    gravity, friction
        As in :func:`~robomodel.symbolic.newton_euler.inverse_dynamics`.
    prefix
        The pass's names are ``{prefix}r0 ...``, their derivatives ``{prefix}0 ...``.

    Raises
    ------
    ValueError
        ``wrt`` names something else.
    """
    unknown = [w for w in wrt if w not in WITH_RESPECT_TO]
    if unknown:
        raise ValueError(f"wrt: {unknown[0]!r} is none of {', '.join(WITH_RESPECT_TO)}")
    r = robot.resolved()
    code = newton_euler.inverse_dynamics(
        r, qd=qd, qdd=qdd, gravity=gravity, friction=friction, prefix=f"{prefix}r"
    )
    symbols = {"q": list(r.q), "qd": list(r.qd), "qdd": list(r.qdd)}
    inputs = [s for w in wrt for s in symbols[w]]
    definitions, jacobian = forward_mode(code.definitions, code.tau, inputs, prefix)
    n = r.dof
    jacobians = {
        w: tuple(tuple(row[k * n : (k + 1) * n]) for row in jacobian) for k, w in enumerate(wrt)
    }
    return DerivativeCode(tuple(definitions), jacobians)


def inverse_dynamics_derivatives(robot: Robot, *, prefix: str = "_d") -> DerivativeCode:
    """``∂τ/∂q`` and ``∂τ/∂q̇`` (``jacobians["q"]``, ``["qd"]``) at the robot's symbols
    ``q, q̇, q̈``, friction and rotor inertia included (see the module's conventions)."""
    return rnea_derivatives(robot, ("q", "qd"), prefix=prefix)


def gravity_derivative(robot: Robot, *, prefix: str = "_dg") -> DerivativeCode:
    """``∂g/∂q`` (``jacobians["q"]``, N·m/rad | N/m ...): the pass with ``q̇ = q̈ = 0``."""
    n = robot.dof
    zero = [0] * n
    return rnea_derivatives(robot, ("q",), qd=zero, qdd=zero, friction=False, prefix=prefix)


def mass_matrix(robot: Robot, *, prefix: str = "_dm") -> DerivativeCode:
    """``M(q) = ∂τ/∂q̈`` (``jacobians["qdd"]``, kg·m² | kg), rotor inertia on its diagonal:
    the pass without velocities, gravity and friction, differentiated along each ``q̈_j``
    (the pass per column of M, sharing its kinematics)."""
    zero = [0] * robot.dof
    return rnea_derivatives(robot, ("qdd",), qd=zero, gravity=False, friction=False, prefix=prefix)
