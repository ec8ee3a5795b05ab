"""``robomodel dynamics … --derivatives``: the five matrices in JSON and text, at one state,
against Pinocchio's analytical derivatives (rigid bodies with ``--friction off``, the
joints' friction added with it on)."""

from __future__ import annotations

import json

import numpy as np
import pytest
from cli_runner import run_cli
from derivative_cases import pinocchio_derivatives, robot
from drives import coefficients, friction

from robomodel.description.robot_file_writer import write_robot_file

pytest.importorskip("pinocchio")

Q = "0.1,0.2,0.3,0.4,0.5"
QD = "0.5,-0.4,0.3,-0.2,0.7"
QDD = "1,-1,0.5,0.2,-0.3"
KEYS = ["dtau_dq", "dtau_dqd", "dqdd_dq", "dqdd_dqd", "dqdd_dtau"]


@pytest.fixture(scope="module")
def drives_file(tmp_path_factory):
    return write_robot_file(robot("mp5-drives"), tmp_path_factory.mktemp("d") / "mp5d.toml")


def _json(*args):
    code, out, err = run_cli("dynamics", *args, "--q", Q, "--qd", QD, "--derivatives", "--json")
    assert code == 0, err
    return json.loads(out)


def _vector(text):
    return np.array([float(x) for x in text.split(",")])


@pytest.mark.parametrize("off", [False, True])
def test_json_keys_are_pinocchios_derivatives(drives_file, off):
    r = robot("mp5-drives")
    q, qd, qdd = _vector(Q), _vector(QD), _vector(QDD)
    extra = ["--friction", "off"] if off else []
    got = _json(drives_file, "--qdd", QDD, *extra)
    ref = pinocchio_derivatives(r, q, qd, qdd)
    if off:  # the rigid bodies alone: Pinocchio's own numbers
        viscous = np.diag(coefficients(r)[0])
        ref["dtau_dqd"] = ref["dtau_dqd"] - viscous
        ref["dqdd_dqd"] = ref["dqdd_dqd"] + ref["dqdd_dtau"] @ viscous
    for k in KEYS:
        scale = max(1.0, float(np.max(np.abs(ref[k]))))
        np.testing.assert_allclose(got[k], ref[k], rtol=0, atol=1e-10 * scale, err_msg=k)


def test_with_tau_the_derivatives_are_at_its_accelerations(drives_file):
    r = robot("mp5-drives")
    q, qd, qdd = _vector(Q), _vector(QD), _vector(QDD)
    ref = pinocchio_derivatives(r, q, qd, qdd)
    tau = ",".join(repr(float(x)) for x in ref["tau"])
    got = _json(drives_file, "--tau", tau)
    np.testing.assert_allclose(got["qdd"], qdd, atol=1e-9)
    for k in KEYS:
        scale = max(1.0, float(np.max(np.abs(ref[k]))))
        np.testing.assert_allclose(got[k], ref[k], rtol=0, atol=1e-9 * scale, err_msg=k)
    assert np.allclose(friction(r, qd), got["F"])


def test_text_prints_each_matrix_with_its_units():
    code, out, err = run_cli("dynamics", "mp5", "--q", Q, "--qd", QD, "--derivatives")
    assert code == 0, err
    assert "dtau_dq =    # ∂tau/∂q (N·m | N per rad | m; row i: output i, column j: input j)" in out
    assert "dqdd_dtau =    # ∂qdd/∂tau = M⁻¹ (rad/s² | m/s² per N·m | N)" in out
    lines = out.splitlines()
    start = lines.index(next(x for x in lines if x.startswith("dqdd_dqd =")))
    assert all(x.startswith("    [") for x in lines[start + 1 : start + 6])


def test_no_derivatives_unless_asked():
    code, out, err = run_cli("dynamics", "mp5", "--q", Q, "--json")
    assert code == 0, err
    assert not set(KEYS) & set(json.loads(out))


def test_a_singular_mass_matrix_is_one_line(tmp_path):
    from export.export_cases import massless_turntable

    path = write_robot_file(massless_turntable(), tmp_path / "turntable.toml")
    code, out, err = run_cli("dynamics", path, "--q", "0,0", "--derivatives")
    assert code == 2 and out == ""
    assert err.strip().splitlines()[-1] == (
        "robomodel: error: --derivatives: no accelerations at this q: M(q) is not positive definite"
    )
