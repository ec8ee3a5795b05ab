"""Bad input on the command line: one clear line each, found by the fuzzing pass (issue 13)."""

from __future__ import annotations

import pytest
from cli_runner import run_cli
from repo_paths import EXAMPLES

pytestmark = pytest.mark.slow  # end-to-end: whole commands

MASSLESS_TIP = """
[[links]]
joint = "q1"
transform = "Rz(q1) Tx(0.5)"
mass = 1
inertia = [0.01, 0.01, 0.01, 0, 0, 0]
[[links]]
name = "hand"
joint = "q2"
transform = "Rz(q2) Tx(0.4)"
mass = 0
"""


def error_line(*args) -> str:
    code, _, err = run_cli(*args)
    assert code == 2, err
    lines = [line for line in err.splitlines() if line.startswith("robomodel: error: ")]
    assert len(lines) == 1, err
    assert "Traceback" not in err
    return lines[0]


@pytest.mark.parametrize(
    "verb",
    [
        ["dynamics", "--q", "0,0", "--tau", "1,1"],
        ["simulate", "--forces", "0,0", "--t-end", "0.1"],
        ["run", "--forces", "0,0", "--t-end", "0.1"],
    ],
)
def test_a_massless_tip_says_why_the_mass_matrix_is_singular(tmp_path, verb):
    path = tmp_path / "massless.toml"
    path.write_text(MASSLESS_TIP)
    args = [verb[0], *(["--robot"] if verb[0] == "run" else []), path, *verb[1:]]
    if verb[0] == "run":
        args += ["--out", tmp_path / "out"]
    line = error_line(*args)
    assert "joint q2 moves no mass, inertia or rotor" in line and "M(q) is singular" in line
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize(
    ("args", "expected"),
    [
        (["derive", "mp5", "--out", "{tmp}"], "is a folder; give a file name"),
        (["simulate", "mp5", "--forces=sqrt(-1),0,0,0,0", "--t-end", "0.1"], "not a real number"),
        (["simulate", "mp5", "--forces=0,0,0,0,0", "--samples", "1000000000"], "--samples"),
        (["simulate", "mp5", "--forces=0,0,0,0,0", "--dt", "1e-300"], "cannot advance"),
        (["analytic", "{examples}/planar3.toml", "--about", "0,0,0", "--out", "{tmp}/a"],
         "--about: q* = (0, 0, 0) rad is not an equilibrium"),
        (["reach", "mp5", "--to", "0.2,0.3,0.7", "--duration", "1e-300", "--out", "{tmp}/r"],
         "--duration: at least"),
        (["simulate", "mp5", "--forces=0,0,0,0,0", "--dt", "0.01", "--every", str(10**20)],
         "--every"),
    ],
)  # fmt: skip
def test_bad_arguments_are_one_line(tmp_path, args, expected):
    line = error_line(
        *[a.replace("{tmp}", str(tmp_path)).replace("{examples}", str(EXAMPLES)) for a in args],
    )
    assert expected in line
    assert len(line) < 400


def test_out_is_never_the_current_folder(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    line = error_line("simulate", "mp5", "--forces=0,0,0,0,0", "--t-end", "0.1",
                      "--out", ".")  # fmt: skip
    assert "is the current folder or above it" in line
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(
    "verb",
    [["derive", "mp5"], ["export", "mp5", "--lang", "python"], ["export-urdf", "mp5"]],
    ids=lambda v: v[0],
)
def test_an_out_path_that_cannot_be_written_is_one_line_naming_it(tmp_path, verb):
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    out = blocker / "x"
    code, _, err = run_cli(*verb, "--out", out)
    errors = [line for line in err.splitlines() if line.startswith("robomodel: error:")]
    assert code == 2 and len(errors) == 1, err
    assert str(blocker) in errors[0] and ".tmp" not in errors[0] and "Traceback" not in err


@pytest.mark.parametrize(
    "args",
    [
        ["fk", "mp5", "--q=1e308,0,0,0,0"],
        ["dynamics", "mp5", "--q", "0,0,0,0,0", "--qd", "1e200,0,0,0,0"],
        ["simulate", "mp5", "--forces", "0,0,700,0,0", "--q0", "0,0,-1e61,0,0"],
    ],
    ids=["fk-q", "dynamics-qd", "simulate-q0"],
)
def test_a_state_beyond_double_precision_products_is_refused(args):
    # dynamics answered h = [..., nan, ...] with exit 0 for qd = 1e200 (issue 25)
    code, out, err = run_cli(*args)
    errors = [line for line in err.splitlines() if line.startswith("robomodel: error:")]
    assert code == 2 and len(errors) == 1 and out == "", err
    assert "too large: products of the model overflow double precision" in errors[0]
