"""The generated C: expression printing, the integrator's coefficients taken from scipy, and
the kernels' shape."""

from __future__ import annotations

import re

import numpy as np
import pytest
import sympy as sp
from repo_paths import EXAMPLES
from scipy.integrate._ivp import dop853_coefficients as dop

from robomodel.compiled import kernel_cache as build
from robomodel.compiled.codegen import (
    c_expression,
    kernel_source,
    module_parts,
    module_source,
    runtime_source,
)
from robomodel.compiled.runtime import bind
from robomodel.description.robot_file import load_robot
from robomodel.symbolic.lagrange import SymbolicModel

x, y = sp.symbols("x y", real=True)


def _value(expr: sp.Expr) -> float:
    text = c_expression(expr)
    assert "pow(" not in text, text
    return eval(text, {"x": 1.7, "y": -0.3})


def test_integer_powers_are_products():
    for expr in (x**2, x**-3, (x + y) ** 2, x**8 * y):
        assert np.isclose(_value(expr), float(expr.subs({x: 1.7, y: -0.3})), rtol=1e-15)
    assert "sqrt" in c_expression(sp.sqrt(x))
    assert c_expression(sp.cos(x), {x: "q[0]"}) == "cos(q[0])"


def test_rationals_keep_full_precision():
    value = eval(c_expression(sp.Rational(1, 3)).replace("L", ""))  # "1.0/3.0"
    assert value == 1 / 3


def _array(source: str, name: str) -> np.ndarray:
    m = re.search(rf"static const double {name}\[[^=]*= \{{(.*?)\}};", source, re.S)
    assert m, name
    return np.array([float(v) for v in re.findall(r"[-+0-9.e]+", m.group(1))])


def test_dop853_coefficients_are_scipys_exactly():
    # Their one home is csrc/dop853_coefficients.h; scipy's (private) module is the oracle.
    source = runtime_source("_robomodel_runtime_probe")
    references = {"DOP_A": dop.A, "DOP_B": dop.B, "DOP_C": dop.C}
    references |= {"DOP_E3": dop.E3, "DOP_E5": dop.E5, "DOP_D": dop.D}
    for name, ref in references.items():
        assert np.array_equal(_array(source, name), np.asarray(ref, dtype=float).ravel()), name
    assert f"#define N_STAGES {dop.N_STAGES}\n" in source
    assert f"#define N_STAGES_EXTENDED {dop.N_STAGES_EXTENDED}\n" in source
    assert not re.search(r"@[A-Z_]+@", source)  # every marker filled in
    assert "PyInit__robomodel_runtime_probe" in source


def test_a_robots_module_holds_its_kernels_and_their_table_only(mp5_symbolic):
    source = module_source(mp5_symbolic, "_robomodel_probe")
    assert not re.search(r"@[A-Z_]+@", source)
    assert "PyInit__robomodel_probe" in source
    assert "static const robomodel_kernels TABLE" in source
    # the runtime's parts are not pasted into a robot's module
    for runtime_part in ("integrate_run", "DOP_A", "py_integrate", "numpy/arrayobject.h"):
        assert runtime_part not in source


def test_kernels_of_mp5_are_small_and_read_only_the_joint_arrays(mp5_symbolic):
    code = kernel_source(mp5_symbolic)
    for name in ("k_mass", "k_coriolis", "k_gravity", "k_bias", "k_tool", "k_jacobian",
                 "k_frames", "k_potential"):  # fmt: skip
        assert f"void {name}(" in code
    assert "pow(" not in code
    assert not re.search(r"\bq[1-9]\b|\bqd[1-9]\b", code)  # symbols became q[i], qd[i]
    assert code.count(";") < 400  # the canonical form folds mp5 to a few hundred statements


def test_long_kernels_are_two_parts_that_build_the_same_module(tmp_path, mp5_symbolic):
    # PUMA 560's kernels (~100 KiB) are laid out for two compiles at once; a compile of the
    # whole source and the two parts linked give the same numbers, bit for bit.
    if build.compiler() is None:
        pytest.skip("no C compiler")
    model = SymbolicModel(load_robot(EXAMPLES / "puma560.toml"))
    source = module_source(model, "_robomodel_parts")
    assert module_parts(source) == 2 and module_parts(module_source(mp5_symbolic, "_x")) == 1
    first = source[source.index("#if IN_PART(1)\n") : source.index("#if IN_PART(2)\n")]
    second = source[source.index("#if IN_PART(2)\n") : source.index("#if IN_PART(1) /*")]
    defined = [re.findall(r"^ROBOMODEL_KERNEL \w+ (k_\w+)\(", p, re.M) for p in (first, second)]
    for part, names in zip((first, second), defined, strict=True):  # callers with callees
        called = set(re.findall(r"\b(k_\w+)\(", part)) - set(names)
        assert not called & set(defined[0] + defined[1]), called
    assert 0.7 < len(first) / len(second) < 1.4  # about equal halves
    renamed = source.replace("_robomodel_parts", "_robomodel_whole")
    whole = bind(build.build_module("_robomodel_whole", renamed, tmp_path / "a"))
    parts = bind(build.build_module("_robomodel_parts", source, tmp_path / "b", parts=2))
    q, qd, tau = np.random.default_rng(3).normal(size=(3, 9, 6))
    for name, args in (
        ("forward_dynamics", (q, qd, tau)),
        ("mass_matrix", (q,)),
        ("bias", (q, qd)),
    ):
        assert np.array_equal(getattr(parts, name)(*args), getattr(whole, name)(*args)), name
