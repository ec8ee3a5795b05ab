"""Simulate a robot under given generalized forces: q(t), q̇(t), q̈(t), the gripper's path and
the energy balance.

:func:`simulate` integrates ``M(q) q̈ + C(q, q̇) q̇ + g(q) + F(q̇) = Q`` from ``(q0, q̇0)``
(``F`` the joints' friction, the rotors' inertia in M). The forces
``Q`` may be constants, expressions of ``t`` and the state (``"6000*sin(t)"``, parsed safely
and compiled), a Python callable ``Q(t, q, qd)`` or a controller object with a
``force(t, q, qd)`` method (:mod:`robomodel.studies.forces`). The default integrator is
DOP853 (the 8th-order Dormand–Prince pair of scipy, run in C inside the compiled model, with
its 7th-order dense output at the requested times); ``dt=...`` switches to classical RK4
with a fixed step and the forces held over each step, as a controller sampled at ``1/dt``
would apply them. Without a compiled integrator the same algorithm runs in Python
(:mod:`robomodel.studies.python_engine`). ``method="radau"`` takes the implicit Radau IIA
of order 5 (scipy's, in the Python engine) with the exact Jacobian of the state derivative
(:mod:`robomodel.studies.state_jacobian`): for stiff motions, a high-gain controller whose
fast error dynamics hold an explicit method's steps at its stability limit.

Along with the state the integrator carries the drives' work ``W = ∫ q̇·Q dt`` and, for a
robot with joint friction, the work of friction ``W_f = ∫ q̇·F(q̇) dt``, so that the energy
balance ``W - W_f - (E(t) - E(0))`` (zero for the exact solution) measures the quality of
every run (:class:`~robomodel.studies.trajectory.Trajectory`).

Coulomb friction ``coulomb·sign(q̇)`` is discontinuous at rest, and a joint that comes to
rest under a load smaller than its Coulomb friction sticks: its velocity would chatter
about zero, and steps that followed the chatter would crawl. The adaptive integrator
follows the stick and slip instead (Filippov's solution): a slipping joint's friction is
``coulomb·s`` with its direction ``s = ±1`` held over each step, a smooth force; the step
in which a joint's velocity turns against ``s``, or a stuck joint needs more than its
Coulomb friction to stay, is cut at that instant (located on the dense output, as a
limit is), and the joint sticks there (``q̇ = q̈ = 0``, held by the friction
``Q - h - M q̈`` it needs) or slips the way it is pushed (``stats["friction_switches"]``
counts the changes). The fixed step ``dt=...`` evaluates ``sign(q̇)`` as it comes, its
error bounded by the step.

Guardrails: the run stops, keeping everything up to that point, when the state becomes
non-finite (it overflowed: the message says which joint's velocity, acceleration or which
entries of M outgrew double precision), M stops being positive definite, a joint leaves
the limits of the robot file (``lower``/``upper`` position, ``velocity``, ``force``), or
the step budget ``max_steps`` runs out (the message says what the steps were following: a
motion too fast, a stiff one, a joint that sticks); the reason is a
:class:`~robomodel.compiled.integrator.Status`. At most ``max_samples`` samples are kept:
a fine fixed step keeps one every so many steps by itself and says so.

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
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from robomodel.compiled.integrator import ForceKind, Status
from robomodel.compiled.model import CompiledModel, compile_model
from robomodel.description.robot import Robot
from robomodel.studies.forces import (
    SimulationError,
    forces_from,
    lambdified_force,
    saturated,
    with_model_terms,
)
from robomodel.studies.python_engine import integrate_python
from robomodel.studies.run_setup import (
    MAX_FIXED_STEPS,
    check_options,
    default_max_steps,
    integrator_forces,
    integrator_limits,
    run_times,
    step_budget,
)
from robomodel.studies.state_jacobian import integration_method, state_jacobian
from robomodel.studies.stop_reasons import stop_message
from robomodel.studies.trajectory import Trajectory

__all__ = [
    "DEFAULT_MAX_SAMPLES",
    "DEFAULT_MAX_STEPS",
    "DEFAULT_MAX_STEPS_PYTHON",
    "MAX_FIXED_STEPS",
    "simulate",
    "trajectory_from_raw",
]

DEFAULT_MAX_STEPS = 10**6
"""Steps the compiled adaptive integrator may try (accepted and rejected) with forces in C
(constants, expressions) unless told otherwise."""
DEFAULT_MAX_STEPS_PYTHON = 10**5
"""The same with Python in the loop: a force function or controller called back, or the
Python engine."""
DEFAULT_MAX_SAMPLES = 10**6
"""The most samples a run keeps unless told otherwise (each ``2n + 1`` doubles and more)."""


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
    method: str | None = None,
    every: int = 1,
    limits: bool = True,
    progress: bool | None = None,
    engine: str = "auto",
    max_steps: int | None = None,
    max_samples: int = DEFAULT_MAX_SAMPLES,
    saturate: bool = False,
) -> Trajectory:
    """Integrate the equations of motion under ``forces``.

    Parameters
    ----------
    robot
        A description (compiled on first use, cached) or a :class:`CompiledModel`.
    forces
        ``n`` numbers (N·m | N); ``n`` expressions in ``t`` (s), the joint variables
        (``q1``...) and velocities (``qd1``...) and the model's gravity ``g1..gn`` and bias
        ``h1..hn`` at the state, as strings or sympy; a callable ``Q(t, q, qd)``; or a
        :class:`robomodel.studies.forces.Controller`.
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
    method : {"dop853", "radau", "rk4"}, optional
        DOP853 (default), implicit Radau IIA with the exact Jacobian for stiff motions (in
        Python, :mod:`~.state_jacobian`), or RK4 with the step ``dt`` (default with ``dt``).
    limits
        Stop at the joint limits of the robot file.
    saturate
        Clip each drive's force at the robot file's force limit (what a drive that can
        give no more does) instead of stopping the run when a force exceeds it; the
        position and velocity limits still stop it. Without ``limits`` there is no limit
        to clip at. The recorded forces are the clipped ones.
    progress
        Show a progress bar; default: when stderr is a terminal.
    engine : {"auto", "c", "python"}
        ``"python"`` integrates with ``scipy.integrate.DOP853`` (same method, no compiled
        integrator); ``"auto"`` uses the compiled one when the model has it.
    max_steps
        The step budget: the most steps the integrator may try, accepted and rejected; when
        it runs out the run stops with status ``"step budget"``, keeping its history, and
        the message says what the steps were following. Default for DOP853:
        ``DEFAULT_MAX_STEPS`` (10⁶) with forces in C, ``DEFAULT_MAX_STEPS_PYTHON`` (10⁵)
        with a Python force function or controller or the Python engine, per 100 s of span
        (``default_max_steps``). A robot's smooth motion takes 10²–10⁴ steps per simulated
        second at the default tolerances, so this leaves room for long runs, while a run
        that cannot finish (a motion too fast to follow, a stiff one) stops within seconds
        per 100 s in C (1–10 µs a step) and within half a minute with Python in the loop
        (50–300 µs a step). A count, not a wall-clock time, so that a run ends the same
        way on every machine. With ``dt`` the default is the steps the span needs (known in
        advance, refused beyond ``MAX_FIXED_STEPS``).
    max_samples
        The most samples kept. A fixed step that would keep more keeps one sample every
        ``ceil(steps / (max_samples - 1))`` steps instead (``settings["every"]``, and the
        message says so); more output times than this are refused.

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
    t0, t1, times = run_times(t_span, t_eval, samples, dt, max_samples)
    check_options(rtol, atol, max_step, dt, every, max_steps, max_samples)
    method = integration_method(method, dt)  # "dop853", "radau" or "rk4", checked
    use_c = _uses_compiled_integrator(model, engine, method)
    q0v, qd0v = _vector(q0, r.dof, "q0"), _vector(qd0, r.dof, "qd0")
    spec, stops = _forces_and_stops(model, forces, limits, saturate)
    jacobian, note = _radau_jacobian(model, forces, method, limits, saturate)
    kind, fobj = integrator_forces(model, spec) if use_c else (ForceKind.PYTHON, None)
    budget, keep_every, decimated = _budget(kind, (t0, t1), dt, every, max_steps, max_samples)
    # The works W and, with friction, W_f start at zero (carried where the kernels are).
    y0 = np.concatenate([q0v, qd0v, [0.0, 0.0] if model.carries_friction_work else [0.0]])
    run = _IntegratorInputs(
        model=model,
        times=times,
        t_end=t1,
        y0=y0,
        tolerances=(rtol, atol, max_step),
        dt=dt,
        every=keep_every,
        max_steps=budget,
        max_samples=max_samples,
        limits=stops,
        coulomb=_followed_coulomb(r, dt),
        jacobian=jacobian,
    )
    settings = _settings(run, t0, spec, limits, "c" if use_c else "python", decimated)
    settings |= {"saturate": saturate, "method": method, "jacobian": note}
    raw, wall = _integrate(run, (kind, fobj) if use_c else None, spec, t0, progress)
    return trajectory_from_raw(model, raw, settings, wall)


