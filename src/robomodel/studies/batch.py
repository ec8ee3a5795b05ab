"""Many simulations in one call of the compiled module: different starts, forces and run-time
parameters, each with its own step control.

:func:`simulate_batch` sets every run up as :func:`robomodel.studies.simulation.simulate`
does (the same checks, limits, step budget and forces, :mod:`robomodel.studies.run_setup`)
and hands them all to the module's ``integrate_batch``, which integrates them one after the
other in C by the code of a single run, without the GIL (two batches in two threads run at
once). So each run's result is, to the last bit, the one ``simulate`` gives it alone.

Examples
--------
>>> import numpy as np
>>> from robomodel.compiled.model import compile_model
>>> from robomodel.description.robot_file import load_robot
>>> model = compile_model(load_robot("mp5"), parameters=["m5"])
>>> # 800 N on the lift, which carries 50 kg and the gripper's m5 = 10, 20, 40 kg
>>> runs = simulate_batch(model, [0, 0, 800, 0, 0], 0.5, params=[[10.0], [20.0], [40.0]])
>>> [f"{runs.final_q(k)[2]:.3f}" for k in range(len(runs))]  # where the lift is after 0.5 s, m
['0.440', '0.202', '-0.115']
>>> runs.status_text(0)
'completed'
"""

from __future__ import annotations

import functools
import math
import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import sympy as sp

from robomodel.compiled.integrator import ForceKind, Status
from robomodel.compiled.model import CompiledModel
from robomodel.studies.forces import SimulationError, forces_from
from robomodel.studies.run_setup import (
    check_options,
    default_max_steps,
    integrator_forces,
    integrator_limits,
    run_times,
    step_budget,
)
from robomodel.studies.simulation import DEFAULT_MAX_SAMPLES, DEFAULT_MAX_STEPS, trajectory_from_raw
from robomodel.studies.trajectory import Trajectory

__all__ = ["BatchResult", "simulate_batch"]

_PER_RUN = (
    "status",
    "joint",
    "stiff",
    "t_stop",
    "value",
    "bound",
    "h",
    "hlamb",
    "steps",
    "rejected",
    "nfev",
    "switches",
)


@dataclass
class BatchResult:
    """The runs of one batch: their samples, one after the other, and how each ended.

    Attributes
    ----------
    model : CompiledModel
        The model the runs were computed with (at ``params[k]`` for run k).
    params : numpy.ndarray, shape (N, len(model.parameter_names))
        Each run's run-time parameters.
    raw : dict
        What the integrator returned: ``t`` (rows,), ``y`` (rows, 2n+1 or 2n+2: q, q̇, the
        drives' work and the friction's, J), ``Q`` and ``qdd`` (rows, n); ``offsets``
        (N+1,): run k's rows are ``offsets[k]:offsets[k+1]``; per run ``status``,
        ``t_stop``, ``steps`` and the rest of what ``simulate`` reports.
    settings : dict
        The integrator settings, as a :class:`Trajectory` records them.
    wall_seconds : float
        The time the batch took.
    """

    model: CompiledModel
    params: np.ndarray
    raw: dict
    settings: dict
    wall_seconds: float

    def __len__(self) -> int:
        return len(self.raw["status"])

    def rows(self, k: int) -> slice:
        """The rows of run ``k`` in the arrays of ``raw``."""
        offsets = self.raw["offsets"]
        return slice(int(offsets[k]), int(offsets[k + 1]))

    def status_text(self, k: int) -> str:
        """How run ``k`` ended, in the words of :class:`Status` (``"completed"``, ...)."""
        return Status(int(self.raw["status"][k])).text

    def final_q(self, k: int) -> np.ndarray:
        """The last sample of run ``k``'s joint positions (n,), rad | m."""
        return self.raw["y"][self.rows(k).stop - 1, : self.model.n]

    def run(self, k: int) -> dict:
        """Run ``k``'s result as the single-run integrator returns it."""
        rows = self.rows(k)
        out = {key: self.raw[key][rows] for key in ("t", "y", "Q", "qdd")}
        out |= {key: self.raw[key][k] for key in _PER_RUN}
        out["message"] = self.raw["message"][k]
        out["every"] = self.settings.get("every") or 1
        return out

    def trajectory(self, k: int) -> Trajectory:
        """Run ``k`` as the :class:`Trajectory` ``simulate`` would return (energies, tool
        point, the explained status); builds the model at its parameters, so it costs
        milliseconds: for a run to look at, not for every run of a large batch."""
        model = self.model.at(self.params[k]) if self.model.parameter_names else self.model
        return trajectory_from_raw(model, self.run(k), self.settings, self.wall_seconds)


