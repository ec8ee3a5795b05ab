"""The symbolic J̇ q̇ by the forward pass (robomodel.symbolic.tool_bias): the same numbers as
the canonical Jacobian differentiated along the motion, for numbers folded in and for
parameters left as symbols."""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp

from robomodel.description.robot_file import load_robot
from robomodel.symbolic.lagrange import SymbolicModel
from robomodel.symbolic.tool_bias import tool_bias_acceleration


def _differentiated(model: SymbolicModel) -> sp.Matrix:
    """Σ_k (∂J/∂q_k q̇_k) q̇ from the canonical Jacobian's expressions."""
    jac = model.expression_set(lagrange=False).jacobian
    rate = sum(
        (jac.diff(qk) * vk for qk, vk in zip(model.q, model.qd, strict=True)), sp.zeros(6, model.n)
    )
    return rate * sp.Matrix(model.qd)


@pytest.mark.parametrize("symbolic", [(), ("a2", "a5")])
def test_the_pass_is_the_jacobian_differentiated(symbolic):
    robot = load_robot("mp5", symbolic=list(symbolic))
    model = SymbolicModel(robot)
    frame = model.expression_set(lagrange=False).frames[-1]
    code = tool_bias_acceleration(model.robot, frame)
    ours, theirs = sp.Matrix(code.expressions()), _differentiated(model)
    params = [sp.Symbol(s, real=True) for s in symbolic]
    args = (*model.q, *model.qd, *params)
    f, g = sp.lambdify(args, ours), sp.lambdify(args, theirs)
    rng = np.random.default_rng(2)
    for _ in range(5):
        x = rng.uniform(-2, 2, len(args))
        np.testing.assert_allclose(
            np.ravel(f(*x)), np.ravel(g(*x)), rtol=0, atol=1e-12, err_msg=str(symbolic)
        )
