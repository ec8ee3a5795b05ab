"""Approximate analytic solutions of a robot's motion, and where they are valid.

This is the robot side of the method of polynomial transformations
(:mod:`robomodel.analytic.normal_form`):

* :func:`coupled_groups` splits the joints into groups whose equations of motion do not
  involve each other (for mp5: {q1, q2, q4}, {q3}, {q5}); each group is its own system.
* :func:`robot_system` puts a group in first-order form ``ẋ = f(x)``,
  ``x = (q, q̇)``, ``q̈ = M(q)⁻¹ (Q(q, q̇) − C(q, q̇) q̇ − g(q))``, with constant forces
  and/or PD position control ``Q = Kp (q_ref − q) − Kd q̇ [+ g(q)]``.
* :func:`analyse` decides, per group, whether the method applies (an equilibrium, searched
  for from several starts by :mod:`robomodel.analytic.equilibrium`, or given? the
  spectrum of the linear part? resonances?), and gives: the normal form, the frequencies
  and their amplitude dependence and ``q(t)`` as a finite sum of harmonics where it does;
  the exact reductions of the model and a Taylor series in t with its radius of validity
  where it does not; and everything compared with integration of the full model.

Examples
--------
>>> from robomodel.description.robot_file import load_robot
>>> from robomodel.symbolic.lagrange import SymbolicModel
>>> [[j + 1 for j in g] for g in coupled_groups(SymbolicModel(load_robot("mp5")))]
[[1, 2, 4], [3], [5]]
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any, NamedTuple

import numpy as np
import sympy as sp

from robomodel.analytic.equilibrium import EquilibriumSearch, StaticBalance
from robomodel.analytic.normal_form import normal_form
from robomodel.analytic.power_series import NAMESPACE, solve_linear
from robomodel.analytic.result import NormalForm
from robomodel.analytic.solution import AnalyticSolution
from robomodel.analytic.system import AnalysisError, NotApplicable, System
from robomodel.analytic.time_series import TimeSeries, taylor_in_time
from robomodel.compiled.model import CompiledModel, compile_model
from robomodel.core.formatting import json_ready
from robomodel.description.robot import Robot
from robomodel.studies.simulation import simulate
from robomodel.studies.trajectory import Trajectory
from robomodel.symbolic.lagrange import SymbolicModel
from robomodel.symbolic.reductions import closed_forms

__all__ = [
    "coupled_groups",
    "RobotSystem",
    "robot_system",
    "GroupAnalysis",
    "RobotAnalysis",
    "analyse",
    "COMPARISON_TIMES",
    "series_cost",
]

COMPARISON_TIMES = (0.0, 0.5, 1.0, 2.0, 5.0, 10.0)
MAX_SERIES_PAIRS = 1e7
"""The largest product table accepted (about 0.5 GB of index arrays and temporaries)."""


def series_cost(states: int, order: int) -> int:
    """Index pairs of one product of series in ``states`` variables to degree ``order``:
    ``C(2·states + order, order)``."""
    return math.comb(2 * states + order, order)


def coupled_groups(model: SymbolicModel) -> list[list[int]]:
    """Joints whose equations of motion involve each other, as sorted index groups.

    Joints i and j are in one group when ``M_ij ≠ 0`` or the i-th equation (its row of M,
    its bias force ``h_i = (C q̇ + g)_i``) contains ``q_j`` or ``q̇_j``.
    """
    n = model.n
    parent = list(range(n))

    def find(i: int) -> int:
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    index = {s: k for k, s in enumerate(model.q)} | {s: k for k, s in enumerate(model.qd)}
    M, h = model.M, model.bias
    for i in range(n):
        used = set(h[i].free_symbols)
        for j in range(n):
            if j != i and sp.simplify(M[i, j]) != 0:
                used.add(model.q[j])
            used |= M[i, j].free_symbols
        for s in used:
            if s in index:
                parent[find(index[s])] = find(i)
    groups: dict[int, list[int]] = {}
    for i in range(n):
        groups.setdefault(find(i), []).append(i)
    return sorted((sorted(g) for g in groups.values()), key=lambda g: g[0])


@dataclass
class RobotSystem:
    """One group of a robot's joints in first-order form.

    Attributes
    ----------
    system : System
        States ``(q_j..., qd_j...)`` of the group's joints ``joints``.
    joints : tuple of int
        Robot joint indices (0-based).
    forces : list of sympy.Expr
        The generalized forces of the whole robot as expressions of q, q̇ (N·m | N),
        exactly what the simulation uses.
    """

    system: System
    joints: tuple[int, ...]
    forces: list[sp.Expr]
    robot: Robot


def _gains(value: Any, n: int, what: str) -> np.ndarray:
    arr = np.broadcast_to(np.asarray(0.0 if value is None else value, dtype=float), (n,))
    if not np.all(np.isfinite(arr)) or np.any(arr < 0):
        raise AnalysisError("gains must be finite and non-negative", argument=what)
    return np.array(arr)


def force_expressions(
    model: SymbolicModel,
    forces: Sequence[float] | None = None,
    *,
    kp: Any = None,
    kd: Any = None,
    reference: Sequence[float] | None = None,
    gravity_compensation: bool = True,
) -> list[sp.Expr]:
    """``Q = Q0 + Kp (q_ref − q) − Kd q̇ [+ g(q)]`` as expressions (N·m | N).

    Gravity compensation is only added where ``kp`` is given (PD position control).
    """
    n = model.n
    Q0 = np.zeros(n) if forces is None else np.asarray(forces, dtype=float).reshape(n)
    out = [sp.Float(v) for v in Q0]
    if kp is not None:
        Kp, Kd = _gains(kp, n, "kp"), _gains(kd, n, "kd")
        ref = np.zeros(n) if reference is None else np.asarray(reference, float).reshape(n)
        for i in range(n):
            out[i] += (
                sp.Float(Kp[i]) * (sp.Float(ref[i]) - model.q[i]) - sp.Float(Kd[i]) * model.qd[i]
            )
            if gravity_compensation:
                out[i] += model.g[i]
    return [sp.sympify(e) for e in out]


def robot_system(
    model: SymbolicModel,
    joints: Sequence[int],
    forces: Sequence[sp.Expr],
    fixed: Sequence[float] | None = None,
) -> RobotSystem:
    """The group ``joints`` of ``model`` under ``forces`` as a :class:`System`.

    Parameters
    ----------
    model : SymbolicModel
    joints : indices of a group of :func:`coupled_groups` (or all joints)
    forces : n expressions of q, q̇ (see :func:`force_expressions`)
    fixed : n floats, optional
        Positions of the joints outside the group (they do not enter the group's
        equations when the group is decoupled; default 0).
    """
    n = model.n
    joints = tuple(joints)
    fixed_q = np.zeros(n) if fixed is None else np.asarray(fixed, dtype=float)
    others = {model.q[j]: sp.Float(fixed_q[j]) for j in range(n) if j not in joints}
    others |= {model.qd[j]: sp.Integer(0) for j in range(n) if j not in joints}
    q = [model.q[j] for j in joints]
    qd = [model.qd[j] for j in joints]
    M = [[model.M[i, j].xreplace(others) for j in joints] for i in joints]
    rest = [(forces[i] - model.bias[i]).xreplace(others) for i in joints]
    flat = [e for row in M for e in row] + rest
    fn = sp.lambdify(q + qd, flat, modules=[NAMESPACE], cse=True)
    k = len(joints)

    def rhs(x: Sequence[Any]) -> list[Any]:
        values = fn(*x)
        mm = [values[r * k : (r + 1) * k] for r in range(k)]
        acc = solve_linear(mm, values[k * k :])
        return list(x[k:]) + list(acc)

    names = tuple(str(s) for s in q + qd)
    point = np.concatenate([fixed_q[list(joints)], np.zeros(k)])
    system = System(names=names, rhs=rhs, point=point, symbols=tuple(q + qd))
    return RobotSystem(system, joints, list(forces), model.robot)


@dataclass
class GroupAnalysis:
    """What the method gives for one group of joints."""

    joints: tuple[int, ...]
    names: tuple[str, ...]
    applicable: bool
    reason: str = ""
    details: dict = field(default_factory=dict)
    normal_form: NormalForm | None = None
    solution: AnalyticSolution | None = None
    taylor: TimeSeries | None = None
    comparison: dict = field(default_factory=dict)
    backbone: list[dict] = field(default_factory=list)
    linear_frequencies: list[float] = field(default_factory=list)
    equilibrium: dict = field(default_factory=dict)

    def approximation(self, t: np.ndarray) -> np.ndarray | None:
        """The group's (q, q̇) from the analytic solution or the Taylor series, (len(t), 2k)."""
        if self.solution is not None:
            return self.solution(t)[:, : 2 * len(self.joints)]
        if self.taylor is not None:
            return self.taylor(t)
        return None

    def summary(self) -> dict[str, Any]:
        out: dict[str, Any] = {
            "joints": list(self.names),
            "method_applies": self.applicable,
            "reason": self.reason,
            "details": json_ready(self.details),
        }
        if self.equilibrium:
            out["equilibrium_search"] = self.equilibrium
        if self.linear_frequencies:
            out["linear_frequencies_rad_s"] = self.linear_frequencies
        if self.normal_form is not None:
            out["normal_form"] = json_ready(self.normal_form.summary())
        if self.solution is not None:
            sol = self.solution
            out["solution"] = {
                "frequencies_rad_s": sol.frequencies,
                "q(t)": {name: sol.formula(i, digits=8).text for i, name in enumerate(self.names)},
                "q(t)_printed": {
                    name: sol.formula(i, digits=8).summary() for i, name in enumerate(self.names)
                },
                "harmonics": {name: sol.harmonics(i) for i, name in enumerate(self.names)},
            }
        if self.backbone:
            out["backbone"] = self.backbone
        if self.taylor is not None:
            out["taylor_series"] = {
                "degree": self.taylor.degree,
                "radius_estimate_s": self.taylor.radius()["overall"],
                "radius_per_state_s": self.taylor.radius()["states"],
            }
        if self.comparison:
            out["comparison_with_integration"] = self.comparison
        return json_ready(out)


