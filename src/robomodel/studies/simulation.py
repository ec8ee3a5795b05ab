"""Simulate a robot under given generalized forces: q(t), q̇(t), q̈(t), the gripper's path and
the energy balance.

:func:`simulate` integrates ``M(q) q̈ + C(q, q̇) q̇ + g(q) = Q`` from ``(q0, q̇0)``. The forces
``Q`` may be constants, expressions of ``t`` and the state (``"6000*sin(t)"``, parsed safely
and compiled), a Python callable ``Q(t, q, qd)`` or a controller object with a
``force(t, q, qd)`` method. The default integrator is DOP853 (the 8th-order Dormand–Prince
pair of scipy, run in C inside the compiled model, with its 7th-order dense output at the
requested times); ``dt=...`` switches to classical RK4 with a fixed step and the forces held
over each step, as a controller sampled at ``1/dt`` would apply them.

Along with the state the integrator carries the drives' work ``W = ∫ q̇·Q dt``, so that the
energy balance ``W - (E(t) - E(0))`` (zero for the exact solution) measures the quality of
every run.

Guardrails: the run stops, keeping everything up to that point, when the state becomes
non-finite, M stops being positive definite, or a joint leaves the limits of the robot file
(``lower``/``upper`` position, ``velocity``, ``force``).

Examples
--------
>>> from robomodel.description.robot_file import load_robot
>>> traj = simulate(load_robot("mp5"), [6000, 1000, 700, 900, 0.01], 1.0, samples=11)
>>> round(float(traj.q[-1, 2]), 6)  # the lift: q3 = 0.095 t² (the paper's closed form), m
0.095
>>> traj.status
'completed'
"""

from __future__ import annotations

import math
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol, runtime_checkable

import numpy as np
import sympy as sp

from robomodel.compiled import kernel_cache as build
from robomodel.compiled.model import CompiledModel, compile_model
from robomodel.description.expressions import ExpressionError, parse_expression
from robomodel.description.robot import Robot

__all__ = [
    "Controller",
    "Forces",
    "SimulationError",
    "Trajectory",
    "forces_from",
    "simulate",
    "TIME",
]

TIME = sp.Symbol("t", real=True)
_STATUS = {
    0: "completed",
    1: "lower limit",
    2: "upper limit",
    3: "velocity limit",
    4: "force limit",
    5: "non-finite state",
    6: "singular mass matrix",
    7: "step size too small",
    8: "force error",
    9: "interrupted",
    10: "progress error",
}


class SimulationError(ValueError):
    """Bad simulation input (a wrong vector length, an unparsable force, a bad option)."""


@runtime_checkable
class Controller(Protocol):
    """Anything with ``force(t, q, qd) -> Q`` (shape (n,), N·m or N)."""

    def force(self, t: float, q: np.ndarray, qd: np.ndarray) -> np.ndarray: ...


@dataclass(frozen=True)
class Forces:
    """Generalized forces in a form the integrator runs: ``kind`` is ``"constant"``
    (``value`` an array), ``"expression"`` (``value`` sympy expressions of t, q, q̇) or
    ``"callable"`` (``value(t, q, qd)``). ``text`` is how they read in reports."""

    kind: str
    value: Any
    text: tuple[str, ...]


