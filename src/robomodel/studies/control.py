"""Closed-loop control: joint-space references, PD with gravity compensation, computed torque,
actuator saturation, model mismatch and tracking error.

A *reference* is any callable ``reference(t) -> (q_d, qd_d, qdd_d)`` that gives, at the time
``t`` (s), the desired joint positions (rad | m), velocities (rad/s | m/s) and accelerations
(rad/s² | m/s²), each of shape ``(n,)``. :func:`constant_reference` holds a set point;
:func:`from_samples` interpolates a sampled motion (a planned trajectory, say).

The controllers, :class:`PDGravity` and :class:`ComputedTorque`, implement the
:class:`robomodel.studies.forces.Controller` protocol, ``force(t, q, qd) -> Q``, so they go
straight into :func:`robomodel.studies.simulation.simulate`, which records the commanded
forces in ``Trajectory.tau``. They work from a
:class:`~robomodel.compiled.model.CompiledModel` of the robot as the controller *believes* it
to be; simulating a different robot
(:func:`robomodel.description.variants.perturbed_robot`:
link masses off by some percent, an unknown payload) shows how robust the law is.

Examples
--------
>>> import numpy as np
>>> from robomodel.compiled.model import compile_model
>>> from robomodel.description.robot_file import load_robot
>>> from robomodel.studies.simulation import simulate
>>> robot = load_robot("mp5")
>>> goal = np.array([0.2, -0.1, 0.05, 0.3, 0.01])
>>> ctl = ComputedTorque(compile_model(robot), constant_reference(goal), natural_frequency=20)
>>> traj = simulate(robot, ctl, 2.0, samples=201)
>>> bool(np.max(np.abs(ctl.tracking_error(traj)[-1])) < 1e-6)
True
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from robomodel.compiled.model import CompiledModel, compile_model
from robomodel.description.robot import Robot

__all__ = [
    "ComputedTorque",
    "PDGravity",
    "Reference",
    "constant_reference",
    "from_samples",
    "saturation_limits",
    "tracking_error",
    "tracking_summary",
]

Reference = Callable[[float], tuple[np.ndarray, np.ndarray, np.ndarray]]
"""``reference(t) -> (q_d, qd_d, qdd_d)``, each ``(n,)``: rad | m, rad/s | m/s, rad/s² | m/s²."""


# --------------------------------------------------------------------------------------------
# References


def constant_reference(q_goal: Sequence[float]) -> Reference:
    """A set point: ``q_d = q_goal``, ``qd_d = qdd_d = 0`` at every time.

    Parameters
    ----------
    q_goal : array_like, shape (n,)
        Joint positions, rad | m.

    Returns
    -------
    Reference
    """
    goal = np.array(q_goal, dtype=float).reshape(-1)
    if not np.all(np.isfinite(goal)):
        raise ValueError("q_goal: values must be finite")
    zero = np.zeros_like(goal)
    goal.setflags(write=False)
    zero.setflags(write=False)

    def reference(t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return goal, zero, zero

    return reference


def from_samples(
    t: Sequence[float],
    q: Any,
    qd: Any | None = None,
    qdd: Any | None = None,
) -> Reference:
    """A reference interpolating a sampled motion.

    Between samples the motion is the quintic Hermite polynomial that matches ``q``, ``qd``
    and ``qdd`` at both ends of the interval, so the reference is twice continuously
    differentiable, its velocity and acceleration are the exact derivatives of its position,
    and a quintic motion (as a planner makes) is reproduced exactly; at the sample times it
    gives the samples. Before the first sample and after the last one it is clamped: the
    position to the first and last sample, the velocity and acceleration to zero, so the end
    point is held at rest (for a motion that starts and ends at rest, as planned motions do,
    these are the end values themselves; a motion that ends moving gets a held set point,
    not a position that stays while the velocity says it moves).

    Parameters
    ----------
    t : array_like, shape (m,)
        Sample times, s, strictly increasing.
    q : array_like, shape (m, n)
        Positions, rad | m.
    qd, qdd : array_like, shape (m, n), optional
        Velocities (rad/s | m/s) and accelerations (rad/s² | m/s²). Where one is not given
        it is taken from a cubic spline through ``q`` (not-a-knot ends), evaluated at the
        samples.

    Returns
    -------
    Reference

    Raises
    ------
    ValueError
        Times not increasing, shapes that do not match, non-finite values.
    """
    times = np.asarray(t, dtype=float).reshape(-1)
    pos = np.asarray(q, dtype=float)
    if pos.ndim == 1:
        pos = pos.reshape(-1, 1) if times.size > 1 or pos.size == 1 else pos.reshape(1, -1)
    m = times.size
    if m == 0 or pos.ndim != 2 or pos.shape[0] != m:
        raise ValueError(f"from_samples: q must have shape ({m}, n), got {np.shape(q)}")
    if m > 1 and np.any(np.diff(times) <= 0):
        raise ValueError("from_samples: times must be strictly increasing")
    if (qd is None or qdd is None) and m > 1:
        from scipy.interpolate import CubicSpline

        spline = CubicSpline(times, pos, axis=0) if m > 2 else None
        if qd is None:
            qd = (
                spline(times, 1)
                if spline is not None
                else np.repeat(np.diff(pos, axis=0) / np.diff(times), 2, axis=0)
            )
        if qdd is None:
            qdd = spline(times, 2) if spline is not None else np.zeros_like(pos)
    vel = np.zeros_like(pos) if qd is None else np.asarray(qd, dtype=float).reshape(pos.shape)
    acc = np.zeros_like(pos) if qdd is None else np.asarray(qdd, dtype=float).reshape(pos.shape)
    for name, a in (("t", times), ("q", pos), ("qd", vel), ("qdd", acc)):
        if not np.all(np.isfinite(a)):
            raise ValueError(f"from_samples: {name} must be finite")
    zero = np.zeros(pos.shape[1])
    first, last = (pos[0].copy(), zero, zero), (pos[-1].copy(), zero, zero)
    for a in (*first, last[0]):
        a.setflags(write=False)
    if m == 1:
        return lambda t: first

    h = np.diff(times)[:, None]  # (m-1, 1)
    p0, p1, v0, v1, a0, a1 = pos[:-1], pos[1:], h * vel[:-1], h * vel[1:], acc[:-1], acc[1:]
    a0, a1 = h * h * a0, h * h * a1
    dp = p1 - p0
    # p(s) = Σ c_k s^k on s = (t - t_k)/h ∈ [0, 1], matching p, p', p'' at both ends
    coef = np.stack(
        [
            p0,
            v0,
            a0 / 2,
            10 * dp - 6 * v0 - 4 * v1 - 1.5 * a0 + 0.5 * a1,
            -15 * dp + 8 * v0 + 7 * v1 + 1.5 * a0 - a1,
            6 * dp - 3 * v0 - 3 * v1 - 0.5 * a0 + 0.5 * a1,
        ],
        axis=1,
    )  # (m-1, 6, n)
    t0, t_end = float(times[0]), float(times[-1])

    def reference(t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        if t < t0:
            return first
        if t > t_end:
            return last
        k = min(int(np.searchsorted(times, t, side="right")) - 1, m - 2)
        hk = float(h[k, 0])
        s = (t - times[k]) / hk
        c = coef[k]
        p = c[0] + s * (c[1] + s * (c[2] + s * (c[3] + s * (c[4] + s * c[5]))))
        dp_ = c[1] + s * (2 * c[2] + s * (3 * c[3] + s * (4 * c[4] + s * 5 * c[5])))
        ddp = 2 * c[2] + s * (6 * c[3] + s * (12 * c[4] + s * 20 * c[5]))
        return p, dp_ / hk, ddp / (hk * hk)

    return reference


def _evaluate(reference: Reference, t: float, n: int) -> tuple[np.ndarray, ...]:
    try:
        values = reference(t)
        q_d, qd_d, qdd_d = (np.asarray(v, dtype=float).reshape(-1) for v in values)
    except (TypeError, ValueError) as exc:
        raise ValueError(
            f"the reference must return (q_d, qd_d, qdd_d), each of {n} values: {exc}"
        ) from exc
    if not (q_d.size == qd_d.size == qdd_d.size == n):
        raise ValueError(
            f"the reference returned {q_d.size}, {qd_d.size}, {qdd_d.size} values, "
            f"expected {n} each"
        )
    return q_d, qd_d, qdd_d


def _as_reference(reference: Reference | Sequence[float]) -> Reference:
    return reference if callable(reference) else constant_reference(reference)


# --------------------------------------------------------------------------------------------
# Saturation and gains


def saturation_limits(robot: Robot, saturation: Any) -> np.ndarray | None:
    """The per-joint bounds ``|Q_i| <= limit_i`` (N·m | N) a controller clips to.

    Parameters
    ----------
    robot : Robot
    saturation : None, "robot", float or array_like of n floats
        ``None``: unlimited (returns ``None``). ``"robot"``: the ``limits.force`` of the
        robot file (unlimited where a link has none). A number or ``n`` numbers: those
        limits (positive; ``inf`` for an unlimited joint).

    Returns
    -------
    ndarray, shape (n,), or None
    """
    n = robot.dof
    if saturation is None:
        return None
    if isinstance(saturation, str):
        if saturation != "robot":
            raise ValueError(f"saturation: expected None, 'robot' or limits, not {saturation!r}")
        vals = [link.limits.force for link in robot.links]
        return np.array([math.inf if v is None else float(v) for v in vals])
    try:
        lim = np.broadcast_to(np.asarray(saturation, dtype=float), (n,)).copy()
    except (TypeError, ValueError):
        raise ValueError(f"saturation: expected one limit or {n} limits (N·m | N)") from None
    if np.any(np.isnan(lim)) or np.any(lim <= 0):
        raise ValueError("saturation: limits must be positive (inf for none)")
    return lim


def _gain(value: Any, n: int, what: str) -> np.ndarray:
    try:
        g = np.broadcast_to(np.asarray(value, dtype=float), (n,)).copy()
    except (TypeError, ValueError):
        raise ValueError(f"{what}: expected one number or {n} numbers (one per joint)") from None
    if not np.all(np.isfinite(g)) or np.any(g < 0):
        raise ValueError(f"{what}: gains must be finite and not negative")
    return g


def _compiled(model: CompiledModel | Robot) -> CompiledModel:
    return model if isinstance(model, CompiledModel) else compile_model(model)


class _TrackingController:
    """What the controllers share: the model, the reference, saturation, tracking error."""

    model: CompiledModel
    reference: Reference
    limits: np.ndarray | None

    def __init__(self, model: CompiledModel | Robot, reference, saturation) -> None:
        self.model = _compiled(model)
        self.n = self.model.n
        self.reference = _as_reference(reference)
        self.limits = saturation_limits(self.model.robot, saturation)
        if self.limits is not None and not np.isfinite(self.limits).any():
            self.limits = None  # no drive has a limit: nothing to clip (8 µs a call saved)
        self._compiled_derivatives = None  # built on the first jacobian()

    def _clip(self, tau: np.ndarray) -> np.ndarray:
        if self.limits is None:
            return tau
        return np.clip(tau, -self.limits, self.limits)

    def _unclipped(self, tau: np.ndarray) -> np.ndarray:
        """``(n, 1)``: 1 for the drives whose command ``tau`` is within its limit, 0 where it
        is clipped (there the command is the limit, a constant: its derivative is 0)."""
        if self.limits is None:
            return np.ones((self.n, 1))
        return (np.abs(tau) < self.limits).astype(float)[:, None]

    def _derivatives(self):
        """The exact derivatives of the controller's model (built once, then cached)."""
        if self._compiled_derivatives is None:
            from robomodel.compiled.derivatives_module import derivatives_of

            self._compiled_derivatives = derivatives_of(self.model)
        return self._compiled_derivatives

    def tracking_error(self, traj) -> np.ndarray:
        """``q_d(t) - q(t)`` at the samples of ``traj``, shape (m, n), rad | m."""
        return tracking_error(traj, self.reference)

    def tracking_summary(self, traj) -> dict:
        """Max, RMS and final tracking error per joint (see :func:`tracking_summary`)."""
        return tracking_summary(traj, self.reference)


