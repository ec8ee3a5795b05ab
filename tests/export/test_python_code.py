"""The standalone Python export: a module that needs only numpy computes what robomodel's
compiled model and Pinocchio compute, on one state or a batch, and refuses wrong shapes."""

from __future__ import annotations

import ast
import importlib.util
import itertools
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest
from c_library import write_files
from export_cases import (
    ROBOTS,
    arguments,
    compare,
    compare_derivatives,
    exported,
    massless_turntable,
    states,
)

from robomodel.compiled.kernel_plan import plan_kernels
from robomodel.export.interface import DERIVATIVES, FUNCTIONS, ExportModel, export_model
from robomodel.export.python_code import python_files

_names = itertools.count()


def load(model: ExportModel, folder):
    """Write ``NAME.py`` into ``folder`` and import it by its path, under a new name."""
    files = python_files(model)
    assert sorted(files) == [f"{model.name}.py"]
    path = write_files(files, folder) / f"{model.name}.py"
    spec = importlib.util.spec_from_file_location(f"_exported_{next(_names)}", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def modules(tmp_path_factory):
    loaded = {}

    def get(key):
        if key not in loaded:
            model = exported(key)
            loaded[key] = load(model, tmp_path_factory.mktemp(model.name))
        return loaded[key]

    return get


@pytest.mark.parametrize("key", ROBOTS)
def test_exported_python_agrees_with_the_compiled_model_and_pinocchio(key, modules):
    module = modules(key)
    model = exported(key)
    assert model.n == module.DOF
    assert tuple(j.label for j in model.joints) == module.JOINTS
    results = []
    for state in states(key):
        results.append(
            {f.name: getattr(module, f.name)(*arguments(f.name, state)) for f in FUNCTIONS}
        )
    assert isinstance(results[0]["potential_energy"], float)
    compare(key, results, "Python")


@pytest.mark.parametrize("key", ROBOTS)
def test_a_batch_gives_each_state_what_it_gives_alone(key, modules):
    module = modules(key)
    n = exported(key).n
    count = 6
    rows = states(key, count, seed=5)
    for f in FUNCTIONS:
        batch = [np.stack(a) for a in zip(*(arguments(f.name, s) for s in rows), strict=True)]
        got = getattr(module, f.name)(*batch)
        single = [np.asarray(getattr(module, f.name)(*arguments(f.name, s))) for s in rows]
        shape = (
            ()
            if f.name == "potential_energy"
            else tuple(n if d == "n" else int(d) for d in f.shape)
        )
        assert got.shape == (count, *shape), f.name
        for k, one in enumerate(single):
            assert one.shape == shape, f.name
            scale = max(1.0, float(np.max(np.abs(one))))
            err = float(np.max(np.abs(got[k] - one), initial=0.0))
            assert err <= 1e-14 * scale, f"{key} {f.name} state {k}: {err:.3g} (scale {scale:.3g})"


@pytest.mark.parametrize(
    "key", [k if k.startswith("mp5") else pytest.param(k, marks=pytest.mark.slow) for k in ROBOTS]
)
def test_exported_python_derivatives_agree_with_the_compiled_derivatives(key, modules):
    module = modules(key)
    results = []
    for state in states(key):
        results.append({d.name: getattr(module, d.name)(*state) for d in DERIVATIVES})
    compare_derivatives(key, results, "Python")
    # a batch gives each state what it gives alone
    batch = [np.stack(a) for a in zip(*states(key), strict=True)]
    for d in DERIVATIVES:
        together = getattr(module, d.name)(*batch)
        for k, state in enumerate(states(key)):
            for a, b in zip(together, getattr(module, d.name)(*state), strict=True):
                np.testing.assert_allclose(a[k], b, rtol=1e-14, atol=1e-14 * np.max(np.abs(b)))


def test_the_module_imports_numpy_alone(modules, tmp_path):
    module = modules("panda")
    tree = ast.parse(Path(module.__file__).read_text(encoding="utf-8"))
    imports = [n for n in ast.walk(tree) if isinstance(n, ast.Import | ast.ImportFrom)]
    assert [(type(n).__name__, [a.name for a in n.names]) for n in imports] == [
        ("Import", ["numpy"])
    ]
    # ... and run alone (-I: no PYTHONPATH, no user site), robomodel and sympy stay unloaded.
    code = (
        "import importlib.util, sys\n"
        "spec = importlib.util.spec_from_file_location('panda', sys.argv[1])\n"
        "m = importlib.util.module_from_spec(spec)\n"
        "spec.loader.exec_module(m)\n"
        "print(m.forward_dynamics([0.1] * m.DOF, [0.0] * m.DOF, [0.0] * m.DOF)[0])\n"
        "print(sorted(k for k in sys.modules if k.split('.')[0] in ('robomodel', 'sympy')))\n"
    )
    run = subprocess.run(
        [sys.executable, "-I", "-c", code, module.__file__],
        cwd=tmp_path,
        capture_output=True,
        text=True,
    )
    assert run.returncode == 0, run.stderr
    first, loaded = run.stdout.splitlines()
    assert np.isfinite(float(first))
    assert loaded == "[]"


def test_wrong_shapes_raise_value_errors_that_name_the_argument(modules):
    module = modules("mp5")
    q = np.zeros(5)
    with pytest.raises(ValueError, match=r"^q: expected shape \(5,\) or \(N, 5\), got \(4,\)$"):
        module.mass_matrix(np.zeros(4))
    with pytest.raises(ValueError, match=r"^q: expected shape .*got \(2, 3, 5\)$"):
        module.tool_point(np.zeros((2, 3, 5)))
    with pytest.raises(ValueError, match=r"^q: expected shape .*got \(\)$"):
        module.potential_energy(0.0)
    with pytest.raises(ValueError, match=r"^tau: expected shape \(5,\) or \(N, 5\), got \(5, 4\)$"):
        module.forward_dynamics(q, q, np.zeros((5, 4)))
    with pytest.raises(ValueError, match=r"^qd: expected shape \(5,\), like q, got \(3, 5\)$"):
        module.bias(q, np.zeros((3, 5)))
    with pytest.raises(ValueError, match=r"^qdd: expected shape \(2, 5\), like q, got \(3, 5\)$"):
        module.inverse_dynamics(np.zeros((2, 5)), np.zeros((2, 5)), np.zeros((3, 5)))


def turntable() -> ExportModel:
    """A massless turntable carrying a point mass on joint 2's arm: at q2 = 0 the mass sits
    on joint 1's axis, so M is singular there (and only there)."""
    robot = massless_turntable()
    return export_model(robot)


@pytest.mark.parametrize("route", ["cholesky", "articulated-body"])
def test_forward_dynamics_is_nan_where_the_mass_matrix_is_singular(route, tmp_path):
    model = turntable()
    if route == "articulated-body":
        # the same robot with the pivot test of the articulated-body kernel in place of Cholesky
        plan = plan_kernels(model.symbolic, recursive=True, tool_frame=True)
        model = ExportModel(
            model.name, model.robot, plan, model.symbolic, model.joints, model.derivatives
        )
    assert (model.plan.forward is not None) == (route == "articulated-body")
    module = load(model, tmp_path)
    zero = np.zeros(2)
    good = (np.array([0.0, 0.4]), zero, np.array([0.0, 1.0]))
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # NaN as documented, not a division warning
        singular = module.forward_dynamics(zero, zero, zero)
        qdd = module.forward_dynamics(*good)
        batch = module.forward_dynamics(*(np.stack([zero, a]) for a in good))
    assert np.all(np.isnan(singular))
    M = module.mass_matrix(good[0])
    assert np.linalg.eigvalsh(M)[0] > 0.01
    expected = np.linalg.solve(M, good[2] - module.bias(good[0], good[1]))
    np.testing.assert_allclose(qdd, expected, rtol=1e-12, atol=1e-12)
    assert np.all(np.isnan(batch[0]))
    np.testing.assert_array_equal(batch[1], qdd)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        derivatives = module.forward_dynamics_derivatives(*(np.stack([zero, a]) for a in good))
    for matrix in derivatives:  # NaN at the singular state, numbers at the other
        assert matrix.shape == (2, 2, 2)
        assert np.all(np.isnan(matrix[0])) and np.all(np.isfinite(matrix[1]))
    np.testing.assert_allclose(derivatives[2][1] @ M, np.eye(2), atol=1e-12)


def test_the_head_documents_every_function_with_units_and_shapes(modules):
    module = modules("puma560")
    doc = module.__doc__
    assert doc.startswith("puma560: 6 joints, generated by robomodel")
    for f in FUNCTIONS:
        assert f"  {f.name}({', '.join(f.inputs)}) -> {f.output}:" in doc
        assert getattr(module, f.name).__doc__.startswith(f.summary[:40])
    assert "kg·m²" in doc and "N·m" in doc and "rad/s²" in doc
    assert "(6, 6), (N, 6, 6) for a batch" in doc and "(N, 6, 4, 4)" in doc
    assert "import puma560" in doc