def forces_from(spec: Any, robot: Robot) -> Forces:
    """Interpret ``spec`` as generalized forces for ``robot`` (see :func:`simulate`).

    Raises
    ------
    SimulationError
        A wrong number of entries, or an entry that is neither a number nor a valid
        expression of ``t``, the joint variables and their velocities.
    """
    n = robot.dof
    if isinstance(spec, Forces):
        return spec
    if isinstance(spec, Controller):
        return Forces("callable", spec.force, (f"{type(spec).__name__} controller",))
    if callable(spec):
        return Forces("callable", spec, (getattr(spec, "__name__", "function"),))
    if isinstance(spec, str):
        spec = [p.strip() for p in spec.split(",")]
    try:
        items = list(spec)
    except TypeError:
        raise SimulationError(
            f"forces: expected {n} numbers or expressions, a function or a controller, "
            f"got {type(spec).__name__}"
        ) from None
    if len(items) != n:
        raise SimulationError(f"forces: expected {n} values (one per joint), got {len(items)}")
    names = {str(s): s for s in robot.q} | {str(s): s for s in robot.qd} | {"t": TIME}
    exprs = []
    for k, item in enumerate(items, start=1):
        try:
            if isinstance(item, np.generic):
                item = item.item()
            if isinstance(item, sp.Basic):
                e = sp.sympify(item)
                unknown = sorted(str(x) for x in e.free_symbols - set(names.values()))
                if unknown:
                    raise ExpressionError(f"unknown symbols {', '.join(unknown)} in {e}")
            else:
                e = parse_expression(item, names)
        except ExpressionError as exc:
            raise SimulationError(f"forces: Q{k}: {exc}") from None
        exprs.append(e)
    text = tuple(str(e) for e in exprs)
    if all(e.is_number for e in exprs):
        values = np.array([float(e) for e in exprs])
        if not np.all(np.isfinite(values)):
            raise SimulationError("forces: values must be finite")
        return Forces("constant", values, tuple(f"{v:g}" for v in values))
    return Forces("expression", tuple(exprs), text)


@dataclass
class Trajectory:
    """A simulated motion, sampled at ``t``.

    Attributes
    ----------
    robot : Robot
    t : ndarray, shape (m,)
        s.
    q, qd, qdd : ndarray, shape (m, n)
        Joint positions (rad | m), velocities (rad/s | m/s), accelerations (rad/s² | m/s²).
    Q : ndarray, shape (m, n)
        Generalized forces applied (N·m | N).
    tool : ndarray, shape (m, 3)
        The gripper point in ``O_0``, m.
    T, P, work : ndarray, shape (m,)
        Kinetic and potential energy and the drives' work ``∫ q̇·Q dt`` since t0, J.
    status : str
        ``"completed"``, or why the run stopped (``"velocity limit"``, ...).
    message : str
        A sentence for people: what happened, to which joint, when.
    settings : dict
        Integrator, tolerances, forces as given.
    stats : dict
        Steps, rejected steps, right-hand-side evaluations, wall time (s).
    reference : ndarray, shape (m, n), optional
        The reference ``q_d(t)`` a controller followed (set by whoever ran it), so that
        :attr:`tracking_error` is part of the result.
    """

    robot: Robot
    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    Q: np.ndarray
    tool: np.ndarray
    T: np.ndarray
    P: np.ndarray
    work: np.ndarray
    status: str
    message: str
    settings: dict = field(default_factory=dict)
    stats: dict = field(default_factory=dict)
    reference: np.ndarray | None = None

    @property
    def completed(self) -> bool:
        return self.status == "completed"

    @property
    def tracking_error(self) -> np.ndarray | None:
        """``q_d - q`` (m, n) where a controller's reference ``q_d`` was attached, else None."""
        return None if self.reference is None else self.reference - self.q

    @property
    def energy(self) -> np.ndarray:
        """Total mechanical energy ``T + P``, J."""
        return self.T + self.P

    @property
    def energy_residual(self) -> np.ndarray:
        """``W(t) - (E(t) - E(t0))``, J: zero for the exact solution."""
        e = self.energy
        return self.work - (e - e[0])

    @property
    def energy_scale(self) -> float:
        """The size of the energies involved, J (for a relative residual)."""
        e = self.energy
        return float(
            max(np.max(np.abs(e - e[0])), np.max(np.abs(self.work)), np.max(np.abs(e)), 1e-300)
        )

    @property
    def relative_energy_residual(self) -> float:
        """``max |residual| / energy scale`` over the run."""
        return float(np.max(np.abs(self.energy_residual)) / self.energy_scale)

    def columns(self) -> dict[str, np.ndarray]:
        """The CSV columns ``t, q1..qn, qd1..qdn, qdd1..qddn, Q1..Qn, x, y, z``."""
        n = self.robot.dof
        cols = {"t": self.t}
        for name, data in (("q", self.q), ("qd", self.qd), ("qdd", self.qdd), ("Q", self.Q)):
            for i in range(n):
                cols[f"{name}{i + 1}"] = data[:, i]
        for i, axis in enumerate("xyz"):
            cols[axis] = self.tool[:, i]
        return cols

    def units(self) -> dict[str, str]:
        """The SI unit of every CSV column."""
        out = {"t": "s"}
        for i, j in enumerate(self.robot.joints, start=1):
            lin = j.kind == "prismatic"
            out[f"q{i}"] = "m" if lin else "rad"
            out[f"qd{i}"] = "m/s" if lin else "rad/s"
            out[f"qdd{i}"] = "m/s^2" if lin else "rad/s^2"
            out[f"Q{i}"] = "N" if lin else "N*m"
        out.update({"x": "m", "y": "m", "z": "m"})
        return out

    def csv(self) -> str:
        """The trajectory as CSV text (header row, then one row per sample; full precision)."""
        cols = self.columns()
        data = np.column_stack(list(cols.values()))
        lines = [",".join(cols)]
        lines += [",".join(repr(float(v)) for v in row) for row in data]
        return "\n".join(lines) + "\n"

    def energy_csv(self) -> str:
        """``t, T, P, E, W, residual`` as CSV text (J)."""
        data = np.column_stack(
            [self.t, self.T, self.P, self.energy, self.work, self.energy_residual]
        )
        lines = ["t,T,P,E,W,residual"]
        lines += [",".join(repr(float(v)) for v in row) for row in data]
        return "\n".join(lines) + "\n"

    def summary(self) -> dict:
        """Robot, settings, final state, energy balance and timings, ready for JSON."""
        n = self.robot.dof
        final = {
            "t": float(self.t[-1]),
            "q": self.q[-1].tolist(),
            "qd": self.qd[-1].tolist(),
            "qdd": self.qdd[-1].tolist(),
            "tool": self.tool[-1].tolist(),
        }
        return {
            "robot": self.robot.name,
            "dof": n,
            "joints": [j.name for j in self.robot.joints],
            "status": self.status,
            "message": self.message,
            "settings": self.settings,
            "samples": int(self.t.size),
            "final": final,
            "energy": {
                "T_final": float(self.T[-1]),
                "P_final": float(self.P[-1]),
                "work_final": float(self.work[-1]),
                "residual_max": float(np.max(np.abs(self.energy_residual))),
                "residual_relative": self.relative_energy_residual,
            },
            "stats": self.stats,
            "units": self.units() | {"T": "J", "P": "J", "W": "J"},
        }


