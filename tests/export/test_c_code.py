"""The standalone C export: compiled with -Werror -pedantic, it computes what robomodel's
compiled model and Pinocchio compute, allocates nothing, keeps no state and does no I/O."""

from __future__ import annotations

import os
import shutil
import subprocess

import numpy as np
import pytest
from c_library import STRICT, CLibrary, compiler, write_files
from export_cases import (
    ROBOTS,
    arguments,
    compare,
    compare_derivatives,
    exported,
    massless_turntable,
    states,
)

from robomodel.description.robot_file import parse_robot
from robomodel.export.c_code import c_files
from robomodel.export.interface import DERIVATIVES, FUNCTIONS, export_model


@pytest.fixture(scope="module")
def libraries(tmp_path_factory):
    built = {}

    def get(key):
        if key not in built:
            model = exported(key)
            folder = write_files(c_files(model), tmp_path_factory.mktemp(model.name))
            built[key] = CLibrary(model, folder)
        return built[key]

    return get


@pytest.mark.parametrize("key", ROBOTS)
def test_exported_c_agrees_with_the_compiled_model_and_pinocchio(key, libraries):
    lib = libraries(key)
    results = []
    for state in states(key):
        got = {}
        for f in FUNCTIONS:
            out = lib(f.name, *arguments(f.name, state))
            if f.name == "forward_dynamics":
                out, status = out
                assert status == 0
            got[f.name] = out
        results.append(got)
    compare(key, results, "C")


@pytest.mark.parametrize(
    "key", [k if k.startswith("mp5") else pytest.param(k, marks=pytest.mark.slow) for k in ROBOTS]
)
def test_exported_c_derivatives_agree_with_the_compiled_derivatives(key, libraries):
    lib = libraries(key)
    results = []
    for q, qd, x in states(key):
        inverse, status = lib.derivatives("inverse_dynamics_derivatives", q, qd, x)
        forward, status = lib.derivatives("forward_dynamics_derivatives", q, qd, x)
        assert status == 0
        results.append(
            {"inverse_dynamics_derivatives": inverse, "forward_dynamics_derivatives": forward}
        )
    compare_derivatives(key, results, "C")


def test_the_derivatives_are_left_out_where_not_asked_for():
    files = c_files(export_model(parse_robot(UNUSUAL["one_skew"]), derivatives=False))
    assert "derivatives" not in files["one_skew.h"]
    assert "k_id_derivatives" not in files["one_skew.c"]


def test_the_example_and_the_makefile_build_without_warnings_and_pass(tmp_path):
    folder = write_files(c_files(exported("panda")), tmp_path)
    flags = "CFLAGS=" + " ".join(STRICT)
    make = subprocess.run(["make", flags], cwd=folder, capture_output=True, text=True)
    assert make.returncode == 0, make.stdout + make.stderr
    assert (folder / "libpanda.a").exists()
    run = subprocess.run(["./example"], cwd=folder, capture_output=True, text=True)
    assert run.returncode == 0, run.stdout
    assert "forward(inverse(qdd)) - qdd" in run.stdout


def _tool(name: str) -> str:
    """A compiler the issue names: missing, the test skips, and fails under CI=true (make
    setup installs it)."""
    path = shutil.which(name)
    if path is None:
        message = f"{name} is not installed (make setup installs it as root)"
        if os.environ.get("CI", "").lower() == "true":
            pytest.fail(message)
        pytest.skip(message)
    return path


@pytest.mark.parametrize("cc", ["gcc", "clang"])
@pytest.mark.parametrize("key", ["panda", "mp5-drives"])
def test_gcc_and_clang_compile_the_code_without_a_warning(key, cc, tmp_path):
    model = exported(key)
    folder = write_files(c_files(model), tmp_path)
    command = [
        _tool(cc),
        *STRICT,
        "-c",
        "-o",
        str(tmp_path / "m.o"),
        str(folder / f"{model.name}.c"),
    ]
    run = subprocess.run(command, capture_output=True, text=True)
    assert run.returncode == 0 and not run.stderr, run.stderr


def test_the_header_is_usable_from_cpp(tmp_path):
    model = exported("mp5")
    folder = write_files(c_files(model), tmp_path)
    (folder / "use.cpp").write_text(
        '#include "mp5.h"\nint main() { double q[MP5_DOF] = {0}, M[25];'
        " mp5_mass_matrix(q, M); return M[0] > 0 ? 0 : 1; }\n"
    )
    command = [_tool("g++"), "-std=c++11", "-Wall", "-Wextra", "-Werror", "-pedantic", "-c",
               "-o", str(tmp_path / "use.o"), str(folder / "use.cpp")]  # fmt: skip
    run = subprocess.run(command, capture_output=True, text=True)
    assert run.returncode == 0 and not run.stderr, run.stderr


