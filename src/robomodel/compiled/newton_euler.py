"""Recursive Newton–Euler dynamics, numeric, written from the equations of motion of rigid
bodies and independent of the symbolic Lagrange model (it shares only the description).

It serves as the second algorithm that every Lagrange result is checked against, and as a
plain reference implementation. Spatial vectors are ``(ω, v)`` (angular first), expressed in
each link's own frame ``O_i``, as in Featherstone's *Rigid Body Dynamics Algorithms* (2008).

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
import sympy as sp

from robomodel.description.robot import Elementary, Robot

__all__ = ["Chain", "elementary"]

_AXES = {"x": 0, "y": 1, "z": 2}


def elementary(kind: str, axis: str, value: float) -> np.ndarray:
    """Numeric 4x4 matrix of ``Rx Ry Rz`` (rad) or ``Tx Ty Tz`` (m)."""
    m = np.eye(4)
    k = _AXES[axis]
    if kind == "T":
        m[k, 3] = value
        return m
    c, s = np.cos(value), np.sin(value)
    i, j = [(1, 2), (2, 0), (0, 1)][k]
    m[i, i] = m[j, j] = c
    m[i, j], m[j, i] = -s, s
    return m


def _skew(v: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def _crm(v: np.ndarray) -> np.ndarray:
    out = np.zeros((6, 6))
    w, u = _skew(v[:3]), _skew(v[3:])
    out[:3, :3] = out[3:, 3:] = w
    out[3:, :3] = u
    return out


def _crf(v: np.ndarray) -> np.ndarray:
    return -_crm(v).T


def _number(expr: sp.Expr, what: str) -> float:
    value = sp.sympify(expr)
    if value.free_symbols:
        names = ", ".join(sorted(map(str, value.free_symbols)))
        raise ValueError(f"{what} is symbolic ({names}); give the parameters values")
    return float(value)


@dataclass(frozen=True)
class _Body:
    before: np.ndarray  # constant 4x4 before the joint's motion (its offset included)
    after: np.ndarray  # constant 4x4 from the joint frame to O_i
    kind: str  # "R" or "T"
    axis: int
    sign: float
    motion: np.ndarray  # motion subspace S (6,), in O_i
    inertia: np.ndarray  # spatial inertia about O_i's origin (6, 6)


@dataclass(frozen=True)
class Chain:
    """A numeric serial chain for recursive algorithms. Build it with :meth:`from_robot`."""

    bodies: tuple[_Body, ...]
    gravity: np.ndarray

    @property
    def n(self) -> int:
        return len(self.bodies)

    @classmethod
    def from_robot(cls, robot: Robot) -> Chain:
        r = robot.resolved()
        bodies = []
        for link in r.links:
            j = link.joint

            def product(factors: tuple[Elementary, ...], what: str, link=link) -> np.ndarray:
                m = np.eye(4)
                for f in factors:
                    m = m @ elementary(f.kind, f.axis, _number(f.value, f"{link.name}: {what}"))
                return m

            kind = "R" if j.kind == "revolute" else "T"
            offset = elementary(kind, j.axis, _number(j.offset, f"{link.name}: joint offset"))
            before = product(link.transform[: j.position], "transform") @ offset
            after = product(link.transform[j.position + 1 :], "transform")
            rot, trans = after[:3, :3], after[:3, 3]
            direction = rot.T @ (j.sign * np.eye(3)[_AXES[j.axis]])
            motion = np.zeros(6)
            if kind == "R":
                on_axis = -rot.T @ trans
                motion[:3] = direction
                motion[3:] = np.cross(on_axis, direction)
            else:
                motion[3:] = direction
            m = _number(link.mass, f"{link.name}: mass")
            c = np.array([_number(v, f"{link.name}: com") for v in link.com])
            ic = np.array(
                [
                    [_number(v, f"{link.name}: inertia") for v in row]
                    for row in link.inertia_matrix.tolist()
                ]
            )
            cx = _skew(c)
            inertia = np.zeros((6, 6))
            inertia[:3, :3] = ic + m * cx @ cx.T
            inertia[:3, 3:] = m * cx
            inertia[3:, :3] = m * cx.T
            inertia[3:, 3:] = m * np.eye(3)
            bodies.append(_Body(before, after, kind, _AXES[j.axis], float(j.sign), motion, inertia))
        gravity = np.array([_number(g, "gravity") for g in r.gravity])
        return cls(tuple(bodies), gravity)

    def transition(self, i: int, qi: float) -> np.ndarray:
        """``A_{i-1,i}`` (4x4) of body ``i`` (zero-based) at joint value ``qi``."""
        b = self.bodies[i]
        axis = "xyz"[b.axis]
        return b.before @ elementary(b.kind, axis, b.sign * qi) @ b.after

    def motion_transform(self, i: int, qi: float) -> np.ndarray:
        """The 6x6 ``X`` that takes a spatial velocity from ``O_{i-1}`` to ``O_i`` coordinates:
        ``ω_i = Rᵀ ω``, ``v_i = Rᵀ (v + ω × p)`` for ``A_{i-1,i} = [R p; 0 1]``."""
        t = self.transition(i, qi)
        rot, pos = t[:3, :3], t[:3, 3]
        x = np.zeros((6, 6))
        x[:3, :3] = x[3:, 3:] = rot.T
        x[3:, :3] = -rot.T @ _skew(pos)
        return x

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
