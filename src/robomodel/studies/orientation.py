"""A tool orientation as people write one: roll-pitch-yaw angles, a quaternion, an axis and
an angle, or a rotation matrix, as the rotation matrix inverse kinematics takes.

The conventions are stated once here (and converted by :class:`scipy.spatial.transform.
Rotation`, not by hand):

- ``"rpy"`` — roll, pitch, yaw (rad) about the fixed axes x, y, z in that order, so
  ``R = Rz(yaw) Ry(pitch) Rx(roll)``: URDF's ``rpy``;
- ``"quat"`` — a unit quaternion ``w, x, y, z`` (scalar first, as MuJoCo writes it);
  normalised here, refused when its norm is far from 1;
- ``"axis"`` — an axis ``x, y, z`` (any length but zero) and an angle (rad): four numbers;
- ``"matrix"`` — nine numbers, row by row.

Examples
--------
>>> import numpy as np
>>> rotation_matrix("rpy", [0, 0, np.pi / 2]).round(12).tolist()
[[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]
>>> bool(np.allclose(rotation_matrix("quat", [np.cos(0.4), 0, 0, np.sin(0.4)]),
...                  rotation_matrix("axis", [0, 0, 2, 0.8])))
True
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from scipy.spatial.transform import Rotation

from robomodel.studies.planning_errors import PlanningError

__all__ = ["KINDS", "rotation_matrix"]

KINDS = {"rpy": 3, "quat": 4, "axis": 4, "matrix": 9}
"""Each way to write an orientation → how many numbers it takes."""

_UNIT = 1e-6  # how far a quaternion's norm or a matrix's orthonormality may be off


def rotation_matrix(kind: str, values: Sequence[float]) -> np.ndarray:
    """The rotation matrix of an orientation written as ``kind`` (see the module's
    conventions).

    Parameters
    ----------
    kind : {"rpy", "quat", "axis", "matrix"}
    values : sequence of float
        3, 4, 4 or 9 numbers (angles in rad).

    Returns
    -------
    ndarray, shape (3, 3)
        Orthonormal, determinant +1.

    Raises
    ------
    PlanningError
        An unknown kind, the wrong count of numbers, a number that is not finite, a
        quaternion that is not of unit norm, a zero axis or a matrix that is not a rotation.
    """
    if kind not in KINDS:
        raise PlanningError(
            f"unknown kind {kind!r}; one of {', '.join(KINDS)}",
            argument="orientation",
        )
    v = np.asarray(values, dtype=float).ravel()
    if v.size != KINDS[kind]:
        raise PlanningError(
            f"{kind}= takes {KINDS[kind]} numbers, got {v.size}",
            argument="orientation",
        )
    if not np.all(np.isfinite(v)):
        raise PlanningError(f"{kind}=: every number must be finite", argument="orientation")
    if kind == "rpy":
        return Rotation.from_euler("xyz", v).as_matrix()  # lower case: fixed (extrinsic) axes
    if kind == "quat":
        norm = float(np.linalg.norm(v))
        if abs(norm - 1.0) > _UNIT:
            raise PlanningError(
                f"quat=: a unit quaternion w,x,y,z is needed; its norm is {norm:.6g}",
                argument="orientation",
            )
        return Rotation.from_quat(v, scalar_first=True).as_matrix()
    if kind == "axis":
        axis, angle = v[:3], v[3]
        length = float(np.linalg.norm(axis))
        if length == 0.0:
            raise PlanningError("axis=: the axis must not be zero", argument="orientation")
        return Rotation.from_rotvec(axis / length * angle).as_matrix()
    m = v.reshape(3, 3)
    if np.abs(m @ m.T - np.eye(3)).max() > _UNIT or np.linalg.det(m) < 0:
        raise PlanningError(
            "matrix=: not a rotation (orthonormal rows, determinant +1)",
            argument="orientation",
        )
    return m
