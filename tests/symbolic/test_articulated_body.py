"""The symbolic articulated-body algorithm (robomodel.symbolic.articulated_body) against the
numeric chain (robomodel.numeric.newton_euler_numeric) and against the Lagrange model; the
shape of its code (linear size, exact zeros, named intermediates); its refusal of a chain
whose mass matrix is singular everywhere; and the C kernels that code generation takes from
it."""

from __future__ import annotations

import re
from functools import cache

import numpy as np
import pytest
import sympy as sp
from recursive_cases import (
    CHAIN_ROBOTS,
    LAGRANGE_ROBOTS,
    assert_close,
    kernels,
    lagrange_of,
    robot_of,
    states,
)
from robots import random_robot

from robomodel.compiled import kernel_cache as build
from robomodel.compiled.codegen import module_source, operation_count
from robomodel.compiled.runtime import bind
from robomodel.description.robot import Robot
from robomodel.description.robot_file import load_robot, parse_robot
from robomodel.numeric.lambdified_model import NumericModel
from robomodel.numeric.newton_euler_numeric import Chain
from robomodel.symbolic.articulated_body import AbaCode, SingularChainError, forward_dynamics
from robomodel.symbolic.lagrange import SymbolicModel
from robomodel.symbolic.newton_euler import inverse_dynamics


def _accelerations(code: AbaCode, robot: Robot):
    """q̈(q, q̇, τ) and the pivots as a Python function evaluating the names in order."""
    return sp.lambdify(
        (robot.q, robot.qd, robot.forces),
        [*code.qdd, *code.pivots],
        modules="math",
        cse=lambda exprs: (list(code.definitions), exprs),
    )


@cache
def _aba(key):
    robot = robot_of(key)
    code = forward_dynamics(robot)
    return code, _accelerations(code, robot)


@pytest.mark.parametrize("key", CHAIN_ROBOTS, ids=str)
def test_aba_matches_the_numeric_chain(key):
    robot = robot_of(key)
    n, chain = robot.dof, Chain.from_robot(robot)
    _, values = _aba(key)
    for q, qd, tau in states(robot, seed=6, count=2):
        out = values(q, qd, tau)
        assert_close(out[:n], chain.forward_dynamics(q, qd, tau), f"{key} q̈")
        # M = Lᵀ D L with L unit triangular: the pivots multiply to det M.
        mass = chain.mass_matrix(q)
        assert min(out[n:]) > 0
        assert np.isclose(np.prod(out[n:]), np.linalg.det(mass), rtol=1e-9), key


@pytest.mark.parametrize("key", LAGRANGE_ROBOTS[:3], ids=str)
def test_aba_equals_the_lagrange_model(key):
    robot = robot_of(key)
    n, lagrange = robot.dof, lagrange_of(key)
    _, values = _aba(key)
    for q, qd, tau in states(robot, seed=7, count=3):
        expected = np.linalg.solve(lagrange.mass_matrix(q), tau - lagrange.bias(q, qd))
        assert_close(values(q, qd, tau)[:n], expected, f"{key} M⁻¹ (τ - h)")


def test_aba_without_gravity_velocities_or_forces():
    robot = robot_of((7, None))
    n, chain = robot.dof, Chain.from_robot(robot)
    zeros = [0] * n
    free = _accelerations(forward_dynamics(robot, gravity=False), robot)
    still = forward_dynamics(robot, qd=zeros, tau=zeros, prefix="_s")
    used = set().union(*(v.free_symbols for _, v in still.definitions))
    assert used - {name for name, _ in still.definitions} <= set(robot.q)
    assert all(str(name).startswith("_s") for name, _ in still.definitions)
    resting = _accelerations(still, robot)
    for q, qd, tau in states(robot, seed=8, count=2):
        expected = np.linalg.solve(
            chain.mass_matrix(q), tau - chain.inverse_dynamics(q, qd, np.zeros(n), gravity=False)
        )
        assert_close(free(q, qd, tau)[:n], expected, "q̈ without gravity")
        expected = -np.linalg.solve(chain.mass_matrix(q), chain.bias(q, np.zeros(n)))
        assert_close(resting(q, qd, tau)[:n], expected, "q̈ at rest, no forces")


def test_aba_size_is_linear_and_below_the_cholesky_route_for_a_skew_arm():
    code, _ = _aba((100, 7))
    robot = robot_of((100, 7))
    ours = operation_count([*code.qdd, *code.pivots], code.definitions)
    rnea = inverse_dynamics(robot, qdd=[0] * 7, prefix="_h")
    bias = operation_count(rnea.tau, rnea.definitions)
    assert ours < 2 * bias, (ours, bias)  # M alone costs more than h for this arm
    per_link = [len(forward_dynamics(random_robot(100, 3)).definitions) / 3]
    per_link.append(len(code.definitions) / 7)
    assert per_link[1] < 1.6 * per_link[0], per_link  # O(n): a fixed cost per link


