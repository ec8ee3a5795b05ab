"""The compiled ``J̇ q̇`` kernel (``CompiledModel.jacobian_dot_qd``): the tool point's and the
last link's acceleration at q̈ = 0 without gravity, checked against the Jacobian formula of
the studies (an independent derivation from the Jacobian and tool kernels), central
differences of ``J(q + h q̇) q̇`` in h, and Pinocchio's classical frame acceleration."""

from __future__ import annotations

from functools import cache
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from pinocchio_builder import pinocchio_model
from robots import random_robot
from urdf_arms import urdf_path

from robomodel.compiled.kernel_plan import plan_kernels
from robomodel.compiled.model import compile_model
from robomodel.description.robot_file import load_robot
from robomodel.studies.tool_acceleration import tool_bias_acceleration, tool_bias_from_jacobian
from robomodel.symbolic.lagrange import SymbolicModel

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
ROBOTS = ["mp5", "puma560", "panda", "random7"]


@cache
def robot(key: str):
    if key == "mp5":
        return load_robot("mp5")
    if key == "puma560":
        return load_robot(EXAMPLES / "puma560.toml")
    if key == "panda":
        return load_robot(urdf_path("panda-hand"), tip="panda_hand")
    return random_robot(17, 7)  # skew axes, prismatic joints, a tool offset


@cache
def model(key: str):
    return compile_model(robot(key), progress=False)


def _states(n: int, count: int = 12, seed: int = 3) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    return rng.uniform(-2, 2, (count, n)), rng.uniform(-2, 2, (count, n))


def _close(got, want, rtol, what):
    scale = max(1.0, float(np.max(np.abs(want))))
    err = float(np.max(np.abs(np.asarray(got) - np.asarray(want))))
    assert err <= rtol * scale, f"{what}: error {err:.3g} (scale {scale:.3g}, rtol {rtol:g})"


pytestmark = pytest.mark.filterwarnings("ignore::robomodel.description.validation.RobotFileWarning")


@pytest.mark.parametrize("key", ROBOTS)
def test_the_kernel_is_the_jacobian_formula_and_pinocchios_classical_acceleration(key):
    m = model(key)
    q, qd = _states(m.n)
    got = m.jacobian_dot_qd(q, qd)
    assert got.shape == (len(q), 6)
    # (a) the studies' formula from the Jacobian and the tool point: 1e-12 relative
    _close(got, tool_bias_from_jacobian(m, q, qd), 1e-12, f"{key} vs the Jacobian formula")
    np.testing.assert_array_equal(tool_bias_acceleration(m, q, qd), got[:, :3])
    # (c) Pinocchio: the tool frame's classical acceleration, LOCAL_WORLD_ALIGNED, at q̈ = 0
    # (its forward kinematics has no gravity): 1e-10 relative
    peer, frame = pinocchio_model(robot(key))
    data = peer.createData()
    want = []
    for qk, qdk in zip(q, qd, strict=True):
        pin.forwardKinematics(peer, data, qk, qdk, np.zeros(m.n))
        pin.updateFramePlacements(peer, data)
        a = pin.getFrameClassicalAcceleration(peer, data, frame, pin.LOCAL_WORLD_ALIGNED)
        want.append(np.concatenate([a.linear, a.angular]))
    _close(got, np.array(want), 1e-10, f"{key} vs Pinocchio")
    # one state (n,) → (6,), the batch's row bit for bit
    np.testing.assert_array_equal(m.jacobian_dot_qd(q[0], qd[0]), got[0])


@pytest.mark.parametrize("key", ROBOTS)
def test_the_kernel_is_the_derivative_of_j_along_the_motion(key):
    """(b) J̇ q̇ = d/dh [J(q + h q̇) q̇] at h = 0: the sixth-order central difference with
    h = 1e-2 / max|q̇| (truncation ~h⁶, round-off ~1e-16/h: 1e-9 relative is ample)."""
    m = model(key)
    q, qd = _states(m.n, count=6, seed=8)
    h = 1e-2 / np.max(np.abs(qd), axis=1, keepdims=True)
    weights = {-3: -1, -2: 9, -1: -45, 1: 45, 2: -9, 3: 1}
    diff = sum(
        w * np.einsum("kij,kj->ki", m.jacobian(q + s * h * qd), qd) for s, w in weights.items()
    )
    _close(m.jacobian_dot_qd(q, qd), diff / (60 * h), 1e-9, f"{key} vs central differences")


