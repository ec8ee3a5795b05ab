"""Where the link frames, the named frames and the tool frame are: kinematics alone.

A named frame (a URDF fixed link, a sensor, the tool) is fixed to a link, so its placement is
that link's frame ``A_0i(q)`` times a constant; nothing about it needs compiling.

The link frames themselves need no compiling either: :class:`LinkFrames` multiplies each
link's constant factors (taken once from the description, sines and cosines of constant
angles exactly: ``cos(pi/2)`` is 0, not 6e-17) with the joint's own motion, in numpy. That
is what ``robomodel fk`` answers with: it derives nothing and builds no kernel, so asking
where a robot's tool is never waits for its dynamics to compile (measured beside Pinocchio
in ``benchmarks/bench_first_use.py``). A compiled model's ``frames`` kernel gives the same
matrices to rounding (1e-15).

Examples
--------
>>> import numpy as np
>>> from robomodel.compiled.model import compile_model
>>> from robomodel.description.robot_file import load_robot
>>> model = compile_model(load_robot("mp5"), progress=False)
>>> placements = frame_placements(model, np.zeros(5))
>>> sorted(placements), placements["tool"].shape
(['tool'], (4, 4))
>>> bool(np.allclose(placements["tool"][:3, 3], model.tool(np.zeros(5))))
True
>>> kinematics = LinkFrames(load_robot("mp5"))
>>> bool(np.allclose(kinematics.frames(np.ones(5)), model.frames(np.ones(5)), atol=1e-14))
True
"""

from __future__ import annotations

from typing import Protocol

import numpy as np
import sympy as sp

from robomodel.description.robot import DescriptionError, Robot
from robomodel.description.spatial import elementary, fixed_placements

__all__ = ["LinkFrames", "frame_placements"]

_AXES = {"x": 0, "y": 1, "z": 2}


class _Frames(Protocol):
    """What :func:`frame_placements` reads: a compiled model or :class:`LinkFrames`."""

    @property
    def robot(self) -> Robot: ...

    def frames(self, q: np.ndarray) -> np.ndarray: ...


class LinkFrames:
    """The link frames ``A_0i(q)`` and the tool point of a robot, by numpy.

    Parameters
    ----------
    robot
        A description whose geometry (transforms, joint offsets, tool) is numeric; its
        masses and inertias may stay symbolic.

    Raises
    ------
    robomodel.description.robot.DescriptionError
        A length or angle of the geometry is still symbolic (it names the link).
    """

    def __init__(self, robot: Robot) -> None:
        self.robot = robot.resolved()
        self.n = self.robot.dof
        self._before, self._after, self._joints = [], [], []
        for link in self.robot.links:
            j = link.joint
            kind = "R" if j.kind == "revolute" else "T"
            offset = _elementary(kind, j.axis, j.offset, f"link {link.name}: joint offset")
            before = _product(link.transform[: j.position], f"link {link.name}")
            self._before.append(before @ offset)
            self._after.append(_product(link.transform[j.position + 1 :], f"link {link.name}"))
            self._joints.append((kind, j.axis, float(j.sign)))
        self._tool = fixed_placements(self.robot)["tool"]

    def frames(self, q: np.ndarray) -> np.ndarray:
        """``A_0i`` for ``i = 1..n``: ``q`` (n,) gives (n, 4, 4), (N, n) gives (N, n, 4, 4); m."""
        q = np.asarray(q, dtype=float)
        if q.ndim not in (1, 2) or q.shape[-1] != self.n:
            raise ValueError(f"frames: q must have {self.n} entries per state, got {q.shape}")
        if q.ndim == 2:
            return np.array([self.frames(row) for row in q])
        out = np.empty((self.n, 4, 4))
        acc = np.eye(4)
        for i, qi in enumerate(q):
            kind, axis, sign = self._joints[i]
            acc = acc @ self._before[i] @ elementary(kind, axis, sign * qi) @ self._after[i]
            out[i] = acc
        return out

    def joint_frames(self, q: np.ndarray) -> np.ndarray:
        """Each joint's own frame, just after its motion: ``q`` (n,) gives (n, 4, 4), m.

        The frame ``A_0,i-1`` times link i's factors up to and with its joint's motion
        (``Rz(q_i)``, ``Tz(q_i)``...): its origin lies on joint i's axis, which is the frame's
        ``x``, ``y`` or ``z`` axis (:attr:`Joint.axis`); a URDF or MJCF axis in a general
        direction is that frame's ``z``. For a DH row it is ``A_0,i-1`` turned by ``q_i``.
        """
        q = np.asarray(q, dtype=float)
        if q.shape != (self.n,):
            raise ValueError(f"joint_frames: q must have {self.n} entries, got {q.shape}")
        out = np.empty((self.n, 4, 4))
        acc = np.eye(4)
        for i, qi in enumerate(q):
            kind, axis, sign = self._joints[i]
            out[i] = acc @ self._before[i] @ elementary(kind, axis, sign * qi)
            acc = out[i] @ self._after[i]
        return out

    def tool(self, q: np.ndarray) -> np.ndarray:
        """The gripper point in ``O_0`` (3,), m, for one state ``q`` (n,)."""
        parent, placement = self._tool
        frame = placement if parent == 0 else self.frames(q)[parent - 1] @ placement
        return frame[:3, 3].copy()


def frame_placements(model: _Frames, q: np.ndarray) -> dict[str, np.ndarray]:
    """Every named frame of the robot, and ``"tool"``, in ``O_0`` at the configuration ``q``.

    Parameters
    ----------
    model
        A compiled model, or the :class:`LinkFrames` of a robot.
    q
        Joint values, shape (n,), rad or m.

    Returns
    -------
    dict
        Frame name -> 4x4 homogeneous matrix (maps the frame's coordinates to ``O_0``, m).
    """
    links = np.asarray(model.frames(np.asarray(q, dtype=float)))
    out = {}
    for name, (parent, placement) in fixed_placements(model.robot).items():
        out[name] = placement if parent == 0 else links[parent - 1] @ placement
    return out


def _number(value: sp.Expr, what: str) -> sp.Expr:
    value = sp.sympify(value)
    if value.free_symbols:
        names = ", ".join(sorted(map(str, value.free_symbols)))
        raise DescriptionError(f"{what}: give values to {names} first")
    return value


def _elementary(kind: str, axis: str, value: sp.Expr, what: str) -> np.ndarray:
    """One constant elementary transform, its sines and cosines taken exactly."""
    value = _number(value, what)
    m = np.eye(4)
    k = _AXES[axis]
    if kind == "T":
        m[k, 3] = float(value)
        return m
    c, s = float(sp.cos(value)), float(sp.sin(value))
    i, j = [(1, 2), (2, 0), (0, 1)][k]
    m[i, i] = m[j, j] = c
    m[i, j], m[j, i] = -s, s
    return m


def _product(factors, what: str) -> np.ndarray:
    m = np.eye(4)
    for f in factors:
        m = m @ _elementary(f.kind, f.axis, f.value, what)
    return m