def _vector(value, n: int, what: str) -> np.ndarray:
    if value is None:
        return np.zeros(n)
    try:
        v = np.asarray(value, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise SimulationError(f"{what}: expected {n} numbers") from None
    if v.size != n:
        raise SimulationError(f"{what}: expected {n} values (one per joint), got {v.size}")
    if not np.all(np.isfinite(v)):
        raise SimulationError(f"{what}: values must be finite")
    return v


def _limits(robot: Robot, use: bool) -> tuple[np.ndarray, ...]:
    n = robot.dof
    inf = np.full(n, np.inf)
    if not use:
        return -inf, inf.copy(), inf.copy(), inf.copy()

    def get(name: str, default: float) -> np.ndarray:
        vals = [getattr(link.limits, name) for link in robot.links]
        return np.array([default if v is None else v for v in vals], dtype=float)

    return (
        get("lower", -np.inf),
        get("upper", np.inf),
        get("velocity", np.inf),
        get("force", np.inf),
    )


class _Progress:
    """A terminal progress bar over simulated time (quiet when stderr is not a terminal)."""

    def __init__(self, t0: float, t1: float, enabled: bool | None) -> None:
        self.bar = None
        if enabled is None:
            enabled = sys.stderr.isatty()
        if enabled:
            from tqdm import tqdm

            self.bar = tqdm(
                total=t1 - t0,
                unit="s sim",
                desc="simulating",
                leave=False,
                bar_format="{desc}: {percentage:3.0f}%|{bar}| {n:.3g}/{total:.3g} s "
                "[{elapsed}<{remaining}]",
            )
        self.t0 = t0
        self.last = t0

    def __call__(self, t: float) -> None:
        if self.bar is not None:
            self.bar.update(t - self.last)
            self.last = t

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


_force_modules: dict[str, Any] = {}


def _compiled_force(model: CompiledModel, exprs: Sequence[sp.Expr]):
    """A capsule with the C function Q(t, q, q̇) for the integrator (built once, cached)."""
    from robomodel.compiled.codegen import force_source

    text = "\n".join(sp.srepr(e) for e in exprs)
    key = build.content_key("force", str(model.n), text)
    name = f"_robomodel_force_{key}"
    if name not in _force_modules:
        module = build.cached_module(name)
        if module is None:
            source = force_source(exprs, model.symbolic, TIME, name)
            module = build.build_module(name, source, info={"forces": [str(e) for e in exprs]})
        _force_modules[name] = module
    return _force_modules[name].force


def _lambdified_force(robot: Robot, exprs: Sequence[sp.Expr]) -> Callable:
    f = sp.lambdify((TIME, robot.q, robot.qd), list(exprs), modules="math")
    return lambda t, q, qd: np.array(f(t, q, qd), dtype=float)


def simulate(
    robot: Robot | CompiledModel,
    forces: Any,
    t_span: float | tuple[float, float],
    q0: Sequence[float] | None = None,
    qd0: Sequence[float] | None = None,
    *,
    t_eval: Sequence[float] | None = None,
    samples: int = 1001,
    rtol: float = 1e-10,
    atol: float = 1e-12,
    max_step: float = math.inf,
    dt: float | None = None,
    every: int = 1,
    limits: bool = True,
    progress: bool | None = None,
    engine: str = "auto",
) -> Trajectory:
    """Integrate the equations of motion under ``forces``.

    Parameters
    ----------
    robot
        A description (compiled on first use, cached) or a :class:`CompiledModel`.
    forces
        ``n`` numbers (N·m | N); ``n`` expressions in ``t`` (s), the joint variables
        (``q1``...) and velocities (``qd1``...), as strings or sympy; a callable
        ``Q(t, q, qd)``; or a :class:`Controller`.
    t_span
        ``t_end`` or ``(t0, t_end)``, s.
    q0, qd0
        Initial positions and velocities; default zero (rest at the zero configuration).
    t_eval
        Output times (increasing, within ``t_span``); default ``samples`` equally spaced.
    rtol, atol
        Error tolerances of the adaptive integrator (per state component).
    max_step
        Largest step of the adaptive integrator, s.
    dt
        Fixed-step RK4 with this step (s) instead of DOP853; forces are held over each step
        (zero-order hold). Samples are every ``every`` steps.
    limits
        Stop at the joint limits of the robot file.
    progress
        Show a progress bar; default: when stderr is a terminal.
    engine : {"auto", "c", "python"}
        ``"python"`` integrates with ``scipy.integrate.DOP853`` (same method, no compiled
        integrator); ``"auto"`` uses the compiled one when the model has it.

    Returns
    -------
    Trajectory
        Also when a guardrail stopped the run: check ``status``.

    Raises
    ------
    SimulationError
        Bad input: a vector of the wrong length, an unparsable force, a bad option.
    """
    model = robot if isinstance(robot, CompiledModel) else compile_model(robot)
    r = model.robot
    n = r.dof
    if isinstance(t_span, int | float):
        t0, t1 = 0.0, float(t_span)
    else:
        try:
            t0, t1 = (float(x) for x in t_span)
        except (TypeError, ValueError):
            raise SimulationError("t_span: expected t_end or (t0, t_end) in seconds") from None
    if not (math.isfinite(t0) and math.isfinite(t1)) or t1 <= t0:
        raise SimulationError(f"t_span: the end time must be after the start ({t0} s), got {t1}")
    for name, v in (("rtol", rtol), ("atol", atol)):
        if not (v > 0 and math.isfinite(v)):
            raise SimulationError(f"{name}: must be a positive number, got {v}")
    if not max_step > 0:
        raise SimulationError(f"max_step: must be positive, got {max_step}")
    if dt is not None and not (dt > 0 and math.isfinite(dt)):
        raise SimulationError(f"dt: must be a positive step in seconds, got {dt}")
    if every < 1:
        raise SimulationError(f"every: must be 1 or more, got {every}")
    if engine not in ("auto", "c", "python"):
        raise SimulationError(f"engine: must be 'auto', 'c' or 'python', not {engine!r}")
    q0v, qd0v = _vector(q0, n, "q0"), _vector(qd0, n, "qd0")
    spec = forces_from(forces, r)
    if t_eval is None:
        if samples < 2:
            raise SimulationError(f"samples: need at least 2, got {samples}")
        times = np.linspace(t0, t1, samples)
    else:
        times = np.asarray(t_eval, dtype=float).reshape(-1)
        if times.size == 0 or np.any(np.diff(times) <= 0) or times[0] < t0 or times[-1] > t1:
            raise SimulationError("t_eval: times must increase and lie within t_span")
        if times[0] > t0:
            times = np.concatenate([[t0], times])
    lower, upper, velocity, force_limit = _limits(r, limits)
    y0 = np.concatenate([q0v, qd0v, [0.0]])
    use_c = model.integrator is not None and engine != "python"
    if engine == "c" and not use_c:
        raise SimulationError("engine: 'c' needs a compiled model (no C compiler was found)")
    settings = {
        "integrator": f"RK4, fixed step {dt} s, forces held over each step" if dt else "DOP853",
        "rtol": None if dt else rtol,
        "atol": None if dt else atol,
        "dt": dt,
        "t_span": [t0, t1],
        "q0": q0v.tolist(),
        "qd0": qd0v.tolist(),
        "forces": list(spec.text),
        "limits": limits,
        "engine": "c" if use_c else "python",
    }
    bar = _Progress(t0, t1, progress)
    start = time.perf_counter()
    try:
        if use_c:
            if spec.kind == "constant":
                kind, fobj = 0, spec.value
            elif spec.kind == "expression":
                try:
                    kind, fobj = 1, _compiled_force(model, spec.value)
                except build.BuildError:
                    kind, fobj = 2, _lambdified_force(r, spec.value)
            else:
                kind, fobj = 2, spec.value
            raw = model.integrator(
                y0=y0, t_eval=times, t_end=t1, rtol=rtol, atol=atol, max_step=max_step,
                first_step=0.0, dt=dt or 0.0, every=every, force=fobj, force_kind=kind,
                lower=lower, upper=upper, velocity=velocity, force_limit=force_limit,
                progress=bar if bar.bar is not None else None, progress_steps=64,
            )  # fmt: skip
        else:
            fn = (
                _lambdified_force(r, spec.value)
                if spec.kind == "expression"
                else (lambda t, q, qd, v=spec.value: v)
                if spec.kind == "constant"
                else spec.value
            )
            raw = _integrate_python(
                model, fn, y0, times, t1, rtol, atol, max_step, dt, every,
                (lower, upper, velocity, force_limit), bar,
            )  # fmt: skip
    finally:
        bar.close()
    wall = time.perf_counter() - start
    return _trajectory(model, raw, settings, wall)


def _trajectory(model: CompiledModel, raw: dict, settings: dict, wall: float) -> Trajectory:
    r, n = model.robot, model.n
    y = np.asarray(raw["y"]).reshape(-1, 2 * n + 1)
    q, qd, work = y[:, :n], y[:, n : 2 * n], y[:, 2 * n]
    energy = model.energy(q, qd) if len(q) else np.zeros((0, 2))
    status = _STATUS[raw["status"]]
    message = _message(r, raw, status)
    stats = {
        "steps": int(raw["steps"]),
        "rejected_steps": int(raw["rejected"]),
        "rhs_evaluations": int(raw["nfev"]),
        "wall_seconds": wall,
        "t_stop": float(raw["t_stop"]),
    }
    return Trajectory(
        robot=r,
        t=np.asarray(raw["t"]).reshape(-1),
        q=q,
        qd=qd,
        qdd=np.asarray(raw["qdd"]).reshape(-1, n),
        Q=np.asarray(raw["Q"]).reshape(-1, n),
        tool=model.tool(q) if len(q) else np.zeros((0, 3)),
        T=energy[:, 0],
        P=energy[:, 1],
        work=work,
        status=status,
        message=message,
        settings=settings,
        stats=stats,
    )


def _message(robot: Robot, raw: dict, status: str) -> str:
    t = raw["t_stop"]
    j = raw["joint"]
    joint = robot.joints[j] if 0 <= j < robot.dof else None
    name = joint.name if joint else "the state"
    unit = joint.unit if joint else ""
    value, bound = raw["value"], raw["bound"]
    if status == "completed":
        return f"completed at t = {t:.6g} s"
    if status in ("lower limit", "upper limit"):
        side = "below its lower" if status == "lower limit" else "above its upper"
        return (f"stopped at t = {t:.6g} s: {name} = {value:.6g} {unit} went {side} limit "
                f"{bound:.6g} {unit}")  # fmt: skip
    if status == "velocity limit":
        return (f"stopped at t = {t:.6g} s: the speed of {name}, {abs(value):.6g} {unit}/s, "
                f"exceeds its velocity limit {bound:.6g} {unit}/s")  # fmt: skip
    if status == "force limit":
        fu = joint.force_unit if joint else ""
        return (f"stopped at t = {t:.6g} s: the drive of {name} would need {abs(value):.6g} "
                f"{fu}, beyond its force limit {bound:.6g} {fu}")  # fmt: skip
    if status == "non-finite state":
        return f"stopped at t = {t:.6g} s: the state of {name} became non-finite ({value})"
    if status == "singular mass matrix":
        return f"stopped at t = {t:.6g} s: the mass matrix is no longer positive definite"
    if status == "step size too small":
        return (f"stopped at t = {t:.6g} s: the step size fell below the floating-point "
                "resolution (a singularity or a discontinuous force?)")  # fmt: skip
    if status == "force error":
        return f"stopped at t = {t:.6g} s: the forces could not be evaluated: {raw['message']}"
    if status == "interrupted":
        return f"interrupted at t = {t:.6g} s"
    return f"stopped at t = {t:.6g} s: {status}"


def _integrate_python(model, force, y0, times, t_end, rtol, atol, max_step, dt, every,
                      limits, bar) -> dict:  # fmt: skip
    """The integrator of the compiled model, with scipy's DOP853 and Python callbacks."""
    from scipy.integrate import DOP853

    n = model.n
    lower, upper, velocity, force_limit = limits
    calls = {"nfev": 0}
    out_t, out_y, out_q, out_a = [], [], [], []
    info = {"joint": -1, "value": 0.0, "bound": 0.0, "message": ""}

    def evaluate(t, y):
        q, qd = y[:n], y[n : 2 * n]
        try:
            tau = np.asarray(force(t, q.copy(), qd.copy()), dtype=float).reshape(-1)
            if tau.size != n:
                raise ValueError(f"the force function returned {tau.size} values, expected {n}")
        except Exception as exc:  # a user's function: report, do not crash
            raise _ForceFailure(f"{type(exc).__name__}: {exc}") from exc
        if not np.all(np.isfinite(tau)):
            k = int(np.argmin(np.isfinite(tau)))
            raise _ForceFailure(f"Q{k + 1} = {tau[k]} at t = {t:.9g} s")
        try:
            qdd = model.forward_dynamics(q, qd, tau)
        except ValueError:
            raise _Singular() from None
        return tau, qdd

    def rhs(t, y):
        calls["nfev"] += 1
        tau, qdd = evaluate(t, y)
        return np.concatenate([y[n : 2 * n], qdd, [y[n : 2 * n] @ tau]])

    def record(t, y):
        tau, qdd = evaluate(t, y)
        out_t.append(t)
        out_y.append(np.array(y))
        out_q.append(tau)
        out_a.append(qdd)
        return tau

    def check(y, tau) -> int:
        if not np.all(np.isfinite(y)):
            info["joint"] = int(np.argmin(np.isfinite(y[: 2 * n]))) % n
            info["value"] = float("nan")
            return 5
        q, qd = y[:n], y[n : 2 * n]
        for i in range(n):
            for code, bad, value, bound in (
                (1, q[i] < lower[i], q[i], lower[i]),
                (2, q[i] > upper[i], q[i], upper[i]),
                (3, abs(qd[i]) > velocity[i], qd[i], velocity[i]),
                (4, abs(tau[i]) > force_limit[i], tau[i], force_limit[i]),
            ):
                if bad:
                    info.update(joint=i, value=float(value), bound=float(bound))
                    return code
        return 0

    t, y = float(times[0]), np.array(y0, dtype=float)
    steps = 0
    status = 0
    try:
        tau = record(t, y)
        status = check(y, tau)
        if status == 0 and dt:
            total = math.ceil((t_end - t) / dt - 1e-9)
            t_start = t
            for k in range(1, total + 1):
                tn = t_end if k == total else t_start + k * dt
                h = tn - t
                held = tau

                def f(s, z, held=held):
                    calls["nfev"] += 1
                    qdd = model.forward_dynamics(z[:n], z[n : 2 * n], held)
                    return np.concatenate([z[n : 2 * n], qdd, [z[n : 2 * n] @ held]])

                k1 = f(t, y)
                k2 = f(t + h / 2, y + h / 2 * k1)
                k3 = f(t + h / 2, y + h / 2 * k2)
                k4 = f(tn, y + h * k3)
                y = y + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
                t = tn
                steps += 1
                tau, _ = evaluate(t, y)
                status = check(y, tau)
                if every <= 1 or k % every == 0 or k == total or status:
                    record(t, y)
                if status:
                    break
                bar(t)
        elif status == 0:
            solver = DOP853(rhs, t, y, t_end, rtol=rtol, atol=atol, max_step=max_step)
            nxt = 1
            while solver.status == "running":
                try:
                    message = solver.step()
                except (_ForceFailure, _Singular):
                    # As the compiled integrator: shrink the step to close in on the failure.
                    solver.h_abs *= 0.2
                    if solver.h_abs < 10 * np.spacing(solver.t):
                        raise
                    continue
                if solver.status == "failed":
                    status = 7 if "step size" in str(message) else 5
                    break
                steps += 1
                t_old, t_new, y_new = solver.t_old, solver.t, solver.y
                tau, _ = evaluate(t_new, y_new)
                status = check(y_new, tau)
                t_last, dense = t_new, None
                if status:
                    dense = solver.dense_output()
                    t_last, t_new = _first_violation(
                        lambda s, d=dense: check(d(s), evaluate(s, d(s))[0]) != 0, t_old, t_new
                    )
                    y_new = dense(t_new)
                    status = check(y_new, evaluate(t_new, y_new)[0]) or status
                while nxt < len(times) and times[nxt] <= t_last:
                    if times[nxt] == solver.t:
                        yi = solver.y
                    else:
                        dense = dense or solver.dense_output()
                        yi = dense(times[nxt])
                    record(float(times[nxt]), yi)
                    nxt += 1
                t, y = t_new, y_new
                if status:
                    if out_t[-1] != t:
                        record(t, y)
                    break
                bar(t)
    except _ForceFailure as exc:
        status, info["message"] = 8, str(exc)
    except _Singular:
        status = 6
    except KeyboardInterrupt:
        status = 9
    return {
        "t": np.array(out_t),
        "y": np.array(out_y).reshape(-1, 2 * n + 1),
        "Q": np.array(out_q).reshape(-1, n),
        "qdd": np.array(out_a).reshape(-1, n),
        "status": status,
        "t_stop": t,
        "steps": steps,
        "rejected": 0,  # scipy's solver does not count its rejected steps
        "nfev": calls["nfev"],
        **info,
    }


def _first_violation(bad: Callable[[float], bool], t0: float, t1: float) -> tuple[float, float]:
    """``(last good, first bad)`` instants of a step, by a scan and bisection (as in C)."""
    lo, hi = t0, t1
    for k in range(1, 33):
        s = t0 + (t1 - t0) * k / 32
        if bad(s):
            hi = s
            break
        lo = s
    for _ in range(60):
        if (hi - lo) <= 1e-15 * (1 + abs(t0)):
            break
        mid = (lo + hi) / 2
        lo, hi = (lo, mid) if bad(mid) else (mid, hi)
    return lo, hi


class _ForceFailure(Exception):
    pass


class _Singular(Exception):
    pass
