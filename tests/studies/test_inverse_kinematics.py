"""Inverse kinematics: numeric (any robot), closed form (mp5), unreachable targets,
singularities, joint limits, orientation, workspace."""

from __future__ import annotations

import tomllib

import numpy as np
import pytest
from repo_paths import EXAMPLES
from robots import random_robot, random_robot_data

from robomodel.compiled.model import compile_model
from robomodel.description.robot_file import load_robot, parse_robot
from robomodel.studies.inverse_kinematics import (
    joint_bounds,
    manipulability,
    mp5_closed_form,
    solve_ik,
    workspace,
)

A2, A5, HEIGHT = 0.2, 0.2, 0.6  # m, the catalog's mp5 (a1 + a4 = 0.6)


@pytest.fixture(scope="module")
def mp5(mp5_compiled):
    return mp5_compiled


@pytest.fixture(scope="module")
def random6():
    return compile_model(random_robot(6, 5))


def _hits(model, targets, seed0=0):
    worst = 0.0
    for k, target in enumerate(targets):
        result = solve_ik(model, target, seed=seed0 + k)
        assert result.reached, result.message
        worst = max(worst, float(np.linalg.norm(model.tool(result.q) - target)))
    return worst


def test_numeric_ik_hits_random_reachable_targets_mp5(mp5):
    rng = np.random.default_rng(1)
    targets = mp5.tool(rng.uniform(-np.pi, np.pi, size=(200, 5)))
    assert _hits(mp5, targets) < 1e-9


@pytest.mark.parametrize("seed, n", [(6, 5), (3, 3), (4, 4), (7, 6)])
def test_numeric_ik_hits_random_reachable_targets_random_robot(seed, n):
    model = compile_model(random_robot(seed, n))
    rng = np.random.default_rng(seed)
    count = 200 if (seed, n) == (6, 5) else 50
    targets = model.tool(rng.uniform(-np.pi, np.pi, size=(count, model.n)))
    assert _hits(model, targets) < 1e-9


def test_solutions_are_sorted_nearest_q0_first_and_distinct(mp5):
    q_true = np.array([0.4, -1.0, 0.1, 0.3, 0.0])
    target = mp5.tool(q_true)
    result = solve_ik(mp5, target, q0=q_true + 0.01, starts=12)
    dist = [np.linalg.norm(s - (q_true + 0.01)) for s in result.solutions]
    assert dist == sorted(dist)
    assert np.allclose(result.q, result.solutions[0])
    for i, a in enumerate(result.solutions):
        assert np.linalg.norm(mp5.tool(a) - target) < 1e-9
        for b in result.solutions[i + 1 :]:
            assert np.linalg.norm(a - b) > 1e-6
    assert result.message == "reached"
    assert result.error < 1e-9
    assert np.allclose(result.closest_point, target, atol=1e-9)


def _same_angle(a, b, atol=1e-7):
    return abs((a - b + np.pi) % (2 * np.pi) - np.pi) < atol


def test_mp5_closed_form_branches_hit_target_and_agree_with_numeric(mp5):
    rng = np.random.default_rng(2)
    for q in rng.uniform(-np.pi, np.pi, size=(50, 5)):
        target = mp5.tool(q)
        branches = mp5_closed_form(mp5, target, q5=0.3)
        assert len(branches) == 2
        for b in branches:
            assert np.abs(mp5.tool(b) - target).max() < 1e-12
            assert b[3] == 0.0 and b[4] == 0.3
        numeric = solve_ik(mp5, target, starts=2)
        qn = numeric.q
        assert np.linalg.norm(mp5.tool(qn) - target) < 1e-9
        # The numeric solution is one of the branches, up to the split of q2 + q4 and 2π.
        assert any(
            _same_angle(qn[0], b[0])
            and _same_angle(qn[1] + qn[3], b[1] + b[3])
            and abs(qn[2] - b[2]) < 1e-9
            for b in branches
        )
        # The true configuration is a branch too.
        assert any(
            _same_angle(q[0], b[0]) and _same_angle(q[1] + q[3], b[1] + b[3]) for b in branches
        )


def test_mp5_closed_form_q4_parameter_and_unreachable(mp5):
    target = np.array([0.1, 0.25, 0.9])
    for b in mp5_closed_form(mp5, target, q4=0.7):
        assert b[3] == 0.7
        assert np.abs(mp5.tool(b) - target).max() < 1e-12
        assert b[2] == pytest.approx(0.9 - HEIGHT, abs=1e-15)
    assert mp5_closed_form(mp5, [0.5, 0.0, 0.5]) == []  # beyond a2 + a5 = 0.4 m
    assert len(mp5_closed_form(mp5, [0.0, 0.4, 0.5])) == 1  # on the boundary: one branch
    with pytest.raises(ValueError, match="5 joints|mp5"):
        mp5_closed_form(compile_model(random_robot(3, 3)), [0.1, 0.1, 0.1])


