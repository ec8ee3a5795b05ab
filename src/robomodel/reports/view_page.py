"""The 3D view of a robot: one self-contained HTML page that opens offline in any browser.

:func:`view_html` writes a :class:`~robomodel.studies.scene.RobotScene` (every frame at every
sample, computed by :func:`robomodel.studies.scene.robot_scene`) into a page: the robot drawn
with three.js (links as cylinders between the joints' and link frames' origins, joints as
short cylinders or boxes, their axes as arrows, the link frames, the tool frame and named
frames as RGB triads, names on hover), orbit, zoom and pan, a floor grid in metres; with a
motion, play/pause, a time slider, the speed, the tool's path traced, the time and the joint
values. ``#t=SECONDS`` in the page's address opens it at that instant. The page computes no
kinematics: it places shapes where the scene's numbers say (held as float64, exactly).

three.js (r170, MIT licence) ships in ``reports/assets`` as the npm package's own
``build/three.module.min.js`` and ``examples/jsm/controls/OrbitControls.js``, unchanged;
:func:`view_html` inlines them (each module's ``export`` list becomes an object, the
controls' ``import`` from it), so the page asks for nothing: no CDN, no network. See
docs/architecture.md, "The 3D view draws with three.js, shipped in the package".

Examples
--------
>>> import numpy as np
>>> from robomodel.description.robot_file import load_robot
>>> from robomodel.studies.scene import robot_scene
>>> page = view_html(robot_scene(load_robot("mp5"), np.zeros(5)))
>>> page.startswith("<!DOCTYPE html>"), "https://" in page.split("<script")[0]
(True, False)
"""

from __future__ import annotations

import base64
import html
import json
import re
from functools import cache
from importlib import resources
from pathlib import Path

import numpy as np

from robomodel.core.files import atomic_write_text
from robomodel.core.version import __version__
from robomodel.studies.scene import RobotScene

__all__ = [
    "THREE_VERSION",
    "VIEW_FILE",
    "scene_data",
    "three_script",
    "view_html",
    "view_markdown",
    "write_view",
]

VIEW_FILE = "view.html"
"""The page's name in a results folder."""

THREE_VERSION = "0.170.0"
"""The three.js release shipped in ``reports/assets`` (npm ``three@0.170.0``)."""

SHAPES_NOTE = "links drawn as shapes"
"""What the page says where the links are drawn as cylinders between the joints (the
scene's first note says why: no meshes named, none found, trimesh missing)."""

_ASSETS = ("three.module.min.js", "OrbitControls.js", "view.js")


def _asset(name: str) -> str:
    return resources.files("robomodel.reports").joinpath("assets", name).read_text("utf-8")


def _module_as_object(source: str, what: str) -> tuple[str, str]:
    """``(body, names)``: an ES module's code without its final ``export{a as B, c}``, and
    that list as an object literal's entries ``B:a,c:c``."""
    match = re.search(r"export\s*\{([^}]*)\}\s*;?\s*$", source)
    if match is None:
        raise RuntimeError(f"{what}: no export list at its end")
    entries = []
    for item in match.group(1).split(","):
        parts = item.split()
        if not parts:
            continue
        local, public = (parts[0], parts[2]) if len(parts) == 3 else (parts[0], parts[0])
        entries.append(f"{public}:{local}")
    return source[: match.start()], ",".join(entries)


@cache
def three_script() -> str:
    """three.js and its OrbitControls as one classic script defining ``THREE`` and
    ``OrbitControls`` (the shipped modules, each wrapped in a function of its own)."""
    body, names = _module_as_object(_asset("three.module.min.js"), "three.module.min.js")
    three = f'const THREE=(function(){{"use strict";{body}\nreturn{{{names}}};}})();\n'
    controls = _asset("OrbitControls.js")
    imports = re.match(r"\s*import\s*\{([^}]*)\}\s*from\s*'three';", controls)
    if imports is None:
        raise RuntimeError("OrbitControls.js: no import from 'three' at its start")
    names = ",".join(n.strip() for n in imports.group(1).split(",") if n.strip())
    rest, exported = _module_as_object(controls[imports.end() :], "OrbitControls.js")
    if exported != "OrbitControls:OrbitControls":
        raise RuntimeError(f"OrbitControls.js: unexpected exports {exported}")
    orbit = (
        f'const OrbitControls=(function(){{"use strict";const {{{names}}}=THREE;'
        f"{rest}\nreturn OrbitControls;}})();\n"
    )
    return three + orbit