@dataclass
class RobotAnalysis:
    """:func:`analyse`'s result: one :class:`GroupAnalysis` per group, the reductions,
    and the reference trajectory."""

    robot: Robot
    groups: list[GroupAnalysis]
    forces: list[sp.Expr]
    q0: np.ndarray
    qd0: np.ndarray
    order: int
    trajectory: Trajectory
    reductions: list[str] = field(default_factory=list)
    controller: dict = field(default_factory=dict)
    about: np.ndarray | None = None

    @property
    def applicable(self) -> bool:
        """True where the method applies to at least one group of joints."""
        return any(g.applicable for g in self.groups)

    def summary(self) -> dict[str, Any]:
        return {
            "robot": self.robot.name,
            "forces": [sp.sstr(f) for f in self.forces],
            "controller": self.controller,
            "order": self.order,
            "q0": self.q0.tolist(),
            "qd0": self.qd0.tolist(),
            "about": None if self.about is None else self.about.tolist(),
            "exact_reductions": self.reductions,
            "groups": [g.summary() for g in self.groups],
            "simulation": {
                "message": self.trajectory.message,
                "samples": int(self.trajectory.t.size),
            },
        }


def _why_no_equilibrium(model: SymbolicModel, joints, forces, search: EquilibriumSearch) -> str:
    """Name the joints whose forces do not balance at the closest state the search found,
    and those that cannot balance anywhere (no q-dependence in ``g − Q``)."""
    parts = []
    closest = search.closest
    if closest is not None:
        rest = {s: 0 for s in model.qd}
        for a, j in enumerate(joints):
            value = float(closest.forces[a])
            if abs(value) <= search.tolerance:
                continue
            balance = sp.simplify(model.g[j] - forces[j].subs(rest))
            name, unit = model.robot.joints[j].name, model.robot.joints[j].force_unit
            if not any(s in balance.free_symbols for s in model.q):
                parts.append(f"{name}: g − Q = {float(balance):.6g} {unit} whatever the position")
            else:
                parts.append(f"{name}: g − Q = {value:.6g} {unit} at the closest state found")
    if not parts:
        return search.message
    return (
        f"no equilibrium — {'; '.join(parts)} (minimizing the potential from "
        f"{search.starts} starts)"
    )