@pytest.mark.parametrize("key", ["mp5", "panda"])
def test_the_code_has_no_globals_no_allocation_and_no_io(key, tmp_path):
    """What an object file defines and needs: the public functions and static kernels (text),
    no data of its own (globals, static locals), and nothing from outside but libm."""
    model = exported(key)
    folder = write_files(c_files(model), tmp_path)
    obj = folder / "model.o"
    build = [compiler(), *STRICT, "-c", "-o", str(obj), str(folder / f"{model.name}.c")]
    subprocess.run(build, check=True)
    symbols = subprocess.run(["nm", str(obj)], capture_output=True, text=True, check=True)
    kinds: dict[str, set[str]] = {}
    for line in symbols.stdout.splitlines():
        kind, name = line.split()[-2:]
        kinds.setdefault(kind, set()).add(name)
    public = {f"{model.name}_{f.name}" for f in (*FUNCTIONS, *DERIVATIVES)}
    public.add(f"{model.name}_computed_torque")
    assert kinds.get("T", set()) == public
    data = {k: v for k, v in kinds.items() if k.upper() in "BDCGSV"}
    assert not data, f"data in the object file: {data}"
    libm = {"cos", "sin", "sincos", "sqrt", "fabs", "tan", "atan2", "exp", "log", "pow"}
    assert kinds.get("U", set()) <= libm, kinds.get("U")


def test_the_header_states_units_and_shapes_of_every_function():
    header = c_files(exported("puma560"))["puma560.h"]
    assert "#define PUMA560_DOF 6" in header
    for f in (*FUNCTIONS, *DERIVATIVES):
        assert f"puma560_{f.name}(" in header
    assert "int puma560_forward_dynamics_derivatives(const double q[]" in header
    assert "N·m/rad" in header and "row-major" in header
    assert "kg·m²" in header and "N·m" in header and "rad/s²" in header
    assert "6 x 6" in header and "6 x 6." in header and "4 x 4" in header
    assert 'extern "C"' in header


def test_forward_dynamics_reports_a_mass_matrix_that_is_not_positive_definite(tmp_path):
    # A massless turntable carrying a point mass on joint 2's arm: at q2 = 0 the mass sits
    # on joint 1's axis, so M is singular there (and only there).
    robot = massless_turntable()
    model = export_model(robot)
    assert model.name == "massless_turntable"
    lib = CLibrary(model, write_files(c_files(model), tmp_path))
    zero = np.zeros(2)
    _, status = lib("forward_dynamics", zero, zero, zero)
    assert status == 1
    _, status = lib.derivatives("forward_dynamics_derivatives", zero, zero, zero)
    assert status == 1
    qdd, status = lib("forward_dynamics", np.array([0.0, 0.4]), zero, np.array([0.0, 1.0]))
    assert status == 0
    assert np.all(np.isfinite(qdd))
    good = (np.array([0.0, 0.4]), zero, np.array([0.0, 1.0]))
    (_, _, minv), status = lib.derivatives("forward_dynamics_derivatives", *good)
    assert status == 0
    np.testing.assert_allclose(minv @ lib("mass_matrix", good[0]), np.eye(2), atol=1e-12)


def test_one_state_after_another_gives_the_same_numbers(libraries):
    """Reentrant: the functions keep nothing between calls."""
    lib = libraries("mp5")
    first, second = states("mp5", 2)
    a = lib("inverse_dynamics", *first)
    lib("inverse_dynamics", *second)
    np.testing.assert_array_equal(lib("inverse_dynamics", *first), a)


UNUSUAL = {
    # one joint about a skew axis: the general form, M from one Newton–Euler column
    "one_skew": {"name": "one skew", "gravity": [0, 0, -9.81], "links": [
        {"joint": "q1", "transform": "Tz(0.1) Ru(q1) Tx(0.3)", "axis": [0.2, 0.3, 0.93],
         "mass": 2, "com": [0.1, 0, 0], "inertia": [0.01, 0.02, 0.03, 0, 0, 0]}]},
    # a prismatic joint and a revolute one, no gravity: g and P are constants
    "no_gravity": {"name": "no gravity", "gravity": [0, 0, 0], "links": [
        {"joint": "q1", "transform": "Tx(q1)", "mass": 3, "com": [0, 0, 0],
         "inertia": [0.01, 0.01, 0.01, 0, 0, 0]},
        {"joint": "q2", "transform": "Rz(q2) Tx(0.4)", "mass": 1, "com": [0.2, 0, 0],
         "inertia": [0.001, 0.02, 0.02, 0, 0, 0]}]},
}  # fmt: skip


@pytest.mark.parametrize("key", sorted(UNUSUAL))
def test_unusual_robots_build_strictly_and_agree_with_the_compiled_model(key, tmp_path):
    from robomodel.compiled.model import compile_model

    robot = parse_robot(UNUSUAL[key])
    model = export_model(robot)
    lib = CLibrary(model, write_files(c_files(model), tmp_path))
    compiled = compile_model(robot)
    rng = np.random.default_rng(5)
    for q, qd, qdd in rng.uniform(-2, 2, (3, 3, model.n)):
        tau = compiled.inverse_dynamics(q, qd, qdd)
        np.testing.assert_allclose(lib("inverse_dynamics", q, qd, qdd), tau, rtol=1e-12)
        np.testing.assert_allclose(lib("forward_dynamics", q, qd, tau)[0], qdd, rtol=1e-9)
        np.testing.assert_allclose(lib("mass_matrix", q), compiled.mass_matrix(q), rtol=1e-12)
