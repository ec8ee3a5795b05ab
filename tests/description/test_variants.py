"""Variants of a robot: scaled masses and a payload, exact and physically consistent."""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp
from robots import random_robot

from robomodel.compiled.model import compile_model
from robomodel.description.variants import perturbed_robot


def test_perturbed_robot_scales_the_total_mass_exactly(mp5_robot, mp5_compiled):
    robot = mp5_robot
    nominal = sum(link.mass for link in robot.resolved().links)
    heavy = perturbed_robot(robot, 1.1).resolved()
    assert sum(link.mass for link in heavy.links) == sp.Rational(11, 10) * nominal
    for a, b in zip(robot.resolved().links, heavy.links, strict=True):
        assert b.com == a.com
        assert all(
            bi == sp.Rational(11, 10) * ai for ai, bi in zip(a.inertia, b.inertia, strict=True)
        )
    # per link factors; the model (M, g) of a uniformly scaled robot is the scaled model
    per = perturbed_robot(robot, [1, 2, 1, 1, sp.Rational(1, 2)]).resolved()
    assert [link.mass for link in per.links] == [200, 120, 30, 20, 10]
    q, qd = np.array([0.1, 0.2, 0.3, 0.4, 0.5]), np.array([0.5, -0.2, 0.1, 0.3, 0.0])
    heavier = compile_model(perturbed_robot(robot, 1.1))
    assert np.allclose(heavier.mass_matrix(q), 1.1 * mp5_compiled.mass_matrix(q), rtol=1e-13)
    assert np.allclose(heavier.bias(q, qd), 1.1 * mp5_compiled.bias(q, qd), rtol=1e-13)
    with pytest.raises(ValueError, match="positive"):
        perturbed_robot(robot, 0.0)
    with pytest.raises(ValueError, match="one factor or 5"):
        perturbed_robot(robot, [1.0, 1.0])
    with pytest.raises(ValueError, match="negative"):
        perturbed_robot(robot, payload=-1.0)


def test_payload_follows_the_parallel_axis_theorem(mp5_robot, mp5_compiled):
    robot = random_robot(3, 3).resolved()
    last = robot.links[-1]
    m, c, inertia = last.mass, sp.Matrix(last.com), last.inertia_matrix
    mp = sp.Rational(5, 2)
    loaded = perturbed_robot(robot, payload=2.5).links[-1]
    assert loaded.mass == m + mp
    c_new = sp.Matrix(loaded.com)
    assert c_new == m * c / (m + mp)  # the payload sits at the frame origin

    # Inertia about the frame origin is additive: I_O = I_c + m(|c|²E − ccᵀ) (+ 0 for the
    # point mass at O), and the loaded link's I_O must equal the nominal one.
    def about_origin(mass, com, tensor):
        return tensor + mass * ((com.T * com)[0, 0] * sp.eye(3) - com * com.T)

    assert sp.simplify(about_origin(m + mp, c_new, loaded.inertia_matrix)
                       - about_origin(m, c, inertia)) == sp.zeros(3, 3)  # fmt: skip
    assert robot.links[:-1] == perturbed_robot(robot, payload=2.5).links[:-1]
    # elsewhere: a payload at p adds mp(|p|²E − ppᵀ) about the origin
    p = sp.Matrix([sp.Rational(1, 10), 0, sp.Rational(-1, 5)])
    off = perturbed_robot(robot, payload=2.5, payload_at=[0.1, 0, -0.2]).links[-1]
    assert sp.Matrix(off.com) == (m * c + mp * p) / (m + mp)
    diff = about_origin(m + mp, sp.Matrix(off.com), off.inertia_matrix) - about_origin(
        m, c, inertia
    )
    assert sp.simplify(diff - mp * ((p.T * p)[0, 0] * sp.eye(3) - p * p.T)) == sp.zeros(3, 3)
    # and the mp5 gripper with 2 kg: the lift's gravity load grows by 2 kg · 9.81 m/s²
    loaded_mp5 = compile_model(perturbed_robot(mp5_robot, payload=2.0))
    q = np.array([0.1, 0.2, 0.3, 0.4, 0.5])
    assert np.isclose(loaded_mp5.gravity(q)[2] - mp5_compiled.gravity(q)[2], 2.0 * 9.81, rtol=1e-12)