def analyse(
    robot: Robot,
    *,
    forces: Sequence[float] | None = None,
    kp: Any = None,
    kd: Any = None,
    reference: Sequence[float] | None = None,
    gravity_compensation: bool = True,
    q0: Sequence[float] | None = None,
    qd0: Sequence[float] | None = None,
    order: int = 5,
    t_end: float = 10.0,
    samples: int = 1001,
    taylor_degree: int = 30,
    near_resonance: float = 1e-3,
    about: Sequence[float] | None = None,
    model: SymbolicModel | None = None,
    compiled: CompiledModel | None = None,
    log: Callable[[str], None] | None = None,
) -> RobotAnalysis:
    """Apply the method of polynomial transformations to ``robot``, group by group.

    Parameters
    ----------
    robot
        A numeric robot description.
    forces
        Constant generalized forces (N·m | N), default 0.
    kp, kd
        PD position control gains per joint (N·m/rad | N/m; N·m·s/rad | N·s/m), scalar or
        n values; with ``kp`` the forces gain ``Kp (q_ref − q) − Kd q̇`` and, with
        ``gravity_compensation``, ``+ g(q)``.
    reference
        The PD set point q_ref (rad | m), default 0.
    q0, qd0
        Initial state (default: rest at 0; with PD or ``about``, 0.1 rad | m off the
        equilibrium expanded about, which is the set point when gravity is compensated).
    order
        Truncation degree N of the polynomial transformations.
    t_end, samples
        The comparison with integration runs over ``0..t_end`` s.
    taylor_degree
        Degree of the Taylor series in t used where the method does not apply.
    about
        The equilibrium q* to expand about (n values, rad | m). Default: the search of
        :meth:`~robomodel.analytic.equilibrium.StaticBalance.search`, per group: the
        potential minimized from q = 0, the set point and spread starts, and the stable
        root closest to the set point (0 without PD) chosen.

    Returns
    -------
    RobotAnalysis
        Each group's ``equilibrium`` says where it expands and how that was found.

    Raises
    ------
    ValueError
        ``about`` is not an equilibrium (the residual force is named, N·m | N), or the
        order is too high for a group.
    """
    say = log or (lambda _m: None)
    n = robot.dof
    model = model or SymbolicModel(robot)  # the automatic, exact choice of form
    groups_of_joints = coupled_groups(model)
    _check_series_cost(groups_of_joints, order)
    ref = np.zeros(n) if reference is None else np.asarray(reference, float).reshape(n)
    tau = force_expressions(
        model, forces, kp=kp, kd=kd, reference=ref, gravity_compensation=gravity_compensation
    )
    compiled = compiled or compile_model(robot)
    balance = StaticBalance(
        compiled,
        forces,
        kp=None if kp is None else _gains(kp, n, "kp"),
        reference=ref,
        gravity_compensation=gravity_compensation,
    )
    searches: list[EquilibriumSearch] = []
    for joints in groups_of_joints:
        found = balance.search(joints) if about is None else balance.given(about, joints)
        say(f"group {', '.join(found.names)}: {found.message}")
        searches.append(found)
    if q0 is None:
        q0 = _default_q0(
            ref, groups_of_joints, searches, offset=kp is not None or about is not None
        )
    q0 = np.asarray(q0, dtype=float).reshape(n)
    qd0 = np.zeros(n) if qd0 is None else np.asarray(qd0, dtype=float).reshape(n)
    say(f"integrating the full model for the comparison (0..{t_end:g} s)")
    t_eval = np.linspace(0.0, t_end, samples)
    traj = simulate(
        compiled,
        tau,
        (0.0, t_end),
        q0,
        qd0,
        t_eval=t_eval,
        rtol=1e-12,
        atol=1e-12,
        limits=False,
        progress=False,
    )
    reductions = _reductions(model, forces, q0, qd0) if kp is None else []
    run = _GroupRun(
        robot, model, compiled, tau, q0, qd0, traj, t_end, order, taylor_degree, near_resonance, say
    )
    groups = [
        _analyse_group(run, joints, found)
        for joints, found in zip(groups_of_joints, searches, strict=True)
    ]
    controller = _controller(kp, kd, ref, gravity_compensation, n)
    given = None if about is None else np.asarray(about, dtype=float).ravel()
    return RobotAnalysis(robot, groups, tau, q0, qd0, order, traj, reductions, controller, given)


