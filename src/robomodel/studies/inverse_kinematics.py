"""Inverse kinematics: joint values that put the gripper point (and, optionally, the last
frame's orientation) where asked.

:func:`solve_ik` works for any robot: it minimises the task residual by damped least
squares on the compiled Jacobian, with the joint limits respected, from several starts: all
starts at once by a vectorised Levenberg–Marquardt loop on the batch kernels (about 1 ms for
8 starts on mp5), and, where none of them reaches the target, the best end points refined by
:func:`scipy.optimize.least_squares` (bounded trust region) and damped Gauss–Newton steps.
:func:`mp5_closed_form` gives every branch of the seed paper's robot in closed form, and
:func:`workspace` samples the reachable points.

Units are SI throughout: joint values in rad (revolute) or m (prismatic), points in m.

Examples
--------
>>> import numpy as np
>>> from robomodel.compiled.model import compile_model
>>> from robomodel.description.robot_file import load_robot
>>> model = compile_model(load_robot("mp5"))
>>> result = solve_ik(model, [0.1, 0.25, 0.7])
>>> result.reached, bool(np.linalg.norm(model.tool(result.q) - [0.1, 0.25, 0.7]) < 1e-9)
(True, True)
>>> [np.round(model.tool(q), 12) for q in mp5_closed_form(model, [0.1, 0.25, 0.7])][0]
array([0.1 , 0.25, 0.7 ])
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import least_squares

from robomodel.compiled.model import CompiledModel
from robomodel.studies.ik_task import PoseTask, polish
from robomodel.studies.redundancy import nearest_solution, preferred_configuration

__all__ = [
    "IKResult",
    "SINGULAR_THRESHOLD",
    "joint_bounds",
    "manipulability",
    "mp5_closed_form",
    "solve_ik",
    "workspace",
]

SINGULAR_THRESHOLD = 1e-6
"""Manipulability below which a configuration is called singular. Its unit is that of
``sqrt(det(J_v J_vᵀ))``, a product of lengths (m per rad for revolute joints, 1 for prismatic
ones); for mp5 it is √2·a2·a5·|sin(q2+q4)| ≈ 0.057·|sin(q2+q4)| m², so 1e-6 flags
|sin(q2+q4)| below about 2e-5 (the arm stretched or folded)."""

_DEFAULT_ANGLE_RANGE = np.pi  # rad: unbounded revolute joints are sampled in [-π, π]
_DEFAULT_SHIFT_RANGE = 1.0  # m: unbounded prismatic joints are sampled in [-1, 1]
_DISTINCT = 1e-6  # joint-space distance below which two solutions are the same one
_ROUNDS = 3  # rounds of `starts` starts tried before a target is called unreachable
_REFINED = 4  # end points refined by scipy when no start reached the target


@dataclass
class IKResult:
    """The outcome of :func:`solve_ik`.

    Attributes
    ----------
    q : numpy.ndarray, shape (n,)
        The best configuration (rad / m): a solution nearest ``q0`` when the target was
        reached, else the configuration whose tool point is closest to the target.
    solutions : list of numpy.ndarray, each shape (n,)
        Distinct configurations that reach the target, nearest ``q0`` first (empty when
        unreachable).
    reached : bool
        Whether the position error (and the orientation error, if asked) is within ``tol``.
    error : float
        Distance from the tool point at ``q`` to the target, m.
    closest_point : numpy.ndarray, shape (3,)
        The tool point at ``q``, m: the target itself when reached, else the nearest reachable
        point found.
    manipulability : float
        ``sqrt(det(J_v J_vᵀ))`` of the position Jacobian ``J_v`` (3×n) at ``q``.
    singular : bool
        ``manipulability < singular_threshold``.
    message : str
        Plain words: ``"reached"``, ``"unreachable: ..."``, with ``"; singular configuration
        (manipulability ...)"`` appended where it applies.
    orientation_error : float or None
        Rotation angle between the tool frame at ``q`` and the asked orientation, rad
        (``None`` for a position-only task).
    target : numpy.ndarray, shape (3,)
        The asked tool point, m.
    redundancy : str or None
        The rule that chose ``q`` among infinitely many solutions (``"start"``,
        ``"centre"``: see :mod:`robomodel.studies.redundancy`); ``None`` where the task
        leaves the arm no freedom (as many equations as joints).
    """

    q: np.ndarray
    solutions: list[np.ndarray]
    reached: bool
    error: float
    closest_point: np.ndarray
    manipulability: float
    singular: bool
    message: str
    orientation_error: float | None = None
    target: np.ndarray = field(default_factory=lambda: np.zeros(3))
    redundancy: str | None = None


def joint_bounds(model: CompiledModel) -> tuple[np.ndarray, np.ndarray]:
    """Lower and upper joint limits from the robot file, ``±inf`` where unlimited.

    Returns
    -------
    lower, upper : numpy.ndarray, each shape (n,)
        rad or m per joint.
    """
    lower = np.full(model.n, -np.inf)
    upper = np.full(model.n, np.inf)
    for i, link in enumerate(model.robot.links):
        if link.limits.lower is not None:
            lower[i] = float(link.limits.lower)
        if link.limits.upper is not None:
            upper[i] = float(link.limits.upper)
    return lower, upper


def _sampling_box(model: CompiledModel) -> tuple[np.ndarray, np.ndarray]:
    """Finite ranges to draw random configurations from: the limits, or ±π rad / ±1 m."""
    lower, upper = joint_bounds(model)
    lo, hi = lower.copy(), upper.copy()
    for i, joint in enumerate(model.robot.joints):
        span = _DEFAULT_ANGLE_RANGE if joint.kind == "revolute" else _DEFAULT_SHIFT_RANGE
        if not np.isfinite(lo[i]) and not np.isfinite(hi[i]):
            lo[i], hi[i] = -span, span
        elif not np.isfinite(lo[i]):
            lo[i] = hi[i] - 2 * span
        elif not np.isfinite(hi[i]):
            hi[i] = lo[i] + 2 * span
    return lo, hi


def _revolute(model: CompiledModel) -> np.ndarray:
    """Which joints are revolute (their values may be shifted by 2π)."""
    return np.array([j.kind == "revolute" for j in model.robot.joints])


def _nearest_turn(q, q0, lower, upper, revolute) -> np.ndarray:
    """``q`` with each revolute joint turned by whole turns 2πk to the value nearest ``q0``
    within its limits: the same tool pose, the shortest motion from ``q0`` (a joint limited
    to ±2π has two values for every pose; the solver may land on the far one)."""
    q = np.array(q, dtype=float)
    turns = 2 * np.pi * np.arange(-3, 4)
    for i in np.flatnonzero(revolute):
        if not (np.isfinite(lower[i]) or np.isfinite(upper[i])):
            q[i] = q0[i] + (q[i] - q0[i] + np.pi) % (2 * np.pi) - np.pi
            continue
        candidates = q[i] + turns
        inside = candidates[(candidates >= lower[i]) & (candidates <= upper[i])]
        if inside.size:
            q[i] = inside[np.argmin(np.abs(inside - q0[i]))]
    return q


def manipulability(model: CompiledModel, q) -> float:
    """Yoshikawa's measure ``sqrt(det(J_v J_vᵀ))`` of the position Jacobian at ``q``.

    Parameters
    ----------
    q : array_like, shape (n,)
        rad / m.

    Returns
    -------
    float
        Zero (to rounding) where the tool point cannot move in some direction.
    """
    jv = np.asarray(model.jacobian(np.asarray(q, dtype=float)))[:3]
    return float(np.sqrt(max(np.linalg.det(jv @ jv.T), 0.0)))


def _batched_lm(
    task: PoseTask,
    q: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    tol: float,
    max_iter: int,
) -> np.ndarray:
    """Levenberg–Marquardt (damped least squares) from every row of ``q`` (S, n) at once,
    with each step clipped to the limits and kept only where it lowers the cost."""
    s, n = q.shape

    def residuals(qs: np.ndarray) -> np.ndarray:
        return (
            np.array([task.residual(x) for x in qs])
            if task.rotation is not None
            else (np.asarray(task.model.tool(qs)).reshape(s, 3) - task.target)
        )

    def jacobians(qs: np.ndarray) -> np.ndarray:
        if task.rotation is not None:
            return np.array([task.jacobian(x) for x in qs])
        return np.asarray(task.model.jacobian(qs)).reshape(s, 6, n)[:, :3]

    r = residuals(q)
    cost = np.einsum("ij,ij->i", r, r)
    lam = np.full(s, 1e-3)
    active = np.ones(s, dtype=bool)
    goal = (0.01 * tol) ** 2
    for _ in range(max_iter):
        active &= (cost > goal) & (lam < 1e12)
        if not active.any():
            break
        idx = np.flatnonzero(active)
        jac = jacobians(q)[idx]
        ri = r[idx]
        m = jac.shape[1]
        scale = np.einsum("kij,kij->k", jac, jac) / max(m, n) + 1e-300
        damp = (lam[idx] * scale)[:, None, None]
        jt = np.swapaxes(jac, 1, 2)
        if m <= n:
            a = jac @ jt + damp * np.eye(m)
            step = -(jt @ np.linalg.solve(a, ri[:, :, None]))[:, :, 0]
        else:
            a = jt @ jac + damp * np.eye(n)
            step = -np.linalg.solve(a, (jt @ ri[:, :, None]))[:, :, 0]
        trial = q.copy()
        trial[idx] = np.clip(q[idx] + step, lower, upper)
        r_trial = residuals(trial)
        cost_trial = np.einsum("ij,ij->i", r_trial, r_trial)
        better = np.zeros(s, dtype=bool)
        better[idx] = cost_trial[idx] < cost[idx]
        q[better], r[better], cost[better] = trial[better], r_trial[better], cost_trial[better]
        lam[better] = np.maximum(lam[better] / 5.0, 1e-15)
        worse = active & ~better
        lam[worse] *= 4.0
    return q


def _as_rotation(orientation) -> np.ndarray:
    rot = np.asarray(orientation, dtype=float)
    if rot.shape != (3, 3):
        raise ValueError(f"orientation must be a 3×3 rotation matrix, got shape {rot.shape}")
    if np.abs(rot @ rot.T - np.eye(3)).max() > 1e-6 or np.linalg.det(rot) < 0:
        raise ValueError("orientation must be a rotation matrix (orthonormal, det +1)")
    return rot


def solve_ik(
    model: CompiledModel,
    target,
    *,
    q0=None,
    orientation=None,
    starts: int = 8,
    tol: float = 1e-10,
    max_iter: int = 200,
    seed: int = 0,
    singular_threshold: float = SINGULAR_THRESHOLD,
    redundancy: str = "start",
) -> IKResult:
    """Joint values that put the tool point at ``target`` (and the last frame in
    ``orientation``), respecting the joint limits.

    All starts run together through Levenberg–Marquardt (damped least squares with the exact
    Jacobian ``model.jacobian``; each step clipped to the limits and kept only if it lowers
    the cost). Where none reaches the target, up to two more rounds of random starts follow,
    and then the best end points are refined by :func:`scipy.optimize.least_squares`
    (trust-region reflective, bounded) and damped Gauss–Newton steps, so that an unreachable
    target still gets the nearest reachable point. Revolute joints without limits are
    wrapped to within π of ``q0``; joints with limits stay inside ``[lower, upper]``, turned
    by whole turns to the value nearest ``q0`` there.

    Parameters
    ----------
    model
        The compiled robot.
    target : array_like, shape (3,)
        The wanted tool point in ``O_0``, m.
    q0 : array_like, shape (n,), optional
        The current configuration (rad / m): the first start, and the reference for "nearest".
        Default zeros, clipped to the limits.
    orientation : array_like, shape (3, 3), optional
        The wanted rotation of the tool frame in ``O_0`` (the last link's frame times the
        robot's tool transform; :func:`robomodel.studies.orientation.rotation_matrix` makes
        one from roll-pitch-yaw angles, a quaternion or an axis and angle). Needs n ≥ 6.
    starts : int
        Number of starts: ``q0`` and ``starts − 1`` random configurations within the limits
        (±π rad or ±1 m for unlimited joints), per round.
    tol : float
        The target counts as reached when the position error is at most ``tol`` m (and the
        orientation error at most ``tol`` rad).
    max_iter : int
        Iteration limit per round (and function evaluations per scipy refinement).
    seed : int
        Seed of the random starts.
    singular_threshold : float
        See :data:`SINGULAR_THRESHOLD`.
    redundancy : {"start", "centre"}
        Where the arm has more joints than the task has equations (3 for a point, 6 for a
        pose), the solution taken: the one nearest ``q0``, or nearest the centres of the
        joint ranges (see :mod:`robomodel.studies.redundancy`).

    Returns
    -------
    IKResult

    Raises
    ------
    ValueError
        Wrong shapes, a rotation that is not one, or an orientation task on fewer than 6
        joints.
    """
    target, rotation, q0, lower, upper = _checked_inputs(model, target, q0, orientation, starts)
    q_ref = preferred_configuration(redundancy, q0, lower, upper)
    revolute = _revolute(model)
    task = PoseTask(model, target, rotation)
    box = (lower, upper, revolute)
    found = _search(task, q0, box, starts, tol, max_iter, seed)
    if not any(task.reached(f[2], tol) for f in found):
        _refine(task, found, q0, box, max_iter)
    reaching = _distinct([f[2] for f in found if task.reached(f[2], tol)], q_ref)
    free = model.n > (3 if rotation is None else 6)
    if free and reaching:  # a manifold of solutions: the rule's point of it, for each found
        reaching = [nearest_solution(task, q, q_ref, lower, upper, tol) for q in reaching]
    solutions = _distinct(reaching, q_ref)
    reached = bool(solutions)
    best = solutions[0] if reached else min(found, key=lambda f: (f[0], f[1]))[2]
    result = _result(task, best, solutions, singular_threshold)
    result.redundancy = redundancy if free else None
    return result


def _distinct(configurations: list, q_ref: np.ndarray) -> list[np.ndarray]:
    """The configurations nearest ``q_ref`` first, each once (within ``_DISTINCT``)."""
    out: list[np.ndarray] = []
    for q in sorted(configurations, key=lambda q: float(np.linalg.norm(q - q_ref))):
        if all(np.linalg.norm(q - s) > _DISTINCT for s in out):
            out.append(q)
    return out


def _checked_inputs(model: CompiledModel, target, q0, orientation, starts: int):
    """``(target, rotation, q0, lower, upper)``: the task checked, ``q0`` (default zeros)
    clipped to the joint limits ``[lower, upper]``."""
    n = model.n
    target = np.asarray(target, dtype=float)
    if target.shape != (3,):
        raise ValueError(f"target must have 3 coordinates (m), got shape {target.shape}")
    rotation = None
    if orientation is not None:
        if n < 6:
            raise ValueError(
                f"an orientation task needs at least 6 joints; {model.robot.name} has {n}"
            )
        rotation = _as_rotation(orientation)
    if starts < 1:
        raise ValueError("starts must be at least 1")
    lower, upper = joint_bounds(model)
    if q0 is None:
        q0 = np.zeros(n)
    q0 = np.asarray(q0, dtype=float)
    if q0.shape != (n,):
        raise ValueError(f"q0 must have {n} entries, got shape {q0.shape}")
    return target, rotation, np.clip(q0, lower, upper), lower, upper


def _search(task: PoseTask, q0, box, starts: int, tol: float, max_iter: int, seed: int) -> list:
    """Levenberg–Marquardt from ``q0`` and random starts, in up to ``_ROUNDS`` rounds until
    one reaches: every end point as ``(cost, distance to q0, q)``."""
    lower, upper, revolute = box
    lo, hi = _sampling_box(task.model)
    rng = np.random.default_rng(seed)
    initial = [q0] + [rng.uniform(lo, hi) for _ in range(starts - 1)]
    found: list[tuple[float, float, np.ndarray]] = []  # (cost, distance to q0, q)
    for round_ in range(_ROUNDS):
        if round_ > 0:  # nothing reached yet: fresh random starts
            initial = [rng.uniform(lo, hi) for _ in range(starts)]
        for q in _batched_lm(task, np.array(initial), lower, upper, tol, max_iter):
            q = _nearest_turn(q, q0, lower, upper, revolute)
            r = task.residual(q)
            found.append((float(r @ r), float(np.linalg.norm(q - q0)), q))
        if any(task.reached(f[2], tol) for f in found):
            break
    return found


def _refine(task: PoseTask, found: list, q0, box, max_iter: int) -> None:
    """No start reached: refine the best end points in ``found`` (sorted by cost) with
    scipy's bounded trust-region method, which also settles properly on the limits and on
    the workspace boundary, and damped Gauss–Newton steps."""
    lower, upper, revolute = box
    found.sort(key=lambda f: f[0])
    for k, (_, _, x0) in enumerate(found[:_REFINED]):
        fit = least_squares(
            task.residual,
            np.clip(x0, lower, upper),
            jac=task.jacobian,
            bounds=(lower, upper),
            method="trf",
            ftol=1e-15,
            xtol=1e-15,
            gtol=1e-15,
            max_nfev=max_iter,
        )
        q = polish(task, np.clip(fit.x, lower, upper), lower, upper)
        q = _nearest_turn(q, q0, lower, upper, revolute)
        r = task.residual(q)
        if float(r @ r) < found[k][0]:
            found[k] = (float(r @ r), float(np.linalg.norm(q - q0)), q)


def _result(task: PoseTask, best, solutions: list, singular_threshold: float) -> IKResult:
    """The :class:`IKResult` of ``best`` (reached where there are ``solutions``), with the
    closest point, the manipulability and the message."""
    model, reached = task.model, bool(solutions)
    error, rot_error = task.errors(best)
    point = np.asarray(model.tool(best), dtype=float)
    mu = manipulability(model, best)
    singular = mu < singular_threshold
    if reached:
        message = "reached"
    else:
        message = (
            f"unreachable: the closest reachable point is ({point[0]:.6g}, {point[1]:.6g}, "
            f"{point[2]:.6g}) m, at {error:.6g} m from the target"
        )
        if rot_error is not None:
            message += f" (orientation off by {rot_error:.3g} rad)"
    if singular:
        message += f"; singular configuration (manipulability {mu:.3g} < {singular_threshold:g})"
    return IKResult(
        q=best,
        solutions=solutions,
        reached=reached,
        error=error,
        closest_point=point,
        manipulability=mu,
        singular=singular,
        message=message,
        orientation_error=rot_error,
        target=task.target,
    )


def _mp5_lengths(model: CompiledModel) -> tuple[float, float, float]:
    """``(a2, a5, a1 + a4)`` of an mp5-type arm, m, read from its tool point.

    Raises
    ------
    ValueError
        The robot's tool point does not follow the mp5 formula.
    """
    if model.n != 5:
        raise ValueError(f"the mp5 closed form needs the mp5 arm (5 joints), not {model.n}")
    tool = lambda q: np.asarray(model.tool(np.asarray(q, dtype=float)))  # noqa: E731
    p0 = tool(np.zeros(5))
    height = float(p0[2])
    # Stretched (q2 = q4 = 0): radius a2 + a5; folded (q2 = π): |a2 - a5| on the far side.
    total = float(p0[1])
    folded = float(tool([0.0, np.pi, 0.0, 0.0, 0.0])[1])
    a2, a5 = (total + folded) / 2.0, (total - folded) / 2.0
    rng = np.random.default_rng(12345)
    for q in rng.uniform(-np.pi, np.pi, size=(4, 5)):
        theta = q[0] + q[1] + q[3]
        expected = [
            -a2 * np.sin(q[0]) - a5 * np.sin(theta),
            a2 * np.cos(q[0]) + a5 * np.cos(theta),
            height + q[2],
        ]
        if np.abs(tool(q) - expected).max() > 1e-9 * max(1.0, abs(height) + a2 + a5):
            raise ValueError(
                f"{model.robot.name}: the tool point does not follow the mp5 formula "
                "(-a2 sin q1 - a5 sin θ, a2 cos q1 + a5 cos θ, a1 + a4 + q3)"
            )
    return a2, a5, height


def _within_limits(
    q: np.ndarray, lower: np.ndarray, upper: np.ndarray, revolute: np.ndarray
) -> np.ndarray | None:
    """``q`` with revolute joints shifted by multiples of 2π into the limits, or ``None``."""
    q = q.copy()
    for i in range(len(q)):
        if revolute[i] and not lower[i] <= q[i] <= upper[i]:
            base = lower[i] if np.isfinite(lower[i]) else upper[i] - 2 * np.pi
            if np.isfinite(base):
                q[i] = base + (q[i] - base) % (2 * np.pi)
        if not lower[i] - 1e-12 <= q[i] <= upper[i] + 1e-12:
            return None
    return np.clip(q, lower, upper)


def mp5_closed_form(model: CompiledModel, target, q5: float = 0.0, q4: float = 0.0) -> list:
    """Every closed-form branch that puts the mp5 gripper point at ``target``.

    The arm is a horizontal two-link arm (``a2`` from the column axis to the rack axis, then
    ``a5`` at the absolute angle ``θ = q1 + q2 + q4``) on a vertical lift ``q3``. The lengths
    ``a2``, ``a5`` and the height ``a1 + a4`` are read from the model's tool point (at
    ``q = 0`` and with the arm folded), not from the catalog. With ``r = |(x, y)|``,
    ``cos(q2 + q4) = (r² − a2² − a5²) / (2 a2 a5)``; its two signs are the elbow branches.
    ``q2`` and ``q4`` turn about the same vertical line, so only their sum is determined:
    the branches are returned with the given ``q4`` (default 0) and ``q2 = (q2 + q4) − q4``.
    ``q5`` rolls the gripper about its own axis and does not move the point; it is set to
    ``q5``. Angles are wrapped to (−π, π], and to the joint limits where the file has them.

    Parameters
    ----------
    model
        A compiled mp5-type robot.
    target : array_like, shape (3,)
        The gripper point, m.
    q5, q4 : float
        rad; the free joint values.

    Returns
    -------
    list of numpy.ndarray, each shape (5,)
        Zero, one (on the workspace boundary, or at the column axis when ``a2 = a5``) or two
        configurations; empty when ``r`` is outside ``[|a2 − a5|, a2 + a5]`` or the limits
        exclude every branch.

    Raises
    ------
    ValueError
        The model is not an mp5-type arm.
    """
    a2, a5, height = _mp5_lengths(model)
    x, y, z = np.asarray(target, dtype=float)
    r = float(np.hypot(x, y))
    scale = a2 + a5
    eps = 1e-12 * scale
    if r > a2 + a5 + eps or r < abs(a2 - a5) - eps:
        return []
    cos_phi = np.clip((r * r - a2 * a2 - a5 * a5) / (2.0 * a2 * a5), -1.0, 1.0)
    phi = float(np.arccos(cos_phi))
    q3 = z - height

    def angle(vx: float, vy: float) -> float:
        # The β with (vx, vy) = ρ (−sin β, cos β).
        return float(np.arctan2(-vx, vy))

    lower, upper = joint_bounds(model)
    revolute = np.array([j.kind == "revolute" for j in model.robot.joints])
    branches: list[np.ndarray] = []
    for sign in (1.0, -1.0):
        p = sign * phi
        wx, wy = -a5 * np.sin(p), a2 + a5 * np.cos(p)
        q1 = 0.0 if r <= eps and np.hypot(wx, wy) <= eps else angle(x, y) - angle(wx, wy)
        q = np.array([q1, p - q4, q3, q4, q5], dtype=float)
        q[[0, 1]] = np.pi - (np.pi - q[[0, 1]]) % (2 * np.pi)  # wrap to (−π, π]
        q = _within_limits(q, lower, upper, revolute)
        if q is not None and all(np.abs(q - b).max() > 1e-12 for b in branches):
            branches.append(q)
    return branches


def workspace(model: CompiledModel, samples: int = 20000, seed: int = 0) -> np.ndarray:
    """Tool points of random configurations within the joint limits, for plotting the
    reachable workspace.

    Joints without limits are drawn from ±π rad (revolute) or ±1 m (prismatic).

    Parameters
    ----------
    samples : int
        Number N of configurations.
    seed : int

    Returns
    -------
    numpy.ndarray, shape (N, 3)
        Points in ``O_0``, m.
    """
    lo, hi = _sampling_box(model)
    rng = np.random.default_rng(seed)
    q = rng.uniform(lo, hi, size=(int(samples), model.n))
    if samples == 0:
        return np.zeros((0, 3))
    return np.asarray(model.tool(q), dtype=float).reshape(-1, 3)
