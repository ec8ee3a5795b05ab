"""Estimating a robot's base parameters from measured motion and torques, and the robot file
that has them.

The dynamics are linear in the parameters, ``τ = Y(q, q̇, q̈) π = Y_b(q, q̇, q̈) β``
(:mod:`robomodel.numeric.regressor_numeric`, :mod:`robomodel.numeric.base_parameters`). Stacked over
the samples, ``W_b β = τ`` is an over-determined linear system, solved by

- ordinary least squares (``"ols"``), or
- weighted least squares (``"wls"``, Gautier's method): the rows of joint ``j`` are divided
  by that joint's residual standard deviation ``σ_j`` from the OLS fit,
  ``σ_j² = ‖ρ_j‖² / (N − b_j)`` (``b_j`` the base parameters in joint ``j``'s equation),
  so that a joint with large torques and noise does not drown out the others.

The standard deviations of the estimates are ``σ_β = sqrt(diag(σ² (WᵀW)⁻¹))`` with the
residual variance ``σ² = ‖ρ‖² / (r − b)`` of the (weighted) system of ``r`` rows, and the
relative ones ``100 σ_β / |β̂|`` %. They assume independent errors from row to row: a log
whose torques were low-pass filtered is therefore decimated for the fit (one sample in
``rate / (2 cutoff)``, about the Nyquist rate of the filtered signal), as Gautier's parallel
filtering and decimation does; the prediction uses every sample.

With ``consistent=True`` the estimate is physically consistent: full parameters ``π`` in
which each link's pseudo-inertia ``J = [[Σ, h], [hᵀ, m]]`` (``Σ = ½ tr(Ī) E − Ī``, the
second moment of the mass) is positive semidefinite — a positive mass, an inertia about the
centre of mass that is positive definite and satisfies the triangle inequalities — and the
friction coefficients and armatures are not negative, closest in the least-squares sense
(ties broken towards the file's values): a convex problem, solved by a log-barrier
interior-point method with a duality-gap certificate
(:mod:`~robomodel.studies.identification.consistent`). The reported estimates are then
``β = C π``.

The identified robot: the given robot file with its parameters corrected as little as
possible, ``π* = argmin ‖(π − π_file)/s‖`` subject to ``C π = β̂`` (the weighted minimum-norm
correction, closed form; ``s`` the parameters' typical sizes, :func:`parameter_scales`), or
the consistent ``π`` itself. Each link's ``π*`` becomes its mass, centre of mass ``h/m`` and
inertia about the centre of mass in ``O_i``'s axes (:func:`corrected_robot`).

Examples
--------
>>> import numpy as np
>>> from robomodel.description.robot_file import load_robot
>>> from robomodel.numeric.regressor_numeric import Regressor
>>> from robomodel.studies.identification.measurements import measurements_from_arrays
>>> robot = load_robot("pendulum2")
>>> y = Regressor(robot)
>>> t = np.linspace(0.0, 4.0, 400)
>>> q = np.stack([np.sin(1.3 * t), np.cos(2.1 * t)], axis=1)
>>> qd = np.stack([1.3 * np.cos(1.3 * t), -2.1 * np.sin(2.1 * t)], axis=1)
>>> qdd = np.stack([-1.69 * np.sin(1.3 * t), -4.41 * np.cos(2.1 * t)], axis=1)
>>> tau = y(q, qd, qdd) @ y.values
>>> result = identify(robot, measurements_from_arrays(t, q, tau, qd, qdd), method="ols")
>>> bool(np.allclose(result.estimates, result.base.values(y.values)))
True
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np
import sympy as sp

from robomodel.description.robot import Robot
from robomodel.numeric.base_parameters import BaseParameters, base_parameters
from robomodel.numeric.regressor_numeric import Regressor
from robomodel.studies.identification.blas_threads import single_blas_thread
from robomodel.studies.identification.consistent import (
    ConsistentFit,
    consistent_fit,
    pseudo_inertia,
)
from robomodel.studies.identification.measurements import (
    MeasurementError,
    Measurements,
    Prepared,
    regressor_samples,
)

__all__ = [
    "MAX_CONDITION",
    "METHODS",
    "Identification",
    "corrected_robot",
    "identify",
    "minimum_correction",
    "moment_map",
    "parameter_scales",
    "pseudo_inertia",
]

METHODS = ("ols", "wls")
"""The least-squares methods: ordinary, and weighted per joint (Gautier)."""

MAX_CONDITION = 1e12
"""The largest condition number of the stacked base regressor :func:`identify` fits: above
it, rounding alone moves the estimates by more than they are worth."""

_TINY_FRICTION = sp.Rational(1, 10**15)
"""A placeholder friction that makes the regressor carry friction columns for a file that
has none (``friction=True``); its value is read as zero."""


@dataclass(frozen=True)
class Identification:
    """The result of :func:`identify`.

    Attributes
    ----------
    robot : Robot
        The robot file identification started from.
    identified : Robot
        That robot with its parameters corrected to the estimates (:func:`corrected_robot`).
    regressor : Regressor
        The regressor of ``robot`` (its ``names``, ``units``; ``values`` the file's π).
    base : BaseParameters
    method : str
        ``"ols"`` or ``"wls"``.
    consistent : bool
        Whether the estimates are the physically consistent ones.
    estimates, deviations : numpy.ndarray, shape (b,)
        ``β̂`` and ``σ_β``, in the base parameters' units.
    least_squares : numpy.ndarray, shape (b,)
        The least-squares ``β̂`` (equal to ``estimates`` unless ``consistent``).
    condition : float
        The 2-norm condition number of the stacked base regressor ``W_b`` (unweighted).
    residual_rms : numpy.ndarray, shape (n,)
        ``sqrt(mean((τ − Y_b β̂)²))`` per joint over every prepared sample, N·m | N.
    joint_sigma : numpy.ndarray, shape (n,)
        ``σ_j`` of the OLS residuals per joint (the WLS weights are ``1/σ_j``).
    parameters : numpy.ndarray, shape (p,)
        ``π*`` of ``identified``, in :attr:`Regressor.names` order.
    samples : Prepared
        The samples used; ``predicted`` (N', n) is ``Y_b β̂`` at them.
    predicted : numpy.ndarray
    fit_samples : int
        The samples stacked for the fit (after decimation).
    fit : ConsistentFit or None
        With ``consistent``: whether the consistent fit converged, its residual.
    notes : tuple of str
        What a reader should know: decimation, a poor condition number, a solver's status.
    """

    robot: Robot
    identified: Robot
    regressor: Regressor
    base: BaseParameters
    method: str
    consistent: bool
    estimates: np.ndarray
    deviations: np.ndarray
    least_squares: np.ndarray
    condition: float
    residual_rms: np.ndarray
    joint_sigma: np.ndarray
    parameters: np.ndarray
    samples: Prepared
    predicted: np.ndarray
    fit_samples: int
    notes: tuple[str, ...] = field(default=())
    fit: ConsistentFit | None = None

    @property
    def relative_deviations(self) -> np.ndarray:
        """``100 σ_β / |β̂|``, % (infinite where the estimate is zero)."""
        with np.errstate(divide="ignore", invalid="ignore"):
            out = 100.0 * self.deviations / np.abs(self.estimates)
        return np.where(np.isnan(out), np.inf, out)

    def header(self) -> str:
        """The comment lines for the top of ``identified.toml``."""
        how = f"{self.method.upper()}{', physically consistent' if self.consistent else ''}"
        return (
            f"Identified by robomodel from {self.samples.source} ({self.samples.size} samples, "
            f"{how}).\n"
            f"Started from {self.robot.source}: its {self.base.count} base parameters were set to "
            "the estimates,\n"
            + (
                "every link a physically consistent body, the closest to the data and then "
                "to the file.\n"
                if self.consistent
                else "the other parameters corrected as little as possible (a weighted "
                "minimum-norm change).\n"
            )
            + f"Condition number of the base regressor {self.condition:.4g}; residual RMS per "
            f"joint {', '.join(f'{x:.3g}' for x in self.residual_rms)}."
        )


def _with_friction(robot: Robot) -> Robot:
    """``robot`` with a placeholder friction on every joint, so that it has friction columns."""
    links = []
    for link in robot.links:
        j = link.joint
        if j.has_friction:
            links.append(link)
            continue
        links.append(
            replace(link, joint=replace(j, viscous=_TINY_FRICTION, coulomb=_TINY_FRICTION))
        )
    return replace(robot, links=tuple(links))


def moment_map(regressor: Regressor) -> np.ndarray:
    """``T`` (p, p) with ``π = T σ``: from second-moment coordinates to the regressor's.

    ``σ`` holds per link ``m, mx, my, mz, Sxx, Sxy, Syy, Sxz, Syz, Szz`` with the second
    moment ``Σ = ∫ r rᵀ dm = ½ tr(Ī) E − Ī`` about ``O_i`` (so ``Izz = Sxx + Syy``,
    ``Ixy = −Sxy``), then the drives' parameters unchanged. A correction measured in ``σ``
    moves mass where the body has it: a rod along x grows in ``Sxx``, its ``Iyy`` and ``Izz``
    together, and keeps its inertia a body's.
    """
    block = np.eye(10)
    block[4:, 4:] = 0.0
    for row, entries in ((4, (6, 9)), (6, (4, 9)), (9, (4, 6))):  # Ixx, Iyy, Izz
        block[row, list(entries)] = 1.0
    for k in (5, 7, 8):  # the products
        block[k, k] = -1.0
    out = np.eye(regressor.p)
    for i in range(regressor.n):
        out[10 * i : 10 * i + 10, 10 * i : 10 * i + 10] = block
    return out


def parameter_scales(regressor: Regressor, values: np.ndarray | None = None) -> np.ndarray:
    """The typical size ``s`` (p,) of each parameter in the coordinates ``σ`` of
    :func:`moment_map`, by which corrections are measured.

    Per link, with its mass scale ``m̂ = max(m, m̄/10)`` (``m̄`` the mean mass) and its radius
    of gyration about ``O_i`` ``ℓ = sqrt(tr Σ / m)`` (0.1 m for a link without mass):
    ``m̂`` for the mass, ``max(|h_k|, m̂ ℓ/100)`` for the first moments and
    ``max(|S_kl|, m̂ ℓ²/100)`` for the second moments — so that a zero entry may still move a
    little. Drives: ``max(|x|, x̄/10)`` per kind (viscous, Coulomb, armature; ``x̄`` the
    kind's mean magnitude, or 1 N·m·s/rad, 1 N·m, 1e-3 kg·m² where all are zero).
    ``values`` are the parameters ``π`` to size (default the file's).
    """
    pi = regressor.values if values is None else np.asarray(values, dtype=float)
    sigma = np.linalg.solve(moment_map(regressor), pi)
    n, names = regressor.n, regressor.names
    masses = np.abs(sigma[0 : 10 * n : 10])
    mean_mass = float(masses.mean()) if masses.max(initial=0.0) > 0 else 1.0
    scales = np.abs(sigma)
    for i in range(n):
        link = sigma[10 * i : 10 * i + 10]
        m = max(abs(link[0]), 0.1 * mean_mass)
        trace = link[4] + link[6] + link[9]
        length = np.sqrt(trace / link[0]) if link[0] > 0 and trace > 0 else 0.1
        scales[10 * i] = m
        scales[10 * i + 1 : 10 * i + 4] = np.maximum(np.abs(link[1:4]), 0.01 * m * length)
        scales[10 * i + 4 : 10 * i + 10] = np.maximum(np.abs(link[4:]), 0.01 * m * length**2)
    fallback = {"fv": 1.0, "fc": 1.0, "Ia": 1e-3}
    kinds = np.array([name.rstrip("0123456789") for name in names[10 * n :]])
    for kind, default in fallback.items():
        mine = kinds == kind
        if not mine.any():
            continue
        values = np.abs(sigma[10 * n :][mine])
        typical = float(values.mean()) if values.max() > 0 else default
        scales[10 * n :][mine] = np.maximum(values, 0.1 * typical)
    return scales


def minimum_correction(
    base: BaseParameters,
    regressor: Regressor,
    estimates: np.ndarray,
    start: np.ndarray | None = None,
) -> np.ndarray:
    """``π* = argmin ‖(σ − σ_start)/s‖`` subject to ``C π = estimates``, ``π = T σ`` (p,).

    The weighted minimum-norm solution ``σ* = σ_0 + S (C T S)⁺ (β̂ − C π_0)`` in the
    second-moment coordinates of :func:`moment_map`, scales ``s`` of
    :func:`parameter_scales`; ``start`` defaults to the file's parameters.
    """
    t = moment_map(regressor)
    pi0 = regressor.values if start is None else np.asarray(start, dtype=float)
    s = parameter_scales(regressor, pi0)
    a = base.combination @ t * s[None, :]
    step = np.linalg.lstsq(a, estimates - base.combination @ pi0, rcond=None)[0]
    return pi0 + t @ (s * step)


def corrected_robot(
    robot: Robot, regressor: Regressor, parameters: np.ndarray, *, digits: int = 12
) -> Robot:
    """``robot`` with the full parameters ``parameters`` (p,) of ``regressor`` written in.

    Each link gets the mass ``m``, the centre of mass ``h/m`` and the inertia about the centre
    of mass ``Ī − m ([c]×)ᵀ [c]×`` in ``O_i``'s axes (``inertia_frame`` cleared); each joint
    the friction and armature the regressor has columns for. Values are exact decimals of
    ``digits`` significant digits. Parameters of the file that no longer appear anywhere (a
    link's mass given as ``m1``) are dropped from ``[parameters]``; the geometry keeps its.

    Raises
    ------
    ValueError
        A link whose mass is not positive (its centre of mass is undefined).
    """

    def exact(x: float) -> sp.Expr:
        return sp.Rational(f"{float(x):.{digits}g}")

    values = np.asarray(parameters, dtype=float)
    column = {name: k for k, name in enumerate(regressor.names)}
    drive_scale = float(np.max(np.abs(values[10 * regressor.n :]), initial=0.0))
    links = []
    for i, link in enumerate(robot.links):
        m, h = values[10 * i], values[10 * i + 1 : 10 * i + 4]
        masses = np.abs(values[0 : 10 * regressor.n : 10])
        massless = sp.sympify(link.mass) == 0 and abs(m) <= 1e-9 * max(float(masses.max()), 1e-300)
        if massless:
            # a link the file gives no mass (PUMA 560's first): it stays without one (its
            # mass is in no base parameter; what is left is rounding)
            m, h = 0.0, np.zeros(3)
        elif not m > 0:
            raise MeasurementError(
                f"link {i + 1} '{link.name}': identified mass {m:.6g} kg is not positive"
            )
        c = h / m if m > 0 else np.zeros(3)
        ixx, ixy, iyy, ixz, iyz, izz = values[10 * i + 4 : 10 * i + 10]
        about_origin = np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
        ic = about_origin - m * (np.dot(c, c) * np.eye(3) - np.outer(c, c))
        # What is rounding beside the rest of the link (1e-17 m off an axis) is written as 0.
        c = np.where(np.abs(c) < 1e-12 * np.max(np.abs(c), initial=0.0), 0.0, c)
        ic = np.where(np.abs(ic) < 1e-12 * np.max(np.abs(ic), initial=0.0), 0.0, ic)
        joint = link.joint
        drive = {}
        for key, prefix in (("viscous", "fv"), ("coulomb", "fc"), ("armature", "Ia")):
            k = column.get(f"{prefix}{i + 1}")
            if k is not None:  # friction of 1e-16 N·m is rounding: 0
                drive[key] = exact(values[k] if abs(values[k]) > 1e-13 * drive_scale else 0.0)
        links.append(
            replace(
                link,
                mass=exact(m),
                com=tuple(exact(x) for x in c),
                inertia=tuple(
                    exact(x) for x in (ic[0, 0], ic[1, 1], ic[2, 2], ic[0, 1], ic[0, 2], ic[1, 2])
                ),
                inertia_frame=(),
                joint=replace(joint, **drive),
            )
        )
    out = replace(robot, links=tuple(links))
    return replace(out, parameters=_used_parameters(out))


def _used_parameters(robot: Robot) -> dict:
    """``robot.parameters`` without those nothing refers to any more."""
    exprs: list = [*robot.gravity, *robot.tool]
    exprs += [f.value for f in robot.tool_transform]
    exprs += [f.value for frame in robot.frames for f in frame.transform]
    for link in robot.links:
        j = link.joint
        exprs += [f.value for f in link.transform] + [f.value for f in link.inertia_frame]
        exprs += [link.mass, *link.com, *link.inertia, j.offset, j.viscous, j.coulomb, j.armature]
        exprs += [j.gear_ratio, *j.direction]
    names = {str(s) for e in exprs for s in sp.sympify(e).free_symbols}
    params = dict(robot.parameters)
    grown = True
    while grown:  # parameters defined by other parameters keep those
        more = {str(s) for n in names if params.get(n) is not None for s in params[n].free_symbols}
        grown = not more <= names
        names |= more
    return {n: v for n, v in params.items() if n in names}


def _filtered_coulomb(columns: np.ndarray, regressor: Regressor, prepared: Prepared) -> np.ndarray:
    """The regressor with its Coulomb columns through the low-pass the torques went through.

    A filtered log's τ holds ``fc·sign(q̇)`` smoothed across every velocity reversal, while
    ``sign`` of the filtered q̇ is still a step: the two disagree near each reversal, which
    biased the friction estimates by 5-10 % on noise-free data. :func:`regressor_samples` filters
    ``sign(q̇)`` over the whole log like τ (parallel filtering of the regressor, Gautier
    1997); the other columns are smooth functions of the filtered motion already.
    """
    out = columns.copy()
    for i in range(regressor.n):
        out[:, i, regressor.names.index(f"fc{i + 1}")] = prepared.coulomb[:, i]
    return out


def identify(
    robot: Robot,
    data: Measurements | Prepared,
    *,
    method: str = "wls",
    consistent: bool = True,
    friction: bool = False,
    cutoff: float | None = None,
    decimate: int | None = None,
    regularization: float = 1e-10,
    samples: int = 200,
    solver: str = "barrier",
) -> Identification:
    """Estimate ``robot``'s base parameters from a log; see the module notes.

    Parameters
    ----------
    robot
        The robot file to start from (its geometry is taken as exact; its masses, inertias,
        friction and armature are the starting values).
    data
        The log (made into samples by
        :func:`~robomodel.studies.identification.measurements.regressor_samples` with
        ``cutoff`` when it is raw :class:`Measurements`) or such samples.
    method : {"ols", "wls"}
        Ordinary or weighted (per joint) least squares.
    consistent
        Physically consistent estimates (positive semidefinite pseudo-inertias, friction and
        armature not negative), the default: the identified robot is then always one a robot
        file holds. ``False``: the least-squares estimates themselves.
    friction
        Estimate viscous and Coulomb friction on every joint also when the file has none.
        A file with friction on any joint always has both columns for every joint.
    cutoff
        The low-pass cut-off (Hz) for preparing raw measurements.
    decimate
        Use one sample in ``decimate`` for the fit; default ``rate / (2 cutoff)`` for
        filtered samples, else 1.
    regularization
        ``λ`` of the consistent fit (relative to the squared torques).
    samples
        Random states for finding the base parameters.
    solver : {"barrier", "log-cholesky"}
        The consistent fit's solver
        (:mod:`~robomodel.studies.identification.consistent`).

    Returns
    -------
    Identification

    Raises
    ------
    ValueError
        An unknown method, a log whose joint count is not the robot's, too few samples for
        the base parameters, an identified mass that is not positive (use ``consistent``).
    """
    if method not in METHODS:
        raise ValueError(f"method must be one of {', '.join(METHODS)}, not {method!r}")
    prepared = data if isinstance(data, Prepared) else regressor_samples(data, cutoff=cutoff)
    model = _with_friction(robot) if friction and not robot.has_friction else robot
    y = Regressor(model)
    if prepared.q.shape[1] != y.n:
        raise MeasurementError(
            f"{prepared.source}: {prepared.q.shape[1]} joints in the log, {y.n} in {robot.name}"
        )
    start = np.where(np.abs(y.values) <= float(_TINY_FRICTION), 0.0, y.values)
    base = base_parameters(y, samples=samples)
    notes = []
    full, step, condition = _stacked_regressor(y, base, prepared, decimate, method, notes)
    w_all, tau_all = full[::step], prepared.tau[::step]
    count = w_all.shape[0]
    beta, sigma_j, gw, gt, deviations = _least_squares(w_all, tau_all, method)
    least = beta.copy()
    pi = minimum_correction(base, y, beta, start)
    fit = None
    if consistent:
        with single_blas_thread():  # small dense problems: threads only wait on a busy machine
            q_, r_ = np.linalg.qr(gw)
            z = q_.T @ gt
            rest = float(np.sqrt(max(float(gt @ gt) - float(z @ z), 0.0)))
            fit = consistent_fit(
                r_, z, base.combination, np.linalg.inv(moment_map(y)),
                parameter_scales(y, start), start, pi, y.n, regularization, rest, solver,
            )  # fmt: skip
        pi = _massless_kept(fit.parameters, y, base, start)
        beta = base.values(pi)
        notes.append(f"physically consistent: {fit.summary()}")
    pi = _drives_not_negative(y, pi, notes)
    predicted = full @ beta
    rms = np.sqrt(np.mean((prepared.tau - predicted) ** 2, axis=0))
    try:
        identified = corrected_robot(robot, y, pi)
    except ValueError as exc:
        raise MeasurementError(f"{exc}; the consistent option keeps masses positive") from None
    return Identification(
        robot=robot,
        identified=identified,
        regressor=y,
        base=base,
        method=method,
        consistent=consistent,
        estimates=beta,
        deviations=deviations,
        least_squares=least,
        condition=condition,
        residual_rms=rms,
        joint_sigma=sigma_j,
        parameters=pi,
        samples=prepared,
        predicted=predicted,
        fit_samples=count,
        notes=tuple(notes),
        fit=fit,
    )


def _massless_kept(pi: np.ndarray, y: Regressor, base, start: np.ndarray) -> np.ndarray:
    """``π`` with the mass and first moment of each link the file gives none (PUMA 560's
    first) set back to 0 where no base parameter holds them: the same base parameters, and
    still consistent (``Σ`` is a principal block of the positive semidefinite ``J``). The
    barrier leaves them a small positive mass, which the data cannot see."""
    out = pi.copy()
    for i in range(y.n):
        block = slice(10 * i, 10 * i + 4)
        unseen = not np.any(base.combination[:, block])
        if start[10 * i] == 0 and not np.any(start[block]) and unseen:
            out[block] = 0.0
    return out


def _stacked_regressor(
    y: Regressor, base, prepared: Prepared, decimate, method: str, notes: list[str]
):
    """``(full, step, condition)``: the base regressor of every sample (N, n, b), the
    decimation of the fit (noted in ``notes``) and the condition number of the stacked
    rows it fits; a ``ValueError`` where they are too few or do not excite the base
    parameters."""
    step = decimate or (
        max(1, int(prepared.rate // (2 * prepared.cutoff))) if prepared.cutoff else 1
    )
    if step > 1:
        notes.append(
            f"fit on one sample in {step} (the filtered log decimated to about twice its cut-off)"
        )
    columns = y(prepared.q, prepared.qd, prepared.qdd)
    if prepared.coulomb is not None and y.friction:
        columns = _filtered_coulomb(columns, y, prepared)
    full = base.regressor(columns)  # (N, n, b)
    _finite_squares(prepared, full)
    w_all = full[::step]
    count, n, b = w_all.shape
    # fewer equations than unknowns: rank-deficient, however its few singular values compare
    condition = float(np.linalg.cond(w_all.reshape(-1, b))) if count * n > b else np.inf
    per_joint = int(np.max(np.count_nonzero(np.any(w_all != 0, axis=0), axis=1)))
    few = count * n <= b or (method == "wls" and count <= per_joint)
    if few or not np.isfinite(condition) or condition > MAX_CONDITION:
        kept = f" (one in {step} kept)" if step > 1 else ""
        why = (
            f"; weighted least squares needs more samples than the {per_joint} base parameters "
            "of a joint's rows (method ols needs fewer)"
            if method == "wls" and count <= per_joint < b < count * n
            else ""
        )
        raise MeasurementError(
            f"{prepared.source}: {count} samples{kept} × {n} joints = {count * n} equations "
            f"for {b} base parameters (cond {condition:.3g}, at most {MAX_CONDITION:.0e}){why}: "
            "record a longer or richer motion, such as robomodel excite plans"
        )
    if condition > 1e8:
        notes.append(
            f"the motion excites the base parameters poorly (condition number {condition:.3g})"
        )
    return full, step, condition


def _finite_squares(prepared: Prepared, full: np.ndarray) -> None:
    """A ``MeasurementError`` naming the first sample whose regressor or forces overflow
    their squares (finite numbers such as 1e308 rad/s in a log): no least squares holds them."""
    big = np.sqrt(np.finfo(float).max / (full.shape[1] * max(full.shape[2], 1) * full.shape[0]))
    w_bad = ~np.all(np.abs(full) <= big, axis=(1, 2))
    tau_bad = ~np.all(np.abs(prepared.tau) <= big, axis=1)
    if np.any(w_bad | tau_bad):
        k = int(np.argmax(w_bad | tau_bad))
        what = "its forces" if tau_bad[k] else "the regressor of its q, qd, qdd"
        raise MeasurementError(
            f"{prepared.source}: sample {k + 1} (t = {prepared.t[k]:g} s): {what} beyond "
            f"{big:.3g}, too large to fit by least squares: not a measured motion"
        )


def _least_squares(w_all: np.ndarray, tau_all: np.ndarray, method: str):
    """``(β, σ_j, G W, G τ, deviations)``: ordinary least squares, the joints' residual
    deviations ``σ_j`` from it and, for ``wls``, the fit again weighted by ``G = 1/σ_j``;
    the estimates' standard deviations."""
    count, n, b = w_all.shape
    w, tau = w_all.reshape(-1, b), tau_all.reshape(-1)
    beta = np.linalg.lstsq(w, tau, rcond=None)[0]
    rho = (tau_all - w_all @ beta).reshape(count, n)
    in_joint = np.count_nonzero(np.any(w_all != 0, axis=0), axis=1)  # b_j
    dof_j = np.maximum(count - in_joint, 1)
    sigma_j = np.sqrt(np.sum(rho**2, axis=0) / dof_j)
    floor = 1e-12 * max(float(np.sqrt(np.mean(tau**2))), 1e-300)
    sigma_j = np.maximum(sigma_j, floor)
    g = np.ones(n) if method == "ols" else 1.0 / sigma_j
    gw, gt = (w_all * g[None, :, None]).reshape(-1, b), (tau_all * g[None, :]).reshape(-1)
    if method == "wls":
        beta = np.linalg.lstsq(gw, gt, rcond=None)[0]
    residual = gt - gw @ beta
    variance = float(residual @ residual) / max(gw.shape[0] - b, 1)
    _, s, vt = np.linalg.svd(gw, full_matrices=False)
    covariance = (vt.T / s**2) @ vt * variance
    return beta, sigma_j, gw, gt, np.sqrt(np.diag(covariance))


def _drives_not_negative(y: Regressor, pi: np.ndarray, notes: list[str]) -> np.ndarray:
    """``pi`` with its negative friction and armature made zero (a robot file holds none),
    noted in ``notes`` where they were more than rounding below zero."""
    drives = slice(10 * y.n, y.p)
    size = float(np.max(np.abs(pi[drives]), initial=0.0))
    negative = [(y.names[10 * y.n + k], v) for k, v in enumerate(pi[drives]) if v < -1e-12 * size]
    if negative:
        listed = ", ".join(f"{name} = {v:.3g}" for name, v in negative)
        notes.append(
            f"negative estimates written as 0 into identified.toml: {listed} "
            "(the consistent option keeps them at zero or above)"
        )
    pi = pi.copy()
    pi[drives] = np.maximum(pi[drives], 0.0)  # rounding below zero too
    return pi
