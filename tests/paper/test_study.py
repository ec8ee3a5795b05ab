"""The study (``robomodel run``) on robots other than the paper's case: files, the exact
reductions checked along the simulation, and no paper section where it does not apply."""

from __future__ import annotations

import json

import numpy as np
import pytest
from robots import random_robot

from robomodel.description.robot_file import load_robot
from robomodel.paper.study import run_study
from robomodel.studies.simulation import simulate

pytestmark = pytest.mark.slow  # end-to-end: whole commands and studies


def test_study_of_mp5_under_other_forces_checks_the_reductions(tmp_path):
    messages = []
    options = {"samples": 41, "formats": ("png",), "progress": False, "log": messages.append}
    result = run_study(load_robot("mp5"), [10, 5, 700, 2, 0.01], 1.0, tmp_path / "s", **options)
    assert result.trajectory.completed
    assert [m[:5] for m in messages[:1]] == ["[1/5]"] and "wrote" in messages[-1]
    checks = result.comparison["closed_forms_vs_simulation"]
    assert {c["formula"] for c in checks} >= {"q3 = 0.095*t**2", "q5 = 0.05*t**2"}
    assert all(c["relative"] < 1e-8 for c in checks)
    assert "paper" not in result.comparison
    report = (tmp_path / "s" / "report.md").read_text()
    assert "Comparison with the paper" not in report and "Exact reductions" in report
    direct = simulate(load_robot("mp5"), [10, 5, 700, 2, 0.01], 1.0, samples=41)
    saved = np.loadtxt(tmp_path / "s" / "trajectory.csv", delimiter=",", skiprows=1)
    assert np.array_equal(saved[:, 1:6], direct.q)
    assert not list((tmp_path / "s" / "figures").glob("*.svg"))


def test_study_of_a_skew_robot_without_closed_forms(tmp_path):
    robot = random_robot(5, 2)
    result = run_study(robot, [0.5, -0.2], 0.5, tmp_path / "r", samples=11,
                       formats=("png",), progress=False, log=lambda m: None)  # fmt: skip
    assert result.comparison["closed_forms_vs_simulation"] == []
    eq = (tmp_path / "r" / "equations.md").read_text()
    # a skew robot takes the general form: named intermediates, no closed forms sought
    assert "## Named intermediate results" in eq and "No closed forms are sought" in eq
    assert "$$M_11 = " in eq and "$$" in eq
    summary = json.loads((tmp_path / "r" / "summary.json").read_text())
    assert summary["robot"] == robot.name and summary["dof"] == 2
    html = (tmp_path / "r" / "report.html").read_text()
    assert html.count("data:image/png;base64,") == 6  # q, qd, qdd, path, forces, energy
    figures = sorted(p.name for p in (tmp_path / "r" / "figures").iterdir())
    names = ["energy", "forces", "q", "qd", "qdd", "tool_path"]  # a panel per joint in each
    assert figures == [f"{name}.png" for name in names]
