"""Motion to a point: joint-space and Cartesian trajectories, and the drives' forces along them.

Planners return a :class:`JointTrajectory`: samples ``t, q, q̇, q̈`` for plots, files and batch
dynamics, and the exact piecewise polynomial they came from (``at(times)``) for controllers
and checks between the samples.

- :func:`quintic` — one quintic polynomial per joint meeting position, velocity and
  acceleration at both ends (rest to rest by default).
- :func:`trapezoid` — trapezoidal velocity per joint (triangular for short moves) with
  per-joint velocity and acceleration limits, synchronised so that every joint starts and
  stops together; :func:`synchronized_min_duration` gives the shortest such motion.
- :func:`cartesian_line` — the tool point on a straight line with a quintic time scaling, by
  inverse kinematics at each sample and the Jacobian for the rates.

The forces the drives must create along a plan are :mod:`robomodel.studies.drive_forces`'.

SI units throughout: s, rad or m (per joint), N·m or N, W.

Examples
--------
>>> import numpy as np
>>> traj = quintic(np.zeros(2), np.array([1.0, -0.5]), 2.0)
>>> traj.duration, traj.q.shape
(2.0, (501, 2))
>>> q, qd, qdd = traj.at(1.0)          # half way: the middle, at the peak velocity
>>> q.round(6).tolist(), qd.round(6).tolist()
([0.5, -0.25], [0.9375, -0.46875])
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numpy as np
from scipy.interpolate import PPoly, make_interp_spline

from robomodel.studies.planning_errors import PlanningError
from robomodel.studies.tool_acceleration import tool_bias_acceleration

__all__ = [
    "ROUNDOFF",
    "at_rest",
    "JointTrajectory",
    "quintic",
    "trapezoid",
    "synchronized_min_duration",
    "cartesian_line",
]


@dataclass(frozen=True, eq=False)
class JointTrajectory:
    """A planned joint motion: samples and the exact piecewise polynomial behind them.

    Attributes
    ----------
    t : ndarray, shape (m,)
        Sample times, s, from 0 to :attr:`duration`.
    q, qd, qdd : ndarray, shape (m, n)
        Joint positions (rad or m), velocities (rad/s or m/s) and accelerations (rad/s² or
        m/s²) at the samples; they are ``at(t)``.
    pieces : scipy.interpolate.PPoly
        ``q(t)`` as a piecewise polynomial with values in R^n (breakpoints in s); the
        planners build it analytically (quintic, trapezoid) or as the quintic Hermite
        interpolant of exact ``q, q̇, q̈`` at the samples (Cartesian line).
    kind : str
        Which planner made it (``"quintic"``, ``"trapezoid"``, ``"line"``, ``"samples"``).

    Notes
    -----
    A velocity or acceleration within round-off of zero (``ROUNDOFF`` times the motion's
    largest, :func:`at_rest`) is exactly zero, in the samples and in :meth:`at`: a motion
    planned to end at rest ends at rest, so a Coulomb friction ``c·sign(q̇)`` is not switched
    on there by a velocity of 1e-15 rad/s in a direction set by round-off.
    """

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    pieces: PPoly = field(repr=False)
    kind: str = "samples"

    @property
    def duration(self) -> float:
        """The motion's duration T, s."""
        return float(self.t[-1] - self.t[0])

    @property
    def n(self) -> int:
        """Number of joints."""
        return int(self.q.shape[1])

    def at(self, times: float | np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Evaluate the motion exactly (from :attr:`pieces`, not by interpolating samples).

        Parameters
        ----------
        times : float or array_like, shape (k,)
            Times, s. Outside ``[t[0], t[-1]]`` the robot holds the end position at rest
            (q̇ = q̈ = 0).

        Returns
        -------
        q, qd, qdd : ndarray, shape (n,) for a scalar time or (k, n)
            Positions, velocities and accelerations.
        """
        tt = np.asarray(times, dtype=float)
        scalar = tt.ndim == 0
        tt = np.atleast_1d(tt)
        t0, t1 = float(self.t[0]), float(self.t[-1])
        inside = (tt >= t0) & (tt <= t1)
        clipped = np.clip(tt, t0, t1)
        q = self.pieces(clipped)
        qd = at_rest(self.pieces(clipped, nu=1) * inside[:, None], self._rate_scales[0])
        qdd = at_rest(self.pieces(clipped, nu=2) * inside[:, None], self._rate_scales[1])
        if scalar:
            return q[0], qd[0], qdd[0]
        return q, qd, qdd

    @cached_property
    def _rate_scales(self) -> tuple[float, float]:
        """The largest sampled |q̇| and |q̈|: the scales of round-off in :meth:`at`."""
        return float(np.max(np.abs(self.qd), initial=0.0)), float(
            np.max(np.abs(self.qdd), initial=0.0)
        )

    @classmethod
    def from_samples(
        cls,
        t: np.ndarray,
        q: np.ndarray,
        qd: np.ndarray,
        qdd: np.ndarray,
        kind: str = "samples",
    ) -> JointTrajectory:
        """The trajectory through exact samples, joined by quintic Hermite segments.

        Each segment meets ``q, q̇, q̈`` at both of its samples, so the motion is C² and
        reproduces any polynomial of degree ≤ 5 exactly.

        Parameters
        ----------
        t : array_like, shape (m,)
            Strictly increasing times, s.
        q, qd, qdd : array_like, shape (m, n)
        """
        t = np.asarray(t, dtype=float)
        q, qd, qdd = (np.atleast_2d(np.asarray(a, dtype=float)) for a in (q, qd, qdd))
        if t.ndim != 1 or t.size < 2 or np.any(np.diff(t) <= 0):
            raise ValueError("t must be a strictly increasing 1-D array of 2 or more times")
        for name, a in (("q", q), ("qd", qd), ("qdd", qdd)):
            if a.shape != (t.size, q.shape[1]):
                raise ValueError(f"{name} must have shape {(t.size, q.shape[1])}, got {a.shape}")
        coeffs = _hermite5(np.diff(t), q[:-1], qd[:-1], qdd[:-1], q[1:], qd[1:], qdd[1:])
        return _from_pieces(PPoly(coeffs, t), t, kind)


ROUNDOFF = 1e3 * np.finfo(float).eps
"""A rate within this fraction of the motion's largest is round-off: exactly zero."""


def at_rest(rates: np.ndarray, scale: float | None = None) -> np.ndarray:
    """``rates`` with the entries within round-off of zero set to exactly zero.

    Parameters
    ----------
    rates : ndarray, shape (m, n)
        Velocities or accelerations of a motion (rad/s, m/s; rad/s², m/s²).
    scale : float, optional
        The motion's largest |rate|; default: the largest in ``rates``.

    Returns
    -------
    ndarray, shape (m, n)
        A new array; entries with ``|x| <= ROUNDOFF * scale`` are 0.

    Examples
    --------
    >>> at_rest(np.array([[1.0, -3.6e-15], [0.5, 2e-3]])).tolist()
    [[1.0, 0.0], [0.5, 0.002]]
    """
    rates = np.asarray(rates, dtype=float)
    if scale is None:
        scale = float(np.max(np.abs(rates), initial=0.0))
    return np.where(np.abs(rates) <= ROUNDOFF * scale, 0.0, rates)


def _from_pieces(pieces: PPoly, t: np.ndarray, kind: str) -> JointTrajectory:
    """The motion ``pieces`` sampled at ``t``, its round-off rates exactly zero."""
    qd, qdd = at_rest(pieces(t, nu=1)), at_rest(pieces(t, nu=2))
    return JointTrajectory(t, pieces(t), qd, qdd, pieces, kind)


def _hermite5(h, p0, v0, a0, p1, v1, a1) -> np.ndarray:
    """Coefficients (6, k, n), highest power first, of the quintics on intervals of length
    ``h`` (k,) meeting value, slope and curvature at both ends (arrays (k, n))."""
    h = np.asarray(h, dtype=float)[:, None]
    dp = p1 - p0
    c3 = (20 * dp - (8 * v1 + 12 * v0) * h - (3 * a0 - a1) * h**2) / (2 * h**3)
    c4 = (-30 * dp + (14 * v1 + 16 * v0) * h + (3 * a0 - 2 * a1) * h**2) / (2 * h**4)
    c5 = (12 * dp - 6 * (v1 + v0) * h - (a0 - a1) * h**2) / (2 * h**5)
    return np.stack([c5, c4, c3, a0 / 2, v0, p0])


def _vector(value: Any, n: int, name: str) -> np.ndarray:
    a = np.asarray(value, dtype=float)
    if a.ndim == 0:
        a = np.full(n, float(a))
    if a.shape != (n,):
        raise ValueError(f"{name} must be a number or have {n} entries, got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} must be finite, got {a}")
    return a


def _endpoints(q_start: Any, q_goal: Any) -> tuple[np.ndarray, np.ndarray]:
    q0 = np.atleast_1d(np.asarray(q_start, dtype=float))
    if q0.ndim != 1:
        raise ValueError(f"q_start must be a vector, got shape {q0.shape}")
    return _vector(q0, q0.size, "q_start"), _vector(q_goal, q0.size, "q_goal")


def _check_duration(duration: float, name: str = "duration") -> float:
    duration = float(duration)
    if not (np.isfinite(duration) and duration > 0):
        raise ValueError(f"{name} must be a positive number of seconds, got {duration}")
    return duration


def _sample_times(duration: float, samples: int) -> np.ndarray:
    if int(samples) != samples or samples < 2:
        raise ValueError(f"samples must be an integer of at least 2, got {samples}")
    return np.linspace(0.0, duration, int(samples))


def quintic(
    q_start: Any,
    q_goal: Any,
    duration: float,
    *,
    qd_start: Any = None,
    qd_goal: Any = None,
    qdd_start: Any = None,
    qdd_goal: Any = None,
    samples: int = 501,
) -> JointTrajectory:
    """A quintic polynomial per joint from ``q_start`` to ``q_goal`` in ``duration``.

    The six coefficients per joint are the unique ones meeting position, velocity and
    acceleration at both ends; ``None`` boundary rates are zero (rest to rest, where the
    peak velocity is ``15/8 Δq/T`` and the peak acceleration ``10/√3 Δq/T²``).

    Parameters
    ----------
    q_start, q_goal : array_like, shape (n,)
        Joint positions, rad or m.
    duration : float
        T, s (> 0).
    qd_start, qd_goal : array_like, shape (n,), optional
        Boundary velocities, rad/s or m/s.
    qdd_start, qdd_goal : array_like, shape (n,), optional
        Boundary accelerations, rad/s² or m/s².
    samples : int
        Number of equally spaced samples in ``[0, T]``.

    Returns
    -------
    JointTrajectory
        One polynomial segment; ``at`` evaluates it exactly.
    """
    q0, q1 = _endpoints(q_start, q_goal)
    n = q0.size
    T = _check_duration(duration)
    rates = []
    for name, value in (
        ("qd_start", qd_start),
        ("qdd_start", qdd_start),
        ("qd_goal", qd_goal),
        ("qdd_goal", qdd_goal),
    ):
        rates.append(np.zeros(n) if value is None else _vector(value, n, name))
    v0, a0, v1, a1 = (r[None, :] for r in rates)
    coeffs = _hermite5([T], q0[None, :], v0, a0, q1[None, :], v1, a1)
    return _from_pieces(PPoly(coeffs, [0.0, T]), _sample_times(T, samples), "quintic")


def _trapezoid_limits(q0, q1, v_max, a_max):
    n = q0.size
    v = _vector(v_max, n, "v_max")
    a = _vector(a_max, n, "a_max")
    if np.any(v <= 0) or np.any(a <= 0):
        raise ValueError(f"v_max and a_max must be positive, got {v} and {a}")
    return np.abs(q1 - q0), v, a


def _min_durations(distance: np.ndarray, v: np.ndarray, a: np.ndarray) -> np.ndarray:
    """Per joint, the shortest time to move ``distance`` from rest to rest (s)."""
    cruise = distance >= v**2 / a
    return np.where(cruise, distance / v + v / a, 2 * np.sqrt(distance / a))


def synchronized_min_duration(q_start: Any, q_goal: Any, v_max: Any, a_max: Any) -> float:
    """The shortest duration of a synchronised trapezoidal motion, s.

    That is the slowest joint's own minimum time: ``Δq/v + v/a`` with a cruise phase
    (``Δq ≥ v²/a``), ``2 √(Δq/a)`` for a triangular profile otherwise.

    Parameters
    ----------
    q_start, q_goal : array_like, shape (n,)
        rad or m.
    v_max, a_max : float or array_like, shape (n,)
        Velocity (rad/s or m/s) and acceleration (rad/s² or m/s²) limits, > 0.
    """
    q0, q1 = _endpoints(q_start, q_goal)
    distance, v, a = _trapezoid_limits(q0, q1, v_max, a_max)
    return float(np.max(_min_durations(distance, v, a), initial=0.0))


def trapezoid(
    q_start: Any,
    q_goal: Any,
    *,
    v_max: Any,
    a_max: Any,
    duration: float | None = None,
    samples: int = 501,
) -> JointTrajectory:
    """Synchronised trapezoidal-velocity motion: every joint starts and stops together.

    The duration T is the slowest joint's minimum time (or ``duration``). Each joint
    accelerates at its own ``a_max`` to the cruise velocity
    ``v = 2Δq / (T + √(T² − 4Δq/a))`` (≤ ``v_max``), cruises, and decelerates at ``a_max``;
    where ``v`` would need no cruise phase the profile is triangular. Velocity and
    acceleration therefore never exceed the limits, and q(T) is the goal.

    Parameters
    ----------
    q_start, q_goal : array_like, shape (n,)
        rad or m.
    v_max, a_max : float or array_like, shape (n,)
        Per-joint velocity (rad/s or m/s) and acceleration (rad/s² or m/s²) limits, > 0.
    duration : float, optional
        T, s; at least :func:`synchronized_min_duration`.
    samples : int
        Number of equally spaced samples in ``[0, T]``.

    Returns
    -------
    JointTrajectory
        Piecewise quadratic per joint, breakpoints at every joint's phase switches.

    Raises
    ------
    ValueError
        ``duration`` is shorter than some joint can manage; the message names the joint and
        the minimum duration.
    """
    q0, q1 = _endpoints(q_start, q_goal)
    distance, v_lim, a = _trapezoid_limits(q0, q1, v_max, a_max)
    t_min = _min_durations(distance, v_lim, a)
    T_min = float(np.max(t_min, initial=0.0))
    if duration is None:
        if T_min == 0.0:
            raise PlanningError("q_start equals q_goal: give a duration for a motion at rest")
        T = T_min
    else:
        T = _check_duration(duration)
        slow = int(np.argmax(t_min - T))
        if t_min[slow] > T * (1 + 1e-12):
            raise PlanningError(
                f"{T:.6g} s is too short: joint {slow + 1} needs at least "
                f"{t_min[slow]:.6g} s; the minimum duration is {T_min:.6g} s",
                argument="duration",
            )
    sign = np.sign(q1 - q0)
    disc = np.sqrt(np.maximum(T**2 - 4 * distance / a, 0.0))
    v = 2 * distance / (T + disc)  # the smaller root of v (T - v/a) = Δq, stable form
    v = np.minimum(v, v_lim)
    ta = np.minimum(v / a, T / 2)
    breaks = np.unique(np.concatenate([[0.0, T], ta, T - ta]))
    breaks = breaks[np.concatenate([[True], np.diff(breaks) > 1e-12 * T])]
    breaks[-1] = T
    left, mid = breaks[:-1], (breaks[:-1] + breaks[1:]) / 2
    coeffs = np.zeros((3, left.size, q0.size))
    for j in range(q0.size):
        s, vj, aj, tj = sign[j], v[j], a[j], ta[j]
        for k, (tl, tm) in enumerate(zip(left, mid, strict=True)):
            if tm < tj:  # accelerating
                c = (s * aj / 2, s * aj * tl, q0[j] + s * aj * tl**2 / 2)
            elif tm > T - tj:  # decelerating, written from the goal
                r = T - tl
                c = (-s * aj / 2, s * aj * r, q1[j] - s * aj * r**2 / 2)
            else:  # cruising
                c = (0.0, s * vj, q0[j] + s * vj * (tl - tj / 2))
            coeffs[:, k, j] = c
    return _from_pieces(PPoly(coeffs, breaks), _sample_times(T, samples), "trapezoid")


def _quintic_scaling(tau: np.ndarray, T: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """s(t), ṡ(t), s̈(t) of the rest-to-rest quintic 0 → 1, with τ = t/T."""
    s = tau**3 * (10 - 15 * tau + 6 * tau**2)
    sd = 30 * tau**2 * (1 - tau) ** 2 / T
    sdd = 60 * tau * (1 - 3 * tau + 2 * tau**2) / T**2
    return s, sd, sdd


def cartesian_line(
    model,
    ik_solver: Callable[[Any, np.ndarray, np.ndarray], np.ndarray],
    p_start: Any,
    p_goal: Any,
    duration: float,
    *,
    q_start: Any,
    samples: int = 201,
    tolerance: float = 1e-6,
) -> JointTrajectory:
    """The tool point on the straight line from ``p_start`` to ``p_goal``.

    The path is ``p(t) = p_start + s(t) (p_goal − p_start)`` with the rest-to-rest quintic
    time scaling ``s = 10τ³ − 15τ⁴ + 6τ⁵``, ``τ = t/T``.

    Method: positions by inverse kinematics at each sample, warm-started from the previous
    sample's solution (the first from ``q_start``). Rates from the Jacobian, not by
    differencing the IK path: ``q̇ = J⁺ṗ + N q̇ₛ`` and ``q̈ = J⁺(p̈ − J̇q̇) + N q̈ₛ``, with
    J the tool point's 3×n Jacobian, ``N = I − J⁺J`` its null-space projector and
    ``q̇ₛ = q'(s) ṡ``, ``q̈ₛ = q''(s) ṡ² + q'(s) s̈`` from a degree-5 interpolating spline
    (scipy ``make_interp_spline``) of the IK samples as functions of the path parameter s.
    The task-space part is exact (``J̇q̇`` from the Jacobian and the tool point,
    :func:`~robomodel.studies.tool_acceleration.tool_bias_acceleration`); the spline only
    supplies the self-motion a redundant robot's IK chooses (zero when J has full column
    rank). Between samples :meth:`JointTrajectory.at` is the quintic Hermite interpolant of
    these exact ``q, q̇, q̈``.

    Parameters
    ----------
    model : CompiledModel
        Supplies ``tool(q)`` and ``jacobian(q)`` for batches.
    ik_solver : callable
        ``ik_solver(model, target, q0) -> q``: joint positions (n,) putting the tool point at
        ``target`` (3,), m, starting from ``q0`` (n,).
    p_start, p_goal : array_like, shape (3,)
        The line's ends in ``O_0``, m.
    duration : float
        T, s.
    q_start : array_like, shape (n,)
        The configuration the motion starts from (the first IK guess); the tool should be
        at ``p_start`` there.
    samples : int
        Number of IK samples, equally spaced in time.
    tolerance : float
        Largest accepted distance of an IK solution's tool point from its target, m.

    Returns
    -------
    JointTrajectory

    Raises
    ------
    ValueError
        The IK misses a point of the line by more than ``tolerance`` (it leaves the
        workspace), or the line's velocity is out of the Jacobian's range (a singularity).
    """
    p0 = _vector(p_start, 3, "p_start")
    p1 = _vector(p_goal, 3, "p_goal")
    T = _check_duration(duration)
    t = _sample_times(T, samples)
    n = int(model.n)
    q_prev = _vector(q_start, n, "q_start")
    s, sd, sdd = _quintic_scaling(t / T, T)
    d = p1 - p0
    targets = p0 + s[:, None] * d
    q = np.empty((t.size, n))
    for i, target in enumerate(targets):
        q_prev = np.asarray(ik_solver(model, target.copy(), q_prev.copy()), dtype=float)
        if q_prev.shape != (n,) or not np.all(np.isfinite(q_prev)):
            raise ValueError(f"ik_solver returned {q_prev!r} at t = {t[i]:.6g} s")
        q[i] = q_prev
    miss = np.linalg.norm(model.tool(q) - targets, axis=1)
    worst = int(np.argmax(miss))
    if miss[worst] > tolerance:
        raise PlanningError(
            f"the line leaves the reachable workspace: at t = {t[worst]:.6g} s (s = "
            f"{s[worst]:.4g}) the IK misses {targets[worst].tolist()} by {miss[worst]:.3g} m"
        )
    jac = model.jacobian(q)[:, :3, :]
    pinv = np.linalg.pinv(jac, rcond=1e-10)
    residual = np.linalg.norm(np.einsum("kij,kj->ki", jac, pinv @ d) - d) / max(
        np.linalg.norm(d), 1e-300
    )
    if np.linalg.norm(d) > 0 and residual > 1e-6:
        sigma = np.linalg.svd(jac, compute_uv=False)[:, -1]
        k = int(np.argmin(sigma))
        raise PlanningError(
            f"the line passes a singular configuration near t = {t[k]:.6g} s "
            f"(smallest singular value of the position Jacobian {sigma[k]:.3g}); "
            "its direction cannot be followed"
        )
    null = np.eye(n) - pinv @ jac
    if t.size > 5:  # the IK path q(s) as a degree-5 spline in the path parameter s
        spline = make_interp_spline(s, q, k=5)
        dq_ds, d2q_ds2 = spline(s, 1), spline(s, 2)
    else:
        dq_ds = d2q_ds2 = np.zeros_like(q)
    qd_s = sd[:, None] * dq_ds
    qdd_s = sd[:, None] ** 2 * d2q_ds2 + sdd[:, None] * dq_ds
    pd = sd[:, None] * d
    pdd = sdd[:, None] * d
    qd = np.einsum("kij,kj->ki", pinv, pd) + np.einsum("kij,kj->ki", null, qd_s)
    bias = tool_bias_acceleration(model, q, qd)
    qdd = np.einsum("kij,kj->ki", pinv, pdd - bias) + np.einsum("kij,kj->ki", null, qdd_s)
    return JointTrajectory.from_samples(t, q, qd, qdd, kind="line")