class PDGravity(_TrackingController):
    """PD control with gravity compensation.

    ``Q = Kp (q_d - q) + Kd (qd_d - qd) + g(q)``, clipped to the saturation limits. With the
    exact gravity model a set point is reached with no steady-state error (the closed loop
    is asymptotically stable for any positive gains).

    Parameters
    ----------
    model : CompiledModel or Robot
        The controller's model of the robot (only ``gravity`` is used).
    reference : Reference or array_like of n floats
        A callable ``reference(t)``, or a set point (rad | m).
    kp : float or array_like, shape (n,)
        Stiffness per joint: N·m/rad (revolute), N/m (prismatic).
    kd : float or array_like, shape (n,)
        Damping per joint: N·m·s/rad (revolute), N·s/m (prismatic).
    saturation : None, "robot", float or array_like, optional
        Actuator limits, see :func:`saturation_limits`.
    """

    def __init__(
        self,
        model: CompiledModel | Robot,
        reference: Reference | Sequence[float],
        kp: float | Sequence[float],
        kd: float | Sequence[float],
        *,
        saturation: Any = None,
    ) -> None:
        super().__init__(model, reference, saturation)
        self.kp = _gain(kp, self.n, "kp")
        self.kd = _gain(kd, self.n, "kd")

    def force(self, t: float, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """The command at time ``t`` (s) in the state ``(q, qd)``, shape (n,), N·m | N."""
        q_d, qd_d, _ = _evaluate(self.reference, t, self.n)
        tau = self.kp * (q_d - q) + self.kd * (qd_d - qd) + self.model.gravity(q)
        return self._clip(tau)

    def jacobian(self, t: float, q: np.ndarray, qd: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(∂Q/∂q, ∂Q/∂q̇)`` of :meth:`force` at ``(t, q, q̇)``, each (n, n): ``−Kp + ∂g/∂q``
        and ``−Kd`` (N·m/rad, N·m·s/rad ... by the joints' kinds), rows of clipped drives
        zero. What an implicit integrator (``simulate(..., method="radau")``) needs."""
        q_d, qd_d, _ = _evaluate(self.reference, t, self.n)
        q, qd = np.asarray(q, dtype=float), np.asarray(qd, dtype=float)
        tau = self.kp * (q_d - q) + self.kd * (qd_d - qd) + self.model.gravity(q)
        keep = self._unclipped(tau)
        dq = self._derivatives().gravity_derivative(q) - np.diag(self.kp)
        return keep * dq, keep * -np.diag(self.kd)

    def __repr__(self) -> str:
        return f"PDGravity({self.model.robot.name}, kp={self.kp.tolist()}, kd={self.kd.tolist()})"


class ComputedTorque(_TrackingController):
    """Computed torque (inverse-dynamics feedback linearisation).

    ``Q = M(q) (qdd_d + Kd ė + Kp e) + h(q, qd)`` with ``e = q_d - q``, ``h = C qd + g``,
    ``Kp = ω²``, ``Kd = 2 ζ ω``, clipped to the saturation limits. On the exact model and
    unsaturated, every joint's error obeys ``ë + 2ζω ė + ω² e = 0``.

    Parameters
    ----------
    model : CompiledModel or Robot
        The controller's model of the robot.
    reference : Reference or array_like of n floats
        A callable ``reference(t)``, or a set point (rad | m).
    natural_frequency : float or array_like, shape (n,)
        ω, rad/s, of the error dynamics of each joint.
    damping : float or array_like, shape (n,)
        ζ, dimensionless; 1 is critical damping.
    saturation : None, "robot", float or array_like, optional
        Actuator limits, see :func:`saturation_limits`.
    """

    def __init__(
        self,
        model: CompiledModel | Robot,
        reference: Reference | Sequence[float],
        *,
        natural_frequency: float | Sequence[float],
        damping: float | Sequence[float] = 1.0,
        saturation: Any = None,
    ) -> None:
        super().__init__(model, reference, saturation)
        self.natural_frequency = _gain(natural_frequency, self.n, "natural_frequency")
        self.damping = _gain(damping, self.n, "damping")
        self.kp = self.natural_frequency**2  # 1/s²
        self.kd = 2 * self.damping * self.natural_frequency  # 1/s

    def force(self, t: float, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """The command at time ``t`` (s) in the state ``(q, qd)``, shape (n,), N·m | N."""
        q_d, qd_d, qdd_d = _evaluate(self.reference, t, self.n)
        v = qdd_d + self.kd * (qd_d - qd) + self.kp * (q_d - q)
        return self._clip(self.model.inverse_dynamics(q, qd, v))  # M v + h

    def jacobian(self, t: float, q: np.ndarray, qd: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(∂Q/∂q, ∂Q/∂q̇)`` of :meth:`force` at ``(t, q, q̇)``, each (n, n).

        With ``v = q̈_d + Kd (q̇_d − q̇) + Kp (q_d − q)`` and ``Q = ID(q, q̇, v)``:
        ``∂Q/∂q = ∂ID/∂q − M Kp`` and ``∂Q/∂q̇ = ∂ID/∂q̇ − M Kd``, the inverse dynamics'
        exact derivatives at ``(q, q̇, v)`` (:mod:`robomodel.compiled.derivatives_module`);
        rows of clipped drives zero. What an implicit integrator
        (``simulate(..., method="radau")``) needs.
        """
        q_d, qd_d, qdd_d = _evaluate(self.reference, t, self.n)
        q, qd = np.asarray(q, dtype=float), np.asarray(qd, dtype=float)
        v = qdd_d + self.kd * (qd_d - qd) + self.kp * (q_d - q)
        dq, dqd = self._derivatives().inverse_dynamics_derivatives(q, qd, v)
        m = np.asarray(self.model.mass_matrix(q), dtype=float)
        keep = self._unclipped(self.model.inverse_dynamics(q, qd, v))
        return keep * (dq - m * self.kp), keep * (dqd - m * self.kd)

    def __repr__(self) -> str:
        return (
            f"ComputedTorque({self.model.robot.name}, "
            f"natural_frequency={self.natural_frequency.tolist()}, "
            f"damping={self.damping.tolist()})"
        )


# --------------------------------------------------------------------------------------------
# Tracking error


def tracking_error(traj, reference: Reference | Sequence[float]) -> np.ndarray:
    """The tracking error ``q_d(t) - q(t)`` at the samples of a trajectory.

    Parameters
    ----------
    traj : Trajectory
        A simulated motion (``t`` (m,), ``q`` (m, n)).
    reference : Reference or array_like of n floats

    Returns
    -------
    ndarray, shape (m, n)
        rad | m.
    """
    ref = _as_reference(reference)
    q = np.asarray(traj.q, dtype=float)
    n = q.shape[1]
    desired = np.array([_evaluate(ref, float(t), n)[0] for t in traj.t]).reshape(q.shape)
    return desired - q


def tracking_summary(traj, reference: Reference | Sequence[float]) -> dict:
    """Per-joint figures of the tracking error, ready for JSON.

    Returns
    -------
    dict
        ``joints`` (names), ``units``, ``max`` (max |e|), ``rms`` (time-weighted RMS of e
        over the run, trapezoidal rule), ``final`` (e at the last sample), each a list of n
        floats in rad | m, and ``max_overall`` (the largest ``max``; mixes rad and m).
    """
    e = tracking_error(traj, reference)
    t = np.asarray(traj.t, dtype=float)
    if e.shape[0] >= 2 and t[-1] > t[0]:
        rms = np.sqrt(np.trapezoid(e**2, t, axis=0) / (t[-1] - t[0]))
    else:
        rms = np.abs(e).max(axis=0) if e.size else np.zeros(e.shape[1])
    peak = np.abs(e).max(axis=0) if e.size else np.zeros(e.shape[1])
    final = e[-1] if e.size else np.zeros(e.shape[1])
    joints = traj.robot.joints
    return {
        "joints": [j.name for j in joints],
        "units": [j.unit for j in joints],
        "max": peak.tolist(),
        "rms": rms.tolist(),
        "final": final.tolist(),
        "max_overall": float(peak.max()) if peak.size else 0.0,
    }
