"""The 3D view's page (robomodel.reports.view_page), read as text: self-contained, three.js
inlined from the shipped assets with its licence, the scene's numbers held exactly.

The page in a real browser is tests/reports/test_view_browser.py."""

from __future__ import annotations

import base64
import hashlib
import json
import re
from importlib import resources

import numpy as np
import pytest

from robomodel.description.robot_file import load_robot
from robomodel.reports.view_page import (
    SHAPES_NOTE,
    THREE_VERSION,
    scene_data,
    three_script,
    view_html,
    write_view,
)
from robomodel.studies.scene import robot_scene

ASSETS = resources.files("robomodel.reports").joinpath("assets")


def _motion_scene(samples: int = 31):
    robot = load_robot("mp5")
    t = np.linspace(0.0, 3.0, samples)
    q = 0.4 * np.sin(np.outer(t, [1.0, 0.5, 0.7, 1.3, 2.0]))
    return robot_scene(robot, q, t)


def _data(page: str) -> dict:
    match = re.search(
        r'<script type="application/json" id="robomodel-scene">(.*?)</script>', page, re.S
    )
    assert match is not None
    return json.loads(match.group(1))


def _floats(text: str) -> np.ndarray:
    return np.frombuffer(base64.b64decode(text), dtype="<f8")


def test_three_ships_as_one_pinned_minified_module_with_its_licence():
    three = ASSETS.joinpath("three.module.min.js").read_text("utf-8")
    assert f'const t="{THREE_VERSION.split(".")[1]}"' in three[:400]  # REVISION of r170
    assert "SPDX-License-Identifier: MIT" in three[:200]
    size = len(three.encode())
    assert 600_000 < size < 800_000, f"three.module.min.js is {size:,} bytes"
    licence = ASSETS.joinpath("three.LICENSE").read_text("utf-8")
    assert "The MIT License" in licence and "three.js authors" in licence
    assert "class OrbitControls extends Controls" in ASSETS.joinpath("OrbitControls.js").read_text(
        "utf-8"
    )


SHA256 = {
    "three.module.min.js": "08fd7545d13d2c7fb65ab691530a802dafefd638596501854f267d0fb13c39e7",
    "OrbitControls.js": "80efaadea4f8a636a65fb0bd08bfef62f3d93a0bb94e2e7500f23176c5c07f4e",
    "three.LICENSE": "4c40a1ef62450b857c3b2aaf294936304cd552d965fbcd9d32d4c5bcf4ba4454",
}
"""The files of npm's three@0.170.0 as shipped (assets/README.md): unchanged."""


@pytest.mark.parametrize("name", sorted(SHA256))
def test_the_shipped_files_are_the_npm_packages_unchanged(name):
    data = ASSETS.joinpath(name).read_bytes()
    assert hashlib.sha256(data).hexdigest() == SHA256[name]
    assert SHA256[name] in ASSETS.joinpath("README.md").read_text("utf-8")


def test_the_inlined_script_defines_three_and_its_controls_without_modules():
    script = three_script()
    assert script.startswith('const THREE=(function(){"use strict";')
    assert "WebGLRenderer:" in script and "CylinderGeometry:" in script
    assert "const OrbitControls=(function(){" in script
    # no module syntax is left: a classic script cannot import or export
    assert "from 'three'" not in script and not re.search(r"\bexport\s*\{", script)


def test_the_page_names_no_url_and_loads_no_file():
    page = view_html(_motion_scene())
    assert page.startswith("<!DOCTYPE html>")
    script = three_script()
    assert page.count(script) == 1
    own = page.replace(script, "")  # the page's own markup, style, data and script
    for outside in ("http://", "https://", "src=", "href=", "@import", "url(", "import("):
        assert outside not in own, outside
    # three.js names URLs only as XML namespaces (its loaders, unused here, take a URL given)
    assert set(re.findall(r"https?://[^\"']*", script)) == {"http://www.w3.org/1999/xhtml"}
    assert page.count("<script") == 3  # the data, three.js with its controls, the view
    assert SHAPES_NOTE in page and f"three.js {THREE_VERSION}" in page
    licence = ASSETS.joinpath("three.LICENSE").read_text("utf-8").strip()
    assert licence in page  # the MIT licence travels with the copy of three.js


