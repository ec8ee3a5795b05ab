"""Joint friction and rotor inertia in the symbolic model: M gains diag(armature·gear_ratio²)
and T its ½ Σ I_r q̇², C and g stay the rigid body's, the bias and the equations gain
F(q̇) = viscous q̇ + coulomb sign(q̇); the recursive passes (Newton–Euler, articulated body)
agree with the numeric chain; the printouts show both, and a robot without them prints as
before."""

from __future__ import annotations

import json
import re
import tomllib
from functools import cache

import numpy as np
import pytest
import sympy as sp
from drives import coefficients, friction, with_drives
from robots import random_robot

from robomodel.description.robot_file import load_robot, parse_robot
from robomodel.numeric.lambdified_model import NumericModel
from robomodel.numeric.newton_euler_numeric import Chain
from robomodel.symbolic.articulated_body import forward_dynamics
from robomodel.symbolic.lagrange import SymbolicModel
from robomodel.symbolic.named_form import named_form
from robomodel.symbolic.newton_euler import inverse_dynamics
from robomodel.symbolic.printing import render
from robomodel.symbolic.reductions import TIME, closed_forms

RTOL = 1e-10  # relative to the largest entry (at least 1): float round-off of short chains


def assert_close(actual, expected, what: str) -> None:
    actual, expected = np.asarray(actual, dtype=float), np.asarray(expected, dtype=float)
    scale = max(1.0, float(np.max(np.abs(expected))))
    err = float(np.max(np.abs(actual - expected)))
    assert err <= RTOL * scale, f"{what}: error {err:.3g} (scale {scale:.3g})"


@cache
def _mp5_drives() -> SymbolicModel:
    return SymbolicModel(with_drives(load_robot("mp5")))


def _states(robot, seed: int, count: int = 3):
    """Random ``(q, q̇, q̈)``; the last state has q̇ = 0 at one joint (sign(0) = 0)."""
    rng = np.random.default_rng(seed)
    for k in range(count):
        q, qd, qdd = rng.uniform(-2, 2, size=(3, robot.dof))
        if k == count - 1:
            qd[0] = 0.0
        yield q, qd, qdd


# -- the canonical route, exactly --------------------------------------------------------


def test_mp5_gains_exactly_the_drive_terms(mp5_symbolic):
    model, plain = _mp5_drives(), mp5_symbolic
    assert model.simplify == plain.simplify == "fourier"
    joints = model.robot.joints
    rotor = [j.armature * j.gear_ratio**2 for j in joints]
    assert all(r > 0 for r in rotor)
    qd, qdd = model.qd, model.qdd
    for j in range(5):
        for k in range(5):
            extra = rotor[j] if j == k else 0
            assert sp.expand(model.M[j, k] - plain.M[j, k] - extra) == 0, (j, k)
    assert model.C == plain.C  # Christoffel symbols of a constant shift: the same
    assert model.g == plain.g
    rotors = sum(r * v**2 for r, v in zip(rotor, qd, strict=True)) / 2
    assert sp.expand(model.T - plain.T - rotors) == 0
    assert sp.expand(model.rotor_kinetic_energy - rotors) == 0
    force = [j.viscous * v + j.coulomb * sp.sign(v) for j, v in zip(joints, qd, strict=True)]
    assert list(model.friction) == force
    assert all(sp.expand(model.bias[i] - plain.bias[i] - force[i]) == 0 for i in range(5))
    for i, (eq, eq0) in enumerate(zip(model.equations(), plain.equations(), strict=True)):
        assert eq.rhs == eq0.rhs
        assert sp.expand(eq.lhs - eq0.lhs - rotor[i] * qdd[i] - force[i]) == 0, i
    assert list(model.expression_set().friction) == force
    assert list(plain.expression_set().friction) == [0] * 5


def test_mp5_with_rotors_keeps_M_definite_and_Mdot_minus_2C_skew():
    model = _mp5_drives()
    n = model.n
    mdot = sum((d * v for d, v in zip(model.mass_derivatives, model.qd, strict=True)), sp.zeros(n))
    skew = mdot - 2 * model.C
    assert all(sp.expand(e) == 0 for e in skew + skew.T)  # exactly, in the canonical form
    mass = sp.lambdify(model.q, model.M, "numpy")
    for q, _, _ in _states(model.robot, seed=1):
        m = np.asarray(mass(*q), dtype=float)
        assert np.array_equal(m, m.T)
        # Each rotor adds to M's diagonal: M - diag(I_r) is the rigid body's own (≥ 0).
        assert np.linalg.eigvalsh(m).min() > 0


