"""Closed-loop control: computed torque and PD + gravity in `simulate`, on the exact model and
under a model mismatch; saturation; references; the perturbed robot."""

from __future__ import annotations

from dataclasses import replace
from functools import cache

import numpy as np
import pytest
from robots import random_robot

from robomodel.compiled.model import compile_model
from robomodel.description.robot import Limits
from robomodel.description.robot_file import load_robot
from robomodel.description.variants import perturbed_robot
from robomodel.studies.control import (
    ComputedTorque,
    PDGravity,
    constant_reference,
    from_samples,
    saturation_limits,
    tracking_error,
    tracking_summary,
)
from robomodel.studies.simulation import simulate

# A smooth reference on mp5: small sinusoids about a working configuration (rad, m).
CENTRE = np.array([0.3, -0.4, 0.1, 0.5, 0.02])
AMPLITUDE = np.array([0.2, 0.15, 0.05, 0.3, 0.01])
OMEGA = np.array([1.0, 1.5, 2.0, 2.5, 3.0])  # rad/s


def sinusoid(t: float):
    s, c = np.sin(OMEGA * t), np.cos(OMEGA * t)
    return CENTRE + AMPLITUDE * s, AMPLITUDE * OMEGA * c, -AMPLITUDE * OMEGA**2 * s


@cache
def _robot():
    return load_robot("mp5")


@cache
def _heavier():
    return compile_model(perturbed_robot(_robot(), 1.1))


@cache
def _random(seed: int, n: int):
    return compile_model(random_robot(seed, n))


def _start(reference):
    q0, qd0, _ = reference(0.0)
    return q0, qd0


def test_computed_torque_on_the_exact_model_tracks_to_1e_6(mp5_compiled):
    ctl = ComputedTorque(mp5_compiled, sinusoid, natural_frequency=20.0)
    traj = simulate(mp5_compiled, ctl, 3.0, *_start(sinusoid), samples=301)
    assert traj.completed
    e = ctl.tracking_error(traj)
    assert e.shape == traj.q.shape
    assert np.max(np.abs(e)) < 1e-6


def test_computed_torque_tracks_under_a_10_percent_mass_mismatch(mp5_compiled):
    ctl = ComputedTorque(mp5_compiled, sinusoid, natural_frequency=20.0)  # nominal model
    exact = simulate(mp5_compiled, ctl, 3.0, *_start(sinusoid), samples=301)
    off = simulate(_heavier(), ctl, 3.0, *_start(sinusoid), samples=301)  # robot 10 % heavier
    assert off.completed
    e_exact = np.max(np.abs(ctl.tracking_error(exact)))
    summary = ctl.tracking_summary(off)
    e_off = summary["max_overall"]
    # The robot is 1.1 × the model, so ë + 2ωė + ω²e = (0.1/1.1)(M⁻¹h + v)-ish: the lift's
    # weight alone (g/ω² · 0.1/1.1 ≈ 2.2 mm) dominates; bounded well below 1e-2.
    assert 1e-4 < e_off < 1e-2
    assert e_off > 100 * e_exact
    assert summary["joints"] == ["q1", "q2", "q3", "q4", "q5"]
    assert summary["units"][2] == "m"
    assert all(r <= m + 1e-15 for r, m in zip(summary["rms"], summary["max"], strict=True))
    # twice the natural frequency, a quarter of the error: it scales as 1/ω²
    stiff = ComputedTorque(mp5_compiled, sinusoid, natural_frequency=40.0)
    stiff_traj = simulate(_heavier(), stiff, 3.0, *_start(sinusoid), samples=301)
    e_stiff = np.max(np.abs(stiff.tracking_error(stiff_traj)))
    assert 0.15 < e_stiff / e_off < 0.35


def test_computed_torque_with_fixed_step_sampled_control_tracks(mp5_compiled):
    ctl = ComputedTorque(mp5_compiled, sinusoid, natural_frequency=20.0)
    traj = simulate(mp5_compiled, ctl, 2.0, *_start(sinusoid), dt=0.001, every=10)
    assert traj.completed
    assert traj.settings["dt"] == 0.001
    # zero-order hold at 1 kHz: errors of a few µrad (about 6e-6 on q4), far below the motion
    assert np.max(np.abs(ctl.tracking_error(traj))) < 2e-5


def test_pd_with_gravity_compensation_holds_a_set_point(mp5_compiled):
    model = mp5_compiled
    goal = np.array([0.4, -0.3, 0.15, 0.6, 0.03])
    m_diag = np.diag(model.mass_matrix(goal))
    w = 10.0
    ctl = PDGravity(model, goal, kp=w**2 * m_diag, kd=2 * w * m_diag)
    traj = simulate(model, ctl, 6.0, samples=601)
    assert traj.completed
    e = ctl.tracking_error(traj)
    assert np.max(np.abs(e[0])) > 0.1  # it did move
    assert np.max(np.abs(e[traj.t >= 5.0])) < 1e-6  # and settled with no steady-state error
    # without gravity compensation the same gains leave the lift sagging by m g / kp
    sag = simulate(model, lambda t, q, qd: ctl.force(t, q, qd) - model.gravity(q), 6.0,
                   samples=61)  # fmt: skip
    assert abs(tracking_error(sag, goal)[-1, 2]) > 1e-3


def test_pd_gravity_on_a_random_robot_settles():
    model = _random(3, 3)
    goal = np.array([0.3, -0.2, 0.1])
    ctl = PDGravity(model, constant_reference(goal), kp=200.0, kd=40.0)
    traj = simulate(model, ctl, 8.0, samples=81)
    assert traj.completed
    assert np.max(np.abs(ctl.tracking_error(traj)[-1])) < 1e-6


