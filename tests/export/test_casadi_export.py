"""The CasADi export: its ``casadi.Function`` graphs compute what robomodel's compiled model
computes (1e-12), CasADi's own Jacobian of the inverse dynamics is robomodel's compiled
derivatives (1e-10), the written module imports and generates C, and a missing casadi is
one line naming the install."""

from __future__ import annotations

import ast
import importlib.util
import os
import shutil
import subprocess
import sys
import textwrap

import numpy as np
import pytest
from c_library import write_files
from cli_runner import run_cli
from export_cases import (
    DERIVATIVE_RTOL,
    arguments,
    close,
    compiled,
    derivatives,
    expected,
    robot,
    states,
)

from robomodel.export import export_files
from robomodel.export.casadi_code import CASADI_FUNCTIONS, casadi_functions, casadi_source
from robomodel.export.interface import FUNCTIONS, export_model


@pytest.fixture(scope="module", autouse=True)
def casadi():
    """The ``casadi`` package; skips without it, except under CI (``CI=true``), where it
    fails: the test extra installs it, and the export would go untested."""
    if importlib.util.find_spec("casadi") is None:
        message = "casadi is not installed (pip install 'robomodel[casadi]')"
        if os.environ.get("CI", "").lower() == "true":
            pytest.fail(message)
        pytest.skip(message)
    import casadi

    return casadi


_built: dict[str, dict] = {}


def functions(key: str) -> dict:
    """The CasADi functions of a robot of export_cases, built once per session."""
    if key not in _built:
        _built[key] = casadi_functions(robot(key), name=key.replace("-", "_"))
    return _built[key]


def _as_compiled(name: str, value: np.ndarray, n: int) -> np.ndarray:
    """A CasADi output (a DM, columns for vectors) in the shape the compiled model returns."""
    value = np.asarray(value.full())
    if name == "link_frames":
        return value.reshape(n, 4, 4)
    if name == "potential_energy":
        return value.reshape(())
    return value[:, 0] if value.shape[1] == 1 and name != "jacobian" else value


CASES = ["mp5", pytest.param("puma560", marks=pytest.mark.slow)]
CASES.append(pytest.param("random7-drives", marks=pytest.mark.slow))


@pytest.mark.parametrize("key", CASES)
def test_the_functions_equal_the_compiled_model(key):
    fs = functions(key)
    assert sorted(fs) == sorted(CASADI_FUNCTIONS) == sorted(f.name for f in FUNCTIONS)
    n = robot(key).dof
    for k, state in enumerate(states(key)):
        for name, value in expected(key, state).items():
            got = _as_compiled(name, fs[name](*arguments(name, state)), n)
            close(got, value, f"CasADi {key} state {k}: {name} vs compiled model")


@pytest.mark.parametrize("key", ["mp5", pytest.param("random7-drives", marks=pytest.mark.slow)])
def test_casadi_s_jacobian_of_the_inverse_dynamics_is_the_compiled_derivatives(key, casadi):
    n = robot(key).dof
    q, qd, qdd = (casadi.SX.sym(a, n) for a in ("q", "qd", "qdd"))
    tau = functions(key)["inverse_dynamics"](q, qd, qdd)  # the graph, called on symbols
    jacobians = casadi.Function(
        "d", [q, qd, qdd], [casadi.jacobian(tau, q), casadi.jacobian(tau, qd)]
    )
    d = derivatives(key)
    for k, state in enumerate(states(key)):
        ours = d.inverse_dynamics_derivatives(*state)
        theirs = [m.full() for m in jacobians(*state)]
        for what, a, b in zip(("dtau_dq", "dtau_dqd"), theirs, ours, strict=True):
            close(a, b, f"CasADi {key} state {k}: {what}", DERIVATIVE_RTOL)
        # the function's own jacobian() gives the same (CasADi's layout: row i, column j)
        jac = functions(key)["inverse_dynamics"].jacobian()
        close(jac(*state, np.zeros(n))[0].full(), ours[0], f"{key}: jacobian()", DERIVATIVE_RTOL)


def test_forward_dynamics_takes_the_route_of_the_plan():
    """mp5's plan solves M qdd = tau - h, the 7-link arm's runs the articulated-body pass."""
    assert compiled("mp5").n == 5
    mp5 = casadi_source(export_model(robot("mp5"), derivatives=False))
    assert "casadi.solve(_matrix(_k_mass(q), DOF, DOF), tau - _k_bias(q, qd))" in mp5
    assert "def _k_forward(" not in mp5


