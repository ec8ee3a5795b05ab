"""The dynamics as a linear function of the inertial and drive parameters: ``τ = Y(q, q̇, q̈) π``.

The generalized forces are linear in each link's mass, first moment and inertia, and in the
joints' friction and rotor coefficients. :class:`Regressor` evaluates the regressor ``Y``
(n × p) by recursive Newton–Euler written for the parameters: the link velocities and
accelerations of :mod:`robomodel.numeric.newton_euler_numeric` forward, then, backward, the wrench
of each link as a 6 × 10 matrix times its parameters, carried to every joint it loads. It
shares only the chain's constant data with the other algorithms
(:mod:`robomodel.description.spatial`), and is vectorized over a batch of states.

Parameter order, per link ``i`` (Pinocchio's order): ``m_i, mx_i, my_i, mz_i`` (the mass, kg,
and its first moment ``m c`` about ``O_i``, kg·m), then ``Ixx_i, Ixy_i, Iyy_i, Ixz_i, Iyz_i,
Izz_i``: the inertia about the origin of ``O_i`` in ``O_i``'s axes (kg·m²; the centre-of-mass
inertia of the robot file plus ``m ([c]×)ᵀ [c]×``). Then per joint, where the robot has them:
``fv_i`` (viscous, N·m·s/rad | N·s/m), ``fc_i`` (Coulomb, N·m | N), ``Ia_i`` (the rotor's
armature, kg·m², whose column is ``gear_ratio² q̈_i``).

Examples
--------
>>> import numpy as np
>>> from robomodel.description.robot_file import load_robot
>>> from robomodel.numeric.newton_euler_numeric import Chain
>>> robot = load_robot("mp5")
>>> y = Regressor(robot)
>>> y.names[:4], len(y.names)
(('m1', 'mx1', 'my1', 'mz1'), 50)
>>> q, qd, qdd = np.full(5, 0.3), np.full(5, -0.2), np.full(5, 0.5)
>>> tau = Chain.from_robot(robot).inverse_dynamics(q, qd, qdd)
>>> bool(np.allclose(y(q, qd, qdd) @ y.values, tau, rtol=1e-12))
True
"""

from __future__ import annotations

import numpy as np
import sympy as sp

from robomodel.description import spatial
from robomodel.description.robot import Robot

__all__ = ["LINK_PARAMETERS", "Regressor"]

LINK_PARAMETERS = ("m", "mx", "my", "mz", "Ixx", "Ixy", "Iyy", "Ixz", "Iyz", "Izz")
"""The ten inertial parameters of a link, in the order of :class:`Regressor`'s columns."""


def _skew(v: np.ndarray) -> np.ndarray:
    """``[v]×`` for a batch: (N, 3) → (N, 3, 3)."""
    out = np.zeros((*v.shape[:-1], 3, 3))
    out[..., 0, 1], out[..., 0, 2] = -v[..., 2], v[..., 1]
    out[..., 1, 0], out[..., 1, 2] = v[..., 2], -v[..., 0]
    out[..., 2, 0], out[..., 2, 1] = -v[..., 1], v[..., 0]
    return out


def _inertia_map(x: np.ndarray) -> np.ndarray:
    """``L(x)`` (N, 3, 6) with ``Ī x = L(x) (Ixx, Ixy, Iyy, Ixz, Iyz, Izz)``."""
    out = np.zeros((*x.shape[:-1], 3, 6))
    x0, x1, x2 = x[..., 0], x[..., 1], x[..., 2]
    out[..., 0, 0], out[..., 0, 1], out[..., 0, 3] = x0, x1, x2
    out[..., 1, 1], out[..., 1, 2], out[..., 1, 4] = x0, x1, x2
    out[..., 2, 3], out[..., 2, 4], out[..., 2, 5] = x0, x1, x2
    return out


