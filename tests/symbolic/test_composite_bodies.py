"""M(q) by the symbolic composite-rigid-body algorithm (robomodel.symbolic.composite_bodies)
against the numeric chain (robomodel.numeric.newton_euler_numeric) and Pinocchio's ``crba``
at random states; its run-time parameters; and the kernel plan's choice of it by operation
count (robomodel.compiled.kernel_plan)."""

from __future__ import annotations

import warnings
from functools import cache

import numpy as np
import pinocchio as pin
import pytest
import sympy as sp
from drives import with_drives
from pinocchio_builder import pinocchio_model
from repo_paths import EXAMPLES, REPO
from robots import random_robot
from urdf_arms import urdf_path

from robomodel.compiled.kernel_plan import Kernel, composite_mass_kernel, plan_kernels
from robomodel.description.robot import Robot
from robomodel.description.robot_file import load_robot
from robomodel.numeric.newton_euler_numeric import Chain
from robomodel.symbolic.composite_bodies import CrbaCode, folds_exactly, mass_matrix
from robomodel.symbolic.lagrange import SymbolicModel
from robomodel.symbolic.newton_euler import inverse_dynamics

TOL = 1e-12  # relative to the largest entry of M (at least 1)

ROBOTS = {
    "mp5": lambda: load_robot("mp5"),
    "mp5-drives": lambda: with_drives(load_robot("mp5")),
    "puma560": lambda: load_robot(EXAMPLES / "puma560.toml"),  # armature behind gears
    # seven links at arbitrary angles (every float as it prints); 100 and 103 have
    # prismatic joints with offsets
    **{f"random7-{s}": (lambda s=s: random_robot(s, 7, digits=None)) for s in (100, 102, 103)},
    "random-RPRPP": lambda: random_robot(5),  # three prismatic joints of five
    "random-drives": lambda: with_drives(random_robot(8)),  # PRRRPR with rotor inertias
    "random-one": lambda: random_robot(11),  # one revolute joint
}


@cache
def _robot(key: str) -> Robot:
    return ROBOTS[key]().resolved()


@cache
def _values(key: str):
    """M(q) of robot ``key`` as a Python function of q (n x n)."""
    robot = _robot(key)
    code = mass_matrix(robot)
    return code, _function(code, robot.q)


def _function(code: CrbaCode, symbols):
    n = code.n
    entries = sp.lambdify(
        [list(symbols)],
        [e for _, e in code.upper],
        modules="math",
        cse=lambda exprs: (list(code.definitions), exprs),
    )

    def matrix(q) -> np.ndarray:
        out = np.zeros((n, n))
        for ((j, k), _), v in zip(code.upper, entries(q), strict=True):
            out[j, k] = out[k, j] = v
        return out

    return matrix


def _states(robot: Robot, seed: int, count: int = 5):
    rng = np.random.default_rng(seed)
    span = np.array([np.pi if j.kind == "revolute" else 1.0 for j in robot.joints])
    for _ in range(count):
        yield rng.uniform(-1, 1, robot.dof) * span


def _assert_close(actual, expected, what: str) -> None:
    scale = max(1.0, float(np.max(np.abs(expected))))
    err = float(np.max(np.abs(np.asarray(actual) - expected)))
    assert err <= TOL * scale, f"{what}: error {err:.3g} (scale {scale:.3g})"


@pytest.mark.parametrize("key", ROBOTS)
def test_crba_equals_the_numeric_chain(key):
    robot = _robot(key)
    chain = Chain.from_robot(robot)
    code, values = _values(key)
    assert [jk for jk, _ in code.upper] == [
        (j, k) for j in range(robot.dof) for k in range(j, robot.dof)
    ]
    for q in _states(robot, seed=1):
        _assert_close(values(q), chain.mass_matrix(q), f"{key} M")


@pytest.mark.parametrize("key", ROBOTS)
def test_crba_equals_pinocchio(key):
    robot = _robot(key)
    model, _ = pinocchio_model(robot)
    data = model.createData()
    _, values = _values(key)
    for q in _states(robot, seed=2):
        expected = pin.crba(model, data, q).copy()
        expected = np.triu(expected) + np.triu(expected, 1).T  # crba fills the upper one
        _assert_close(values(q), expected, f"{key} M against pin.crba")


def test_the_rotor_inertia_is_on_the_diagonal_alone():
    bare, geared = _robot("mp5"), _robot("mp5-drives")
    rotor = [float(j.reflected_inertia) for j in geared.joints]
    assert min(rotor) > 0
    for q in _states(bare, seed=3, count=2):
        diff = _values("mp5-drives")[1](q) - _values("mp5")[1](q)
        _assert_close(diff, np.diag(rotor), "M(drives) - M")


