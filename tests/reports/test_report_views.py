"""Every report with a robot in it writes ``view.html`` and links it first: ``simulate``,
``reach`` (the plan, and with a controller the closed loop), ``excite``, a reaching sweep
(``sizing``: the targets coloured by the load they need) and ``run``; a long motion is
thinned to :data:`~robomodel.studies.scene.MAX_PAGE_SAMPLES`; a UR5 page with its meshes is
under :data:`MAX_PAGE_BYTES`."""

from __future__ import annotations

import base64
import json
import re
import warnings
from pathlib import Path

import numpy as np
import pytest
from cli_runner import run_cli

from robomodel.description.robot_file import RobotFileWarning, load_robot
from robomodel.reports.view_page import write_view
from robomodel.studies.scene import MAX_PAGE_SAMPLES, robot_scene, trajectory_scene

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
MAX_PAGE_BYTES = 10_000_000
"""The issue's bound on a page with meshes (~10 MB)."""


def _data(page: Path) -> dict:
    text = page.read_text("utf-8")
    match = re.search(r'id="robomodel-scene">(.*?)</script>', text, re.S)
    assert match is not None
    return json.loads(match.group(1))


def test_simulate_writes_the_motion_thinned_for_its_page(tmp_path):
    out = tmp_path / "run"
    result = run_cli("simulate", "mp5", "--forces", "0,0,9.81,0,0", "--t-end", "4",
                     "--samples", "4001", "--no-plots", "--no-progress", "--out", out)  # fmt: skip
    assert result.code == 0, result.err
    data = _data(out / "view.html")
    assert data["samples"] <= MAX_PAGE_SAMPLES
    t = np.frombuffer(base64.b64decode(data["t"]), "<f8")
    assert t[0] == 0.0 and t[-1] == 4.0
    text = (out / "view.html").read_text("utf-8")
    assert "of the motion&#x27;s 4,001 samples shown" in text or "4,001 samples shown" in text


def test_reach_with_a_controller_writes_the_plan_and_the_closed_loop(tmp_path):
    out = tmp_path / "reach"
    result = run_cli("reach", "mp5", "--to", "0.2,0.3,0.7", "--control", "pd", "--duration",
                     "0.5", "--no-plots", "--out", out)  # fmt: skip
    assert result.code == 0, result.err
    assert _data(out / "view.html")["samples"] > 1
    assert _data(out / "view_closed_loop.html")["samples"] > 1
    assert "the closed-loop motion" in (out / "view_closed_loop.html").read_text("utf-8")


def test_excite_links_its_view_first(tmp_path):
    out = tmp_path / "excite"
    result = run_cli("excite", EXAMPLES / "planar3.toml", "--duration", "2", "--harmonics", "2",
                     "--max-iterations", "5", "--no-plots", "--out", out)  # fmt: skip
    assert result.code == 0, result.err
    report = (out / "report.md").read_text("utf-8").splitlines()
    assert report[2].startswith("**[The robot in 3D: the excitation trajectory](view.html)**")
    assert _data(out / "view.html")["samples"] > 1
    assert 'href="view.html"' in (out / "report.html").read_text("utf-8")


def test_sizing_shows_its_targets_coloured_by_their_load(tmp_path):
    out = tmp_path / "sizing"
    result = run_cli("sizing", EXAMPLES / "planar3.toml", "--payload", "0:3:2", "--target-count",
                     "6", "--duration", "1", "--samples", "101", "--out", out, "--workers", "1",
                     "--no-progress", "--no-plots")  # fmt: skip
    assert result.code == 0, result.err
    data = _data(out / "view.html")
    points = data["points"]
    assert points["count"] == 6 and points["label"].startswith("largest drive load")
    values = np.frombuffer(base64.b64decode(points["values"]), "<f8")
    assert np.nanmax(values) == points["hi"] and np.nanmin(values) == points["lo"]
    report = (out / "report.md").read_text("utf-8").splitlines()
    assert report[2].startswith("**[The robot in 3D: the targets")


def test_a_ur5_page_with_its_meshes_stays_under_the_bound(tmp_path):
    urdf_arms = pytest.importorskip("urdf_arms")
    pytest.importorskip("trimesh")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RobotFileWarning)
        robot = load_robot(str(urdf_arms.urdf_path("ur5")))
    t = np.linspace(0.0, 10.0, 10_001)  # a 10 s motion at 1 kHz: thinned for the page
    q = np.outer(np.sin(t), np.linspace(0.3, 1.2, robot.dof))
    path = write_view(trajectory_scene(robot, t, q), tmp_path / "view.html")
    size = path.stat().st_size
    assert size < MAX_PAGE_BYTES, f"{size:,} bytes"
    data = _data(path)
    triangles = sum(len(base64.b64decode(m["faces"])) // 12 for m in data["meshes"])
    assert len(data["meshes"]) == 7 and triangles > 1_000
    pose = write_view(robot_scene(robot, np.zeros(robot.dof)), tmp_path / "pose.html")
    assert pose.stat().st_size < MAX_PAGE_BYTES
