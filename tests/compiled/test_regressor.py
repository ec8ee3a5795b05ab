"""The regressor τ = Y(q, q̇, q̈) π and the base parameters, against the inverse dynamics of
the compiled model and Pinocchio (``pin.rnea``), and against the rank of Pinocchio's own
joint-torque regressor."""

from __future__ import annotations

from functools import cache
from pathlib import Path

import numpy as np
import pytest
from robots import random_robot

from robomodel.compiled.model import compile_model
from robomodel.description.robot_file import load_robot
from robomodel.numeric.base_parameters import base_parameters, sample_states
from robomodel.numeric.regressor_numeric import Regressor

pin = pytest.importorskip("pinocchio")
from drives import friction as joint_friction  # noqa: E402
from drives import with_drives  # noqa: E402
from pinocchio_builder import pinocchio_model  # noqa: E402
from urdf_arms import ARMS, urdf_path  # noqa: E402

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
ROBOTS = ["mp5", "puma560", "planar3", "stanford", "mp5-drives", "random7", "panda-hand", "ur5"]


@cache
def _robot(key: str):
    if key == "mp5":
        return load_robot("mp5")
    if key == "mp5-drives":
        return with_drives(load_robot("mp5"), seed=4)
    if key == "random7":
        return random_robot(31, 7, digits=None)
    if key in ARMS:
        path, tip = ARMS[key]
        return load_robot(urdf_path(key), tip=tip)
    return load_robot(EXAMPLES / f"{key}.toml")


def _close(actual, expected, what, rtol=1e-10):
    scale = max(1.0, float(np.max(np.abs(expected))))
    err = float(np.max(np.abs(np.asarray(actual) - expected)))
    assert err <= rtol * scale, f"{what}: error {err:.3g} (scale {scale:.3g})"


@pytest.mark.parametrize("key", ROBOTS)
def test_y_times_the_parameters_is_the_inverse_dynamics(key):
    robot = _robot(key)
    y = Regressor(robot)
    model = compile_model(robot)
    pm, _ = pinocchio_model(robot)
    pd = pm.createData()
    q, qd, qdd = sample_states(robot.dof, 6, seed=3)
    batch = y(q, qd, qdd)
    assert batch.shape == (6, robot.dof, y.p)
    for k in range(6):
        tau = batch[k] @ y.values
        _close(tau, model.inverse_dynamics(q[k], qd[k], qdd[k]), f"{key} vs compiled model")
        expected = pin.rnea(pm, pd, q[k], qd[k], qdd[k]) + joint_friction(robot, qd[k])
        _close(tau, expected, f"{key} vs pin.rnea")
        np.testing.assert_array_equal(y(q[k], qd[k], qdd[k]), batch[k])  # one state = a row


def _pinocchio_rank(robot, count=120) -> int:
    """The rank of Pinocchio's joint-torque regressor stacked over random states (columns
    normalized, singular values above 1e-8 of the largest)."""
    pm, _ = pinocchio_model(robot)
    pd = pm.createData()
    q, qd, qdd = sample_states(robot.dof, count, seed=9)
    rows = [
        pin.computeJointTorqueRegressor(pm, pd, a, b, c) for a, b, c in zip(q, qd, qdd, strict=True)
    ]
    w = np.vstack(rows)
    norms = np.linalg.norm(w, axis=0)
    w = w[:, norms > 1e-12 * norms.max()] / norms[norms > 1e-12 * norms.max()]
    s = np.linalg.svd(w, compute_uv=False)
    return int(np.sum(s > 1e-8 * s[0]))


@pytest.mark.parametrize(
    "key", ["mp5", "puma560", "planar3", "stanford", "random7", "panda-hand", "ur5"]
)
def test_the_base_count_is_the_rank_of_pinocchios_regressor(key):
    robot = _robot(key)
    y = Regressor(robot)
    base = base_parameters(y)
    drives = (2 * robot.dof if y.friction else 0) + (robot.dof if y.armature else 0)
    inertial = sum(1 for name in base.names if not name.startswith(("fv", "fc", "Ia")))
    assert inertial == _pinocchio_rank(robot)
    assert base.count <= inertial + drives


@pytest.mark.parametrize("key", ["mp5", "puma560", "mp5-drives", "panda-hand"])
def test_the_base_regressor_reproduces_the_dynamics_at_other_states(key):
    robot = _robot(key)
    y = Regressor(robot)
    base = base_parameters(y)
    q, qd, qdd = sample_states(robot.dof, 20, seed=77)
    full = y(q, qd, qdd)
    beta = base.values(y.values)
    for k in range(20):
        _close(base.regressor(full[k]) @ beta, full[k] @ y.values, f"{key} base, state {k}")
    # any parameters, not only the file's: the base regressor carries all of Y's range
    other = np.random.default_rng(1).normal(size=y.p)
    _close(base.regressor(full) @ base.values(other), full @ other, f"{key} random π", 1e-9)


def test_base_parameters_are_exact_where_the_geometry_is():
    # planar3: parallel z axes, O_i at the end of link i (l = 0.5, 0.4, 0.2 m): each link's
    # Izz about O_i absorbs the masses beyond it times the squared length of the link
    base = base_parameters(Regressor(_robot("planar3")))
    expressions = set(base.expressions)
    assert "Izz1 - m1/4 - m2/4 - m3/4" in expressions
    assert "Izz2 - 4*m2/25 - 4*m3/25" in expressions
    assert "Izz3 - m3/25" in expressions
    assert "m1/2 + m2/2 + m3/2 + mx1" in expressions
    # puma560: the rotor of joint 1 behind its gear ratio 62.6111 joins the links' inertia
    # about axis 1 with the exact square of the ratio
    puma = base_parameters(Regressor(_robot("puma560")))
    assert any(e.startswith("3920149843*Ia1/1000000 + Iyy1") for e in puma.expressions)


def test_bad_shapes_are_one_clear_error():
    y = Regressor(_robot("mp5"))
    with pytest.raises(ValueError, match=r"qd must have shape \(5,\) or \(N, 5\) like q"):
        y(np.zeros(5), np.zeros(4), np.zeros(5))


@pytest.mark.parametrize("key", ["mp5", "puma560", "mp5-drives", "random7", "panda-hand"])
def test_the_compiled_regressor_is_the_numeric_one(key):
    """Two algorithms: the C of the symbolic pass in joint frames, and the numeric recursion
    in link frames, batch and one state."""
    from robomodel.compiled.regressor_module import compile_regressor

    robot = _robot(key)
    compiled = compile_regressor(robot)
    assert compiled.backend == "c"
    numeric = Regressor(robot)
    assert compiled.names == numeric.names
    q, qd, qdd = sample_states(robot.dof, 50, seed=5)
    batch = compiled(q, qd, qdd)
    _close(batch, numeric(q, qd, qdd), f"{key} compiled vs numeric", rtol=1e-11)
    np.testing.assert_array_equal(compiled(q[3], qd[3], qdd[3]), batch[3])
    with pytest.raises(ValueError, match="qd must have shape"):
        compiled(q, qd[:10], qdd)