def test_run_time_parameters_stay_symbols():
    # the mass of the last link and a length as symbols: one code for every value of them
    symbolic = load_robot("mp5", symbolic=["m5", "a4"]).resolved()
    m5, a4 = sp.Symbol("m5", real=True), sp.Symbol("a4", real=True)
    code = mass_matrix(symbolic)
    free = {str(s) for e in code.expressions() for s in sp.sympify(e).free_symbols}
    assert "m5" in free
    assert free <= {*(str(s) for s in symbolic.q), "m5", "a4"}
    values = _function(code, [*symbolic.q, a4, m5])
    for m, a in [(35.5, 0.45), (1.0, 0.05)]:
        chain = Chain.from_robot(load_robot("mp5", values={"m5": m, "a4": a}))
        for q in _states(symbolic, seed=4, count=2):
            ordered = [*q, a, m]
            _assert_close(values(ordered), chain.mass_matrix(q), f"mp5 at m5={m}, a4={a}")


def test_q_of_the_wrong_length_is_refused():
    with pytest.raises(ValueError, match="5 entries"):
        mass_matrix(_robot("mp5"), q=[0, 0])


# -- the kernel plan's choice ----------------------------------------------------------------

# Operations of M for 7-axis arms: n Newton-Euler passes (the plan before the composite
# bodies) and the composite-rigid-body kernel, as counted when it was written.
COUNTS = {"panda": (2975, 453), "iiwa14": (2415, 319), "random7-100": (4158, 871)}


def _general(key: str) -> SymbolicModel:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the URDF's own remarks
        if key == "panda":
            robot = load_robot(urdf_path("panda-hand"), tip="panda_hand")
        elif key == "iiwa14":
            robot = load_robot(REPO / "tests/data/menagerie/kuka_iiwa_14/iiwa14.xml")
        else:
            robot = _robot(key)
    return SymbolicModel(robot, simplify="none")


def _column_passes(model: SymbolicModel) -> int:
    """Operations of M as n passes of Newton-Euler without velocities and gravity."""
    n = model.n
    code = inverse_dynamics(model.robot, qd=[0] * n, gravity=False, prefix="_m")
    kernel = Kernel([(("out", k), e) for k, e in enumerate(code.tau)], code.definitions,
                    regroup=False)  # fmt: skip
    return n * kernel.operations


@pytest.mark.parametrize("key", ["puma560", "random7-102", "random7-103", *COUNTS])
def test_the_plan_takes_m_from_crba_for_a_general_arm(key):
    model = _general(key)
    plan = plan_kernels(model)
    n = plan.n
    assert plan.mass_columns is None, "M by n Newton-Euler passes"
    crba = composite_mass_kernel(model)
    assert plan.mass.operations == crba.operations
    assert plan.mass.targets == [("out", j * n + k) for j in range(n) for k in range(j, n)]
    passes = _column_passes(model)
    assert crba.operations * 4 < passes, (crba.operations, passes)
    if key in COUNTS:  # within 5 % of the counts recorded (sympy's cse may shift a few)
        before, after = COUNTS[key]
        assert abs(passes - before) <= 0.05 * before, passes
        assert abs(crba.operations - after) <= 0.05 * after, crba.operations


def test_the_canonical_form_keeps_its_shorter_lagrange_m(mp5_symbolic):
    plan = plan_kernels(mp5_symbolic)
    crba = composite_mass_kernel(mp5_symbolic)
    assert plan.mass.operations < crba.operations  # 7 against 56: the folded M is shorter
    assert plan.mass_columns is None
    forced = plan_kernels(mp5_symbolic, recursive=True)
    assert forced.mass.operations == crba.operations
    assert plan_kernels(mp5_symbolic, recursive=False).mass.operations == plan.mass.operations


def test_numbers_below_the_snapping_threshold_keep_the_exact_lagrange_m():
    # a 1e-60 m length would be 0 in the recursive passes (they snap float residues)
    tiny = SymbolicModel(load_robot("mp5", values={"a4": 1e-60}))
    assert not folds_exactly(tiny.robot) and folds_exactly(_robot("mp5"))
    plan = plan_kernels(tiny)
    assert plan.mass.operations != composite_mass_kernel(tiny).operations
    assert plan_kernels(tiny, recursive=True).mass.operations == (
        composite_mass_kernel(tiny).operations
    )
