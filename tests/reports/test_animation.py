"""``robomodel view --animation``: a GIF drawn by matplotlib from the scene, one frame per
1/fps s of the motion, the frames differing as the robot moves."""

from __future__ import annotations

import numpy as np
import pytest
from cli_runner import run_cli
from PIL import Image, ImageChops

from robomodel.description.robot_file import load_robot
from robomodel.reports.animation import frame_indices, write_animation
from robomodel.studies.scene import robot_scene


def test_a_gif_has_a_frame_per_step_and_its_frames_differ(tmp_path):
    robot = load_robot("mp5")
    t = np.linspace(0.0, 2.0, 201)
    q = np.outer(np.sin(t), [1.0, 0.5, 0.1, 0.8, 1.5])
    path, frames = write_animation(robot_scene(robot, q, t), tmp_path / "m.gif", fps=10)
    assert frames == 21  # 2 s at 10 frames/s, both ends
    with Image.open(path) as gif:
        assert gif.n_frames == 21
        gif.seek(0)
        first = gif.convert("RGB")
        gif.seek(20)
        last = gif.convert("RGB")
    box = ImageChops.difference(first, last).getbbox()
    assert box is not None and (box[2] - box[0]) * (box[3] - box[1]) > 0.05 * 600 * 500


def test_frames_are_the_nearest_samples_and_at_most_the_bound():
    t = np.linspace(0.0, 100.0, 10_001)
    shown = frame_indices(t, fps=20, most=300)
    assert len(shown) == 300 and shown[0] == 0 and shown[-1] == 10_000
    assert frame_indices(np.zeros(1), fps=20).tolist() == [0]


def test_the_command_writes_the_animation_with_progress(tmp_path):
    lines = ["t,q1,q2,q3,q4,q5"] + [
        f"{k / 20},{np.sin(k / 20)},0.2,0.05,{k / 40},1" for k in range(61)
    ]
    (tmp_path / "trajectory.csv").write_text("\n".join(lines) + "\n")
    gif = tmp_path / "motion.gif"
    result = run_cli("view", "mp5", "--trajectory", tmp_path, "--animation", gif, "--fps", "10")
    assert result.code == 0, result.err
    assert result.out.startswith(f"wrote {gif} (") and "31 frames at 10/s" in result.out
    with Image.open(gif) as image:
        assert image.n_frames == 31


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--animation", "m.png"], "--animation: m.png: write a .gif or an .mp4"),
        ([], "--out: name the HTML file to write (or --animation FILE.gif)"),
        (["--animation", "m.gif", "--fps", "0"], "--fps: 0: frames per second"),
    ],
)
def test_animation_mistakes_are_one_line(tmp_path, monkeypatch, argv, message):
    monkeypatch.chdir(tmp_path)
    result = run_cli("view", "mp5", *argv)
    assert result.code == 2 and message in result.err and result.err.count("\n") == 1