def _b64(array: np.ndarray, dtype: str = "<f8") -> str:
    """An array as base64 of its little-endian bytes (float64 by default: exact), row-major."""
    raw = np.ascontiguousarray(array, dtype=dtype).tobytes()
    return base64.b64encode(raw).decode("ascii")


def _meshes(scene: RobotScene) -> list[dict]:
    """Each mesh: its link (0: the base), placement in it (3x4, float64), vertices (float32,
    m) and triangles (uint32)."""
    return [
        {
            "link": int(m.link),
            "part": m.part,
            "placement": _b64(np.asarray(m.placement)[:3, :]),
            "vertices": _b64(m.vertices, "<f4"),
            "faces": _b64(m.faces, "<u4"),
        }
        for m in scene.meshes
    ]


def _points(scene: RobotScene) -> dict | None:
    """The point cloud: positions (float64), values (NaN: none) and the legend's range."""
    cloud = scene.points
    if cloud is None:
        return None
    values = np.asarray(cloud.values, dtype=float)
    finite = values[np.isfinite(values)]
    lo, hi = (float(finite.min()), float(finite.max())) if finite.size else (0.0, 0.0)
    return {
        "count": len(values),
        "xyz": _b64(cloud.points),
        "values": _b64(values),
        "label": cloud.label,
        "lo": lo,
        "hi": hi,
        "names": list(cloud.names),
    }


def scene_data(scene: RobotScene) -> dict:
    """The page's data: names, and every array as base64 float64 (see ``assets/view.js``).

    ``link_frames``, ``tool_frame`` and ``named_frames`` keep the top three rows of each 4x4
    (rotation and origin, row-major); ``skeleton`` is (N, 2n + 2, 3), ``joint_axes`` (N, n, 3).
    ``meshes`` lists each mesh (vertices float32, faces uint32, its placement float64);
    ``points`` is the point cloud or ``None``.
    """
    named = list(scene.named_frames)
    frames = (
        np.stack([scene.named_frames[k] for k in named], axis=1)
        if named
        else np.zeros((scene.samples, 0, 4, 4))
    )
    return {
        "robot": scene.robot,
        "source": scene.source,
        "links": list(scene.link_names),
        "joints": list(scene.joint_names),
        "kinds": list(scene.joint_kinds),
        "named": named,
        "samples": scene.samples,
        "t": _b64(scene.t),
        "q": _b64(scene.q),
        "skeleton": _b64(scene.skeleton),
        "link_frames": _b64(scene.link_frames[:, :, :3, :]),
        "joint_axes": _b64(scene.joint_axes),
        "tool_frame": _b64(scene.tool_frame[:, :3, :]),
        "named_frames": _b64(frames[:, :, :3, :]),
        "meshes": _meshes(scene),
        "points": _points(scene),
    }


def _script_text(text: str) -> str:
    """``text``, checked to hold nothing that ends a ``<script>`` element early."""
    lowered = text.lower()
    if "</script" in lowered or "<!--" in lowered:
        raise RuntimeError("a script of the page holds '</script' or '<!--'")
    return text


def view_html(scene: RobotScene, *, title: str | None = None) -> str:
    """The page that draws ``scene``: one HTML document, every script inlined.

    Parameters
    ----------
    scene
        The robot's frames at each sample (:func:`robomodel.studies.scene.robot_scene`).
    title
        The page's heading; default ``"<robot>: 3D view"``.

    Returns
    -------
    str
        The HTML text (UTF-8). It names no URL: nothing is fetched when it is viewed.
    """
    heading = title or f"{scene.robot}: 3D view"
    data = json.dumps(scene_data(scene), separators=(",", ":")).replace("<", "\\u003c")
    motion = (
        f"{scene.samples:,} samples, t = {scene.t[0]:g} … {scene.t[-1]:g} s"
        if scene.samples > 1
        else "one configuration"
    )
    fields = {
        "title": html.escape(heading),
        "source": html.escape(scene.source),
        "motion": html.escape(motion),
        "note": html.escape(" · ".join(scene.notes) or SHAPES_NOTE),
        "version": html.escape(f"robomodel {__version__} · three.js {THREE_VERSION}"),
        "three_version": THREE_VERSION,
        "data": data,
        "licence": _asset("three.LICENSE").strip().replace("--", "- -"),
        "three": _script_text(three_script()),
        "view": _script_text(_asset("view.js")),
    }
    return _PAGE.format(**fields)


def write_view(scene: RobotScene, path: str | Path, *, title: str | None = None) -> Path:
    """Write :func:`view_html` of ``scene`` to ``path`` atomically; returns the path."""
    return atomic_write_text(Path(path), view_html(scene, title=title))


