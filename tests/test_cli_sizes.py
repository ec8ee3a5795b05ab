"""Sizes (issue 25.6): a chain beyond the most moving joints a model is derived for is
refused at once, in one line naming the limit; fk, which derives nothing, takes it."""

from __future__ import annotations

import json
import time

import pytest
from cli_runner import run_cli

from robomodel.symbolic.lagrange import MAX_JOINTS, SymbolicModel, TooManyJoints

pytestmark = pytest.mark.slow  # end-to-end: whole commands


def chain_file(path, n: int):
    links = "".join(
        f'[[links]]\nname = "l{i}"\njoint = "q{i}"\ntransform = "R{"zy"[i % 2]}(q{i}) Tx(0.1)"\n'
        "mass = 1.0\ncom = [0.05, 0.0, 0.0]\ninertia = [0.01, 0.02, 0.02, 0.0, 0.0, 0.0]\n"
        for i in range(1, n + 1)
    )
    path.write_text(f'name = "chain{n}"\n{links}')
    return path


def test_a_model_beyond_the_most_joints_is_refused_before_any_derivation(tmp_path):
    from robomodel.description.robot_file import load_robot

    robot = load_robot(chain_file(tmp_path / "c.toml", MAX_JOINTS + 1))
    start = time.perf_counter()
    with pytest.raises(TooManyJoints, match=f"at most {MAX_JOINTS}"):
        SymbolicModel(robot)
    assert time.perf_counter() - start < 1.0


@pytest.mark.parametrize("verb", [["dynamics"], ["derive"], ["simulate", "--forces"]])
def test_the_command_line_names_the_limit_in_one_line(tmp_path, verb):
    n = 20
    path = chain_file(tmp_path / "chain20.toml", n)
    zeros = ",".join(["0"] * n)
    args = [verb[0], path, *verb[1:]]
    args += [zeros] if verb[0] == "simulate" else ["--q", zeros] if verb[0] == "dynamics" else []
    start = time.perf_counter()
    code, _, err = run_cli(*args)
    assert code == 2, err
    errors = [line for line in err.splitlines() if line.startswith("robomodel: error: ")]
    assert len(errors) == 1 and "20 moving joints" in errors[0], err
    assert f"at most {MAX_JOINTS}" in errors[0] and "Traceback" not in err
    assert time.perf_counter() - start < 10.0


def test_fk_of_a_long_chain_needs_no_model(tmp_path):
    n = 40
    path = chain_file(tmp_path / "chain40.toml", n)
    code, out, err = run_cli("fk", path, "--q", ",".join(["0"] * n), "--json")
    assert code == 0, err
    assert json.loads(out)["tool"] == pytest.approx([0.1 * n, 0.0, 0.0], abs=1e-12)