def _budget(kind: ForceKind, span, dt, every: int, max_steps, max_samples: int):
    """:func:`step_budget` with the default budget of an adaptive run: per 100 s of
    ``span``, more where Python is in the loop (a force called back, Radau)."""
    t0, t1 = span
    if max_steps is None and not dt:
        python = kind == ForceKind.PYTHON
        max_steps = default_max_steps(
            DEFAULT_MAX_STEPS_PYTHON if python else DEFAULT_MAX_STEPS, t0, t1
        )
    return step_budget(t0, t1, dt, every, max_steps, max_samples)


def _radau_jacobian(model: CompiledModel, forces: Any, method: str, limits: bool, saturate: bool):
    """Radau's :class:`~robomodel.studies.state_jacobian.StateJacobian` and how its force
    part is had; ``(None, None)`` for the explicit methods. Clipped drives' rows are zero."""
    if method != "radau":
        return None, None
    clip = integrator_limits(model.robot, limits)[3] if saturate else None
    return state_jacobian(model, forces, clip)


def _integrate(run: _IntegratorInputs, compiled, spec, t0: float, progress) -> tuple[dict, float]:
    """Run the integrator, the compiled one with ``compiled = (kind, force)`` or the Python
    one, under a progress bar: the raw result and the wall-clock seconds it took."""
    bar = _Progress(t0, run.t_end, progress)
    start = time.perf_counter()
    try:
        if compiled is not None:
            raw = _integrate_compiled(run, *compiled, bar)
        else:
            raw = _integrate_in_python(run, spec, bar)
    finally:
        bar.close()
    return raw, time.perf_counter() - start


