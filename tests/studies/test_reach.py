"""Moving the gripper to a point: the planned forces drive the open-loop robot along the plan,
the closed loop tracks under model mismatch, and the command writes what the issue lists."""

from __future__ import annotations

import json

import numpy as np
import pytest
from cli_runner import run_cli

from robomodel.compiled.model import compile_model
from robomodel.description.robot_file import load_robot
from robomodel.reports.reach_report import run_reach
from robomodel.studies import drive_forces, planning
from robomodel.studies.inverse_kinematics import solve_ik
from robomodel.studies.simulation import simulate

pytestmark = pytest.mark.slow  # end-to-end: whole commands and studies

TARGET = [0.2, 0.3, 0.7]


def test_required_forces_drive_the_open_loop_robot_along_the_plan():
    model = compile_model(load_robot("mp5"))
    goal = solve_ik(model, TARGET).q
    plan = planning.quintic(np.zeros(5), goal, 2.0)

    def feedforward(t, q, qd):
        return model.inverse_dynamics(*plan.at(min(t, plan.duration)))

    traj = simulate(model, feedforward, 2.0, t_eval=plan.t, progress=False)
    assert traj.completed
    assert np.max(np.abs(traj.q - plan.q)) < 1e-6
    assert np.linalg.norm(traj.tool[-1] - TARGET) < 1e-6
    assert np.allclose(traj.tau, drive_forces.required_forces(model, plan), rtol=0, atol=1e-6)


@pytest.mark.parametrize("profile", ["quintic", "trapezoid", "line"])
def test_every_profile_reaches_the_target(tmp_path, profile):
    start = np.array([0.0, 0.5, 0.0, 0.0, 0.0])  # q2 + q4 = 0 would be the stretched singularity
    duration = None if profile == "trapezoid" else 2.0
    result = run_reach(load_robot("mp5"), TARGET, tmp_path, q_start=start, profile=profile,
                       duration=duration, formats=("png",))  # fmt: skip
    assert result.ik.reached and result.summary["error"] < 1e-9
    assert np.linalg.norm(result.planned.tool[-1] - TARGET) < 1e-9
    assert np.allclose(result.planned.tool[0], compile_model(load_robot("mp5")).tool(start))
    if profile == "line":  # the gripper keeps to the straight line
        p0, p1 = result.planned.tool[0], np.array(TARGET)
        d = (p1 - p0) / np.linalg.norm(p1 - p0)
        off = result.planned.tool - p0 - np.outer((result.planned.tool - p0) @ d, d)
        assert np.max(np.linalg.norm(off, axis=1)) < 1e-9


def test_computed_torque_tracks_under_a_ten_percent_mass_mismatch(tmp_path):
    exact = run_reach(load_robot("mp5"), TARGET, tmp_path / "a", controller="computed-torque",
                      formats=("png",))  # fmt: skip
    heavy = run_reach(load_robot("mp5"), TARGET, tmp_path / "b", controller="computed-torque",
                      mismatch=10, formats=("png",))  # fmt: skip
    e_exact = exact.summary["closed_loop"]["tracking"]["max_overall"]
    e_heavy = heavy.summary["closed_loop"]["tracking"]["max_overall"]
    assert e_exact < 1e-8 < e_heavy < 1e-2  # bounded, and reported
    assert heavy.summary["closed_loop"]["final_error"] < 1e-2
    error = heavy.closed_loop.tracking_error  # part of the Trajectory
    assert error.shape == heavy.closed_loop.q.shape
    assert np.isclose(np.max(np.abs(error)), e_heavy, rtol=1e-9)


def test_reach_command_writes_the_files(tmp_path):
    out = tmp_path / "r"
    code, _, err = run_cli("reach", "mp5", "--to", "0.2,0.3,0.7", "--control", "pd", "--out", out)
    assert code == 0, err
    data = json.loads((out / "reach.json").read_text())
    for key in ("target", "q_goal", "reached", "error", "duration", "peak_force", "rms_force",
                "within_limits"):  # fmt: skip
        assert key in data
    assert data["error"] < 1e-9 and data["within_limits"] is True
    assert len(data["peak_force"]) == len(data["rms_force"]) == 5
    header = (out / "trajectory.csv").read_text().splitlines()[0]
    assert header.startswith("t,q1,") and header.endswith(",Q5,x,y,z")
    figures = sorted(p.name for p in (out / "figures").iterdir())
    names = ["closed_loop_forces", "closed_loop_q", "forces", "q", "qd", "qdd", "tool_path"]
    assert figures == [f"{n}.png" for n in [*names, "tracking_error", "workspace"]]
    assert "closed loop (pd)" in err


def test_unreachable_target_is_reported(tmp_path):
    code, _, err = run_cli("reach", "mp5", "--to", "10,0,0.5", "--out", tmp_path)
    assert code == 1
    assert "unreachable" in err
    data = json.loads((tmp_path / "reach.json").read_text())
    assert data["ik"]["reachable"] is False
    assert np.allclose(data["ik"]["closest_point"][:2], [0.4, 0.0], atol=1e-6)


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--to", "1,2"], "--to: expected 3"),
        (["--to", "0.2,0.3,0.7", "--from", "1,2"], "--from: expected 5"),
        (["--to", "0.2,0.3,0.7", "--duration", "-1"], "--duration"),
        (["--to", "0.2,0.3,0.7", "--profile", "line"], "singular configuration"),
        # a bandwidth no integration can follow is refused before it runs for minutes
        (["--to", "0.1,0.25,0.7", "--control", "computed-torque", "--omega", "1e6"],
         "--omega: 1e+06 rad/s makes the error dynamics too fast to simulate"),
    ],
)  # fmt: skip
def test_reach_mistakes_are_one_line(tmp_path, args, message):
    code, _, err = run_cli("reach", "mp5", *args, "--out", tmp_path)
    errors = [line for line in err.splitlines() if line.startswith("robomodel: error:")]
    assert code == 2 and len(errors) == 1 and message in errors[0] and "Traceback" not in err
