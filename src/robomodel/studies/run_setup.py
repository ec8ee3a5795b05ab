"""How a run is handed to the compiled integrator: the joint limits it stops at, the forces
in the form it takes them, and the step budget. Shared by one run
(:func:`robomodel.studies.simulation.simulate`) and many (:mod:`robomodel.studies.batch`),
so that a run in a batch is set up exactly as alone."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from robomodel.compiled import kernel_cache
from robomodel.compiled.force_module import compile_forces
from robomodel.compiled.integrator import ForceKind
from robomodel.compiled.model import CompiledModel
from robomodel.description.robot import Robot
from robomodel.studies.forces import Forces, SimulationError, lambdified_force

__all__ = [
    "BUDGET_SPAN",
    "MAX_FIXED_STEPS",
    "default_max_steps",
    "check_options",
    "integrator_forces",
    "integrator_limits",
    "run_times",
    "step_budget",
]

MAX_FIXED_STEPS = 10**9
"""The most steps a fixed step ``dt`` may need when no ``max_steps`` is given."""

BUDGET_SPAN = 100.0
"""s: the span a default step budget is counted for; a longer run gets a budget as many
times larger as its span is longer."""


def default_max_steps(base: int, t0: float, t1: float) -> int:
    """The default step budget of an adaptive run from ``t0`` to ``t1`` (s): ``base`` for
    a span of up to :data:`BUDGET_SPAN`, growing in proportion beyond it, so that a long run
    of ordinary steps finishes (a 10 000 s run of 0.67 ms steps needs 1.5·10⁷) while a run
    the steps cannot follow still stops after the same number of steps per simulated second.
    It grows up to :data:`MAX_FIXED_STEPS` (the most a fixed step may take too): a span of
    1e60 s asks for no budget of 10⁶⁴ steps, which no integrator counts.

    Examples
    --------
    >>> default_max_steps(10**6, 0.0, 10.0), default_max_steps(10**6, 0.0, 10_000.0)
    (1000000, 100000000)
    >>> default_max_steps(10**6, 0.0, 1e60) == MAX_FIXED_STEPS
    True
    """
    span = max(float(t1) - float(t0), 0.0)
    scaled = base * max(1.0, span / BUDGET_SPAN)  # inf for a span of 1e308: capped
    return int(min(scaled, max(base, MAX_FIXED_STEPS)))


def integrator_limits(robot: Robot, use: bool) -> tuple[np.ndarray, ...]:
    """The integrator's stops: ``(lower, upper, velocity, force)``, each (n,), from the
    robot file's joint limits (rad | m, rad/s | m/s, N·m | N); infinite where a joint has
    none, or everywhere with ``use`` false."""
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


def step_budget(
    t0: float, t1: float, dt: float | None, every: int, max_steps: int | None, max_samples: int
) -> tuple[int, int, str]:
    """The step budget (``max_steps``; None with ``dt``: the steps it needs), the sampling
    of a fixed step (one sample every so many steps) and, where that was raised to keep
    within ``max_samples``, a sentence saying so."""
    if not dt:
        return max_steps, every, ""
    if t0 + dt == t0 or t1 + dt == t1:
        raise SimulationError(
            f"dt: a step of {dt:g} s cannot advance t from {t0:g} to {t1:g} s in floating point"
        )
    needed = math.ceil((t1 - t0) / dt - 1e-9)  # as the integrators count them
    if max_steps is None and needed > MAX_FIXED_STEPS:
        raise SimulationError(
            f"dt: {dt:g} s needs {needed:,} steps from t = {t0:g} to {t1:g} s, more than "
            f"{MAX_FIXED_STEPS:,} (give max_steps to run that many)"
        )
    budget = needed if max_steps is None else max_steps
    kept = min(needed, budget)
    keep = max(every, math.ceil(kept / (max_samples - 1)))  # 1 + ceil(kept / keep) samples
    if keep == every:
        return budget, every, ""
    said = f"kept one sample every {keep:,} of {kept:,} steps of {dt:g} s, to stay within "
    return budget, keep, said + f"{max_samples:,} samples"


def integrator_forces(model: CompiledModel, spec: Forces) -> tuple[ForceKind, Any]:
    """The ``force_kind`` and ``force`` arguments of the compiled integrator for ``spec``:
    constants as they are, expressions compiled to C (lambdified where no compiler
    works), callables called back."""
    if spec.kind == "constant":
        return ForceKind.CONSTANT, spec.value
    if spec.kind == "expression":
        try:
            return ForceKind.C, compile_forces(model, spec.value)
        except kernel_cache.BuildError:
            return ForceKind.PYTHON, lambdified_force(model.robot, spec.value)
    return ForceKind.PYTHON, spec.value


def run_times(
    t_span: float | tuple[float, float],
    t_eval: Sequence[float] | None,
    samples: int,
    dt: float | None,
    max_samples: int,
) -> tuple[float, float, np.ndarray]:
    """``(t0, t_end, output times)`` of a run (s), checked: ``t_span`` is ``t_end`` or
    ``(t0, t_end)``; the times are ``t_eval`` (from ``t0`` on) or ``samples`` equally
    spaced ones.

    Raises
    ------
    SimulationError
        A span that does not go forward, times outside it or not increasing, too many.
    """
    if isinstance(t_span, int | float):
        t0, t1 = 0.0, float(t_span)
    else:
        try:
            t0, t1 = (float(x) for x in t_span)
        except (TypeError, ValueError):
            raise SimulationError("t_span: expected t_end or (t0, t_end) in seconds") from None
    if not (math.isfinite(t0) and math.isfinite(t1)) or t1 <= t0:
        raise SimulationError(f"t_span: the end time must be after the start ({t0} s), got {t1}")
    if not math.isfinite(t1 - t0):
        raise SimulationError(
            f"t_span: from {t0:g} to {t1:g} s is too long: the span overflows double precision"
        )
    if not (isinstance(max_samples, int) and max_samples >= 2):
        raise SimulationError(f"max_samples: must be a whole number >= 2, got {max_samples}")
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
    if times.size > max_samples and not dt:
        raise SimulationError(
            f"samples: {times.size:,} output times, more than max_samples = {max_samples:,}"
        )
    return t0, t1, times


def check_options(
    rtol: float,
    atol: float,
    max_step: float,
    dt: float | None,
    every: int,
    max_steps: int | None,
    max_samples: int,
) -> None:
    """Refuse an integrator option out of its range (:class:`SimulationError` naming it)."""
    for name, v in (("rtol", rtol), ("atol", atol)):
        if not (v > 0 and math.isfinite(v)):
            raise SimulationError(f"{name}: must be a positive number, got {v}")
    if not max_step > 0:
        raise SimulationError(f"max_step: must be positive, got {max_step}")
    if dt is not None and not (dt > 0 and math.isfinite(dt)):
        raise SimulationError(f"dt: must be a positive step in seconds, got {dt}")
    if every < 1:
        raise SimulationError(f"every: must be 1 or more, got {every}")
    if max_steps is not None and not (isinstance(max_steps, int) and max_steps >= 1):
        raise SimulationError(f"max_steps: must be a whole number of steps >= 1, got {max_steps}")
    if not (isinstance(max_samples, int) and max_samples >= 2):
        raise SimulationError(f"max_samples: must be a whole number >= 2, got {max_samples}")
