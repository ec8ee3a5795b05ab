"""``robomodel view`` end to end: a pose or a motion written as one HTML page, one line on
each stream; mistakes (a missing file, wrong columns, a --q of the wrong length, both --q and
--trajectory, --out a folder) answered in one line with exit status 2."""

from __future__ import annotations

import base64
import json
import re

import numpy as np
import pytest
from cli_runner import run_cli

from robomodel.compiled.frames import LinkFrames
from robomodel.description.robot_file import load_robot


def _held(page: str) -> dict:
    match = re.search(r'id="robomodel-scene">(.*?)</script>', page, re.S)
    assert match is not None
    return json.loads(match.group(1))


def _trajectory(folder, n=5, samples=11):
    """A trajectory.csv in the columns ``robomodel simulate`` writes."""
    folder.mkdir(exist_ok=True)
    t = np.linspace(0.0, 1.0, samples)
    q = np.outer(t, np.arange(1, n + 1) * 0.1)
    header = ["t", *(f"{p}{i}" for p in ("q", "qd", "qdd", "Q") for i in range(1, n + 1))]
    rows = np.column_stack([t, q, np.zeros((samples, 3 * n + 3))])
    lines = [",".join([*header, "x", "y", "z"])]
    text = "\n".join(lines + [",".join(map(repr, r)) for r in rows.tolist()])
    (folder / "trajectory.csv").write_text(text + "\n", encoding="utf-8")
    return t, q


def test_a_pose_is_one_page_and_one_line_each(tmp_path):
    out = tmp_path / "view.html"
    result = run_cli("view", "mp5", "--q", "0.1,0.2,0.05,-0.3,1", "--out", out)
    assert result.code == 0, result.err
    assert result.out.startswith(f"wrote {out} (") and "links drawn as shapes" in result.out
    assert result.out.count("\n") == 1 and result.err.count("\n") == 1
    assert result.err.startswith("robomodel: view: mp5, one configuration; writing")
    data = _held(out.read_text("utf-8"))
    assert data["samples"] == 1 and data["joints"] == ["q1", "q2", "q3", "q4", "q5"]


def test_a_motion_from_a_results_folder_or_its_file(tmp_path):
    t, q = _trajectory(tmp_path / "run")
    for source in (tmp_path / "run", tmp_path / "run" / "trajectory.csv"):
        out = tmp_path / "motion.html"
        result = run_cli("view", "mp5", "--trajectory", source, "--out", out, "--title", "go")
        assert result.code == 0, result.err
        assert "11 samples over 1 s" in result.out
        page = out.read_text("utf-8")
        assert "<h1>go</h1>" in page and _held(page)["samples"] == 11


def test_a_urdf_chain_to_a_chosen_tip(tmp_path):
    import urdf_arms

    out = tmp_path / "ur5.html"
    path = urdf_arms.urdf_path("ur5")
    result = run_cli("view", path, "--tip", "tool0", "--q", "0,0.5,0,0,0,0", "--out", out)
    assert result.code == 0, result.err
    data = _held(out.read_text("utf-8"))
    assert data["joints"] == [f"q{i}" for i in range(1, 7)] and "tool0" in data["named"]
    tool = np.frombuffer(base64.b64decode(data["tool_frame"]), dtype="<f8").reshape(3, 4)
    q = np.array([0, 0.5, 0, 0, 0, 0])
    robot = load_robot(str(path), tip="tool0")
    np.testing.assert_array_equal(tool[:, 3], LinkFrames(robot).tool(q))  # the tip: tool0


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--q", "1,2"], "--q: expected 5 comma-separated values, got 2"),
        (["--q", "1,2,x,4,5"], "--q: 'x' is not a number"),
        (["--trajectory", "{tmp}/none.csv"], "{tmp}/none.csv: no such file"),
        (["--trajectory", "{tmp}/wrong.csv"], "column 'q1': missing"),
        (["--trajectory", "{tmp}/six.csv"], "column 'q6': the robot has 5 joints"),
        (["--q", "0,0,0,0,0", "--trajectory", "{tmp}/run"], "--q: draws one configuration"),
    ],
)
def test_mistakes_are_one_line_exit_2(tmp_path, extra, message):
    _trajectory(tmp_path / "run")
    (tmp_path / "wrong.csv").write_text("t,T,P,E\n0,1,2,3\n", encoding="utf-8")
    six = ["t", *(f"q{i}" for i in range(1, 7))]
    (tmp_path / "six.csv").write_text(",".join(six) + "\n" + ",".join("0" * 7) + "\n")
    args = [a.replace("{tmp}", str(tmp_path)) for a in extra]
    result = run_cli("view", "mp5", *args, "--out", tmp_path / "v.html")
    assert result.code == 2
    assert result.err.count("\n") == 1 and result.err.startswith("robomodel: error: ")
    assert message.replace("{tmp}", str(tmp_path)) in result.err
    assert not (tmp_path / "v.html").exists()


def test_out_must_be_a_file_in_a_folder_that_exists(tmp_path):
    result = run_cli("view", "mp5", "--out", tmp_path)
    assert result.code == 2 and "is a folder; name the HTML file" in result.err
    result = run_cli("view", "mp5", "--out", tmp_path / "no" / "v.html")
    assert result.code == 2 and "no such folder" in result.err
    result = run_cli("view", "no-such-robot.toml", "--out", tmp_path / "v.html")
    assert result.code == 2 and result.err.count("\n") == 1
