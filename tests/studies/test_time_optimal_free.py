"""The fastest motion with the path free (collocation, IPOPT), checked by the model itself.

Free path ≤ path-constrained ≤ the stretched quintic on every case; the compiled inverse
dynamics at ten times the collocation grid keeps each force limit to 0.5 % and each
velocity limit; the motion starts and ends at rest at its ends.
"""

from __future__ import annotations

import numpy as np
import pytest
from repo_paths import EXAMPLES
from urdf_arms import ARMS, robots_folder

from robomodel.compiled.model import compile_model
from robomodel.description.robot_file import load_robot
from robomodel.studies import drive_forces, planning
from robomodel.studies.time_optimal_free import free_time_optimal

pytest.importorskip("casadi")

LIMITS = 0.005  # relative, between the collocation instants


def _check(model, best, q0, q1, force, velocity):
    t = np.linspace(0.0, best.duration, 10 * (len(best.plan.t) - 1) + 1)
    q, qd, qdd = best.plan.at(t)
    tau = np.asarray(model.inverse_dynamics(q, qd, qdd))
    assert np.max(np.abs(tau) / force) <= 1 + LIMITS
    assert np.max(np.abs(qd) / velocity) <= 1 + LIMITS
    np.testing.assert_allclose(q[[0, -1]], [q0, q1], atol=1e-9)
    assert np.all(best.plan.qd[[0, -1]] == 0)


def _quintic_duration(model, q0, q1) -> float:
    return drive_forces.fastest_duration(
        model, lambda T: planning.quintic(q0, q1, T), lo=0.05, hi=60.0
    )


def test_free_path_beats_the_joint_line_and_the_quintic_within_the_limits():
    robot = load_robot(EXAMPLES / "ur5.toml")
    model = compile_model(robot)
    force = np.array([link.limits.force for link in robot.links])
    velocity = np.array([link.limits.velocity for link in robot.links])
    q0, q1 = np.zeros(6), np.array([1.2, -0.8, 1.0, 0.5, -1.1, 0.3])
    best = free_time_optimal(model, q0, q1)
    assert best.converged, best.message
    assert best.duration <= best.path_duration <= _quintic_duration(model, q0, q1)
    assert best.duration < 0.99 * best.path_duration  # the freedom is worth something here
    _check(model, best, q0, q1, force, velocity)


@pytest.mark.slow
def test_a_seven_axis_arm_within_its_limits():
    path, tip = ARMS["panda-hand"]
    robot = load_robot(robots_folder() / path, tip=tip)  # effort and velocity from the URDF
    model = compile_model(robot)
    force = np.array([link.limits.force for link in robot.links])
    velocity = np.array([link.limits.velocity for link in robot.links])
    q0 = np.array([0.0, -0.4, 0.0, -2.0, 0.0, 1.6, 0.8])
    q1 = np.array([1.0, 0.3, -0.5, -1.2, 0.6, 2.2, -0.3])
    best = free_time_optimal(model, q0, q1)
    assert best.converged, best.message
    assert best.duration <= best.path_duration <= _quintic_duration(model, q0, q1)
    _check(model, best, q0, q1, force, velocity)


def test_without_convergence_the_joint_line_is_the_answer():
    model = compile_model(load_robot(EXAMPLES / "ur5.toml"))
    q0, q1 = np.zeros(6), np.array([1.2, -0.8, 1.0, 0.5, -1.1, 0.3])
    best = free_time_optimal(model, q0, q1, max_iterations=1)
    assert not best.converged and best.duration == best.path_duration
    assert best.plan.kind == "time-optimal"  # the path-constrained one
