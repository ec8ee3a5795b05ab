"""The implicit integrator: ``simulate(..., method="radau")`` with the exact Jacobian of the
state derivative (robomodel.studies.state_jacobian), for stiff closed loops."""

from __future__ import annotations

import json
from functools import cache

import numpy as np
import pytest
from cli_runner import run_cli
from drives import with_drives
from robots import random_robot, random_robot_data

from robomodel.compiled.model import compile_model
from robomodel.description.robot_file import load_robot, parse_robot
from robomodel.studies import control
from robomodel.studies.forces import SimulationError, forces_from, with_model_terms
from robomodel.studies.reach import reach
from robomodel.studies.simulation import simulate
from robomodel.studies.state_jacobian import integration_method, state_jacobian

GOAL = np.array([0.3, -0.2, 0.05, 0.4, 0.01])  # mp5: rad, rad, m, rad, m
STIFF_PD = "1e10*(0.5 - q1) - 2e5*qd1, 1e10*(-0.3 - q2) - 2e5*qd2"
"""A PD law on pendulum2 (unit masses and rods): natural frequencies about 1e5 rad/s."""


@cache
def _drives_arm():
    """A random 3-link arm with viscous and Coulomb friction and rotors (W_f carried)."""
    return compile_model(with_drives(random_robot(11, 3), seed=3))


@cache
def _pendulum():
    return compile_model(load_robot("pendulum2"))


def _state_derivative(model, force, t, y):
    """ẏ = (q̇, q̈, q̇·Q[, q̇·F]) as the Python engine evaluates it (Coulomb's sign as it comes)."""
    n = model.n
    q, qd = y[:n], y[n : 2 * n]
    tau = np.asarray(force(t, q, qd), dtype=float)
    rates = [qd, model.forward_dynamics(q, qd, tau), [qd @ tau]]
    if model.carries_friction_work:
        rates.append([qd @ model.friction(qd)])
    return np.concatenate(rates)


def _central_differences(model, force, t, y, step=1e-6):
    width = len(y)
    out = np.zeros((width, width))
    for j in range(2 * model.n):
        up, down = y.copy(), y.copy()
        h = step * max(1.0, abs(y[j]))
        up[j] += h
        down[j] -= h
        out[:, j] = (
            _state_derivative(model, force, t, up) - _state_derivative(model, force, t, down)
        ) / (2 * h)
    return out


def _exact(model, forces, force, t, y, clip=None):
    n = model.n
    jac, note = state_jacobian(model, forces, clip)
    q, qd = y[:n], y[n : 2 * n]
    tau = np.asarray(force(t, q, qd), dtype=float)
    friction = model.friction(qd) if model.carries_friction_work else None
    return jac(t, q, qd, tau, tau, friction), note


def _row_relative(a, b):
    """The largest difference of each row over that row's largest entry (1 where all zero)."""
    scale = np.maximum(np.max(np.abs(b), axis=1), 1e-300)
    return float(np.max(np.max(np.abs(a - b), axis=1) / np.where(scale > 1e-12, scale, 1.0)))


def _state(model, seed):
    """A random state, every |q̇_i| ≥ 0.2 (Coulomb's sign stays put under the differences)."""
    rng = np.random.default_rng(seed)
    n = model.n
    q = rng.uniform(-1.0, 1.0, n)
    qd = rng.uniform(0.2, 1.0, n) * rng.choice([-1.0, 1.0], n)
    tail = [0.0, 0.0] if model.carries_friction_work else [0.0]
    return np.concatenate([q, qd, tail])


def _reference(t):
    """A smooth motion about GOAL (rad | m, rad/s | m/s, rad/s² | m/s²)."""
    s = np.sin(2 * t)
    return GOAL * (1 + 0.1 * s), GOAL * 0.2 * np.cos(2 * t), -GOAL * 0.4 * s


def _controllers(model):
    n = model.n
    goal = np.linspace(0.2, -0.3, n)

    def ref(t):
        return goal * (1 + 0.1 * np.sin(t)), goal * 0.1 * np.cos(t), -goal * 0.1 * np.sin(t)

    return {
        "computed torque": control.ComputedTorque(model, ref, natural_frequency=1e3),
        "PD + gravity": control.PDGravity(model, ref, kp=np.full(n, 400.0), kd=np.full(n, 30.0)),
    }