def test_at_rest_and_along_a_prismatic_joint_it_is_zero():
    m = model("mp5")
    q = np.array([0.3, -0.4, 0.1, 0.7, 0.2])
    np.testing.assert_array_equal(m.jacobian_dot_qd(q, np.zeros(5)), np.zeros(6))
    # the lift (q3) alone translates the whole arm: no acceleration at constant speed
    _close(m.jacobian_dot_qd(q, np.array([0, 0, 1.5, 0, 0])), np.zeros(6), 1e-15, "lift")


@pytest.mark.parametrize("key", ["mp5", "random7"])
def test_the_python_fallback_computes_the_same(key):
    m = model(key)
    fallback = compile_model(robot(key), backend="python")
    q, qd = _states(m.n, count=3)
    _close(fallback.jacobian_dot_qd(q, qd), m.jacobian_dot_qd(q, qd), 1e-12, key)
    assert fallback.jacobian_dot_qd(q[0], qd[0]).shape == (6,)
    with pytest.raises(ValueError, match="qd must have"):
        fallback.jacobian_dot_qd(q[0], qd[0, :-1])


def test_wrong_shapes_are_refused_naming_the_argument():
    m = model("mp5")
    with pytest.raises(ValueError, match="jacobian_dot_qd: qd must have 5 entries"):
        m.jacobian_dot_qd(np.zeros(5), np.zeros(4))
    with pytest.raises(ValueError, match="same number of states"):
        m.jacobian_dot_qd(np.zeros((3, 5)), np.zeros((2, 5)))


def test_a_run_time_parameter_reaches_the_kernel():
    """The tool point's distance from the first axis is a run-time parameter: at 1 rad/s
    about it the centripetal acceleration follows the value bound, without a rebuild."""
    m = compile_model(load_robot("mp5"), parameters=["a2"], progress=False)
    qd = np.array([1.0, 0, 0, 0, 0])
    base = m.jacobian_dot_qd(np.zeros(5), qd)
    longer = m.at({"a2": float(m.parameter_values[0]) + 0.1}).jacobian_dot_qd(np.zeros(5), qd)
    _close(longer - base, [0, -0.1, 0, 0, 0, 0], 1e-14, "a2 + 0.1 m")


@pytest.mark.parametrize(("key", "limit"), [("mp5", 60), ("panda", 600), ("random7", 900)])
def test_the_kernel_stays_short(key, limit):
    """O(n): mp5's canonical Jacobian differentiated (48 operations), a 7-axis arm's forward
    pass (Panda: 533, about its Jacobian's 361 plus a half)."""
    plan = plan_kernels(SymbolicModel(robot(key)))
    assert plan.jacobian_dot_qd.operations <= limit


def test_the_docs_example_runs_and_its_comments_hold():
    import re

    from repo_paths import REPO

    text = (REPO / "docs" / "derivatives.md").read_text(encoding="utf-8")
    (block,) = [
        b for b in re.findall(r"^```python\n(.*?)^```", text, re.M | re.S) if "jacobian_dot_qd" in b
    ]
    ns: dict = {}
    exec(compile(block, "docs/derivatives.md", "exec"), ns)  # noqa: S102 - the repository's doc
    model, q = ns["model"], ns["q"]
    radius = model.tool(q)[:2]  # the column is the z axis of O_0
    assert abs(np.linalg.norm(radius) - 0.38) < 0.005
    _close(ns["a"], [*(-radius), 0, 0, 0, 0], 1e-14, "the example's J̇ q̇")
    assert ns["dp_dq"].shape == (3, 5)
    _close(ns["dp_dq"] @ ns["qdd"] + ns["a"][:3], ns["xdd"], 1e-12, "the tool's acceleration")