def _check_series_cost(groups_of_joints, order: int) -> None:
    """Refuse an order whose series products would be too large for a group."""
    for joints in groups_of_joints:
        cost = series_cost(2 * len(joints), order)
        if cost > MAX_SERIES_PAIRS:
            raise AnalysisError(
                f"{order} is too high for a group of {len(joints)} coupled joints: one "
                f"series product would take {cost:.3g} coefficient pairs (at most "
                f"{MAX_SERIES_PAIRS:.0e}); lower it",
                argument="order",
            )


def _default_q0(ref: np.ndarray, groups_of_joints, searches, offset: bool) -> np.ndarray:
    """The default initial positions: with ``offset`` (PD or a given equilibrium) 0.1 rad | m
    off the equilibria found; else rest at the set point, unless a group hangs elsewhere
    (a stable equilibrium away from 0): then 0.1 rad | m off that."""
    q0 = ref.copy()
    if offset:
        for joints, found in zip(groups_of_joints, searches, strict=True):
            if found.chosen is not None:
                q0[list(joints)] = found.chosen.q
        return q0 + 0.1
    for joints, found in zip(groups_of_joints, searches, strict=True):
        eq = found.chosen
        if eq is not None and eq.kind == "stable" and np.max(np.abs(eq.q)) > 1e-9:
            q0[list(joints)] = np.asarray(eq.q) + 0.1
    return q0


