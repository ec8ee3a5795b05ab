"""The 3D view in a real browser: Debian's chromium, headless, driven by Playwright.

For mp5, PUMA 560, a UR5 URDF (example-robot-data) and a Menagerie Panda (MJCF, tip
``hand``): the page loads with every request but its own file refused (none is made) and no
console error; the robot is drawn (its pixels differ from the same view without it over more
than :data:`MIN_ROBOT_PIXELS` of the canvas); ``#t=`` a later instant draws another picture;
the joint origins, link origins and tool point the page holds equal fk at that sample to
:data:`TOL`. A 10 s motion's page, written by ``robomodel view --trajectory``, opens in
under :data:`OPEN_BOUND` s.

Needs ``playwright`` (the ``test`` extra) and a ``chromium`` on the PATH (``make setup`` installs
Debian's as root). Without them the tests skip, except under ``CI=true``, where they fail.
"""

from __future__ import annotations

import importlib.util
import io
import os
import shutil
import time
import warnings
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from cli_runner import run_cli

from robomodel.compiled.frames import LinkFrames
from robomodel.description.robot_file import RobotFileWarning, load_robot
from robomodel.reports.view_page import write_view
from robomodel.studies.scene import robot_scene

TOL = 1e-9
"""m: the page's numbers against fk (they are float64 and equal to the last bit)."""

MIN_ROBOT_PIXELS = 0.01
"""Fraction of the canvas the robot must change (measured: 2.5–3 % at 900 x 650, the four
robots); a later instant changes 3.5–4.7 % of it, the bound there is the same."""

OPEN_BOUND = 6.0
"""s, from navigation to the first picture on the screen (``robomodelView.drawnMs``: the
frame after the first drawing) of a 10 s motion's page (1001 samples). The issue asks under
2 s: measured 0.9–1.5 s in headless Chromium with software WebGL (SwiftShader) on a shared
2-core machine at load 4–5, of which ~0.4 s is the first WebGL frame of any page; the bound
is three times the issue's so that a busier test machine does not fail it."""

SAMPLES = 41


def _require_browser() -> str:
    reason = None
    try:
        import playwright.sync_api  # noqa: F401
    except ImportError:
        reason = "playwright is not installed (pip install -e '.[test]')"
    path = shutil.which("chromium") or shutil.which("chromium-browser")
    if reason is None and path is None:
        reason = "no chromium on the PATH (as root, `make setup` installs Debian's chromium)"
    if reason is not None:
        if os.environ.get("CI", "").lower() == "true":
            pytest.fail(f"browser test cannot run under CI: {reason}")
        pytest.skip(reason)
    assert path is not None
    return path


@pytest.fixture(scope="module")
def browser() -> Iterator[Any]:
    path = _require_browser()
    from playwright.sync_api import sync_playwright

    with sync_playwright() as pw:
        chromium = pw.chromium.launch(executable_path=path, headless=True)
        try:
            yield chromium
        finally:
            chromium.close()


class Opened:
    """A page of the view, opened with every request but its own file refused."""

    def __init__(self, browser: Any, path: Path, fragment: str = "") -> None:
        self.page = browser.new_page(viewport={"width": 900, "height": 650})
        self.uri = path.as_uri()
        self.allowed: list[str] = []
        self.refused: list[str] = []
        self.errors: list[str] = []
        self.page.on("console", lambda m: m.type == "error" and self.errors.append(m.text))
        self.page.on("pageerror", lambda e: self.errors.append(str(e)))
        self.page.route("**/*", self._route)
        start = time.perf_counter()
        self.page.goto(self.uri + fragment, wait_until="load")
        self.page.wait_for_function("window.robomodelView && window.robomodelView.ready")
        self.seconds = time.perf_counter() - start

    def _route(self, route: Any) -> None:
        url = route.request.url
        if url.split("#")[0] == self.uri:
            self.allowed.append(url)
            route.continue_()
        else:  # anything else would leave the file (or the machine): refuse and record it
            self.refused.append(url)
            route.abort()

    def view(self, expression: str, *args: Any) -> Any:
        return self.page.evaluate(f"(a) => window.robomodelView.{expression}", list(args))

    def pixels(self) -> np.ndarray:
        from PIL import Image

        png = self.page.locator("#view canvas").screenshot()
        return np.asarray(Image.open(io.BytesIO(png)).convert("RGB"), dtype=int)

    def close(self) -> None:
        self.page.close()


