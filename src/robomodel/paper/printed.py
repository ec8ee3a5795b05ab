"""The seed paper's printed results for its robot (``mp5``), as numbers to compare against.

The paper (Ivanov et al., "Automated Robotic System with Five Degrees of Freedom") prints
closed forms ``q3 = 0.095 t²`` and ``q5 = 0.05 t²``, and for the coupled joints sums of
harmonics (its "method of polynomial transformations"):

``q1(t) = -0.254272 cos 0.175t + 0.180296 cos 1.128t + 1.48213 sin 0.175t - 0.0133503 sin 1.128t``

and likewise ``q2(t)``, ``q4(t)``. Its equations of motion (4) are the Lagrange equations of
a kinetic energy without velocity cross terms: their inertia matrix is the diagonal of the
true M, and equation 1 lacks the term ``a2 a5 m5 sin(q2 + q4) (q2' + q4')²`` (see
docs/paper-notes.md). This module gives both, evaluated with the compiled model, so that the
study can put numbers on every difference.

Examples
--------
>>> import numpy as np
>>> q, qd, qdd = printed_solution(np.array([0.0]))
>>> q[0].round(6)  # the printed solution does not start at rest at zero, rad
array([-0.073976, -0.213098,  0.      , -0.173113,  0.      ])
"""

from __future__ import annotations

import numpy as np
import sympy as sp

from robomodel.compiled.model import CompiledModel
from robomodel.description.expressions import exact
from robomodel.symbolic.lagrange import SymbolicModel

__all__ = [
    "PAPER_FORCES",
    "PRINTED_HARMONICS",
    "printed_solution",
    "printed_closed_forms",
    "paper_equations_forces",
    "paper_equations_acceleration",
    "paper_equations_as_forces",
    "is_paper_case",
]

PAPER_FORCES = (6000.0, 1000.0, 700.0, 900.0, 0.01)  # N·m, N·m, N, N·m, N·m
# (cos amplitude, sin amplitude, angular frequency rad/s) per printed term.
PRINTED_HARMONICS: dict[int, tuple[tuple[float, float, float], ...]] = {
    0: ((-0.254272, 1.48213, 0.175), (0.180296, -0.0133503, 1.128)),
    1: ((-0.247989, 1.28984, 0.223), (0.0348912, 0.090897, 1.83)),
    3: ((-0.207264, 1.27545, 0.196), (0.0341508, 0.0722937, 1.833)),
}


def printed_closed_forms(t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The paper's ``q3 = 0.095 t²`` (m) and ``q5 = 0.05 t²`` (rad) at times ``t`` (s)."""
    t = np.asarray(t, dtype=float)
    return 0.095 * t**2, 0.05 * t**2


def printed_solution(t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The paper's printed q(t) with its exact derivatives, each of shape (len(t), 5)."""
    t = np.asarray(t, dtype=float).reshape(-1)
    q, qd, qdd = (np.zeros((t.size, 5)) for _ in range(3))
    for j, terms in PRINTED_HARMONICS.items():
        for a, b, w in terms:
            c, s = np.cos(w * t), np.sin(w * t)
            q[:, j] += a * c + b * s
            qd[:, j] += w * (-a * s + b * c)
            qdd[:, j] += -(w**2) * (a * c + b * s)
    q[:, 2], q[:, 4] = printed_closed_forms(t)
    qd[:, 2], qd[:, 4] = 0.19 * t, 0.1 * t
    qdd[:, 2], qdd[:, 4] = 0.19, 0.1
    return q, qd, qdd


def _coupling(model: CompiledModel) -> float:
    """``a2 a5 m5`` (kg·m²), read off the model: ``h2 = a2 a5 m5 sin(q2+q4) q1'²`` + g2."""
    q = np.array([0.0, np.pi / 2, 0.0, 0.0, 0.0])
    qd = np.array([1.0, 0.0, 0.0, 0.0, 0.0])
    return float(model.bias(q, qd)[1] - model.gravity(q)[1])


def _missing_term(model: CompiledModel, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
    """The velocity term equation 1 of the paper lacks: ``a2 a5 m5 sin(q2+q4) (q2'+q4')²``."""
    return _coupling(model) * np.sin(q[..., 1] + q[..., 3]) * (qd[..., 1] + qd[..., 3]) ** 2


def paper_equations_forces(
    model: CompiledModel, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray
) -> np.ndarray:
    """The left sides of the paper's equations (4): ``diag(M) q̈ + h_paper``, shape (N, 5)."""
    m = model.mass_matrix(q)
    diag = np.diagonal(m, axis1=-2, axis2=-1)
    h = model.bias(q, qd).copy()
    h[..., 0] += _missing_term(model, q, qd)
    return diag * qdd + h


def paper_equations_acceleration(
    model: CompiledModel, q: np.ndarray, qd: np.ndarray, tau: np.ndarray
) -> np.ndarray:
    """q̈ from the paper's equations (4) (for integrating them), shape (5,)."""
    m = model.mass_matrix(q)
    h = model.bias(q, qd).copy()
    h[0] += _missing_term(model, q, qd)
    return (np.asarray(tau, dtype=float) - h) / np.diagonal(m)


def paper_equations_as_forces(model: CompiledModel, symbolic: SymbolicModel) -> list[sp.Expr]:
    """Forces ``Q'(q, q̇)`` under which the true robot moves as the paper's equations (4) say.

    With ``q̈_p = (Q - h_p) / diag(M)`` the paper's acceleration, ``Q' = M q̈_p + h`` makes
    ``M q̈ + h = Q'`` give ``q̈ = q̈_p``. As expressions they compile like any force, so the
    paper's equations integrate in the compiled integrator instead of a Python loop.
    """
    q, qd = symbolic.q, symbolic.qd
    m = symbolic.M
    h = symbolic.C * sp.Matrix(qd) + symbolic.g
    missing = [0] * 5
    missing[0] = sp.Float(_coupling(model)) * sp.sin(q[1] + q[3]) * (qd[1] + qd[3]) ** 2
    qdd_paper = sp.Matrix(
        [(exact(PAPER_FORCES[i]) - h[i] - missing[i]) / m[i, i] for i in range(5)]
    )
    return list(m * qdd_paper + h)


def is_paper_case(model: CompiledModel, forces, q0, qd0) -> bool:
    """Whether a study is the paper's: mp5, its forces, from rest at zero."""
    if model.robot.name != "mp5" or model.n != 5:
        return False
    try:
        f = np.asarray(forces, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        return False
    rest = all(v is None or not np.any(np.asarray(v, dtype=float)) for v in (q0, qd0))
    return f.size == 5 and np.allclose(f, PAPER_FORCES, rtol=0, atol=0) and rest
