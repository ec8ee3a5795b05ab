"""The fastest rest-to-rest motion with the path free: minimum time by direct collocation.

Where :mod:`robomodel.studies.time_optimal` keeps a given path and finds the fastest way
along it, here the path is free too: the joints may leave the straight line wherever that
lets the drives work harder together. The problem is a nonlinear programme in the duration
``T`` and the states at ``N + 1`` equally spaced instants::

    minimise T  over  T, q_k, q̇_k (k = 0..N), u_k (k = 0..N-1)
    subject to  q̇_{k+1} = q̇_k + h u_k,   q_{k+1} = q_k + h q̇_k + h² u_k / 2   (h = T / N),
                |ID(q_k, q̇_k, u_k)_j| ≤ F_j  and  |ID(q_{k+1}, q̇_{k+1}, u_k)_j| ≤ F_j,
                |q̇_k,j| ≤ v_j,  lower_j ≤ q_k,j ≤ upper_j,
                q_0 = q_start, q_N = q_goal, q̇_0 = q̇_N = 0,

the acceleration constant on each interval, so that position and velocity are exact between
the instants, the velocity is extreme at them, and the forces are held at both ends of each
interval (a piecewise-linear acceleration let the solver chatter: its velocity overshot the
limits between the instants by a factor 2.7 at N = 30). ID is the robot's inverse dynamics
(friction included) as a CasADi graph of the same kernel plan the compiled model runs
(:func:`robomodel.export.casadi_code.casadi_functions`): IPOPT, the interior-point solver
CasADi ships, gets exact first and second derivatives. It starts from the path-constrained
optimum along the joint line, so its answer is never slower than that one; where IPOPT
does not converge, that one is the answer and the result says so.

SI units: s, rad | m, N·m | N.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy.interpolate import PPoly

from robomodel.studies import time_optimal
from robomodel.studies.planning import JointTrajectory
from robomodel.studies.planning_errors import PlanningError

__all__ = ["FreeTimeOptimal", "INTERVALS", "free_time_optimal"]

INTERVALS = 60
"""Collocation intervals of the free-path problem."""
MAX_ITERATIONS = 500
"""IPOPT's iteration budget."""


@dataclass(frozen=True)
class FreeTimeOptimal:
    """The fastest motion with the path free.

    Attributes
    ----------
    plan : JointTrajectory
        ``kind="time-optimal (free path)"``; exact between its samples (the acceleration
        is linear in time on each interval).
    duration : float
        s.
    path_duration : float
        The path-constrained optimum along the joint line it started from, s.
    converged : bool
        Whether IPOPT converged; if not, ``plan`` is the path-constrained motion.
    message : str
        IPOPT's return status, or why the path-constrained motion was kept.
    iterations : int
    seconds : float
        The solver's wall time, s.
    """

    plan: JointTrajectory
    duration: float
    path_duration: float
    converged: bool
    message: str
    iterations: int
    seconds: float


def _limits(robot, given, name: str) -> np.ndarray:
    if given is not None:
        return np.broadcast_to(np.asarray(given, dtype=float), (robot.dof,)).astype(float)
    own = [getattr(link.limits, name) for link in robot.links]
    return np.array([math.inf if v is None else float(v) for v in own])


