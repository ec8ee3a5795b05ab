"""``robomodel import --snap-angles``: UR5's decimal quarter turns written as ``pi/2``, the
header saying so, and the file loading into the canonical form with the same dynamics."""

from __future__ import annotations

import numpy as np
import pytest
from cli_runner import run_cli
from urdf_arms import urdf_path

from robomodel.description.robot_file import load_robot
from robomodel.numeric.newton_euler_numeric import Chain
from robomodel.symbolic.form_choice import choose_form

pytestmark = pytest.mark.slow  # end-to-end: whole commands


def test_import_keeps_the_decimals_unless_asked(tmp_path):
    out = tmp_path / "ur5.toml"
    code, _, err = run_cli("import", urdf_path("ur5"), "-o", out)
    assert code == 0, err
    text = out.read_text()
    assert "Ry(1.57079632679)" in text and "pi/2" not in text and "snap" not in text


def test_snap_angles_writes_pi_over_2_and_says_so(tmp_path):
    plain, snapped = tmp_path / "plain.toml", tmp_path / "snapped.toml"
    assert run_cli("import", urdf_path("ur5"), "-o", plain).code == 0
    code, _, err = run_cli("import", urdf_path("ur5"), "--snap-angles", "-o", snapped)
    assert code == 0, err
    text = snapped.read_text()
    assert 'transform = "Ty(0.13585) Ry(pi/2) Ry(q2)"' in text
    assert "1.57079632679" not in text.split("\nname =")[1]  # only the header names it
    header = [line for line in text.splitlines() if line.startswith("#")]
    assert any("--snap-angles 1e-09: 5 constant rotations within 1e-09 rad" in h for h in header)
    assert any("the largest change 4.9e-12 rad" in h for h in header)
    assert "#   link 2 (upper_arm_link): Ry(1.57079632679) -> Ry(pi/2), 4.9e-12 rad" in header

    before, after = load_robot(plain), load_robot(snapped)
    assert choose_form(before).simplify == "none"
    assert choose_form(after).simplify == "none"  # by the expansion bound, not a decimal
    assert "monomials" in choose_form(after).reason
    b, a = Chain.from_robot(before), Chain.from_robot(after)
    rng = np.random.default_rng(11)
    for _ in range(5):
        q, qd = rng.uniform(-np.pi, np.pi, 6), rng.uniform(-2, 2, 6)
        # angles moved by ≤ 5e-12 rad: M and h agree to 1e-9 of their largest entry
        m0 = b.mass_matrix(q)
        np.testing.assert_allclose(a.mass_matrix(q), m0, rtol=0, atol=1e-9 * np.abs(m0).max())
        h0 = b.bias(q, qd)
        np.testing.assert_allclose(a.bias(q, qd), h0, rtol=0, atol=1e-9 * np.abs(h0).max())


def test_a_tolerance_of_its_own_and_a_refused_one(tmp_path):
    out = tmp_path / "ur5.toml"
    code, _, err = run_cli("import", urdf_path("ur5"), "--snap-angles", "1e-12", "-o", out)
    assert code == 0, err
    text = out.read_text()  # only base's -3.14159265359 (2.1e-13 rad from -π) is that close
    assert "1 constant rotation within 1e-12 rad" in text and "Ry(1.57079632679)" in text
    assert 'transform = "Rz(-pi)"' in text
    code, _, err = run_cli("import", urdf_path("ur5"), "--snap-angles", "1e-14", "-o", out)
    assert code == 0, err
    assert "no constant rotation within 1e-14 rad" in out.read_text()
    for bad in ("0", "-1e-9", "1", "nan"):
        code, _, err = run_cli("import", urdf_path("ur5"), f"--snap-angles={bad}")
        assert code == 2 and err.count("\n") == 1 and "--snap-angles" in err, err
    code, _, err = run_cli("import", urdf_path("ur5"), "--snap-angles", "tiny")
    assert code == 2 and "--snap-angles" in err


def test_derive_of_the_urdf_points_at_snap_angles():
    code, out, err = run_cli("derive", urdf_path("ur5"))
    assert code == 0, err
    assert (
        "1.57079632679 in link 2 is 4.9e-12 rad from π/2, and robomodel import --snap-angles "
        "writes it as pi/2"
    ) in out
