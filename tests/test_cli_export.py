"""``robomodel export``: the files of each language, whole, in a folder of their own; every
mistake one line, and nothing written."""

from __future__ import annotations

import importlib.util
import subprocess
import sys

import numpy as np
import pytest
from cli_runner import run_cli

from robomodel.compiled.frames import frame_placements
from robomodel.compiled.model import compile_model
from robomodel.description.robot_file import load_robot

pytestmark = pytest.mark.slow  # end-to-end: whole commands

# A URDF arm with what a general robot has: a skew joint axis, friction, and a tool frame
# turned against the last link (a fixed tip).
ARM = """<robot name="Two-link arm">
  <link name="base"/>
  <link name="upper"><inertial><mass value="2"/><origin xyz="0.25 0 0"/>
    <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.04" iyz="0" izz="0.04"/></inertial></link>
  <link name="fore"><inertial><mass value="1.5"/><origin xyz="0.2 0 0" rpy="0 0 0.3"/>
    <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.02"/></inertial></link>
  <link name="hand"/>
  <joint name="shoulder" type="revolute"><parent link="base"/><child link="upper"/>
    <origin xyz="0 0 0.1" rpy="1.5707963267949 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="40" velocity="2"/>
    <dynamics damping="0.1" friction="0.2"/></joint>
  <joint name="elbow" type="continuous"><parent link="upper"/><child link="fore"/>
    <origin xyz="0.5 0 0"/><axis xyz="0 0.6 0.8"/></joint>
  <joint name="wrist" type="fixed"><parent link="fore"/><child link="hand"/>
    <origin xyz="0.4 0 0" rpy="0 0 0.5"/></joint>
</robot>
"""


@pytest.fixture
def arm(tmp_path):
    path = tmp_path / "twolink.urdf"
    path.write_text(ARM)
    return path


def test_export_c_writes_code_that_builds_strictly_and_passes_its_own_check(tmp_path, arm):
    out = tmp_path / "code"
    code, _, err = run_cli("export", arm, "--lang", "c", "--out", out)
    assert code == 0, err
    assert "wrote 4 files" in err and "two_link_arm.h" in err
    names = {p.name for p in out.iterdir()}
    assert {"two_link_arm.h", "two_link_arm.c", "example.c", "Makefile"} <= names
    flags = "CFLAGS=-std=c99 -O2 -Wall -Wextra -Werror -pedantic"
    make = subprocess.run(["make", flags], cwd=out, capture_output=True, text=True)
    assert make.returncode == 0, make.stderr
    check = subprocess.run(["./example"], cwd=out, capture_output=True, text=True)
    assert check.returncode == 0, check.stdout
    # A controller of the user's own beside the exported code, and the build products, stay
    # when the code is exported again; the export's own files are replaced.
    (out / "my_controller.c").write_text("int main(void) { return 0; }\n")
    (out / "Makefile").write_text("# stale\n")
    code, _, err = run_cli("export", arm, "--lang", "c", "--out", out, "--name", "arm")
    assert code == 0, err
    names = {p.name for p in out.iterdir()}
    assert {"my_controller.c", "example", "two_link_arm.c", "arm.h", "arm.c"} <= names
    assert "stale" not in (out / "Makefile").read_text()


def test_export_python_is_a_module_that_computes_the_compiled_model(tmp_path, arm):
    out = tmp_path / "py"
    code, _, err = run_cli("export", arm, "--lang", "python", "--out", out)
    assert code == 0, err
    spec = importlib.util.spec_from_file_location("two_link_arm_cli", out / "two_link_arm.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    model = compile_model(load_robot(arm))
    q, qd, qdd = np.array([0.4, -1.1]), np.array([0.7, -0.2]), np.array([1.5, 0.3])
    scale = 1e-12
    expected = model.inverse_dynamics(q, qd, qdd)
    np.testing.assert_allclose(
        module.inverse_dynamics(q, qd, qdd), expected, rtol=scale, atol=scale
    )
    np.testing.assert_allclose(
        module.tool_frame(q), frame_placements(model, q)["tool"], rtol=scale, atol=scale
    )
    assert module.DOF == 2 and tuple(module.JOINTS) == ("shoulder", "elbow")
    assert "numpy" in sys.modules


def test_export_octave_writes_one_file_per_function(tmp_path, arm):
    out = tmp_path / "m"
    code, _, err = run_cli("export", arm, "--lang", "octave", "--out", out)
    assert code == 0, err
    files = {p.name for p in out.glob("*.m")}
    assert "two_link_arm_mass_matrix.m" in files and "two_link_arm_forward_dynamics.m" in files


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--lang", "fortran"], "invalid choice: 'fortran'"),
        (["--lang", "c", "--name", "9 lives"], "--name: '9 lives': it is not a lower-case"),
        (["--lang", "c", "--name", "int"], "it is a reserved word (try 'robot_int')"),
        (["--lang", "octave", "--name", "k_arm"], "clash with the code's own k_* kernels"),
        (["--lang", "c", "--name", "example"], "the C export's example.c has that name"),
    ],
)
def test_export_mistakes_are_one_line_and_write_nothing(tmp_path, arm, extra, message):
    out = tmp_path / "code"
    code, _, err = run_cli("export", arm, "--out", out, *extra)
    assert code == 2 and message in err and len(err.strip().splitlines()) == 1, err
    assert not out.exists()


def test_export_never_overwrites_a_file_it_did_not_write(tmp_path, arm):
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "notes.txt").write_text("keep me")
    (mine / "Makefile").write_text("# my own\n")
    code, _, err = run_cli("export", arm, "--lang", "c", "--out", mine)
    assert code == 2 and "holds Makefile, which robomodel did not write" in err, err
    assert sorted(p.name for p in mine.iterdir()) == ["Makefile", "notes.txt"]
    (mine / "Makefile").unlink()
    code, _, err = run_cli("export", arm, "--lang", "c", "--out", mine)
    assert code == 0, err
    assert (mine / "notes.txt").read_text() == "keep me"  # other files are left alone


def test_export_refuses_symbolic_parameters(tmp_path, arm):
    path = tmp_path / "open.toml"
    path.write_text('[parameters]\nl = "symbolic"\n[[links]]\njoint = "q1"\n'
                    'transform = "Rz(q1) Tx(l)"\nmass = 1\n')  # fmt: skip
    code, _, err = run_cli("export", path, "--lang", "c", "--out", tmp_path / "x")
    assert code == 2 and "give values to l (--set)" in err and not (tmp_path / "x").exists()