def test_a_robot_file_gives_the_drives_of_its_links():
    text = """
name = "arm2"
gravity = [0, 0, -9.81]
[[links]]
name = "a"
joint = "q1"
transform = "Rz(q1) Tx(0.5)"
mass = 2.0
com = [-0.25, 0, 0]
inertia = [0.01, 0.05, 0.05, 0, 0, 0]
friction = {viscous = 0.3, coulomb = 0.7}
armature = 0.002
gear_ratio = 50
[[links]]
name = "b"
joint = "q2"
transform = "Ry(q2) Tx(0.4)"
mass = 1.0
com = [-0.2, 0, 0]
inertia = [0.01, 0.02, 0.02, 0, 0, 0]
friction = {viscous = 0.1}
"""
    robot = parse_robot(tomllib.loads(text), source="arm2.toml")
    model = SymbolicModel(robot)
    bare = re.sub(r"^(friction|armature|gear_ratio) = .*$", "", text, flags=re.M)
    plain = SymbolicModel(parse_robot(tomllib.loads(bare), source="arm2.toml"))
    v1, v2 = model.qd
    assert list(model.friction) == [
        sp.Rational(3, 10) * v1 + sp.Rational(7, 10) * sp.sign(v1),
        sp.Rational(1, 10) * v2,
    ]
    assert sp.expand(model.M[0, 0] - plain.M[0, 0]) == 5  # 0.002 kg·m² · 50² = 5 kg·m²
    assert sp.expand(model.M[1, 1] - plain.M[1, 1]) == 0
    assert model.robot.has_friction and not plain.robot.has_friction


# -- the recursive passes against the numeric chain -------------------------------------


@pytest.mark.parametrize("seed", [3, 8, 105])
def test_newton_euler_and_aba_carry_the_drives(seed):
    rigid = random_robot(seed, 4).resolved()
    robot = with_drives(rigid, seed)
    n, chain = robot.dof, Chain.from_robot(robot)
    modules = ["math", {"sign": np.sign}]
    rnea = inverse_dynamics(robot)
    rigid_velocity = inverse_dynamics(robot, friction=False, prefix="_w")
    aba = forward_dynamics(robot)
    args = (robot.q, robot.qd, robot.qdd)
    tau = sp.lambdify(args, list(rnea.tau), modules, cse=lambda e: (list(rnea.definitions), e))
    tau0 = sp.lambdify(
        args, list(rigid_velocity.tau), modules,
        cse=lambda e: (list(rigid_velocity.definitions), e),
    )  # fmt: skip
    acc = sp.lambdify(
        (robot.q, robot.qd, robot.forces), [*aba.qdd, *aba.pivots], modules,
        cse=lambda e: (list(aba.definitions), e),
    )  # fmt: skip
    _, _, rotor = coefficients(robot)
    for q, qd, qdd in _states(robot, seed):
        expected = chain.inverse_dynamics(q, qd, qdd)
        assert_close(tau(q, qd, qdd), expected, "τ with the drives")
        assert_close(tau0(q, qd, qdd), expected - friction(robot, qd), "τ without F")
        forces = 10 * qdd
        out = np.asarray(acc(q, qd, forces), dtype=float)
        mass = chain.mass_matrix(q)
        assert_close(mass - Chain.from_robot(rigid).mass_matrix(q), np.diag(rotor), "M - M₀")
        assert_close(out[:n], chain.forward_dynamics(q, qd, forces), "q̈ by ABA")
        assert min(out[n:]) > 0
        # M = Lᵀ D L with L unit triangular: the pivots, rotors included, multiply to det M.
        assert np.isclose(np.prod(out[n:]), np.linalg.det(mass), rtol=1e-9)


def test_aba_with_a_rotor_only_at_the_tip_is_not_singular():
    """Massless links at the tip make M singular, unless a rotor carries the joint."""
    text = {
        "name": "tip",
        "links": [
            {"name": "a", "joint": "q1", "transform": "Rz(q1) Tx(1)", "mass": 1.0,
             "com": [0, 0, 0], "inertia": [0.1, 0.1, 0.1, 0, 0, 0]},
            {"name": "b", "joint": "q2", "transform": "Tx(q2)", "mass": 0.0,
             "com": [0, 0, 0], "inertia": [0, 0, 0, 0, 0, 0], "armature": 0.5},
        ],
    }  # fmt: skip
    robot = parse_robot(text, source="tip.toml")
    code = forward_dynamics(robot)
    assert float(code.pivots[1]) == 0.5  # kg: the rotor alone


# -- the general route -------------------------------------------------------------------


