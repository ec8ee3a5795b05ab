"""The robots users have: public DH tables with decimal angles as files write them
(``examples/``: PUMA 560, the Stanford arm with its prismatic joint, KUKA KR5, ABB IRB 140)
and random robots with arbitrary full-precision angles up to 7 links. Each compiles through
the automatic choice of form and agrees with Pinocchio and with the numeric Newton–Euler."""

from __future__ import annotations

from functools import cache
from pathlib import Path

import numpy as np
import pytest
from robots import chain_robot, random_robot, wrist_arm

from robomodel.compiled.model import compile_model
from robomodel.description.robot_file import load_robot
from robomodel.numeric.newton_euler_numeric import Chain
from robomodel.symbolic.lagrange import SymbolicModel, choose_simplify

pin = pytest.importorskip("pinocchio")
from drives import friction as joint_friction  # noqa: E402
from pinocchio_builder import pinocchio_model  # noqa: E402

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
PUBLIC = ["puma560", "stanford", "kr5", "irb140"]
ARBITRARY = [(21, 4), (22, 7)]  # (seed, links), every number a full-precision float
CHAIN = "chain7"  # Rz(q1) Tx(0.1) Ry(q2) Tx(0.1) ...: no constant rotation, alternating axes
WRIST = "wrist_arm"  # exact π/2 wrist: the bound on M's expansion sends it to the general form
RTOL = 1e-9


def _robot(key):
    if key == CHAIN:
        return chain_robot(7)
    if key == WRIST:
        return wrist_arm()
    if isinstance(key, str):
        return load_robot(EXAMPLES / f"{key}.toml")
    return random_robot(*key, digits=None)


@cache
def _models(key):
    robot = _robot(key)
    pm, _ = pinocchio_model(robot)
    return robot, compile_model(robot), pm, pm.createData(), Chain.from_robot(robot)


def _close(actual, expected, what):
    scale = max(1.0, float(np.max(np.abs(expected))))
    err = float(np.max(np.abs(np.asarray(actual) - expected)))
    assert err <= RTOL * scale, f"{what}: error {err:.3g} (scale {scale:.3g})"


def test_the_examples_are_the_published_kinematics_with_decimal_angles():
    for name in PUBLIC:
        text = (EXAMPLES / f"{name}.toml").read_text(encoding="utf-8")
        assert "1.57079632679" in text, name  # π/2 as a decimal, as exported files write it
        robot = load_robot(EXAMPLES / f"{name}.toml")
        assert robot.dof == 6
        assert choose_simplify(robot) == "none"  # a decimal π/2 is not π/2: the general form
    kinds = [j.kind for j in load_robot(EXAMPLES / "stanford.toml").joints]
    assert kinds == ["revolute", "revolute", "prismatic", "revolute", "revolute", "revolute"]


def test_the_canonical_form_is_taken_only_where_it_stays_small():
    # No constant rotation at all, but alternating axes: the canonical frames grow with every
    # link (25 terms per entry at 4 links, a 55 s derivation at 5), so from 4 links on the
    # general form is taken, by the frames' size, before anything is derived.
    assert choose_simplify(chain_robot(3)) == "fourier"
    for n in (4, 5, 7):
        assert choose_simplify(chain_robot(n)) == "none", n
    assert choose_simplify(load_robot("mp5")) == "fourier"


def test_an_exact_pi_half_wrist_goes_general_before_anything_is_derived():
    robot = wrist_arm()
    assert choose_simplify(robot) == "none"  # the bound on M's expansion: 5 340 monomials
    model = SymbolicModel(robot)
    assert model.simplify == "none"
    assert "an entry of M would expand to" in model.form_reason
    assert "monomials" in model.form_reason
    assert SymbolicModel(load_robot("mp5")).form_reason.startswith("every constant rotation")


@pytest.mark.parametrize("key", [*PUBLIC, *ARBITRARY, CHAIN, WRIST], ids=str)
def test_dynamics_agree_with_pinocchio_and_newton_euler(key):
    robot, model, pm, pd, chain = _models(key)
    assert model.backend == "c"
    rng = np.random.default_rng(7)
    for _ in range(4):
        q, v, a = rng.uniform(-2, 2, (3, model.n))
        f = joint_friction(robot, v)  # Pinocchio has the rotors (model.armature), not friction
        _close(model.mass_matrix(q), pin.crba(pm, pd, q), f"{key} M")
        pd.M[:] = 0
        _close(model.bias(q, v), pin.nonLinearEffects(pm, pd, q, v) + f, f"{key} h")
        _close(model.gravity(q), pin.computeGeneralizedGravity(pm, pd, q), f"{key} g")
        _close(model.inverse_dynamics(q, v, a), pin.rnea(pm, pd, q, v, a) + f, f"{key} ID")
        _close(model.forward_dynamics(q, v, a), pin.aba(pm, pd, q, v, a - f), f"{key} FD")
        _close(model.coriolis_matrix(q, v), pin.computeCoriolisMatrix(pm, pd, q, v), f"{key} C")
        _close(model.inverse_dynamics(q, v, a), chain.inverse_dynamics(q, v, a), f"{key} NE")
        last = model.frames(q)[-1]
        _close(last, chain.frames(q)[-1], f"{key} A_0n")
