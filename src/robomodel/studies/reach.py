"""Move the gripper to a chosen point: inverse kinematics, a planned motion, the forces each
drive must create along it, and optionally the closed-loop motion under a controller.

:func:`reach` computes it all and returns a :class:`ReachResult`;
:func:`robomodel.reports.reach_report.run_reach` (what ``robomodel reach`` does) also writes it into
one folder:

* ``reach.json`` — ``target``, ``q_goal``, ``reached``, ``error`` (m), ``duration`` (s),
  ``peak_force``, ``rms_force`` (N·m | N per drive), ``within_limits``, plus the IK solutions,
  the drive report (peak velocity and power per drive, each limit checked) and, with a
  controller, its tracking summary;
* ``trajectory.csv`` — the planned motion with the required forces, in the columns of
  ``robomodel simulate`` (``t, q1..qn, qd1..qdn, qdd1..qddn, Q1..Qn, x, y, z``);
* ``closed_loop.csv`` — with a controller, the simulated motion (same columns) and
  ``tracking.csv`` (``t, e1..en``, the error ``q_d − q``);
* ``figures/`` — joint histories, forces, the tool path in the xy, xz, yz planes and in 3D
  with the target marked, the reachable workspace, and the closed loop against the plan.
"""

from __future__ import annotations

import contextlib
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from robomodel.compiled.model import CompiledModel, compile_model
from robomodel.description.robot import Robot
from robomodel.description.variants import perturbed_robot
from robomodel.studies import control, drive_forces, planning, time_optimal
from robomodel.studies.inverse_kinematics import IKResult, solve_ik, workspace
from robomodel.studies.planning_errors import PlanningError
from robomodel.studies.run_setup import default_max_steps
from robomodel.studies.simulation import DEFAULT_MAX_STEPS_PYTHON, simulate
from robomodel.studies.trajectory import Trajectory

__all__ = [
    "ReachResult",
    "planned_trajectory",
    "reach",
    "reach_forces",
    "PROFILES",
    "CONTROLS",
    "PATHS",
    "METHODS",
    "plan_reference",
]

PROFILES = ("quintic", "trapezoid", "line", "time-optimal")
CONTROLS = ("none", "computed-torque", "pd")
PATHS = ("free", "joint", "tool")
"""The paths a time-optimal motion follows: free (the fastest of all motions, by
collocation), the joint-space line, the tool's straight line (both by TOPP-RA)."""
METHODS = ("dop853", "radau")
"""The closed loop's integrator: explicit DOP853, or implicit Radau with the exact Jacobian
(a high ``natural_frequency``: :func:`robomodel.studies.simulation.simulate`'s ``method``)."""
TOOL_PATH_POINTS = 101
"""Inverse-kinematics points of a tool line's path (a cubic spline through them)."""


@dataclass
class ReachResult:
    """What :func:`reach` found.

    Attributes
    ----------
    ik : IKResult
    summary : dict
        What ``reach.json`` holds (SI units).
    target : numpy.ndarray, shape (3,)
        The gripper point asked for, m.
    workspace : numpy.ndarray, shape (k, 3)
        Sampled reachable gripper points, m.
    plan, planned, closed_loop
        The planned joint motion, as a :class:`Trajectory` with the required forces, and the
        simulated closed loop (``None`` where not computed).
    files : list of Path
        What the report writer wrote (empty until then).
    """

    ik: IKResult
    summary: dict
    target: np.ndarray
    workspace: np.ndarray
    plan: planning.JointTrajectory | None = None
    planned: Trajectory | None = None
    closed_loop: Trajectory | None = None
    files: list[Path] = field(default_factory=list)


def planned_trajectory(
    model: CompiledModel, plan: planning.JointTrajectory, tau: np.ndarray
) -> Trajectory:
    """The plan as a :class:`Trajectory` (for the same CSV columns and figures as a
    simulation): the tool point, energies and the drives' work ``∫ q̇·Q dt`` along it."""
    energy = model.energy(plan.q, plan.qd)
    power = np.sum(plan.qd * tau, axis=1)
    work = np.concatenate([[0.0], np.cumsum(np.diff(plan.t) * (power[1:] + power[:-1]) / 2)])
    return Trajectory(
        robot=model.robot,
        t=plan.t,
        q=plan.q,
        qd=plan.qd,
        qdd=plan.qdd,
        tau=tau,
        tool=model.tool(plan.q),
        T=energy[:, 0],
        P=energy[:, 1],
        work=work,
        status="completed",
        message=f"planned ({plan.kind}), {plan.duration:.6g} s",
        settings={"planner": plan.kind},
    )


