"""The command line: outputs as specified, and one clear line for every user mistake."""

from __future__ import annotations

import json

import numpy as np
import pytest
from cli_runner import run_cli
from repo_paths import EXAMPLES

from robomodel.description.robot_file import catalog_path, load_robot
from robomodel.numeric.newton_euler_numeric import Chain

pytestmark = pytest.mark.slow  # end-to-end: whole commands and studies


def test_fk_json():
    code, out, _ = run_cli("fk", "mp5", "--q", "0.1,0.2,0.3,0.4,0.5", "--json")
    assert code == 0
    data = json.loads(out)
    assert set(data) == {"robot", "q", "frames", "tool", "tool_frame", "named_frames"}
    assert data["named_frames"] == {}
    chain = Chain.from_robot(load_robot("mp5"))
    frames = chain.frames(np.array(data["q"]))
    assert np.allclose(np.array(data["frames"]), np.array(frames), atol=1e-12)
    assert np.allclose(data["tool"], frames[-1][:3, 3], atol=1e-12)


def test_dynamics_json_with_leading_minus():
    q = "-0.1,0.2,0.3,0.4,0.5"
    code, out, _ = run_cli(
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


def test_fk_and_dynamics_answer_from_the_compiled_cache(tmp_path, monkeypatch):
    # A robot with decimal angles as files write them (1.57079632679, 0.943): the verbs use
    # the compiled, cached kernels, so a second call derives nothing.
    from robomodel.symbolic import lagrange

    robot_file = tmp_path / "skew.toml"
    robot_file.write_text(
        """name = "skew"
[[links]]
name = "a"
joint = "q1"
transform = "Rz(q1) Tz(0.3) Rx(1.57079632679)"
mass = 2.0
com = [0.0, 0.1, 0.05]
inertia = [0.02, 0.03, 0.04, 0.001, 0.0, 0.0]
[[links]]
name = "b"
joint = "q2"
transform = "Ry(0.943) Tx(0.25) Rz(q2)"
mass = 1.5
com = [0.1, 0.0, 0.0]
inertia = [0.01, 0.02, 0.02, 0.0, 0.0, 0.001]
[[links]]
name = "c"
joint = "q3"
transform = "Rx(-0.5) Tz(0.2) Ry(q3)"
mass = 0.5
com = [0.0, 0.0, 0.1]
inertia = [0.004, 0.004, 0.002, 0.0, 0.0, 0.0]
""",
        encoding="utf-8",
    )
    args = ["dynamics", str(robot_file), "--q", "0.3,-0.2,0.5", "--qd", "1,-1,0.5"]
    args += ["--tau", "1,2,3", "--json"]
    code, out, _ = run_cli(*args)
    assert code == 0
    first = json.loads(out)
    chain = Chain.from_robot(load_robot(robot_file))
    q, qd = np.array([0.3, -0.2, 0.5]), np.array([1.0, -1.0, 0.5])
    assert np.allclose(first["M"], chain.mass_matrix(q), rtol=1e-12, atol=1e-12)
    assert np.allclose(first["h"], chain.bias(q, qd), rtol=1e-12, atol=1e-12)
    assert np.allclose(first["qdd"], chain.forward_dynamics(q, qd, [1, 2, 3]), rtol=1e-10)

    def no_derivation(*args, **kwargs):
        raise AssertionError("derived the model again instead of using the cached kernels")

    monkeypatch.setattr(lagrange.SymbolicModel, "__init__", no_derivation)
    code, out, _ = run_cli(*args)
    assert code == 0 and json.loads(out) == first
    code, out, _ = run_cli("fk", str(robot_file), "--q", "0.3,-0.2,0.5", "--json")
    assert code == 0
    assert np.allclose(json.loads(out)["frames"], chain.frames(q), rtol=0, atol=1e-12)


def test_derive_of_a_dh_arm_with_decimal_angles_is_the_named_form():
    # PUMA 560 as its DH table is published, angles as decimals: the automatic choice takes
    # the general form (the canonical one took minutes) and prints its named intermediates.
    puma = EXAMPLES / "puma560.toml"
    code, out, _ = run_cli("derive", puma)
    assert code == 0
    assert "# Named intermediate results" in out and "M_11 = " in out
    code, out, _ = run_cli("derive", puma, "--format", "json")
    data = json.loads(out)
    assert data["robot"] == "puma560" and len(data["outputs"]) > 20


def test_derive_writes_a_file(tmp_path):
    out = tmp_path / "mp5.json"
    code, _, err = run_cli("derive", "mp5", "--format", "json", "--out", str(out))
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
        (["fk", "mp5", "--symbolic", "a2", "--q", "0,0,0,0,0"], "only 'derive' can keep"),
        (["fk", "mp5"], "the following arguments are required: --q"),
        (["simulate", "mp5", "--forces", "0,0,0,0,0", "--samples", "1e20"], "invalid int"),
    ],
)
def test_user_mistakes_are_one_line(args, message):
    code, _, err = run_cli(*args)  # argparse's own refusals included
    assert code == 2
    assert message in err and err.count("\n") == 1 and "Traceback" not in err


