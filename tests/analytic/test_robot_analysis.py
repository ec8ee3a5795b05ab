"""The method of polynomial transformations on robots: groups, applicability, frequencies
and q(t) against integration and against independently derived equations."""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp

from robomodel.analytic.normal_form import normal_form
from robomodel.analytic.robot_analysis import (
    analyse,
    coupled_groups,
    force_expressions,
    robot_system,
)
from robomodel.analytic.system import System
from robomodel.compiled.model import compile_model
from robomodel.description.robot_file import catalog_path, load_robot
from robomodel.paper.printed import PAPER_FORCES
from robomodel.symbolic.lagrange import SymbolicModel

G = 9.81


@pytest.fixture(scope="module")
def mp5():
    return load_robot("mp5")


@pytest.fixture(scope="module")
def paper_case(mp5):
    return analyse(mp5, forces=list(PAPER_FORCES), order=5, t_end=2.0, samples=201)


def test_groups_of_the_catalog_robots(mp5):
    assert coupled_groups(SymbolicModel(mp5)) == [[0, 1, 3], [2], [4]]
    assert coupled_groups(SymbolicModel(load_robot("pendulum2"))) == [[0, 1]]


def test_first_order_system_is_the_compiled_forward_dynamics(mp5):
    model = SymbolicModel(mp5)
    compiled = compile_model(mp5)
    Q = force_expressions(model, [1.0, 2.0, 700.0, 3.0, 0.1], kp=[50, 40, 900, 30, 5],
                          kd=[1, 2, 3, 4, 5], reference=[0.1, 0.2, 0.3, 0.4, 0.5])  # fmt: skip
    rs = robot_system(model, range(5), Q)
    rng = np.random.default_rng(3)
    for _ in range(5):
        q, qd = rng.uniform(-1, 1, 5), rng.uniform(-1, 1, 5)
        forces = [float(e.subs(dict(zip(model.q + model.qd, np.r_[q, qd], strict=True))))
                  for e in Q]  # fmt: skip
        expected = compiled.forward_dynamics(q, qd, np.array(forces))
        got = np.array(rs.system.rhs(list(np.r_[q, qd])), dtype=float)
        assert np.allclose(got[:5], qd, atol=0)
        assert np.allclose(got[5:], expected, rtol=1e-11, atol=1e-11)


def test_paper_case_the_method_does_not_apply_and_says_why(paper_case):
    coupled, q3, q5 = paper_case.groups
    assert coupled.names == ("q1", "q2", "q4") and not coupled.applicable
    assert "no equilibrium" in coupled.reason and "q1: g − Q = -6000" in coupled.reason
    assert not q3.applicable and "q3: g − Q = -13.3" in q3.reason
    assert not paper_case.applicable
    assert "Eq(q3, 0.095*t**2)" in paper_case.reductions
    assert "Eq(q5, 0.05*t**2)" in paper_case.reductions


def test_paper_case_taylor_series_and_its_radius(paper_case):
    coupled, q3, _ = paper_case.groups
    radius = coupled.taylor.radius()["overall"]
    assert 0.02 < radius < 0.2  # s: Q1 = 6000 N·m makes the motion fast
    valid = coupled.comparison["valid_until_1e-6"]
    assert 0.3 * radius < valid["t_valid"] < 2 * radius
    assert valid["max_error_within"] <= 1e-6
    # q3's equation decouples with constant acceleration: its series is the closed form.
    assert q3.taylor.radius()["overall"] == float("inf")
    assert q3.comparison["valid_until_1e-6"]["whole_span"]


def test_free_robot_has_a_nilpotent_linear_part(mp5):
    a = analyse(mp5, order=3, t_end=0.5, samples=11)
    coupled = a.groups[0]
    assert not coupled.applicable and "nilpotent" in coupled.reason


def test_double_pendulum_linear_frequencies_and_error_falling_with_order():
    robot = load_robot("pendulum2")
    errors = []
    for order in (3, 5, 7):
        a = analyse(robot, q0=[0.2, 0.1], order=order, t_end=5.0, samples=501)
        (g,) = a.groups
        assert g.applicable
        errors.append(max(g.comparison["max_abs_error"][:2]))
    exact = sorted(np.sqrt((2 + s * np.sqrt(2)) * G) for s in (-1, 1))
    assert np.allclose(g.linear_frequencies, exact, rtol=1e-10)
    # Measured 1.5e-4, 4.3e-6, 1.5e-7 rad over 10 s; here over 5 s.
    assert errors[0] > 10 * errors[1] > 100 * errors[2]
    assert errors[2] < 1e-6


