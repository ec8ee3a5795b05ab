"""The serial arms of example-robot-data, and Pinocchio's own model of each, for the tests.

Pinocchio reads the URDF with its own parser (urdfdom); joints robomodel does not model (the
fingers of a gripper, or those past the chosen tip) are locked at their neutral position with
``buildReducedModel``, which is what robomodel's reader does with them.
"""

from __future__ import annotations

import os
from importlib import metadata
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

__all__ = [
    "ARMS",
    "robots_folder",
    "urdf_path",
    "pinocchio_chain",
    "pinocchio_state",
    "relative_error",
]

ARMS: dict[str, tuple[str, str | None]] = {
    # id: (path below example-robot-data's robots/, tip link or None for the default)
    "ur3": ("ur_description/urdf/ur3_robot.urdf", None),
    "ur5": ("ur_description/urdf/ur5_robot.urdf", None),
    "ur5-tool0": ("ur_description/urdf/ur5_robot.urdf", "tool0"),
    "ur10": ("ur_description/urdf/ur10_robot.urdf", None),
    "ur5-gripper": ("ur_description/urdf/ur5_gripper.urdf", None),
    "panda-hand": ("panda_description/urdf/panda.urdf", "panda_hand"),
    "panda-finger": ("panda_description/urdf/panda.urdf", "panda_leftfinger"),
    "xarm7": ("xarm_description/urdf/xarm7.urdf", None),
    "kinova": ("kinova_description/robots/kinova.urdf", None),
    "z1": ("z1_description/urdf/z1.urdf", None),
    "so100": ("so_arm_description/urdf/so100.urdf", None),
    "so101": ("so_arm_description/urdf/so101.urdf", None),
    "talos-left-arm": ("talos_data/robots/talos_left_arm.urdf", None),
    "double-pendulum": ("double_pendulum_description/urdf/double_pendulum_continuous.urdf", None),
    "twodofs": ("asr_twodof_description/urdf/TwoDofs.urdf", None),
    "finger-edu": ("finger_edu_description/robots/finger_edu.urdf", None),
}


def robots_folder() -> Path:
    """``share/example-robot-data/robots`` of the installed pip package.

    Skips when the package is missing, except under CI (``CI=true``), where it fails: it is a
    test dependency, and a suite that silently left out every real arm would prove nothing.
    """
    try:
        files = metadata.files("example-robot-data") or []
    except metadata.PackageNotFoundError:
        files = []
    for f in files:
        if str(f).endswith("ur_description/urdf/ur5_robot.urdf"):
            return Path(f.locate()).parents[2]
    message = "pip package example-robot-data is not installed (pip install -e '.[test]')"
    if os.environ.get("CI", "").lower() == "true":
        pytest.fail(message)
    pytest.skip(message)


def urdf_path(arm: str) -> Path:
    """The URDF file of one of :data:`ARMS`."""
    return robots_folder() / ARMS[arm][0]


def pinocchio_chain(path: Path, labels: list[str]) -> tuple[pin.Model, pin.Data]:
    """Pinocchio's model of ``path`` with every joint not in ``labels`` locked at neutral."""
    full = pin.buildModelFromUrdf(str(path))
    lock = [i for i in range(1, full.njoints) if full.names[i] not in labels]
    model = pin.buildReducedModel(full, lock, pin.neutral(full)) if lock else full
    model.gravity.linear[:] = [0.0, 0.0, -9.81]
    return model, model.createData()


def pinocchio_state(model: pin.Model, labels: list[str], q, qd=None, qdd=None):
    """Pinocchio's (q, v, a) for robomodel's joint values, and robomodel's order in v.

    A continuous joint is (cos q, sin q) in Pinocchio's configuration.
    """
    n = len(labels)
    qd = np.zeros(n) if qd is None else qd
    qdd = np.zeros(n) if qdd is None else qdd
    pq, pv, pa, order = np.zeros(model.nq), np.zeros(model.nv), np.zeros(model.nv), []
    for k, label in enumerate(labels):
        joint = model.joints[model.getJointId(label)]
        if joint.nq == 2:
            pq[joint.idx_q : joint.idx_q + 2] = np.cos(q[k]), np.sin(q[k])
        else:
            pq[joint.idx_q] = q[k]
        pv[joint.idx_v], pa[joint.idx_v] = qd[k], qdd[k]
        order.append(joint.idx_v)
    return pq, pv, pa, order


def relative_error(a, b) -> float:
    """The largest entry of ``a − b`` relative to the largest of ``b`` (at least 1)."""
    return float(np.max(np.abs(np.asarray(a) - np.asarray(b))) / max(1.0, np.max(np.abs(b))))
