"""The command line: outputs as specified, and one clear line for every user mistake."""

from __future__ import annotations

import json

import numpy as np
import pytest

from robomodel.cli import main
from robomodel.recursive import Chain
from robomodel.robotfile import load_robot


def run(capsys, *args):
    code = main(list(args))
    out, err = capsys.readouterr()
    return code, out, err


def test_fk_json(capsys):
    code, out, _ = run(capsys, "fk", "mp5", "--q", "0.1,0.2,0.3,0.4,0.5", "--json")
    assert code == 0
    data = json.loads(out)
    assert set(data) == {"robot", "q", "frames", "tool"}
    chain = Chain.from_robot(load_robot("mp5"))
    frames = chain.frames(np.array(data["q"]))
    assert np.allclose(np.array(data["frames"]), np.array(frames), atol=1e-12)
    assert np.allclose(data["tool"], frames[-1][:3, 3], atol=1e-12)


def test_dynamics_json_with_leading_minus(capsys):
    q = "-0.1,0.2,0.3,0.4,0.5"
    code, out, _ = run(
        capsys,
        "dynamics",
        "mp5",
        f"--q={q}",
        "--qd",
        "-1,2,0,1,0",
        "--tau",
        "1,2,700,1,0.01",
        "--qdd",
        "0,0,0,0,0",
        "--json",
    )
    assert code == 0
    data = json.loads(out)
    chain = Chain.from_robot(load_robot("mp5"))
    qv, qdv = np.array(data["q"]), np.array(data["qd"])
    assert np.allclose(data["M"], chain.mass_matrix(qv), atol=1e-12)
    assert np.allclose(data["h"], chain.bias(qv, qdv), atol=1e-10)
    assert np.allclose(
        data["qdd"], chain.forward_dynamics(qv, qdv, np.array([1, 2, 700, 1, 0.01])), atol=1e-9
    )
    assert np.allclose(data["tau"], chain.bias(qv, qdv), atol=1e-10)


def test_derive_writes_a_file(capsys, tmp_path):
    out = tmp_path / "mp5.json"
    code, _, err = run(capsys, "derive", "mp5", "--format", "json", "--out", str(out))
    assert code == 0 and "wrote" in err
    assert json.loads(out.read_text())["robot"] == "mp5"
    assert not list(tmp_path.glob(".*.tmp"))


@pytest.mark.parametrize(
    "args, message",
    [
        (["fk", "mp5", "--q", "1,2"], "expected 5"),
        (["fk", "mp5", "--q", "1,2,x,4,5"], "'x' is not a number"),
        (["fk", "nosuch", "--q", "1"], "no such robot"),
        (["derive", "mp5", "--symbolic", "a9"], "no parameter 'a9'"),
        (["derive", "mp5", "--set", "a2=abc"], "not a finite number"),
        (["fk", "mp5", "--symbolic", "a2", "--q", "0,0,0,0,0"], "symbolic parameters"),
    ],
)
def test_user_mistakes_are_one_line(capsys, args, message):
    code, out, err = run(capsys, *args)
    assert code == 2
    assert message in err and err.count("\n") == 1 and "Traceback" not in err


def test_bad_robot_file(capsys, tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text('[[links]]\njoint = "q1"\ntransform = "Rz(q1)"\nmass = -1\n')
    code, _, err = run(capsys, "derive", str(path))
    assert code == 2 and "bad.toml" in err and "mass" in err
