"""Forces of a simulation: constants, expressions (strings or sympy, checked), callables and
controllers are read by forces_from, and every form drives the same motion."""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp

from robomodel.description.robot_file import load_robot
from robomodel.studies.forces import SimulationError, forces_from
from robomodel.studies.simulation import simulate


def test_force_forms_agree(mp5_compiled):
    model = mp5_compiled
    exprs = simulate(model, ["6000*sin(t)", 1000, 700, "-10*qd4", 0.01], 1.0, samples=11)

    def fn(t, q, qd):
        return np.array([6000 * np.sin(t), 1000, 700, -10 * qd[3], 0.01])

    class Damper:
        def force(self, t, q, qd):
            return fn(t, q, qd)

    call = simulate(model, fn, 1.0, samples=11)
    ctrl = simulate(model, Damper(), 1.0, samples=11)
    py = simulate(model, ["6000*sin(t)", 1000, 700, "-10*qd4", 0.01], 1.0, samples=11,
                  engine="python")  # fmt: skip
    for other in (call, ctrl, py):
        assert np.max(np.abs(other.q - exprs.q)) <= 1e-9 * np.max(np.abs(exprs.q))
    assert np.allclose(exprs.tau[:, 0], 6000 * np.sin(exprs.t), rtol=0, atol=1e-9)


def test_forces_from_reads_constants_and_expressions():
    robot = load_robot("mp5")
    assert forces_from("1,2,3,4,5", robot).kind == "constant"
    spec = forces_from([1, "2*t", 3, "qd1", 5], robot)
    assert spec.kind == "expression"
    assert spec.value[1] == 2 * sp.Symbol("t", real=True)


def test_sympy_expressions_are_accepted_and_checked():
    robot = load_robot("mp5")
    q1, qd4 = robot.q[0], robot.qd[3]
    spec = forces_from([sp.sin(q1), 0, 700, -10 * qd4, 0], robot)
    assert spec.kind == "expression"
    with pytest.raises(SimulationError, match="unknown symbols z"):
        forces_from([sp.Symbol("z"), 0, 0, 0, 0], robot)
