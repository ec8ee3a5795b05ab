"""The fastest motion along a path within the drives' limits: time-optimal path
parameterisation by reachability analysis (TOPP-RA; Pham & Pham, IEEE T-RO 34(3), 2018).

A path ``q(s)``, ``s ∈ [0, 1]`` (:class:`JointPath`), is followed with ``ṡ(t) ≥ 0``. With
``x = ṡ²`` and ``u = s̈`` the dynamics along it are affine in ``(u, x)``::

    Q = M(q) q' u + (M(q) q'' + C(q, q') q') x + g(q) + coulomb·sign(q') + viscous·q' √x

(``C(q, q̇) q̇`` is quadratic in q̇, so ``C(q, q' ṡ) q' ṡ = C(q, q') q' x``). The force
limits ``|Q_j| ≤ F_j``, the velocity limits ``|q'_j| √x ≤ v_j`` and, where given, the
acceleration limits ``|q'_j u + q''_j x| ≤ a_j`` are imposed at the points of a grid in
``s``; between two points ``x`` grows linearly, ``x_{i+1} = x_i + 2 Δs u_i``. A backward pass
computes each point's *controllable set*, the interval of ``x`` from which the end can still
be reached at rest; a forward pass then takes the largest ``u`` that stays in those sets.
Each set is the solution of a linear programme in two variables, solved here exactly by
eliminating ``u`` (the bounds on ``u`` are affine in ``x``, so the feasible ``x`` is where every
lower bound is below every upper bound: an interval).

Viscous friction's term is in ``ṡ = √x``, not in ``x``: it is linearised about the speed of
the previous pass (the first pass leaves it out; three passes), and the final motion is
checked with the exact friction (:attr:`TimeOptimal.worst_force_ratio`).

SI units: s, rad | m, N·m | N.

Examples
--------
>>> import numpy as np
>>> from robomodel.compiled.model import compile_model
>>> from robomodel.description.robot_file import load_robot
>>> model = compile_model(load_robot("pendulum2"))
>>> path = JointPath.line(np.zeros(2), np.array([1.0, -0.5]))
>>> best = time_optimal(model, path, force=[40.0, 20.0], velocity=[3.0, 3.0])
>>> round(best.duration, 2), best.plan.kind, best.worst_force_ratio <= 1.005
(0.59, 'time-optimal', True)
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy.interpolate import CubicSpline, PPoly

from robomodel.compiled.runtime import reachability
from robomodel.studies.planning import JointTrajectory
from robomodel.studies.planning_errors import PlanningError

__all__ = ["JointPath", "TimeOptimal", "drives_for_cycle", "time_optimal", "PASSES", "GRID"]

GRID = 400
"""Intervals of the default grid in s: durations within 0.1 % of a grid four times finer."""
PASSES = 3
"""Passes that linearise the viscous friction about the previous pass's speed."""
_MARGIN = 1e-7
"""Relative margin inside the limits: the motion keeps them exactly (the drive report checks
them with no tolerance), though round-off and :data:`_SLACK` move it by less."""
_SLACK = 1e-9
"""Relative tolerance of an empty controllable set (round-off at its tight boundary)."""


