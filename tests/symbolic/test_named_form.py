"""The readable model of a general arm: named intermediates evaluate to the right M, g and
gripper point, the printers and JSON carry them, and nothing grows without bound."""

from __future__ import annotations

import json
import time

import numpy as np
import pytest
import sympy as sp
from robots import random_robot

from robomodel.numeric.newton_euler_numeric import Chain
from robomodel.symbolic.lagrange import SymbolicModel
from robomodel.symbolic.named_form import named_form
from robomodel.symbolic.printing import render


def _evaluate(definitions, outputs, q_symbols, q):
    """Every output at q, evaluating the definitions in order (as a person or code would)."""
    values = dict(zip(q_symbols, q, strict=True))
    for name, expr in definitions:
        values[name] = float(sp.sympify(expr).xreplace(values))
    return {label: float(sp.sympify(e).xreplace(values)) for label, e in outputs}


@pytest.mark.parametrize("key", [(3, 3), (22, 5)], ids=str)
def test_named_entries_are_the_model(key):
    robot = random_robot(*key, digits=None)  # arbitrary decimal angles: the general form
    model = SymbolicModel(robot)
    assert model.simplify == "none"
    form = named_form(model)
    chain = Chain.from_robot(robot)
    rng = np.random.default_rng(1)
    for _ in range(2):
        q = rng.uniform(-2, 2, robot.dof)
        got = _evaluate(form.definitions, form.outputs, model.q, q)
        m, g = chain.mass_matrix(q), chain.bias(q, np.zeros(robot.dof))
        for j in range(robot.dof):
            for k in range(j, robot.dof):
                assert got.get(f"M_{j + 1}{k + 1}", 0.0) == pytest.approx(m[j, k], abs=1e-10)
            assert got[f"g_{j + 1}"] == pytest.approx(g[j], abs=1e-9)
        tool = chain.frames(q)[-1] @ np.array([*map(float, robot.tool), 1.0])
        assert [got["x"], got["y"], got["z"]] == pytest.approx(tool[:3], abs=1e-12)
    # names are x1, x2, ... in evaluation order, each using only q and earlier names
    seen = set(model.q)
    for i, (name, expr) in enumerate(form.definitions, start=1):
        assert str(name) == f"x{i}" and sp.sympify(expr).free_symbols <= seen
        seen.add(name)
    assert set(form.sizes) == {label for label, _ in form.outputs}
    assert min(form.sizes.values()) >= 0 and max(form.sizes.values()) > 10  # constants take 0


def test_printers_and_json_carry_the_named_form():
    robot = random_robot(3, 3, digits=None)
    model = SymbolicModel(robot)
    text = render(model, "text")
    assert "# Named intermediate results" in text and "x1 = " in text
    assert "# Operations per entry" in text
    latex = render(model, "latex")
    assert "\\section*{Named intermediate results" in latex and "x_{1}" in latex
    data = json.loads(render(model, "json"))
    assert data["form"].startswith("named intermediates")
    q = np.array([0.3, -0.2, 0.5])
    names = {n: sp.Symbol(n, real=True) for n, _ in data["definitions"]}
    local = {str(s): s for s in model.q} | names
    defs = [(names[n], sp.sympify(e, locals=local)) for n, e in data["definitions"]]
    outs = [(k, sp.sympify(v, locals=local)) for k, v in data["outputs"].items()]
    got = _evaluate(defs, outs, model.q, q)
    assert got["M_11"] == pytest.approx(Chain.from_robot(robot).mass_matrix(q)[0, 0], abs=1e-10)


def test_a_seven_link_arm_with_arbitrary_angles_derives_in_seconds():
    robot = random_robot(22, 7, digits=None)
    start = time.perf_counter()
    text = render(SymbolicModel(robot), "text")
    # A bound, not a benchmark: the canonical form took over 300 s here; the named form a few.
    assert time.perf_counter() - start < 60
    assert len(text) < 2_000_000
