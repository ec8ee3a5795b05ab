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
(:mod:`robomodel.studies.python_engine`).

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
from typing import Any

import numpy as np

from robomodel.compiled.integrator import ForceKind, Status
from robomodel.compiled.model import CompiledModel, compile_model
from robomodel.description.robot import Robot
from robomodel.studies.forces import SimulationError, forces_from, lambdified_force
from robomodel.studies.python_engine import integrate_python
from robomodel.studies.run_setup import (
    MAX_FIXED_STEPS,
    check_options,
    integrator_forces,
    integrator_limits,
    run_times,
    step_budget,
)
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
# Beyond this the product of two such numbers overflows double precision (1.8e308), as
# M's factorization, the velocity terms (q̇²) and the articulated inertias compute them.
_BIG = 1e150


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
    every: int = 1,
    limits: bool = True,
    progress: bool | None = None,
    engine: str = "auto",
    max_steps: int | None = None,
    max_samples: int = DEFAULT_MAX_SAMPLES,
) -> Trajectory:
    """Integrate the equations of motion under ``forces``.

    Parameters
    ----------
    robot
        A description (compiled on first use, cached) or a :class:`CompiledModel`.
    forces
        ``n`` numbers (N·m | N); ``n`` expressions in ``t`` (s), the joint variables
        (``q1``...) and velocities (``qd1``...), as strings or sympy; a callable
        ``Q(t, q, qd)``; or a :class:`robomodel.studies.forces.Controller`.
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
    max_steps
        The step budget: the most steps the integrator may try, accepted and rejected; when
        it runs out the run stops with status ``"step budget"``, keeping its history, and
        the message says what the steps were following. Default for DOP853:
        ``DEFAULT_MAX_STEPS`` (10⁶) with forces in C, ``DEFAULT_MAX_STEPS_PYTHON`` (10⁵)
        with a Python force function or controller or the Python engine. A robot's smooth
        motion takes 10²–10⁴ steps per simulated second at the default tolerances (a
        controller of 10⁴ rad/s bandwidth about 3·10³), so this leaves room for long runs,
        while a run that cannot finish (a motion too fast to follow, a stiff one) stops
        within seconds in C (1–10 µs a step) and within half a minute with Python in the
        loop (50–300 µs a step). A count, not a wall-clock time, so that a run ends the
        same way on every machine. With ``dt`` the default is the steps the span needs
        (known in advance, refused beyond ``MAX_FIXED_STEPS``).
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
    n = r.dof
    t0, t1, times = run_times(t_span, t_eval, samples, dt, max_samples)
    check_options(rtol, atol, max_step, dt, every, max_steps, max_samples)
    if engine not in ("auto", "c", "python"):
        raise SimulationError(f"engine: must be 'auto', 'c' or 'python', not {engine!r}")
    q0v, qd0v = _vector(q0, n, "q0"), _vector(qd0, n, "qd0")
    spec = forces_from(forces, r)
    use_c = model.integrator is not None and engine != "python"
    if engine == "c" and not use_c:
        raise SimulationError("engine: 'c' needs a compiled model (no C compiler was found)")
    kind, fobj = integrator_forces(model, spec) if use_c else (ForceKind.PYTHON, None)
    default = DEFAULT_MAX_STEPS if kind != ForceKind.PYTHON else DEFAULT_MAX_STEPS_PYTHON
    if max_steps is None and not dt:
        max_steps = default
    budget, keep_every, decimated = step_budget(t0, t1, dt, every, max_steps, max_samples)
    lower, upper, velocity, force_limit = integrator_limits(r, limits)
    # The adaptive steps follow the stick and slip of Coulomb friction (a fixed step
    # passes through sign(q̇) as it comes).
    coulomb = np.array([float(j.coulomb) for j in r.joints])
    coulomb = coulomb if np.any(coulomb > 0) and not dt else None
    # The works W and, with friction, W_f start at zero (the compiled integrator carries W_f
    # exactly where the robot has friction, as its kernels were generated).
    y0 = np.concatenate([q0v, qd0v, [0.0, 0.0] if model.carries_friction_work else [0.0]])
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
        "max_steps": budget,
        "every": keep_every if dt else None,
    }
    if decimated:
        settings["decimated"] = decimated
    bar = _Progress(t0, t1, progress)
    start = time.perf_counter()
    try:
        if use_c:
            raw = model.integrator(
                y0=y0, t_eval=times, t_end=t1, rtol=rtol, atol=atol, max_step=max_step,
                first_step=0.0, dt=dt or 0.0, every=keep_every, force=fobj, force_kind=kind,
                lower=lower, upper=upper, velocity=velocity, force_limit=force_limit,
                progress=bar if bar.bar is not None else None, progress_steps=64,
                max_steps=budget, max_samples=max_samples, coulomb=coulomb,
            )  # fmt: skip
        else:
            fn = (
                lambdified_force(r, spec.value)
                if spec.kind == "expression"
                else (lambda t, q, qd, v=spec.value: v)
                if spec.kind == "constant"
                else spec.value
            )
            # A run that overflows says so in its status: numpy's warnings would repeat it.
            with np.errstate(all="ignore"):
                raw = integrate_python(
                    model, fn, y0, times, t1, rtol, atol, max_step, dt, keep_every,
                    (lower, upper, velocity, force_limit), bar, budget, coulomb,
                )  # fmt: skip
    finally:
        bar.close()
    wall = time.perf_counter() - start
    return trajectory_from_raw(model, raw, settings, wall)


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
    status, message = _message(model, raw, Status(raw["status"]), settings, (q, qd, qdd, tau))
    stats = {
        "steps": int(raw["steps"]),
        "rejected_steps": int(raw["rejected"]),
        "rhs_evaluations": int(raw["nfev"]),
        "wall_seconds": wall,
        "t_stop": float(raw["t_stop"]),
        "last_step": float(raw.get("h", 0.0)),
        "friction_switches": int(raw.get("switches", 0)),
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


def _num(x: float) -> str:
    """``x`` to 3 digits as people write it: 1e12, 3.2e-7, 0.25 (not 1e+12, 3.2e-07)."""
    text = f"{x:.3g}"
    mantissa, _, exponent = text.partition("e")
    return f"{mantissa}e{int(exponent)}" if exponent else text


def _message(model: CompiledModel, raw: dict, status: Status, settings: dict,
             arrays: tuple[np.ndarray, ...]) -> tuple[Status, str]:  # fmt: skip
    """What stopped the run, for people (to which joint, when, and why where the
    integrator cannot know: an overflow it saw as a failed factorization of M), and the
    status it amounts to."""
    robot = model.robot
    t = raw["t_stop"]
    j = raw["joint"]
    joint = robot.joints[j] if 0 <= j < robot.dof else None
    name = joint.name if joint else "the state"
    unit = joint.unit if joint else ""
    value, bound = raw["value"], raw["bound"]
    at = f"stopped at t = {t:.6g} s"
    if status == Status.COMPLETED:
        tail = f"; {settings['decimated']}" if settings.get("decimated") else ""
        return status, f"completed at t = {t:.6g} s{tail}"
    if status in (Status.LOWER_LIMIT, Status.UPPER_LIMIT):
        side = "below its lower" if status == Status.LOWER_LIMIT else "above its upper"
        return status, (f"{at}: {name} = {value:.6g} {unit} went {side} limit "
                        f"{bound:.6g} {unit}")  # fmt: skip
    if status == Status.VELOCITY_LIMIT:
        return status, (f"{at}: the speed of {name}, {abs(value):.6g} {unit}/s, exceeds its "
                        f"velocity limit {bound:.6g} {unit}/s")  # fmt: skip
    if status == Status.FORCE_LIMIT:
        fu = joint.force_unit if joint else ""
        return status, (f"{at}: the drive of {name} would need {abs(value):.6g} {fu}, beyond "
                        f"its force limit {bound:.6g} {fu}")  # fmt: skip
    if status == Status.FORCE_ERROR:
        return status, f"{at}: the forces could not be evaluated: {raw['message']}"
    if status == Status.INTERRUPTED:
        return status, f"interrupted at t = {t:.6g} s"
    if status == Status.STEP_BUDGET:
        return status, f"{at}: {_budget_reason(model, raw, settings, arrays)}"
    if status in (Status.NON_FINITE_STATE, Status.SINGULAR_MASS_MATRIX,
                  Status.STEP_SIZE_TOO_SMALL):  # fmt: skip
        overflow = _overflow(model, arrays)
        if overflow:
            return Status.NON_FINITE_STATE, f"{at}: {overflow}"
    if status == Status.NON_FINITE_STATE:
        return status, f"{at}: {_non_finite(model, arrays, name, value)}"
    if status == Status.SINGULAR_MASS_MATRIX:
        return status, f"{at}: {_not_positive_definite(model, arrays)}"
    if status == Status.STEP_SIZE_TOO_SMALL:
        pace = _pace(model, arrays)
        pace = f": {pace} (too fast for double precision," if pace else " ("
        return status, (f"{at}: the step size fell below the floating-point resolution"
                         f"{pace} a singularity or a discontinuous force?)")  # fmt: skip
    return status, f"{at}: {status.text}"


def _last_finite(arrays: tuple[np.ndarray, ...]) -> tuple[np.ndarray, ...] | None:
    """``(q, qd, qdd, tau)`` of the last sample whose state is finite (None: no such)."""
    q, qd = arrays[0], arrays[1]
    ok = np.flatnonzero(np.all(np.isfinite(q), axis=1) & np.all(np.isfinite(qd), axis=1))
    return None if ok.size == 0 else tuple(a[ok[-1]] for a in arrays)


def _overflow(model: CompiledModel, arrays: tuple[np.ndarray, ...]) -> str | None:
    """Why the last finite state is at the end of double precision, where it is: entries of
    M, a position, a velocity or an acceleration beyond 1e150 (their products overflow),
    or velocity terms that overflow; None where nothing is that large."""
    last = _last_finite(arrays)
    if last is None:
        return None
    q, qd, qdd, tau = last
    joints = model.robot.joints
    with np.errstate(all="ignore"):
        M = np.asarray(model.mass_matrix(q), dtype=float)
        h = np.asarray(model.bias(q, qd), dtype=float)
    big = np.where(np.isfinite(M), np.abs(M), np.inf)
    if np.max(big) > _BIG:
        i, k = np.unravel_index(int(np.argmax(big)), M.shape)
        metres = {"revolute": 1, "prismatic": 0}
        power = metres[joints[i].kind] + metres[joints[k].kind]
        unit = "kg" + ("", "·m", "·m²")[power]
        return (f"the state overflowed: M(q) has entries of {_num(big[i, k])} {unit}, beyond "
                f"1e150, and the computation overflows double precision (1.8e308): masses "
                f"or inertias too large for it")  # fmt: skip
    if not _positive_definite(M):
        return None  # a mass matrix that is not positive definite, not an overflow
    for values, what, per in ((qd, "velocity", "/s"), (q, "position", "")):
        k = int(np.argmax(np.abs(values)))
        if abs(values[k]) > _BIG:
            return (f"the {what} of {joints[k].name} reached {_num(values[k])} "
                    f"{joints[k].unit}{per}: the state overflowed")  # fmt: skip
    if not np.all(np.isfinite(h)):
        k = int(np.argmax(np.abs(qd)))
        return (f"the velocity terms C(q, q̇) q̇ overflow at the velocity "
                f"{_num(qd[k])} {joints[k].unit}/s of {joints[k].name}: the state "
                "overflowed")  # fmt: skip
    a = np.where(np.isfinite(qdd), np.abs(qdd), np.inf)
    k = int(np.argmax(a))
    if a[k] > _BIG:
        return (f"the acceleration of {joints[k].name} reached {_num(qdd[k])} "
                f"{joints[k].unit}/s²{_under(model, tau)}: the state overflowed")  # fmt: skip
    return None


def _non_finite(model: CompiledModel, arrays: tuple[np.ndarray, ...], name: str,
                value: float) -> str:  # fmt: skip
    """The state became non-finite within a step from a state not yet extreme: what grew
    fastest there."""
    pace = _pace(model, arrays)
    if not pace:
        return f"the state of {name} became non-finite ({value})"
    return f"the state overflowed within the next step: there {pace}"


def _pace(model: CompiledModel, arrays: tuple[np.ndarray, ...]) -> str:
    """``q2 moves at 1e122 rad/s and q1 accelerates at 3e133 rad/s²``: the fastest joints at
    the last finite state ("" where there is none)."""
    last = _last_finite(arrays)
    if last is None:
        return ""
    _, qd, qdd, _ = last
    joints = model.robot.joints
    v = int(np.argmax(np.abs(qd)))
    a = int(np.argmax(np.where(np.isfinite(qdd), np.abs(qdd), np.inf)))
    return (f"{joints[v].name} moves at {_num(qd[v])} {joints[v].unit}/s and {joints[a].name} "
            f"accelerates at {_num(qdd[a])} {joints[a].unit}/s²")  # fmt: skip


def _positive_definite(M: np.ndarray) -> bool:
    try:
        np.linalg.cholesky(M)
    except np.linalg.LinAlgError:
        return False
    return True


def _under(model: CompiledModel, tau: np.ndarray) -> str:
    """`` under forces up to 1e12 N·m`` (the largest applied), or nothing if unknown."""
    if tau.size == 0 or not np.all(np.isfinite(tau)):
        return ""
    k = int(np.argmax(np.abs(tau)))
    return f" under forces up to {_num(abs(tau[k]))} {model.robot.joints[k].force_unit}"


def _not_positive_definite(model: CompiledModel, arrays: tuple[np.ndarray, ...]) -> str:
    """The mass matrix is not positive definite: at the last state, or just after it."""
    last = _last_finite(arrays)
    if last is not None:
        q = last[0]
        M = np.asarray(model.mass_matrix(q), dtype=float)
        if np.all(np.isfinite(M)) and not _positive_definite(M):
            smallest = float(np.min(np.linalg.eigvalsh((M + M.T) / 2)))
            where = ", ".join(f"{j.name} = {v:.6g}" for j, v in zip(model.robot.joints, q,
                                                                     strict=True))  # fmt: skip
            return (f"the mass matrix is not positive definite at {where} (its smallest "
                    f"eigenvalue is {_num(smallest)}): a link without mass or "
                    "inertia?")  # fmt: skip
    return ("the mass matrix is no longer positive definite at a state the integrator tried "
            "just after this")  # fmt: skip


def _budget_reason(model: CompiledModel, raw: dict, settings: dict,
                   arrays: tuple[np.ndarray, ...]) -> str:  # fmt: skip
    """What the steps were following when the step budget ran out: a joint that sticks, a
    stiff motion (Hairer's test), or a motion too fast for them."""
    t, t_end = raw["t_stop"], settings["t_span"][1]
    h = float(raw.get("h", 0.0))
    tried = int(raw["steps"]) + int(raw["rejected"])
    head = f"the step budget of {settings['max_steps']:,} steps ran out ({tried:,} tried)"
    if settings.get("dt"):
        return f"{head}, {t_end - t:.6g} s before the end (raise max_steps or a coarser dt)"
    if h > 0:
        head += (f": the step size fell to {_num(h)} s, so the remaining {_num(t_end - t)} s "
                 f"would take some {_num((t_end - t) / h)} more steps")  # fmt: skip
    last = _last_finite(arrays)
    if last is None:
        return head
    q, qd, qdd, tau = last
    joints = model.robot.joints
    stuck = _sticking(model, q, qd, tau)
    if stuck is not None:
        j, c = stuck
        return (f"{head}: {joints[j].name} sticks: its velocity {_num(qd[j])} "
                f"{joints[j].unit}/s chatters about zero where Coulomb friction "
                f"({c:g} {joints[j].force_unit}) holds it, and the adaptive steps follow the "
                "chatter of sign(q̇); a fixed step (dt) passes through it")  # fmt: skip
    # Hairer's estimate of the equations' fastest rate |λ| along the step (1/s), against
    # the fastest turning joint's (rad/s): the rate at which the trigonometry changes.
    rate = float(raw.get("hlamb", 0.0)) / h if h > 0 else 0.0
    turning = [abs(v) for v, j in zip(qd, joints, strict=True) if j.kind == "revolute"]
    if rate > 0 and (raw.get("stiff") or rate > 100 * max(1.0, *turning)):
        what = (
            "the motion is stiff: DOP853's steps are held at its stability limit by"
            if raw.get("stiff")
            else "the steps resolve a fast mode of the equations,"
        )
        return (f"{head}: {what} an eigenvalue of about {_num(rate)} 1/s (a time constant of "
                f"{_num(1 / rate)} s: a high-gain controller, stiff coupling or very light "
                f"links?); a fixed step dt below {_num(2.5 / rate)} s passes through "
                "it")  # fmt: skip
    with np.errstate(all="ignore"):
        a = np.where(np.isfinite(qdd), np.abs(qdd), np.inf)
    k = int(np.argmax(a))
    return (f"{head}: the motion is too fast to follow:{_under(model, tau)}, "
            f"{joints[k].name} accelerates at {_num(qdd[k])} {joints[k].unit}/s² and moves at "
            f"{_num(qd[k])} {joints[k].unit}/s")  # fmt: skip


def _sticking(model: CompiledModel, q: np.ndarray, qd: np.ndarray,
              tau: np.ndarray) -> tuple[int, float] | None:  # fmt: skip
    """``(joint, its Coulomb friction)`` of a joint at rest that its Coulomb friction holds:
    moving either way, friction would turn it back (Filippov's sliding condition,
    ``q̈_j < 0`` just above ``q̇_j = 0`` and ``> 0`` just below). None where none."""
    coulomb = [float(j.coulomb) for j in model.robot.joints]
    for j, c in enumerate(coulomb):
        if c == 0 or not abs(qd[j]) < 1e-6 or not np.all(np.isfinite(tau)):
            continue
        side = []
        for direction in (1e-300, -1e-300):  # sign(q̇_j) = ±1, the viscous part nothing
            v = np.array(qd, dtype=float)
            v[j] = direction
            try:
                side.append(float(model.forward_dynamics(q, v, tau)[j]))
            except ValueError:  # M not positive definite: no verdict
                return None
        if side[0] < 0 < side[1]:
            return j, c
    return None
