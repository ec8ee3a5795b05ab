"""One chunk of a sweep's points, computed: the task a worker runs.

:func:`evaluate_chunk` takes the sweep and the inputs of some of its points and returns
their result columns. The compiled model (one build with the swept parameters as run-time
inputs) is kept per process (:func:`sweep_model`), so a worker compiles, or loads from its
disk cache, once for the whole sweep. Simulating, the chunk is one call of the compiled
batch integrator (:func:`robomodel.studies.batch.simulate_batch`); reaching, each point is
:func:`robomodel.studies.reach.reach_forces` on the model bound to its parameters. A point
that fails records its error in ``status`` and ``message``, and the others go on.
"""

from __future__ import annotations

import threading

import numpy as np
import sympy as sp

from robomodel.compiled.integrator import Status
from robomodel.compiled.model import CompiledModel, compile_model
from robomodel.studies import drive_forces, time_optimal
from robomodel.studies.batch import simulate_batch
from robomodel.studies.planning_errors import PlanningError
from robomodel.studies.reach import reach_forces
from robomodel.studies.sweep.sampling import SweepError
from robomodel.studies.sweep.spec import SweepSpec

__all__ = ["evaluate_chunk", "sweep_model"]

_models: dict[str, CompiledModel] = {}
_lock = threading.Lock()


def sweep_model(spec: SweepSpec, *, progress: bool | None = False) -> CompiledModel:
    """The sweep's compiled model, built (or loaded from the disk cache) once per process
    (``progress``: say what a build does, as :func:`compile_model`).

    Raises
    ------
    SweepError
        Simulating without a C compiler (the batch integrator is compiled), or parameters
        the model cannot take as inputs.
    """
    template = spec.template()
    key = spec.model_key
    with _lock:  # two threads of one worker must not both build it
        model = _models.get(key)
        if model is None:
            try:
                model = compile_model(template, parameters=spec.names, progress=progress)
            except ValueError as exc:
                raise SweepError(str(exc), argument="ranges") from None
            if model.batch_integrator is None:
                raise SweepError(
                    "a sweep needs a C compiler (its batch integrator and run-time "
                    "parameters are compiled; the Python kernels would derive the model "
                    "again at every point); none works here"
                )
            _models[key] = model
    return model


