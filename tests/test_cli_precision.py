"""Numbers near the ends of double precision on the command line (issue 25.1, 25.7): a
result is finite or refused in one line; numpy's RuntimeWarnings, Python's OverflowError
and C's int limits never reach the console as such."""

from __future__ import annotations

import json

import pytest
from cli_runner import run_cli

pytestmark = pytest.mark.slow  # end-to-end: whole commands

EXTREME = """
name = "extreme3"
gravity = [0.0, 0.0, -1.0]
[[links]]
name = "l1"
joint = "q1"
transform = "Rz(q1) Tx(1e60)"
mass = 1e-60
com = [1e-60, 0.0, 0.0]
inertia = [1e60, 1e60, 1e60, 0.0, 0.0, 0.0]
[[links]]
name = "l2"
joint = "q2"
transform = "Ry(q2) Tx(1e-60)"
mass = 1.0
com = [1e-60, 0.0, 0.0]
inertia = [1e60, 1e60, 1e60, 0.0, 0.0, 0.0]
[[links]]
name = "l3"
joint = "q3"
transform = "Tx(q3)"
mass = 1e60
com = [1e-60, 1e-60, 0.0]
inertia = [1e60, 1e60, 1e60, 0.0, 0.0, 0.0]
"""


def one_error_line(code: int, err: str) -> str:
    assert code == 2, err
    assert "Traceback" not in err and "RuntimeWarning" not in err and "encountered" not in err
    lines = [line for line in err.splitlines() if line.startswith("robomodel: error: ")]
    assert len(lines) == 1, err
    return lines[0]


def test_dynamics_of_numbers_within_the_rule_is_finite(tmp_path):
    """m3 a1² = 1e180 is M's first entry: the folded constant 10³⁶¹ / 10¹⁸⁰ was inf in C."""
    path = tmp_path / "extreme3.toml"
    path.write_text(EXTREME)
    code, out, err = run_cli("dynamics", path, "--q", "1e-60,1e60,0", "--json")
    assert code == 0, err
    m = json.loads(out)["M"]
    assert m[0][0] == pytest.approx(1e180, rel=1e-12)
    assert "Infinity" not in out and "NaN" not in out


def test_reach_over_1e308_seconds_is_one_line_not_runtime_warnings(tmp_path):
    code, _, err = run_cli(
        "reach", "mp5", "--to", "0.3,0.2,0.5", "--duration", "1e308", "--no-plots",
        "--out", tmp_path / "r",
    )  # fmt: skip
    line = one_error_line(code, err)
    assert "too large (or too small) for double precision" in line


@pytest.mark.parametrize(
    "span", [["--t-end", "1e308"], ["--t0=-1e308", "--t-end", "1"], ["--t-end", "1e60"]]
)
def test_simulate_over_spans_beyond_any_budget_is_no_bug(span):
    """1e308 s made an inf step budget (OverflowError), 1e60 s one of 10⁶⁴ steps (the C
    integrator's TypeError); the budget stops at 10⁹ steps."""
    code, out, err = run_cli("simulate", "mp5", "--forces", "0,0,0,0,0", *span)
    assert code in (0, 1, 2), err
    assert "bug" not in err and "Traceback" not in err
    if code == 0:
        assert "NaN" not in out and "Infinity" not in out


@pytest.mark.parametrize(
    ("option", "value"), [("--max-iterations", "99999999999999999999999"), ("--rate", "1e308")]
)
def test_excite_counts_beyond_c_ints_are_one_line(tmp_path, option, value):
    code, _, err = run_cli(
        "excite", "pendulum2", "--duration", "2", "--starts", "1", "--max-iterations", "3",
        option, value, "--no-plots", "--out", tmp_path / "e",
    )  # fmt: skip
    line = one_error_line(code, err)
    assert option in line, line
