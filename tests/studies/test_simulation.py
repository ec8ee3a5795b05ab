"""Simulation: against an independent integration (scipy with Pinocchio's ABA), the paper's
closed forms, energy conservation and balance, the fixed-step integrator, guardrails, failing
forces and input errors; with joint friction and rotors, the balance with the work of
friction."""

from __future__ import annotations

from dataclasses import replace
from functools import cache
from pathlib import Path

import numpy as np
import pytest
from drives import friction, with_drives
from robots import random_robot, random_robot_data
from scipy.integrate import solve_ivp

from robomodel.compiled.model import compile_model
from robomodel.description.robot_file import load_robot, parse_robot
from robomodel.studies.forces import SimulationError
from robomodel.studies.simulation import simulate

pin = pytest.importorskip("pinocchio")
from pinocchio_builder import pinocchio_model  # noqa: E402

PAPER_FORCES = [6000, 1000, 700, 900, 0.01]


@cache
def _random(seed, n):
    return compile_model(random_robot(seed, n))


def _reference(model, forces, t_end, t_eval, q0, qd0):
    """scipy's DOP853 with Pinocchio's ABA as the right-hand side: nothing of ours."""
    pm, _ = pinocchio_model(model.robot)
    pd = pm.createData()
    n = model.n
    tau = np.asarray(forces, dtype=float)

    def rhs(t, y):
        return np.concatenate([y[n:], pin.aba(pm, pd, y[:n], y[n:], tau)])

    y0 = np.concatenate([q0, qd0])
    sol = solve_ivp(rhs, (0, t_end), y0, method="DOP853", rtol=1e-12, atol=1e-12, t_eval=t_eval)
    assert sol.success
    return sol.y.T


@pytest.mark.parametrize(
    ("which", "forces", "t_end"),
    [("mp5", [10, 5, 700, 2, 0.01], 2.0), ((6, 5), [0.5, -0.3, 0.2, 0.1, 0.0], 1.0),
     ((0, 7), [0.2] * 7, 1.0), ((5, 2), [1.0, -2.0], 2.0)],
    ids=str,
)  # fmt: skip
def test_trajectory_matches_scipy_with_pinocchio(mp5_compiled, which, forces, t_end):
    model = mp5_compiled if which == "mp5" else _random(*which)
    rng = np.random.default_rng(7)
    q0, qd0 = rng.uniform(-0.5, 0.5, size=(2, model.n))
    traj = simulate(model, forces, t_end, q0, qd0, samples=21, rtol=1e-12, atol=1e-12)
    assert traj.completed, traj.message
    ref = _reference(model, forces, t_end, traj.t, q0, qd0)
    ours = np.hstack([traj.q, traj.qd])
    scale = max(1.0, float(np.max(np.abs(ref))))
    assert np.max(np.abs(ours - ref)) <= 1e-8 * scale


def test_paper_closed_forms_hold_in_simulation(mp5_compiled):
    traj = simulate(mp5_compiled, PAPER_FORCES, 1.0, samples=51)
    t = traj.t
    assert np.max(np.abs(traj.q[:, 2] - 0.095 * t**2)) < 1e-9  # q3 = (Q3 - m g)/(2 m) t²
    assert np.max(np.abs(traj.q[:, 4] - 0.05 * t**2)) < 1e-9  # q5 = Q5/(2 J5) t²
    # First integral found by the reductions: 0.45 (q1 + q2) = 50 t² (from equations 2 - 4).
    assert np.max(np.abs(0.45 * (traj.q[:, 0] + traj.q[:, 1]) - 50 * t**2)) < 1e-6


def test_energy_is_conserved_without_forces_or_gravity():
    robot = replace(random_robot(6, 5), gravity=(0, 0, 0))
    model = compile_model(robot)
    rng = np.random.default_rng(3)
    traj = simulate(model, [0] * 5, 10.0, rng.uniform(-1, 1, 5), rng.uniform(-1, 1, 5))
    assert traj.completed
    e = traj.energy
    assert np.max(np.abs(e - e[0])) <= 1e-9 * abs(e[0])
    assert np.max(np.abs(traj.work)) == 0.0