def _plan_fn(model, profile, q_start, q_goal, p_start, target, v_max, a_max, samples):
    if profile == "quintic":
        return lambda T: planning.quintic(q_start, q_goal, T, samples=samples)
    if profile == "trapezoid":
        return lambda T: planning.trapezoid(
            q_start, q_goal, v_max=v_max, a_max=a_max, duration=T, samples=samples
        )

    def ik(m, p, q0):
        return solve_ik(m, p, q0=q0, starts=1).q

    return lambda T: planning.cartesian_line(
        model, ik, p_start, target, T, q_start=q_start, samples=samples
    )


def _time_optimal(model, q0, q_goal, p_start, target, path, v_max, a_max, log):
    """The fastest motion along the joint line or the tool line, and what reach.json says
    of it: the method, the grid, the worst force ratio and today's stretched quintic."""
    free = None
    if path == "free":
        free = _free(model, q0, q_goal, v_max, a_max, log)
        path = "joint" if free is None else path
    if free is not None:
        best = free
    else:
        if path == "joint":
            line = time_optimal.JointPath.line(q0, q_goal)
        else:
            log(f"inverse kinematics at {TOOL_PATH_POINTS} points of the tool's straight line")
            line = _tool_line(model, q0, p_start, target)
        log(f"the fastest motion along the {path} path within the drives' limits (TOPP-RA)")
        best = time_optimal.time_optimal(model, line, velocity=v_max, acceleration=a_max)
    quintic = None
    with contextlib.suppress(PlanningError):  # beside it: the quintic stretched, as before
        quintic = drive_forces.fastest_duration(
            model, lambda T: planning.quintic(q0, q_goal, T), lo=0.05, hi=60.0
        )
    extra = {
        "method": "TOPP-RA (reachability analysis), the limits at every grid point"
        if free is None
        else "direct collocation (IPOPT through CasADi), started from the joint line's TOPP-RA",
        "path": path,
        "grid_intervals": len(best.plan.t) - 1,
        "quintic_fastest_duration": quintic,
        "shorter_than_quintic_percent": None
        if quintic is None
        else 100.0 * (1.0 - best.duration / quintic),
    }
    if free is None:
        extra["worst_force_ratio"] = best.worst_force_ratio
    else:
        extra |= {
            "path_constrained_duration": free.path_duration,
            "solver": {
                "converged": free.converged,
                "message": free.message,
                "iterations": free.iterations,
                "seconds": free.seconds,
            },
        }
    return best.plan, extra


def _free(model, q0, q_goal, v_max, a_max, log):
    """The free-path optimum, or ``None`` where casadi is not installed (said in the log)."""
    from robomodel.core.extras import MissingExtra

    if a_max is not None:
        log("an acceleration limit is kept on the joint line only: taking the joint line")
        return None
    try:
        from robomodel.studies.time_optimal_free import free_time_optimal

        log("the fastest motion with the path free (collocation, IPOPT), from the joint line's")
        best = free_time_optimal(model, q0, q_goal, velocity=v_max)
    except MissingExtra as exc:
        log(f"{exc}; taking the joint line instead")
        return None
    if not best.converged:
        log(f"the free-path solver did not improve on the joint line ({best.message})")
    return best


def _tool_line(model, q0, p_start, target) -> time_optimal.JointPath:
    """The tool's straight line as a joint path: IK at equally spaced points, warm-started."""
    points = np.linspace(0.0, 1.0, TOOL_PATH_POINTS)
    qs, q = [], np.asarray(q0, dtype=float)
    for s in points:
        goal = p_start + s * (np.asarray(target) - p_start)
        found = solve_ik(model, goal, q0=q, starts=1)
        if not found.reached:
            raise PlanningError(
                f"the tool's straight line leaves the reachable workspace at s = {s:.2f} "
                f"({np.round(goal, 4).tolist()} m): use --path joint",
                argument="path",
            )
        q = found.q
        qs.append(q)
    return time_optimal.JointPath.through(np.array(qs))


def _default_limits(robot: Robot, value, name: str, fallback: float) -> np.ndarray:
    if value is not None:
        return np.broadcast_to(np.asarray(value, dtype=float), (robot.dof,)).copy()
    own = [getattr(link.limits, name, None) for link in robot.links] if name else []
    return np.array([fallback if v is None else v for v in own] or [fallback] * robot.dof)


