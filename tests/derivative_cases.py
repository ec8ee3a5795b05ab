"""The robots and the two independent references of the derivative tests: central
differences of the numeric Newton–Euler (:class:`robomodel.numeric.newton_euler_numeric.Chain`)
and Pinocchio's ``computeRNEADerivatives`` / ``computeABADerivatives`` with the joints'
friction added (Pinocchio's algorithms have none; its ``model.armature`` holds the rotors)."""

from __future__ import annotations

from functools import cache
from pathlib import Path

import numpy as np
import sympy as sp
from drives import coefficients, friction, with_drives
from robots import random_robot

from robomodel.description.robot import Robot
from robomodel.description.robot_file import load_robot
from robomodel.numeric.newton_euler_numeric import Chain

__all__ = [
    "QUICK",
    "SLOW",
    "central",
    "evaluate_code",
    "numeric_derivatives",
    "pinocchio_derivatives",
    "robot",
    "states",
]

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
QUICK = ["pendulum2", "mp5", "mp5-drives"]
SLOW = ["puma560", "panda-hand", "random7-drives"]


@cache
def robot(key: str) -> Robot:
    """One of :data:`QUICK` or :data:`SLOW`, resolved."""
    if key in ("pendulum2", "mp5"):
        return load_robot(key).resolved()
    if key == "mp5-drives":
        return with_drives(load_robot("mp5"), seed=4).resolved()
    if key == "puma560":
        return load_robot(EXAMPLES / "puma560.toml").resolved()
    if key == "panda-hand":
        from urdf_arms import urdf_path

        return load_robot(urdf_path("panda-hand"), tip="panda_hand").resolved()
    if key == "random7-drives":  # arbitrary angles (every float's digits), every drive term
        return with_drives(random_robot(31, 7, digits=None), seed=5).resolved()
    raise KeyError(key)


def evaluate_code(r: Robot, code, q, qd, qdd) -> dict[str, np.ndarray]:
    """Every Jacobian of a :class:`~robomodel.symbolic.derivatives.DerivativeCode` at a
    state, its names substituted in order (exact sympy arithmetic on floats: slow, for
    small robots)."""
    values = {s: sp.Float(float(x)) for s, x in zip(r.q, q, strict=True)}
    values.update({s: sp.Float(float(x)) for s, x in zip(r.qd, qd, strict=True)})
    values.update({s: sp.Float(float(x)) for s, x in zip(r.qdd, qdd, strict=True)})
    for name, expr in code.definitions:
        values[name] = sp.Float(float(expr.xreplace(values)))
    return {
        k: np.array([[float(sp.sympify(e).xreplace(values)) for e in row] for row in rows])
        for k, rows in code.jacobians.items()
    }


def states(n: int, count: int = 3, seed: int = 7) -> list[tuple[np.ndarray, ...]]:
    """``count`` random ``(q, q̇, q̈)`` within ±1.5, every ``|q̇_i| ≥ 0.1`` (Coulomb's sign is
    constant across the difference stencil)."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(count):
        q, qd, qdd = rng.uniform(-1.5, 1.5, size=(3, n))
        qd = np.where(np.abs(qd) < 0.1, 0.1 * np.sign(qd) + 0.1 * (qd == 0), qd)
        out.append((q, qd, qdd))
    return out


def central(f, x: np.ndarray, h: float = 3e-3) -> np.ndarray:
    """``∂f/∂x`` (columns: the inputs) by the sixth-order central difference
    ``(−f(x−3h) + 9 f(x−2h) − 45 f(x−h) + 45 f(x+h) − 9 f(x+2h) + f(x+3h)) / 60h``:
    truncation ~h⁶/140 · f⁽⁷⁾, round-off ~ε|f|/h, 1e-13 relative or better here; exact (to
    round-off) for a polynomial of degree ≤ 6, such as the dynamics in q̇ (use a large h)."""
    weights = {-3: -1, -2: 9, -1: -45, 1: 45, 2: -9, 3: 1}
    cols = [
        sum(w * f(x + k * h * e) for k, w in weights.items()) / (60 * h) for e in np.eye(len(x))
    ]
    return np.array(cols).T


def numeric_derivatives(r: Robot, q, qd, qdd) -> dict[str, np.ndarray]:
    """Every derivative by central differences of the numeric Chain, at ``(q, q̇, q̈)`` and,
    for forward dynamics, at ``τ = ID(q, q̇, q̈)``.

    In q̇ the rigid-body terms are quadratic and the friction ``viscous q̇ + coulomb sign(q̇)``
    is differentiated as the model's convention says (viscous on the diagonal, Coulomb's
    step 0 away from q̇ = 0): the differences in q̇ take Coulomb's term at the state's
    signs, with a step of 0.5, exact for a quadratic."""
    chain = Chain.from_robot(r)
    tau = chain.inverse_dynamics(q, qd, qdd)
    viscous, coulomb, _ = coefficients(r)
    held = coulomb * np.sign(qd)
    m = chain.mass_matrix(q)

    def rigid(x, acc):  # ID in q̇ with Coulomb held at the state's signs
        return chain.inverse_dynamics(q, x, acc, friction=False) + viscous * x + held

    zero = np.zeros(len(q))
    return {
        "tau": tau,
        "dtau_dq": central(lambda x: chain.inverse_dynamics(x, qd, qdd), q),
        "dtau_dqd": central(lambda x: rigid(x, qdd), qd, h=0.5),
        "dg_dq": central(lambda x: chain.inverse_dynamics(x, zero, zero), q),
        "M": m,
        "dqdd_dq": central(lambda x: chain.forward_dynamics(x, qd, tau), q),
        "dqdd_dqd": central(lambda x: np.linalg.solve(m, tau - rigid(x, zero)), qd, h=0.5),
        "dqdd_dtau": central(lambda x: chain.forward_dynamics(q, qd, x), tau, h=1.0),
    }


def pinocchio_derivatives(r: Robot, q, qd, qdd) -> dict[str, np.ndarray]:
    """Pinocchio's analytical derivatives of RNEA and ABA with the joints' friction
    ``F = viscous q̇ + coulomb sign(q̇)`` added: ``∂τ/∂q̇ += diag(viscous)``; forward dynamics
    is ``ABA(q, q̇, τ − F)``, so ``∂q̈/∂q̇ = ABA_v − M⁻¹ diag(viscous)``."""
    import pinocchio as pin
    from pinocchio_builder import pinocchio_model

    model, _ = pinocchio_model(r)
    data = model.createData()
    viscous = coefficients(r)[0]
    dq, dv, _ = (np.array(a) for a in pin.computeRNEADerivatives(model, data, q, qd, qdd))
    tau = pin.rnea(model, data, q, qd, qdd) + friction(r, qd)
    dg = np.array(pin.computeGeneralizedGravityDerivatives(model, data, q))
    fq, fv, minv = (
        np.array(a) for a in pin.computeABADerivatives(model, data, q, qd, tau - friction(r, qd))
    )
    minv = np.triu(minv) + np.triu(minv, 1).T  # Pinocchio fills the upper triangle
    return {
        "tau": tau,
        "dtau_dq": dq,
        "dtau_dqd": dv + np.diag(viscous),
        "dg_dq": dg,
        "dqdd_dq": fq,
        "dqdd_dqd": fv - minv @ np.diag(viscous),
        "dqdd_dtau": minv,
    }
