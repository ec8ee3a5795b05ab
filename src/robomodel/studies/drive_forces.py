"""The forces the drives must create along a planned motion, and what the drives can do.

- :func:`required_forces` — the generalized forces Q(t) (inverse dynamics, friction included;
  at rest ``sign(0) = 0``);
- :func:`force_statistics` — each drive's peak and RMS force;
- :func:`drive_report` — per drive peak and RMS force, peak velocity and power, checked
  against the robot file's limits;
- :func:`fastest_duration` — the shortest duration of a planner that keeps within them.

SI units throughout: s, rad or m (per joint), N·m or N, W.

Examples
--------
>>> import numpy as np
>>> from robomodel.compiled.model import compile_model
>>> from robomodel.description.robot_file import load_robot
>>> from robomodel.studies.planning import quintic
>>> model = compile_model(load_robot("mp5"), progress=False)
>>> plan = quintic(np.zeros(5), np.full(5, 0.2), 1.0)
>>> required_forces(model, plan).shape
(501, 5)
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from robomodel.studies.planning import JointTrajectory
from robomodel.studies.planning_errors import PlanningError

_trapezoid = getattr(np, "trapezoid", None) or np.trapz  # numpy < 2 has only trapz

__all__ = ["drive_report", "fastest_duration", "force_statistics", "required_forces"]


def _seconds(value: float, name: str) -> float:
    value = float(value)
    if not (np.isfinite(value) and value > 0):
        raise ValueError(f"{name} must be a positive number of seconds, got {value}")
    return value


def required_forces(model, traj: JointTrajectory) -> np.ndarray:
    """The generalized forces the drives must create along ``traj``.

    ``Q(t) = M(q) q̈ + C(q, q̇) q̇ + g(q) + F(q̇)`` at every sample, one batch call of the
    model's inverse dynamics, with the friction ``F = viscous·q̇ + coulomb·sign(q̇)``.

    At rest (q̇ exactly 0, as a planned motion is at its ends: see :class:`JointTrajectory`)
    ``sign(0) = 0``: the force is the one that holds the arm with no friction term. Static
    friction can only help a drive there, so this is the most it has to give; the least is
    ``sign(Q)·max(|Q| − coulomb, 0)``.

    Parameters
    ----------
    model : CompiledModel
    traj : JointTrajectory
        With ``n`` equal to the model's number of joints.

    Returns
    -------
    ndarray, shape (m, n)
        N·m for revolute joints, N for prismatic ones.
    """
    if traj.n != model.n:
        raise ValueError(f"the trajectory has {traj.n} joints, the model {model.n}")
    return np.asarray(model.inverse_dynamics(traj.q, traj.qd, traj.qdd), dtype=float)


def _within(peak: float, limit: float | None) -> bool:
    return True if limit is None else bool(peak <= limit)


def force_statistics(t: np.ndarray, tau: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Each drive's peak ``max |Q|`` over the samples and RMS ``√(∫Q² dt / T)`` (trapezoidal
    rule; the plain mean over a span of zero), N·m | N, from samples ``t`` (m,), s, and
    ``tau`` (m, n)."""
    peak = np.max(np.abs(tau), axis=0)
    span = t[-1] - t[0]
    rms = np.sqrt(_trapezoid(tau**2, t, axis=0) / span) if span > 0 else np.sqrt(np.mean(tau**2, 0))
    return peak, rms