def _forces_and_stops(model: CompiledModel, forces: Any, limits: bool, saturate: bool):
    """The run's forces (the model's terms g1.., h1.. bound to it; clipped at the drives'
    limits where ``saturate``) and the integrator's stops (no force stop where clipped)."""
    r = model.robot
    spec = with_model_terms(forces_from(forces, r), model)
    stops = integrator_limits(r, limits)
    if saturate:  # the drives give at most their limit: clipped, not a stop
        spec = saturated(spec, stops[3])  # without limits, none: nothing is clipped
        stops = (*stops[:3], np.full(r.dof, np.inf))
    return spec, stops


def _settings(
    run: _IntegratorInputs, t0: float, spec, limits: bool, engine: str, decimated: str | None
) -> dict:
    """The run's settings as the trajectory keeps them (``Trajectory.settings``)."""
    n, dt = run.model.n, run.dt
    rtol, atol, _ = run.tolerances
    settings = {
        "integrator": f"RK4, fixed step {dt} s, forces held over each step"
        if dt
        else "Radau IIA (implicit, order 5), the exact Jacobian"
        if run.jacobian is not None
        else "DOP853",
        "rtol": None if dt else rtol,
        "atol": None if dt else atol,
        "dt": dt,
        "t_span": [t0, run.t_end],
        "q0": run.y0[:n].tolist(),
        "qd0": run.y0[n : 2 * n].tolist(),
        "forces": list(spec.text),
        "limits": limits,
        "engine": engine,
        "max_steps": run.max_steps,
        "every": run.every if dt else None,
    }
    if decimated:
        settings["decimated"] = decimated
    return settings


def _uses_compiled_integrator(model: CompiledModel, engine: str, method: str) -> bool:
    """Whether the run takes the compiled integrator (``engine`` checked): DOP853 and RK4
    where the model has one; Radau runs in the Python engine."""
    if engine not in ("auto", "c", "python"):
        raise SimulationError(f"engine: must be 'auto', 'c' or 'python', not {engine!r}")
    if method == "radau":
        if engine == "c":
            raise SimulationError("engine: 'c' has no Radau: method='radau' runs in Python")
        return False
    use_c = model.integrator is not None and engine != "python"
    if engine == "c" and not use_c:
        raise SimulationError("engine: 'c' needs a compiled model (no C compiler was found)")
    return use_c


def _followed_coulomb(robot: Robot, dt: float | None) -> np.ndarray | None:
    """The joints' Coulomb friction where the steps follow its stick and slip: the adaptive
    steps do, a fixed step passes through sign(q̇) as it comes (None: not followed)."""
    coulomb = np.array([float(j.coulomb) for j in robot.joints])
    return coulomb if np.any(coulomb > 0) and not dt else None