def test_bad_robot_file(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text('[[links]]\njoint = "q1"\ntransform = "Rz(q1)"\nmass = -1\n')
    code, _, err = run_cli("derive", str(path))
    assert code == 2 and "bad.toml" in err and "mass" in err


# -- simulate and run ----------------------------------------------------------------------
COLUMNS = "t,q1,q2,q3,q4,q5,qd1,qd2,qd3,qd4,qd5,qdd1,qdd2,qdd3,qdd4,qdd5,Q1,Q2,Q3,Q4,Q5,x,y,z"


def test_simulate_writes_the_trajectory_summary_and_plots(tmp_path):
    out = tmp_path / "sim"
    code, _, err = run_cli("simulate", "mp5", "--forces", "10,5,700,2,0.01", "--t-end", "2",
                           "--samples", "21", "--q0", "-0.1,0,0,0,0", "--out", out)  # fmt: skip
    assert code == 0, err
    lines = (out / "trajectory.csv").read_text().splitlines()
    assert lines[0] == COLUMNS and len(lines) == 22
    data = np.loadtxt(out / "trajectory.csv", delimiter=",", skiprows=1)
    assert data[0, 1] == -0.1 and data[-1, 0] == 2.0
    assert np.allclose(data[:, 3], 0.095 * data[:, 0] ** 2, atol=1e-9)  # q3 closed form
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "completed" and summary["final"]["t"] == 2.0
    assert summary["settings"]["forces"] == ["10", "5", "700", "2", "0.01"]
    assert summary["energy"]["residual_relative"] < 1e-8
    figures = sorted(p.name for p in (out / "figures").iterdir())
    names = ["energy", "forces", "q", "qd", "qdd", "tool_path"]  # one per quantity
    assert figures == [f"{name}.png" for name in names]  # PNG only, unless --svg
    for name in names:
        assert (out / "figures" / f"{name}.png").stat().st_size > 1000
    left = [p for p in out.rglob(".*") if p.name != ".robomodel"]  # the folder's own marker
    assert not left, "temporary files left behind"
    assert "wrote" in err


def test_simulate_with_expressions_and_fixed_step_prints_json():
    code, out, _ = run_cli("simulate", "mp5", "--forces", "6000*sin(t),1000,700,-10*qd4,0.01",
                           "--t-end", "0.5", "--dt", "0.01", "--no-progress")  # fmt: skip
    assert code == 0
    summary = json.loads(out)
    assert summary["samples"] == 51 and summary["settings"]["dt"] == 0.01
    assert summary["settings"]["forces"][0] == "6000*sin(t)"


def test_simulate_stopped_by_a_limit_exits_1(tmp_path):
    text = tmp_path / "r.toml"
    toml = catalog_path("mp5").read_text(encoding="utf-8")
    toml = toml.replace('name = "rack"', 'name = "rack"\nlimits = { velocity = 1.0 }', 1)
    text.write_text(toml)
    code, _, err = run_cli("simulate", str(text), "--forces", "10,5,700,2,0.01",
                           "--t-end", "5", "--out", str(tmp_path / "o"))  # fmt: skip
    assert code == 1
    assert "velocity" in err and "q2" in err
    assert (tmp_path / "o" / "trajectory.csv").exists()


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["simulate", "mp5", "--forces", "1,2,3"], "expected 5 comma-separated values, got 3"),
        (["simulate", "mp5", "--forces", "1,2,3,4,x"], "unknown name 'x'"),
        (["simulate", "mp5", "--forces", "1,2,3,4,5", "--q0", "a,b,c,d,e"], "not a number"),
        (["simulate", "mp5", "--forces", "1,2,3,4,5", "--rtol", "0"], "--rtol"),
        (["simulate", "nosuch", "--forces", "1"], "no such robot"),
        (["run", "--robot", "mp5", "--forces", "1,2"], "expected 5"),
        (["run", "--robot", "mp5", "--t-end", "-3"], "--t-end"),
    ],
)
def test_simulate_and_run_mistakes_are_one_line(args, message):
    code, _, err = run_cli(*args)
    assert code == 2
    assert message in err and len(err.strip().splitlines()) == 1 and "Traceback" not in err


