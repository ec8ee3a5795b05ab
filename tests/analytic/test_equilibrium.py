"""Where a robot rests: the equilibrium search from several starts, its choice of the stable
root, ``about=`` and the robots that have no equilibrium at all."""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pytest
import sympy as sp

from robomodel.analytic.equilibrium import StaticBalance
from robomodel.analytic.robot_analysis import analyse, force_expressions, robot_system
from robomodel.analytic.system import find_equilibrium
from robomodel.compiled.model import compile_model
from robomodel.description.robot_file import load_robot
from robomodel.symbolic.lagrange import SymbolicModel

PLANAR3 = Path(__file__).resolve().parents[2] / "examples" / "planar3.toml"
HANGING = np.array([-math.pi / 2, 0.0, 0.0])  # rad: planar3's links straight down (-y)

LIFT = """
name = "lift"
gravity = [0.0, 0.0, -9.81]

[[links]]
name = "carriage"
joint = "q1"
transform = "Tz(q1)"
mass = 2.0
com = [0.0, 0.0, 0.0]
inertia = [0.01, 0.01, 0.01, 0.0, 0.0, 0.0]
limits = {lower = -0.5, upper = 0.5}
"""


@pytest.fixture(scope="module")
def planar3():
    return load_robot(PLANAR3)


@pytest.fixture(scope="module")
def planar3_frictionless(tmp_path_factory):
    """planar3 without its viscous friction: the search must not lean on damping."""
    text = re.sub(r"^friction = .*$", "", PLANAR3.read_text(), flags=re.M)
    path = tmp_path_factory.mktemp("planar3") / "planar3_frictionless.toml"
    path.write_text(text)
    robot = load_robot(path)
    assert all(not j.has_friction for j in robot.joints)
    return robot


def test_the_old_search_from_zero_does_not_move_without_friction(planar3_frictionless):
    """Why the search minimizes the potential: held out at q = 0 the arm feels the largest
    gravity torque but K = ∂g/∂q = 0, so least squares on the rates is stationary there."""
    model = SymbolicModel(planar3_frictionless)
    system = robot_system(model, range(3), force_expressions(model)).system
    x, residual = find_equilibrium(system)
    assert np.abs(x[:3]).max() < 1e-12 and residual > 1.0  # rad/s²: it stays at q = 0


@pytest.mark.parametrize("which", ["planar3", "planar3_frictionless"])
def test_planar3_hangs_from_the_default_starts(which, request):
    robot = request.getfixturevalue(which)
    found = StaticBalance(compile_model(robot)).search()
    assert found.chosen is not None and found.chosen.kind == "stable"
    assert np.abs(found.chosen.q - HANGING).max() < 1e-9
    assert found.chosen.residual < 1e-12  # N·m
    assert found.starts == 7  # q = 0 and six spread starts (no set point without PD)
    # The others are links pointing straight up, each a saddle or maximum of the potential:
    # q1 = ±π/2 and q2, q3 ∈ {0, π} (the links' centres of mass lie on their axes).
    assert len(found.others) >= 2
    for e in found.others:
        assert e.kind == "unstable" and e.residual < 1e-12
        assert abs(abs(e.q[0]) - math.pi / 2) < 1e-9
        assert all(min(abs(v), abs(abs(v) - math.pi)) < 1e-9 for v in e.q[1:])
    assert found.message.startswith("equilibrium found at q* = (-1.570796327, 0, 0) rad by "
                                    "minimizing the potential from 7 starts; ")  # fmt: skip
    assert "(unstable)" in found.message


def test_minimizing_the_potential_leaves_q_zero_where_least_squares_cannot(
    planar3_frictionless,
):
    found = StaticBalance(compile_model(planar3_frictionless)).search(starts=[[0, 0, 0]])
    assert found.starts == 1
    assert np.abs(found.chosen.q - HANGING).max() < 1e-9 and found.chosen.kind == "stable"


def test_the_balance_is_g_minus_the_forces_at_rest_and_the_potentials_gradient(
    mp5_robot, mp5_symbolic, mp5_compiled
):
    model, compiled = mp5_symbolic, mp5_compiled
    rng = np.random.default_rng(5)
    Q0 = [1.0, -2.0, 700.0, 3.0, 0.1]
    ref = [0.1, 0.2, 0.3, 0.4, 0.5]
    for kp, comp in ((None, True), ([50, 40, 900, 30, 5], False), ([50, 40, 900, 30, 5], True)):
        balance = StaticBalance(compiled, Q0, kp=kp, reference=ref, gravity_compensation=comp)
        tau = force_expressions(model, Q0, kp=kp, kd=1.0, reference=ref,
                                gravity_compensation=comp)  # fmt: skip
        at_rest = sp.lambdify(model.q, [e.subs({s: 0 for s in model.qd}) for e in tau])
        for _ in range(3):
            q = rng.uniform(-1, 1, 5)
            expected = compiled.gravity(q) - np.array(at_rest(*q), dtype=float)
            assert np.allclose(balance.forces(q), expected, rtol=1e-12, atol=1e-9)
            h = 1e-6
            grad = [(balance.potential(q + h * e) - balance.potential(q - h * e)) / (2 * h)
                    for e in np.eye(5)]  # fmt: skip
            assert np.allclose(grad, balance.forces(q), rtol=1e-6, atol=1e-5)  # N·m | N


