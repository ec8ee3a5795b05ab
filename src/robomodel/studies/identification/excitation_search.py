"""The search of :func:`~robomodel.studies.identification.excitation.excitation`: SLSQP
from random starts under the sampled limits, with its exact gradient, and the stopping rule
on the condition number's progress."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import scipy.optimize

from robomodel.studies.identification.excitation_problem import ExcitationProblem

__all__ = ["optimize"]


def optimize(
    problem: ExcitationProblem,
    harmonics: int,
    starts: int,
    max_iterations: int,
    seed: int,
    stopping: tuple[float, int],
    log: Callable[[str], None],
) -> tuple[str, str, int, float]:
    """SLSQP from ``starts`` random starts under the sampled limits, each stopped by the
    rule ``stopping = (tolerance, window)``; the best point is kept by ``problem``.
    Returns ``(status, message, iterations, best starting cond)``."""
    n, m = problem.n, problem.m
    harmonic = np.argmax(problem.e == 1.0, axis=0) % harmonics + 1  # of each free coefficient
    rng = np.random.default_rng(seed)
    status, message, iterations, initial = "iteration limit", "max_iterations = 0", 0, np.inf
    every = max(1, max_iterations // 10)
    constraint = {
        "type": "ineq",
        "fun": lambda z: 1.0 - problem.a_ub @ z,
        "jac": lambda z: -problem.a_ub,
    }
    try:
        for k in range(starts):
            z0 = (rng.standard_normal((n, m)) / harmonic).ravel()  # smoother: low harmonics first
            z0 *= 0.9 * problem.fit(z0)
            c0 = float(np.exp(problem.value(z0)))
            initial = min(initial, c0)
            log(f"start {k + 1}/{starts}: cond {c0:.6g}")
            if max_iterations == 0:
                continue
            history: list[float] = []
            progress = _progress(problem, history, stopping, every, log)
            try:
                result = scipy.optimize.minimize(
                    problem.value,
                    z0,
                    jac=problem.gradient,
                    method="SLSQP",
                    constraints=[constraint],
                    callback=progress,
                    options={"maxiter": max_iterations, "ftol": 1e-10},
                )
            except _Settled as settled:
                iterations += len(history)
                status, message = "converged", str(settled)
                continue
            problem.value(result.x)  # kept as the best where within the limits
            iterations += int(result.nit)
            status = {0: "converged", 9: "iteration limit"}.get(int(result.status), "stopped")
            message = str(result.message)
    except KeyboardInterrupt:
        status, message = "interrupted", "stopped by the user: the best trajectory so far"
    return status, message, iterations, initial


class _Settled(Exception):
    """The condition number stopped improving: the stopping rule, carrying its message."""


def _progress(problem: ExcitationProblem, history: list[float], stopping, every: int, log):
    """SLSQP's callback: logs every ``every`` iterations and raises :class:`_Settled` where
    the best condition number fell by less than ``tolerance`` over ``window`` iterations."""
    tolerance, window = stopping

    def progress(zk: np.ndarray) -> None:
        history.append(problem.best)  # log cond of the best point within the limits so far
        if len(history) % every == 0:
            log(f"  iteration {len(history)}: cond {np.exp(problem.best):.6g}")
        if len(history) > window and np.isfinite(history[-1 - window]):
            gained = 1.0 - np.exp(history[-1] - history[-1 - window])  # fraction of cond
            if gained < tolerance:
                raise _Settled(
                    f"the condition number fell by {100 * gained:.2g} % over the last {window} "
                    f"iterations (< {100 * tolerance:g} %)"
                )

    return progress
