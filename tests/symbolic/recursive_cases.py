"""What the tests of the symbolic recursive passes share (test_newton_euler.py and
test_articulated_body.py): the robots, random states, the tolerance, and the Lagrange models
and C kernels they are compared with (cached once for both)."""

from __future__ import annotations

from functools import cache

import numpy as np
from robots import random_robot

from robomodel.compiled.codegen import kernel_source
from robomodel.description.robot import Robot
from robomodel.description.robot_file import load_robot
from robomodel.numeric.lambdified_model import NumericModel
from robomodel.symbolic.lagrange import SymbolicModel

__all__ = [
    "CHAIN_ROBOTS",
    "LAGRANGE_ROBOTS",
    "RTOL",
    "assert_close",
    "kernels",
    "lagrange_of",
    "robot_of",
    "states",
]

RTOL = 1e-10
# Random sizes 1..7 plus seven-link ones: revolute and prismatic joints, signs, offsets.
CHAIN_ROBOTS = [(seed, None) for seed in range(12)] + [(seed, 7) for seed in range(100, 104)]
# Robots whose Lagrange derivation is cheap (as in test_pinocchio_oracle).
LAGRANGE_ROBOTS = ["mp5", (5, 2), (8, 3), (3, 4), (6, 5)]


def robot_of(key) -> Robot:
    """``"mp5"`` or a random robot ``(seed, n)``, resolved."""
    return load_robot("mp5").resolved() if key == "mp5" else random_robot(*key).resolved()


def states(robot: Robot, seed: int, count: int = 4):
    """Random ``(q, qd, qdd)``: revolute angles in (-π, π), prismatic shifts in (-1, 1) m."""
    rng = np.random.default_rng(seed)
    span = np.array([np.pi if j.kind == "revolute" else 1.0 for j in robot.joints])
    for _ in range(count):
        q = rng.uniform(-1, 1, robot.dof) * span
        yield q, rng.uniform(-2, 2, robot.dof), rng.uniform(-5, 5, robot.dof)


def assert_close(actual, expected, what: str) -> None:
    """Equal to ``RTOL`` relative to the largest entry of ``expected`` (at least 1)."""
    actual, expected = np.asarray(actual, dtype=float), np.asarray(expected, dtype=float)
    scale = max(1.0, float(np.max(np.abs(expected))))
    err = float(np.max(np.abs(actual - expected)))
    assert err <= RTOL * scale, f"{what}: error {err:.3g} (scale {scale:.3g})"


@cache
def lagrange_of(key) -> NumericModel:
    """The Lagrange model of robot ``key``, evaluated numerically."""
    mode = "fourier" if key == "mp5" else "none"
    return NumericModel(SymbolicModel(robot_of(key), simplify=mode))


@cache
def kernels(key, recursive: bool | None = None) -> str:
    """The C kernels generated for robot ``key``."""
    mode = "fourier" if key == "mp5" else "none"
    return kernel_source(SymbolicModel(robot_of(key), simplify=mode), recursive=recursive)
