"""The symbolic recursive Newton–Euler pass (robomodel.symbolic.newton_euler) against the
numeric chain (robomodel.numeric.newton_euler_numeric) and against the Lagrange model; the
shape of its code (linear size, exact zeros, no leftovers of zero velocities or
accelerations); and the C kernels that code generation takes from it."""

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
from robomodel.compiled.model import compile_model
from robomodel.compiled.runtime import bind
from robomodel.description.robot import Robot
from robomodel.description.robot_file import load_robot
from robomodel.numeric.newton_euler_numeric import Chain
from robomodel.symbolic.lagrange import SymbolicModel
from robomodel.symbolic.newton_euler import RneaCode, inverse_dynamics


def _function(code: RneaCode, robot: Robot):
    """τ(q, q̇, q̈) as a Python function evaluating the named intermediates in order."""
    return sp.lambdify(
        (robot.q, robot.qd, robot.qdd),
        list(code.tau),
        modules="math",
        cse=lambda exprs: (list(code.definitions), exprs),
    )


@cache
def _code(key, bias: bool = False) -> RneaCode:
    robot = robot_of(key)
    return inverse_dynamics(robot, qdd=[0] * robot.dof if bias else None)


@pytest.mark.parametrize("key", CHAIN_ROBOTS, ids=str)
def test_tau_matches_the_numeric_chain(key):
    robot = robot_of(key)
    chain = Chain.from_robot(robot)
    tau = _function(_code(key), robot)
    for q, qd, qdd in states(robot, seed=1):
        assert_close(tau(q, qd, qdd), chain.inverse_dynamics(q, qd, qdd), f"{key} τ")


@pytest.mark.parametrize("key", CHAIN_ROBOTS[:6], ids=str)
def test_bias_and_gravity_by_zeros_and_without_gravity(key):
    robot = robot_of(key)
    n, chain = robot.dof, Chain.from_robot(robot)
    zeros = [0] * n
    bias = _function(_code(key, bias=True), robot)
    gravity = _function(inverse_dynamics(robot, qd=zeros, qdd=zeros), robot)
    free = _function(inverse_dynamics(robot, gravity=False), robot)
    for q, qd, qdd in states(robot, seed=2):
        assert_close(bias(q, qd, qdd), chain.bias(q, qd), f"{key} h")
        assert_close(gravity(q, qd, qdd), chain.bias(q, np.zeros(n)), f"{key} g")
        expected = chain.inverse_dynamics(q, qd, qdd, gravity=False)
        assert_close(free(q, qd, qdd), expected, f"{key} τ without gravity")


@pytest.mark.parametrize("key", LAGRANGE_ROBOTS, ids=str)
def test_tau_equals_the_lagrange_model(key):
    robot = robot_of(key)
    lagrange = lagrange_of(key)
    tau = _function(_code(key), robot)
    for q, qd, qdd in states(robot, seed=3):
        assert_close(tau(q, qd, qdd), lagrange.inverse_dynamics(q, qd, qdd), f"{key} M q̈ + h")


def test_expressions_replace_the_names():
    robot = robot_of((5, 2))
    code = _code((5, 2))
    names = {name for name, _ in code.definitions}
    full = code.expressions()
    assert not set().union(*(e.free_symbols for e in full)) & names
    expanded = sp.lambdify((robot.q, robot.qd, robot.qdd), full, modules="math")
    values = _function(code, robot)
    for q, qd, qdd in states(robot, seed=4):
        assert_close(expanded(q, qd, qdd), values(q, qd, qdd), "expanded")


def test_zero_rates_leave_no_trace_and_names_are_prefixed():
    robot = robot_of((0, 7))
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
    robot = robot_of((0, 7))
    model = SymbolicModel(robot, simplify="none")
    exprs = model.expression_set()
    lagrange = exprs.coriolis * sp.Matrix(model.qd) + exprs.gravity
    rnea = _code((0, 7), bias=True)
    ours = operation_count(rnea.tau, rnea.definitions)
    theirs = operation_count(list(lagrange), list(exprs.definitions))
    assert ours * 4 < theirs, (ours, theirs)
    per_link = [len(inverse_dynamics(random_robot(100, n)).definitions) / n for n in (3, 7)]
    assert per_link[1] < 1.5 * per_link[0], per_link  # O(n): a fixed cost per link


