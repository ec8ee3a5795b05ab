"""``robomodel dynamics`` on a real arm with friction (PUMA 560 of examples/): F on its own
line and key, ``--friction off`` giving Pinocchio's rigid-body rnea and aba, the text as
aligned matrices."""

from __future__ import annotations

import json
import warnings

import numpy as np
import pinocchio as pin
import pytest
from cli_runner import run_cli
from drives import friction as joint_friction
from pinocchio_builder import pinocchio_model
from repo_paths import EXAMPLES

from robomodel.description.robot_file import load_robot

PUMA = EXAMPLES / "puma560.toml"
Q = np.array([0.1, 0.2, 0.3, 0.4, 0.5, 0.6])
QD = np.array([0.5, -0.4, 0.3, -0.2, 0.1, 0.7])
QDD = np.array([1.0, -1.0, 0.5, 0.2, -0.3, 0.4])


def _vec(v) -> str:
    return ",".join(str(x) for x in v)


@pytest.fixture(scope="module")
def peer():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # PUMA's published inertias break a triangle inequality
        robot = load_robot(PUMA)
    model, _ = pinocchio_model(robot)
    return robot, model, model.createData()


def _dynamics(*extra):
    code, out, err = run_cli(
        "dynamics", PUMA, "--q", _vec(Q), "--qd", _vec(QD), "--qdd", _vec(QDD), "--json", *extra
    )
    assert code == 0, err
    return json.loads(out)


def test_friction_is_its_own_term_and_off_gives_pinocchios_rigid_bodies(peer):
    robot, model, data = peer
    assert robot.has_friction
    rigid_tau = pin.rnea(model, data, Q, QD, QDD)
    rigid_h = pin.nonLinearEffects(model, data, Q, QD)
    f = joint_friction(robot, QD)
    on = _dynamics()
    scale = float(np.max(np.abs(rigid_tau)))
    np.testing.assert_allclose(on["F"], f, rtol=0, atol=1e-12 * scale)
    np.testing.assert_allclose(on["h"], rigid_h + f, rtol=0, atol=1e-10 * scale)
    np.testing.assert_allclose(on["tau"], rigid_tau + f, rtol=0, atol=1e-10 * scale)
    off = _dynamics("--friction", "off")
    assert "F" not in off
    np.testing.assert_allclose(off["h"], rigid_h, rtol=0, atol=1e-10 * scale)
    np.testing.assert_allclose(off["tau"], rigid_tau, rtol=0, atol=1e-10 * scale)
    # forward dynamics under the rigid-body torque, friction off, is the motion asked for
    code, out, err = run_cli(
        "dynamics", PUMA, "--q", _vec(Q), "--qd", _vec(QD), "--tau", _vec(rigid_tau),
        "--friction", "off", "--json",
    )  # fmt: skip
    assert code == 0, err
    np.testing.assert_allclose(json.loads(out)["qdd"], QDD, rtol=0, atol=1e-9)


def test_with_qd_it_gives_the_tools_acceleration_at_rest_joints_as_pinocchio(peer):
    """``jacobian_dot_qd``: Pinocchio's classical acceleration of the tool frame at q̈ = 0
    (LOCAL_WORLD_ALIGNED, linear then angular), 1e-10 relative; without --qd, no key."""
    _, model, data = peer
    got = _dynamics()["jacobian_dot_qd"]
    tool = model.getFrameId("tool")
    pin.forwardKinematics(model, data, Q, QD, np.zeros(6))
    pin.updateFramePlacements(model, data)
    a = pin.getFrameClassicalAcceleration(model, data, tool, pin.LOCAL_WORLD_ALIGNED)
    want = np.concatenate([a.linear, a.angular])
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-10 * max(1.0, np.max(np.abs(want))))
    code, out, err = run_cli("dynamics", PUMA, "--q", _vec(Q), "--json")
    assert code == 0, err
    assert "jacobian_dot_qd" not in json.loads(out)
    code, out, err = run_cli("dynamics", PUMA, "--q", _vec(Q), "--qd", _vec(QD))
    assert code == 0, err
    assert any(
        line.startswith("jacobian_dot_qd = [") and "(m/s²)" in line and "(rad/s²)" in line
        for line in out.splitlines()
    )


def test_the_text_prints_matrices_as_aligned_rows_with_units():
    code, out, err = run_cli("dynamics", PUMA, "--q", _vec(Q), "--qd", _vec(QD))
    assert code == 0, err
    lines = out.splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith("M ="))
    rows = lines[start + 1 : start + 7]
    assert all(r.startswith("    [") and r.endswith("]") for r in rows)
    assert len({len(r) for r in rows}) == 1  # aligned: every row as wide
    assert "kg·m²" in lines[start]
    assert any(line.startswith("F = [") and "friction (N·m)" in line for line in lines)
    assert any(line.startswith("h = [") and "C qd + g + F" in line for line in lines)


def test_a_study_of_another_robot_does_not_say_it_compares_with_the_paper(tmp_path):
    out = tmp_path / "planar"
    code, _, err = run_cli(
        "run", "--robot", EXAMPLES / "planar3.toml", "--forces", "1,2,0.5", "--t-end", "0.2",
        "--out", out, "--no-plots",
    )  # fmt: skip
    assert code in (0, 1), err  # 1: the arm reached a velocity limit; the study is written
    assert "[4/5] checking the closed forms\n" in err
