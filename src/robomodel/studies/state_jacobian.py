"""The Jacobian of the state derivative, for the implicit integrator
(``simulate(..., method="radau")``): which method a run takes, and ``∂ẏ/∂y`` exactly.

The state is ``y = (q, q̇, W[, W_f])``, the drives' work ``W`` and, where the robot has
friction, its work ``W_f`` carried along; its derivative ``ẏ = (q̇, q̈, q̇·Q, q̇·F)``, with
``q̈ = FD(q, q̇, Q(t, q, q̇))``. Its Jacobian is ::

    [[0,          I,             0],
     [∂q̈/∂q + M⁻¹ ∂Q/∂q,  ∂q̈/∂q̇ + M⁻¹ ∂Q/∂q̇,  0],
     [q̇ᵀ ∂Q/∂q,   Qᵀ + q̇ᵀ ∂Q/∂q̇,  0],
     [0,          Fᵀ + (q̇ ∘ viscous)ᵀ, 0]]

``∂q̈/∂q``, ``∂q̈/∂q̇`` and ``M⁻¹`` are forward dynamics' exact derivatives at the force the
run applies (:mod:`robomodel.compiled.derivatives_module`); ``∂Q/∂q``, ``∂Q/∂q̇`` are the
force's own dependence on the state (:func:`force_jacobian`): zero for constants and
expressions of ``t`` alone, the symbolic derivatives of force expressions (the model's
``g``, ``h`` in them through ``∂g/∂q``, ``∂h/∂q``, ``∂h/∂q̇``), a controller's own
``jacobian(t, q, qd)`` (:class:`~robomodel.studies.control.ComputedTorque`,
:class:`~robomodel.studies.control.PDGravity`), else central differences of the force
function. A drive clipped at its limit (``saturate``) has a zero row: the limit is constant.
Coulomb friction's ``c·sign(q̇)`` has derivative 0 away from rest.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import sympy as sp

from robomodel.compiled.derivatives_module import CompiledDerivatives, derivatives_of
from robomodel.compiled.model import CompiledModel
from robomodel.studies.forces import (
    TIME,
    Controller,
    SimulationError,
    forces_from,
    lambdified_force,
    model_terms,
    with_model_terms,
)

__all__ = [
    "METHODS",
    "ForceJacobian",
    "StateJacobian",
    "force_jacobian",
    "integration_method",
    "state_jacobian",
    "velocity_tolerances",
]

METHODS = ("dop853", "radau", "rk4")
"""``simulate``'s integrators: adaptive explicit DOP853 (the default), adaptive implicit
Radau IIA of order 5 with the exact Jacobian (stiff motions: a high-gain controller), and
classical RK4 with the fixed step ``dt``."""

ForceJacobian = Callable[[float, np.ndarray, np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]]
"""``(t, q, qd, Q) -> (∂Q/∂q, ∂Q/∂q̇)``, each (n, n), ``Q`` the force at the state."""

_DIFFERENCE_STEP = 6e-6
"""The central differences' relative step: about the cube root of the double's epsilon, the
error ``h² Q'''`` then some 1e-11 of the force's scale."""


def integration_method(method: str | None, dt: float | None) -> str:
    """The method a run takes: ``method``, or by default RK4 where a fixed step ``dt`` is
    given, else DOP853.

    Raises
    ------
    SimulationError
        An unknown method, RK4 without a step, an adaptive method with one
        (``argument="method"``).

    Examples
    --------
    >>> integration_method(None, None), integration_method(None, 1e-3)
    ('dop853', 'rk4')
    >>> integration_method("radau", None)
    'radau'
    """
    if method is None:
        return "rk4" if dt else "dop853"
    if method not in METHODS:
        raise SimulationError(
            f"must be one of {', '.join(METHODS)}, not {method!r}", argument="method"
        )
    if method == "rk4" and not dt:
        raise SimulationError("rk4 is the fixed step: give its step dt", argument="method")
    if method != "rk4" and dt:
        raise SimulationError(
            f"{method} is adaptive: leave out the fixed step dt (that is rk4's)",
            argument="method",
        )
    return method


def velocity_tolerances(
    jacobian: np.ndarray, n: int, rtol: float, atol: float
) -> tuple[np.ndarray, np.ndarray]:
    """Radau's absolute tolerances of the velocities, (n,) each in rad/s | m/s: where a run
    starts, and the most they are raised to where its Newton iteration is held by rounding.

    A gain Kp turns q's last digit into Kp·ulp of acceleration, so the velocities of a loop
    of bandwidth ω = sqrt(Kp) are fixed no finer than about ω·ulp(1): that is the start's
    floor (``atol`` where larger), ``ω_i = sqrt(max_j |∂q̈_i/∂q_j|)`` from ``jacobian`` (the
    state derivative's). Radau's Newton iteration must resolve them to κ times their
    tolerance (scipy's κ = max(10 ε/rtol, min(0.03, √rtol))): ``ulp(1)·ω_i/κ`` is the
    ceiling, where no iteration is held by the rounding.

    Examples
    --------
    >>> jac = np.zeros((3, 3)); jac[1, 0] = -1e12  # one joint, Kp = 1e12 (ω = 1e6 rad/s)
    >>> start, most = velocity_tolerances(jac, 1, 1e-10, 1e-12)
    >>> float(start[0]), float(most[0]) > 1e-6
    (2.220446049250313e-10, True)
    """
    bandwidth = np.sqrt(np.max(np.abs(jacobian[n : 2 * n, :n]), axis=1))
    eps = np.finfo(float).eps
    kappa = max(10 * eps / rtol, min(0.03, np.sqrt(rtol)))
    start = np.maximum(atol, eps * bandwidth)
    return start, np.maximum(start, eps * bandwidth / kappa)


class StateJacobian:
    """``∂ẏ/∂y`` of a run (see the module), from the simulated robot's exact derivatives and
    the force's Jacobian.

    Parameters
    ----------
    derivatives
        The simulated robot's :class:`CompiledDerivatives`.
    force
        ``(t, q, qd, Q) -> (∂Q/∂q, ∂Q/∂q̇)``.
    clip : ndarray, shape (n,), optional
        The drives' limits where the run clips the forces at them (their rows zero there).
    """

    def __init__(
        self, derivatives: CompiledDerivatives, force: ForceJacobian, clip: np.ndarray | None
    ) -> None:
        self.derivatives = derivatives
        self.force = force
        self.clip = None if clip is None or not np.isfinite(clip).any() else clip
        self.viscous = derivatives.viscous

    def __call__(
        self,
        t: float,
        q: np.ndarray,
        qd: np.ndarray,
        tau: np.ndarray,
        applied: np.ndarray,
        friction: np.ndarray | None,
    ) -> np.ndarray:
        """The Jacobian at ``(t, q, q̇)``: shape (2n + 1, 2n + 1), or (2n + 2, 2n + 2) with
        the work of friction.

        Parameters
        ----------
        tau
            The force at the state, N·m | N.
        applied
            The force the forward dynamics is evaluated under (``tau`` with the friction
            modes' correction where the steps follow Coulomb friction's stick and slip).
        friction
            The friction force at the state where the run carries its work, else None.

        Raises
        ------
        SingularMassMatrix
            M is not positive definite at the state.
        """
        n = len(q)
        jq, jqd = self.force(t, q, qd, tau)
        if self.clip is not None:  # a drive at its limit gives the limit: a constant
            free = (np.abs(tau) < self.clip).astype(float)[:, None]
            jq, jqd = free * jq, free * jqd
        dq, dqd, minv = self.derivatives.forward_dynamics_derivatives(q, qd, applied)
        width = 2 * n + 1 if friction is None else 2 * n + 2
        jac = np.zeros((width, width))
        jac[:n, n : 2 * n] = np.eye(n)
        jac[n : 2 * n, :n] = dq + minv @ jq
        jac[n : 2 * n, n : 2 * n] = dqd + minv @ jqd
        jac[2 * n, :n] = qd @ jq
        jac[2 * n, n : 2 * n] = tau + qd @ jqd
        if friction is not None:
            jac[2 * n + 1, n : 2 * n] = friction + qd * self.viscous
        return jac


def state_jacobian(
    model: CompiledModel, forces: Any, clip: np.ndarray | None
) -> tuple[StateJacobian, str]:
    """The run's :class:`StateJacobian` and a sentence saying how its force part is had.

    Parameters
    ----------
    model
        The simulated robot's compiled model (its derivatives are built on first use, then
        cached).
    forces
        What :func:`~robomodel.studies.simulation.simulate` was given as forces.
    clip
        As :class:`StateJacobian`'s.
    """
    derivatives = derivatives_of(model)
    force, note = force_jacobian(model, derivatives, forces)
    return StateJacobian(derivatives, force, clip), note


def force_jacobian(
    model: CompiledModel, derivatives: CompiledDerivatives, forces: Any
) -> tuple[ForceJacobian, str]:
    """``(∂Q/∂q, ∂Q/∂q̇)`` of ``forces`` as a function of ``(t, q, qd, Q)``, and how it is
    computed: ``"exact"`` or ``"central differences"`` (a callable without ``jacobian``).

    Parameters
    ----------
    model, derivatives
        The simulated robot's compiled model and derivatives (the model's terms ``g``,
        ``h`` in force expressions are this robot's).
    forces
        As :func:`~robomodel.studies.simulation.simulate` takes them.
    """
    n = model.n
    jacobian = getattr(forces, "jacobian", None)
    if isinstance(forces, Controller) and callable(jacobian):  # a controller knows its own

        def of_controller(t, q, qd, tau):
            dq, dqd = jacobian(t, q, qd)
            return np.asarray(dq, dtype=float), np.asarray(dqd, dtype=float)

        return of_controller, f"exact (the dynamics' derivatives, {type(forces).__name__}.jacobian)"
    spec = forces_from(forces, model.robot)
    if spec.kind == "constant":
        zero = np.zeros((n, n))
        return (lambda t, q, qd, tau: (zero, zero)), "exact (constant forces)"
    if spec.kind == "expression":
        symbolic = _expression_jacobian(model, derivatives, spec.value)
        if symbolic is not None:
            return symbolic, "exact (the dynamics' derivatives, the force expressions' own)"
    law = _force_function(model, spec)
    return _differenced(law, n), (
        "the dynamics' derivatives exact, the force's by central differences (it has no "
        "jacobian(t, q, qd))"
    )


def _force_function(model: CompiledModel, spec) -> Callable:
    """The force of ``spec`` as ``Q(t, q, qd)``: expressions lambdified with the model's
    terms."""
    spec = with_model_terms(spec, model)
    if spec.kind == "expression":
        return lambdified_force(model.robot, spec.value)
    return spec.value


def _differenced(law: Callable, n: int) -> ForceJacobian:
    """Central differences of ``law(t, q, qd)`` in each of the 2n state entries."""

    def jac(t, q, qd, tau):
        x = np.concatenate([q, qd]).astype(float)
        out = np.empty((n, 2 * n))
        for j in range(2 * n):
            h = _DIFFERENCE_STEP * max(1.0, abs(x[j]))
            up, down = x.copy(), x.copy()
            up[j] += h
            down[j] -= h
            f_up = np.asarray(law(t, up[:n], up[n:]), dtype=float)
            f_down = np.asarray(law(t, down[:n], down[n:]), dtype=float)
            out[:, j] = (f_up - f_down) / (up[j] - down[j])
        return out[:, :n], out[:, n:]

    return jac


def _heaviside(x: float, at_zero: float = 0.5) -> float:
    return 1.0 if x > 0 else 0.0 if x < 0 else at_zero


def _expression_jacobian(
    model: CompiledModel, derivatives: CompiledDerivatives, exprs
) -> ForceJacobian | None:
    """The force expressions differentiated once, symbolically, in q, q̇ and the model's
    terms ``g``, ``h`` (chained through ``∂g/∂q``, ``∂h/∂q``, ``∂h/∂q̇``); None where
    sympy's derivative cannot be evaluated as numbers (then differences are taken)."""
    robot, n = model.robot, model.n
    gravity, bias = model_terms(n)
    variables = [*robot.q, *robot.qd, *gravity, *bias]
    try:
        matrix = sp.Matrix(list(exprs)).jacobian(variables)
        matrix = matrix.replace(sp.DiracDelta, lambda *args: sp.S.Zero)  # d sign(x)/dx, away
        f = sp.lambdify(
            (TIME, robot.q, robot.qd, gravity, bias),
            matrix.tolist(),
            modules=[{"Heaviside": _heaviside}, "math"],
        )
    except Exception:  # noqa: BLE001 - any failure of sympy: differences instead
        return None
    used = matrix.free_symbols  # the terms' values the derivatives need
    value_g, value_h = bool(used & set(gravity)), bool(used & set(bias))
    chain_g = any(e != 0 for e in matrix[:, 2 * n : 3 * n])  # Q depends on g, h
    chain_h = any(e != 0 for e in matrix[:, 3 * n :])
    zeros = np.zeros(n)

    def jac(t, q, qd, tau):
        g = model.gravity(q) if value_g else zeros
        h = model.bias(q, qd) if value_h else zeros
        e = np.asarray(f(t, q, qd, g, h), dtype=float).reshape(n, 4 * n)
        dq, dqd = e[:, :n].copy(), e[:, n : 2 * n].copy()
        if chain_g:
            dq += e[:, 2 * n : 3 * n] @ derivatives.gravity_derivative(q)
        if chain_h:  # h = ID(q, q̇, 0), friction included
            dh_dq, dh_dqd = derivatives.inverse_dynamics_derivatives(q, qd, zeros)
            dq += e[:, 3 * n :] @ dh_dq
            dqd += e[:, 3 * n :] @ dh_dqd
        return dq, dqd

    try:  # evaluated once where it is built: a derivative math cannot take is found here
        jac(0.0, np.full(n, 0.1), np.full(n, 0.1), np.zeros(n))
    except Exception:  # noqa: BLE001
        return None
    return jac