def test_energy_balance_holds_under_forces():
    traj = simulate(_random(0, 7), ["0.3*sin(t)", 0.1, 0, "-0.2*qd4", 0, 0.05, 0], 3.0)
    assert traj.completed
    assert traj.relative_energy_residual < 1e-8
    rough = simulate(_random(0, 7), ["0.3*sin(t)", 0.1, 0, "-0.2*qd4", 0, 0.05, 0], 3.0, rtol=1e-5)
    assert traj.relative_energy_residual < rough.relative_energy_residual


def test_fixed_step_rk4_is_fourth_order(mp5_compiled):
    model = mp5_compiled
    ref = simulate(model, [10, 5, 700, 2, 0.01], 1.0, samples=2, rtol=1e-13, atol=1e-13)
    errors = []
    for dt in (0.02, 0.01):
        fixed = simulate(model, [10, 5, 700, 2, 0.01], 1.0, dt=dt)
        assert fixed.t.size == round(1.0 / dt) + 1
        errors.append(np.max(np.abs(fixed.q[-1] - ref.q[-1])))
    assert 12 < errors[0] / errors[1] < 20  # 2⁴ = 16


def test_fixed_step_holds_the_controller_output_over_each_step(mp5_compiled):
    calls = []

    def sampled(t, q, qd):
        calls.append(t)
        return np.array([np.floor(t * 10) / 10, 0, 0, 0, 0])

    traj = simulate(mp5_compiled, sampled, 0.5, dt=0.1)
    assert np.allclose(calls, np.arange(6) * 0.1)  # once per step: a 10 Hz controller
    assert np.allclose(traj.tau[:, 0], np.floor(traj.t * 10 + 1e-9) / 10)


def _limited(limits: dict, link: int = 0):
    data = random_robot_data(5, 2)
    data["gravity"] = [0.0, 0.0, 0.0]
    data["links"][link]["limits"] = limits
    return compile_model(parse_robot(data, source="limited.toml"))


@pytest.mark.parametrize("engine", ["c", "python"])
def test_velocity_limit_stops_the_run_and_keeps_the_history(engine):
    model = _limited({"velocity": 0.5})
    traj = simulate(model, [5.0, 0.0], 5.0, engine=engine)
    assert traj.status == "velocity limit"
    assert "q1" in traj.message and "0.5 rad/s" in traj.message
    assert traj.t[-1] < 5.0 and traj.t.size > 2
    assert np.all(np.abs(traj.qd[:-1, 0]) <= 0.5)
    assert 0.5 < abs(traj.qd[-1, 0]) < 0.5 * (1 + 1e-9)  # located at the limit
    assert simulate(model, [5.0, 0.0], 5.0, limits=False).completed


def test_position_limits_stop_the_run():
    upper = simulate(_limited({"lower": -0.1, "upper": 0.2}), [5.0, 0.0], 5.0)
    assert upper.status == "upper limit" and "upper limit 0.2 rad" in upper.message
    lower = simulate(_limited({"lower": -0.1, "upper": 0.2}), [-5.0, 0.0], 5.0)
    assert lower.status == "lower limit"


def test_force_limit_stops_at_the_start():
    traj = simulate(_limited({"force": 2.0}), [5.0, 0.0], 1.0)
    assert traj.status == "force limit" and traj.t.size == 1
    assert "5 N*m" in traj.message.replace("·", "*") or "5 N" in traj.message


@pytest.mark.parametrize("engine", ["c", "python"])
def test_a_failing_force_function_is_reported(mp5_compiled, engine):
    def bad(t, q, qd):
        if t > 0.3:
            raise RuntimeError("sensor lost")
        return np.zeros(5)

    traj = simulate(mp5_compiled, bad, 1.0, engine=engine)
    assert traj.status == "force error"
    assert "sensor lost" in traj.message
    assert 0.3 - 1e-6 < traj.stats["t_stop"] <= 0.3 + 1e-9  # closed in on the failure
    assert traj.t[-1] <= 0.3