@pytest.mark.slow
def test_the_seven_link_arm_runs_the_plans_forward_dynamics():
    """The plan's articulated-body pass where it has one, else M, h and a solve (with M by
    composite bodies, a general 7-link arm may take either: the plan counts)."""
    model = export_model(robot("random7-drives"), derivatives=False)
    text = casadi_source(model)
    articulated = "qdd, pivot = _k_forward(q, qd, tau)" in text
    assert articulated == (model.plan.forward is not None)
    assert articulated or "casadi.solve(" in text
    assert "casadi.sign(" in text  # Coulomb friction


def test_coulomb_friction_is_a_sign_whose_derivative_is_zero(casadi):
    r = robot("mp5-drives").resolved()
    fs = functions("mp5-drives")
    viscous = np.array([float(j.viscous) for j in r.joints])
    coulomb = np.array([float(j.coulomb) for j in r.joints])
    assert np.all(coulomb > 0) and np.all(viscous > 0)
    qd = casadi.SX.sym("qd", r.dof)
    dF = casadi.Function("dF", [qd], [casadi.jacobian(fs["friction"](qd), qd)])
    for v in (np.full(r.dof, 0.3), np.zeros(r.dof), np.full(r.dof, -2.0)):
        np.testing.assert_allclose(dF(v).full(), np.diag(viscous), rtol=1e-15, atol=0)
    np.testing.assert_allclose(
        fs["friction"](np.full(r.dof, -0.5)).full()[:, 0], -0.5 * viscous - coulomb, rtol=1e-15
    )


def test_the_written_module_imports_and_its_c_code_computes_the_same(tmp_path, monkeypatch):
    files = export_files(robot("mp5"), "casadi")
    assert sorted(files) == ["mp5.py"]
    path = write_files(files, tmp_path) / "mp5.py"
    spec = importlib.util.spec_from_file_location("_casadi_mp5", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    assert module.DOF == 5 and len(module.JOINTS) == 5
    assert module.forward_dynamics.name() == "mp5_forward_dynamics"
    q, qd, tau = states("mp5")[0]
    reference = compiled("mp5").forward_dynamics(q, qd, tau)
    close(module.forward_dynamics(q, qd, tau).full()[:, 0], reference, "module")
    # CasADi's code generation of the graph, compiled and loaded back
    gcc = shutil.which("cc") or shutil.which("gcc")
    if gcc is None:
        pytest.fail("no C compiler")
    monkeypatch.chdir(tmp_path)
    module.forward_dynamics.generate("fd.c")
    build = [gcc, "-shared", "-fPIC", "-O1", "-o", "fd.so", "fd.c", "-lm"]
    subprocess.run(build, check=True, capture_output=True)
    import casadi

    external = casadi.external("mp5_forward_dynamics", str(tmp_path / "fd.so"))
    close(external(q, qd, tau).full()[:, 0], reference, "generated C")


def test_the_cli_writes_the_module(tmp_path):
    out = tmp_path / "mp5-casadi"
    done = run_cli("export", "mp5", "--lang", "casadi", "--out", out)
    assert done.code == 0, done.err
    assert (out / "mp5.py").is_file()
    tree = ast.parse((out / "mp5.py").read_text(encoding="utf-8"))
    imports = [n for n in ast.walk(tree) if isinstance(n, ast.Import | ast.ImportFrom)]
    assert [[a.name for a in n.names] for n in imports] == [["casadi"]]  # nothing else


HIDE = """
import sys

class Hide:  # this Python without the casadi extra: no finder finds it
    def __init__(self, finder):
        self.finder = finder

    def find_spec(self, name, path=None, target=None):
        if name.partition(".")[0] == "casadi":
            return None
        return self.finder.find_spec(name, path, target)

sys.meta_path[:] = [Hide(f) if hasattr(f, "find_spec") else f for f in sys.meta_path]
"""


def test_without_casadi_the_functions_are_one_line_naming_the_install():
    code = """
    from robomodel.core.errors import Error
    from robomodel.description.robot_file import load_robot
    from robomodel.export.casadi_code import casadi_functions
    try:
        casadi_functions(load_robot("mp5"))
    except Error as exc:
        print(exc)
    """
    done = subprocess.run(
        [sys.executable, "-c", HIDE + textwrap.dedent(code)],
        capture_output=True,
        text=True,
        env=os.environ | {"PYTHONPATH": os.pathsep.join(sys.path)},
        timeout=300,
    )
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == (
        "building a model's CasADi functions needs the package 'casadi': pip install "
        "'robomodel[casadi]'"
    )
