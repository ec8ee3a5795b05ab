"""The fastest motion along a path (TOPP-RA) against toppra, and checked by the model itself.

toppra (a maintained TOPP-RA library) is the oracle of the duration: the same path, the same
force and velocity limits, the same grid; it has no viscous friction (its torque constraint
takes a Coulomb term alone), so the comparisons run with the robots' friction off. The model
itself checks every motion with friction on: inverse dynamics at ten times the planning
grid within each force limit and velocity limit to 0.5 %.
"""

from __future__ import annotations

import warnings
from dataclasses import replace

import numpy as np
import pytest
import sympy as sp
from repo_paths import EXAMPLES

from robomodel.compiled.model import compile_model
from robomodel.description.robot_file import load_robot
from robomodel.description.validation import RobotFileWarning
from robomodel.studies import time_optimal as to
from robomodel.studies.planning import quintic
from robomodel.studies.planning_errors import PlanningError

toppra = pytest.importorskip("toppra")

DURATION = 0.005  # relative: the 0.5 % against toppra on the same grid
LIMITS = 0.005  # relative: forces and velocities between the grid's points
GRID = 400


def _frictionless(robot):
    zero = sp.Integer(0)
    joints = [replace(link.joint, viscous=zero, coulomb=zero) for link in robot.links]
    return replace(
        robot, links=tuple(replace(k, joint=j) for k, j in zip(robot.links, joints, strict=True))
    )


def _puma(friction: bool):
    with warnings.catch_warnings():  # its published inertias break the triangle inequality
        warnings.simplefilter("ignore", RobotFileWarning)
        robot = load_robot(EXAMPLES / "puma560.toml")
    return robot if friction else _frictionless(robot)


def _toppra_duration(model, q0, q1, force, velocity, grid=GRID) -> float:
    import toppra.algorithm as algo
    import toppra.constraint as constraint

    toppra.setup_logging("WARNING")
    s = np.linspace(0.0, 1.0, 5)
    path = toppra.SplineInterpolator(s, q0 + s[:, None] * (q1 - q0))
    n = len(q0)
    limits = [
        constraint.JointVelocityConstraint(np.vstack([-velocity, velocity]).T),
        constraint.JointTorqueConstraint(
            lambda q, qd, qdd: model.inverse_dynamics(q, qd, qdd),
            np.vstack([-force, force]).T,
            np.zeros(n),
        ),
    ]
    problem = algo.TOPPRA(
        limits, path, gridpoints=np.linspace(0, 1, grid + 1), parametrizer="ParametrizeConstAccel"
    )
    return float(problem.compute_trajectory(0, 0).duration)


def _ends(n: int, seed: int = 28) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    return rng.uniform(-1, 1, n), rng.uniform(-1, 1, n)


def _check_limits(model, best: to.TimeOptimal, force, velocity) -> None:
    """Inverse dynamics (friction included) at ten times the grid, between its points too."""
    t = np.linspace(0.0, best.duration, 10 * (len(best.s) - 1) + 1)
    q, qd, qdd = best.plan.at(t)
    tau = np.asarray(model.inverse_dynamics(q, qd, qdd))
    assert np.max(np.abs(tau) / force) <= 1 + LIMITS
    assert np.max(np.abs(qd) / velocity) <= 1 + LIMITS
    assert best.worst_force_ratio <= 1.0  # at the grid's points: exactly within


@pytest.mark.parametrize(
    ("name", "force", "velocity"),
    [("pendulum2", [40.0, 20.0], [3.0, 3.0]), ("mp5", [400.0, 300.0, 2000.0, 60.0, 20.0], 2.0)],
)
def test_the_duration_is_toppras_on_the_same_grid(name, force, velocity):
    model = compile_model(load_robot(name))
    force, velocity = np.broadcast_to(force, model.n), np.broadcast_to(velocity, model.n)
    q0, q1 = _ends(model.n)
    if name == "mp5":  # the lift (q3) and the reach (q5) are prismatic: metres
        q0[[2, 4]], q1[[2, 4]] = [0.2, 0.1], [0.5, 0.3]
    best = to.time_optimal(model, to.JointPath.line(q0, q1), force=force, velocity=velocity)
    peer = _toppra_duration(model, q0, q1, force, velocity)
    assert abs(best.duration / peer - 1) < DURATION, (best.duration, peer)
    _check_limits(model, best, force, velocity)


def test_puma_560_within_half_a_percent_of_toppra_and_its_friction_kept():
    q0, q1 = _ends(6)
    force, velocity = np.full(6, 50.0), np.full(6, 2.0)
    bare = compile_model(_puma(friction=False))
    best = to.time_optimal(bare, to.JointPath.line(q0, q1), force=force, velocity=velocity)
    peer = _toppra_duration(bare, q0, q1, force, velocity)
    assert abs(best.duration / peer - 1) < DURATION
    # with its viscous friction (large on the first three joints) the motion stays within
    # every limit: the linearised √x term is checked with the exact friction
    rough = compile_model(_puma(friction=True))
    slow = to.time_optimal(rough, to.JointPath.line(q0, q1), force=force, velocity=velocity)
    _check_limits(rough, slow, force, velocity)


def test_the_c_passes_are_the_numpy_ones():
    model = compile_model(_puma(friction=False))
    q0, q1 = _ends(6, seed=3)
    s = np.linspace(0, 1, 201)
    problem = to._Problem(model, to.JointPath.line(q0, q1), s, np.full(6, 50.0), None, 20.0)
    c, numpy = to._sweep(problem, None), to._sweep(problem, None, compiled=False)
    for a, b in zip(c, numpy, strict=True):
        np.testing.assert_allclose(a, b, rtol=1e-9, atol=1e-12)