def reach_forces(
    model: CompiledModel,
    target: Sequence[float],
    *,
    q_start: Sequence[float] | None = None,
    duration: float | None = 2.0,
    fastest: bool = False,
    profile: str = "quintic",
    v_max: float | Sequence[float] | None = None,
    a_max: float | Sequence[float] | None = None,
    samples: int = 501,
    log: Callable[[str], None] = lambda m: None,
    orientation: np.ndarray | None = None,
    redundancy: str = "start",
    path: str = "free",
) -> tuple[IKResult, dict, planning.JointTrajectory | None, np.ndarray | None]:
    """The open-loop part of :func:`reach` on a compiled model: inverse kinematics, the
    planned motion and the forces the drives must create along it (what a sweep computes
    at each of its points).

    Parameters are those of :func:`reach`.

    Returns
    -------
    ik : IKResult
    summary : dict
        ``reach.json``'s entries but the closed loop's.
    plan : JointTrajectory or None
        ``None`` where the target is out of reach.
    tau : numpy.ndarray, shape (samples, n), or None
        The forces along the plan, N·m | N.
    """
    if profile not in PROFILES:
        raise ValueError(f"profile must be one of {', '.join(PROFILES)}, not {profile!r}")
    if path not in PATHS:
        raise ValueError(f"path must be one of {', '.join(PATHS)}, not {path!r}")
    if orientation is not None and (
        profile == "line" or (profile, path) == ("time-optimal", "tool")
    ):
        raise PlanningError(
            "the straight line moves the tool point only: a pose target needs the "
            "quintic or trapezoid profile",
            argument="orientation",
        )
    robot = model.robot
    n = model.n
    target = np.asarray(target, dtype=float).reshape(3)
    q0 = np.zeros(n) if q_start is None else np.asarray(q_start, dtype=float).reshape(n)
    what = "pose" if orientation is not None else "point"
    log(f"inverse kinematics for the target {what} {target.tolist()} m")
    ik = solve_ik(model, target, q0=q0, orientation=orientation, redundancy=redundancy)
    summary: dict[str, Any] = {
        "robot": robot.name,
        "target": target.tolist(),
        "target_orientation": None if orientation is None else np.asarray(orientation).tolist(),
        "q_start": q0.tolist(),
        "q_goal": ik.q.tolist(),
        "reached": [float(x) for x in model.tool(ik.q)],
        "error": ik.error,
        "orientation_error": ik.orientation_error,
        "redundancy": ik.redundancy,
        "ik": {
            "reachable": ik.reached,
            "message": ik.message,
            "solutions": [s.tolist() for s in ik.solutions],
            "manipulability": ik.manipulability,
            "singular": ik.singular,
            "closest_point": ik.closest_point.tolist(),
        },
    }
    if not ik.reached:
        summary |= {"duration": None, "peak_force": None, "rms_force": None, "within_limits": False}
        return ik, summary, None, None

    p_start = model.tool(q0)
    if profile == "time-optimal":
        plan, summary["time_optimal"] = _time_optimal(
            model, q0, ik.q, p_start, target, path, v_max, a_max, log
        )
    else:
        v = _default_limits(robot, v_max, "velocity", 1.0)
        a = _default_limits(robot, a_max, "", 2.0)
        plan_fn = _plan_fn(model, profile, q0, ik.q, p_start, target, v, a, samples)
        if fastest:
            log("searching the shortest duration within the drives' limits")
            duration = drive_forces.fastest_duration(model, plan_fn, lo=0.05, hi=60.0)
        elif profile == "trapezoid" and duration is None:
            duration = planning.synchronized_min_duration(q0, ik.q, v, a)
        log(f"planning a {profile} motion of {duration:.6g} s")
        plan = plan_fn(float(duration))
    tau = drive_forces.required_forces(model, plan)
    report = drive_forces.drive_report(model, plan, tau)
    summary |= {
        "profile": profile,
        "duration": plan.duration,
        "peak_force": report["peak_force"],
        "rms_force": report["rms_force"],
        "within_limits": report["within_limits"],
        "drives": report,
    }
    return ik, summary, plan, tau


