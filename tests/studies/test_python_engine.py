"""The Python engine: the compiled integrator's algorithm with scipy's DOP853, for models
without a compiled integrator and for engine="python"."""

from __future__ import annotations

from functools import cache

import numpy as np
from robots import random_robot

from robomodel.compiled.model import compile_model
from robomodel.studies.simulation import simulate

PAPER_FORCES = [6000, 1000, 700, 900, 0.01]


@cache
def _random(seed, n):
    return compile_model(random_robot(seed, n))


def test_compiled_integrator_matches_scipy_dop853_stepping(mp5_compiled):
    model = mp5_compiled
    a = simulate(model, PAPER_FORCES, 1.0, samples=11)
    b = simulate(model, PAPER_FORCES, 1.0, samples=11, engine="python")
    assert a.stats["rhs_evaluations"] == b.stats["rhs_evaluations"]  # the same algorithm
    assert np.max(np.abs(a.q - b.q)) <= 1e-9 * np.max(np.abs(b.q))


def test_python_backend_simulates_like_the_compiled_one():
    robot = random_robot(5, 2)
    fast = simulate(_random(5, 2), ["sin(t)", -0.5], 0.5, samples=6)
    slow = simulate(compile_model(robot, backend="python"), ["sin(t)", -0.5], 0.5, samples=6)
    assert slow.settings["engine"] == "python"
    assert np.max(np.abs(slow.q - fast.q)) <= 1e-9 * max(1.0, np.max(np.abs(fast.q)))
