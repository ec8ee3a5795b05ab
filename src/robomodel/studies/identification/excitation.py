"""Excitation trajectories: periodic joint motions that determine the base parameters as well
as the robot's limits allow.

Each joint follows a finite Fourier series of ``L`` harmonics of the base pulsation
``ω_f = 2π/T_p`` (Swevers, Ganseman, Tükel, De Schutter and Van Brussel 1997), ``T_p`` the
period::

    q_i(t) = q0_i + Σ_l [a_il/(ω_f l) sin(ω_f l t) − b_il/(ω_f l) cos(ω_f l t)]
    q̇_i(t) = Σ_l [a_il cos(ω_f l t) + b_il sin(ω_f l t)]
    q̈_i(t) = Σ_l ω_f l [−a_il sin(ω_f l t) + b_il cos(ω_f l t)]

The motion is periodic: it starts and ends in the same state, can be repeated and averaged,
and its spectrum ends at ``L ω_f``. ``q0`` puts ``q(0)`` at ``q_start`` (default: the middle
of each joint's range); with ``rest`` (the default) also ``q̇(0) = q̈(0) = 0`` (``Σ_l a_il =
0``, ``Σ_l l b_il = 0``), so the robot can start from standstill.

The coefficients minimize the condition number ``σ_max/σ_min`` of the stacked base
regressor ``W_b = [Y_b(q(t_k), q̇(t_k), q̈(t_k))]_k`` over ``samples`` equally spaced times of
one period: as is (the usual criterion) or, with ``scaled``, with unit-norm columns
(independent of the parameters' units). SLSQP minimizes ``log cond`` with its exact
gradient (the singular values' derivatives ``dσ = uᵀ dW v`` through the compiled
regressor's exact derivatives and the chain rule,
:class:`~robomodel.studies.identification.excitation_problem.RegressorDerivatives`) under
the limits at the samples, which are linear in the coefficients, and stops where the
condition number fell by less than ``tolerance`` (1 %) over the last ``window`` (10)
iterations, or at ``max_iterations``. Then the limits are made to hold at every
instant: on a grid 8 times finer, each peak plus the most it can grow between grid points
(``M h²/8``, ``M`` bounding its second derivative from the coefficients) is brought within
its limit by scaling the motion about ``q_start`` (in practice by a small fraction of 1 %).

Position and velocity limits come from the robot file (``Link.limits``), the acceleration
limits (which files do not hold) from an argument; where neither gives one,
:data:`DEFAULT_HALF_RANGE`, :data:`DEFAULT_VELOCITY`, :data:`DEFAULT_ACCELERATION`. The
forces are not constrained: :attr:`Excitation.tau` holds those the file's parameters need.

The result says whether it is good enough (:attr:`Excitation.verdict`): a condition number
of at most :data:`GOOD_CONDITION` (100, the bound commonly asked of an excitation
trajectory) leaves the worst-determined combination of base parameters at most 100 times
less sensitive to the torques than the best one; above it, what to change.

SI units: s, rad | m, rad/s | m/s, rad/s² | m/s², N·m | N per joint kind.

Examples
--------
>>> from robomodel.description.robot_file import load_robot
>>> ex = excitation(load_robot("mp5"), 10.0, harmonics=3, samples=60, max_iterations=5)
>>> ex.q.shape, ex.base_names[:2]
((61, 5), ('Iyy1', 'my2'))
>>> bool(ex.condition < ex.initial_condition)
True
>>> q0, qd0, _ = ex.at(0.0)
>>> qT, qdT, _ = ex.at(10.0)
>>> bool(np.allclose(q0, qT) and np.allclose(qd0, 0) and np.allclose(qdT, 0))
True
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from robomodel.compiled.regressor_module import compile_regressor
from robomodel.description.robot import Robot
from robomodel.numeric.base_parameters import base_parameters
from robomodel.studies.identification.blas_threads import single_blas_thread
from robomodel.studies.identification.excitation_problem import (
    ExcitationProblem,
    standstill_velocity,
)
from robomodel.studies.identification.excitation_search import optimize
from robomodel.studies.planning import JointTrajectory
from robomodel.studies.planning_errors import ExcitationError

__all__ = [
    "DEFAULT_ACCELERATION",
    "DEFAULT_HALF_RANGE",
    "DEFAULT_VELOCITY",
    "GOOD_CONDITION",
    "MAXIMA",
    "MAX_ROWS",
    "MIN_DURATION",
    "Excitation",
    "ExcitationLimits",
    "excitation",
    "excitation_limits",
    "fourier_motion",
]

DEFAULT_HALF_RANGE = {"revolute": np.pi, "prismatic": 0.5}
"""Half the range of a joint the file gives no position limits, rad | m (about 0)."""
DEFAULT_VELOCITY = {"revolute": 2.0, "prismatic": 0.5}
"""Velocity limit of a joint the file gives none, rad/s | m/s."""
DEFAULT_ACCELERATION = {"revolute": 10.0, "prismatic": 2.0}
"""Acceleration limit when none is given, rad/s² | m/s²."""

GOOD_CONDITION = 100.0
"""The condition number below which an excitation is called good for identification."""

MIN_DURATION = 0.01
"""The shortest ``duration``, s: shorter, the motion that holds the limits is too small to
excite anything (and its numbers underflow)."""

MAXIMA = {
    "duration": 1e4,
    "harmonics": 50,
    "periods": 100,
    "samples": 10_000,
    "starts": 1000,
    "max_iterations": 1_000_000,
}
"""The largest ``duration`` (s) and counts :func:`excitation` takes: the sampled motion's
regressor is ``periods · samples × n × p`` doubles, the Fourier basis ``samples × 2 L``;
SLSQP counts its iterations in a C int (a million is hours of a 7-axis arm's search)."""

MAX_ROWS = 100_000
"""The most samples of the whole motion, ``periods · samples`` (for a 7-axis arm with
friction, 100 000 rows of the regressor are about 0.5 GB)."""

_LIMIT_FIELDS = ("lower", "upper", "velocity", "acceleration")


@dataclass(frozen=True)
class ExcitationLimits:
    """The limits an excitation keeps, per joint (arrays of shape (n,), SI units).

    Attributes
    ----------
    lower, upper : numpy.ndarray
        Position range, rad | m.
    velocity, acceleration : numpy.ndarray
        Largest ``|q̇|`` (rad/s | m/s) and ``|q̈|`` (rad/s² | m/s²).
    sources : dict of str to tuple of str
        For ``"position"``, ``"velocity"``, ``"acceleration"``: per joint where the limit
        came from, ``"file"``, ``"given"`` (an argument) or ``"default"``.
    """

    lower: np.ndarray
    upper: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    sources: dict[str, tuple[str, ...]]

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready lists, one entry per joint."""
        out: dict[str, Any] = {k: getattr(self, k).tolist() for k in _LIMIT_FIELDS}
        return out | {"sources": {k: list(v) for k, v in self.sources.items()}}


def _per_joint(value: Any, n: int, name: str) -> np.ndarray:
    a = np.asarray(value, dtype=float)
    a = np.full(n, float(a)) if a.ndim == 0 else a
    if a.shape != (n,) or not np.all(np.isfinite(a)) or np.any(a <= 0):
        raise ExcitationError(f"positive, one or {n} numbers, got {value}", argument=name)
    return a


def excitation_limits(
    robot: Robot, *, velocity: Any = None, acceleration: Any = None
) -> ExcitationLimits:
    """The limits of each joint: the file's, the arguments', else the defaults.

    Parameters
    ----------
    robot
        Its ``links[i].limits`` give the position range and the velocity limit.
    velocity : float or array_like, shape (n,), optional
        rad/s | m/s. Where the file has a velocity limit, the smaller of the two; elsewhere
        this. Default: the file's, else :data:`DEFAULT_VELOCITY`.
    acceleration : float or array_like, shape (n,), optional
        rad/s² | m/s², for every joint. Default :data:`DEFAULT_ACCELERATION`.

    Returns
    -------
    ExcitationLimits
        A range missing on one side is the other bound ∓ twice :data:`DEFAULT_HALF_RANGE`;
        missing on both, ± it about 0.
    """
    n = robot.dof
    kinds = [link.joint.kind for link in robot.links]
    given_v = None if velocity is None else _per_joint(velocity, n, "velocity")
    acc = np.array([DEFAULT_ACCELERATION[k] for k in kinds])
    acc = acc if acceleration is None else _per_joint(acceleration, n, "acceleration")
    lower, upper, vel = np.empty(n), np.empty(n), np.empty(n)
    position_from, velocity_from = [], []
    for i, (link, kind) in enumerate(zip(robot.links, kinds, strict=True)):
        lim, half = link.limits, DEFAULT_HALF_RANGE[kind]
        lo = (
            lim.lower
            if lim.lower is not None
            else (half if lim.upper is None else lim.upper) - 2 * half
        )
        hi = lim.upper if lim.upper is not None else lo + 2 * half
        position_from.append("default" if lim.lower is None and lim.upper is None else "file")
        if not float(lo) < float(hi):
            raise ExcitationError(f"joint {i + 1}: lower limit {lo} is not below upper limit {hi}")
        lower[i], upper[i] = lo, hi
        given = None if given_v is None else float(given_v[i])
        found = [(v, k) for v, k in ((lim.velocity, "file"), (given, "given")) if v is not None]
        vel[i], source = min(found or [(DEFAULT_VELOCITY[kind], "default")])
        velocity_from.append(source)
        if not vel[i] > 0:
            raise ExcitationError(f"joint {i + 1}: velocity limit {vel[i]} leaves it no motion")
    sources = {
        "position": tuple(position_from),
        "velocity": tuple(velocity_from),
        "acceleration": ("default" if acceleration is None else "given",) * n,
    }
    return ExcitationLimits(lower, upper, vel, acc, sources)


def fourier_motion(
    a: np.ndarray, b: np.ndarray, omega: float, offset: np.ndarray, times: Any
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``q, q̇, q̈`` of the Fourier series (the module's formulas) at ``times``.

    Parameters
    ----------
    a, b : numpy.ndarray, shape (n, L)
        Coefficients, rad/s | m/s (``q̇``'s cosine and sine amplitudes).
    omega : float
        ω_f, rad/s.
    offset : numpy.ndarray, shape (n,)
        ``q0``, rad | m.
    times : float or array_like, shape (k,)
        s.

    Returns
    -------
    q, qd, qdd : numpy.ndarray, shape (n,) for a scalar time, else (k, n)
        A velocity within rounding (1e-12 of the coefficients) of zero is exactly zero, so
        that a standstill has no Coulomb friction (``sign q̇``) for the regressor.
    """
    tt = np.asarray(times, dtype=float)
    scalar = tt.ndim == 0
    tt = np.atleast_1d(tt)
    w = omega * np.arange(1, a.shape[1] + 1)  # (L,)
    s, c = np.sin(np.outer(tt, w)), np.cos(np.outer(tt, w))
    q = offset + s @ (a / w).T - c @ (b / w).T
    qd = standstill_velocity(c @ a.T + s @ b.T, a, b)
    qdd = -s @ (a * w).T + c @ (b * w).T
    return (q[0], qd[0], qdd[0]) if scalar else (q, qd, qdd)


@dataclass(frozen=True, eq=False)
class Excitation:
    """An excitation trajectory and how well it determines the base parameters.

    Attributes
    ----------
    robot : Robot
    t : numpy.ndarray, shape (N,)
        Sample times, s, from 0 to :attr:`duration` inclusive (``periods · samples + 1``).
    q, qd, qdd : numpy.ndarray, shape (N, n)
        rad | m, rad/s | m/s, rad/s² | m/s² at ``t``, from the closed form (:meth:`at`).
    tau : numpy.ndarray, shape (N, n)
        The forces the robot file's parameters need along it (``Y π``), N·m | N.
    a, b : numpy.ndarray, shape (n, L)
        Fourier coefficients, rad/s | m/s.
    offset : numpy.ndarray, shape (n,)
        ``q0`` of the series, rad | m; ``q_start`` is ``q(0)``.
    omega : float
        ω_f = 2π/period, rad/s.
    period, duration : float
        s; the duration holds ``periods`` periods.
    samples : int
        Samples per period of the criterion and the sampled limits.
    condition, initial_condition : float
        The criterion (``cond`` of the stacked base regressor over one period; see
        ``scaled``) reached, and at the random start (the best start with several).
    conditions : dict
        ``{"unscaled": ..., "scaled": ...}`` of the result, both criteria.
    limits : ExcitationLimits
    base_names, base_expressions : tuple of str
        The base parameters (:func:`robomodel.numeric.base_parameters.base_parameters`).
    status, message : str
        ``"converged"`` (SLSQP's own test, or the condition number fell by less than
        ``tolerance`` over ``window`` iterations: the message says which),
        ``"iteration limit"``, ``"stopped"`` (SLSQP gave up; its message says why) or
        ``"interrupted"`` (Ctrl-C: the best point so far), and the detail.
    iterations, evaluations : int
        SLSQP iterations and criterion evaluations, over every start.
    q_start, rest, scaled, seed, starts, tolerance, window
        The settings (:func:`excitation`).
    """

    robot: Robot
    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    tau: np.ndarray
    a: np.ndarray
    b: np.ndarray
    offset: np.ndarray
    q_start: np.ndarray
    omega: float
    period: float
    duration: float
    samples: int
    rest: bool
    scaled: bool
    condition: float
    initial_condition: float
    conditions: dict[str, float]
    limits: ExcitationLimits
    base_names: tuple[str, ...]
    base_expressions: tuple[str, ...]
    status: str
    message: str
    iterations: int
    evaluations: int
    seed: int
    starts: int
    tolerance: float = 0.01
    window: int = 10

    @property
    def good(self) -> bool:
        """Whether :attr:`condition` is at most :data:`GOOD_CONDITION`."""
        return bool(self.condition <= GOOD_CONDITION)

    def verdict(self, names: dict[str, str] | None = None) -> str:
        """One line: ``"cond 38: good for identification (≤ 100)"``, or what to change.

        ``names`` replaces the words for ``"harmonics"``, ``"duration"``, ``"velocity"``,
        ``"acceleration"`` (a command line's options, say) in the advice.
        """
        word = {k: k for k in ("harmonics", "duration", "velocity", "acceleration")}
        word |= names or {}
        head = f"cond {self.condition:.3g}"
        if self.good:
            return f"{head}: good for identification (≤ {GOOD_CONDITION:g})"
        used = self.limits_used()
        tight = [k for k in ("velocity", "acceleration") if used[k] >= 0.99]
        limits = (
            f"wider {' and '.join(word[k] for k in tight)} limits (they bind)"
            if tight
            else "wider position limits in the robot file"
            if used["position"] >= 0.99
            else f"wider {word['velocity']} and {word['acceleration']} limits"
        )
        return (
            f"{head}: above {GOOD_CONDITION:g}, some base parameters are poorly determined; "
            f"try more {word['harmonics']} (now {self.harmonics}), a longer {word['duration']} "
            f"(now {self.duration:g} s) or {limits}"
        )

    def limits_used(self) -> dict[str, float]:
        """Per kind (``"position"``, ``"velocity"``, ``"acceleration"``) the largest
        fraction of a joint's limit the samples reach (1: it binds)."""
        lim = self.limits
        up = (np.max(self.q, axis=0) - self.q_start) / (lim.upper - self.q_start)
        down = (self.q_start - np.min(self.q, axis=0)) / (self.q_start - lim.lower)
        return {
            "position": float(np.max(np.maximum(up, down))),
            "velocity": float(np.max(np.max(np.abs(self.qd), axis=0) / lim.velocity)),
            "acceleration": float(np.max(np.max(np.abs(self.qdd), axis=0) / lim.acceleration)),
        }

    @property
    def n(self) -> int:
        """Number of joints."""
        return int(self.q.shape[1])

    @property
    def harmonics(self) -> int:
        """L, the number of harmonics."""
        return int(self.a.shape[1])

    def at(self, times: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``q, q̇, q̈`` at any times (s), exactly: :func:`fourier_motion` of the result
        (periodic beyond the duration)."""
        return fourier_motion(self.a, self.b, self.omega, self.offset, times)

    def joint_trajectory(self) -> JointTrajectory:
        """The samples as a :class:`robomodel.studies.planning.JointTrajectory`
        (kind ``"excitation"``), for the planning tools (forces, drive report)."""
        return JointTrajectory.from_samples(self.t, self.q, self.qd, self.qdd, kind="excitation")

    def csv(self, *, units: bool = True, rate: float | None = None) -> str:
        """``t, q1..qn, qd1..qdn, qdd1..qddn`` as CSV text, full precision; with ``units``
        each header names its unit (``q1 [rad]``). One row per sample of the optimisation,
        or, with ``rate`` (Hz), at that rate over the whole duration, from the exact series
        (the rate a robot's controller runs the motion at)."""
        kinds = [j.kind for j in self.robot.joints]
        unit = {"revolute": ("rad", "rad/s", "rad/s²"), "prismatic": ("m", "m/s", "m/s²")}
        names = ["t [s]" if units else "t"]
        for order, prefix in enumerate(("q", "qd", "qdd")):
            for i, kind in enumerate(kinds, start=1):
                names.append(f"{prefix}{i} [{unit[kind][order]}]" if units else f"{prefix}{i}")
        if rate is None:
            data = np.column_stack([self.t, self.q, self.qd, self.qdd])
        else:
            rows = self.duration * rate if rate > 0 else -1.0  # NaN and inf fail below
            count = round(rows) if 0 <= rows <= 10**7 else -1
            if not 0 <= count <= 10**7:
                raise ExcitationError(f"positive Hz for ≤ 10^7 rows, got {rate}", argument="rate")
            t = np.arange(count + 1) / rate
            data = np.column_stack([t, *self.at(t)])
        rows = [",".join(repr(float(v)) for v in row) for row in data]
        return "\n".join([",".join(names), *rows]) + "\n"


def _whole(value: Any) -> bool:
    """Whether ``value`` is a whole number (NaN, ∞ and text are not)."""
    try:
        return int(value) == value
    except (TypeError, ValueError, OverflowError):
        return False


def _check(duration, harmonics, periods, samples, max_iterations, starts, rest) -> None:
    duration = float(duration)
    if not MIN_DURATION <= duration <= MAXIMA["duration"]:  # NaN fails it too
        raise ExcitationError(
            f"seconds in [{MIN_DURATION:g}, {MAXIMA['duration']:g}], got {duration:g}",
            argument="duration",
        )
    for name, value, least in (
        ("harmonics", harmonics, 2 if rest else 1),
        ("periods", periods, 1),
        ("samples", samples, 1),
        ("max_iterations", max_iterations, 0),
        ("starts", starts, 1),
    ):
        most = MAXIMA.get(name, np.inf)
        if isinstance(value, bool) or not _whole(value) or not least <= value <= most:
            why = " (with rest)" if name == "harmonics" and rest else ""
            span = f"≥ {least}" if most == np.inf else f"in [{least}, {most}]"
            raise ExcitationError(f"an integer {span}{why}, got {value}", argument=name)
    if periods * samples > MAX_ROWS:
        raise ExcitationError(
            f"{periods} periods × {samples} samples > {MAX_ROWS} rows of the motion",
            argument="samples",
        )
    if samples < 4 * harmonics + 1:
        raise ExcitationError(
            f"must be at least 4 harmonics + 1 = {4 * harmonics + 1} per period, got {samples}",
            argument="samples",
        )


def excitation(
    robot: Robot,
    duration: float,
    *,
    harmonics: int = 5,
    periods: int = 1,
    samples: int = 200,
    q_start: Any = None,
    rest: bool = True,
    velocity: Any = None,
    acceleration: Any = None,
    scaled: bool = False,
    seed: int = 0,
    starts: int = 1,
    max_iterations: int = 100,
    tolerance: float = 0.01,
    window: int = 10,
    log: Callable[[str], None] = lambda message: None,
) -> Excitation:
    """An excitation trajectory for ``robot``, optimized for the condition number.

    Parameters
    ----------
    robot
        A description with every parameter numeric.
    duration
        T, s, in [:data:`MIN_DURATION`, ``MAXIMA["duration"]``] = [0.01, 10⁴]: ``periods``
        whole periods, so ``ω_f = 2π periods / T``.
    harmonics
        L ≥ 1 (≥ 2 with ``rest``), ≤ 50, per joint; the highest frequency is
        ``L periods / T`` Hz.
    periods
        Periods in the duration (the motion repeated, to average the measurement), ≤ 100.
    samples
        Samples per period for the criterion and the sampled limits (4L + 1 to 10 000,
        ``periods · samples`` ≤ :data:`MAX_ROWS`); the result has ``periods · samples + 1``
        rows.
    q_start : array_like, shape (n,), optional
        ``q(0) = q(T)``, rad | m, strictly inside the limits. Default: each range's middle.
    rest
        Start and end at standstill (``q̇ = q̈ = 0`` at t = 0 and T).
    velocity, acceleration
        Limits, see :func:`excitation_limits` (rad/s | m/s, rad/s² | m/s²).
    scaled
        Minimize the condition number of ``W_b`` with unit-norm columns (independent of the
        parameters' units) instead of ``cond(W_b)`` as is.
    seed
        Of the random starting coefficients: the same seed, the same result.
    starts
        Random starts, each optimized; the best is kept (≤ 1000).
    max_iterations
        SLSQP iterations per start (0: the random start only), the bound on the work; one
        iteration costs about ``7 n + 2`` compiled regressor evaluations of ``samples``
        states.
    tolerance, window
        The stopping rule: a start ends where its condition number fell by less than the
        fraction ``tolerance`` over the last ``window`` iterations (0: run to SLSQP's own
        test or ``max_iterations``).
    log
        Called with a line of progress now and then.

    Returns
    -------
    Excitation

    Raises
    ------
    ValueError
        A bad argument, in one line.
    """
    _check(duration, harmonics, periods, samples, max_iterations, starts, rest)
    if not (0 <= float(tolerance) < 1) or isinstance(window, bool) or int(window) != window:
        raise ExcitationError(f"a fraction in [0, 1), got {tolerance}", argument="tolerance")
    if window < 1:
        raise ExcitationError(f"an integer ≥ 1, got {window}", argument="window")
    with single_blas_thread():  # small dense problems: threads only wait on a busy machine
        return _excitation(
            robot, float(duration), int(harmonics), int(periods), int(samples), q_start,
            rest, velocity, acceleration, scaled, seed, starts, max_iterations,
            (float(tolerance), int(window)), log,
        )  # fmt: skip


def _excitation(
    robot, duration, harmonics, periods, samples, q_start, rest, velocity, acceleration,
    scaled, seed, starts, max_iterations, stopping, log,
) -> Excitation:  # fmt: skip
    """:func:`excitation` once its arguments are checked."""
    limits = excitation_limits(robot, velocity=velocity, acceleration=acceleration)
    n = robot.dof
    start = _start_position(limits, q_start, n)
    regressor = compile_regressor(robot)
    base = base_parameters(regressor)
    if samples * n < base.count:
        raise ExcitationError(
            f"{samples} × {n} rows < {base.count} base parameters", argument="samples"
        )
    period = duration / periods
    problem = ExcitationProblem(
        regressor, base.independent, limits, start, period, harmonics, samples, rest, scaled
    )
    log(
        f"excitation of {robot.name}: {n} joints, {base.count} base parameters, {harmonics} "
        f"harmonics of {1 / period:.4g} Hz ({n * problem.m} coefficients), {samples} samples "
        "a period"
    )
    status, message, iterations, initial = optimize(
        problem, harmonics, starts, max_iterations, seed, stopping, log
    )
    motion = _best_motion(problem, start, duration, periods, samples)
    condition = motion["conditions"]["scaled" if scaled else "unscaled"]
    log(
        f"done: cond {initial:.6g} -> {condition:.6g} ({status}, {iterations} iterations: "
        f"{message})"
    )
    return Excitation(
        robot=robot,
        **motion,
        tau=regressor(motion["q"], motion["qd"], motion["qdd"]) @ regressor.values,
        q_start=start,
        omega=2 * np.pi / period,
        period=period,
        duration=duration,
        samples=samples,
        rest=rest,
        scaled=scaled,
        condition=condition,
        initial_condition=initial,
        limits=limits,
        base_names=base.names,
        base_expressions=base.expressions,
        status=status,
        message=message,
        iterations=iterations,
        evaluations=problem.evaluations,
        seed=seed,
        starts=starts,
        tolerance=stopping[0],
        window=stopping[1],
    )


def _best_motion(
    problem: ExcitationProblem, start: np.ndarray, duration: float, periods: int, samples: int
) -> dict[str, Any]:
    """The best coefficients found, scaled to hold the limits at every instant: ``a``,
    ``b``, ``offset``, the motion sampled (``t``, ``q``, ``qd``, ``qdd``) and its
    ``conditions`` (unscaled and scaled)."""
    z = problem.best_z if problem.best_z is not None else np.zeros(problem.n * problem.m)
    z = z * min(1.0, problem.fit(z) * (1 - 1e-12))
    a, b = problem.coefficients(z)
    offset = start + (b / problem.w).sum(axis=1)
    t = np.linspace(0.0, duration, periods * samples + 1)
    period = duration / periods
    q, qd, qdd = fourier_motion(a, b, 2 * np.pi / period, offset, t)
    conditions = {"unscaled": problem.condition(z, False), "scaled": problem.condition(z, True)}
    return {
        "t": t,
        "q": q,
        "qd": qd,
        "qdd": qdd,
        "a": a,
        "b": b,
        "offset": offset,
        "conditions": conditions,
    }


def _start_position(limits: ExcitationLimits, q_start: Any, n: int) -> np.ndarray:
    """``q(0) = q(T)``: ``q_start`` checked to be strictly inside the limits (default: each
    range's middle)."""
    middle = (limits.lower + limits.upper) / 2
    start = middle if q_start is None else np.asarray(q_start, dtype=float)
    if start.shape != (n,) or not np.all(np.isfinite(start)):
        raise ExcitationError(f"must have {n} finite entries, got {q_start}", argument="q_start")
    outside = (start <= limits.lower) | (start >= limits.upper)
    if np.any(outside):
        j = int(np.argmax(outside))
        raise ExcitationError(
            f"joint {j + 1} ({start[j]:g}) is not strictly inside its range "
            f"[{limits.lower[j]:g}, {limits.upper[j]:g}]",
            argument="q_start",
        )
    return start
