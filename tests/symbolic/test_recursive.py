"""The symbolic recursive Newton–Euler pass and articulated-body algorithm against the numeric
chain (robomodel.compiled.newton_euler) and against the Lagrange model; the shape of their code
(linear
size, exact zeros, no leftovers of zero velocities or accelerations); and the C kernels that
code generation takes from them."""

from __future__ import annotations

import re
from functools import cache

import numpy as np
import pytest
import sympy as sp
from robots import random_robot

from robomodel.compiled import kernel_cache as build
from robomodel.compiled.codegen import kernel_source, module_source, operation_count
from robomodel.compiled.fallback import NumericModel
from robomodel.compiled.model import compile_model
from robomodel.compiled.newton_euler import Chain
from robomodel.description.robot import Robot
from robomodel.description.robot_file import load_robot, parse_robot
from robomodel.symbolic.lagrange import SymbolicModel
from robomodel.symbolic.recursive import (
    AbaCode,
    RneaCode,
    SingularChainError,
    forward_dynamics,
    inverse_dynamics,
)

RTOL = 1e-10
# Random sizes 1..7 plus seven-link ones: revolute and prismatic joints, signs, offsets.
CHAIN_ROBOTS = [(seed, None) for seed in range(12)] + [(seed, 7) for seed in range(100, 104)]
# Robots whose Lagrange derivation is cheap (as in test_pinocchio_oracle).
LAGRANGE_ROBOTS = ["mp5", (5, 2), (8, 3), (3, 4), (6, 5)]


def _robot(key) -> Robot:
    return load_robot("mp5").resolved() if key == "mp5" else random_robot(*key).resolved()


def _function(code: RneaCode, robot: Robot):
    """τ(q, q̇, q̈) as a Python function evaluating the named intermediates in order."""
    return sp.lambdify(
        (robot.q, robot.qd, robot.qdd),
        list(code.tau),
        modules="math",
        cse=lambda exprs: (list(code.definitions), exprs),
    )


def _states(robot: Robot, seed: int, count: int = 4):
    """Random ``(q, qd, qdd)``: revolute angles in (-π, π), prismatic shifts in (-1, 1) m."""
    rng = np.random.default_rng(seed)
    span = np.array([np.pi if j.kind == "revolute" else 1.0 for j in robot.joints])
    for _ in range(count):
        q = rng.uniform(-1, 1, robot.dof) * span
        yield q, rng.uniform(-2, 2, robot.dof), rng.uniform(-5, 5, robot.dof)


def _assert_close(actual, expected, what: str) -> None:
    actual, expected = np.asarray(actual, dtype=float), np.asarray(expected, dtype=float)
    scale = max(1.0, float(np.max(np.abs(expected))))
    err = float(np.max(np.abs(actual - expected)))
    assert err <= RTOL * scale, f"{what}: error {err:.3g} (scale {scale:.3g})"


@cache
def _lagrange(key) -> NumericModel:
    mode = "fourier" if key == "mp5" else "none"
    return NumericModel(SymbolicModel(_robot(key), simplify=mode))


@cache
def _code(key, bias: bool = False) -> RneaCode:
    robot = _robot(key)
    return inverse_dynamics(robot, qdd=[0] * robot.dof if bias else None)


@pytest.mark.parametrize("key", CHAIN_ROBOTS, ids=str)
def test_tau_matches_the_numeric_chain(key):
    robot = _robot(key)
    chain = Chain.from_robot(robot)
    tau = _function(_code(key), robot)
    for q, qd, qdd in _states(robot, seed=1):
        _assert_close(tau(q, qd, qdd), chain.inverse_dynamics(q, qd, qdd), f"{key} τ")


@pytest.mark.parametrize("key", CHAIN_ROBOTS[:6], ids=str)
def test_bias_and_gravity_by_zeros_and_without_gravity(key):
    robot = _robot(key)
    n, chain = robot.dof, Chain.from_robot(robot)
    zeros = [0] * n
    bias = _function(_code(key, bias=True), robot)
    gravity = _function(inverse_dynamics(robot, qd=zeros, qdd=zeros), robot)
    free = _function(inverse_dynamics(robot, gravity=False), robot)
    for q, qd, qdd in _states(robot, seed=2):
        _assert_close(bias(q, qd, qdd), chain.bias(q, qd), f"{key} h")
        _assert_close(gravity(q, qd, qdd), chain.bias(q, np.zeros(n)), f"{key} g")
        expected = chain.inverse_dynamics(q, qd, qdd, gravity=False)
        _assert_close(free(q, qd, qdd), expected, f"{key} τ without gravity")


@pytest.mark.parametrize("key", LAGRANGE_ROBOTS, ids=str)
def test_tau_equals_the_lagrange_model(key):
    robot = _robot(key)
    lagrange = _lagrange(key)
    tau = _function(_code(key), robot)
    for q, qd, qdd in _states(robot, seed=3):
        _assert_close(tau(q, qd, qdd), lagrange.inverse_dynamics(q, qd, qdd), f"{key} M q̈ + h")