def test_double_pendulum_from_the_robot_file_equals_the_textbook_equations():
    """The normal form of the robot-derived model against one of equations written by hand
    (absolute angles, point masses m = 1 kg, l = 1 m) — independent derivations."""
    a1, a2, w1, w2 = sp.symbols("a1 a2 w1 w2")
    d = a1 - a2
    M = sp.Matrix([[2, sp.cos(d)], [sp.cos(d), 1]])
    rhs = sp.Matrix([-sp.sin(d) * w2**2 - 2 * G * sp.sin(a1),
                     sp.sin(d) * w1**2 - G * sp.sin(a2)])  # fmt: skip
    acc = M.LUsolve(rhs)
    textbook = System.from_sympy([a1, a2, w1, w2], [w1, w2, acc[0], acc[1]])
    nf_hand = normal_form(textbook, order=5)
    robot = load_robot("pendulum2")
    model = SymbolicModel(robot)
    rs = robot_system(model, [0, 1], force_expressions(model))
    nf_robot = normal_form(rs.system, order=5)
    # Relative angle q2 = a2 - a1: same motion, so the same frequencies for the same start.
    sol_hand = nf_hand.solve([0.2, 0.3, 0.0, 0.0])
    sol_robot = nf_robot.solve([0.2, 0.1, 0.0, 0.0])
    assert np.allclose(sol_hand.frequencies, sol_robot.frequencies, rtol=1e-10)
    t = np.linspace(0, 5, 51)
    x_hand, x_robot = sol_hand(t), sol_robot(t)
    assert np.allclose(x_robot[:, 0], x_hand[:, 0], atol=1e-10)
    assert np.allclose(x_robot[:, 1], x_hand[:, 1] - x_hand[:, 0], atol=1e-10)


def test_mp5_under_pd_control_frequencies_and_motion(mp5):
    kp = np.array([2000.0, 500.0, 1e4, 300.0, 10.0])
    a = analyse(mp5, kp=kp, order=5, t_end=5.0, samples=501)
    compiled = compile_model(mp5)
    M0 = compiled.mass_matrix(np.zeros(5))
    linear = np.sqrt(np.linalg.eigvals(np.linalg.solve(M0, np.diag(kp))).real)
    found = sorted(w for g in a.groups for w in g.linear_frequencies)
    assert np.allclose(found, np.sort(linear), rtol=1e-9)
    for g in a.groups:
        assert g.applicable, g.reason
        assert g.normal_form.structure()["conservative"]
        k = len(g.joints)
        # 0.1 rad | m from the set point: measured up to 2.4e-5 rad on q1, q2, q4.
        assert max(g.comparison["max_abs_error"][:k]) < 5e-5
        assert g.backbone or g.normal_form.structure()["linear"]


def test_mp5_under_damped_pd_control_decays_as_the_normal_form_says(mp5):
    errors = []
    for order in (2, 4):
        a = analyse(mp5, kp=[2000, 500, 1e4, 300, 10], kd=[40, 10, 200, 6, 0.2], order=order,
                    t_end=3.0, samples=301)  # fmt: skip
        coupled = a.groups[0]
        errors.append(max(coupled.comparison["max_abs_error"][:3]))
    st = coupled.normal_form.structure()
    assert st["linear"]  # Poincaré domain: no resonance, the normal form is linear
    sigmas = {round(h.sigma, 6) for h in coupled.solution.terms}
    assert all(s < 0 for s in sigmas)
    # Measured: 1.1e-3 rad at degree 2, 1.6e-5 rad at degree 4 (0.1 rad from the set point).
    assert errors[1] < 3e-5 and errors[0] > 20 * errors[1]


def test_gripper_with_offset_centre_of_gravity_swings_under_gravity(tmp_path):
    """The paper's robot with the gripper's centre of gravity 5 cm off its axis: held by PD
    on joints 1-4 (no gravity compensation), the gripper is a pendulum about q5 = π."""
    text = catalog_path("mp5").read_text()
    head, tail = text.rsplit("com = [0.0, 0.0, 0.0]", 1)
    path = tmp_path / "mp5_offset.toml"
    path.write_text(head + "com = [0.0, 0.05, 0.0]" + tail)
    robot = load_robot(path)
    model = SymbolicModel(robot)
    assert model.g[4].has(sp.sin(robot.q[4]))
    a = analyse(robot, kp=[2000, 500, 1e4, 300, 0], gravity_compensation=False,
                reference=[0, 0, 0, 0, np.pi], q0=[0, 0, -0.06867, 0, np.pi - 0.05],
                order=3, t_end=3.0, samples=301, model=model)  # fmt: skip
    (g,) = a.groups
    assert g.applicable
    eq = g.normal_form.equilibrium
    assert eq[4] == pytest.approx(np.pi, abs=1e-12)
    assert eq[2] == pytest.approx(-686.7 / 1e4, rel=1e-9)  # the lift sags by g3 / kp3
    # The slowest mode is the gripper's swing: sqrt(m5 g c / I) for the pendulum part.
    assert min(g.linear_frequencies) == pytest.approx(8.087, rel=1e-3)
    assert g.comparison["max_abs_error"][4] < 1e-6
