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
    p.add_argument(
        "--out", required=True, metavar="FILE", help="the HTML file to write (e.g. view.html)"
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


def _out_file(text: str) -> Path:
    """``--out`` as a file to write, checked before any work."""
    from robomodel.cli.arguments import UsageError

    path = Path(text)
    if path.is_dir():
        raise UsageError(f"--out: {text[:200]} is a folder; name the HTML file to write")
    if not path.parent.is_dir():
        raise UsageError(f"--out: {str(path.parent)[:200]}: no such folder")
    return path


def view_command(args: argparse.Namespace) -> int:
    """Check the arguments, compute the frames, write the page; one line on each stream."""
    from robomodel.cli.arguments import UsageError, robot_from_args, vector
    from robomodel.reports.view_page import write_view
    from robomodel.studies.scene import read_trajectory, robot_scene

    out = _out_file(args.out)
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
    scene = robot_scene(robot, q, t)
    print(f"robomodel: view: {robot.name}, {what}; writing {out}", file=sys.stderr, flush=True)
    path = write_view(scene, out, title=args.title)
    size = path.stat().st_size
    print(f"wrote {path} ({size / 1e6:.1f} MB: {robot.name}, {what}; links drawn as shapes)")
    return 0