# -- the Jacobian against central differences of the state derivative -----------------------


@pytest.mark.parametrize("which", ["mp5", "drives"])
@pytest.mark.parametrize("law", ["computed torque", "PD + gravity"])
def test_controller_jacobian_equals_central_differences(which, law, mp5_compiled):
    model = mp5_compiled if which == "mp5" else _drives_arm()
    ctl = _controllers(model)[law]
    for seed in range(3):
        y = _state(model, seed)
        exact, note = _exact(model, ctl, ctl.force, 0.3, y)
        assert note.startswith("exact")
        assert _row_relative(exact, _central_differences(model, ctl.force, 0.3, y)) < 1e-6


def test_expression_jacobian_is_symbolic_with_the_model_terms(mp5_compiled):
    model = mp5_compiled
    forces = [
        "g1 + 300*(0.2 - q1) - 20*qd1 + 5*sin(t)*qd2",
        "h2 + 100*(-0.1 - q2) - qd2*qd1",
        "g3 + 4000*(0.05 - q3) - 400*qd3",
        "50*cos(q4)*q2 - 3*qd4",
        "abs(qd5) + 10*(0.01 - q5)",
    ]
    force = with_model_terms(forces_from(forces, model.robot), model).value
    for seed in range(3):
        y = _state(model, seed)
        exact, note = _exact(model, forces, force, 0.7, y)
        assert "expressions" in note
        assert _row_relative(exact, _central_differences(model, force, 0.7, y)) < 1e-6


def test_callable_and_constant_forces(mp5_compiled):
    model = mp5_compiled

    def law(t, q, qd):
        return 500 * np.sin(q) - 30 * qd + np.array([0, 0, 700, 0, 0])

    y = _state(model, 4)
    exact, note = _exact(model, law, law, 0.0, y)
    assert "central differences" in note  # no jacobian(): said so
    assert _row_relative(exact, _central_differences(model, law, 0.0, y)) < 1e-6
    const = [10.0, -5.0, 700.0, 1.0, 0.0]
    exact, note = _exact(model, const, lambda t, q, qd: np.array(const), 0.0, y)
    assert note == "exact (constant forces)"
    assert (
        _row_relative(exact, _central_differences(model, lambda t, q, qd: np.array(const), 0.0, y))
        < 1e-6
    )


def test_a_clipped_drive_has_a_zero_row(mp5_compiled):
    model = mp5_compiled
    ctl = control.ComputedTorque(
        model, GOAL, natural_frequency=1e3, saturation=[1e9, 1e9, 10.0, 1e9, 1e9]
    )
    y = _state(model, 1)
    exact, _ = _exact(model, ctl, ctl.force, 0.0, y)
    dq, dqd = ctl.jacobian(0.0, y[:5], y[5:10])
    assert np.all(dq[2] == 0) and np.all(dqd[2] == 0) and np.any(dq[0] != 0)
    assert _row_relative(exact, _central_differences(model, ctl.force, 0.0, y)) < 1e-6


# -- stiff closed loops ---------------------------------------------------------------------


def test_stiff_loop_finishes_with_radau_where_dop853_runs_out_of_steps(mp5_compiled):
    ctl = control.ComputedTorque(mp5_compiled, _reference, natural_frequency=1e5)
    q0 = GOAL + 1e-3  # off the reference: a transient of time constant 1e-5 s first
    explicit = simulate(mp5_compiled, ctl, 0.5, q0, samples=11, max_steps=2000)
    assert explicit.status == "step budget"
    assert "an eigenvalue of about" in explicit.message
    implicit = simulate(mp5_compiled, ctl, 0.5, q0, samples=11, max_steps=2000, method="radau")
    assert implicit.status == "completed", implicit.message
    assert implicit.settings["method"] == "radau"
    assert implicit.settings["integrator"].startswith("Radau")
    assert implicit.settings["jacobian"].startswith("exact")
    assert implicit.stats["steps"] < 1500  # DOP853 would need ω T / 6 ≈ 8 300
    assert implicit.stats["jacobian_evaluations"] < 50  # the Jacobian is kept between steps
    # the exact model: after the transient the loop follows the reference to round-off
    assert np.max(np.abs(ctl.tracking_error(implicit)[1:])) < 1e-9