def evaluate_chunk(spec: SweepSpec, inputs: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """The result columns of the points in ``inputs`` (``spec.columns()``, in that order).

    Parameters
    ----------
    spec
        The sweep.
    inputs
        Some rows of :func:`robomodel.studies.sweep.spec.inputs_table`.

    Returns
    -------
    dict of str to numpy.ndarray
        Every column of ``spec.columns()``, one entry per point; ``status`` and ``message``
        hold text, the rest numbers (NaN where a point has none).
    """
    model = sweep_model(spec)
    count = len(inputs["point"])
    params = np.column_stack([inputs[k] for k in spec.names]) if spec.names else None
    bad = _invalid_points(spec, model, params) if params is not None else {}
    if bad:  # computed without them: no numbers for a robot that cannot be
        good = np.array([k not in bad for k in range(count)])
        out = _empty(spec, inputs, count)
        if good.any():
            part = evaluate_chunk(spec, {k: np.asarray(v)[good] for k, v in inputs.items()})
            for c in spec.columns():
                out[c][good] = part[c]
        for k, reason in bad.items():
            out["status"][k], out["message"][k] = "error", reason
        return out
    out = _empty(spec, inputs, count)
    if spec.mode == "forces":
        _simulated(spec, model, params, out)
    else:
        targets = np.column_stack([inputs["x"], inputs["y"], inputs["z"]])
        for k in range(count):
            bound = model.at(params[k]) if params is not None else model
            try:
                _reached(spec, bound, targets[k], out, k)
            except Exception as exc:  # noqa: BLE001 - a failed point is recorded, not fatal
                out["status"][k] = "error"
                out["message"][k] = f"{type(exc).__name__}: {exc}"
    return {c: out[c] for c in spec.columns()}


def _empty(spec: SweepSpec, inputs: dict, count: int) -> dict[str, np.ndarray]:
    """The result columns of ``count`` points: their inputs, the rest NaN and empty text."""
    out = {c: np.full(count, np.nan) for c in spec.columns()}
    out |= {k: np.asarray(v) for k, v in inputs.items()}
    out["status"] = np.full(count, "", dtype=object)
    out["message"] = np.full(count, "", dtype=object)
    return out


_checks: dict[str, list] = {}


def _physical_checks(spec: SweepSpec, model: CompiledModel) -> list:
    """``(what, kind, function of the swept values)`` for every mass, inertia and drive
    coefficient of the robot that a swept parameter changes (numpy functions: a chunk's
    points are checked at once)."""
    key = spec.model_key
    if key not in _checks:
        symbols = [sp.Symbol(k, real=True) for k in spec.names]
        wanted = set(symbols)
        checks = []
        for i, link in enumerate(model.parametric_robot.links, start=1):
            where = f"link {i} '{link.name}'"
            j = link.joint
            quantities = [
                (f"{where}: mass", "mass", link.mass),
                (f"{where}: inertia", "inertia", link.inertia_matrix),
                (f"joint {j.name}: viscous friction", "coefficient", j.viscous),
                (f"joint {j.name}: Coulomb friction", "coefficient", j.coulomb),
                (f"joint {j.name}: armature", "coefficient", j.armature),
                (f"joint {j.name}: gear ratio", "ratio", j.gear_ratio),
            ]
            for what, kind, expr in quantities:
                # the 9 entries of an inertia as a list: lambdify makes no ragged array of it
                expr = list(sp.Matrix(expr)) if kind == "inertia" else sp.sympify(expr)
                free = (
                    set().union(*(sp.sympify(e).free_symbols for e in expr))
                    if kind == "inertia"
                    else expr.free_symbols
                )
                if free & wanted:
                    checks.append((what, kind, sp.lambdify(symbols, expr, [np])))
        _checks[key] = checks
    return _checks[key]


def _invalid_points(spec: SweepSpec, model: CompiledModel, params: np.ndarray) -> dict[int, str]:
    """The points whose values make a robot that cannot be (a negative mass, an inertia
    that is not positive semi-definite, a negative friction...), as the robot file's
    checks say of one value (``--set``), with the reason."""
    bad: dict[int, str] = {}
    columns = [params[:, k] for k in range(params.shape[1])]
    for what, kind, function in _physical_checks(spec, model):
        with np.errstate(all="ignore"):
            value = function(*columns)
        if kind == "inertia":
            tensor = np.stack(
                [np.broadcast_to(np.asarray(e, dtype=float), (len(params),)) for e in value],
                axis=-1,
            )
            tensor = tensor.reshape(-1, 3, 3)
            scale = np.maximum(1.0, np.max(np.abs(tensor), axis=(1, 2)))
            finite = np.all(np.isfinite(tensor), axis=(1, 2))
            lowest = np.full(len(params), -np.inf)
            lowest[finite] = np.linalg.eigvalsh(tensor[finite])[:, 0]
            failing = lowest < -1e-9 * scale
            reason = "is not positive semi-definite (kg·m²)"
        else:
            value = np.broadcast_to(np.asarray(value, dtype=float), (len(params),))
            failing = ~(value > 0) if kind == "ratio" else ~(value >= 0)
            reason = "must be positive" if kind == "ratio" else "must not be negative"
        for k in np.flatnonzero(failing):
            shown = "" if kind == "inertia" else f" (got {float(value[k]):g})"
            bad.setdefault(int(k), f"{what} {reason}{shown} at these values")
    return bad


def _simulated(spec: SweepSpec, model: CompiledModel, params, out: dict) -> None:
    """Every point of the chunk simulated in one batch; the metrics over each run's samples,
    for all runs at once (the per-run Python of a loop would cost more than the runs)."""
    n = model.n
    runs = simulate_batch(
        model,
        list(spec.forces),
        spec.t_end,
        spec.q0,
        spec.qd0,
        params=params,
        samples=spec.samples,
        max_samples=max(spec.samples, 2),
        rtol=spec.rtol,
        atol=spec.atol,
    )
    raw = runs.raw
    offsets = np.asarray(raw["offsets"])
    start, last = offsets[:-1], offsets[1:] - 1
    t, y = raw["t"], raw["y"]
    tau = np.asarray(raw["Q"]).reshape(len(t), n)
    # peak |Q| and RMS √(∫Q² dt / T) by the trapezoidal rule within each run
    peak = np.maximum.reduceat(np.abs(tau), start, axis=0)
    squares = tau**2
    pieces = np.zeros_like(squares)
    pieces[1:] = 0.5 * (squares[1:] + squares[:-1]) * np.diff(t)[:, None]
    pieces[start] = 0.0  # a run's first row closes no interval
    span = t[last] - t[start]
    with np.errstate(invalid="ignore", divide="ignore"):
        rms = np.sqrt(np.add.reduceat(pieces, start, axis=0) / span[:, None])
    rms = np.where(span[:, None] > 0, rms, np.sqrt(np.abs(squares[last])))
    speed = np.maximum.reduceat(np.abs(y[:, n : 2 * n]), start, axis=0)
    for j in range(n):
        _column(out, f"peak_Q{j + 1}", peak[:, j])
        _column(out, f"peak_qd{j + 1}", speed[:, j])
        _column(out, f"rms_Q{j + 1}", rms[:, j])
        _column(out, f"q{j + 1}_final", y[last, j])
        _column(out, f"qd{j + 1}_final", y[last, n + j])
    tool = np.asarray(raw["tool_end"])
    for k, axis in enumerate("xyz"):
        _column(out, f"{axis}_final", tool[:, k])
    if "energy_residual" in out:
        work = y[last, 2 * n] - (y[last, 2 * n + 1] if y.shape[1] > 2 * n + 1 else 0.0)
        change = np.sum(raw["energy_end"], axis=1) - np.sum(raw["energy_start"], axis=1)
        out["energy_residual"][:] = work - change
    codes = np.asarray(raw["status"])
    out["status"][:] = Status.COMPLETED.text
    for k in np.flatnonzero(codes != Status.COMPLETED):  # the explanation costs milliseconds
        stopped = runs.trajectory(int(k))  # its status as simulate says it (an overflow...)
        out["status"][k], out["message"][k] = stopped.status, stopped.message


def _column(out: dict, name: str, values: np.ndarray) -> None:
    if name in out:
        out[name][:] = values


def _reached(spec: SweepSpec, model: CompiledModel, target, out: dict, k: int) -> None:
    """One point: inverse kinematics, the planned motion, the drive forces along it."""
    if spec.motion == "fastest":
        _fastest(spec, model, target, out, k)
        return
    ik, summary, plan, tau = reach_forces(
        model, target, q_start=spec.q0, duration=spec.t_end, samples=spec.samples
    )
    if "duration" in out and plan is not None:
        out["duration"][k] = plan.duration
    out["status"][k] = "reached" if plan is not None else "unreachable"
    out["message"][k] = "" if plan is not None else ik.message
    if "tool_error" in out:
        out["tool_error"][k] = summary["error"]
    if plan is None:
        return
    _put(out, "peak_Q", k, summary["peak_force"])
    _put(out, "rms_Q", k, summary["rms_force"])
    _put(out, "peak_qd", k, summary["drives"]["peak_velocity"])
    if "within_limits" in out:
        out["within_limits"][k] = float(bool(summary["within_limits"]))
    _final(out, k, plan.q[-1], plan.qd[-1], model.tool(plan.q[-1]))


def _fastest(spec: SweepSpec, model: CompiledModel, target, out: dict, k: int) -> None:
    """One point of a fastest-motion sweep: the time-optimal motion along the joint line,
    within the cycle on the least drives (beside the quintic's) or as fast as the file's
    drives allow."""
    cycle = spec.cycle if spec.cycle is not None else spec.t_end
    ik, summary, plan, tau = reach_forces(
        model, target, q_start=spec.q0, duration=cycle, samples=spec.samples
    )
    out["status"][k] = "reached" if plan is not None else "unreachable"
    out["message"][k] = "" if plan is not None else ik.message
    if "tool_error" in out:
        out["tool_error"][k] = summary["error"]
    if plan is None:
        return
    _put(out, "quintic_peak_Q", k, summary["peak_force"])
    path = time_optimal.JointPath.line(plan.q[0], plan.q[-1])
    try:
        if spec.cycle is None:
            best = time_optimal.time_optimal(model, path)
        else:
            best, _ = time_optimal.drives_for_cycle(model, path, cycle, summary["peak_force"])
    except PlanningError as exc:  # limits that no motion keeps: this point's outcome
        out["status"][k], out["message"][k] = "error", str(exc)
        return
    fast = best.plan
    forces = drive_forces.required_forces(model, fast)
    report = drive_forces.drive_report(model, fast, forces)
    _put(out, "peak_Q", k, report["peak_force"])
    _put(out, "rms_Q", k, report["rms_force"])
    _put(out, "peak_qd", k, report["peak_velocity"])
    if "duration" in out:
        out["duration"][k] = best.duration
    if "within_limits" in out:
        out["within_limits"][k] = float(bool(report["within_limits"]))
    _final(out, k, fast.q[-1], fast.qd[-1], model.tool(fast.q[-1]))


def _put(out: dict, prefix: str, k: int, values) -> None:
    for j, v in enumerate(values, start=1):
        column = out.get(f"{prefix}{j}")
        if column is not None:
            column[k] = v


def _final(out: dict, k: int, q, qd, tool) -> None:
    for j, (a, b) in enumerate(zip(q, qd, strict=True), start=1):
        if f"q{j}_final" in out:
            out[f"q{j}_final"][k] = a
            out[f"qd{j}_final"][k] = b
    if "x_final" in out:
        out["x_final"][k], out["y_final"][k], out["z_final"][k] = tool
