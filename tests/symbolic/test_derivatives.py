"""The symbolic derivatives of the Newton–Euler pass (robomodel.symbolic.derivatives),
evaluated by substitution, against central differences of the numeric Newton–Euler and
Pinocchio's analytical derivatives (friction added), and the structure of forward mode."""

from __future__ import annotations

import pytest
import sympy as sp
from derivative_cases import (
    evaluate_code,
    numeric_derivatives,
    pinocchio_derivatives,
    robot,
    states,
)
from urdf_arms import relative_error

from robomodel.symbolic import derivatives
from robomodel.symbolic.derivatives import forward_mode

pytest.importorskip("pinocchio")

TOL = 1e-10  # relative to the largest entry (at least 1)


@pytest.mark.parametrize("key", ["pendulum2", "mp5", "mp5-drives"])
def test_against_differences_and_pinocchio(key):
    r = robot(key)
    ident = derivatives.inverse_dynamics_derivatives(r)
    gravity = derivatives.gravity_derivative(r)
    mass = derivatives.mass_matrix(r)
    for q, qd, qdd in states(r.dof, count=2):
        ours = evaluate_code(r, ident, q, qd, qdd)
        dg = evaluate_code(r, gravity, q, qd, qdd)["q"]
        m = evaluate_code(r, mass, q, qd, qdd)["qdd"]
        for ref in (numeric_derivatives(r, q, qd, qdd), pinocchio_derivatives(r, q, qd, qdd)):
            assert relative_error(ours["q"], ref["dtau_dq"]) < TOL
            assert relative_error(ours["qd"], ref["dtau_dqd"]) < TOL
            assert relative_error(dg, ref["dg_dq"]) < TOL
        assert relative_error(m, numeric_derivatives(r, q, qd, qdd)["M"]) < 1e-13


def test_forward_mode_names_only_what_is_not_zero():
    x, y, z = sp.symbols("x y z", real=True)
    s0, s1, s2 = sp.symbols("s0 s1 s2", real=True)
    # s0 = x², s1 = s0 + y, s2 = z s1 (z a constant of the differentiation)
    definitions = [(s0, x**2), (s1, s0 + y), (s2, z * s1)]
    out, jac = forward_mode(definitions, [s2, s0], [x, y], prefix="_t")
    names = [str(s) for s, _ in out]
    # ds0/dx = 2x is named; ds1/dx is that name, ds1/dy = 1: nothing new; ds2 = z·...
    assert names == ["s0", "_t0", "s1", "s2", "_t1"]
    values = dict(out)
    assert values[sp.Symbol("_t0", real=True)] == 2 * x
    assert jac[1] == [sp.Symbol("_t0", real=True), 0]  # ∂s0/∂y is structurally zero
    full = sp.Matrix([e.subs(values).subs(values) for e in jac[0]])
    assert sp.simplify(full - sp.Matrix([2 * x * z, z])) == sp.zeros(2, 1)


def test_the_chain_structure_keeps_derivatives_small():
    """A link's quantities depend only on the joints before it: the derivative code of a
    5-axis arm holds about half of the 1 + 2n copies of the pass a dense forward mode would
    make (one per input), not all of them."""
    r = robot("mp5")
    code = derivatives.inverse_dynamics_derivatives(r)
    from robomodel.symbolic import newton_euler

    pass_size = len(newton_euler.inverse_dynamics(r).definitions)
    assert len(code.definitions) < (1 + r.dof) * pass_size


def test_coulomb_friction_has_derivative_zero():
    r = robot("mp5-drives")
    code = derivatives.inverse_dynamics_derivatives(r)
    flat = [e for row in code.jacobians["qd"] for e in row]
    assert not any(sp.sympify(e).has(sp.DiracDelta) for e in flat)
    assert not any(v.has(sp.DiracDelta) for _, v in code.definitions)


def test_wrt_is_checked():
    with pytest.raises(ValueError, match="wrt: 'tau'"):
        derivatives.rnea_derivatives(robot("pendulum2"), ("q", "tau"))