@pytest.mark.parametrize("engine", ["c", "python"])
def test_a_non_finite_force_is_reported(mp5_compiled, engine):
    traj = simulate(mp5_compiled, lambda t, q, qd: np.full(5, np.nan if t > 0.5 else 0.0), 1.0,
                    engine=engine)  # fmt: skip
    assert traj.status == "force error" and "nan" in traj.message.lower()


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"forces": [1, 2, 3]}, "expected 5 values"),
        ({"forces": ["6000*sin(t", 0, 0, 0, 0]}, "Q1"),
        ({"forces": ["qq1", 0, 0, 0, 0]}, "did you mean"),
        ({"q0": [0, 0]}, "q0: expected 5 values"),
        ({"t_span": -1.0}, "end time"),
        ({"rtol": 0.0}, "rtol"),
        ({"dt": -0.1}, "dt"),
        ({"t_eval": [0.5, 0.2]}, "t_eval"),
    ],
)
def test_bad_input_gives_a_clear_error(mp5_compiled, kwargs, message):
    args = {"forces": PAPER_FORCES, "t_span": 1.0} | kwargs
    with pytest.raises(SimulationError, match=message):
        simulate(mp5_compiled, args.pop("forces"), args.pop("t_span"), **args)


def test_progress_bar_only_when_asked(mp5_compiled, capsys):
    simulate(mp5_compiled, PAPER_FORCES, 1.0, progress=False)
    assert capsys.readouterr().err == ""
    simulate(mp5_compiled, PAPER_FORCES, 1.0, progress=True)
    assert "simulating" in capsys.readouterr().err


# -- joint friction and rotor inertia ------------------------------------------------------

PLANAR3 = Path(__file__).resolve().parents[2] / "examples" / "planar3.toml"


@cache
def _planar3_drives():
    """planar3 with Coulomb friction and rotors besides viscous friction on every joint."""
    return compile_model(with_drives(load_robot(PLANAR3), 1))


@pytest.mark.parametrize(("engine", "dt"), [("c", None), ("python", None), ("c", 1e-3)])
def test_friction_takes_out_the_energy_the_balance_accounts_for(engine, dt):
    """No input: E(t) falls, W_f = ∫ q̇·F dt grows, and E(t) + W_f(t) stays E(0) to the
    integrator's tolerance (rtol 1e-10: 1e-9 of the energies; RK4 at 1 ms: 1e-9 too)."""
    model = _planar3_drives()
    traj = simulate(model, [0, 0, 0], 2.0, [0, 0, 0], [1, -1, 2], samples=201, dt=dt,
                    engine=engine, limits=False)  # fmt: skip
    assert traj.completed, traj.message
    e, lost, scale = traj.energy, traj.friction_work, traj.energy_scale
    assert np.all(np.diff(e) < 0) and np.all(np.diff(lost) > 0)
    assert np.max(np.abs(traj.work)) == 0.0
    assert np.max(np.abs(e + lost - e[0])) <= 1e-9 * scale
    assert traj.relative_energy_residual <= 1e-9
    # Without the work of friction the same run would report an energy error of 30 %.
    assert np.max(np.abs(traj.work - (e - e[0]))) > 0.25 * scale
    assert traj.energy_csv().splitlines()[0] == "t,T,P,E,W,Wf,residual"
    summary = traj.summary()
    assert summary["energy"]["friction_work_final"] == float(lost[-1])
    assert summary["units"]["Wf"] == "J"


