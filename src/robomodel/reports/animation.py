"""A robot's motion as an animation file (GIF, or MP4 where ffmpeg is installed), for slides
and READMEs, drawn by matplotlib from the same :class:`~robomodel.studies.scene.RobotScene`
as the 3D page.

matplotlib, not the browser: the page would have to be filmed frame by frame (a
screen-capture loop in a browser with a display or a GPU), while matplotlib is a lean
dependency already and draws headless anywhere (the Agg backend). A frame shows the
skeleton (the base origin, each joint's origin and link frame's origin, the tool point),
the joints, the link and tool frames as RGB triads and the tool's path so far, on 3D axes
with equal scales; meshes are left to the page. Pillow (matplotlib's own dependency) writes
the GIF; the MP4 needs ``ffmpeg`` on the PATH.

Examples
--------
>>> frame_indices(np.linspace(0.0, 2.0, 201), fps=10, most=100).size
21
"""

from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path

import numpy as np

from robomodel.core.errors import Error
from robomodel.studies.scene import RobotScene

__all__ = ["FORMATS", "MAX_FRAMES", "frame_indices", "write_animation"]

FORMATS = (".gif", ".mp4")
"""The animation files written: by suffix."""

MAX_FRAMES = 300
"""Most frames of an animation (15 s at 20 frames/s): a GIF of a 900 x 750 view is then
a few MB; a longer motion is played faster (the frames' times are printed on them)."""

_TRIAD = ("#e03131", "#2f9e44", "#1c7ed6")


def frame_indices(t: np.ndarray, *, fps: float, most: int = MAX_FRAMES) -> np.ndarray:
    """The samples shown: one per frame at ``fps`` over ``t`` (s), nearest, at most ``most``."""
    t = np.asarray(t, dtype=float)
    if len(t) < 2:
        return np.zeros(1, dtype=int)
    count = int(min(most, max(2, round((t[-1] - t[0]) * fps) + 1)))
    wanted = np.linspace(t[0], t[-1], count)
    right = np.clip(np.searchsorted(t, wanted), 1, len(t) - 1)
    nearer = np.where(wanted - t[right - 1] <= t[right] - wanted, right - 1, right)
    return np.asarray(nearer, dtype=int)


def _limits(scene: RobotScene) -> tuple[np.ndarray, float]:
    """The centre and half-size of a cube holding every point of every sample (m)."""
    pts = scene.skeleton.reshape(-1, 3)
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    lo[2], hi[2] = min(lo[2], 0.0), max(hi[2], 0.0)
    return (lo + hi) / 2, max(float((hi - lo).max()) / 2 * 1.1, 0.05)


def write_animation(
    scene: RobotScene,
    path: str | Path,
    *,
    fps: float = 20.0,
    most: int = MAX_FRAMES,
    progress: Callable[[int, int], None] | None = None,
) -> tuple[Path, int]:
    """Draw ``scene`` frame by frame into ``path`` (``.gif`` or ``.mp4``).

    Parameters
    ----------
    scene
        The frames to draw (:func:`robomodel.studies.scene.robot_scene`).
    path
        The file to write (atomically: a partial file never takes its name).
    fps
        Frames per second; one frame per ``1/fps`` s of the motion, at most ``most``.
    progress
        Called as ``progress(done, total)`` after each frame.

    Returns
    -------
    path, frames
        The file written and its frame count.

    Raises
    ------
    robomodel.Error
        Another suffix, or ``.mp4`` without ffmpeg (the message starts ``path:``).
    """
    import matplotlib

    matplotlib.use("Agg", force=False)
    from matplotlib import animation
    from matplotlib.figure import Figure

    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in FORMATS:
        raise Error(f"path: {path.name}: an animation is .gif or .mp4")
    if suffix == ".mp4" and not animation.writers.is_available("ffmpeg"):
        raise Error(f"path: {path.name}: an MP4 needs ffmpeg on the PATH; write a .gif instead")
    if not (fps > 0 and np.isfinite(fps)):
        raise Error(f"fps: {fps}: frames per second must be positive")
    shown = frame_indices(scene.t, fps=fps, most=most)
    centre, half = _limits(scene)
    fig = Figure(figsize=(6.0, 5.0), dpi=100)
    ax = fig.add_subplot(projection="3d")
    ax.set_box_aspect((1, 1, 1))
    for set_lim, c in zip((ax.set_xlim, ax.set_ylim, ax.set_zlim), centre, strict=True):
        set_lim(c - half, c + half)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_zlabel("z (m)")
    ax.view_init(elev=22, azim=-58)
    (links,) = ax.plot([], [], [], "-", color="#3f7fbf", lw=4, solid_capstyle="round")
    (joints,) = ax.plot([], [], [], "o", color="#2b2f36", ms=5)
    (tool,) = ax.plot([], [], [], "o", color="#d62f2f", ms=6)
    (trace,) = ax.plot([], [], [], "-", color="#d62f2f", lw=1)
    n = scene.dof
    triads = [[ax.plot([], [], [], "-", color=c, lw=1.5)[0] for c in _TRIAD] for _ in range(n + 1)]
    title = ax.set_title(scene.robot)
    length = 0.18 * half

    def draw(frame: int) -> list:
        k = int(shown[frame])
        s = scene.skeleton[k]
        links.set_data_3d(*s.T)
        joints.set_data_3d(*scene.joint_origins(k).T)
        tool.set_data_3d(*scene.tool[k : k + 1].T)
        path_so_far = scene.tool[: k + 1]
        trace.set_data_3d(*path_so_far.T)
        frames = [*scene.link_frames[k], scene.tool_frame[k]]
        for lines, m in zip(triads, frames, strict=True):
            for c, line in enumerate(lines):
                tip = m[:3, 3] + length * m[:3, c]
                line.set_data_3d(*np.stack([m[:3, 3], tip]).T)
        if scene.samples > 1:
            title.set_text(f"{scene.robot}   t = {scene.t[k]:.2f} s")
        return [links, joints, tool, trace, title, *sum(triads, [])]

    movie = animation.FuncAnimation(fig, draw, frames=len(shown), blit=False)
    if suffix == ".gif":
        writer: animation.AbstractMovieWriter = animation.PillowWriter(fps=fps)
    else:
        writer = animation.FFMpegWriter(fps=fps)
    temporary = path.with_name(f".{path.stem}.partial{suffix}")
    try:
        movie.save(
            str(temporary),
            writer=writer,
            progress_callback=(lambda i, total: progress(i + 1, total)) if progress else None,
        )
        os.replace(temporary, path)
    finally:
        if temporary.exists():
            temporary.unlink()
    return path, len(shown)