def test_radau_equals_a_tiny_step_explicit_run(mp5_compiled):
    ctl = control.ComputedTorque(mp5_compiled, _reference, natural_frequency=1e5)
    q0, qd0 = GOAL + 1e-3, np.full(5, -0.01)
    times = np.array([0.0, 1e-5, 2e-5, 5e-5, 1e-4, 1e-3, 0.01, 0.03])  # through the transient
    ref = simulate(mp5_compiled, ctl, 0.03, q0, qd0, t_eval=times, max_step=2e-6)
    assert ref.status == "completed"
    got = simulate(mp5_compiled, ctl, 0.03, q0, qd0, t_eval=times, method="radau")
    assert got.status == "completed"
    assert np.max(np.abs(got.q - ref.q)) < 1e-9  # rad | m
    assert np.max(np.abs(got.qd - ref.qd)) < 1e-6 * np.max(np.abs(ref.qd))  # the transient's
    assert abs(got.work[-1] - ref.work[-1]) < 1e-6 * max(1.0, abs(ref.work[-1]))


def test_stiff_force_expressions_against_dop853_in_c():
    model = _pendulum()
    q0 = [0.5, -0.3]  # at the set point, where gravity pulls it off by g/Kp: a transient
    ref = simulate(model, STIFF_PD, 0.05, q0, samples=6, max_step=1e-6)  # forces in C: fast
    assert ref.settings["engine"] == "c" and ref.status == "completed"
    got = simulate(model, STIFF_PD, 0.05, q0, samples=6, method="radau")
    assert got.status == "completed" and got.stats["steps"] < ref.stats["steps"] / 20
    assert got.settings["jacobian"] == (
        "exact (the dynamics' derivatives, the force expressions' own)"
    )
    assert np.max(np.abs(got.q - ref.q)) < 1e-9
    assert np.max(np.abs(got.qd - ref.qd)) < 1e-6


def test_friction_that_sticks_is_followed_by_radau_as_by_dop853():
    model = _drives_arm()  # Coulomb friction: small forces leave joints stuck
    forces = ["0.5*sin(3*t)", "0.2", "-0.3*cos(t)"]
    a = simulate(model, forces, 1.0, samples=11, limits=False)
    b = simulate(model, forces, 1.0, samples=11, limits=False, method="radau")
    assert a.status == b.status == "completed"
    assert b.stats["friction_switches"] == a.stats["friction_switches"]
    assert np.max(np.abs(a.q - b.q)) < 1e-6
    assert b.relative_energy_residual < 1e-6


def test_radau_stops_at_the_limits_where_dop853_does():
    data = random_robot_data(5, 2)
    data["gravity"] = [0.0, 0.0, 0.0]
    data["links"][0]["limits"] = {"velocity": 0.5, "upper": 0.2}
    model = compile_model(parse_robot(data, source="limited.toml"))
    for forces, status in (([5.0, 0.0], "velocity limit"), (["-2*qd1 + 1", 0.0], "upper limit")):
        a = simulate(model, forces, 5.0)
        b = simulate(model, forces, 5.0, method="radau")
        assert a.status == b.status == status, b.message
        assert abs(b.t[-1] - a.t[-1]) < 1e-8  # located on the dense output, as DOP853's
        assert b.message.split(":")[0] == a.message.split(":")[0]
    budget = simulate(model, [5.0, 0.0], 5.0, method="radau", max_steps=3, limits=False)
    assert budget.status == "step budget" and budget.stats["steps"] == 3


def test_method_and_dt():
    assert integration_method(None, None) == "dop853"
    assert integration_method(None, 0.01) == "rk4"
    for method, dt, said in [
        ("rk4", None, "rk4 is the fixed step"),
        ("radau", 0.01, "radau is adaptive"),
        ("euler", None, "must be one of dop853, radau, rk4"),
    ]:
        with pytest.raises(SimulationError, match=said) as caught:
            integration_method(method, dt)
        assert caught.value.argument == "method"
    with pytest.raises(SimulationError, match="'c' has no Radau"):
        simulate(_pendulum(), [0, 0], 0.1, method="radau", engine="c")


# -- the command line -----------------------------------------------------------------------