def reach(
    robot: Robot,
    target: Sequence[float],
    *,
    q_start: Sequence[float] | None = None,
    duration: float | None = 2.0,
    fastest: bool = False,
    profile: str = "quintic",
    controller: str = "none",
    natural_frequency: float = 20.0,
    mismatch: float = 0.0,
    v_max: float | Sequence[float] | None = None,
    a_max: float | Sequence[float] | None = None,
    samples: int = 501,
    log: Callable[[str], None] = lambda m: None,
    orientation: np.ndarray | None = None,
    redundancy: str = "start",
    path: str = "free",
    method: str = "dop853",
) -> ReachResult:
    """Plan and check the motion of the gripper from ``q_start`` to ``target``.

    Parameters
    ----------
    robot
        A numeric robot.
    target
        The gripper point in ``O_0``, m, shape (3,).
    q_start
        The start configuration (rad | m); default zero.
    duration, fastest
        The motion's duration (s), or the shortest one of the profile within the robot file's
        force and velocity limits (bisection between 0.05 s and 60 s).
    profile : {"quintic", "trapezoid", "line", "time-optimal"}
        Joint-space quintic, synchronised trapezoidal velocity (``v_max``, ``a_max``; default
        the file's velocity limits or 1, and 2), a straight line of the gripper, or the
        fastest motion along ``path`` within the force and velocity limits (and ``a_max``
        where given): :mod:`robomodel.studies.time_optimal`.
    path : {"free", "joint", "tool"}
        The time-optimal profile's path: free (the fastest motion of all, by collocation
        with IPOPT, :mod:`robomodel.studies.time_optimal_free`; needs ``casadi``, else the
        joint line, said in the log), the joint-space line or the tool's straight line.
    controller : {"none", "computed-torque", "pd"}
        Also simulate the closed loop following the plan; the simulated robot's link masses
        are ``1 + mismatch/100`` times the controller's model.
    natural_frequency
        ω of the error dynamics (rad/s); PD gains are ``ω² diag M`` and ``2ω diag M``.
    orientation : ndarray, shape (3, 3), optional
        The tool frame's rotation in ``O_0`` at the target (a pose target: the inverse
        kinematics solves the full pose; quintic and trapezoid profiles only);
        :func:`robomodel.studies.orientation.rotation_matrix` writes one from rpy angles, a
        quaternion or an axis and angle.
    redundancy : {"start", "centre"}
        Which solution a redundant arm takes: the one nearest ``q_start``, or nearest the
        joint-range centres (:mod:`robomodel.studies.redundancy`).
    method : {"dop853", "radau"}
        The closed loop's integrator: explicit DOP853, whose steps a high
        ``natural_frequency`` holds at ``6/ω`` (refused where they would exceed the step
        budget), or implicit Radau with the exact Jacobian, whose steps it does not hold
        (a stiff loop: ω = 10⁶ rad/s runs in about a second).

    Returns
    -------
    ReachResult
    """
    if profile not in PROFILES:
        raise ValueError(f"profile must be one of {', '.join(PROFILES)}, not {profile!r}")
    if controller not in CONTROLS:
        raise ValueError(f"control must be one of {', '.join(CONTROLS)}, not {controller!r}")
    if method not in METHODS:
        raise PlanningError(
            f"must be one of {', '.join(METHODS)}, not {method!r}", argument="method"
        )
    model = compile_model(robot)
    ik, summary, plan, tau = reach_forces(
        model,
        target,
        q_start=q_start,
        duration=duration,
        fastest=fastest,
        profile=profile,
        v_max=v_max,
        a_max=a_max,
        samples=samples,
        log=log,
        orientation=orientation,
        redundancy=redundancy,
        path=path,
    )
    target = np.asarray(summary["target"])
    cloud = workspace(model, samples=4000)
    if plan is None:
        return ReachResult(ik, summary, target, cloud)
    planned = planned_trajectory(model, plan, tau)
    q0 = np.asarray(summary["q_start"])
    closed = None
    if controller != "none":
        _check_followable(natural_frequency, plan.duration, method)
        log(f"simulating the closed loop ({controller}, mass mismatch {mismatch:g} %)")
        actual = compile_model(perturbed_robot(robot, 1 + mismatch / 100))
        ctl, reference = _controller(model, plan, ik.q, controller, natural_frequency)
        closed = simulate(
            actual, ctl, plan.duration, q0, t_eval=plan.t, progress=False, method=method
        )
        closed.reference = np.array([reference(t)[0] for t in closed.t])
        summary["closed_loop"] = {
            "controller": controller,
            "natural_frequency": natural_frequency,
            "mass_mismatch_percent": mismatch,
            "method": method,
            "integrator": closed.settings["integrator"],
            "steps": closed.stats["steps"],
            "wall_seconds": closed.stats["wall_seconds"],
            "status": closed.status,
            "message": closed.message,
            "tracking": ctl.tracking_summary(closed),
            "final_tool": closed.tool[-1].tolist(),
            "final_error": float(np.linalg.norm(closed.tool[-1] - target)),
        }
    return ReachResult(ik, summary, target, cloud, plan, planned, closed)