def test_run_writes_the_paper_study(tmp_path):
    out = tmp_path / "study"
    code, stdout, err = run_cli(
        "run", "--t-end", "1", "--samples", "51", "--out", str(out), "--no-progress"
    )
    assert code == 0, err
    assert stdout.strip().endswith("report.html")
    names = ["equations.md", "model.tex", "model.m", "model.json", "trajectory.csv"]
    names += ["energy.csv", "summary.json", "comparison.json", "report.md", "report.html"]
    for name in names:
        assert (out / name).stat().st_size > 100, name
    comparison = json.loads((out / "comparison.json").read_text())
    paper = comparison["paper"]
    assert paper["closed_forms"]["q3 = 0.095 t^2"] < 1e-9
    assert paper["closed_forms"]["q5 = 0.05 t^2"] < 1e-9
    assert paper["printed_vs_simulated_max_abs"]["q1"] > 100  # the printed q1 is far off
    residual = paper["residual_of_printed_solution"]["correct_equations_max_abs"]
    assert residual[0] > 5000  # the printed motion would need about -Q1 more
    assert all(c["max_abs_error"] < 1e-6 for c in comparison["closed_forms_vs_simulation"])
    report = (out / "report.md").read_text()
    assert "Comparison with the paper" in report and "Verdict" in report
    assert "figures/q.png" in report and "figures/paper_q1.png" in report
    assert "(paper: Figs. 2–6 (q1–q5))" in report and "figures/tool_path.png" in report
    html = (out / "report.html").read_text()
    assert "data:image/png;base64," in html
    for fig in ("q", "qd", "qdd", "tool_path", "paper_q4", "paper_method_taylor"):
        assert (out / "figures" / f"{fig}.png").exists(), fig
    assert not list((out / "figures").glob("*.svg"))  # PNG only, unless --svg
    method = paper["method_of_polynomial_transformations"]
    assert method["q1, q2, q4"]["method_applies"] is False
    assert "no equilibrium" in method["q1, q2, q4"]["reason"]
    assert 0 < method["q1, q2, q4"]["taylor_valid_until_s"]["1e-6"] < 0.2
    assert "The paper's method, applied honestly" in report


def test_cache_lists_and_clears(tmp_path, monkeypatch):
    monkeypatch.setenv("ROBOMODEL_CACHE_DIR", str(tmp_path))
    code, _, _ = run_cli("dynamics", "mp5", "--q", "0,0,0,0,0", "--json")
    assert code == 0
    from robomodel.compiled.model import compile_model

    compile_model(load_robot("mp5"))
    code, out, _ = run_cli("cache")
    assert code == 0 and "1 compiled models" in out and "mp5" in out
    kept = tmp_path / "derivations" / "model.pickle"  # what `run` keeps of a derivation
    kept.parent.mkdir()
    kept.write_bytes(b"x")
    code, out, _ = run_cli("cache", "--clear")
    assert code == 0 and "removed 1 compiled models and 1 kept symbolic models" in out
    assert not list(tmp_path.glob("_robomodel_*")) and not kept.exists()


def test_analytic_writes_the_normal_form_and_the_comparison(tmp_path):
    out = tmp_path / "pend"
    code, _, err = run_cli("analytic", "pendulum2", "--q0", "0.2,0.1", "--order", "5",
                           "--t-end", "3", "--out", str(out))  # fmt: skip
    assert code == 0, err
    assert "q1, q2: the method applies (frequencies" in err
    for name in ("analytic.json", "normal_form.md", "normal_form.tex", "normal_form.m",
                 "comparison.csv", "report.md", "report.html"):  # fmt: skip
        assert (out / name).stat().st_size > 100, name
    data = json.loads((out / "analytic.json").read_text())
    (group,) = data["groups"]
    assert group["method_applies"] and len(group["solution"]["frequencies_rad_s"]) == 2
    assert max(group["comparison_with_integration"]["max_abs_error"][:2]) < 1e-5
    header = (out / "comparison.csv").read_text().splitlines()[0].split(",")
    assert header[:3] == ["t", "q1_approx", "q1_integrated"]
    assert "D[z1, t] ==" in (out / "normal_form.m").read_text()
    figures = sorted(p.name for p in (out / "figures").iterdir())
    assert figures == ["analytic_error_q1_q2.png", "analytic_q1_q2.png", "backbone_q1_q2.png"]
    report = (out / "report.md").read_text()
    assert "![q1, q2: approximation against integration](figures/analytic_q1_q2.png)" in report


def test_analytic_paper_case_is_not_applicable_and_exits_1(tmp_path):
    out = tmp_path / "paper"
    code, _, err = run_cli("analytic", "mp5", "--forces", "6000,1000,700,900,0.01",
                           "--order", "3", "--t-end", "1", "--out", str(out))  # fmt: skip
    assert code == 1
    assert "q1, q2, q4: not applicable: no equilibrium" in err
    report = (out / "report.md").read_text()
    assert "Taylor series in t" in report and "Exact reductions" in report


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--controller", "pd"], "--controller pd needs --kp"),
        (["--kp", "100"], "--kp/--kd need --controller pd"),
        (["--controller", "pd", "--kp", "1,2,3"], "--kp: expected 1 or 5"),
        (["--controller", "pd", "--kp", "-5"], "must not be negative"),
        (["--order", "1"], "--order: must be at least 2"),
        (["--forces", "1,2"], "--forces: expected 5"),
        (["--reference", "0,0,0,0,1"], "--reference/--no-gravity-compensation need"),
        (["--order", "40"], "--order: 40 is too high for a group of 3 coupled joints"),
    ],
)
def test_analytic_mistakes_are_one_line(tmp_path, args, message):
    code, _, err = run_cli("analytic", "mp5", *args, "--out", str(tmp_path / "x"))
    assert code == 2
    assert message in err and err.count("\n") == 1
