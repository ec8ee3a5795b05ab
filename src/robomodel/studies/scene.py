"""What a 3D view of a robot shows, computed: every frame at every time sample, by numpy fk.

:func:`robot_scene` takes joint values (one configuration, or a motion sampled in time) and
returns a :class:`RobotScene`: the link frames ``A_0i`` (:class:`~robomodel.compiled.frames.
LinkFrames`, the numbers ``robomodel fk`` prints), each joint's own frame and its axis, the
named frames, the tool frame and the gripper point, and the skeleton the links are drawn
along (the base origin, then each joint's origin and its link frame's origin, then the tool
point). Nothing is compiled. :func:`read_trajectory` reads the motion from a
``trajectory.csv`` as ``robomodel simulate`` and ``robomodel reach`` write it. The page
that draws a scene is :mod:`robomodel.reports.view_page`; it computes nothing.

Examples
--------
>>> import numpy as np
>>> from robomodel.description.robot_file import load_robot
>>> scene = robot_scene(load_robot("mp5"), np.zeros(5))
>>> scene.samples, scene.dof, scene.skeleton.shape
(1, 5, (1, 12, 3))
>>> [float(v) for v in scene.tool[0]] == [float(v) for v in scene.tool_frame[0, :3, 3]]
True
"""

from __future__ import annotations

import csv
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from robomodel.compiled.frames import LinkFrames, frame_placements
from robomodel.core.errors import Error
from robomodel.description.robot import Robot

__all__ = [
    "MAX_PAGE_SAMPLES",
    "MAX_SAMPLES",
    "PointCloud",
    "RobotScene",
    "TrajectoryFileError",
    "read_trajectory",
    "robot_scene",
    "thinned",
    "trajectory_scene",
    "workspace_scene",
]

MAX_SAMPLES = 100_000
"""Most time samples a scene holds: a 7-joint arm's frames are ~200 numbers a sample, so
this is a page of ~160 MB; a longer motion is a mistake (keep one sample in k)."""

MAX_PAGE_SAMPLES = 2_000
"""Most samples of a motion a report's page shows (:func:`trajectory_scene` keeps one in k
and the last): ~2.1 KB a sample for a 6-joint arm (a UR5's 1 668 samples of a 10 s motion
are 3.5 MB of the page's 4.3 MB), so ~5 MB at most for a 7-joint one, where 10 001 samples
would be ~25 MB; the page says when it kept fewer than the motion has."""

_AXES = {"x": 0, "y": 1, "z": 2}


@dataclass(frozen=True)
class PointCloud:
    """Points drawn beside the robot, coloured by a value (a sizing's targets by the force
    they need).

    Attributes
    ----------
    points : ndarray, shape (M, 3)
        In ``O_0``, m.
    values : ndarray, shape (M,)
        The colour's quantity; NaN where there is none (a target not reached: grey).
    label : str
        What the value is, with its unit (the legend's title).
    names : tuple of str
        What each point is called on hover (optional, M or none).
    """

    points: np.ndarray
    values: np.ndarray
    label: str
    names: tuple[str, ...] = ()


class TrajectoryFileError(Error, ValueError):
    """A trajectory file that cannot be shown: one line naming the file, column or row."""


