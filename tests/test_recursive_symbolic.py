"""The symbolic recursive Newton–Euler pass against the numeric one (robomodel.recursive) and
against the Lagrange model, and the shape of its code: linear size, exact zeros, no leftovers
of zero velocities or accelerations."""

from __future__ import annotations

import re
from functools import cache

import numpy as np
import pytest
import sympy as sp
from robots import random_robot

from robomodel import build
from robomodel.codegen import kernel_source, module_source, operation_count
from robomodel.compiled import compile_model
from robomodel.description import Robot
from robomodel.dynamics import SymbolicModel
from robomodel.numeric import NumericModel
from robomodel.recursive import Chain
from robomodel.recursive_symbolic import RneaCode, inverse_dynamics
from robomodel.robotfile import load_robot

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
    mode = "fourier" if key == "mp5" else "none"
    lagrange = NumericModel(SymbolicModel(robot, simplify=mode))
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


def test_code_generation_takes_the_shorter_formulation():
    # mp5's canonical Lagrange bias is a handful of terms: it stays; a skew arm's does not.
    mp5 = kernel_source(SymbolicModel(_robot("mp5")))
    assert not re.search(r"const double h\d+ =", _bias_kernel(mp5))
    assert "k_bias(q, qd, out);" in mp5  # inverse dynamics as M q̈ + h
    skew = kernel_source(SymbolicModel(_robot((8, 3)), simplify="none"))
    assert re.search(r"const double h\d+ =", _bias_kernel(skew))
    assert re.search(r"const double r\d+ =", skew)  # inverse dynamics by Newton–Euler
    assert "k_bias(q, qd, out);" not in skew


def test_forced_newton_euler_kernels_agree_with_the_default(tmp_path):
    # Newton–Euler C for an axis-aligned robot (not the default there) against Lagrange C.
    if build.compiler() is None:
        pytest.skip("no C compiler")
    robot = _robot("mp5")
    model = SymbolicModel(robot)
    name = "_robomodel_test_rnea_mp5"
    forced = build.build_module(name, module_source(model, name, recursive=True), tmp_path)
    default = compile_model(robot)
    rng = np.random.default_rng(5)
    q, qd, qdd = (rng.uniform(-2, 2, (20, 5)) for _ in range(3))
    _assert_close(forced.bias(q, qd), default.bias(q, qd), "h")
    _assert_close(forced.inverse_dynamics(q, qd, qdd), default.inverse_dynamics(q, qd, qdd), "τ")
    _assert_close(forced.forward_dynamics(q, qd, qdd), default.forward_dynamics(q, qd, qdd), "q̈")
