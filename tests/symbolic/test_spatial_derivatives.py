"""The composite-body derivatives of the inverse dynamics
(robomodel.symbolic.spatial_derivatives) against the second algorithm, forward mode through
the Newton–Euler pass (robomodel.symbolic.derivatives), central differences of the numeric
Newton–Euler and Pinocchio's analytical derivatives (friction added); run-time parameters;
and the operation counts that make the compiled module take them."""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp
from derivative_cases import (
    evaluate_code,
    numeric_derivatives,
    pinocchio_derivatives,
    robot,
    states,
)
from urdf_arms import relative_error

from robomodel.compiled.kernel_plan import Kernel
from robomodel.description.robot_file import load_robot
from robomodel.symbolic import derivatives, spatial_derivatives

pytest.importorskip("pinocchio")

TOL = 1e-10  # relative to the largest entry (at least 1)


def _gravity(r):
    zero = [0] * r.dof
    return spatial_derivatives.inverse_dynamics_derivatives(r, qd=zero, qdd=zero, friction=False)


@pytest.mark.parametrize("key", ["pendulum2", "mp5", "mp5-drives"])
def test_against_forward_mode_differences_and_pinocchio(key):
    r = robot(key)
    ours = spatial_derivatives.inverse_dynamics_derivatives(r)
    forward = derivatives.inverse_dynamics_derivatives(r)
    gravity = _gravity(r)
    for q, qd, qdd in states(r.dof, count=2):
        got = evaluate_code(r, ours, q, qd, qdd)
        other = evaluate_code(r, forward, q, qd, qdd)
        dg = evaluate_code(r, gravity, q, qd, qdd)["q"]
        for w in ("q", "qd"):
            assert relative_error(got[w], other[w]) < 1e-12, w
        for ref in (numeric_derivatives(r, q, qd, qdd), pinocchio_derivatives(r, q, qd, qdd)):
            assert relative_error(got["q"], ref["dtau_dq"]) < TOL
            assert relative_error(got["qd"], ref["dtau_dqd"]) < TOL
            assert relative_error(dg, ref["dg_dq"]) < TOL


def test_gravity_derivative_is_symmetric():
    """∂g/∂q is the Hessian of the potential: symmetric, which neither formula makes so
    by construction (j ≤ i and j > i come from different vectors)."""
    r = robot("pendulum2")  # a double pendulum: g depends on both angles
    dg = evaluate_code(r, _gravity(r), *states(r.dof, count=1, seed=11)[0])["q"]
    assert np.max(np.abs(dg - dg.T)) < 1e-12 * max(1.0, np.max(np.abs(dg)))
    assert np.max(np.abs(dg)) > 1.0  # N·m/rad: not trivially symmetric


def test_run_time_parameters_stay_symbols():
    """With a payload mass and a link length left symbolic, the derivatives are
    expressions of them; at the file's values they are the folded robot's."""
    template = load_robot("mp5").with_parameters(symbolic=["m5", "a4"])
    code = spatial_derivatives.inverse_dynamics_derivatives(template)
    m5, a4 = sp.Symbol("m5", real=True), sp.Symbol("a4", real=True)
    names = set().union(*(e.free_symbols for _, e in code.definitions))
    assert {m5, a4} <= names
    values = {"m5": 31.5, "a4": 0.45}
    folded = load_robot("mp5", values=values).resolved()
    q, qd, qdd = states(5, count=1, seed=2)[0]
    fixed = {m5: sp.Float(values["m5"]), a4: sp.Float(values["a4"])}
    bound = type(code)(
        tuple((s, e.xreplace(fixed)) for s, e in code.definitions),
        {k: tuple(tuple(sp.sympify(e).xreplace(fixed) for e in row) for row in rows)
         for k, rows in code.jacobians.items()},
    )  # fmt: skip
    got = evaluate_code(template.resolved(), bound, q, qd, qdd)
    ref = numeric_derivatives(folded, q, qd, qdd)
    assert relative_error(got["q"], ref["dtau_dq"]) < TOL
    assert relative_error(got["qd"], ref["dtau_dqd"]) < TOL


def _operations(code) -> int:
    outputs = code.outputs("q", "dq") + code.outputs("qd", "dqd")
    return Kernel(outputs, code.definitions, regroup=False).operations


@pytest.mark.parametrize("key", ["mp5-drives", pytest.param("panda-hand", marks=pytest.mark.slow)])
def test_fewer_operations_than_forward_mode(key):
    """Why the compiled module takes these (its docstring's table): well under forward
    mode's count after cse."""
    r = robot(key)
    ours = _operations(spatial_derivatives.inverse_dynamics_derivatives(r))
    forward = _operations(derivatives.inverse_dynamics_derivatives(r))
    assert ours < 0.65 * forward, (ours, forward)


def test_coriolis_is_half_the_velocity_derivative_and_the_plan_takes_it():
    """C = ½ ∂h/∂q̇ (h the velocity terms) is the Christoffel C of the Lagrange model (mp5's
    symbolic C, exactly the same numbers up to round-off), and the kernel plan takes it for
    a general arm: far fewer operations than polarizing h (2n Newton–Euler passes)."""
    from robomodel.compiled.kernel_plan import plan_kernels
    from robomodel.numeric.lambdified_model import NumericModel
    from robomodel.symbolic.lagrange import SymbolicModel

    r = robot("mp5-drives")
    code = spatial_derivatives.coriolis_matrix(r)
    lagrange = NumericModel(SymbolicModel(r))
    for q, qd, qdd in states(r.dof, count=2, seed=9):
        c = evaluate_code(r, code, q, qd, qdd)["qd"]
        assert relative_error(c, lagrange.coriolis_matrix(q, qd)) < 1e-12
    general = SymbolicModel(robot("puma560"), simplify="none")
    plan = plan_kernels(general)
    n = plan.n
    ours = spatial_derivatives.coriolis_matrix(general.robot)
    outputs = [(("out", i * n + j), e) for i, row in enumerate(ours.jacobians["qd"])
               for j, e in enumerate(row)]  # fmt: skip
    assert plan.coriolis.operations == Kernel(outputs, ours.definitions, regroup=False).operations
    assert plan.coriolis.operations * 3 < 2 * n * plan.velocity.operations
    lagrange_plan = plan_kernels(SymbolicModel(robot("mp5")))  # its folded C is shorter
    assert lagrange_plan.coriolis.operations < 60