@pytest.mark.parametrize("which", [(6, 5), (5, 2)], ids=str)
def test_trajectory_with_drives_matches_scipy_with_pinocchio(which):
    """The reference: scipy's DOP853 on Pinocchio's ABA (armature in its model) with
    τ - F(q̇), F written out in the test from the robot's fields."""
    robot = with_drives(random_robot(*which), which[0])
    model, n = compile_model(robot), robot.dof
    pm, _ = pinocchio_model(model.robot)
    pd = pm.createData()
    tau = np.full(n, 0.3)
    rng = np.random.default_rng(7)
    q0, qd0 = rng.uniform(-0.5, 0.5, size=(2, n))
    traj = simulate(model, tau, 1.0, q0, qd0, samples=21, rtol=1e-12, atol=1e-12, limits=False)
    assert traj.completed, traj.message

    def rhs(t, y):
        return np.concatenate([y[n:], pin.aba(pm, pd, y[:n], y[n:], tau - friction(robot, y[n:]))])

    sol = solve_ivp(rhs, (0, 1.0), np.concatenate([q0, qd0]), method="DOP853", rtol=1e-12,
                    atol=1e-12, t_eval=traj.t)  # fmt: skip
    assert sol.success
    ref = sol.y.T
    scale = max(1.0, float(np.max(np.abs(ref))))
    assert np.max(np.abs(np.hstack([traj.q, traj.qd]) - ref)) <= 1e-9 * scale
    assert traj.relative_energy_residual < 1e-10


def test_a_robot_without_friction_keeps_its_energy_columns(mp5_compiled):
    traj = simulate(mp5_compiled, PAPER_FORCES, 0.1, samples=3)
    assert traj.friction_work is None
    assert traj.energy_csv().splitlines()[0] == "t,T,P,E,W,residual"
    assert "friction_work_final" not in traj.summary()["energy"]


@pytest.fixture(scope="module")
def ur5():
    from repo_paths import EXAMPLES

    return compile_model(load_robot(EXAMPLES / "ur5.toml"))


# The arm upright (gravity held at ~0), a PD law per joint that steps q2 by 0.5 rad: it asks
# Q2 = 200 N·m at t = 0, beyond the UR5's 150 N·m.
_UP = np.array([0.0, -1.5708, 0.0, -1.5708, 0.0, 0.0])
_GOAL = _UP + np.array([0.0, 0.5, 0.0, 0.0, 0.0, 0.0])
_PD = [f"400*({g}-q{i + 1}) - 60*qd{i + 1}" for i, g in enumerate(_GOAL)]
_LIMITS = np.array([150.0, 150.0, 150.0, 28.0, 28.0, 28.0])  # N·m, examples/ur5.toml


def _clipped_pd(q, qd):
    return np.clip(400 * (_GOAL - q) - 60 * qd, -_LIMITS, _LIMITS)


@pytest.mark.parametrize("engine", ["c", "python"])
def test_saturate_clips_the_drives_where_the_limit_would_stop_the_run(ur5, engine):
    stopped = simulate(ur5, _PD, 0.6, _UP, engine=engine)
    assert stopped.status == "force limit" and stopped.t[-1] == 0.0
    traj = simulate(ur5, _PD, 0.6, _UP, saturate=True, engine=engine, samples=61, rtol=1e-11)
    assert traj.completed, traj.message
    assert traj.settings["saturate"] is True
    law = np.array([_clipped_pd(q, qd) for q, qd in zip(traj.q, traj.qd, strict=True)])
    np.testing.assert_allclose(traj.tau, law, rtol=0, atol=1e-9)
    assert np.max(np.abs(traj.tau[:, 1])) == pytest.approx(150.0)  # it did saturate
    # the motion: scipy with Pinocchio's ABA under the same clipped law
    pm, _ = pinocchio_model(ur5.robot)
    pd = pm.createData()

    def rhs(t, y):
        q, qd = y[:6], y[6:]
        return np.concatenate([qd, pin.aba(pm, pd, q, qd, _clipped_pd(q, qd))])

    y0 = np.concatenate([_UP, np.zeros(6)])
    sol = solve_ivp(rhs, (0, 0.6), y0, method="DOP853", rtol=1e-12, atol=1e-12, t_eval=traj.t)
    assert sol.success
    assert np.max(np.abs(np.hstack([traj.q, traj.qd]) - sol.y.T)) <= 1e-7
    # without limits there is nothing to clip at
    free = simulate(ur5, _PD, 0.6, _UP, saturate=True, limits=False, engine=engine, samples=61)
    assert free.completed and np.max(np.abs(free.tau[:, 1])) > 150.0