def test_saturation_clips_the_command(mp5_compiled):
    model = mp5_compiled
    limit = np.array([20.0, 20.0, 900.0, 10.0, 1.0])
    goal = np.array([1.0, -1.0, 0.2, 1.0, 0.05])  # a far goal: the raw command is large
    ctl = ComputedTorque(model, goal, natural_frequency=10.0, saturation=limit)
    traj = simulate(model, ctl, 1.0, samples=201)
    assert traj.completed
    assert np.all(np.abs(traj.tau) <= limit)
    assert np.any(np.isclose(np.abs(traj.tau[:, 0]), limit[0]))  # it did saturate
    free = ComputedTorque(model, goal, natural_frequency=10.0)
    assert np.abs(free.force(0.0, np.zeros(5), np.zeros(5)))[0] > limit[0]


def test_saturation_from_the_robot_file_keeps_the_run_inside_its_force_limits():
    robot = _robot()
    forces = [30.0, 30.0, 1000.0, 15.0, 2.0]
    limited = replace(
        robot,
        links=tuple(
            replace(link, limits=Limits(force=f))
            for link, f in zip(robot.links, forces, strict=True)
        ),
    )
    model = compile_model(limited)
    assert np.array_equal(saturation_limits(limited, "robot"), forces)
    goal = np.array([1.0, -1.0, 0.2, 1.0, 0.05])
    raw = simulate(model, ComputedTorque(model, goal, natural_frequency=10.0), 1.0)
    assert raw.status == "force limit"  # unsaturated, the drives would be overloaded
    ctl = PDGravity(model, goal, kp=[100, 100, 5000, 50, 10], kd=[20, 20, 1000, 10, 2],
                    saturation="robot")  # fmt: skip
    traj = simulate(model, ctl, 1.0, samples=101)
    assert traj.completed
    assert np.all(np.abs(traj.tau) <= forces)
    assert saturation_limits(robot, "robot") is not None  # no limits: all inf
    assert np.all(np.isinf(saturation_limits(robot, "robot")))


def test_from_samples_reproduces_a_quintic_and_clamps_at_the_ends():
    rng = np.random.default_rng(1)
    coef = rng.normal(size=(6, 2))  # a quintic per joint

    def exact(t):
        powers = np.array([t**k for k in range(6)])
        d1 = np.array([k * t ** (k - 1) if k else 0.0 for k in range(6)])
        d2 = np.array([k * (k - 1) * t ** (k - 2) if k > 1 else 0.0 for k in range(6)])
        return powers @ coef, d1 @ coef, d2 @ coef

    t = np.array([0.0, 0.3, 0.5, 1.1, 1.5])
    samples = [np.array([exact(s)[i] for s in t]) for i in range(3)]
    ref = from_samples(t, *samples)
    for s in np.linspace(0, 1.5, 37):
        for got, want in zip(ref(s), exact(s), strict=True):
            assert np.allclose(got, want, rtol=1e-10, atol=1e-10)
    # clamped outside the samples: the end positions, held at rest
    for when, at in ((7.0, 1.5), (-1.0, 0.0)):
        q_d, qd_d, qdd_d = ref(when)
        assert np.allclose(q_d, exact(at)[0], rtol=1e-12)
        assert not np.any(qd_d) and not np.any(qdd_d)
    # velocities and accelerations from a spline when not given
    fine = np.linspace(0, 2, 201)
    spline = from_samples(fine, np.sin(fine)[:, None])
    assert np.allclose(spline(1.234)[1], np.cos(1.234), atol=1e-5)
    with pytest.raises(ValueError, match="increasing"):
        from_samples([0.0, 0.0], [[0.0], [1.0]])


def test_computed_torque_follows_a_sampled_reference_then_holds_its_end(mp5_compiled):
    t = np.linspace(0.0, 2.0, 401)
    samples = [np.array([sinusoid(s)[i] for s in t]) for i in range(3)]
    ref = from_samples(t, *samples)
    ctl = ComputedTorque(mp5_compiled, ref, natural_frequency=[20, 20, 30, 20, 20], damping=1.0)
    traj = simulate(mp5_compiled, ctl, 3.5, *_start(sinusoid), samples=351)
    assert traj.completed
    during = traj.t <= 2.0
    assert np.max(np.abs(ctl.tracking_error(traj)[during])) < 1e-6
    # against the analytic reference over the motion: the interpolation is that good
    assert np.max(np.abs(tracking_error(traj, sinusoid)[during])) < 1e-6
    # after the last sample the end point is held at rest, and reached
    assert np.max(np.abs(traj.q[-1] - samples[0][-1])) < 1e-6
    assert np.max(np.abs(traj.qd[-1])) < 1e-5
    summary = tracking_summary(traj, ref)
    assert len(summary["max"]) == 5 and summary["max_overall"] > 1e-3  # the stop at t = 2 s


def test_bad_gains_and_references_are_reported(mp5_compiled):
    with pytest.raises(ValueError, match="kp"):
        PDGravity(mp5_compiled, np.zeros(5), kp=[1, 2], kd=1.0)
    with pytest.raises(ValueError, match="negative"):
        ComputedTorque(mp5_compiled, np.zeros(5), natural_frequency=-1.0)
    with pytest.raises(ValueError, match="saturation"):
        PDGravity(mp5_compiled, np.zeros(5), kp=1, kd=1, saturation="motor")
    ctl = PDGravity(mp5_compiled, lambda t: (np.zeros(3), np.zeros(3), np.zeros(3)), kp=1, kd=1)
    with pytest.raises(ValueError, match="expected 5"):
        ctl.force(0.0, np.zeros(5), np.zeros(5))
    traj = simulate(mp5_compiled, ctl, 0.1, samples=3)
    assert traj.status == "force error"