@cache
def _general(seed: int, drives: bool) -> SymbolicModel:
    robot = random_robot(seed, 3, digits=None)
    return SymbolicModel(with_drives(robot, seed) if drives else robot, simplify="none")


def test_general_form_gains_the_drive_terms():
    model, plain = _general(5, True), _general(5, False)
    num, num0 = NumericModel(model), NumericModel(plain)
    _, _, rotor = coefficients(model.robot)
    for q, qd, _ in _states(model.robot, seed=2):
        assert_close(num.mass_matrix(q) - num0.mass_matrix(q), np.diag(rotor), "M")
        assert_close(num.coriolis_matrix(q, qd), num0.coriolis_matrix(q, qd), "C")
        assert_close(num.gravity(q), num0.gravity(q), "g")
        assert_close(num.bias(q, qd) - num0.bias(q, qd), friction(model.robot, qd), "h")
        t, _ = num.energy(q, qd)
        t0, _ = num0.energy(q, qd)
        assert np.isclose(t - t0, 0.5 * rotor @ qd**2, rtol=1e-12)
    labels = [label for label, _ in named_form(model).outputs]
    assert [x for x in labels if x.startswith("F_")] == ["F_1", "F_2", "F_3"]
    assert not any(x.startswith("F_") for x, _ in named_form(plain).outputs)


# -- reductions and printouts -----------------------------------------------------------


def test_closed_forms_take_the_rotor_and_avoid_the_joints_with_friction():
    robot = load_robot("mp5")
    forces = [6000, 1000, 700, 900, 0.01]
    # A rotor on the lift (0.01 kg · 10² = 1 kg more to move) and friction on joint 1 only.
    lift = with_drives(robot, 0, joints=(2,), viscous=False, coulomb=False)
    lift = with_drives(lift, 0, joints=(0,), armature=False)
    assert lift.joints[2].reflected_inertia != 0
    decoupled = {e.lhs: e.rhs for e in closed_forms(SymbolicModel(lift), forces) if e.lhs.is_Symbol}
    q3, q5 = lift.q[2], lift.q[4]
    assert set(decoupled) == {q3, q5}
    ia = float(lift.joints[2].reflected_inertia)
    # q3 = (Q3 - 70 kg g) / (70 kg + I_r) t² / 2; q5 as without a rotor, 0.05 t².
    assert abs(float(decoupled[q3].subs(TIME, 1)) - (700 - 686.7) / (70 + ia) / 2) < 1e-12
    assert str(decoupled[q5]) == "0.05*t**2"
    # Friction on the lift: its equation no longer integrates in closed form.
    rubbing = with_drives(robot, 0, joints=(2,), armature=False)
    decoupled = [e.lhs for e in closed_forms(SymbolicModel(rubbing), forces) if e.lhs.is_Symbol]
    assert decoupled == [q5]


def test_printouts_show_the_rotors_and_the_friction(mp5_symbolic):
    model = _mp5_drives()
    text = render(model, "text")
    assert "# Friction F(qd) = viscous qd + coulomb sign(qd)" in text
    assert "# Equations of motion M(q) qdd + C(q, qd) qd + g(q) + F(qd) = Q" in text
    assert "# Rotor inertias armature * gear_ratio^2" in text
    assert "\nT_r = " in text and "\nIr_1 = " in text and "\nF_1 = " in text
    assert "sign(qd1)" in text
    assert "Sign[q1']" in render(model, "mathematica")
    assert r"\operatorname{sign}" in render(model, "latex")
    data = json.loads(render(model, "json"))
    names = {str(v): v for v in model.qd}  # the JSON reads back with the model's symbols
    assert [sp.sympify(f, locals=names) for f in data["F"]] == list(model.friction)
    assert [sp.sympify(r) for r in data["rotor_inertias"]] == model.rotor_inertias
    assert "rotors" in data["kinetic_energy"]
    # A robot without drives shows none of it.
    plain = render(mp5_symbolic, "text")
    assert "Friction" not in plain and "Ir_" not in plain and "T_r" not in plain
    assert "+ F(qd)" not in plain
    plain_json = json.loads(render(mp5_symbolic, "json"))
    assert "F" not in plain_json and "rotor_inertias" not in plain_json


def test_general_printout_states_the_friction():
    text = render(_general(5, True), "text")
    assert "M(q) qdd + C(q, qd) qd + g(q) + F(qd) = Q" in text
    assert "friction F(qd)" in text and "Ir_1 = " in text
    plain = render(_general(5, False), "text")
    assert "F(qd)" not in plain and "Ir_" not in plain