def _wrench_map(v: np.ndarray, a: np.ndarray) -> np.ndarray:
    """``A(v, a)`` (N, 6, 10): the wrench ``f = I a + v ×* (I v)`` of a body (about its
    frame's origin, moment first) as ``A π`` for its ten parameters.

    With ``v = (ω, u)``, ``a = (α, ȧ)`` and the spatial inertia of mass ``m``, first moment
    ``h = m c`` and rotational inertia ``Ī`` about the origin:
    moment ``n = Ī α + ω × Ī ω + h × ȧ + ω × (h × u) − u × (h × ω)`` (``u × m u = 0``),
    force ``f = m (ȧ + ω × u) − h × α − ω × (h × ω)``.
    """
    w, u, alpha, acc = v[..., :3], v[..., 3:], a[..., :3], a[..., 3:]
    sw, su = _skew(w), _skew(u)
    out = np.zeros((*v.shape[:-1], 6, 10))
    out[..., 3:, 0] = acc + np.cross(w, u)
    out[..., :3, 1:4] = -_skew(acc) - sw @ su + su @ sw
    out[..., 3:, 1:4] = _skew(alpha) + sw @ sw
    out[..., :3, 4:] = _inertia_map(alpha) + sw @ _inertia_map(w)
    return out


def _transition(body: spatial.Body, q: np.ndarray) -> np.ndarray:
    """``A_{i-1,i}`` (N, 4, 4) of a body at the joint values ``q`` (N,)."""
    value = body.sign * q
    e = np.broadcast_to(np.eye(4), (q.size, 4, 4)).copy()
    if body.kind == "T":
        e[:, body.axis, 3] = value
    else:
        j, k = [(1, 2), (2, 0), (0, 1)][body.axis]
        c, s = np.cos(value), np.sin(value)
        e[:, j, j], e[:, j, k], e[:, k, j], e[:, k, k] = c, -s, s, c
    return body.before @ e @ body.after


def _motion_transform(a: np.ndarray) -> np.ndarray:
    """``X`` (N, 6, 6) from ``A_{i-1,i}`` (N, 4, 4), as :func:`spatial.motion_transform`."""
    rt = np.swapaxes(a[:, :3, :3], 1, 2)
    x = np.zeros((a.shape[0], 6, 6))
    x[:, :3, :3] = x[:, 3:, 3:] = rt
    x[:, 3:, :3] = -rt @ _skew(a[:, :3, 3])
    return x