def test_unreachable_target_gives_closest_point_on_the_boundary(mp5):
    target = np.array([10.0, 0.0, 0.5])
    result = solve_ik(mp5, target)
    assert not result.reached
    assert result.solutions == []
    assert np.hypot(*result.closest_point[:2]) == pytest.approx(A2 + A5, abs=1e-7)
    assert np.allclose(result.closest_point, [A2 + A5, 0.0, 0.5], atol=1e-6)
    assert result.error == pytest.approx(10.0 - (A2 + A5), abs=1e-7)
    assert result.message.startswith("unreachable: the closest reachable point is")
    assert "9.6 m" in result.message


def test_singular_configuration_is_flagged(mp5):
    stretched = np.array([0.3, 0.5, 0.1, -0.5, 0.2])  # q2 + q4 = 0: the arm straight
    assert manipulability(mp5, stretched) < 1e-12
    result = solve_ik(mp5, mp5.tool(stretched), q0=stretched)
    assert result.reached and result.singular
    assert "singular configuration (manipulability" in result.message
    regular = np.array([0.3, 0.5, 0.1, 0.5, 0.2])
    assert manipulability(mp5, regular) == pytest.approx(
        np.sqrt(2) * A2 * A5 * np.sin(1.0), rel=1e-9
    )  # q2 and q4 give the same column: det = 2 (a2 a5 sin(q2 + q4))²
    assert not solve_ik(mp5, mp5.tool(regular), q0=regular).singular


def test_joint_limits_are_respected():
    data = random_robot_data(11, 4)
    for link in data["links"]:
        link["limits"] = {"lower": -0.6, "upper": 0.8}
    model = compile_model(parse_robot(data, source="limited.toml"))
    lower, upper = joint_bounds(model)
    assert (lower == -0.6).all() and (upper == 0.8).all()
    rng = np.random.default_rng(3)
    for k, q in enumerate(rng.uniform(-0.6, 0.8, size=(30, model.n))):
        target = model.tool(q)
        result = solve_ik(model, target, seed=k)
        assert result.reached, result.message
        for s in result.solutions:
            assert (s >= lower).all() and (s <= upper).all()
            assert np.linalg.norm(model.tool(s) - target) < 1e-9
    points = workspace(model, samples=500)
    assert points.shape == (500, 3)


def test_mp5_lift_limit_makes_high_target_unreachable():
    data = tomllib.loads(_catalog_text("mp5"))
    data["links"][2]["limits"] = {"lower": 0.0, "upper": 0.2}
    model = compile_model(parse_robot(data, source="mp5-limited.toml"))
    result = solve_ik(model, [0.1, 0.25, HEIGHT + 0.5])
    assert not result.reached
    assert result.closest_point[2] == pytest.approx(HEIGHT + 0.2, abs=1e-9)
    assert result.error == pytest.approx(0.3, abs=1e-9)
    for b in mp5_closed_form(model, [0.1, 0.25, HEIGHT + 0.1]):
        assert np.abs(model.tool(b) - [0.1, 0.25, HEIGHT + 0.1]).max() < 1e-12
    assert mp5_closed_form(model, [0.1, 0.25, HEIGHT + 0.5]) == []


def _catalog_text(name: str) -> str:
    from importlib.resources import files

    return (files("robomodel.description.catalog") / f"{name}.toml").read_text()


def test_orientation_task_on_six_links():
    model = compile_model(random_robot(7, 6))
    rng = np.random.default_rng(4)
    for k, q in enumerate(rng.uniform(-np.pi, np.pi, size=(10, 6))):
        target = model.tool(q)
        rotation = model.frames(q)[-1][:3, :3]
        result = solve_ik(model, target, orientation=rotation, seed=k)
        assert result.reached, result.message
        assert np.linalg.norm(model.tool(result.q) - target) < 1e-9
        assert np.abs(model.frames(result.q)[-1][:3, :3] - rotation).max() < 1e-9
        assert result.orientation_error < 1e-9


def test_orientation_needs_six_joints(mp5):
    with pytest.raises(ValueError, match="6 joints"):
        solve_ik(mp5, [0.1, 0.2, 0.5], orientation=np.eye(3))


def test_workspace_mp5_lies_in_the_annulus(mp5):
    points = workspace(mp5, samples=2000, seed=1)
    assert points.shape == (2000, 3)
    radius = np.hypot(points[:, 0], points[:, 1])
    assert radius.max() <= A2 + A5 + 1e-12
    assert radius.max() > 0.39
    assert np.abs(points[:, 2] - HEIGHT).max() <= 1.0 + 1e-12


def test_a_joint_limited_to_two_turns_takes_the_value_nearest_the_start():
    # UR5's joints are limited to ±2π: every pose has two values of each; the solver may
    # land on the far one, which a planned motion would then swing through (a user's sizing
    # of the UR5 found q2 = -5.175 rad where +1.108 rad gives the same pose)
    model = compile_model(load_robot(EXAMPLES / "ur5.toml"))
    ik = solve_ik(model, [-0.2102, 0.1883, -0.7353])  # m
    assert ik.reached
    assert np.all(np.abs(ik.q) <= np.pi + 1e-12)  # rad, from q0 = 0
    for s in ik.solutions:
        assert np.all(np.abs(s) <= np.pi + 1e-12)
