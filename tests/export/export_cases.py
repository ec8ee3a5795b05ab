"""The robots every export is tested on, their oracles, and the states to test at.

- ``mp5``: the seed paper's robot (canonical form, Lagrange kernels, Cholesky route).
- ``puma560``: the published DH table and inertias (examples/puma560.toml).
- ``panda``: the Franka Panda URDF of example-robot-data to its hand, 7 axes (general form:
  Newton–Euler and articulated-body kernels, M column by column, C polarized).
- ``mp5-drives``: mp5 with viscous and Coulomb friction and rotor inertia on every joint.
- ``random7-drives`` (not in :data:`ROBOTS`): a random 7-link arm with arbitrary angles and
  every drive term, for the CasADi export and the derivatives.

The oracles: robomodel's compiled model (the same formulas, compiled for Python: agreement
to 1e-12 relative), and Pinocchio built from the same description (CRBA, RNEA, ABA, its
Coriolis matrix, frames and Jacobian; friction, which Pinocchio does not have, added from
:mod:`drives`).
"""

from __future__ import annotations

from functools import cache
from pathlib import Path

import numpy as np
import pinocchio as pin
from drives import friction as joint_friction
from drives import with_drives
from pinocchio_builder import pinocchio_model
from robots import random_robot
from urdf_arms import urdf_path

from robomodel.compiled.derivatives_module import CompiledDerivatives, compile_derivatives
from robomodel.compiled.model import CompiledModel, compile_model
from robomodel.description.robot import Robot
from robomodel.description.robot_file import load_robot
from robomodel.export.interface import ExportModel, export_model

__all__ = [
    "DERIVATIVE_RTOL",
    "ROBOTS",
    "arguments",
    "compare",
    "compare_derivatives",
    "derivative_expected",
    "expected",
    "pinocchio_expected",
    "RTOL",
    "close",
    "compiled",
    "exported",
    "massless_turntable",
    "oracle",
    "robot",
    "states",
]

ROBOTS = ["mp5", "puma560", "panda", "mp5-drives"]
RTOL = 1e-12
DERIVATIVE_RTOL = 1e-10
EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


@cache
def robot(key: str) -> Robot:
    """The description of one of :data:`ROBOTS`."""
    if key == "mp5":
        return load_robot("mp5")
    if key == "puma560":
        return load_robot(EXAMPLES / "puma560.toml")
    if key == "panda":
        return load_robot(urdf_path("panda-hand"), tip="panda_hand")
    if key == "mp5-drives":
        return with_drives(load_robot("mp5"), seed=3)
    if key == "random7-drives":  # arbitrary angles (every float's digits), every drive term
        return with_drives(random_robot(31, 7, digits=None), seed=5)
    raise KeyError(key)


@cache
def exported(key: str) -> ExportModel:
    """The prepared export of a robot (derived once per test session)."""
    return export_model(robot(key), name=key.replace("-", "_"))


@cache
def compiled(key: str) -> CompiledModel:
    """robomodel's own compiled model of a robot."""
    return compile_model(robot(key))


@cache
def derivatives(key: str) -> CompiledDerivatives:
    """robomodel's own compiled derivatives of a robot."""
    return compile_derivatives(robot(key), progress=False)


def states(key: str, count: int = 5, seed: int = 11) -> list[tuple[np.ndarray, ...]]:
    """``count`` random states ``(q, qd, qdd_or_tau)``, each of shape (n,), within ±2."""
    rng = np.random.default_rng(seed)
    n = robot(key).dof
    return [tuple(rng.uniform(-2.0, 2.0, (3, n))) for _ in range(count)]