def _robot(name: str):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RobotFileWarning)
        if name == "mp5":
            return load_robot("mp5")
        if name == "puma560":
            return load_robot("examples/puma560.toml")
        if name == "ur5":
            import urdf_arms

            return load_robot(str(urdf_arms.urdf_path("ur5")))
        pytest.importorskip("mujoco")
        return load_robot("tests/data/menagerie/franka_emika_panda/panda.xml", tip="hand")


def _differ(a: np.ndarray, b: np.ndarray) -> float:
    """The fraction of pixels where any channel differs by more than 8 of 255."""
    return float(np.mean(np.abs(a - b).max(axis=-1) > 8))


@pytest.fixture(scope="module", params=["mp5", "puma560", "ur5", "panda"])
def motion(request, tmp_path_factory):
    """(robot, times, joint values, the page) of a 4 s motion of each robot."""
    robot = _robot(request.param)
    t = np.linspace(0.0, 4.0, SAMPLES)
    rng = np.random.default_rng(29)
    swing = rng.uniform(0.3, 0.9, robot.dof)
    q = np.outer(np.sin(0.8 * t), swing)
    prismatic = [j.kind == "prismatic" for j in robot.joints]
    q[:, prismatic] *= 0.2  # m: a slide of a few centimetres
    path = tmp_path_factory.mktemp(request.param) / "view.html"
    write_view(robot_scene(robot, q, t), path)
    return robot, t, q, path