def test_faster_than_the_stretched_quintic_and_at_rest_at_both_ends():
    model = compile_model(_puma(friction=True))
    q0, q1 = _ends(6, seed=5)
    force, velocity = np.full(6, 50.0), np.full(6, 2.0)
    best = to.time_optimal(model, to.JointPath.line(q0, q1), force=force, velocity=velocity)
    for duration in (best.duration, 1.2 * best.duration):  # a quintic that fast breaks a limit
        plan = quintic(q0, q1, duration)
        tau = model.inverse_dynamics(plan.q, plan.qd, plan.qdd)
        too_fast = np.max(np.abs(tau) / force) > 1 or np.max(np.abs(plan.qd) / velocity) > 1
        assert too_fast
    q, qd, _ = best.plan.at(np.array([0.0, best.duration]))
    np.testing.assert_allclose(q, [q0, q1], atol=1e-12)
    assert np.all(qd == 0)


def test_a_path_the_drives_cannot_hold_is_one_line():
    model = compile_model(load_robot("mp5"))
    q0, q1 = np.zeros(5), np.array([1.0, 0.5, 0.4, 0.5, 0.2])
    with pytest.raises(PlanningError) as info:  # the lift holds 70 kg (687 N) against gravity
        to.time_optimal(model, to.JointPath.line(q0, q1), force=100.0, velocity=1.0)
    message = str(info.value)
    assert "cannot hold the arm" in message and "q3" in message and "\n" not in message


def test_no_limits_no_fastest_motion():
    model = compile_model(load_robot("pendulum2"))
    with pytest.raises(PlanningError, match="no force or velocity limits"):
        to.time_optimal(model, to.JointPath.line([0, 0], [1, 1]))


def test_a_path_through_configurations_keeps_them():
    q = np.array([[0.0, 0.0], [0.3, 0.1], [0.5, 0.4], [0.6, 0.9]])
    path = to.JointPath.through(q)
    np.testing.assert_allclose(path(np.linspace(0, 1, 4))[0], q, atol=1e-14)
    model = compile_model(load_robot("pendulum2"))
    best = to.time_optimal(model, path, force=[40.0, 20.0], velocity=[3.0, 3.0])
    _check_limits(model, best, np.array([40.0, 20.0]), np.array([3.0, 3.0]))


def test_the_least_drives_for_a_cycle_are_below_the_quintics():
    """A quintic of the cycle is a motion along the same path within its own peak forces:
    the time-optimal motion needs less (velocity unbounded here), and takes the cycle."""
    model = compile_model(_puma(friction=True))
    q0, q1 = _ends(6, seed=9)
    plan = quintic(q0, q1, 1.5)
    peaks = np.max(np.abs(model.inverse_dynamics(plan.q, plan.qd, plan.qdd)), axis=0)
    path = to.JointPath.line(q0, q1)
    best, scale = to.drives_for_cycle(model, path, 1.5, peaks, velocity=1e3)
    assert scale < 1 and 1.5 * (1 - 2e-3) <= best.duration <= 1.5
    tau = model.inverse_dynamics(best.plan.q, best.plan.qd, best.plan.qdd)
    assert np.all(np.max(np.abs(tau), axis=0) <= scale * np.maximum(peaks, 0.01 * peaks.max()))


@pytest.mark.slow
def test_reach_fastest_ends_at_the_target_and_a_closed_loop_follows_it():
    from robomodel.studies.reach import reach

    robot = load_robot(EXAMPLES / "ur5.toml")  # 150 / 28 N·m and 3.15 rad/s limits
    target = [0.3, 0.3, 0.4]
    fast = reach(robot, target, profile="time-optimal", controller="computed-torque")
    s = fast.summary
    assert s["within_limits"] and s["duration"] < s["time_optimal"]["quintic_fastest_duration"]
    q_end = fast.plan.q[-1]
    assert np.linalg.norm(compile_model(robot).tool(q_end) - target) < 1e-6
    assert s["closed_loop"]["final_error"] < 1e-6  # computed torque on the nominal model


def test_a_path_the_drives_cannot_hold_is_one_line_and_no_folder(tmp_path):
    from cli_runner import run_cli

    weak = tmp_path / "weak.toml"
    text = (EXAMPLES / "ur5.toml").read_text(encoding="utf-8")
    weak.write_text(text.replace("force = 150.0}", "force = 5.0}"), encoding="utf-8")
    out = tmp_path / "reach"
    code, _, err = run_cli("reach", weak, "--to", "0.3,0.3,0.4", "--fastest", "--out", out)
    errors = [line for line in err.splitlines() if "error" in line]
    assert code == 2 and len(errors) == 1 and "cannot hold the arm" in errors[0], err
    assert not out.exists()


@pytest.mark.slow
def test_the_panda_urdf_within_half_a_percent_of_toppra():
    from urdf_arms import ARMS, robots_folder

    path, tip = ARMS["panda-hand"]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RobotFileWarning)  # its fingers are locked
        robot = _frictionless(load_robot(robots_folder() / path, tip=tip))
    model = compile_model(robot)
    force = np.array([link.limits.force for link in robot.links])
    velocity = np.array([link.limits.velocity for link in robot.links])
    q0, q1 = _ends(7, seed=28)
    best = to.time_optimal(model, to.JointPath.line(q0, q1), force=force, velocity=velocity)
    peer = _toppra_duration(model, q0, q1, force, velocity)
    assert abs(best.duration / peer - 1) < DURATION
    _check_limits(model, best, force, velocity)