def test_a_long_span_gets_a_budget_that_scales_and_a_short_budget_says_so(ur5):
    # A run of ordinary steps is not "too fast to follow": the default budget grows with
    # the span (issue 25: 10 000 s stopped at 1 070 s), and a budget that is too small for
    # the span says how many steps the span needs.
    pd = [f"400*({g}-q{i + 1}) - 60*qd{i + 1}" for i, g in enumerate(_GOAL)]
    short = simulate(ur5, pd, 200.0, _UP, saturate=True, max_steps=3000, samples=11)
    assert short.status == "step budget"
    assert "with ordinary steps of" in short.message and "the span needs about" in short.message
    assert "too fast" not in short.message
    long = simulate(ur5, pd, 200.0, _UP, saturate=True, samples=11)
    assert long.completed, long.message
    assert long.settings["max_steps"] == 2 * 10**6  # twice the 100 s budget


def test_force_laws_may_use_the_model_gravity_and_bias(ur5):
    # PD plus gravity compensation, written as a user would (issue 24): against scipy with
    # Pinocchio's own gravity in the law and its ABA for the motion
    q_star = np.array([0.3, -1.2, 1.1, -0.6, 0.4, 0.2])
    law = [f"g{i + 1} + 100*({q_star[i]}-q{i + 1}) - 20*qd{i + 1}" for i in range(6)]
    q0 = q_star + np.array([0.05, -0.04, 0.03, 0.0, -0.02, 0.01])
    traj = simulate(ur5, law, 0.5, q0, samples=26, rtol=1e-11)
    assert traj.completed, traj.message
    pm, _ = pinocchio_model(ur5.robot)
    pd = pm.createData()

    def rhs(t, y):
        q, qd = y[:6], y[6:]
        tau = pin.computeGeneralizedGravity(pm, pd, q) + 100 * (q_star - q) - 20 * qd
        return np.concatenate([qd, pin.aba(pm, pd, q, qd, tau)])

    y0 = np.concatenate([q0, np.zeros(6)])
    sol = solve_ivp(rhs, (0, 0.5), y0, method="DOP853", rtol=1e-12, atol=1e-12, t_eval=traj.t)
    assert np.max(np.abs(np.hstack([traj.q, traj.qd]) - sol.y.T)) <= 1e-7
    # Q = h(q, q̇) cancels every term but M q̈: the joints move at constant velocity
    qd0 = np.array([0.4, -0.3, 0.2, 0.5, -0.6, 0.7])
    coast = simulate(ur5, [f"h{i + 1}" for i in range(6)], 0.5, q0, qd0, samples=11, rtol=1e-12)
    assert coast.completed, coast.message
    np.testing.assert_allclose(coast.q, q0 + np.outer(coast.t, qd0), rtol=0, atol=1e-8)


def test_simulate_command_saturates_on_request(tmp_path):
    import json

    from cli_runner import run_cli
    from repo_paths import EXAMPLES

    args = ["simulate", EXAMPLES / "ur5.toml", "--forces", ",".join(_PD)]
    args += ["--t-end", "0.3", "--q0", ",".join(str(v) for v in _UP), "--samples", "31"]
    code, out, err = run_cli(*args)
    assert code == 1 and "force limit" in err  # stopped at t = 0
    code, out, err = run_cli(*args, "--saturate")
    assert code == 0, err
    summary = json.loads(out)
    assert summary["status"] == "completed"