def _rows(value: Any, count: int, width: int, what: str) -> np.ndarray | None:
    """``value`` as ``(count, width)``: one row for every run, or one per run."""
    if value is None:
        return None
    try:
        a = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise SimulationError(f"{what}: expected numbers") from None
    if a.ndim == 1:
        a = np.broadcast_to(a, (count, a.size))
    if a.ndim != 2 or a.shape[1] != width or a.shape[0] not in (1, count):
        raise SimulationError(
            f"{what}: expected {width} values per run for {count} runs, got shape {a.shape}"
        )
    if not np.all(np.isfinite(a)):
        raise SimulationError(f"{what}: values must be finite")
    return np.ascontiguousarray(np.broadcast_to(a, (count, width)))


def _count(*values: Any) -> int:
    """The number of runs: the longest leading dimension of the per-run inputs."""
    counts = [np.shape(v)[0] for v in values if v is not None and np.ndim(v) == 2]
    return max(counts, default=1)


def simulate_batch(
    model: CompiledModel,
    forces: Any,
    t_span: float | tuple[float, float],
    q0: Sequence[float] | np.ndarray | None = None,
    qd0: Sequence[float] | np.ndarray | None = None,
    *,
    params: Sequence[Sequence[float]] | np.ndarray | None = None,
    t_eval: Sequence[float] | None = None,
    samples: int = 1001,
    rtol: float = 1e-10,
    atol: float = 1e-12,
    max_step: float = math.inf,
    dt: float | None = None,
    every: int = 1,
    limits: bool = True,
    max_steps: int | None = None,
    max_samples: int = DEFAULT_MAX_SAMPLES,
) -> BatchResult:
    """Integrate N runs of ``model`` in one call of its compiled integrator.

    Parameters
    ----------
    model
        A compiled model (C backend); with run-time parameters, ``params`` gives each
        run's values.
    forces
        The same for every run: ``n`` expressions in ``t``, ``q1``..., ``qd1``... (compiled
        to C once) or constants; or constants per run, an ``(N, n)`` array, N·m | N.
        Python callables and controllers are refused (each would need the GIL at every
        step: use :func:`~robomodel.studies.simulation.simulate`).
    t_span, t_eval, samples, rtol, atol, max_step, dt, every, limits, max_steps, max_samples
        As in :func:`~robomodel.studies.simulation.simulate`, the same for every run.
    q0, qd0
        Starts, ``(n,)`` for all or ``(N, n)``, rad | m and rad/s | m/s; default zero.
    params
        ``(N, P)`` run-time parameters, in the order of ``model.parameter_names``; default
        the model's own values for every run.

    Returns
    -------
    BatchResult

    Raises
    ------
    SimulationError
        Bad input (shapes, values, options), a Python force, or a model without the
        compiled integrator.
    """
    if model.batch_integrator is None:
        raise SimulationError("simulate_batch needs a compiled model (no C compiler was found)")
    r, n = model.robot, model.n
    width = len(model.parameter_names)
    t0, t1, times = run_times(t_span, t_eval, samples, dt, max_samples)
    check_options(rtol, atol, max_step, dt, every, max_steps, max_samples)
    per_run = np.ndim(forces) == 2 and not isinstance(forces, str)
    count = _count(q0, qd0, params, forces if per_run else None)
    q = _rows(np.zeros(n) if q0 is None else q0, count, n, "q0")
    qd = _rows(np.zeros(n) if qd0 is None else qd0, count, n, "qd0")
    p = _rows(model.parameter_values if params is None else params, count, width, "params")
    kind, fobj, text = _batch_forces(model, forces, per_run, count)
    budget, keep_every, decimated = step_budget(
        t0,
        t1,
        dt,
        every,
        default_max_steps(DEFAULT_MAX_STEPS, t0, t1) if max_steps is None and not dt else max_steps,
        max_samples,
    )
    lower, upper, velocity, force_limit = integrator_limits(r, limits)
    works = np.zeros((count, 2 if model.carries_friction_work else 1))
    y0 = np.ascontiguousarray(np.hstack([q, qd, works]))
    settings = {
        "integrator": f"RK4, fixed step {dt} s, forces held over each step" if dt else "DOP853",
        "rtol": None if dt else rtol,
        "atol": None if dt else atol,
        "dt": dt,
        "t_span": [t0, t1],
        "forces": text,
        "limits": limits,
        "engine": "c",
        "max_steps": budget,
        "every": keep_every if dt else None,
    } | ({"decimated": decimated} if decimated else {})
    options = dict(
        t_eval=times,
        t_end=t1,
        rtol=rtol,
        atol=atol,
        max_step=max_step,
        first_step=0.0,
        dt=dt or 0.0,
        every=keep_every,
        force_kind=kind,
        lower=lower,
        upper=upper,
        velocity=velocity,
        force_limit=force_limit,
        max_steps=budget,
        max_samples=max_samples,
    )
    start = time.perf_counter()
    raw = _integrate_batch(model, y0, (kind, fobj), p, options)
    return BatchResult(model, p, raw, settings, time.perf_counter() - start)