@dataclass(frozen=True)
class _IntegratorInputs:
    """What either integrator is given for one run, its options resolved."""

    model: CompiledModel
    times: np.ndarray  # the output times
    t_end: float
    y0: np.ndarray  # q, q̇, the drives' work and, where carried, the work of friction
    tolerances: tuple[float, float, float]  # rtol, atol, max_step of DOP853
    dt: float | None  # None: DOP853
    every: int  # a fixed step records every so many steps
    max_steps: int  # the step budget (0: none)
    max_samples: int
    limits: tuple[np.ndarray, ...]  # (lower, upper, velocity, force_limit) per joint
    coulomb: np.ndarray | None  # the Coulomb friction the steps follow
    jacobian: Any = None  # Radau's steps with this StateJacobian; None: DOP853 or RK4


def _integrate_compiled(run: _IntegratorInputs, kind: ForceKind, fobj, bar: _Progress) -> dict:
    """The run in the compiled integrator, its forces ``fobj`` of ``kind``."""
    lower, upper, velocity, force_limit = run.limits
    rtol, atol, max_step = run.tolerances
    return run.model.integrator(
        y0=run.y0,
        t_eval=run.times,
        t_end=run.t_end,
        rtol=rtol,
        atol=atol,
        max_step=max_step,
        first_step=0.0,
        dt=run.dt or 0.0,
        every=run.every,
        force=fobj,
        force_kind=kind,
        lower=lower,
        upper=upper,
        velocity=velocity,
        force_limit=force_limit,
        progress=bar if bar.bar is not None else None,
        progress_steps=64,
        max_steps=run.max_steps,
        max_samples=run.max_samples,
        coulomb=run.coulomb,
    )


def _integrate_in_python(run: _IntegratorInputs, spec, bar: _Progress) -> dict:
    """The run in the Python engine, its forces ``spec`` called back as Python."""
    r = run.model.robot
    fn = (
        lambdified_force(r, spec.value)
        if spec.kind == "expression"
        else (lambda t, q, qd, v=spec.value: v)
        if spec.kind == "constant"
        else spec.value
    )
    # A run that overflows says so in its status: numpy's warnings would repeat it.
    with np.errstate(all="ignore"):
        return integrate_python(
            run.model,
            fn,
            run.y0,
            run.times,
            run.t_end,
            *run.tolerances,
            run.dt,
            run.every,
            run.limits,
            bar,
            run.max_steps,
            run.coulomb,
            run.jacobian,
        )


def trajectory_from_raw(model: CompiledModel, raw: dict, settings: dict, wall: float) -> Trajectory:
    """The :class:`Trajectory` of one run from what the integrator returned (``raw``), with
    the status explained for people."""
    r, n = model.robot, model.n
    width = 2 * n + 2 if model.carries_friction_work else 2 * n + 1
    y = np.asarray(raw["y"]).reshape(-1, width)
    q, qd, work = y[:, :n], y[:, n : 2 * n], y[:, 2 * n]
    friction_work = y[:, 2 * n + 1] if model.carries_friction_work else None
    qdd = np.asarray(raw["qdd"]).reshape(-1, n)
    tau = np.asarray(raw["Q"]).reshape(-1, n)
    with np.errstate(all="ignore"):  # a state that overflowed keeps its inf and nan
        energy = model.energy(q, qd) if len(q) else np.zeros((0, 2))
        tool = model.tool(q) if len(q) else np.zeros((0, 3))
    status, message = stop_message(model, raw, Status(raw["status"]), settings, (q, qd, qdd, tau))
    stats = {
        "steps": int(raw["steps"]),
        "rejected_steps": int(raw["rejected"]),
        "rhs_evaluations": int(raw["nfev"]),
        "wall_seconds": wall,
        "t_stop": float(raw["t_stop"]),
        "last_step": float(raw.get("h", 0.0)),
        "friction_switches": int(raw.get("switches", 0)),
        "jacobian_evaluations": int(raw.get("njev", 0)),
    }
    return Trajectory(
        robot=r,
        t=np.asarray(raw["t"]).reshape(-1),
        q=q,
        qd=qd,
        qdd=qdd,
        tau=tau,
        tool=tool,
        T=energy[:, 0],
        P=energy[:, 1],
        work=work,
        friction_work=friction_work,
        status=status.text,
        message=message,
        settings=settings,
        stats=stats,
    )
