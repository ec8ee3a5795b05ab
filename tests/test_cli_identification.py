"""``robomodel regressor``, ``excite`` and ``identify`` end to end: an excitation trajectory,
the forces a "real" robot needs along it, and the identification of that robot from a file
20 % off — the loop a user runs, through the command line."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest
from cli_runner import run_cli
from repo_paths import EXAMPLES

from robomodel.compiled.model import compile_model
from robomodel.description.robot_file import load_robot
from robomodel.description.robot_file_writer import write_robot_file
from robomodel.description.variants import perturbed_robot

pytestmark = pytest.mark.slow  # end-to-end: whole commands

PLANAR = EXAMPLES / "planar3.toml"


def test_regressor_json_reproduces_the_inverse_dynamics():
    q, qd, qdd = [0.3, -0.4, 0.8], [1.0, 0.5, -0.2], [0.1, 2.0, -1.0]
    code, out, err = run_cli("regressor", PLANAR, "--q", "0.3,-0.4,0.8", "--qd",
                             "1,0.5,-0.2", "--qdd", "0.1,2,-1", "--json")  # fmt: skip
    assert code == 0, err
    result = json.loads(out)
    y, values = np.array(result["Y"]), np.array(result["values"])
    tau = compile_model(load_robot(PLANAR)).inverse_dynamics(
        np.array(q), np.array(qd), np.array(qdd)
    )
    np.testing.assert_allclose(y @ values, tau, rtol=1e-12)
    assert result["base"]["count"] == len(result["base"]["expressions"]) == 15
    assert "Izz1 - m1/4 - m2/4 - m3/4" in result["base"]["expressions"]
    assert result["parameters"][:2] == ["m1", "mx1"] and result["units"][0] == "kg"


def test_excite_then_identify_recovers_the_robot(tmp_path):
    excite = tmp_path / "excite"
    code, _, err = run_cli("excite", PLANAR, "--duration", "6", "--out", excite,
                           "--harmonics", "3", "--max-iterations", "30", "--no-plots")  # fmt: skip
    assert code == 0, err
    assert "condition number" in err
    verdict = [line for line in err.splitlines() if line.startswith("robomodel: cond ")]
    assert len(verdict) == 1, err  # the one-line verdict, against cond ≤ 100
    assert "good for identification (≤ 100)" in verdict[0] or "more --harmonics" in verdict[0]
    summary = json.loads((excite / "excitation.json").read_text())
    assert summary
    # The "real" robot is the file; the forces it needs along the trajectory are the log.
    true = compile_model(load_robot(PLANAR))
    with (excite / "trajectory.csv").open() as f:
        rows = list(csv.reader(f))
    data = np.array(rows[1:], dtype=float)
    n = 3
    t, q, qd, qdd = data[:, 0], data[:, 1 : 1 + n], data[:, 1 + n : 1 + 2 * n], data[:, 1 + 2 * n :]
    tau = true.inverse_dynamics(q, qd, qdd)
    log = tmp_path / "log.csv"
    header = rows[0] + [f"tau{i} [N·m]" for i in range(1, n + 1)]
    with log.open("w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(header)
        writer.writerows(np.column_stack([t, q, qd, qdd, tau]).tolist())
    # Start from a file whose masses and inertias are 20 % off.
    wrong = tmp_path / "wrong.toml"
    write_robot_file(perturbed_robot(load_robot(PLANAR), [1.2, 0.8, 1.2]), wrong)
    out = tmp_path / "identified"
    code, _, err = run_cli("identify", wrong, "--data", log, "--out", out, "--no-plots")
    assert code == 0, err
    identified = compile_model(load_robot(out / "identified.toml"))
    rng = np.random.default_rng(4)
    q2, qd2, qdd2 = rng.uniform(-1.5, 1.5, (3, 50, n))
    expected = true.inverse_dynamics(q2, qd2, qdd2)
    got = identified.inverse_dynamics(q2, qd2, qdd2)
    assert np.max(np.abs(got - expected)) <= 1e-6 * np.max(np.abs(expected))
    result = json.loads((out / "identified.json").read_text())
    assert result


def test_identify_mistakes_are_one_line(tmp_path):
    log = tmp_path / "log.csv"
    log.write_text("t,q1,q2,q3,tau1,tau2\n0,0,0,0,0,0\n")
    code, _, err = run_cli("identify", PLANAR, "--data", log, "--out", tmp_path / "o")
    assert code == 2 and len(err.strip().splitlines()) == 1 and "log.csv" in err, err
    assert not (tmp_path / "o").exists()
    code, _, err = run_cli("identify", PLANAR, "--data", tmp_path / "none.csv", "--out",
                           tmp_path / "o")  # fmt: skip
    assert code == 2 and "none.csv" in err and "Traceback" not in err, err
    code, _, err = run_cli("excite", PLANAR, "--duration", "-1", "--out", tmp_path / "e")
    assert code == 2 and "--duration" in err, err
    code, _, err = run_cli("excite", PLANAR, "--duration", "5", "--acceleration", "1,2",
                           "--out", tmp_path / "e")  # fmt: skip
    assert code == 2 and "one number or 3" in err, err


def test_a_log_of_positions_and_forces_alone_at_the_control_rate(tmp_path):
    """The usual log: q and τ only, at the controller's rate (``excite --rate``); the rates
    are derived by the filter, and the robot still comes back."""
    excite = tmp_path / "excite"
    options = ["--rate", "500", "--harmonics", "3", "--max-iterations", "30", "--no-plots"]
    code, _, err = run_cli("excite", PLANAR, "--duration", "8", "--out", excite, *options)
    assert code == 0, err
    with (excite / "trajectory.csv").open() as f:
        rows = list(csv.reader(f))
    data = np.array(rows[1:], dtype=float)
    assert len(data) == 8 * 500 + 1 and np.allclose(np.diff(data[:, 0]), 1 / 500)
    n = 3
    t, q, qd, qdd = data[:, 0], data[:, 1 : 1 + n], data[:, 1 + n : 1 + 2 * n], data[:, 1 + 2 * n :]
    tau = compile_model(load_robot(PLANAR)).inverse_dynamics(q, qd, qdd)
    log = tmp_path / "log.csv"
    with log.open("w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(["t", "q1", "q2", "q3", "tau1", "tau2", "tau3"])
        writer.writerows(np.column_stack([t, q, tau]).tolist())
    wrong = tmp_path / "wrong.toml"
    write_robot_file(perturbed_robot(load_robot(PLANAR), [1.2, 0.8, 1.2]), wrong)
    out = tmp_path / "identified"
    code, _, err = run_cli("identify", wrong, "--data", log, "--out", out, "--no-plots",
                           "--consistent")  # fmt: skip
    assert code == 0, err
    assert "consistent fit (barrier) converged" in err and "× the least-squares one" in err
    result = json.loads((out / "identified.json").read_text())
    assert result["preparation"]["derived_rates"] is True
    true, identified = (
        compile_model(load_robot(PLANAR)),
        compile_model(load_robot(out / "identified.toml")),
    )
    rng = np.random.default_rng(6)
    q2, qd2, qdd2 = rng.uniform(-1.5, 1.5, (3, 50, n))
    expected = true.inverse_dynamics(q2, qd2, qdd2)
    got = identified.inverse_dynamics(q2, qd2, qdd2)
    # derived rates carry the filter's small error: 1e-3 of the forces, not 1e-6
    assert np.max(np.abs(got - expected)) <= 1e-3 * np.max(np.abs(expected))


@pytest.mark.parametrize(
    "options, words",
    [
        (["--duration", "1e308"], "--duration: seconds in [0.01, 10000], got 1e+308"),
        (["--samples", "1000000000"], "--samples: an integer in [1, 10000], got 1000000000"),
        (["--periods", "1000000000"], "--periods: an integer in [1, 100]"),
        (["--harmonics", "100000000"], "--harmonics: an integer in [2, 50]"),
        (["--starts", "1000000000000"], "--starts: an integer in [1, 1000]"),
        (["--periods", "100", "--samples", "5000"], "--samples: 100 periods × 5000 samples"),
        (["--acceleration", "nan"], "--acceleration: values must be finite"),
        (["--q-start", "inf,0,0"], "--q-start: values must be finite"),
    ],
)
def test_excite_refuses_options_out_of_range_before_allocating(tmp_path, options, words):
    """Each was a bug report (OverflowError, MemoryError) or ran for ever (issue 24.2)."""
    options = ["--duration", "5", *options] if options[0] != "--duration" else options
    code, _, err = run_cli("excite", PLANAR, *options, "--out", tmp_path / "e")
    lines = err.strip().splitlines()
    assert code == 2 and len(lines) == 1 and lines[0].startswith(f"robomodel: error: {words}"), err
    assert not (tmp_path / "e").exists()


def test_excite_help_states_the_ranges():
    code, out, _ = run_cli("excite", "--help")
    text = " ".join(out.split())
    assert code == 0
    for words in ("0.01 to 10000", "1 to 50", "1 to 100", "4 L + 1 to 10000", "1 to 1000"):
        assert words in text, words
