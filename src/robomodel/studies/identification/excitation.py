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
gradient (Y's derivatives in ``q`` by central differences) under the limits at the
samples, which are linear in the coefficients. Then the limits are made to hold at every
instant: on a grid 8 times finer, each peak plus the most it can grow between grid points
(``M h²/8``, ``M`` bounding its second derivative from the coefficients) is brought within
its limit by scaling the motion about ``q_start`` (in practice by a small fraction of 1 %).

Position and velocity limits come from the robot file (``Link.limits``), the acceleration
limits (which files do not hold) from an argument; where neither gives one,
:data:`DEFAULT_HALF_RANGE`, :data:`DEFAULT_VELOCITY`, :data:`DEFAULT_ACCELERATION`. The
forces are not constrained: :attr:`Excitation.tau` holds those the file's parameters need.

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

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.optimize

from robomodel.description.robot import Robot
from robomodel.numeric.base_parameters import base_parameters
from robomodel.numeric.regressor_numeric import Regressor
from robomodel.studies.planning import JointTrajectory

__all__ = [
    "DEFAULT_ACCELERATION",
    "DEFAULT_HALF_RANGE",
    "DEFAULT_VELOCITY",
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

_REFINE = 8  # the check of the limits between samples: this many times the samples
_STEP = 1e-5  # central differences of Y in q and q̇ (rad | m, rad/s | m/s)
_FEASIBLE = 1e-6  # a point counts as within the sampled limits to this fraction of them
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
        raise ValueError(f"{name} must be a positive number or {n} positive numbers, got {value}")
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
            raise ValueError(f"joint {i + 1}: lower limit {lo} is not below upper limit {hi}")
        lower[i], upper[i] = lo, hi
        given = None if given_v is None else float(given_v[i])
        found = [(v, k) for v, k in ((lim.velocity, "file"), (given, "given")) if v is not None]
        vel[i], source = min(found or [(DEFAULT_VELOCITY[kind], "default")])
        velocity_from.append(source)
        if not vel[i] > 0:
            raise ValueError(f"joint {i + 1}: velocity limit {vel[i]} leaves it no motion")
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
    qd = _standstill(c @ a.T + s @ b.T, a, b)
    qdd = -s @ (a * w).T + c @ (b * w).T
    return (q[0], qd[0], qdd[0]) if scalar else (q, qd, qdd)


def _standstill(qd: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``qd`` with the values within rounding of zero made zero (the rest points)."""
    return np.where(np.abs(qd) <= 1e-12 * (np.abs(a) + np.abs(b)).sum(axis=1), 0.0, qd)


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
        ``"converged"``, ``"iteration limit"``, ``"stopped"`` (SLSQP gave up; its message
        says why) or ``"interrupted"`` (Ctrl-C: the best point so far), and the detail.
    iterations, evaluations : int
        SLSQP iterations and criterion evaluations, over every start.
    q_start, rest, scaled, seed, starts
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
            count = round(self.duration * rate) if math.isfinite(rate) and rate > 0 else -1
            if not 0 <= count <= 10**7:
                raise ValueError(f"rate: positive Hz, for at most 10^7 rows; got {rate}")
            t = np.arange(count + 1) / rate
            data = np.column_stack([t, *self.at(t)])
        rows = [",".join(repr(float(v)) for v in row) for row in data]
        return "\n".join([",".join(names), *rows]) + "\n"


def _eliminate(harmonics: int, rest: bool) -> np.ndarray:
    """E (2L, m): a joint's ``[a_1..a_L, b_1..b_L] = E z``; with ``rest`` the first
    harmonic's pair is solved from ``Σ a_l = 0`` and ``Σ l b_l = 0``."""
    L = harmonics
    if not rest:
        return np.eye(2 * L)
    e = np.zeros((2 * L, 2 * L - 2))
    for k in range(L - 1):
        e[1 + k, k], e[0, k] = 1.0, -1.0
        e[L + 1 + k, L - 1 + k], e[L, L - 1 + k] = 1.0, -(k + 2.0)
    return e


def _bases(times: np.ndarray, w: np.ndarray) -> np.ndarray:
    """(3, k, 2L): ``q − q_start``, ``q̇``, ``q̈`` of each coefficient at ``times``, for the
    pulsations ``w`` (L,)."""
    s, c = np.sin(np.outer(times, w)), np.cos(np.outer(times, w))
    return np.stack(
        [np.hstack([s / w, (1 - c) / w]), np.hstack([c, s]), np.hstack([-s * w, c * w])]
    )


class _Problem:
    """The criterion, its gradient and the limits in the free coefficients ``z`` (n·m,):
    joint j's ``[a | b] = E z[j·m : (j+1)·m]``."""

    def __init__(self, regressor, columns, limits, start, period, harmonics, samples, rest, scaled):
        self.regressor, self.columns, self.limits = regressor, list(columns), limits
        # sign(q̇) columns (Coulomb friction) have zero derivative but at q̇ = 0, where a
        # difference across zero would be a spike: they are left out of dY/dq̇
        self.smooth = np.array([not regressor.names[k].startswith("fc") for k in self.columns])
        self.start, self.scaled = start, scaled
        self.w = 2 * np.pi / period * np.arange(1, harmonics + 1)
        self.e = _eliminate(harmonics, rest)
        self.n, self.m = start.size, self.e.shape[1]
        self.g = _bases(np.arange(samples) * period / samples, self.w) @ self.e  # (3, N, m)
        fine = _REFINE * samples
        self.fine = _bases(np.arange(fine + 1) * period / fine, self.w) @ self.e
        self.h = period / fine
        bounds = [
            (limits.upper - start, start - limits.lower),
            (limits.velocity, limits.velocity),
            (limits.acceleration, limits.acceleration),
        ]
        rows = []  # the sampled limits as A z ≤ 1, each row divided by its bound
        for k, pair in enumerate(bounds):
            for sign, bound in zip((1.0, -1.0), pair, strict=True):
                rows += [
                    np.kron(np.eye(self.n)[j], sign * self.g[k] / bound[j]) for j in range(self.n)
                ]
        self.a_ub = np.vstack(rows)
        self.evaluations, self.best, self.best_z = 0, np.inf, None
        self.cache: tuple[bytes, Any] | None = None

    def coefficients(self, z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``a, b`` (n, L) of ``z``."""
        coef = z.reshape(self.n, self.m) @ self.e.T
        return coef[:, : self.w.size], coef[:, self.w.size :]

    def fit(self, z: np.ndarray) -> float:
        """The largest ``s ≤ 1`` with the motion of ``s z`` within the limits at every
        instant: on the fine grid, each peak plus the most it can grow between two grid
        points, ``M h²/8`` with ``M`` the bound of its second derivative (the amplitudes
        times the pulsations' powers)."""
        zz, lim = z.reshape(self.n, self.m).T, self.limits
        d, v, acc = (self.fine[k] @ zz for k in range(3))  # (k, n) each
        amp = np.hypot(*self.coefficients(z))  # q̇'s amplitude per joint and harmonic
        grow = [self.h**2 / 8 * amp @ self.w ** (p + 1) for p in range(3)]
        up, down = np.max(d, axis=0) + grow[0], np.min(d, axis=0) - grow[0]
        with np.errstate(divide="ignore", invalid="ignore"):
            ratios = [
                lim.velocity / (np.max(np.abs(v), axis=0) + grow[1]),
                lim.acceleration / (np.max(np.abs(acc), axis=0) + grow[2]),
                np.where(up > 0, (lim.upper - self.start) / up, np.inf),
                np.where(down < 0, (lim.lower - self.start) / down, np.inf),
            ]
        return float(min(1.0, *(np.min(r) for r in ratios)))

    def motion(self, z: np.ndarray):
        zz = z.reshape(self.n, self.m).T
        qd = _standstill(self.g[1] @ zz, *self.coefficients(z))
        return self.start + self.g[0] @ zz, qd, self.g[2] @ zz

    def stack(self, q, qd, qdd) -> np.ndarray:
        return self.regressor(q, qd, qdd)[..., self.columns]

    def condition(self, z: np.ndarray, scaled: bool) -> float:
        """``cond`` of the stacked base regressor of ``z``, with unit-norm columns or not."""
        w = self.stack(*self.motion(z)).reshape(-1, len(self.columns))
        if scaled:
            w = w / np.maximum(np.linalg.norm(w, axis=0), 1e-300)
        s = np.linalg.svd(w, compute_uv=False)
        return float(s[0] / s[-1]) if s[-1] > 0 else np.inf

    def evaluate(self, z: np.ndarray):
        """``(log cond, X, motion)`` with ``d log cond = Σ X ⊙ dY_b``; cached for ``z``."""
        key = z.tobytes()
        if self.cache is not None and self.cache[0] == key:
            return self.cache[1]
        self.evaluations += 1
        motion = self.motion(z)
        y = self.stack(*motion)
        w = y.reshape(-1, len(self.columns))
        norms = np.maximum(np.linalg.norm(w, axis=0), 1e-300) if self.scaled else 1.0
        pairs = _extreme_singular_pairs(w / norms)
        if pairs is None:  # rank-deficient: a large, flat value
            value, x = float(np.log(1e14)), None
        else:
            value, x = float(np.log(pairs[0][0] / pairs[1][0])), np.zeros_like(w)
            for (ss, uu, vv), sign in zip(pairs, (1.0, -1.0), strict=True):
                # dσ = uᵀ dW v; for W̃ = W D with D the inverse column norms, the columns'
                # own change adds −σ v_k² D_k w̃_k (uᵀ w̃_k = σ v_k)
                xi = np.outer(uu, vv)
                if self.scaled:
                    xi = (xi - ss * vv**2 * (w / norms)) / norms
                x += sign * xi / ss
            x = x.reshape(y.shape)
        if value < self.best and np.max(self.a_ub @ z) <= 1 + _FEASIBLE:
            self.best, self.best_z = value, z.copy()
        self.cache = (key, (value, x, motion))
        return self.cache[1]

    def value(self, z: np.ndarray) -> float:
        return self.evaluate(z)[0]

    def gradient(self, z: np.ndarray) -> np.ndarray:
        _, x, (q, qd, qdd) = self.evaluate(z)
        if x is None:
            return np.zeros_like(z)
        n, count = self.n, q.shape[0]
        step = _STEP * np.eye(n)[:, None, :]  # (n, 1, n)
        same = lambda a, k: [a[None]] * k  # noqa: E731
        # one batch: q ± h e_j and q̇ ± h e_j (central; Y is quadratic in q̇ but for the
        # sign of Coulomb friction), q̈ + e_j (Y is affine in q̈: exact)
        qs = np.concatenate([q + step, q - step, *same(q, 3 * n + 1)])
        qds = np.concatenate([*same(qd, 2 * n), qd + step, qd - step, *same(qd, n + 1)])
        qdds = np.concatenate([*same(qdd, 4 * n), qdd + step / _STEP, qdd[None]])
        y = self.stack(*(a.reshape(-1, n) for a in (qs, qds, qdds))).reshape(5 * n + 1, count, -1)
        xf, xs = x.reshape(count, -1), (x * self.smooth).reshape(count, -1)
        d = [np.einsum("jtk,tk->tj", y[k * n : (k + 1) * n] - y[(k + 1) * n : (k + 2) * n], xk)
             / (2 * _STEP) for k, xk in ((0, xf), (2, xs))]  # fmt: skip
        d.append(np.einsum("jtk,tk->tj", y[4 * n : 5 * n] - y[-1][None], xf))
        return sum(dk.T @ gk for dk, gk in zip(d, self.g, strict=True)).ravel()


def _extreme_singular_pairs(w: np.ndarray):
    """``((σ_max, u, v), (σ_min, u, v))`` of ``w`` (rows ≫ columns), or None where it is
    rank-deficient. From the eigenvectors of ``wᵀw`` while ``cond < 1e5`` (where squaring
    loses at most 1e-6 of σ_min, and a tall SVD costs many times more with a threaded BLAS
    on a busy machine), else from the SVD."""
    lam, vecs = np.linalg.eigh(w.T @ w)
    if lam[0] > lam[-1] * 1e-10:
        s = np.sqrt(lam[[-1, 0]])
        v = vecs[:, [-1, 0]]
    else:
        _, s_all, vt = np.linalg.svd(w, full_matrices=False)
        if not s_all[-1] > s_all[0] * 1e-14:
            return None
        s, v = s_all[[0, -1]], vt[[0, -1]].T
    u = w @ v / s
    return (s[0], u[:, 0], v[:, 0]), (s[1], u[:, 1], v[:, 1])


def _check(duration, harmonics, periods, samples, max_iterations, starts, rest) -> None:
    duration = float(duration)
    if not (np.isfinite(duration) and duration > 0):
        raise ValueError(
            f"excitation: duration must be a positive number of seconds, got {duration}"
        )
    for name, value, least in (("harmonics", harmonics, 2 if rest else 1), ("periods", periods, 1),
                               ("samples", samples, 1), ("max_iterations", max_iterations, 0),
                               ("starts", starts, 1)):  # fmt: skip
        if isinstance(value, bool) or int(value) != value or value < least:
            why = " (with rest)" if name == "harmonics" and rest else ""
            raise ValueError(f"excitation: {name} must be an integer of at least {least}{why}, "
                             f"got {value}")  # fmt: skip
    if samples < 4 * harmonics + 1:
        raise ValueError(
            f"excitation: samples must be at least 4 harmonics + 1 = {4 * harmonics + 1} per "
            f"period, got {samples}"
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
    log: Callable[[str], None] = lambda message: None,
) -> Excitation:
    """An excitation trajectory for ``robot``, optimized for the condition number.

    Parameters
    ----------
    robot
        A description with every parameter numeric.
    duration
        T, s: ``periods`` whole periods, so ``ω_f = 2π periods / T``.
    harmonics
        L ≥ 1 (≥ 2 with ``rest``), per joint; the highest frequency is ``L periods / T`` Hz.
    periods
        Periods in the duration (the motion repeated, to average the measurement).
    samples
        Samples per period for the criterion and the sampled limits (≥ 4L + 1); the result
        has ``periods · samples + 1`` rows.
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
        Random starts, each optimized; the best is kept.
    max_iterations
        SLSQP iterations per start (0: the random start only), the bound on the work; one
        iteration costs about ``5 n + 2`` regressor evaluations of ``samples`` states.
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
    duration, harmonics, periods, samples = (
        float(duration),
        int(harmonics),
        int(periods),
        int(samples),
    )
    limits = excitation_limits(robot, velocity=velocity, acceleration=acceleration)
    n = robot.dof
    middle = (limits.lower + limits.upper) / 2
    start = middle if q_start is None else np.asarray(q_start, dtype=float)
    if start.shape != (n,) or not np.all(np.isfinite(start)):
        raise ValueError(f"excitation: q_start must have {n} finite entries, got {q_start}")
    outside = (start <= limits.lower) | (start >= limits.upper)
    if np.any(outside):
        j = int(np.argmax(outside))
        raise ValueError(
            f"excitation: q_start of joint {j + 1} ({start[j]:g}) is not strictly inside its "
            f"range [{limits.lower[j]:g}, {limits.upper[j]:g}]"
        )
    regressor = Regressor(robot)
    base = base_parameters(regressor)
    if samples * n < base.count:
        raise ValueError(f"excitation: {samples} samples of {n} joints are fewer rows than the "
                         f"{base.count} base parameters")  # fmt: skip
    period = duration / periods
    problem = _Problem(regressor, base.independent, limits, start, period, harmonics, samples,
                       rest, scaled)  # fmt: skip
    m = problem.m
    harmonic = np.argmax(problem.e == 1.0, axis=0) % harmonics + 1  # of each free coefficient
    log(
        f"excitation of {robot.name}: {n} joints, {base.count} base parameters, {harmonics} "
        f"harmonics of {1 / period:.4g} Hz ({n * m} coefficients), {samples} samples a period"
    )
    rng = np.random.default_rng(seed)
    status, message, iterations, initial = "iteration limit", "max_iterations = 0", 0, np.inf
    every = max(1, max_iterations // 10)
    constraint = {"type": "ineq", "fun": lambda z: 1.0 - problem.a_ub @ z,
                  "jac": lambda z: -problem.a_ub}  # fmt: skip
    try:
        for k in range(starts):
            z0 = (rng.standard_normal((n, m)) / harmonic).ravel()  # smoother: low harmonics first
            z0 *= 0.9 * problem.fit(z0)
            c0 = float(np.exp(problem.value(z0)))
            initial = min(initial, c0)
            log(f"start {k + 1}/{starts}: cond {c0:.6g}")
            if max_iterations == 0:
                continue
            done = [0]

            def progress(zk, done=done):
                done[0] += 1
                if done[0] % every == 0:
                    log(f"  iteration {done[0]}: cond {np.exp(problem.best):.6g}")

            result = scipy.optimize.minimize(
                problem.value, z0, jac=problem.gradient, method="SLSQP", constraints=[constraint],
                callback=progress, options={"maxiter": max_iterations, "ftol": 1e-10},
            )  # fmt: skip
            problem.value(result.x)  # kept as the best where within the limits
            iterations += int(result.nit)
            status = {0: "converged", 9: "iteration limit"}.get(int(result.status), "stopped")
            message = str(result.message)
    except KeyboardInterrupt:
        status, message = "interrupted", "stopped by the user: the best trajectory so far"
    z = problem.best_z if problem.best_z is not None else np.zeros(n * m)
    z = z * min(1.0, problem.fit(z) * (1 - 1e-12))
    a, b = problem.coefficients(z)
    offset = start + (b / problem.w).sum(axis=1)
    t = np.linspace(0.0, duration, periods * samples + 1)
    q, qd, qdd = fourier_motion(a, b, 2 * np.pi / period, offset, t)
    conditions = {"unscaled": problem.condition(z, False), "scaled": problem.condition(z, True)}
    condition = conditions["scaled" if scaled else "unscaled"]
    log(f"done: cond {initial:.6g} -> {condition:.6g} ({status}, {iterations} iterations)")
    return Excitation(
        robot=robot, t=t, q=q, qd=qd, qdd=qdd, tau=regressor(q, qd, qdd) @ regressor.values,
        a=a, b=b, offset=offset, q_start=start, omega=2 * np.pi / period, period=period,
        duration=duration, samples=samples, rest=rest, scaled=scaled, condition=condition,
        initial_condition=initial, conditions=conditions, limits=limits, base_names=base.names,
        base_expressions=base.expressions, status=status, message=message,
        iterations=iterations, evaluations=problem.evaluations, seed=seed, starts=starts,
    )  # fmt: skip
