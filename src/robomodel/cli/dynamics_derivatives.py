"""``robomodel dynamics … --derivatives``: the exact derivatives of the dynamics at the
verb's state, as the JSON keys ``dtau_dq``, ``dtau_dqd``, ``dqdd_dq``, ``dqdd_dqd`` and
``dqdd_dtau`` (row i: output i, column j: input j) and their titles for the text output.

All five are at one state ``(q, q̇, q̈, τ)``: ``q̈`` is ``--qdd`` (else the accelerations
``--tau`` gives, else 0) and ``τ`` is ``--tau`` (else ``ID(q, q̇, q̈)``). ``--friction off``
takes the viscous coefficients off ``∂τ/∂q̇``'s diagonal and evaluates forward dynamics
under ``τ + F``, as the verb's ``qdd`` is (Coulomb friction contributes 0 either way).
"""

from __future__ import annotations

import numpy as np

from robomodel.cli.arguments import UsageError

__all__ = ["KEYS", "at", "titles"]

KEYS = ("dtau_dq", "dtau_dqd", "dqdd_dq", "dqdd_dqd", "dqdd_dtau")


def at(robot, model, q, qd, qdd, tau, removed, *, friction: bool) -> dict:
    """The five matrices at the verb's state (see the module), as lists of rows.

    ``model`` is the robot's CompiledModel (for the state's q̈ or τ), ``removed`` what
    ``--friction off`` takes out of τ (F(q̇), else 0).

    Raises
    ------
    UsageError
        M(q) is not positive definite: no accelerations, no derivatives of them.
    """
    from robomodel.compiled.derivatives_module import SingularMassMatrix, compile_derivatives

    d = compile_derivatives(robot)
    if tau is None:  # at the given accelerations (or none), with the forces they take
        qdd = np.zeros(robot.dof) if qdd is None else qdd
        tau = model.inverse_dynamics(q, qd, qdd) - removed
    try:
        dqdd_dq, dqdd_dqd, minv = d.forward_dynamics_derivatives(q, qd, tau + removed)
    except SingularMassMatrix:
        raise UsageError(
            "--derivatives: no accelerations at this q: M(q) is not positive definite"
        ) from None
    if qdd is None:
        qdd = model.forward_dynamics(q, qd, tau + removed)
    dtau_dq, dtau_dqd = d.inverse_dynamics_derivatives(q, qd, qdd)
    if not friction:
        viscous = np.diag(d.viscous)
        dtau_dqd = dtau_dqd - viscous
        dqdd_dqd = dqdd_dqd + minv @ viscous
    values = (dtau_dq, dtau_dqd, dqdd_dq, dqdd_dqd, minv)
    return {k: np.asarray(v).tolist() for k, v in zip(KEYS, values, strict=True)}


def titles(robot) -> dict[str, str]:
    """The text output's title of each matrix, with its units."""
    forces = " | ".join(sorted({j.force_unit for j in robot.joints}, reverse=True))
    coords = " | ".join(sorted({j.unit for j in robot.joints}, reverse=True))
    rates = " | ".join(sorted({f"{j.unit}/s" for j in robot.joints}, reverse=True))
    accelerations = " | ".join(sorted({f"{j.unit}/s²" for j in robot.joints}, reverse=True))
    where = "row i: output i, column j: input j"
    return {
        "dtau_dq": f"∂tau/∂q ({forces} per {coords}; {where})",
        "dtau_dqd": f"∂tau/∂qd ({forces} per {rates})",
        "dqdd_dq": f"∂qdd/∂q ({accelerations} per {coords})",
        "dqdd_dqd": f"∂qdd/∂qd ({accelerations} per {rates})",
        "dqdd_dtau": f"∂qdd/∂tau = M⁻¹ ({accelerations} per {forces})",
    }