@dataclass(frozen=True)
class JointPath:
    """A path ``q(s)`` in joint space, ``s ∈ [0, 1]``, as a piecewise polynomial.

    Attributes
    ----------
    spline : scipy.interpolate.PPoly
        ``q(s)`` with values in R^n.
    kind : str
        ``"joint line"`` or ``"tool line"``.
    """

    spline: PPoly
    kind: str

    @classmethod
    def line(cls, q_start: Sequence[float], q_goal: Sequence[float]) -> JointPath:
        """The straight joint-space line ``q(s) = q_start + s (q_goal − q_start)``."""
        a, b = np.asarray(q_start, dtype=float), np.asarray(q_goal, dtype=float)
        coefficients = np.stack([(b - a)[None, :], a[None, :]])  # (2, 1, n): degree 1
        return cls(PPoly(coefficients, [0.0, 1.0]), "joint line")

    @classmethod
    def through(cls, q: np.ndarray, kind: str = "tool line") -> JointPath:
        """The cubic spline through configurations ``q`` (m, n) at equally spaced ``s``,
        with zero curvature at the ends (a smooth path: ``q'`` and ``q''`` continuous)."""
        q = np.asarray(q, dtype=float)
        spline = CubicSpline(np.linspace(0.0, 1.0, len(q)), q, bc_type="natural")
        return cls(PPoly(spline.c, spline.x), kind)

    @property
    def n(self) -> int:
        """Joints."""
        return int(self.spline.c.shape[-1])

    def __call__(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``q(s), q'(s), q''(s)``, each (m, n) for ``s`` of shape (m,)."""
        s = np.asarray(s, dtype=float)
        return self.spline(s), self.spline(s, nu=1), self.spline(s, nu=2)


@dataclass(frozen=True)
class TimeOptimal:
    """The fastest motion along a path.

    Attributes
    ----------
    plan : JointTrajectory
        ``kind="time-optimal"``, samples at the grid's points (the motion between them is
        exact: ``s̈`` is constant on each interval).
    duration : float
        s.
    s, x, u : numpy.ndarray
        The grid (N+1,), ``ṡ²`` at its points (N+1,) and ``s̈`` on its intervals (N,).
    controllable : numpy.ndarray, shape (N+1, 2)
        Each point's controllable interval of ``x``.
    worst_force_ratio : float
        ``max |Q_j| / F_j`` over the samples, with the exact friction (≤ 1 within round-off
        and the viscous linearisation); ``nan`` without force limits.
    """

    plan: JointTrajectory
    duration: float
    s: np.ndarray
    x: np.ndarray
    u: np.ndarray
    controllable: np.ndarray
    worst_force_ratio: float


def _limits(model, given, name: str, what: str) -> np.ndarray | None:
    """Per-joint limits: ``given`` (a number or one per joint), else the robot file's."""
    n = model.n
    if given is not None:
        values = np.broadcast_to(np.asarray(given, dtype=float), (n,)).astype(float)
    else:
        own = [getattr(link.limits, name) for link in model.robot.links]
        if all(v is None for v in own):
            return None
        values = np.array([np.inf if v is None else float(v) for v in own])
    if not np.all(values > 0) or np.any(np.isnan(values)):
        raise PlanningError(f"{what} limits must be positive, got {values.tolist()}")
    return values


def _rows(
    a: np.ndarray, b: np.ndarray, c: np.ndarray, force: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``α u + β x ≤ γ`` for ``−F ≤ a u + b x + c ≤ F`` (each (N+1, n) → (N+1, 2n))."""
    return (
        np.concatenate([a, -a], axis=1),
        np.concatenate([b, -b], axis=1),
        np.concatenate([force - c, force + c], axis=1),
    )


class _Bounds:
    """Rows ``α u + β x ≤ γ`` of every interval, as bounds on ``u`` affine in ``x``:
    ``u ≤ p_U + r_U x`` (rows with α > 0), ``u ≥ p_L + r_L x`` (α < 0), padded with ±inf, and
    bounds on ``x`` alone (α = 0). Arrays (N, rows)."""

    def __init__(self, alpha: np.ndarray, beta: np.ndarray, gamma: np.ndarray):
        up, down, flat = alpha > 0, alpha < 0, alpha == 0
        with np.errstate(divide="ignore", invalid="ignore"):
            self.p_up = np.where(up, gamma / alpha, np.inf)
            self.r_up = np.where(up, -beta / alpha, 0.0)
            self.p_down = np.where(down, gamma / alpha, -np.inf)
            self.r_down = np.where(down, -beta / alpha, 0.0)
            ratio = gamma / beta
        self.x_hi = np.min(np.where(flat & (beta > 0), ratio, np.inf), axis=1)
        self.x_lo = np.max(np.where(flat & (beta < 0), ratio, -np.inf), axis=1)
        self.x_lo[np.any(flat & (beta == 0) & (gamma < 0), axis=1)] = np.inf  # none holds
        # every lower bound below every upper one: (r_L − r_U) x ≤ p_U − p_L, all pairs
        slope = self.r_down[:, :, None] - self.r_up[:, None, :]
        room = self.p_up[:, None, :] - self.p_down[:, :, None]
        with np.errstate(divide="ignore", invalid="ignore"):
            limit = room / slope
        self.pair_hi = np.min(np.where(slope > 0, limit, np.inf), axis=(1, 2))
        self.pair_lo = np.max(np.where(slope < 0, limit, -np.inf), axis=(1, 2))
        self.pair_lo[np.any((slope == 0) & (room < 0), axis=(1, 2))] = np.inf

    def prepare(self, steps: np.ndarray) -> None:
        """Precompute, per interval, the bounds on ``x`` that landing in
        ``[lo_next, hi_next]`` (``x_{i+1} = x + 2Δs u``) sets, as affine functions of
        ``hi_next`` and ``lo_next``: ``u ≤ (hi_next − x)/2Δs`` against each lower bound and
        ``u ≥ (lo_next − x)/2Δs`` against each upper one."""
        k = (0.5 / steps)[:, None]
        self.landings = []
        with np.errstate(divide="ignore", invalid="ignore"):
            for slope, offset in ((self.r_down + k, -self.p_down), (-k - self.r_up, self.p_up)):
                # (hi_next k − p_L) / slope   and   (p_U − lo_next k) / slope
                per = np.broadcast_to(k if offset is not self.p_up else -k, slope.shape) / slope
                base = offset / slope
                rising, falling = slope > 0, slope < 0
                self.landings.append(
                    (
                        np.where(rising, per, 0.0),
                        np.where(rising, base, np.inf),
                        np.where(falling, per, 0.0),
                        np.where(falling, base, -np.inf),
                    )
                )

        # The passes are sequential and each interval's arrays are small: as Python lists of
        # the finite terms, a pass costs a few microseconds per interval (numpy calls, tens).
        self.static = list(
            zip(
                np.maximum(0.0, np.maximum(self.x_lo, self.pair_lo)).tolist(),
                np.minimum(self.x_hi, self.pair_hi).tolist(),
                strict=True,
            )
        )
        self.terms = [_finite(*group) for group in self.landings]
        self.u_terms = (_finite(self.r_up, self.p_up), _finite(self.r_down, self.p_down))

    def interval(self, i: int, lo_next: float, hi_next: float, cap: float):
        """The ``x`` of interval ``i`` from which some ``u`` meets its rows and lands in
        ``[lo_next, hi_next]``."""
        lo, hi = self.static[i]
        hi = min(hi, cap)
        for value, (rising, falling) in zip((hi_next, lo_next), self.terms, strict=True):
            for per, base in rising[i]:
                hi = min(hi, per * value + base)
            for per, base in falling[i]:
                lo = max(lo, per * value + base)
        return lo, hi

    def u_range(self, i: int, x: float) -> tuple[float, float]:
        """The ``u`` meeting interval ``i``'s rows at this ``x``."""
        up, down = self.u_terms
        high = min((r * x + p for r, p in up[i]), default=math.inf)
        low = max((r * x + p for r, p in down[i]), default=-math.inf)
        return low, high


def _finite(*arrays: np.ndarray) -> list | tuple[list, list]:
    """Per row, the ``(a, b)`` pairs whose ``b`` is finite: of (a, b) for one pair of arrays,
    of (rising, falling) for the four arrays of a landing."""
    if len(arrays) == 4:
        up_per, up_base, down_per, down_base = arrays
        return _finite(up_per, up_base), _finite(down_per, down_base)
    a, b = arrays
    keep = np.isfinite(b)
    return [
        list(zip(ra[k].tolist(), rb[k].tolist(), strict=True))
        for ra, rb, k in zip(a, b, keep, strict=True)
    ]


class _Problem:
    """The path's dynamics at the grid's points and the limits as rows in ``(u, x)``."""

    def __init__(self, model, path: JointPath, s, force, velocity, acceleration):
        self.model, self.s = model, s
        q, dq, ddq = path(s)
        self.q, self.dq, self.ddq = q, dq, ddq
        gravity = np.asarray(model.gravity(q))
        viscous, coulomb = _friction_coefficients(model)
        self.k = viscous * dq  # the viscous term is k √x
        self.c = gravity + coulomb * np.sign(dq)  # Coulomb's is constant while ṡ > 0
        self.a = np.einsum("mij,mj->mi", np.asarray(model.mass_matrix(q)), dq)
        # ID(q, q', q'') = M q'' + C(q, q') q' + g + F(q'): b is its first two terms
        self.b = np.asarray(model.inverse_dynamics(q, dq, ddq)) - gravity - model.friction(dq)
        self.force, self.velocity, self.acceleration = force, velocity, acceleration
        # x ≤ x_cap from the velocity limits (and a bound for the passes' linearisation)
        cap = np.full(len(s), np.inf)
        if velocity is not None:
            with np.errstate(divide="ignore"):
                cap = np.min(np.where(dq != 0, (velocity / np.abs(dq)) ** 2, np.inf), axis=1)
            cap = cap * (1 - 2 * _MARGIN)
        self.cap = cap

    def rows(self, around: np.ndarray | None):
        """``α, β, γ`` (N+1, m): the limits, the viscous term linearised about ``around``."""
        parts = []
        if self.force is not None:
            b, c = self.b, self.c
            if around is not None:  # k √x ≈ k (x + x̄) / (2 √x̄): the tangent at x̄
                root = np.sqrt(np.maximum(around, 1e-12))[:, None]
                b = b + self.k / (2 * root)
                c = c + self.k * root / 2
            parts.append(_rows(self.a, b, c, np.broadcast_to(self.force, self.a.shape)))
        if self.acceleration is not None:
            zero = np.zeros_like(self.dq)
            limit = np.broadcast_to(self.acceleration, self.dq.shape)
            parts.append(_rows(self.dq, self.ddq, zero, limit))
        if not parts:
            width = (len(self.s), 0)
            return np.zeros(width), np.zeros(width), np.zeros(width)
        alpha, beta, gamma = (np.concatenate(p, axis=1) for p in zip(*parts, strict=True))
        scale = 1.0 + np.abs(gamma)
        finite = np.isfinite(gamma)
        return (
            np.where(finite, alpha, 0.0),
            np.where(finite, beta, 0.0),
            np.where(finite, gamma - _MARGIN * scale, 1.0),
        )


def _friction_coefficients(model) -> tuple[np.ndarray, np.ndarray]:
    """Viscous (N·m·s/rad | N·s/m) and Coulomb (N·m | N) coefficients per joint."""
    joints = model.robot.joints
    return tuple(np.array([float(getattr(j, k)) for j in joints]) for k in ("viscous", "coulomb"))


def _stage_rows(alpha, beta, gamma, steps):
    """Each interval's rows in its ``(u_i, x_i)``: the limits at both its ends, the far end's
    with ``x_{i+1} = x_i + 2Δs u_i`` (the force that stops the arm at the last point is
    checked too, not only the one at the point before it)."""
    two = 2 * steps[:, None]
    far = (alpha[1:] + two * beta[1:], beta[1:], gamma[1:])
    return tuple(
        np.concatenate([near[:-1], f], axis=1)
        for near, f in zip((alpha, beta, gamma), far, strict=True)
    )


def _sweep(problem: _Problem, around: np.ndarray | None, *, compiled: bool = True):
    """One backward (controllable sets) and one forward (largest u) pass: in C (the
    runtime's), or in numpy (``compiled=False``, or where no compiler works)."""
    node = problem.rows(around)
    s, cap = problem.s, problem.cap
    steps = np.diff(s)
    m = len(s)
    alpha, beta, gamma = (r[-1] for r in node)  # at rest at the last point: x = 0
    if np.any((alpha == 0) & (gamma < 0)) or _reachable_u(alpha, gamma)[0]:
        _refuse(problem, m - 1)
    stages = _stage_rows(*node, steps)
    done = reachability(*stages, steps, cap, _SLACK) if compiled else None
    if done is not None:
        x, u, sets, failed = done
        if failed >= 0:
            _refuse(problem, failed)
        return x, u, sets
    return _numpy_passes(problem, stages, steps)


def _numpy_passes(problem: _Problem, stages, steps):
    """The passes in numpy: the reference of the C ones."""
    s, cap = problem.s, problem.cap
    bounds = _Bounds(*stages)
    bounds.prepare(steps)
    m = len(s)
    sets = np.zeros((m, 2))
    for i in range(m - 2, -1, -1):
        lo, hi = bounds.interval(i, sets[i + 1][0], min(sets[i + 1][1], 1e300), cap[i])
        if lo > hi + _SLACK * max(1.0, abs(hi)):
            _refuse(problem, i)
        sets[i] = (lo, max(lo, hi))
    if sets[0][0] > _SLACK:
        _refuse(problem, 0)
    x = np.zeros(m)
    u = np.zeros(m - 1)
    for i in range(m - 1):
        two = 2 * steps[i]
        low, high = bounds.u_range(i, x[i])
        high = min(high, (sets[i + 1][1] - x[i]) / two)
        low = max(low, (sets[i + 1][0] - x[i]) / two)
        x[i + 1] = min(
            max(x[i] + two * (high if high >= low else low), sets[i + 1][0]), sets[i + 1][1]
        )
        u[i] = (x[i + 1] - x[i]) / two
    return x, u, sets


def _reachable_u(alpha: np.ndarray, gamma: np.ndarray) -> tuple[bool]:
    """Whether no ``u`` meets ``α u ≤ γ`` (x = 0): every upper bound below a lower one."""
    up, down = alpha > 0, alpha < 0
    high = np.min(gamma[up] / alpha[up]) if np.any(up) else np.inf
    low = np.max(gamma[down] / alpha[down]) if np.any(down) else -np.inf
    return (bool(low > high),)


def _refuse(problem: _Problem, i: int) -> None:
    """Why no motion within the limits passes the grid's point ``i``: one line."""
    s = float(problem.s[i])
    if problem.force is not None:
        holding = np.abs(problem.c[i]) / problem.force
        j = int(np.argmax(holding))
        if holding[j] > 1:
            raise PlanningError(
                f"the drives cannot hold the arm on this path: at s = {s:.3g} joint "
                f"{problem.model.robot.joints[j].name} needs {abs(problem.c[i][j]):.4g} at rest "
                f"against gravity (and friction), beyond its limit {problem.force[j]:.4g}"
            )
    raise PlanningError(
        f"no motion within the limits passes s = {s:.3g} of the path (the limits cannot "
        "stop or turn the arm there)"
    )


def time_optimal(
    model,
    path: JointPath,
    *,
    force: float | Sequence[float] | None = None,
    velocity: float | Sequence[float] | None = None,
    acceleration: float | Sequence[float] | None = None,
    grid: int = GRID,
) -> TimeOptimal:
    """The minimum-time rest-to-rest motion along ``path`` within the limits.

    Parameters
    ----------
    model : CompiledModel
        The robot's dynamics, friction included.
    path
        ``q(s)``, ``s ∈ [0, 1]``.
    force, velocity, acceleration
        Per-joint limits (N·m | N, rad/s | m/s, rad/s² | m/s²; a number for all joints);
        default the robot file's force and velocity limits, and no acceleration limit.
    grid
        Intervals of the grid in ``s``.

    Returns
    -------
    TimeOptimal

    Raises
    ------
    PlanningError
        No limits at all (the fastest motion would be instantaneous), or limits that no
        motion along the path keeps (a drive too weak to hold the arm, say): one line.
    """
    if path.n != model.n:
        raise PlanningError(f"the path has {path.n} joints, the robot {model.n}")
    if not 2 <= int(grid) <= 100_000:
        raise PlanningError(f"grid: must be between 2 and 100 000 intervals, got {grid}")
    limits = {
        "force": _limits(model, force, "force", "force"),
        "velocity": _limits(model, velocity, "velocity", "velocity"),
        "acceleration": None
        if acceleration is None
        else _limits(model, acceleration, "acceleration", "acceleration"),
    }
    if all(v is None for v in limits.values()):
        raise PlanningError(
            "the robot has no force or velocity limits: without them the fastest motion takes "
            "no time; give limits in the robot file or as options"
        )
    s = np.linspace(0.0, 1.0, int(grid) + 1)
    problem = _Problem(model, path, s, limits["force"], limits["velocity"], limits["acceleration"])
    around = None
    passes = PASSES if np.any(problem.k != 0) else 1
    for _ in range(passes):
        x, u, sets = _sweep(problem, around)
        around = x
    plan = _trajectory(path, s, x, u)
    ratio = float("nan")
    if limits["force"] is not None:
        tau = np.asarray(model.inverse_dynamics(plan.q, plan.qd, plan.qdd))
        ratio = float(np.max(np.abs(tau) / limits["force"]))
    return TimeOptimal(plan, plan.duration, s, x, u, sets, ratio)


def drives_for_cycle(
    model,
    path: JointPath,
    cycle: float,
    shape: Sequence[float],
    *,
    velocity: float | Sequence[float] | None = None,
    grid: int = 200,
    tolerance: float = 1e-3,
) -> tuple[TimeOptimal, float]:
    """The least drives that make the move within ``cycle`` s: the smallest scale ``k`` of
    the force limits ``k·shape`` whose time-optimal motion takes at most ``cycle``.

    ``shape`` is the drives' proportions (say the quintic's peak forces for that cycle: a
    quintic of ``cycle`` s is a motion along the same path within ``shape``, so ``k ≤ 1``);
    a joint that needs nothing gets a hundredth of the largest, so that every limit is
    positive. Bisection on ``k`` (the duration falls as the drives grow).

    Returns
    -------
    (TimeOptimal, float)
        The motion at the least scale found, within ``cycle``, and that scale.

    Raises
    ------
    PlanningError
        The velocity limits alone make the move longer than ``cycle``.
    """
    shape = np.abs(np.asarray(shape, dtype=float))
    shape = np.maximum(shape, 0.01 * float(np.max(shape, initial=0.0)) or 1.0)

    def motion(k: float) -> TimeOptimal | None:
        try:
            return time_optimal(model, path, force=k * shape, velocity=velocity, grid=grid)
        except PlanningError:  # too weak to hold the arm
            return None

    hi, best = 1.0, motion(1.0)
    while best is None or best.duration > cycle:  # the velocity limits may need more force
        hi *= 2.0
        if hi > 1e6:
            raise PlanningError(
                f"no drives make this move within {cycle:g} s: the velocity limits need more"
            )
        best = motion(hi)
    lo = 0.0
    while hi - lo > tolerance * hi:
        mid = 0.5 * (lo + hi)
        found = motion(mid)
        if found is not None and found.duration <= cycle:
            hi, best = mid, found
        else:
            lo = mid
    return best, hi


def _trajectory(path: JointPath, s: np.ndarray, x: np.ndarray, u: np.ndarray) -> JointTrajectory:
    """The motion in time: ``s(t)`` is quadratic on each interval (``s̈ = u_i``)."""
    speed = np.sqrt(np.maximum(x, 0.0))
    with np.errstate(divide="ignore"):
        dt = 2 * np.diff(s) / (speed[:-1] + speed[1:])
    if not np.all(np.isfinite(dt)):
        raise PlanningError("the path cannot be followed: the speed is zero inside it")
    t = np.concatenate([[0.0], np.cumsum(dt)])
    q, dq, ddq = path(s)
    accel = np.concatenate([u, [u[-1]]])  # s̈ at each point: the interval that starts there
    qd = dq * speed[:, None]
    qdd = dq * accel[:, None] + ddq * x[:, None]
    qd[0] = qd[-1] = 0.0
    if path.kind == "joint line":  # exact: q(t) = q_i + Δq (ṡ_i τ + u_i τ²/2) on each interval
        delta = dq[0]
        c = np.stack(
            [
                (u / 2)[:, None] * delta[None, :],
                speed[:-1, None] * delta[None, :],
                q[:-1],
            ]
        )
        return JointTrajectory(t, q, qd, qdd, PPoly(c, t), kind="time-optimal")
    return JointTrajectory(t, q, qd, qdd, _pieces(path, s, t, speed, u), kind="time-optimal")


SUBSTEPS = 4
"""Pieces per interval of a curved path's motion in time (quintic Hermite, exact ends)."""


def _pieces(path: JointPath, s, t, speed, u) -> PPoly:
    """``q(t)`` of a curved path: on each interval ``s(t)`` is exact (``s̈ = u_i``) and
    ``q(s(t))`` is joined by quintic Hermite pieces through ``SUBSTEPS`` points of it, with
    that interval's own ``q̈`` at both ends of each piece (q̈ jumps where ``u`` does)."""
    k = SUBSTEPS
    frac = np.linspace(0.0, 1.0, k + 1)
    dt = np.diff(t)
    tau = dt[:, None] * frac[None, :]  # (N, k+1)
    sdot = speed[:-1, None] + u[:, None] * tau
    sub_s = np.minimum(s[:-1, None] + speed[:-1, None] * tau + u[:, None] * tau**2 / 2, 1.0)
    q, dq, ddq = (a.reshape(*tau.shape, -1) for a in path(sub_s.ravel()))
    qd = dq * sdot[..., None]
    qdd = dq * u[:, None, None] + ddq * (sdot**2)[..., None]
    h = (dt / k)[:, None, None]  # each piece's length
    q0, q1, v0, v1, a0, a1 = q[:, :-1], q[:, 1:], qd[:, :-1], qd[:, 1:], qdd[:, :-1], qdd[:, 1:]
    c5 = (12 * (q1 - q0) - 6 * (v1 + v0) * h - (a0 - a1) * h**2) / (2 * h**5)
    c4 = (30 * (q0 - q1) + (14 * v1 + 16 * v0) * h + (3 * a0 - 2 * a1) * h**2) / (2 * h**4)
    c3 = (20 * (q1 - q0) - (8 * v1 + 12 * v0) * h - (3 * a0 - a1) * h**2) / (2 * h**3)
    coefficients = np.stack([c5, c4, c3, a0 / 2, v0, q0])  # (6, N, k, n)
    breaks = (t[:-1, None] + tau[:, :-1]).ravel()
    n = q.shape[-1]
    return PPoly(coefficients.reshape(6, -1, n), np.append(breaks, t[-1]))