def _batch_forces(
    model: CompiledModel, forces: Any, per_run: bool, count: int
) -> tuple[ForceKind, Any, list[str]]:
    """The integrator's ``force_kind`` and ``force`` for ``forces`` (constants given per
    run as ``count`` rows), and their text."""
    if per_run:
        return ForceKind.CONSTANT, _rows(forces, count, model.n, "forces"), ["per run"]
    texts = _texts(forces)
    kind, fobj, text = _compiled_forces(model, texts) if texts else _forces(model, forces)
    if kind == ForceKind.CONSTANT:
        fobj = _rows(fobj, count, model.n, "forces")
    return kind, fobj, text


def _integrate_batch(
    model: CompiledModel, y0: np.ndarray, force: tuple, p: np.ndarray, options: dict
) -> dict:
    """The runs in one call of the batch integrator, or one call per run where the adaptive
    steps follow a Coulomb friction that the runs' parameters vary."""
    kind, fobj = force
    width = len(model.parameter_names)
    if options["dt"] or not _coulomb_varies(model):
        coulomb = _coulomb(model.robot) if not options["dt"] else None
        return model.batch_integrator(
            y0=y0, force=fobj, coulomb=coulomb, params=p if width else None, **options
        )
    # The adaptive steps follow each run's own stick and slip: a swept Coulomb friction
    # takes one call per run (still in C), each with its run's coefficients.
    raws = [
        model.batch_integrator(
            y0=y0[k : k + 1],
            force=fobj[k : k + 1] if kind == ForceKind.CONSTANT else fobj,
            coulomb=_coulomb(model.at(p[k]).robot),
            params=p[k : k + 1],
            **options,
        )
        for k in range(len(y0))
    ]
    return _joined(raws)


def _forces(model: CompiledModel, forces: Any) -> tuple[ForceKind, Any, list[str]]:
    """The integrator's ``force_kind`` and ``force`` for ``forces``, and their text."""
    spec = forces_from(forces, model.robot)
    if spec.kind not in ("constant", "expression"):
        raise SimulationError(
            "forces: a batch takes constants or expressions (a Python function or a "
            "controller runs one simulation at a time: use simulate)"
        )
    kind, fobj = integrator_forces(model, spec)
    if kind == ForceKind.PYTHON:
        raise SimulationError("forces: the expressions could not be compiled to C")
    return kind, fobj, list(spec.text)


def _texts(forces: Any) -> tuple[str, ...] | None:
    """``forces`` as a tuple of texts where it is one (numbers and strings), else None."""
    if isinstance(forces, list | tuple) and all(isinstance(f, str | int | float) for f in forces):
        return tuple(str(f) for f in forces)
    return None


@functools.lru_cache(maxsize=64)
def _compiled_forces(model: CompiledModel, texts: tuple[str, ...]):
    """:func:`_forces` of the same texts once per model: a sweep hands every chunk the same
    forces, whose parsing and loading was a twentieth of a chunk's time."""
    return _forces(model, list(texts))


def _coulomb(robot) -> np.ndarray | None:
    """The joints' Coulomb friction (N·m | N) for the integrator's stick and slip, or None
    where there is none."""
    coulomb = np.array([float(j.coulomb) for j in robot.joints])
    return coulomb if np.any(coulomb > 0) else None


def _coulomb_varies(model: CompiledModel) -> bool:
    """Whether a run-time parameter is in a joint's Coulomb friction."""
    if not model.parameter_names:
        return False
    symbols = {sp.Symbol(k, real=True) for k in model.parameter_names}
    return any(sp.sympify(j.coulomb).free_symbols & symbols for j in model.parametric_robot.joints)


def _joined(raws: list[dict]) -> dict:
    """The results of several batch calls as one's."""
    out = {
        key: np.concatenate([r[key] for r in raws])
        for key in raws[0]
        if key not in ("offsets", "message")
    }
    rows = np.cumsum([0] + [len(r["t"]) for r in raws])
    out["offsets"] = np.concatenate(
        [[0], *(r["offsets"][1:] + base for r, base in zip(raws, rows, strict=False))]
    )
    out["message"] = [m for r in raws for m in r["message"]]
    return out