def test_expressions_replace_the_names():
    robot = _robot((5, 2))
    code = _code((5, 2))
    names = {name for name, _ in code.definitions}
    full = code.expressions()
    assert not set().union(*(e.free_symbols for e in full)) & names
    expanded = sp.lambdify((robot.q, robot.qd, robot.qdd), full, modules="math")
    values = _function(code, robot)
    for q, qd, qdd in _states(robot, seed=4):
        _assert_close(expanded(q, qd, qdd), values(q, qd, qdd), "expanded")


def test_zero_rates_leave_no_trace_and_names_are_prefixed():
    robot = _robot((0, 7))
    code = inverse_dynamics(robot, qdd=[0] * 7, prefix="_b")
    used = set().union(*(v.free_symbols for _, v in code.definitions))
    assert not used & set(robot.qdd)
    assert used - {name for name, _ in code.definitions} <= set(robot.q) | set(robot.qd)
    assert all(str(name).startswith("_b") for name, _ in code.definitions)
    gravity = inverse_dynamics(robot, qd=[0] * 7, qdd=[0] * 7)
    assert set().union(*(v.free_symbols for _, v in gravity.definitions)) - {
        name for name, _ in gravity.definitions
    } <= set(robot.q)


def test_axis_aligned_constants_are_exact():
    # mp5's rotations are multiples of π/2: their float residues must not survive as
    # products with 6e-17, which would cost operations and leave zeros that are not zero.
    code = _code("mp5")
    floats = [float(x) for _, v in code.definitions for x in v.atoms(sp.Float)]
    assert all(abs(x) > 1e-12 and abs(abs(x) - 1) > 1e-12 for x in floats), floats
    assert all(v != 0 for _, v in code.definitions)


def test_size_is_linear_and_smaller_than_christoffel_for_a_skew_arm():
    robot = _robot((0, 7))
    model = SymbolicModel(robot, simplify="none")
    lagrange = model._C_canonical * sp.Matrix(model.qd) + model._g_canonical
    rnea = _code((0, 7), bias=True)
    ours = operation_count(rnea.tau, rnea.definitions)
    theirs = operation_count(list(lagrange), model.definitions)
    assert ours * 4 < theirs, (ours, theirs)
    per_link = [len(inverse_dynamics(random_robot(100, n)).definitions) / n for n in (3, 7)]
    assert per_link[1] < 1.5 * per_link[0], per_link  # O(n): a fixed cost per link


def test_bad_input_is_refused():
    with pytest.raises(ValueError, match="a2"):
        inverse_dynamics(load_robot("mp5", symbolic=["a2"]))
    with pytest.raises(ValueError, match="5 entries"):
        inverse_dynamics(load_robot("mp5"), qdd=[0] * 4)


def _bias_kernel(code: str) -> str:
    start = code.index("void k_bias(")
    return code[start : code.index("\n}\n", start)]


@cache
def _kernels(key, recursive: bool | None = None) -> str:
    mode = "fourier" if key == "mp5" else "none"
    return kernel_source(SymbolicModel(_robot(key), simplify=mode), recursive=recursive)


def test_code_generation_takes_the_shorter_formulation():
    # mp5's canonical Lagrange bias is a handful of terms: it stays; a skew arm's does not.
    mp5 = _kernels("mp5")
    assert not re.search(r"const double h\d+ =", _bias_kernel(mp5))
    assert "k_bias(q, qd, out);" in mp5  # inverse dynamics as M q̈ + h
    skew = _kernels((8, 3))
    assert re.search(r"const double h\d+ =", _bias_kernel(skew))
    assert re.search(r"const double r\d+ =", skew)  # inverse dynamics by Newton–Euler
    assert "k_bias(q, qd, out);" not in skew


def test_forced_newton_euler_kernels_agree_with_the_default(tmp_path):
    # Newton–Euler C for an axis-aligned robot (not the default there) against Lagrange C;
    # forward dynamics by the articulated-body kernels against M, h and Cholesky.
    if build.compiler() is None:
        pytest.skip("no C compiler")
    robot = _robot("mp5")
    model = SymbolicModel(robot)
    name = "_robomodel_test_rnea_mp5"
    forced = build.build_module(name, module_source(model, name, recursive=True), tmp_path)
    default = compile_model(robot)
    rng = np.random.default_rng(5)
    q, qd, qdd = (rng.uniform(-2, 2, (21, 5)) for _ in range(3))  # pairs, and one alone
    _assert_close(forced.bias(q, qd), default.bias(q, qd), "h")
    _assert_close(forced.inverse_dynamics(q, qd, qdd), default.inverse_dynamics(q, qd, qdd), "τ")
    _assert_close(forced.forward_dynamics(q, qd, qdd), default.forward_dynamics(q, qd, qdd), "q̈")


# ---- the articulated-body algorithm -------------------------------------------------------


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
    robot = _robot(key)
    code = forward_dynamics(robot)
    return code, _accelerations(code, robot)