def test_parameters_left_symbolic_stay_symbols_in_the_pass():
    # A compiled model's run-time parameters: the pass keeps a2 (m) and m5 (kg) as symbols,
    # and at their values it is the numeric pass to round-off.
    robot = load_robot("mp5", symbolic=["a2", "m5"])
    code = inverse_dynamics(robot)
    a2, m5 = sp.Symbol("a2", real=True), sp.Symbol("m5", real=True)
    free = set().union(*(sp.sympify(e).free_symbols for _, e in code.definitions))
    assert {a2, m5} <= free
    numeric = _function(inverse_dynamics(load_robot("mp5")), load_robot("mp5"))
    r = robot.resolved()
    at = sp.lambdify(
        (r.q, r.qd, r.qdd, (a2, m5)),
        list(code.tau),
        modules="math",
        cse=lambda exprs: (list(code.definitions), exprs),
    )
    rng = np.random.default_rng(3)
    for q, qd, qdd in rng.normal(size=(5, 3, 5)):
        # mp5.toml's values: a2 = 0.20 m, m5 = 20 kg
        expected = np.array(numeric(q, qd, qdd))
        got = np.array(at(q, qd, qdd, (0.2, 20.0)))
        assert np.allclose(got, expected, rtol=1e-12, atol=1e-9)


def test_bad_input_is_refused():
    with pytest.raises(ValueError, match="5 entries"):
        inverse_dynamics(load_robot("mp5"), qdd=[0] * 4)


def _bias_kernel(code: str) -> str:
    start = code.index("void k_bias(")
    return code[start : code.index("\n}\n", start)]


def test_code_generation_takes_the_shorter_formulation():
    # mp5's canonical Lagrange bias is a handful of terms: it stays; a skew arm's does not.
    mp5 = kernels("mp5")
    assert not re.search(r"const double h\d+ =", _bias_kernel(mp5))
    assert "k_bias(q, qd, out);" in mp5  # inverse dynamics as M q̈ + h
    skew = kernels((8, 3))
    # a skew arm's bias is its Newton–Euler velocity terms plus its Newton–Euler gravity
    assert "k_velocity(q, qd, out);" in _bias_kernel(skew)
    start = skew.index("void k_velocity(")
    assert re.search(r"const double v\d+ =", skew[start : skew.index("\n}\n", start)])
    assert re.search(r"const double r\d+ =", skew)  # inverse dynamics by Newton–Euler
    assert "k_bias(q, qd, out);" not in skew


def test_forced_newton_euler_kernels_agree_with_the_default(tmp_path):
    # Newton–Euler C for an axis-aligned robot (not the default there) against Lagrange C;
    # forward dynamics by the articulated-body kernels against M, h and Cholesky.
    if build.compiler() is None:
        pytest.skip("no C compiler")
    robot = robot_of("mp5")
    model = SymbolicModel(robot)
    name = "_robomodel_test_rnea_mp5"
    forced = bind(build.build_module(name, module_source(model, name, recursive=True), tmp_path))
    default = compile_model(robot)
    rng = np.random.default_rng(5)
    q, qd, qdd = (rng.uniform(-2, 2, (21, 5)) for _ in range(3))  # pairs, and one alone
    assert_close(forced.bias(q, qd), default.bias(q, qd), "h")
    assert_close(forced.inverse_dynamics(q, qd, qdd), default.inverse_dynamics(q, qd, qdd), "τ")
    assert_close(forced.forward_dynamics(q, qd, qdd), default.forward_dynamics(q, qd, qdd), "q̈")