def _reductions(model: SymbolicModel, forces, q0: np.ndarray, qd0: np.ndarray) -> list[str]:
    """The exact reductions (closed forms, first integrals) of a Fourier-simplified model
    without a controller; none where they cannot be found."""
    if model.simplify != "fourier":
        return []
    n = len(q0)
    try:
        return [
            sp.sstr(eq)
            for eq in closed_forms(model, list(np.zeros(n) if forces is None else forces), q0, qd0)
        ]
    except (ValueError, TypeError, NotImplementedError):
        return []


def _controller(kp, kd, ref: np.ndarray, gravity_compensation: bool, n: int) -> dict:
    """The PD controller as the analysis reports it (empty without one)."""
    if kp is None:
        return {}
    return {
        "type": "pd",
        "kp": _gains(kp, n, "kp").tolist(),
        "kd": _gains(kd, n, "kd").tolist(),
        "reference": ref.tolist(),
        "gravity_compensation": gravity_compensation,
    }


class _GroupRun(NamedTuple):
    """What the analysis of every group shares: the model, the forces, the initial state,
    the integrated reference and the options."""

    robot: Robot
    model: SymbolicModel
    compiled: CompiledModel
    tau: list
    q0: np.ndarray
    qd0: np.ndarray
    traj: Any  # the integration compared with
    t_end: float
    order: int
    taylor_degree: int
    near_resonance: float
    say: Callable[[str], None]