def test_aba_constants_of_an_axis_aligned_robot_are_exact():
    code, _ = _aba("mp5")
    floats = [float(x) for _, v in code.definitions for x in v.atoms(sp.Float)]
    assert all(abs(x) > 1e-12 and abs(abs(x) - 1) > 1e-12 for x in floats), floats
    assert all(v != 0 for _, v in code.definitions)


def _massless_tip_data() -> dict:
    # A massless link 1 carrying a point mass on joint 2's arm: at q2 = 0 the mass sits on
    # joint 1's axis, which then moves nothing, so D_1 = 0 and M is singular there only.
    return {
        "name": "pendulum_on_a_massless_turntable",
        "gravity": [0, 0, -9.81],
        "links": [
            {"name": "turntable", "joint": "q1", "transform": "Rz(q1)", "mass": 0,
             "com": [0, 0, 0], "inertia": [0] * 6},
            {"name": "arm", "joint": "q2", "transform": "Rx(q2)", "mass": 1.5,
             "com": [0, 0, 0.5], "inertia": [0] * 6},
        ],
    }  # fmt: skip


def test_aba_refuses_a_pivot_that_is_zero_everywhere():
    data = _massless_tip_data()
    data["links"][1]["mass"] = 0
    with pytest.raises(SingularChainError, match="joint 2: .* no inertia"):
        forward_dynamics(parse_robot(data))


def test_bad_input_to_aba_is_refused():
    with pytest.raises(ValueError, match="a2"):
        forward_dynamics(load_robot("mp5", symbolic=["a2"]))
    with pytest.raises(ValueError, match="5 entries"):
        forward_dynamics(load_robot("mp5"), tau=[0] * 4)


def _forward_kernels(code: str) -> str:
    start = code.index("int k_forward(")
    return code[start:]


def test_code_generation_takes_aba_where_it_is_shorter():
    # mp5's M, h and a 5x5 Cholesky solve are ~110 operations, its ABA ~200: Cholesky stays
    # (the canonical form counts the solve's divisions as one operation each).
    mp5 = kernels("mp5")
    assert "ROBOMODEL_ABA" not in mp5 and "k_forward" not in mp5
    skew = kernels((8, 3))
    assert "#define ROBOMODEL_ABA 1" in skew
    forward = _forward_kernels(skew)
    assert re.search(r"const double f\d+ = ", forward)
    assert re.search(r"lanes_sincos\(q\[\d\], &sin_\d+, &cos_\d+\);", forward)  # four at once
    assert re.search(r"const lanes_t \w+ = ", forward)
    assert "ROBOMODEL_LANES_TARGET int k_forward_lanes(" in forward  # AVX2 on x86-64
    assert "tau[2]" in forward and "pivot[2] = " in forward
    assert "#define ROBOMODEL_ABA 1" in kernels((5, 2))
    assert "k_forward" not in kernels((5, 2), recursive=False)


def test_compiled_aba_reports_a_singular_state_and_batches_exactly(tmp_path):
    if build.compiler() is None:
        pytest.skip("no C compiler")
    robot = parse_robot(_massless_tip_data())
    model = SymbolicModel(robot)
    name = "_robomodel_test_aba_singular"
    source = module_source(model, name, recursive=True)
    assert "#define ROBOMODEL_ABA 1" in source
    m = bind(build.build_module(name, source, tmp_path))
    with pytest.raises(ValueError, match="not positive definite at this state"):
        m.forward_dynamics(np.zeros(2), np.zeros(2), np.ones(2))
    rng = np.random.default_rng(9)
    q, qd, tau = (rng.uniform(-2, 2, (5, 2)) for _ in range(3))
    lagrange = NumericModel(model)
    for k in range(5):  # the state-by-state kernel, away from the singular states
        expected = lagrange.forward_dynamics(q[k], qd[k], tau[k])
        assert_close(m.forward_dynamics(q[k], qd[k], tau[k]), expected, "q̈")
    batch = m.forward_dynamics(q, qd, tau)  # two states at a time, the last one alone
    assert np.array_equal(batch, [m.forward_dynamics(*x) for x in zip(q, qd, tau, strict=True)])
    # Singular: the first or the second of a pair, the odd one out, both of a pair.
    for singular, first in (((0,), 0), ((1,), 1), ((4,), 4), ((2, 3), 2), ((3, 4), 3)):
        bad = q.copy()
        bad[list(singular)] = 0.0
        with pytest.raises(ValueError, match=f"at state {first}$"):
            m.forward_dynamics(bad, qd, tau)