def test_analyse_expands_planar3_about_the_hanging_arm(planar3_frictionless):
    a = analyse(planar3_frictionless, q0=HANGING + [0.05, 0.0, 0.0], order=3, t_end=1.0,
                samples=101)  # fmt: skip
    (g,) = a.groups
    assert g.applicable, g.reason
    assert np.abs(g.normal_form.equilibrium[:3] - HANGING).max() < 1e-9
    assert g.normal_form.structure()["conservative"]  # no friction: a centre, three modes
    assert len(g.linear_frequencies) == 3
    assert g.equilibrium["equilibrium"]["kind"] == "stable"
    assert g.summary()["equilibrium_search"]["starts"] == 7


def test_about_is_accepted_at_an_equilibrium_and_sets_the_start(planar3_frictionless):
    a = analyse(planar3_frictionless, about=[-1.5708, 0, 0], order=3, t_end=0.5, samples=51)
    (g,) = a.groups
    # Given to 4 decimals (3.7e-6 rad off), polished to the exact equilibrium.
    assert np.abs(g.normal_form.equilibrium[:3] - HANGING).max() < 1e-9
    assert np.allclose(a.q0, HANGING + 0.1, atol=1e-9)  # 0.1 rad off it, as with PD
    assert g.equilibrium["method"] == "given"
    assert g.equilibrium["message"].startswith("expanding about the given q* = (-1.570796327")
    assert a.summary()["about"] == [-1.5708, 0.0, 0.0]


def test_about_is_refused_elsewhere_naming_the_residual_force(planar3_frictionless):
    compiled = compile_model(planar3_frictionless)
    g0 = compiled.gravity(np.zeros(3))  # N·m: the arm held out horizontally
    with pytest.raises(ValueError) as info:
        analyse(planar3_frictionless, about=[0, 0, 0], order=3, t_end=0.5, samples=51)
    text = str(info.value)
    assert "\n" not in text
    assert text.startswith("about: q* = (0, 0, 0) rad is not an equilibrium")
    assert f"g − Q = ({g0[0]:.4g} N·m, {g0[1]:.4g} N·m, {g0[2]:.4g} N·m)" in text
    assert f"{g0[0]:.4g} N·m at q1" in text and g0[0] > 19  # N·m
    assert "the search finds a stable one at (-1.570796327, 0, 0) rad" in text
    with pytest.raises(ValueError, match=r"^about: expected 3 positions \(rad \| m\), got 2$"):
        StaticBalance(compiled).given([0.0, 0.0])
    # 1e-3 rad off the hanging arm is too far (the limit is about 1e-5 rad).
    with pytest.raises(ValueError, match="not an equilibrium"):
        StaticBalance(compiled).given(HANGING + [1e-3, 0, 0])


def test_pd_set_point_anchors_the_choice_and_starts(planar3_frictionless):
    """Weak PD without gravity compensation: the arm sags from the set point; the search
    starts at the set point too and picks the stable root nearest it."""
    compiled = compile_model(planar3_frictionless)
    ref = np.array([-1.2, 0.3, 0.0])
    balance = StaticBalance(compiled, kp=[200.0, 100.0, 20.0], reference=ref,
                            gravity_compensation=False)  # fmt: skip
    found = balance.search()
    assert found.starts == 8 and found.chosen.kind == "stable"
    assert np.abs(balance.forces(np.r_[found.chosen.q])).max() < 1e-10  # N·m
    K = balance.stiffness(found.chosen.q)
    assert np.linalg.eigvalsh(0.5 * (K + K.T)).min() > 0
    # With gravity compensated the equilibrium is the set point shifted by Kp⁻¹ Q0.
    comp = StaticBalance(compiled, [2.0, 1.0, 0.2], kp=[200.0, 100.0, 20.0], reference=ref)
    assert np.allclose(comp.search().chosen.q, ref + [0.01, 0.01, 0.01], atol=1e-12)


def test_a_lift_pushed_up_harder_than_gravity_has_no_equilibrium(tmp_path):
    path = tmp_path / "lift.toml"
    path.write_text(LIFT)
    robot = load_robot(path)
    found = StaticBalance(compile_model(robot), [30.0]).search()
    assert found.chosen is None and found.others == []
    assert found.closest.forces[0] == pytest.approx(2.0 * 9.81 - 30.0, abs=1e-12)  # N
    assert found.message.startswith("no equilibrium: minimizing the potential from")
    a = analyse(robot, forces=[30.0], order=3, t_end=0.5, samples=51)
    (g,) = a.groups
    assert not g.applicable
    assert g.reason.startswith("no equilibrium — q1: g − Q = -10.38 N whatever the position")
    assert g.taylor is not None  # the Taylor series in t stands in
    # Pushed with less than its weight it hangs nowhere either (it falls), but with PD it
    # rests where the spring takes the rest of the weight.
    held = StaticBalance(compile_model(robot), [10.0], kp=[100.0], gravity_compensation=False)
    assert held.search().chosen.q[0] == pytest.approx((10.0 - 19.62) / 100.0, abs=1e-12)


def test_a_continuum_of_equilibria_gives_its_point_nearest_the_set_point(mp5_compiled):
    """PD on q2 alone: q1 and q4 balance anywhere (no gravity torque on them), so the
    equilibria are a continuum; from a start off it the search slides to (0, 0.3, 0)."""
    ref = [0.0, 0.3, 0.0, 0.0, 0.0]
    balance = StaticBalance(mp5_compiled, kp=[0, 500.0, 0, 0, 0], reference=ref)
    found = balance.search([0, 1, 3], starts=[[1.0, -0.4, 0.5]])
    assert found.chosen.kind == "neutral" and "continuum" in found.message
    assert np.allclose(found.chosen.q, [0.0, 0.3, 0.0], atol=1e-12)
