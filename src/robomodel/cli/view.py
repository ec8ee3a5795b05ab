"""The ``view`` verb: the robot drawn in 3D as one HTML page that opens offline (its options
and its command; the frames are :func:`robomodel.studies.scene.robot_scene`'s, the page
:func:`robomodel.reports.view_page.write_view`'s). Imports nothing heavy until the verb runs: the
parser imports this module for :data:`VIEW_VERB`."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from robomodel.cli.options import Parser, Verb, robot_args

__all__ = ["VIEW_VERB", "view_command", "view_options"]


def view_options(p: Parser) -> None:
    """The options of ``robomodel view``."""
    robot_args(p)
    p.add_argument(
        "--q",
        metavar="Q1,...,Qn",
        help="the configuration to draw, rad | m (default: zero; not with --trajectory)",
    )
    p.add_argument(
        "--trajectory",
        metavar="CSV|DIR",
        help="a motion to play: a trajectory.csv (t, q1..qn, ... as simulate and reach write "
        "it) or the results folder holding one",
    )
    p.add_argument(
        "--title", metavar="TEXT", help="the page's heading (default: '<robot>: 3D view')"
    )
    p.add_argument("--out", metavar="FILE", help="the HTML file to write (e.g. view.html)")
    p.add_argument(
        "--animation",
        metavar="FILE",
        help="also (or only) an animation of the motion: a .gif, or an .mp4 where ffmpeg is "
        "installed (drawn by matplotlib: the skeleton, joints, frames and tool path)",
    )
    p.add_argument(
        "--fps",
        type=float,
        default=20.0,
        metavar="N",
        help="the animation's frames per second, one per 1/N s of the motion (default 20; at "
        "most 300 frames: a longer motion plays faster)",
    )
    p.add_argument(
        "--no-meshes",
        action="store_true",
        help="draw the links as shapes even where the URDF or MJCF names meshes",
    )


VIEW_VERB = Verb(
    "the robot drawn in 3D: one HTML page that opens offline (a pose or a motion)",
    "Write one self-contained HTML page that draws the robot in 3D in any browser, offline: "
    "links as shapes between the joints, joint axes as arrows, the link, tool and named frames "
    "as RGB triads, names on hover; orbit, zoom, pan; a floor grid in metres. With "
    "--trajectory: play/pause, a time slider, the speed, the tool's path, the time and joint "
    "values. The address's #t=SECONDS opens the page at that instant.",
    view_options,
)
"""``robomodel view``: its line in ``robomodel --help``, its description, its options."""


def _out_file(text: str, option: str = "--out", what: str = "the HTML file") -> Path:
    """``--out`` (or ``--animation``) as a file to write, checked before any work."""
    from robomodel.cli.arguments import UsageError

    path = Path(text)
    if path.is_dir():
        raise UsageError(f"{option}: {text[:200]} is a folder; name {what} to write")
    if not path.parent.is_dir():
        raise UsageError(f"{option}: {str(path.parent)[:200]}: no such folder")
    return path


def _animation_file(text: str) -> Path:
    """``--animation``: a .gif, or an .mp4 where ffmpeg is installed."""
    import shutil

    from robomodel.cli.arguments import UsageError

    path = _out_file(text, "--animation", "the .gif or .mp4 file")
    suffix = path.suffix.lower()
    if suffix not in (".gif", ".mp4"):
        raise UsageError(f"--animation: {path.name[:200]}: write a .gif or an .mp4")
    if suffix == ".mp4" and shutil.which("ffmpeg") is None:
        raise UsageError(f"--animation: {path.name[:200]}: an MP4 needs ffmpeg; write a .gif")
    return path


def view_command(args: argparse.Namespace) -> int:
    """Check the arguments, compute the frames, write the page; one line on each stream."""
    from robomodel.cli.arguments import UsageError, robot_from_args, vector
    from robomodel.reports.view_page import write_view
    from robomodel.studies.scene import read_trajectory, robot_scene

    if args.out is None and args.animation is None:
        raise UsageError("--out: name the HTML file to write (or --animation FILE.gif)")
    out = _out_file(args.out) if args.out is not None else None
    movie = _animation_file(args.animation) if args.animation is not None else None
    if not (args.fps > 0 and args.fps <= 1000):
        raise UsageError(f"--fps: {args.fps:g}: frames per second, above 0 and at most 1000")
    if args.q is not None and args.trajectory is not None:
        raise UsageError("--q: draws one configuration; --trajectory a motion: give one")
    robot = robot_from_args(args)
    n = robot.dof
    if args.trajectory is not None:
        t, q = read_trajectory(args.trajectory, n)
        what = f"{len(t):,} samples over {t[-1] - t[0]:g} s"
    else:
        q = vector(args.q, n, "q")
        t = None
        if q is None:
            q = vector(",".join(["0"] * n), n, "q")
        what = "one configuration"
    scene = robot_scene(robot, q, t, meshes=not args.no_meshes)
    drawn = scene.notes[0].split(" (")[0]
    if out is not None:
        print(f"robomodel: view: {robot.name}, {what}; writing {out}", file=sys.stderr, flush=True)
        path = write_view(scene, out, title=args.title)
        size = path.stat().st_size
        print(f"wrote {path} ({size / 1e6:.1f} MB: {robot.name}, {what}; {drawn})")
    if movie is not None:
        _write_movie(scene, movie, args.fps, what)
    return 0


def _write_movie(scene, movie: Path, fps: float, what: str) -> None:
    """The animation, with its progress on stderr once it has run for a second."""
    import time

    from robomodel.reports.animation import write_animation

    start, said = time.perf_counter(), [0.0]

    def progress(done: int, total: int) -> None:
        now = time.perf_counter() - start
        if now > 1.0 and (now - said[0] >= 1.0 or done == total):
            said[0] = now
            print(f"robomodel: view: frame {done}/{total}", file=sys.stderr, flush=True)

    path, frames = write_animation(scene, movie, fps=fps, progress=progress)
    size = path.stat().st_size
    print(f"wrote {path} ({size / 1e6:.1f} MB: {frames} frames at {fps:g}/s; {what})")