def drive_report(model, traj: JointTrajectory, tau: np.ndarray | None = None) -> dict:
    """What each drive must deliver along ``traj``, and whether the robot file allows it.

    Parameters
    ----------
    model : CompiledModel
        Its ``robot`` supplies joint names, units and ``Link.limits``.
    traj : JointTrajectory
    tau : ndarray, shape (m, n), optional
        The forces along ``traj``; default :func:`required_forces`.

    Returns
    -------
    dict
        JSON-ready. Lists with one entry per joint: ``joints`` (names), ``force_units``,
        ``peak_force`` (max |Q|), ``rms_force`` (√(∫Q² dt / T), trapezoidal rule),
        ``peak_velocity`` (max |q̇|), ``peak_power`` (max |Q q̇|, W), ``force_limit``,
        ``velocity_limit`` (None = unlimited), ``force_within_limits``,
        ``velocity_within_limits``, ``position_within_limits`` (``lower``/``upper``) and
        ``joint_within_limits``; and ``within_limits``, True where every joint keeps every
        limit. Peaks are over the samples.
    """
    tau = required_forces(model, traj) if tau is None else np.asarray(tau, dtype=float)
    if tau.shape != traj.q.shape:
        raise ValueError(f"tau must have shape {traj.q.shape}, got {tau.shape}")
    links = model.robot.links
    t, qd = traj.t, traj.qd
    peak_force, rms = force_statistics(t, tau)
    peak_velocity = np.max(np.abs(qd), axis=0)
    peak_power = np.max(np.abs(tau * qd), axis=0)
    force_ok, velocity_ok, position_ok = [], [], []
    for j, link in enumerate(links):
        lim = link.limits
        force_ok.append(_within(peak_force[j], lim.force))
        velocity_ok.append(_within(peak_velocity[j], lim.velocity))
        low = lim.lower is None or bool(np.min(traj.q[:, j]) >= lim.lower)
        high = lim.upper is None or bool(np.max(traj.q[:, j]) <= lim.upper)
        position_ok.append(low and high)
    joint_ok = [a and b and c for a, b, c in zip(force_ok, velocity_ok, position_ok, strict=True)]
    return {
        "duration": traj.duration,
        "joints": [link.joint.name for link in links],
        "force_units": [link.joint.force_unit for link in links],
        "peak_force": peak_force.tolist(),
        "rms_force": rms.tolist(),
        "peak_velocity": peak_velocity.tolist(),
        "peak_power": peak_power.tolist(),
        "force_limit": [link.limits.force for link in links],
        "velocity_limit": [link.limits.velocity for link in links],
        "force_within_limits": force_ok,
        "velocity_within_limits": velocity_ok,
        "position_within_limits": position_ok,
        "joint_within_limits": joint_ok,
        "within_limits": all(joint_ok),
    }


def fastest_duration(
    model,
    plan_fn: Callable[[float], JointTrajectory],
    *,
    lo: float,
    hi: float,
    tol: float = 1e-3,
) -> float:
    """The shortest duration in ``[lo, hi]`` at which a planner's motion keeps the limits.

    Bisection on T: ``plan_fn(T)`` is planned, its :func:`required_forces` computed and
    :func:`drive_report` checked. Feasibility is assumed monotone in T (true for the
    joint-space planners here when the limits bind through velocities and accelerations).

    Parameters
    ----------
    model : CompiledModel
    plan_fn : callable
        ``plan_fn(duration) -> JointTrajectory``.
    lo, hi : float
        The bracket, s (0 < lo < hi).
    tol : float
        Width of the final bracket, s.

    Returns
    -------
    float
        A duration T, s, within limits, with ``T − tol`` not (unless ``T == lo``).

    Raises
    ------
    ValueError
        Even ``hi`` violates a limit, or a bad bracket.
    """
    lo = _seconds(lo, "lo")
    hi = _seconds(hi, "hi")
    if not lo < hi or not tol > 0:
        raise ValueError(f"need 0 < lo < hi and tol > 0, got lo={lo}, hi={hi}, tol={tol}")

    def feasible(duration: float) -> bool:
        return drive_report(model, plan_fn(duration))["within_limits"]

    if not feasible(hi):
        report = drive_report(model, plan_fn(hi))
        bad = [
            n
            for n, ok in zip(report["joints"], report["joint_within_limits"], strict=True)
            if not ok
        ]
        raise PlanningError(
            f"even the longest duration {hi:.6g} s violates the limits of joint(s) "
            f"{', '.join(bad)}: lengthen hi or relax the limits"
        )
    if feasible(lo):
        return lo
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        if feasible(mid):
            hi = mid
        else:
            lo = mid
    return hi