@pytest.mark.parametrize("key", CHAIN_ROBOTS, ids=str)
def test_aba_matches_the_numeric_chain(key):
    robot = _robot(key)
    n, chain = robot.dof, Chain.from_robot(robot)
    _, values = _aba(key)
    for q, qd, tau in _states(robot, seed=6, count=2):
        out = values(q, qd, tau)
        _assert_close(out[:n], chain.forward_dynamics(q, qd, tau), f"{key} q̈")
        # M = Lᵀ D L with L unit triangular: the pivots multiply to det M.
        mass = chain.mass_matrix(q)
        assert min(out[n:]) > 0
        assert np.isclose(np.prod(out[n:]), np.linalg.det(mass), rtol=1e-9), key


@pytest.mark.parametrize("key", LAGRANGE_ROBOTS[:3], ids=str)
def test_aba_equals_the_lagrange_model(key):
    robot = _robot(key)
    n, lagrange = robot.dof, _lagrange(key)
    _, values = _aba(key)
    for q, qd, tau in _states(robot, seed=7, count=3):
        expected = np.linalg.solve(lagrange.mass_matrix(q), tau - lagrange.bias(q, qd))
        _assert_close(values(q, qd, tau)[:n], expected, f"{key} M⁻¹ (τ - h)")


def test_aba_without_gravity_velocities_or_forces():
    robot = _robot((7, None))
    n, chain = robot.dof, Chain.from_robot(robot)
    zeros = [0] * n
    free = _accelerations(forward_dynamics(robot, gravity=False), robot)
    still = forward_dynamics(robot, qd=zeros, tau=zeros, prefix="_s")
    used = set().union(*(v.free_symbols for _, v in still.definitions))
    assert used - {name for name, _ in still.definitions} <= set(robot.q)
    assert all(str(name).startswith("_s") for name, _ in still.definitions)
    resting = _accelerations(still, robot)
    for q, qd, tau in _states(robot, seed=8, count=2):
        expected = np.linalg.solve(
            chain.mass_matrix(q), tau - chain.inverse_dynamics(q, qd, np.zeros(n), gravity=False)
        )
        _assert_close(free(q, qd, tau)[:n], expected, "q̈ without gravity")
        expected = -np.linalg.solve(chain.mass_matrix(q), chain.bias(q, np.zeros(n)))
        _assert_close(resting(q, qd, tau)[:n], expected, "q̈ at rest, no forces")


def test_aba_size_is_linear_and_below_the_cholesky_route_for_a_skew_arm():
    code, _ = _aba((100, 7))
    robot = _robot((100, 7))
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
    # mp5's M, h and a 5x5 Cholesky solve are ~110 operations, its ABA ~200: Cholesky stays.
    mp5 = _kernels("mp5")
    assert "ROBOMODEL_ABA" not in mp5 and "k_forward" not in mp5
    skew = _kernels((8, 3))
    assert "#define ROBOMODEL_ABA 1" in skew
    forward = _forward_kernels(skew)
    assert re.search(r"const double f\d+ = ", forward)
    assert re.search(r"const pair_t \w+ = pair_(cos|sin)\(", forward)
    assert "tau[2]" in forward and "pivot[2] = " in forward
    assert "#define ROBOMODEL_ABA 1" in _kernels((5, 2))
    assert "k_forward" not in _kernels((5, 2), recursive=False)


def test_compiled_aba_reports_a_singular_state_and_batches_exactly(tmp_path):
    if build.compiler() is None:
        pytest.skip("no C compiler")
    robot = parse_robot(_massless_tip_data())
    model = SymbolicModel(robot)
    name = "_robomodel_test_aba_singular"
    source = module_source(model, name, recursive=True)
    assert "#define ROBOMODEL_ABA 1" in source
    m = build.build_module(name, source, tmp_path)
    with pytest.raises(ValueError, match="not positive definite at this state"):
        m.forward_dynamics(np.zeros(2), np.zeros(2), np.ones(2))
    rng = np.random.default_rng(9)
    q, qd, tau = (rng.uniform(-2, 2, (5, 2)) for _ in range(3))
    lagrange = NumericModel(model)
    for k in range(5):  # the state-by-state kernel, away from the singular states
        expected = lagrange.forward_dynamics(q[k], qd[k], tau[k])
        _assert_close(m.forward_dynamics(q[k], qd[k], tau[k]), expected, "q̈")
    batch = m.forward_dynamics(q, qd, tau)  # two states at a time, the last one alone
    assert np.array_equal(batch, [m.forward_dynamics(*x) for x in zip(q, qd, tau, strict=True)])
    # Singular: the first or the second of a pair, the odd one out, both of a pair.
    for singular, first in (((0,), 0), ((1,), 1), ((4,), 4), ((2, 3), 2), ((3, 4), 3)):
        bad = q.copy()
        bad[list(singular)] = 0.0
        with pytest.raises(ValueError, match=f"at state {first}$"):
            m.forward_dynamics(bad, qd, tau)