class Oracle:
    """Pinocchio's answers for one robot, in robomodel's conventions (friction added,
    frames of the links and of the tool in O_0, Jacobian of the tool point)."""

    def __init__(self, r: Robot) -> None:
        self.robot = r
        self.model, self.tool_id = pinocchio_model(r)
        self.data = self.model.createData()

    def mass_matrix(self, q):
        self.data.M[:] = 0
        return pin.crba(self.model, self.data, q)

    def bias(self, q, qd):
        return pin.nonLinearEffects(self.model, self.data, q, qd) + joint_friction(self.robot, qd)

    def gravity(self, q):
        return pin.computeGeneralizedGravity(self.model, self.data, q)

    def coriolis(self, q, qd):
        return pin.computeCoriolisMatrix(self.model, self.data, q, qd)

    def inverse_dynamics(self, q, qd, qdd):
        tau = pin.rnea(self.model, self.data, q, qd, qdd)
        return tau + joint_friction(self.robot, qd)

    def forward_dynamics(self, q, qd, tau):
        tau = tau - joint_friction(self.robot, qd)
        return pin.aba(self.model, self.data, q, qd, tau)

    def tool_point(self, q):
        pin.framesForwardKinematics(self.model, self.data, q)
        return self.data.oMf[self.tool_id].translation.copy()

    def jacobian(self, q):
        """The tool point's linear velocity and the last link's angular velocity in O_0."""
        pin.computeJointJacobians(self.model, self.data, q)
        pin.framesForwardKinematics(self.model, self.data, q)
        frame = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        return pin.getFrameJacobian(self.model, self.data, self.tool_id, frame)

    def jacobian_dot_qd(self, q, qd):
        """The tool point's classical acceleration and the last link's angular one in O_0
        at q̈ = 0 (Pinocchio's forward kinematics has no gravity)."""
        pin.forwardKinematics(self.model, self.data, q, qd, np.zeros_like(qd))
        pin.updateFramePlacements(self.model, self.data)
        frame = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        a = pin.getFrameClassicalAcceleration(self.model, self.data, self.tool_id, frame)
        return np.concatenate([a.linear, a.angular])


@cache
def oracle(key: str) -> Oracle:
    """Pinocchio's model of a robot."""
    return Oracle(robot(key))


def close(actual, expected, what: str, rtol: float = RTOL) -> None:
    """Assert ``|actual - expected| ≤ rtol · max(1, max |expected|)`` entrywise."""
    actual, expected = np.asarray(actual, dtype=float), np.asarray(expected, dtype=float)
    assert actual.shape == expected.shape, f"{what}: shape {actual.shape} != {expected.shape}"
    scale = max(1.0, float(np.max(np.abs(expected))))
    err = float(np.max(np.abs(actual - expected)))
    assert err <= rtol * scale, f"{what}: error {err:.3g} (scale {scale:.3g}, rtol {rtol:g})"


def arguments(name: str, state: tuple[np.ndarray, ...]) -> tuple[np.ndarray, ...]:
    """The arguments of exported function ``name`` at ``state = (q, qd, x)``: ``x`` is q̈
    for inverse dynamics and τ for forward dynamics."""
    q, qd, x = state
    return {
        "mass_matrix": (q,),
        "coriolis": (q, qd),
        "gravity": (q,),
        "friction": (qd,),
        "bias": (q, qd),
        "inverse_dynamics": (q, qd, x),
        "forward_dynamics": (q, qd, x),
        "tool_frame": (q,),
        "tool_point": (q,),
        "jacobian": (q,),
        "jacobian_dot_qd": (q, qd),
        "link_frames": (q,),
        "potential_energy": (q,),
    }[name]


def expected(key: str, state: tuple[np.ndarray, ...]) -> dict[str, np.ndarray]:
    """What every exported function must return at ``state``, from robomodel's compiled
    model (frames of the tool from :func:`robomodel.compiled.frames.frame_placements`)."""
    from robomodel.compiled.frames import frame_placements

    m = compiled(key)
    q, qd, x = state
    return {
        "mass_matrix": m.mass_matrix(q),
        "coriolis": m.coriolis_matrix(q, qd),
        "gravity": m.gravity(q),
        "friction": m.friction(qd),
        "bias": m.bias(q, qd),
        "inverse_dynamics": m.inverse_dynamics(q, qd, x),
        "forward_dynamics": m.forward_dynamics(q, qd, x),
        "tool_frame": frame_placements(m, q)["tool"],
        "tool_point": m.tool(q),
        "jacobian": m.jacobian(q),
        "jacobian_dot_qd": m.jacobian_dot_qd(q, qd),
        "link_frames": m.frames(q),
        "potential_energy": np.asarray(m.energy(q, np.zeros_like(q))[1]),
    }