def test_the_page_loads_offline_draws_the_robot_and_holds_fk(browser, motion):
    robot, t, q, path = motion
    opened = Opened(browser, path, "#t=0")
    try:
        assert opened.view("time()") == 0.0
        drawn = opened.pixels()
        meshes = opened.view("meshes")
        for layer in ("meshes", "robot", "axes", "frames", "named", "path"):
            opened.view("setVisible(a[0], false)", layer)
        without = opened.pixels()
        fk = LinkFrames(robot)
        held = {}
        for k in (0, SAMPLES // 3, SAMPLES - 1):
            held[k] = [
                opened.view(f"{what}(a[0])", float(t[k]))
                for what in ("jointOrigins", "linkOrigins", "toolPoint", "q")
            ]
    finally:
        opened.close()
    assert opened.refused == [] and opened.errors == []
    assert opened.allowed == [opened.uri]  # the file itself, once: nothing else was asked
    share = _differ(drawn, without)
    assert share > MIN_ROBOT_PIXELS, f"the robot covers {share:.2%} of the view"
    readable = importlib.util.find_spec("trimesh") is not None  # the `view` extra
    assert meshes == (7 if robot.name.startswith("ur5") and readable else 0)  # UR5: 7 links
    for k, (joints, links, tool, values) in held.items():
        np.testing.assert_allclose(joints, fk.joint_frames(q[k])[:, :3, 3], rtol=0, atol=TOL)
        np.testing.assert_allclose(links, fk.frames(q[k])[:, :3, 3], rtol=0, atol=TOL)
        np.testing.assert_allclose(tool, fk.tool(q[k]), rtol=0, atol=TOL)
        np.testing.assert_array_equal(values, q[k])


def test_a_later_instant_in_the_address_draws_another_picture(browser, motion):
    robot, t, q, path = motion
    start, later = Opened(browser, path, "#t=0"), Opened(browser, path, f"#t={t[20]}")
    try:
        first, second = start.pixels(), later.pixels()
        at = later.view("time()")
        clock = later.page.inner_text("#clock")
        moved = later.view("jointOrigins()")
    finally:
        start.close()
        later.close()
    assert at == t[20] and clock.startswith(f"t = {t[20]:.3f} s")
    assert later.errors == [] and later.refused == []
    assert _differ(first, second) > MIN_ROBOT_PIXELS
    np.testing.assert_allclose(
        moved, LinkFrames(robot).joint_frames(q[20])[:, :3, 3], rtol=0, atol=TOL
    )


def test_a_link_is_named_on_hover(browser, motion):
    robot, t, q, path = motion
    opened = Opened(browser, path)
    try:
        for layer in ("axes", "frames", "named"):
            opened.view("setVisible(a[0], false)", layer)
        links = opened.view("linkOrigins()")
        joints = opened.view("jointOrigins()")
        # the middle of the longest segment from a joint's origin to the next link frame's
        pairs = [(joints[i], links[i]) for i in range(robot.dof)]
        pairs += [(links[i], joints[i + 1]) for i in range(robot.dof - 1)]
        a, b = max(pairs, key=lambda p: np.linalg.norm(np.subtract(p[0], p[1])))
        x, y = opened.view("screenPoint(a[0])", list((np.add(a, b) / 2).tolist()))
        opened.page.mouse.move(x, y)
        tip = opened.page.locator("#tip")
        tip.wait_for(state="visible", timeout=5000)
        text = tip.inner_text()
    finally:
        opened.close()
    assert text.startswith("link ") or text.startswith("joint "), text


def test_play_moves_the_robot_on(browser, motion):
    _, t, _, path = motion
    opened = Opened(browser, path, "#t=0")
    try:
        opened.page.select_option("#speed", "0.5")  # the 4 s motion in 8 s
        opened.page.click("#play")
        opened.page.wait_for_function("window.robomodelView.time() > 0.5", timeout=10000)
        opened.page.click("#play")  # pause: the address says where it stopped
        stopped = opened.view("time()")
        address = opened.page.url
    finally:
        opened.close()
    assert 0.5 < stopped < t[-1] and address.endswith(f"#t={stopped}")


def test_a_ten_second_motion_from_the_command_line_opens_in_time(browser, tmp_path):
    # a trajectory.csv in the columns `robomodel simulate` writes, 1001 samples over 10 s
    n = 5
    t = np.linspace(0.0, 10.0, 1001)
    q = np.outer(np.sin(t), [0.8, 0.1, 0.3, 1.2, 2.0])
    header = ["t", *(f"{p}{i}" for p in ("q", "qd", "qdd", "Q") for i in range(1, n + 1))]
    data = np.column_stack([t, q, np.zeros((len(t), 3 * n))])
    lines = [",".join([*header, "x", "y", "z"])]
    lines += [",".join(map(repr, [*row, 0.0, 0.0, 0.0])) for row in data.tolist()]
    (tmp_path / "run").mkdir()
    (tmp_path / "run" / "trajectory.csv").write_text("\n".join(lines) + "\n", encoding="utf-8")
    result = run_cli("view", "mp5", "--trajectory", tmp_path / "run", "--out", tmp_path / "v.html")
    assert result.code == 0, result.err
    times = []
    for _ in range(3):
        opened = Opened(browser, tmp_path / "v.html")
        try:
            opened.page.wait_for_function("window.robomodelView.drawnMs !== undefined")
            times.append(opened.view("drawnMs") / 1000)
            assert opened.view("samples") == 1001 and opened.errors == []
        finally:
            opened.close()
    assert max(times) < OPEN_BOUND, f"opened in {times} s"


def test_one_configuration_is_drawn_without_a_player(browser, tmp_path):
    robot = load_robot("mp5")
    q = np.array([0.3, 0.1, 0.05, -0.4, 1.0])
    write_view(robot_scene(robot, q), tmp_path / "pose.html")
    opened = Opened(browser, tmp_path / "pose.html", "#t=5")  # no motion: #t= is the pose
    try:
        hidden = opened.page.locator("#motion").is_hidden()
        drawn = opened.pixels()
        opened.view("setVisible(a[0], false)", "robot")
        without = opened.pixels()
        joints = opened.view("jointOrigins()")
        values = opened.page.inner_text("#values")
    finally:
        opened.close()
    assert hidden and opened.errors == [] and opened.refused == []
    assert _differ(drawn, without) > MIN_ROBOT_PIXELS
    np.testing.assert_allclose(joints, LinkFrames(robot).joint_frames(q)[:, :3, 3], atol=TOL)
    assert "q5\t1.0000\trad" in values and "q3\t0.0500\tm" in values


@pytest.mark.slow
def test_a_ten_second_simulation_is_played_where_simulate_says_the_gripper_is(browser, tmp_path):
    # `robomodel simulate` end to end: its x, y, z come from the compiled tool kernel, the
    # page's tool point from numpy fk; they agree to TOL at every instant looked at
    run = run_cli("simulate", "mp5", "--forces", "0,0,0,0,0", "--t-end", "10", "--no-plots",
                  "--no-progress", "--out", tmp_path / "run")  # fmt: skip
    assert run.code == 0, run.err
    page = tmp_path / "motion.html"
    assert run_cli("view", "mp5", "--trajectory", tmp_path / "run", "--out", page).code == 0
    rows = np.loadtxt(tmp_path / "run" / "trajectory.csv", delimiter=",", skiprows=1)
    opened = Opened(browser, page, "#t=7.5")
    try:
        opened.page.wait_for_function("window.robomodelView.drawnMs !== undefined")
        seconds = opened.view("drawnMs") / 1000
        held = {k: opened.view("toolPoint(a[0])", rows[k, 0]) for k in (0, 500, 750, 1000)}
        at = opened.view("time()")
    finally:
        opened.close()
    assert opened.errors == [] and opened.refused == [] and at == 7.5
    assert seconds < OPEN_BOUND, f"opened in {seconds:.2f} s"
    for k, tool in held.items():
        np.testing.assert_allclose(tool, rows[k, -3:], rtol=0, atol=TOL)


EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def test_a_reports_view_loads_offline_without_error(browser, tmp_path):
    # `robomodel excite` writes view.html beside its report, which links it first
    out = tmp_path / "excite"
    result = run_cli("excite", EXAMPLES / "planar3.toml", "--duration", "2", "--harmonics", "2",
                     "--max-iterations", "5", "--no-plots", "--out", out)  # fmt: skip
    assert result.code == 0, result.err
    opened = Opened(browser, out / "view.html", "#t=1")
    try:
        drawn = opened.pixels()
        at = opened.view("time()")
        samples = opened.view("samples")
    finally:
        opened.close()
    assert opened.errors == [] and opened.refused == [] and opened.allowed == [opened.uri]
    assert samples > 1 and abs(at - 1.0) < 0.1
    assert float(np.mean(np.abs(drawn - drawn[0, 0]).max(axis=-1) > 8)) > MIN_ROBOT_PIXELS


def test_the_sizing_workspace_page_shows_its_points(browser, tmp_path):
    out = tmp_path / "sizing"
    result = run_cli("sizing", EXAMPLES / "planar3.toml", "--payload", "0:3:2", "--target-count",
                     "12", "--duration", "1", "--samples", "101", "--out", out, "--workers", "1",
                     "--no-progress", "--no-plots")  # fmt: skip
    assert result.code == 0, result.err
    opened = Opened(browser, out / "view.html")
    try:
        count = opened.view("points")
        shown = opened.pixels()
        opened.view("setVisible(a[0], false)", "points")
        without = opened.pixels()
        legend = opened.page.inner_text("#legend")
        colours = [opened.view("pointColour(a[0])", i) for i in range(count)]
    finally:
        opened.close()
    assert opened.errors == [] and opened.refused == []
    assert count == 12 and "largest drive load" in legend and "12 points" in legend
    # 12 dots in a 605 x 592 canvas: measured 0.13 % of it; the bound is under half of that
    assert _differ(shown, without) > 0.0005, "the points change no pixel"
    assert len({tuple(np.round(c, 3)) for c in colours}) > 1  # coloured by their load