@dataclass(frozen=True)
class RobotScene:
    """A robot's frames at each time sample, in the base frame ``O_0`` (m), for drawing.

    Attributes
    ----------
    robot : str
        The robot's name.
    source : str
        The file (or catalog name) it was read from.
    link_names, joint_names : tuple of str
        One per link and joint, base to tip.
    joint_kinds : tuple of str
        ``"revolute"`` or ``"prismatic"``, one per joint.
    t : ndarray, shape (N,)
        Time of each sample, s (``[0.0]`` for one configuration).
    q : ndarray, shape (N, n)
        Joint values, rad | m.
    link_frames : ndarray, shape (N, n, 4, 4)
        ``A_0i``: link i's frame in ``O_0`` (``LinkFrames.frames``).
    joint_frames : ndarray, shape (N, n, 4, 4)
        Each joint's own frame just after its motion (``LinkFrames.joint_frames``).
    joint_axes : ndarray, shape (N, n, 3)
        Unit vector of each joint's positive motion in ``O_0`` (the sign of ``-q`` joints in).
    tool_frame : ndarray, shape (N, 4, 4)
        The tool frame in ``O_0``.
    named_frames : dict of str to ndarray, shape (N, 4, 4)
        The robot's named frames (URDF fixed links, MJCF sites...), the tool left out.
    skeleton : ndarray, shape (N, 2n + 2, 3)
        The points the links are drawn between: ``O_0``'s origin, then for each link i its
        joint's origin and its frame's origin, then the gripper point. Coincident points
        (a DH row without offset) stand for no segment.
    meshes : tuple of robomodel.studies.meshes.SceneMesh
        The robot file's meshes, each in its link's frame (empty: links drawn as shapes).
    points : PointCloud, optional
        Points drawn beside the robot (a workspace's targets).
    notes : tuple of str
        What the page says of how it draws (meshes or shapes, samples kept of a motion).
    """

    robot: str
    source: str
    link_names: tuple[str, ...]
    joint_names: tuple[str, ...]
    joint_kinds: tuple[str, ...]
    t: np.ndarray
    q: np.ndarray
    link_frames: np.ndarray
    joint_frames: np.ndarray
    joint_axes: np.ndarray
    tool_frame: np.ndarray
    named_frames: dict[str, np.ndarray] = field(default_factory=dict)
    skeleton: np.ndarray = field(default_factory=lambda: np.zeros((0, 2, 3)))
    meshes: tuple = ()
    points: PointCloud | None = None
    notes: tuple[str, ...] = ()

    @property
    def samples(self) -> int:
        """N, the number of time samples."""
        return len(self.t)

    @property
    def dof(self) -> int:
        """n, the number of joints."""
        return len(self.joint_names)

    @property
    def tool(self) -> np.ndarray:
        """The gripper point at each sample, (N, 3), m."""
        return self.tool_frame[:, :3, 3]

    def joint_origins(self, k: int) -> np.ndarray:
        """Each joint's origin at sample ``k``, (n, 3), m."""
        return self.joint_frames[k, :, :3, 3]


def robot_scene(
    robot: Robot,
    q: np.ndarray,
    t: np.ndarray | None = None,
    *,
    meshes: bool = True,
    points: PointCloud | None = None,
    notes: tuple[str, ...] = (),
) -> RobotScene:
    """Every frame of ``robot`` at each configuration of ``q``, by numpy forward kinematics.

    Parameters
    ----------
    robot
        The robot; its geometry must be numeric (masses may stay symbolic).
    q
        Joint values, rad | m: shape (n,) for one configuration, (N, n) for a motion.
    t
        The samples' times, s, shape (N,), increasing; default ``0, 1, ..., N-1``
        (``[0]`` for one configuration).
    meshes
        Read the meshes the robot's URDF or MJCF names (:func:`robomodel.studies.meshes.
        link_meshes`; the file as loaded in this process); ``False``: shapes only.
    points
        Points to draw beside the robot.
    notes
        More for the page to say.

    Returns
    -------
    RobotScene

    Raises
    ------
    robomodel.Error
        ``q`` of the wrong shape or not finite, ``t`` not increasing or of another length,
        more than :data:`MAX_SAMPLES` samples (the message starts ``q:`` or ``t:``).
    """
    kinematics = LinkFrames(robot)
    n = kinematics.n
    q = np.atleast_2d(np.asarray(q, dtype=float))
    if q.ndim != 2 or q.shape[1] != n or len(q) == 0:
        shape = "x".join(map(str, np.shape(q)))
        raise Error(f"q: expected {n} joint values per sample, got shape {shape}")
    if not np.all(np.isfinite(q)):
        raise Error("q: joint values must be finite")
    if len(q) > MAX_SAMPLES:
        raise Error(f"q: {len(q):,} samples: at most {MAX_SAMPLES:,} (keep one in k)")
    t = np.arange(len(q), dtype=float) if t is None else np.asarray(t, dtype=float)
    if t.shape != (len(q),):
        raise Error(f"t: expected {len(q)} times, one per sample, got {t.shape}")
    if not np.all(np.isfinite(t)) or np.any(np.diff(t) <= 0):
        raise Error("t: times must be finite and increasing")
    links = np.array([kinematics.frames(row) for row in q])
    joints = np.array([kinematics.joint_frames(row) for row in q])
    resolved = kinematics.robot
    signs = np.array([float(j.sign) for j in resolved.joints])
    columns = [_AXES[j.axis] for j in resolved.joints]
    axes = np.stack([joints[:, i, :3, c] for i, c in enumerate(columns)], axis=1)
    axes = axes * signs[None, :, None]
    placements = [frame_placements(kinematics, row) for row in q]
    named = {name: np.array([p[name] for p in placements]) for name in placements[0]}
    tool_frame = named.pop("tool")
    skeleton = np.empty((len(q), 2 * n + 2, 3))
    skeleton[:, 0] = 0.0
    skeleton[:, 1 : 2 * n + 1 : 2] = joints[:, :, :3, 3]
    skeleton[:, 2 : 2 * n + 2 : 2] = links[:, :, :3, 3]
    skeleton[:, -1] = tool_frame[:, :3, 3]
    drawn: tuple = ()
    note = "links drawn as shapes (no meshes asked)"
    if meshes:
        from robomodel.studies.meshes import link_meshes

        drawn, note = link_meshes(robot)
    return RobotScene(
        robot=resolved.name,
        source=str(resolved.source or resolved.name),
        link_names=tuple(link.name for link in resolved.links),
        joint_names=tuple(j.name for j in resolved.joints),
        joint_kinds=tuple(j.kind for j in resolved.joints),
        t=t,
        q=q,
        link_frames=links,
        joint_frames=joints,
        joint_axes=axes,
        tool_frame=tool_frame,
        named_frames=named,
        skeleton=skeleton,
        meshes=drawn,
        points=points,
        notes=(note, *notes),
    )


