"""Universal Robots arms as their DH tables are written (Robotics Toolbox for Python:
``alpha = pi/2``, exact): the form is decided from the frames before anything is derived —
the general one, their canonical M would expand to thousands of monomials — and the compiled
model agrees with Pinocchio and with the numeric Newton–Euler."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from robomodel.compiled.model import compile_model
from robomodel.description.robot_file import load_robot
from robomodel.numeric.newton_euler_numeric import Chain
from robomodel.symbolic.form_choice import EXPANSION_BUDGET, choose_form

pin = pytest.importorskip("pinocchio")
from pinocchio_builder import pinocchio_model  # noqa: E402

# Universal Robots' published DH parameters (m), masses (kg) and centres of mass (m, in
# each link's DH frame); the DH table gives no inertias: round values of the links' size.
ARMS = {
    "ur3": (
        [0.1519, 0, 0, 0.11235, 0.08535, 0.0819],
        [0, -0.24365, -0.21325, 0, 0, 0],
        [2, 3.42, 1.26, 0.8, 0.8, 0.35],
        [
            [0, -0.02, 0],
            [0.13, 0, 0.1157],
            [0.05, 0, 0.0238],
            [0, 0, 0.01],
            [0, 0, 0.01],
            [0, 0, -0.02],
        ],
    ),
    "ur5": (
        [0.089159, 0, 0, 0.10915, 0.09465, 0.0823],
        [0, -0.425, -0.39225, 0, 0, 0],
        [3.7, 8.393, 2.33, 1.219, 1.219, 0.1879],
        [
            [0, -0.02561, 0.00193],
            [0.2125, 0, 0.11336],
            [0.15, 0, 0.0265],
            [0, -0.0018, 0.01634],
            [0, 0.0018, 0.01634],
            [0, 0, -0.001159],
        ],
    ),
    "ur10": (
        [0.1273, 0, 0, 0.163941, 0.1157, 0.0922],
        [0, -0.612, -0.5723, 0, 0, 0],
        [7.1, 12.7, 4.27, 2.0, 2.0, 0.365],
        [
            [0.021, 0, 0.027],
            [0.38, 0, 0.158],
            [0.24, 0, 0.068],
            [0, 0.007, 0.018],
            [0, 0.007, 0.018],
            [0, 0, -0.026],
        ],
    ),
}
ALPHA = ["pi/2", "0", "0", "pi/2", "-pi/2", "0"]
INERTIA = [
    [0.0084, 0.0064, 0.0084],
    [0.0078, 0.21, 0.21],
    [0.0016, 0.0462, 0.0462],
    [0.0016, 0.0016, 0.0009],
    [0.0016, 0.0016, 0.0009],
    [0.0001, 0.0001, 0.0001],
]
RTOL = 1e-9


def write_arm(name: str, folder: Path) -> Path:
    """The arm as a robot file in ``folder``, as a person writes a DH table."""
    d, a, mass, com = ARMS[name]
    lines = [f'name = "{name}_dh"', "gravity = [0.0, 0.0, -9.81]"]
    for i in range(6):
        lines += [
            "",
            "[[links]]",
            f'name = "l{i + 1}"',
            f'joint = "q{i + 1}"',
            f'dh = {{theta = "q{i + 1}", d = {d[i]}, a = {a[i]}, alpha = "{ALPHA[i]}"}}',
            f"mass = {mass[i]}",
            f"com = {com[i]}",
            f"inertia = [{', '.join(map(str, INERTIA[i]))}, 0, 0, 0]",
        ]
    path = folder / f"{name}_dh.toml"
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


def _close(actual, expected, what):
    scale = max(1.0, float(np.max(np.abs(expected))))
    err = float(np.max(np.abs(np.asarray(actual) - expected)))
    assert err <= RTOL * scale, f"{what}: error {err:.3g} (scale {scale:.3g})"


@pytest.mark.parametrize("name", sorted(ARMS))
def test_an_exact_pi_half_ur_table_is_general_and_agrees_with_pinocchio(name, tmp_path):
    robot = load_robot(write_arm(name, tmp_path))
    text = (tmp_path / f"{name}_dh.toml").read_text(encoding="utf-8")
    assert 'alpha = "pi/2"' in text and 'alpha = "-pi/2"' in text  # exact, not decimals
    choice = choose_form(robot)
    assert choice.simplify == "none", choice.reason
    assert choice.inertia_bound > EXPANSION_BUDGET  # the frames pass, M would not
    model = compile_model(robot)
    assert model.backend == "c" and model.info.simplify == "none"
    pm, _ = pinocchio_model(robot)
    pd = pm.createData()
    chain = Chain.from_robot(robot)
    rng = np.random.default_rng(23)
    for _ in range(4):
        q, v, acc = rng.uniform(-2, 2, (3, 6))
        _close(model.mass_matrix(q), pin.crba(pm, pd, q), f"{name} M")
        pd.M[:] = 0
        _close(model.bias(q, v), pin.nonLinearEffects(pm, pd, q, v), f"{name} h")
        _close(model.gravity(q), pin.computeGeneralizedGravity(pm, pd, q), f"{name} g")
        _close(model.inverse_dynamics(q, v, acc), pin.rnea(pm, pd, q, v, acc), f"{name} ID")
        _close(model.forward_dynamics(q, v, acc), pin.aba(pm, pd, q, v, acc), f"{name} FD")
        _close(model.coriolis_matrix(q, v), pin.computeCoriolisMatrix(pm, pd, q, v), f"{name} C")
        _close(model.inverse_dynamics(q, v, acc), chain.inverse_dynamics(q, v, acc), f"{name} NE")
        _close(model.frames(q)[-1], chain.frames(q)[-1], f"{name} A_0n")
