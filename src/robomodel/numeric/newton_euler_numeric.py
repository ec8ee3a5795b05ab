"""Recursive Newton–Euler dynamics, numeric, written from the equations of motion of rigid
bodies and independent of the symbolic Lagrange model (it shares only the description, and
the chain's constant data of :mod:`robomodel.description.spatial`).

It serves as the second algorithm that every Lagrange result is checked against, and as a
plain reference implementation; the symbolic passes of :mod:`robomodel.symbolic.newton_euler`
and :mod:`robomodel.symbolic.articulated_body` are checked against it too. Spatial vectors are
``(ω, v)`` (angular first), expressed in each link's own frame ``O_i``, as in Featherstone's
*Rigid Body Dynamics Algorithms* (2008).

The joints' drives are in it as they are in the symbolic model: a rotor inertia
``armature·gear_ratio²`` per joint on M's diagonal (``τ_i += I_ri q̈_i``) and the friction
``F_i = viscous_i q̇_i + coulomb_i sign(q̇_i)``, taken from the description's own fields.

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

from dataclasses import dataclass, field

import numpy as np
import sympy as sp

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
    rotor : numpy.ndarray, shape (n,), or None
        Each joint's rotor inertia ``armature·gear_ratio²`` (kg·m² | kg); ``None``: none.
    viscous, coulomb : numpy.ndarray, shape (n,), or None
        Friction coefficients per joint (N·m·s/rad and N·m, or N·s/m and N); ``None``: none.
    """

    bodies: tuple[Body, ...]
    gravity: np.ndarray
    rotor: np.ndarray | None = field(default=None)
    viscous: np.ndarray | None = field(default=None)
    coulomb: np.ndarray | None = field(default=None)

    @property
    def n(self) -> int:
        return len(self.bodies)

    @classmethod
    def from_robot(cls, robot: Robot) -> Chain:
        """The chain of ``robot``, whose parameters must all be numeric (else ValueError)."""
        r = robot.resolved()

        def values(name: str) -> np.ndarray:
            out = []
            for j in r.joints:
                v = sp.sympify(getattr(j, name)) if name != "rotor" else j.reflected_inertia
                if v.free_symbols:
                    raise ValueError(f"joint {j.name}: give values for its {name} first")
                out.append(float(v))
            return np.array(out)

        return cls(
            spatial.bodies(r),
            spatial.gravity(r),
            values("rotor") if r.has_armature else None,
            values("viscous") if r.has_friction else None,
            values("coulomb") if r.has_friction else None,
        )

    def friction(self, qd: np.ndarray) -> np.ndarray:
        """``F(q̇) = viscous q̇ + coulomb sign(q̇)`` (n,), N·m | N; zeros without friction."""
        qd = np.asarray(qd, dtype=float)
        if self.viscous is None:
            return np.zeros(self.n)
        return self.viscous * qd + self.coulomb * np.sign(qd)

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
        self,
        q: np.ndarray,
        qd: np.ndarray,
        qdd: np.ndarray,
        *,
        gravity: bool = True,
        friction: bool = True,
    ) -> np.ndarray:
        """Generalized forces ``Q = M(q) q̈ + C(q, q̇) q̇ + g(q) + F(q̇)`` by recursive
        Newton–Euler, the rotors' inertias in M.

        Parameters
        ----------
        q, qd, qdd : array_like, shape (n,)
            Joint positions (rad | m), velocities and accelerations.
        gravity
            Include gravity (the base accelerates upwards with ``-g``).
        friction
            Include the joints' friction ``F(q̇)``.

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
        if self.rotor is not None:
            tau = tau + self.rotor * qdd
        if friction:
            tau = tau + self.friction(qd)
        return tau

    def mass_matrix(self, q: np.ndarray) -> np.ndarray:
        """M(q) column by column: ``M e_j = ID(q, 0, e_j)`` without gravity."""
        zero = np.zeros(self.n)
        eye = np.eye(self.n)
        return np.column_stack(
            [self.inverse_dynamics(q, zero, eye[j], gravity=False) for j in range(self.n)]
        )

    def bias(self, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """``h = C q̇ + g + F = ID(q, q̇, 0)``."""
        return self.inverse_dynamics(q, qd, np.zeros(self.n))

    def forward_dynamics(self, q: np.ndarray, qd: np.ndarray, tau: np.ndarray) -> np.ndarray:
        """``q̈ = M⁻¹ (Q - h)``."""
        return np.linalg.solve(self.mass_matrix(q), np.asarray(tau, float) - self.bias(q, qd))

    def kinetic_energy(self, q: np.ndarray, qd: np.ndarray) -> float:
        """``T = Σ ½ V_iᵀ I_i V_i + ½ Σ I_ri q̇_i²`` from the recursively computed link
        velocities and the rotors (J)."""
        q, qd = np.asarray(q, float), np.asarray(qd, float)
        v, total = np.zeros(6), 0.0
        for i, b in enumerate(self.bodies):
            v = self.motion_transform(i, q[i]) @ v + b.motion * qd[i]
            total += 0.5 * v @ b.inertia @ v
        if self.rotor is not None:
            total += 0.5 * float(self.rotor @ (qd * qd))
        return float(total)
