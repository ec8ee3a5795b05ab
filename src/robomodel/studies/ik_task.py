"""The task of inverse kinematics: the tool point (and the tool frame's orientation) as a
residual with its exact Jacobian, and the damped Gauss–Newton steps that settle on it.

One home for what :mod:`robomodel.studies.inverse_kinematics` (the search) and
:mod:`robomodel.studies.redundancy` (moving along the solutions of a redundant arm) share.

Examples
--------
>>> import numpy as np
>>> from robomodel.compiled.model import compile_model
>>> from robomodel.description.robot_file import load_robot
>>> model = compile_model(load_robot("mp5"), progress=False)
>>> task = PoseTask(model, model.tool(np.full(5, 0.3)), None)
>>> float(np.linalg.norm(task.residual(np.full(5, 0.3))))
0.0
>>> task.jacobian(np.zeros(5)).shape
(3, 5)
"""

from __future__ import annotations

import numpy as np

from robomodel.compiled.model import CompiledModel
from robomodel.description.spatial import skew

__all__ = ["PoseTask", "polish", "rotation_angle"]


def rotation_angle(r: np.ndarray, r_target: np.ndarray) -> float:
    """The angle of ``r_targetᵀ r``, rad, accurate for small angles."""
    frob = np.linalg.norm(r - r_target)  # = 2√2 sin(angle/2)
    return float(2.0 * np.arcsin(min(frob / (2.0 * np.sqrt(2.0)), 1.0)))


class PoseTask:
    """Residual and Jacobian of the task: the tool point (3,), plus ``R(q) − R*`` (9,) of the
    tool frame's rotation where one is asked.

    Parameters
    ----------
    model
        The compiled robot.
    target : ndarray, shape (3,)
        The tool point in ``O_0``, m.
    rotation : ndarray, shape (3, 3), optional
        The tool frame's rotation in ``O_0`` (the robot's tool transform included; without
        one the tool frame has the axes of the last link's frame ``O_n``).
    """

    def __init__(self, model: CompiledModel, target: np.ndarray, rotation: np.ndarray | None):
        self.model = model
        self.target = target
        self.rotation = rotation
        # R_tool = R_n · R_t with R_t the tool transform's constant rotation: the task is
        # written on O_n's rotation, R_n* = R* · R_tᵀ, whose Jacobian the kernels give.
        tool = np.array(model.robot.resolved().tool_matrix().evalf(), dtype=float)[:3, :3]
        self._last = None if rotation is None else rotation @ tool.T

    def residual(self, q: np.ndarray) -> np.ndarray:
        dp = np.asarray(self.model.tool(q)) - self.target
        if self._last is None:
            return dp
        r = np.asarray(self.model.frames(q))[-1, :3, :3]
        return np.concatenate([dp, (r - self._last).ravel()])

    def jacobian(self, q: np.ndarray) -> np.ndarray:
        jac = np.asarray(self.model.jacobian(q))
        if self._last is None:
            return jac[:3]
        r = np.asarray(self.model.frames(q))[-1, :3, :3]
        # dR/dq_j = [ω_j]× R with ω_j the j-th angular column (in O_0).
        drot = np.stack([(skew(jac[3:, j]) @ r).ravel() for j in range(self.model.n)], axis=1)
        return np.vstack([jac[:3], drot])

    def errors(self, q: np.ndarray) -> tuple[float, float | None]:
        """The position error (m) and the orientation error (rad; None where not asked)."""
        pos = float(np.linalg.norm(np.asarray(self.model.tool(q)) - self.target))
        if self._last is None:
            return pos, None
        r = np.asarray(self.model.frames(q))[-1, :3, :3]
        return pos, rotation_angle(r, self._last)

    def reached(self, q: np.ndarray, tol: float) -> bool:
        """Whether ``q`` solves the task: both errors at most ``tol`` (m, rad)."""
        pos, rot = self.errors(q)
        return pos <= tol and (rot is None or rot <= tol)


def polish(
    task: PoseTask, q: np.ndarray, lower: np.ndarray, upper: np.ndarray, steps: int = 8
) -> np.ndarray:
    """A few damped Gauss–Newton steps, clipped to the limits, each kept only if it helps."""
    r = task.residual(q)
    cost = float(r @ r)
    for _ in range(steps):
        if cost == 0.0:
            break
        jac = task.jacobian(q)
        step = np.linalg.lstsq(jac, -r, rcond=1e-12)[0]
        trial = np.clip(q + step, lower, upper)
        r_trial = task.residual(trial)
        cost_trial = float(r_trial @ r_trial)
        if not cost_trial < cost:
            break
        q, r, cost = trial, r_trial, cost_trial
    return q