def _controller(model: CompiledModel, plan, q_goal, controller: str, natural_frequency: float):
    """The closed loop's controller following ``plan`` (clipped at the robot file's force
    limits), and its reference."""

    reference = plan_reference(plan)
    if controller == "computed-torque":
        ctl = control.ComputedTorque(
            model, reference, natural_frequency=natural_frequency, saturation="robot"
        )
    else:
        diag = np.diagonal(model.mass_matrix(q_goal))
        w = natural_frequency
        ctl = control.PDGravity(model, reference, w**2 * diag, 2 * w * diag, saturation="robot")
    return ctl, reference


def plan_reference(plan: planning.JointTrajectory):
    """``plan.at(t)`` for one time, clamped to the plan's span, as a controller's reference:
    the same polynomials (``plan.pieces``) and round-off rule, evaluated by Horner's rule
    on the interval's coefficients (12 µs a call where ``plan.at`` takes 130: the
    controller calls it at every evaluation of the equations of motion)."""
    pieces = plan.pieces
    x, c = np.asarray(pieces.x, dtype=float), np.asarray(pieces.c, dtype=float)  # (k+1, m, n)
    k = c.shape[0] - 1
    c1 = c[:-1] * np.arange(k, 0, -1)[:, None, None]  # the derivatives' coefficients
    c2 = c1[:-1] * np.arange(k - 1, 0, -1)[:, None, None]
    zero = np.zeros((1, *c.shape[1:]))
    # (m, k+1, 3, n): per interval, the coefficients of q, q̇, q̈ (highest power first)
    stacked = np.stack([c, np.concatenate([zero, c1]), np.concatenate([zero, zero, c2])], axis=2)
    stacked = np.ascontiguousarray(stacked.transpose(1, 0, 2, 3))
    rest = (
        planning.ROUNDOFF
        * np.array(
            [0.0, np.max(np.abs(plan.qd), initial=0.0), np.max(np.abs(plan.qdd), initial=0.0)]
        )[:, None]
    )
    t0, t1, last = float(plan.t[0]), float(plan.t[-1]), len(x) - 2

    def reference(t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        t = min(max(float(t), t0), t1)
        i = min(max(int(np.searchsorted(x, t, side="right")) - 1, 0), last)
        s = t - x[i]
        rows = stacked[i]
        out = rows[0].copy()
        for row in rows[1:]:
            out = out * s + row
        out[1:][np.abs(out[1:]) <= rest[1:]] = 0.0  # round-off rates: exactly zero
        return out[0], out[1], out[2]

    return reference


# DOP853 is stable for steps h with |λ| h below about 6 on the negative real axis; the
# closed loop's error dynamics have the double eigenvalue −ω.
_STABLE_STEP = 6.0


def _check_followable(natural_frequency: float, duration: float, method: str) -> None:
    """Refuse, before it starts, a closed loop whose error dynamics need more steps than a
    run with a Python controller may take: ω·T/6 steps at DOP853's stability limit (a
    bandwidth of 1e6 rad/s ran 191 s of CPU before its budget stopped it). Radau's steps
    are not held by the error dynamics (it is L-stable, with the exact Jacobian): no bound."""
    if not (math.isfinite(natural_frequency) and natural_frequency > 0):
        raise PlanningError(
            f"must be a positive number of rad/s, got {natural_frequency:g}",
            argument="natural_frequency",
        )
    if method == "radau":
        return
    budget = default_max_steps(DEFAULT_MAX_STEPS_PYTHON, 0.0, duration)
    needed = natural_frequency * duration / _STABLE_STEP
    if needed > budget:
        top = _STABLE_STEP * budget / duration
        raise PlanningError(
            f"{natural_frequency:g} rad/s makes the error dynamics too fast to simulate: "
            f"steps of {_STABLE_STEP / natural_frequency:.2g} s, some {needed:.2g} for "
            f"{duration:g} s, beyond the {budget:,} a controller in Python may take; at "
            f"most {top:.3g} rad/s for this motion (a real drive's bandwidth is far lower; "
            "the implicit method radau follows a faster loop)",
            argument="natural_frequency",
        )