def test_cli_simulate_method(tmp_path):
    code, out, err = run_cli(
        "simulate",
        "pendulum2",
        "--forces",
        STIFF_PD,
        "--t-end",
        0.05,
        "--samples",
        6,
        "--q0",
        "0.5,-0.3",
        "--method",
        "radau",
    )
    assert code == 0, err
    summary = json.loads(out)
    assert summary["settings"]["method"] == "radau"
    assert summary["status"] == "completed"
    code, _, err = run_cli("simulate", "pendulum2", "--forces", "0,0", "--method", "rk4")
    assert code == 2 and "--method: rk4 is the fixed step" in err
    code, _, err = run_cli(
        "simulate", "pendulum2", "--forces", "0,0", "--method", "dop853", "--dt", "0.01"
    )
    assert code == 2 and "--method: dop853 is adaptive" in err
    code, out, err = run_cli(
        "simulate",
        "pendulum2",
        "--forces",
        "0,0",
        "--t-end",
        0.1,
        "--method",
        "rk4",
        "--dt",
        "0.01",
    )
    assert code == 0 and json.loads(out)["settings"]["method"] == "rk4"


@pytest.mark.slow
def test_the_issue_case_reach_omega_1e6_with_radau(tmp_path):
    """reach mp5 with computed torque at ω = 1e6 rad/s: refused with DOP853, done with Radau
    (issue 27: it ran 24 s into its step budget), following the plan to round-off."""
    robot = load_robot("mp5")
    result = reach(
        robot,
        [0.1, 0.25, 0.7],
        controller="computed-torque",
        natural_frequency=1e6,
        method="radau",
        path="joint",
        profile="quintic",
    )
    loop = result.summary["closed_loop"]
    assert loop["status"] == "completed", loop["message"]
    assert loop["steps"] < 5000
    assert loop["tracking"]["max_overall"] < 1e-9
    code, _, err = run_cli(
        "reach",
        "mp5",
        "--to",
        "0.1,0.25,0.7",
        "--control",
        "computed-torque",
        "--omega",
        "1e6",
        "--method",
        "radau",
        "--out",
        tmp_path / "r",
        "--no-plots",
    )
    assert code == 0, err
    written = json.loads((tmp_path / "r" / "reach.json").read_text())
    assert written["closed_loop"]["method"] == "radau"
    assert written["closed_loop"]["status"] == "completed"


@pytest.mark.slow
def test_the_issue_case_equals_a_tiny_step_explicit_run():
    """ω = 1e6 rad/s off the plan's start: Radau against DOP853's 6e-6 s steps over 10 ms."""
    model = compile_model(load_robot("mp5"))
    ctl = control.ComputedTorque(model, _reference, natural_frequency=1e6)
    q0 = GOAL + 1e-4
    times = np.array([0.0, 1e-6, 3e-6, 1e-5, 1e-4, 1e-3, 0.01])
    ref = simulate(model, ctl, 0.01, q0, t_eval=times, max_step=5e-7)
    got = simulate(model, ctl, 0.01, q0, t_eval=times, method="radau")
    assert ref.status == got.status == "completed"
    assert np.max(np.abs(got.q - ref.q)) < 1e-9
    assert np.max(np.abs(got.qd - ref.qd)) < 1e-6 * np.max(np.abs(ref.qd))


def test_the_reach_reference_is_the_plan(mp5_compiled):
    """reach's controllers follow the plan through a Horner evaluation of its pieces (the
    equations of motion call it at every evaluation): plan.at to round-off, clamped."""
    from robomodel.studies import planning
    from robomodel.studies.reach import plan_reference

    q1 = np.array([0.4, -0.8, 0.1, -0.8, 0.0])
    for plan in (
        planning.quintic(np.zeros(5), q1, 2.0),
        planning.trapezoid(np.zeros(5), q1, v_max=1.0, a_max=2.0),
        planning.JointTrajectory.from_samples(
            *(lambda p: (p.t, p.q, p.qd, p.qdd))(planning.quintic(np.zeros(5), q1, 1.0, samples=7))
        ),
    ):
        reference = plan_reference(plan)
        for t in np.concatenate([[-0.5, 0.0], np.linspace(0.0, plan.duration, 37), [9.0]]):
            want = plan.at(min(max(t, 0.0), plan.duration))
            got = reference(t)
            for a, b, scale in zip(got, want, (plan.q, plan.qd, plan.qdd), strict=True):
                assert np.max(np.abs(a - b)) <= 1e-13 * np.max(np.abs(scale))
        assert np.all(reference(plan.duration)[1] == 0)  # at rest at the end: exactly