def thinned(
    t: np.ndarray, q: np.ndarray, most: int = MAX_PAGE_SAMPLES
) -> tuple[np.ndarray, np.ndarray, str | None]:
    """``(t, q, note)``: at most ``most`` samples of a motion, one in k and the last.

    ``note`` says what was kept (``None`` where nothing was left out).
    """
    t, q = np.asarray(t, dtype=float), np.atleast_2d(np.asarray(q, dtype=float))
    if len(t) <= most:
        return t, q, None
    k = -(-(len(t) - 1) // (most - 1))  # ceil: (len - 1) / k intervals, the last kept
    keep = np.arange(0, len(t), k)
    if keep[-1] != len(t) - 1:
        keep = np.append(keep, len(t) - 1)
    note = f"{len(keep):,} of the motion's {len(t):,} samples shown (one in {k}, and the last)"
    return t[keep], q[keep], note


def trajectory_scene(
    robot: Robot,
    t: np.ndarray,
    q: np.ndarray,
    *,
    most: int = MAX_PAGE_SAMPLES,
    meshes: bool = True,
    what: str | None = None,
) -> RobotScene:
    """A motion's scene for a report's page: at most ``most`` samples (:func:`thinned`).

    Parameters
    ----------
    robot
        The robot.
    t, q
        The motion: times (N,), s, and joint values (N, n), rad | m.
    most
        Most samples kept (default :data:`MAX_PAGE_SAMPLES`).
    meshes
        Draw the robot file's meshes.
    what
        What the motion is, for the page (``"the planned motion"``).
    """
    t, q, note = thinned(t, q, most)
    notes = tuple(n for n in (what, note) if n)
    return robot_scene(robot, q, t, meshes=meshes, notes=notes)


def workspace_scene(
    robot: Robot,
    points: np.ndarray,
    values: np.ndarray,
    label: str,
    *,
    q: np.ndarray | None = None,
    meshes: bool = True,
) -> RobotScene:
    """The robot at rest (``q``, default zero) beside points coloured by ``values``.

    Parameters
    ----------
    points : ndarray, shape (M, 3)
        m, in ``O_0``.
    values : ndarray, shape (M,)
        The colour's quantity; NaN for none (drawn grey).
    label
        The legend's title, with the unit.
    """
    points = np.asarray(points, dtype=float).reshape(-1, 3)
    values = np.asarray(values, dtype=float).reshape(-1)
    if len(values) != len(points):
        raise Error(f"values: expected {len(points)} values, one per point, got {len(values)}")
    q0 = np.zeros(robot.dof) if q is None else np.asarray(q, dtype=float)
    cloud = PointCloud(points, values, label)
    return robot_scene(robot, q0, meshes=meshes, points=cloud)


def read_trajectory(path: str | Path, dof: int) -> tuple[np.ndarray, np.ndarray]:
    """The times and joint values of a ``trajectory.csv`` (``t, q1..qn, ...``).

    Parameters
    ----------
    path
        The CSV file as ``robomodel simulate`` or ``reach`` writes it (a header row naming
        ``t, q1..qn``; other columns are read past), or the results folder holding it.
    dof
        The robot's joint count n: the file must have exactly ``q1..qn``.

    Returns
    -------
    t : ndarray, shape (N,)
        s, increasing.
    q : ndarray, shape (N, n)
        rad | m.

    Raises
    ------
    TrajectoryFileError
        One line naming the file and the column or row (1-based, the header is row 1): no
        such file, a column missing, more joints than the robot has, a value that is not a
        finite number, times that do not increase, no rows, more than :data:`MAX_SAMPLES`.
    """
    path = Path(path)
    if path.is_dir():
        path = path / "trajectory.csv"
    source = str(path)
    if not path.is_file():
        raise TrajectoryFileError(f"{source}: no such file")
    try:
        with open(path, newline="", encoding="utf-8-sig") as f:
            rows = [r for r in csv.reader(f) if any(cell.strip() for cell in r)]
    except OSError as exc:
        raise TrajectoryFileError(f"{source}: cannot read: {exc.strerror or exc}") from None
    except UnicodeDecodeError as exc:
        raise TrajectoryFileError(f"{source}: not a UTF-8 text file ({exc.reason})") from None
    except csv.Error as exc:
        raise TrajectoryFileError(f"{source}: not a CSV file ({exc})") from None
    if not rows:
        raise TrajectoryFileError(f"{source}: empty (expected a header row t, q1..q{dof})")
    header = [h.strip() for h in rows[0]]
    wanted = ["t", *(f"q{i}" for i in range(1, dof + 1))]
    for name in wanted:
        if name not in header:
            raise TrajectoryFileError(
                f"{source}: column '{name}': missing (the header must name t, q1..q{dof}; "
                f"it has {', '.join(header[:8])}{'...' if len(header) > 8 else ''})"
            )
    if f"q{dof + 1}" in header:
        raise TrajectoryFileError(
            f"{source}: column 'q{dof + 1}': the robot has {dof} joints, the file has more"
        )
    if len(rows) < 2:
        raise TrajectoryFileError(f"{source}: no samples below the header")
    if len(rows) - 1 > MAX_SAMPLES:
        raise TrajectoryFileError(
            f"{source}: {len(rows) - 1:,} samples: at most {MAX_SAMPLES:,} (keep one row in k)"
        )
    index = [header.index(name) for name in wanted]
    data = np.empty((len(rows) - 1, len(index)))
    for r, row in enumerate(rows[1:], start=2):
        for c, k in enumerate(index):
            try:
                data[r - 2, c] = float(row[k])
            except (IndexError, ValueError):
                cell = row[k].strip()[:40] if k < len(row) else "nothing"
                raise TrajectoryFileError(
                    f"{source}: row {r}, column '{wanted[c]}': {cell!r} is not a number"
                ) from None
            if not np.isfinite(data[r - 2, c]):
                raise TrajectoryFileError(
                    f"{source}: row {r}, column '{wanted[c]}': not a finite number"
                )
    t = data[:, 0]
    bad = np.flatnonzero(np.diff(t) <= 0)
    if bad.size:
        r = int(bad[0]) + 3
        raise TrajectoryFileError(
            f"{source}: row {r}, column 't': time does not increase "
            f"({t[r - 3]:g} then {t[r - 2]:g})"
        )
    return t, data[:, 1:]