class Regressor:
    """The regressor ``Y(q, q̇, q̈)`` of a robot, with its parameters' names and values.

    Parameters
    ----------
    robot
        A description with every parameter numeric.

    Attributes
    ----------
    names : tuple of str
        The parameters, in column order (see the module notes): ``m1, mx1, ..., Izz1, m2,
        ..., fv1, fc1, ..., Ia1, ...``.
    values : numpy.ndarray, shape (p,)
        The robot file's values of them, so that ``Y(q, q̇, q̈) @ values`` is its inverse
        dynamics.
    units : tuple of str
        The SI unit of each parameter.
    """

    def __init__(self, robot: Robot) -> None:
        r = robot.resolved()
        self.robot = r
        self.bodies = spatial.bodies(r)
        self.gravity = spatial.gravity(r)
        self.n = len(self.bodies)
        names, values, units = [], [], []
        for k, b in enumerate(self.bodies, start=1):
            inertia = b.inertia
            m = inertia[5, 5]
            hx = inertia[:3, 3:]
            h = [hx[2, 1], hx[0, 2], hx[1, 0]]
            ibar = inertia[:3, :3]
            own = [m, *h, ibar[0, 0], ibar[0, 1], ibar[1, 1], ibar[0, 2], ibar[1, 2], ibar[2, 2]]
            names += [f"{p}{k}" for p in LINK_PARAMETERS]
            values += own
            units += ["kg", *["kg·m"] * 3, *["kg·m²"] * 6]
        joints = r.joints
        revolute = [j.kind == "revolute" for j in joints]
        self.friction = r.has_friction
        self.armature = r.has_armature
        if self.friction:
            names += [f"fv{k}" for k in range(1, self.n + 1)]
            names += [f"fc{k}" for k in range(1, self.n + 1)]
            values += [float(sp.sympify(j.viscous)) for j in joints]
            values += [float(sp.sympify(j.coulomb)) for j in joints]
            units += ["N·m·s/rad" if rv else "N·s/m" for rv in revolute]
            units += ["N·m" if rv else "N" for rv in revolute]
        if self.armature:
            names += [f"Ia{k}" for k in range(1, self.n + 1)]
            values += [float(sp.sympify(j.armature)) for j in joints]
            units += ["kg·m²" if rv else "kg" for rv in revolute]
        self.gear_squared = np.array([float(sp.sympify(j.gear_ratio)) ** 2 for j in joints])
        self.names = tuple(names)
        self.values = np.array(values, dtype=float)
        self.units = tuple(units)

    @property
    def p(self) -> int:
        """Number of parameters (columns of Y)."""
        return len(self.names)

    def __call__(self, q, qd, qdd) -> np.ndarray:
        """``Y(q, q̇, q̈)``.

        Parameters
        ----------
        q, qd, qdd : array_like, shape (n,) or (N, n)
            Joint positions (rad | m), velocities and accelerations.

        Returns
        -------
        numpy.ndarray, shape (n, p) or (N, n, p)
            ``Y @ values`` is the inverse dynamics τ (N·m | N).
        """
        arrays = [np.asarray(x, dtype=float) for x in (q, qd, qdd)]
        single = arrays[0].ndim == 1
        batch = [np.atleast_2d(x) for x in arrays]
        for name, x in zip(("q", "qd", "qdd"), batch, strict=True):
            if x.ndim != 2 or x.shape[1] != self.n or x.shape[0] != batch[0].shape[0]:
                shape = np.shape(arrays[("q", "qd", "qdd").index(name)])
                raise ValueError(
                    f"regressor: {name} must have shape ({self.n},) or (N, {self.n}) like q, "
                    f"got {shape}"
                )
        q, qd, qdd = batch
        count = q.shape[0]
        v = np.zeros((count, 6))
        a = np.zeros((count, 6))
        a[:, 3:] = -self.gravity  # gravity as an upward acceleration of the base
        transforms, maps = [], []
        for i, b in enumerate(self.bodies):
            x = _motion_transform(_transition(b, q[:, i]))
            vj = b.motion[None, :] * qd[:, i, None]
            v = np.einsum("nij,nj->ni", x, v) + vj
            w, u, wj, uj = v[:, :3], v[:, 3:], vj[:, :3], vj[:, 3:]
            cross = np.concatenate([np.cross(w, wj), np.cross(u, wj) + np.cross(w, uj)], axis=1)
            a = np.einsum("nij,nj->ni", x, a) + b.motion[None, :] * qdd[:, i, None] + cross
            transforms.append(x)
            maps.append(_wrench_map(v, a))
        y = np.zeros((count, self.n, self.p))
        load = np.zeros((count, 6, 10 * self.n))  # the wrench on link i and beyond, as A π
        for i in range(self.n - 1, -1, -1):
            load[:, :, 10 * i : 10 * i + 10] = maps[i]
            y[:, i, : 10 * self.n] = np.einsum("j,njk->nk", self.bodies[i].motion, load)
            if i:
                load = np.einsum("nji,njk->nik", transforms[i], load)
        column = 10 * self.n
        if self.friction:
            y[:, range(self.n), column + np.arange(self.n)] = qd
            y[:, range(self.n), column + self.n + np.arange(self.n)] = np.sign(qd)
            column += 2 * self.n
        if self.armature:
            y[:, range(self.n), column + np.arange(self.n)] = self.gear_squared * qdd
        return y[0] if single else y