def _analyse_group(run: _GroupRun, joints, found: EquilibriumSearch) -> GroupAnalysis:
    """One group of coupled joints: its normal form and solution where the method applies,
    else a Taylor series in t, compared with the integration."""
    n = len(run.q0)
    names = tuple(run.robot.joints[j].name for j in joints)
    run.say(f"group {', '.join(names)}: normal form to degree {run.order}")
    rs = robot_system(run.model, joints, run.tau, fixed=run.q0)
    idx = list(joints) + [n + j for j in joints]
    x0 = np.concatenate([run.q0, run.qd0])[idx]
    ref_states = np.concatenate([run.traj.q, run.traj.qd], axis=1)[:, idx]
    ga = GroupAnalysis(tuple(joints), names, True, equilibrium=found.summary())
    try:
        if found.chosen is None:
            raise NotApplicable(
                _why_no_equilibrium(run.model, joints, run.tau, found),
                {"equilibrium_search": found.summary()},
            )
        nf = normal_form(
            rs.system,
            run.order,
            point=np.concatenate([found.chosen.q, np.zeros(len(joints))]),
            near_resonance=run.near_resonance,
        )
        _solve_normal_form(ga, nf, x0)
    except NotApplicable as exc:
        ga.applicable = False
        ga.reason = exc.reason
        ga.details = exc.details
    if ga.solution is None:
        run.say(f"group {', '.join(names)}: Taylor series in t to degree {run.taylor_degree}")
        ga.taylor = taylor_in_time(rs.system.rhs, x0, run.taylor_degree, names=rs.system.names)
    t = run.traj.t
    approx = ga.approximation(t)
    if approx is not None:
        ga.comparison = _compare(t, approx, ref_states, rs.system.names, ga.taylor)
    if ga.taylor is not None:
        ga.comparison |= _taylor_validity(
            run.compiled, run.tau, run.q0, run.qd0, ga.taylor, idx, run.t_end
        )
    return ga


def _solve_normal_form(ga: GroupAnalysis, nf, x0: np.ndarray) -> None:
    """Keep the group's normal form ``nf``, its linear frequencies, its solution from ``x0``
    (where it has a closed form) and, for a conservative nonlinear one, its backbone curves."""
    ga.normal_form = nf
    lam = nf.eigenvalues
    ga.linear_frequencies = sorted(
        {round(float(abs(v.imag)), 12) for v in lam if abs(v.imag) > 1e-12}
    )
    try:
        ga.solution = nf.solve(x0)
    except NotApplicable as exc:
        ga.applicable = False
        ga.reason = "the normal form exists but has no closed-form solution: " + exc.reason
        ga.details = exc.details
    st = nf.structure()
    if st["conservative"] and not st["linear"]:
        modes = [i for i in st["pairs"] if lam[i].imag > 0]
        for i in modes:
            if ga.solution is not None:
                inv0 = float(abs(ga.solution.z0[i]) ** 2)
                grid = np.linspace(0, 1.5 * max(inv0, 1e-12), 7)[1:]
                for row in nf.backbone(i, grid):
                    row["mode"] = int(i)
                    ga.backbone.append(row)


def _taylor_validity(compiled, tau, q0, qd0, taylor: TimeSeries, idx, t_end) -> dict[str, Any]:
    """How long the Taylor series stays within 1e-6 and 1e-3 of integration, on a grid
    fine enough to resolve its radius (2001 points over three radii, at most ``t_end``)."""
    radius = taylor.radius()["overall"]
    span = t_end if not math.isfinite(radius) else min(t_end, 3 * radius)
    t = np.linspace(0.0, span, 2001)
    ref = simulate(
        compiled,
        tau,
        (0.0, span),
        q0,
        qd0,
        t_eval=t,
        rtol=1e-12,
        atol=1e-12,
        limits=False,
        progress=False,
    )
    states = np.concatenate([ref.q, ref.qd], axis=1)[:, idx]
    return {
        f"valid_until_{tol}": taylor.valid_until(t, states, float(tol)) for tol in ("1e-6", "1e-3")
    }


def _compare(t, approx, reference, names, taylor: TimeSeries | None) -> dict[str, Any]:
    err = np.abs(approx - reference)
    rows = []
    for tc in COMPARISON_TIMES:
        if tc > t[-1] + 1e-12:
            continue
        i = int(np.argmin(np.abs(t - tc)))
        rows.append(
            {
                "t": float(t[i]),
                "approximation": approx[i].tolist(),
                "integration": reference[i].tolist(),
            }
        )
    out: dict[str, Any] = {
        "states": list(names),
        "max_abs_error": err.max(axis=0).tolist(),
        "table": rows,
    }
    return out
