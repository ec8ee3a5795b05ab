"""Constants folded from a robot's numbers near the magnitude rule's ends (issue 25.1): the C
holds the correctly rounded double of each exact constant, or the build is refused in one
line; a numerator of 10³⁶¹ over 10¹⁸⁰ used to print as ``1000…0.0/1000…0.0``, inf in C,
and M came out inf with exit status 0."""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp

from robomodel.compiled.codegen import c_expression
from robomodel.compiled.model import compile_model
from robomodel.core.precision import TOO_LARGE, PrecisionError
from robomodel.description.robot_file import load_robot

x = sp.Symbol("x", real=True)

ROBOT = """
name = "extreme3"
gravity = [0.0, 0.0, -1.0]
[parameters]
a1 = 1e60
a2 = 1e-60
m1 = 1e-60
m2 = 1.0
m3 = 1e60
c = 1e-60
J = 1e60
[[links]]
name = "l1"
joint = "q1"
transform = "Rz(q1) Tx(a1)"
mass = "m1"
com = ["c", 0.0, 0.0]
inertia = ["J", "J", "J", 0.0, 0.0, 0.0]
[[links]]
name = "l2"
joint = "q2"
transform = "Ry(q2) Tx(a2)"
mass = "m2"
com = ["c", 0.0, 0.0]
inertia = ["J", "J", "J", 0.0, 0.0, 0.0]
[[links]]
name = "l3"
joint = "q3"
transform = "Tx(q3)"
mass = "m3"
com = ["c", "c", 0.0]
inertia = ["J", "J", "J", 0.0, 0.0, 0.0]
"""


def test_a_rational_of_huge_integers_prints_as_its_quotient():
    text = c_expression(sp.Rational(10**361 + 1, 10**180) * x, {x: "q[0]"})
    assert "1e+181" in text and len(text) < 40, text
    assert c_expression(sp.Rational(1, 3)) == "1.0/3.0"  # small ones as before


def test_a_constant_beyond_double_precision_is_refused_in_one_line():
    with pytest.raises(PrecisionError, match=TOO_LARGE) as caught:
        c_expression(sp.Integer(10**400) * x, {x: "q[0]"})
    assert "\n" not in str(caught.value) and "1e400" in str(caught.value)


def test_folded_kernels_of_extreme_numbers_match_the_run_time_parameters(tmp_path):
    path = tmp_path / "extreme3.toml"
    path.write_text(ROBOT)
    robot = load_robot(path)
    folded = compile_model(robot, progress=False)
    names = ["a1", "a2", "m1", "m2", "m3", "c", "J"]
    general = compile_model(robot, parameters=names, progress=False)
    q = np.array([1e-60, 1e60, 0.0])
    m_folded, m_general = folded.mass_matrix(q), general.mass_matrix(q)
    assert np.all(np.isfinite(m_folded)), m_folded
    assert m_general[0, 0] == pytest.approx(1e180, rel=1e-12)  # m3 a1²
    np.testing.assert_allclose(m_folded, m_general, rtol=1e-12, atol=0)
