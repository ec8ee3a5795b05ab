"""Force expressions compiled to C: one capsule per set of expressions, and the integrator
driven by it moves the robot as under the same forces given as constants."""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp

from robomodel.compiled.force_module import TIME, compile_forces
from robomodel.compiled.integrator import ForceKind, Status
from robomodel.compiled.model import compile_model
from robomodel.description.robot_file import load_robot


def _run(model, force, kind):
    n = model.n
    inf = np.full(n, np.inf)
    return model.integrator(
        y0=np.zeros(2 * n + 1), t_eval=np.linspace(0.0, 1.0, 11), t_end=1.0, rtol=1e-10,
        atol=1e-12, max_step=np.inf, first_step=0.0, dt=0.0, every=1, force=force,
        force_kind=kind, lower=-inf, upper=inf, velocity=inf, force_limit=inf,
        progress=None, progress_steps=64,
    )  # fmt: skip


def test_compiled_forces_drive_the_integrator_like_constants():
    model = compile_model(load_robot("pendulum2"))
    if model.integrator is None:
        pytest.skip("no C compiler: no compiled integrator")
    capsule = compile_forces(model, [sp.Float(0.5), sp.Float(-0.25)])
    assert compile_forces(model, [sp.Float(0.5), sp.Float(-0.25)]) is capsule  # built once
    by_c = _run(model, capsule, ForceKind.C)
    by_constant = _run(model, np.array([0.5, -0.25]), ForceKind.CONSTANT)
    assert by_c["status"] == by_constant["status"] == Status.COMPLETED
    assert np.array_equal(by_c["y"], by_constant["y"])


def test_compiled_forces_see_time_and_state():
    model = compile_model(load_robot("pendulum2"))
    if model.integrator is None:
        pytest.skip("no C compiler: no compiled integrator")
    qd1 = model.robot.qd[0]
    capsule = compile_forces(model, [sp.sin(TIME) - qd1, sp.Integer(0)])
    raw = _run(model, capsule, ForceKind.C)
    python = _run(model, lambda t, q, qd: np.array([np.sin(t) - qd[0], 0.0]), ForceKind.PYTHON)
    assert raw["status"] == Status.COMPLETED
    assert np.allclose(raw["Q"], python["Q"], rtol=0, atol=1e-12)
    assert np.allclose(raw["y"], python["y"], rtol=0, atol=1e-12)