def test_the_page_holds_the_scenes_numbers_exactly():
    scene = _motion_scene()
    data = _data(view_html(scene))
    assert data == json.loads(json.dumps(scene_data(scene)))
    n, N = scene.dof, scene.samples
    assert (data["samples"], data["joints"], data["kinds"]) == (
        N,
        list(scene.joint_names),
        list(scene.joint_kinds),
    )
    np.testing.assert_array_equal(_floats(data["t"]), scene.t)
    np.testing.assert_array_equal(_floats(data["q"]).reshape(N, n), scene.q)
    np.testing.assert_array_equal(
        _floats(data["skeleton"]).reshape(N, 2 * n + 2, 3), scene.skeleton
    )
    np.testing.assert_array_equal(
        _floats(data["link_frames"]).reshape(N, n, 3, 4), scene.link_frames[:, :, :3]
    )
    np.testing.assert_array_equal(_floats(data["joint_axes"]).reshape(N, n, 3), scene.joint_axes)
    np.testing.assert_array_equal(
        _floats(data["tool_frame"]).reshape(N, 3, 4), scene.tool_frame[:, :3]
    )


def test_named_frames_are_held_in_their_order():
    import urdf_arms

    robot = load_robot(str(urdf_arms.urdf_path("ur5")))  # base_link, base, ee_link, tool0
    scene = robot_scene(robot, np.linspace(0.1, 0.6, 6))
    data = _data(view_html(scene))
    assert data["named"] == list(scene.named_frames) and len(data["named"]) >= 4
    frames = _floats(data["named_frames"]).reshape(1, len(data["named"]), 3, 4)
    for j, name in enumerate(data["named"]):
        np.testing.assert_array_equal(frames[0, j], scene.named_frames[name][0, :3])


def test_names_from_a_file_cannot_end_the_script_or_inject_markup():
    scene = _motion_scene(3)
    hostile = "</script><script>alert(1)</script><!--"
    page = view_html(robot_scene(load_robot("mp5"), scene.q, scene.t), title=f"{hostile} & more")
    assert hostile not in page
    assert "&lt;/script&gt;&lt;script&gt;alert(1)" in page
    named = type(scene)(**{**scene.__dict__, "robot": hostile, "source": hostile})
    page = view_html(named)
    assert hostile not in page
    assert _data(page)["robot"] == hostile  # kept in the data, escaped as \\u003c


def test_write_view_writes_the_page_atomically(tmp_path):
    scene = _motion_scene(5)
    path = write_view(scene, tmp_path / "view.html", title="mp5 swinging")
    assert path == tmp_path / "view.html"
    text = path.read_text("utf-8")
    assert "<h1>mp5 swinging</h1>" in text and text == view_html(scene, title="mp5 swinging")
    assert [p.name for p in tmp_path.iterdir()] == ["view.html"]  # no temporary file left


def test_a_ten_second_motion_makes_a_page_of_a_few_megabytes():
    scene = _motion_scene(1001)
    size = len(view_html(scene).encode())
    # 1001 samples of mp5: ~130 float64 a sample, base64: ~1.4 MB, with three.js ~2.1 MB
    assert 1.5e6 < size < 3.0e6, f"{size:,} bytes"


@pytest.mark.parametrize("asset", ["view.js", "OrbitControls.js", "three.module.min.js"])
def test_no_asset_holds_what_would_end_its_script_element(asset):
    text = ASSETS.joinpath(asset).read_text("utf-8").lower()
    assert "</script" not in text and "<!--" not in text