def free_time_optimal(
    model,
    q_start: Sequence[float],
    q_goal: Sequence[float],
    *,
    force: float | Sequence[float] | None = None,
    velocity: float | Sequence[float] | None = None,
    intervals: int = INTERVALS,
    max_iterations: int = MAX_ITERATIONS,
    functions: dict | None = None,
) -> FreeTimeOptimal:
    """The minimum-time rest-to-rest motion from ``q_start`` to ``q_goal``, path free.

    Parameters
    ----------
    model : CompiledModel
        The robot: its description gives the CasADi graph, its kernels the start (the
        path-constrained optimum along the joint line) and the check.
    q_start, q_goal
        Configurations (n,), rad | m.
    force, velocity
        Per-joint limits (N·m | N, rad/s | m/s); default the robot file's.
    intervals
        Collocation intervals N.
    max_iterations
        IPOPT's budget.
    functions
        The robot's CasADi functions, where already built (``casadi_functions``).

    Returns
    -------
    FreeTimeOptimal

    Raises
    ------
    PlanningError
        As :func:`robomodel.studies.time_optimal.time_optimal` (no limits, drives too weak).
    robomodel.core.extras.MissingExtra
        ``casadi`` is not installed.
    """
    import casadi as ca

    from robomodel.export.casadi_code import casadi_functions

    robot = model.robot
    n = robot.dof
    a, b = np.asarray(q_start, dtype=float), np.asarray(q_goal, dtype=float)
    line = time_optimal.time_optimal(model, time_optimal.JointPath.line(a, b), force=force,
                                     velocity=velocity)  # fmt: skip
    if not 4 <= int(intervals) <= 2000:
        raise PlanningError(f"intervals: between 4 and 2 000, got {intervals}")
    f_lim, v_lim = _limits(robot, force, "force"), _limits(robot, velocity, "velocity")
    lower = np.array([-math.inf if k.limits.lower is None else k.limits.lower for k in robot.links])
    upper = np.array([math.inf if k.limits.upper is None else k.limits.upper for k in robot.links])
    inverse = (functions or casadi_functions(robot))["inverse_dynamics"]
    m = int(intervals)
    start = time.perf_counter()
    opti = ca.Opti()
    T = opti.variable()
    Q, QD = opti.variable(n, m + 1), opti.variable(n, m + 1)
    U = opti.variable(n, m)
    h = T / m
    opti.minimize(T)
    opti.subject_to(opti.bounded(1e-3, T, 1e4))
    opti.subject_to(QD[:, 1:] == QD[:, :-1] + h * U)
    opti.subject_to(Q[:, 1:] == Q[:, :-1] + h * QD[:, :-1] + h**2 * U / 2)
    limited = np.isfinite(f_lim)
    for k in range(m):
        for at in (k, k + 1):  # the force at both ends of the interval
            tau = inverse(Q[:, at], QD[:, at], U[:, k])
            for j in np.flatnonzero(limited):
                opti.subject_to(opti.bounded(-f_lim[j], tau[j], f_lim[j]))
    for j in range(n):
        if math.isfinite(v_lim[j]):
            opti.subject_to(opti.bounded(-v_lim[j], QD[j, :], v_lim[j]))
        if math.isfinite(lower[j]) and math.isfinite(upper[j]):
            opti.subject_to(opti.bounded(lower[j], Q[j, :], upper[j]))
    opti.subject_to(Q[:, 0] == a)
    opti.subject_to(Q[:, m] == b)
    opti.subject_to(QD[:, 0] == 0)
    opti.subject_to(QD[:, m] == 0)
    # the start: the path-constrained optimum, at the collocation instants
    times = np.linspace(0.0, line.duration, m + 1)
    q0, qd0, _ = line.plan.at(times)
    opti.set_initial(T, line.duration)
    opti.set_initial(Q, q0.T)
    opti.set_initial(QD, qd0.T)
    opti.set_initial(U, (np.diff(qd0, axis=0) / (line.duration / m)).T)
    opti.solver(
        "ipopt",
        {"print_time": False},
        {"print_level": 0, "max_iter": int(max_iterations), "sb": "yes", "tol": 1e-8},
    )
    try:
        solved = opti.solve()
        stats, converged = solved.stats(), True
        values = (solved.value(T), solved.value(Q), solved.value(QD), solved.value(U))
    except RuntimeError:  # no convergence: the path-constrained motion stays the answer
        stats, converged = opti.stats(), False
        values = None
    seconds = time.perf_counter() - start
    message = str(stats.get("return_status", ""))
    iterations = int(stats.get("iter_count", 0))
    if not converged or values[0] > line.duration:
        why = message if not converged else "no shorter than the path-constrained motion"
        return FreeTimeOptimal(
            line.plan, line.duration, line.duration, False, why, iterations, seconds
        )
    duration, q, qd, u = values
    plan = _trajectory(float(duration), *(np.reshape(v, (n, -1)) for v in (q, qd, u)))
    return FreeTimeOptimal(plan, float(duration), line.duration, True, message, iterations, seconds)


def _trajectory(duration: float, q: np.ndarray, qd: np.ndarray, u: np.ndarray):
    """The collocation's motion: the acceleration ``u_k`` constant on each interval."""
    m = q.shape[1] - 1
    t = np.linspace(0.0, duration, m + 1)
    pieces = PPoly(np.stack([u.T / 2, qd[:, :-1].T, q[:, :-1].T]), t)
    speed = qd.T.copy()
    speed[0] = speed[-1] = 0.0
    accel = np.vstack([u.T, u.T[-1:]])  # at each instant: the interval that starts there
    return JointTrajectory(t, q.T, speed, accel, pieces, kind="time-optimal (free path)")