def pinocchio_expected(key: str, state: tuple[np.ndarray, ...]) -> dict[str, np.ndarray]:
    """The same from Pinocchio, for the functions it has."""
    o = oracle(key)
    q, qd, x = state
    return {
        "mass_matrix": o.mass_matrix(q),
        "coriolis": o.coriolis(q, qd),
        "gravity": o.gravity(q),
        "bias": o.bias(q, qd),
        "inverse_dynamics": o.inverse_dynamics(q, qd, x),
        "forward_dynamics": o.forward_dynamics(q, qd, x),
        "tool_point": o.tool_point(q),
        "jacobian": o.jacobian(q),
        "jacobian_dot_qd": o.jacobian_dot_qd(q, qd),
    }


def compare(key: str, results: list[dict[str, np.ndarray]], where: str) -> None:
    """Check an export's results at :func:`states` (one dict per state, function name →
    output) against the compiled model (every function) and Pinocchio (those it has), to
    :data:`RTOL` relative."""
    for k, (state, got) in enumerate(zip(states(key), results, strict=True)):
        assert set(got) == set(expected(key, state)), f"{where}: functions {sorted(got)}"
        for name, value in expected(key, state).items():
            close(got[name], value, f"{where} {key} state {k}: {name} vs compiled model")
        for name, value in pinocchio_expected(key, state).items():
            close(got[name], value, f"{where} {key} state {k}: {name} vs Pinocchio")


def derivative_expected(key: str, state: tuple[np.ndarray, ...]) -> dict[str, tuple]:
    """What each exported derivative function must return at ``state = (q, qd, x)`` (``x``
    is q̈ for the inverse dynamics' derivatives, τ for forward dynamics'), from
    :func:`~robomodel.compiled.derivatives_module.compile_derivatives`."""
    d = derivatives(key)
    q, qd, x = state
    return {
        "inverse_dynamics_derivatives": d.inverse_dynamics_derivatives(q, qd, x),
        "forward_dynamics_derivatives": d.forward_dynamics_derivatives(q, qd, x),
    }


def compare_derivatives(key: str, results: list[dict[str, tuple]], where: str) -> None:
    """Check an export's derivatives at :func:`states` (one dict per state, function name →
    its tuple of matrices) against the compiled derivatives, to :data:`DERIVATIVE_RTOL`."""
    for k, (state, got) in enumerate(zip(states(key), results, strict=True)):
        for name, values in derivative_expected(key, state).items():
            assert len(got[name]) == len(values), f"{where}: {name} gives {len(got[name])}"
            for m, (a, e) in enumerate(zip(got[name], values, strict=True)):
                what = f"{where} {key} state {k}: {name} output {m} vs compiled derivatives"
                close(a, e, what, DERIVATIVE_RTOL)


def massless_turntable() -> Robot:
    """A massless turntable carrying a point mass on joint 2's arm: at q2 = 0 the mass sits
    on joint 1's axis, so M is singular there (and only there)."""
    from robomodel.description.robot_file import parse_robot

    return parse_robot(
        {
            "name": "massless turntable",
            "gravity": [0, 0, -9.81],
            "links": [
                {
                    "name": "turntable",
                    "joint": "q1",
                    "transform": "Rz(q1)",
                    "mass": 0,
                    "com": [0, 0, 0],
                    "inertia": [0] * 6,
                },
                {
                    "name": "arm",
                    "joint": "q2",
                    "transform": "Rx(q2)",
                    "mass": 1.5,
                    "com": [0, 0, 0.5],
                    "inertia": [0] * 6,
                },
            ],
        }  # fmt: skip
    )