def view_markdown(what: str, name: str = VIEW_FILE) -> list[str]:
    """A report's first lines: the link to its 3D view ``name`` (what it shows), a blank."""
    return [
        f"**[The robot in 3D: {what}]({name})** — one page that opens offline in any "
        "browser (orbit, zoom; play the motion, `#t=SECONDS` opens it at an instant).",
        "",
    ]


_PAGE = """<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<title>{title}</title>
<!-- This page holds three.js {three_version} (three.module.min.js and OrbitControls.js),
under its licence:

{licence}
-->
<style>
html, body {{ margin: 0; height: 100%; font: 14px/1.35 system-ui, sans-serif; color: #1f2328; }}
body {{ display: flex; flex-direction: column; }}
header {{ padding: 8px 14px; border-bottom: 1px solid #d0d7de; }}
header h1 {{ font-size: 17px; margin: 0 0 2px; }}
header p {{ margin: 0; color: #57606a; font-size: 12.5px; }}
main {{ flex: 1; display: flex; min-height: 0; }}
#view {{ flex: 1; position: relative; min-width: 0; }}
#view canvas {{ display: block; }}
aside {{ width: 270px; padding: 10px 12px; border-left: 1px solid #d0d7de; overflow: auto; }}
aside h2 {{ font-size: 13px; margin: 12px 0 4px; }}
table {{ border-collapse: collapse; font-variant-numeric: tabular-nums; }}
td {{ padding: 1px 6px 1px 0; }} td:nth-child(2) {{ text-align: right; }}
#tip {{ position: absolute; background: rgba(31,35,40,.88); color: #fff; padding: 3px 7px;
  border-radius: 4px; font-size: 12.5px; pointer-events: none; white-space: nowrap; }}
#motion {{ padding: 6px 14px; border-top: 1px solid #d0d7de; display: flex; gap: 12px;
  align-items: center; }}
#slider {{ flex: 1; }}
#clock {{ font-variant-numeric: tabular-nums; min-width: 190px; }}
.key span {{ display: inline-block; width: 10px; height: 10px; margin: 0 3px 0 8px; }}
label {{ display: block; }}
[hidden] {{ display: none !important; }}
</style>
</head>
<body>
<header>
<h1>{title}</h1>
<p>{source} · {motion} · {note} · {version}</p>
</header>
<main>
<div id="view"><div id="tip" hidden></div>
<p id="nowebgl" hidden>This browser gives the page no WebGL, so the robot cannot be drawn.</p>
</div>
<aside>
<h2>Joint values</h2>
<table id="values"></table>
<h2>Show</h2>
<label><input type="checkbox" id="show-meshes" checked> meshes</label>
<label><input type="checkbox" id="show-robot" checked> links and joints (shapes)</label>
<label><input type="checkbox" id="show-axes" checked> joint axes (arrows)</label>
<label><input type="checkbox" id="show-frames" checked> link and tool frames</label>
<label><input type="checkbox" id="show-named" checked> named frames</label>
<label><input type="checkbox" id="show-path" checked> tool path</label>
<label><input type="checkbox" id="show-points" checked> points</label>
<label><input type="checkbox" id="show-grid" checked> floor grid</label>
<p><button id="home" type="button">reset view</button></p>
<h2>Key</h2>
<p class="key">frames:<span style="background:#e03131"></span>x<span
 style="background:#2f9e44"></span>y<span style="background:#1c7ed6"></span>z<br>
joint axes:<span style="background:#d4a017"></span>positive motion<br>
tool:<span style="background:#d62f2f"></span>point and path</p>
<div id="legend" hidden><h2 id="legend-title"></h2>
<canvas id="legend-bar" width="240" height="14"></canvas>
<p><span id="legend-lo"></span><span id="legend-hi" style="float:right"></span><br>
<span id="legend-none"></span></p></div>
<p id="gridnote"></p>
<p>Drag to orbit, scroll to zoom, right-drag to pan; hover for names. The address's
<code>#t=SECONDS</code> opens the page at that instant.</p>
</aside>
</main>
<div id="motion" hidden>
<button id="play" type="button">▶ play</button>
<input id="slider" type="range" min="0" max="0" step="1" value="0" aria-label="time">
<span id="clock"></span>
<label style="display:inline">speed <select id="speed">
<option value="0.1">0.1×</option><option value="0.25">0.25×</option>
<option value="0.5">0.5×</option><option value="1" selected>1×</option>
<option value="2">2×</option><option value="5">5×</option></select></label>
</div>
<script type="application/json" id="robomodel-scene">{data}</script>
<script>{three}</script>
<script>{view}</script>
</body>
</html>
"""
