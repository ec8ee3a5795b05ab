"""Recursive Newton–Euler dynamics, numeric, written from the equations of motion of rigid
bodies and independent of the symbolic Lagrange model (it shares only the description, and
the chain's constant data of :mod:`robomodel.description.spatial`).

It serves as the second algorithm that every Lagrange result is checked against, and as a
plain reference implementation; the symbolic passes of :mod:`robomodel.symbolic.newton_euler`
and :mod:`robomodel.symbolic.articulated_body` are checked against it too. Spatial vectors are
``(ω, v)`` (angular first), expressed in each link's own frame ``O_i``, as in Featherstone's
*Rigid Body Dynamics Algorithms* (2008).

Examples
--------
>>> import numpy as np
>>> from robomodel.description.robot_file import load_robot
>>> chain = Chain.from_robot(load_robot("mp5"))
>>> tau = chain.inverse_dynamics(np.zeros(5), np.zeros(5), np.zeros(5))
>>> round(float(tau[2]), 6)  # holding the lift against gravity: (m3 + m4 + m5) g, N
686.7
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from robomodel.description import spatial
from robomodel.description.robot import Robot
from robomodel.description.spatial import Body, elementary, motion_transform, skew

__all__ = ["Chain"]


def _crm(v: np.ndarray) -> np.ndarray:
    """The spatial cross product ``v ×`` (6, 6) on motion vectors."""
    out = np.zeros((6, 6))
    w, u = skew(v[:3]), skew(v[3:])
    out[:3, :3] = out[3:, 3:] = w
    out[3:, :3] = u
    return out


def _crf(v: np.ndarray) -> np.ndarray:
    """The spatial cross product ``v ×*`` (6, 6) on force vectors."""
    return -_crm(v).T


@dataclass(frozen=True)
class Chain:
    """A numeric serial chain for recursive algorithms. Build it with :meth:`from_robot`.

    Attributes
    ----------
    bodies : tuple of robomodel.description.spatial.Body
        The constant data of each link, base to tip.
    gravity : numpy.ndarray, shape (3,)
        The gravitational acceleration in ``O_0``, m/s².
    """

    bodies: tuple[Body, ...]
    gravity: np.ndarray

    @property
    def n(self) -> int:
        return len(self.bodies)

    @classmethod
    def from_robot(cls, robot: Robot) -> Chain:
        """The chain of ``robot``, whose parameters must all be numeric (else ValueError)."""
        r = robot.resolved()
        return cls(spatial.bodies(r), spatial.gravity(r))

    def transition(self, i: int, qi: float) -> np.ndarray:
        """``A_{i-1,i}`` (4x4) of body ``i`` (zero-based) at joint value ``qi``."""
        b = self.bodies[i]
        axis = "xyz"[b.axis]
        return b.before @ elementary(b.kind, axis, b.sign * qi) @ b.after

    def motion_transform(self, i: int, qi: float) -> np.ndarray:
        """The 6x6 ``X`` that takes a spatial velocity from ``O_{i-1}`` to ``O_i`` coordinates:
        ``ω_i = Rᵀ ω``, ``v_i = Rᵀ (v + ω × p)`` for ``A_{i-1,i} = [R p; 0 1]``."""
        return motion_transform(self.transition(i, qi))

    def frames(self, q: np.ndarray) -> list[np.ndarray]:
        """``[A_01, ..., A_0n]`` as arrays."""
        out, acc = [], np.eye(4)
        for i, qi in enumerate(np.asarray(q, dtype=float)):
            acc = acc @ self.transition(i, qi)
            out.append(acc)
        return out

    def inverse_dynamics(
        self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray, *, gravity: bool = True
    ) -> np.ndarray:
        """Generalized forces ``Q = M(q) q̈ + C(q, q̇) q̇ + g(q)`` by recursive Newton–Euler.

        Parameters
        ----------
        q, qd, qdd : array_like, shape (n,)
            Joint positions (rad | m), velocities and accelerations.
        gravity
            Include gravity (the base accelerates upwards with ``-g``).

        Returns
        -------
        numpy.ndarray, shape (n,)
            N·m for revolute joints, N for prismatic ones.
        """
        q, qd, qdd = (np.asarray(x, dtype=float) for x in (q, qd, qdd))
        v = np.zeros(6)
        a = np.zeros(6)
        if gravity:
            a[3:] = -self.gravity
        xs, fs = [], []
        for i, b in enumerate(self.bodies):
            x = self.motion_transform(i, q[i])
            vj = b.motion * qd[i]
            v = x @ v + vj
            a = x @ a + b.motion * qdd[i] + _crm(v) @ vj
            fs.append(b.inertia @ a + _crf(v) @ b.inertia @ v)
            xs.append(x)
        tau = np.zeros(self.n)
        for i in range(self.n - 1, -1, -1):
            tau[i] = self.bodies[i].motion @ fs[i]
            if i:
                fs[i - 1] = fs[i - 1] + xs[i].T @ fs[i]
        return tau

    def mass_matrix(self, q: np.ndarray) -> np.ndarray:
        """M(q) column by column: ``M e_j = ID(q, 0, e_j)`` without gravity."""
        zero = np.zeros(self.n)
        eye = np.eye(self.n)
        return np.column_stack(
            [self.inverse_dynamics(q, zero, eye[j], gravity=False) for j in range(self.n)]
        )

    def bias(self, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """``h = C q̇ + g = ID(q, q̇, 0)``."""
        return self.inverse_dynamics(q, qd, np.zeros(self.n))

    def forward_dynamics(self, q: np.ndarray, qd: np.ndarray, tau: np.ndarray) -> np.ndarray:
        """``q̈ = M⁻¹ (Q - h)``."""
        return np.linalg.solve(self.mass_matrix(q), np.asarray(tau, float) - self.bias(q, qd))

    def kinetic_energy(self, q: np.ndarray, qd: np.ndarray) -> float:
        """``T = Σ ½ V_iᵀ I_i V_i`` from the recursively computed link velocities (J)."""
        q, qd = np.asarray(q, float), np.asarray(qd, float)
        v, total = np.zeros(6), 0.0
        for i, b in enumerate(self.bodies):
            v = self.motion_transform(i, q[i]) @ v + b.motion * qd[i]
            total += 0.5 * v @ b.inertia @ v
        return float(total)
