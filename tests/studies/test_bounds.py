"""Runs that cannot finish or outgrow memory end in bounded time with a status that says why
(issue 13 §1, §3): the step budget (forces of 1e12 on mp5, masses of 1e-12), the bounded
history of a fine fixed step, overflow told apart from a mass matrix that is not positive
definite (q̇0 = 1e308, masses of 1e300), and a fuzz over extreme forces, states and masses.

Every run here is bounded by its budget: each test takes a few seconds at most."""

from __future__ import annotations

import re
import time
import tomllib
from dataclasses import replace
from functools import cache

import numpy as np
import pytest
import sympy as sp
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from robomodel.compiled.integrator import Status
from robomodel.compiled.model import compile_model
from robomodel.description.robot_file import catalog_path, load_robot, parse_robot
from robomodel.description.validation import RobotFileError
from robomodel.studies.forces import SimulationError
from robomodel.studies.simulation import (
    DEFAULT_MAX_STEPS,
    DEFAULT_MAX_STEPS_PYTHON,
    simulate,
)

PAPER_FORCES = [6000, 1000, 700, 900, 0.01]
STATUSES = {s.text for s in Status}


def _mp5_with_masses(folder, mass: str):
    """mp5 with every link mass ``mass`` (kg), written as a robot file in ``folder``."""
    text = catalog_path("mp5").read_text(encoding="utf-8")
    text = re.sub(r"^(m\d) = [0-9.]+", lambda m: f"{m.group(1)} = {mass}", text, flags=re.M)
    text = text.replace('name = "mp5"', f'name = "mp5_masses_{mass}"')
    path = folder / f"mp5_{mass}.toml"
    path.write_text(text, encoding="utf-8")
    return load_robot(path)


def _assert_history_ends_at_the_stop(traj) -> None:
    """The history is kept up to the stop: finite, increasing, its last sample at t_stop."""
    assert traj.t.size >= 2
    assert np.all(np.diff(traj.t) > 0)
    assert np.all(np.isfinite(traj.q)) and np.all(np.isfinite(traj.qd))
    assert traj.t[-1] == traj.stats["t_stop"]


@cache
def _pendulum2():
    return compile_model(load_robot("pendulum2"))


# -- the step budget ------------------------------------------------------------------------


def test_forces_of_1e12_on_mp5_stop_at_the_default_budget(mp5_compiled):
    """The issue's run (past 90 s before): the default budget, 10^6 steps, in seconds."""
    start = time.perf_counter()
    traj = simulate(mp5_compiled, [1e12] * 5, 1.0, progress=False)
    assert time.perf_counter() - start < 10.0
    assert traj.status == "step budget"
    assert traj.stats["steps"] + traj.stats["rejected_steps"] == DEFAULT_MAX_STEPS
    assert traj.stats["t_stop"] < 1e-2  # nowhere near the end
    assert "the step budget of 1,000,000 steps ran out" in traj.message
    assert "too fast to follow" in traj.message and "under forces up to 1e12 N·m" in traj.message
    step = float(re.search(r"step size fell to (\S+) s", traj.message).group(1))
    assert step == pytest.approx(traj.stats["last_step"], rel=5e-3) and step < 1e-8
    _assert_history_ends_at_the_stop(traj)
    # The samples before the stop are the ones asked for (1001 over [0, 1] s).
    assert np.allclose(traj.t[:-1], np.linspace(0, 1, 1001)[: traj.t.size - 1])


@pytest.mark.parametrize("engine", ["c", "python"])
def test_an_explicit_budget_stops_both_engines_alike(mp5_compiled, engine):
    traj = simulate(mp5_compiled, [1e12] * 5, 1.0, progress=False, engine=engine, max_steps=3000)
    assert traj.status == "step budget" and traj.settings["max_steps"] == 3000
    assert traj.stats["steps"] + traj.stats["rejected_steps"] <= 3000
    assert "3,000 steps ran out" in traj.message and "too fast" in traj.message
    _assert_history_ends_at_the_stop(traj)


@pytest.mark.parametrize(
    ("forces", "engine", "budget"),
    [
        ([0.0, 0.0], "c", DEFAULT_MAX_STEPS),
        (["sin(t)", 0.0], "c", DEFAULT_MAX_STEPS),  # compiled to C
        (lambda t, q, qd: np.zeros(2), "c", DEFAULT_MAX_STEPS_PYTHON),  # called back
        ([0.0, 0.0], "python", DEFAULT_MAX_STEPS_PYTHON),
    ],
    ids=["constant", "expression", "callable", "python-engine"],
)
def test_python_in_the_loop_has_a_tenth_of_the_budget(forces, engine, budget):
    """50-300 µs a step with Python in the loop, 1-10 µs in C: both defaults stop a run
    that cannot finish within seconds to half a minute."""
    traj = simulate(_pendulum2(), forces, 0.1, [0.5, 0], engine=engine, progress=False)
    assert traj.completed and traj.settings["max_steps"] == budget


def test_masses_of_1e12_kg_stop_at_the_budget(tmp_path):
    """Links of a picogram under the paper's forces: accelerations of 1e15 and more."""
    model = compile_model(_mp5_with_masses(tmp_path, "1e-12"))
    start = time.perf_counter()
    traj = simulate(model, PAPER_FORCES, 1.0, progress=False, max_steps=200_000)
    assert time.perf_counter() - start < 5.0
    assert traj.status == "step budget" and "too fast to follow" in traj.message
    accel = float(re.search(r"accelerates at (\S+) ", traj.message).group(1))
    assert abs(accel) > 1e14  # 6000 N·m on 1e-12 kg·m²-sized inertias
    _assert_history_ends_at_the_stop(traj)


def test_a_stiff_controller_is_named_stiff(mp5_compiled):
    """A PD law with a gain of 1e12 1/s²: the steps sit at DOP853's stability limit
    (Hairer's test), |λ| = sqrt(kp) = 1e6 1/s."""
    kp, kd = 1e12, 2e6

    def pd(t, q, qd):
        return -kp * (q - 0.1) - kd * qd

    inertia = np.diag(mp5_compiled.mass_matrix(np.zeros(5)))  # the law per unit of M
    traj = simulate(mp5_compiled, lambda t, q, qd: inertia * pd(t, q, qd), 1.0,
                    progress=False, max_steps=3000, limits=False)  # fmt: skip
    assert traj.status == "step budget"
    assert "the motion is stiff" in traj.message
    rate = float(re.search(r"eigenvalue of about (\S+) 1/s", traj.message).group(1))
    assert 1e5 < rate < 1e8


# -- Coulomb friction: stick and slip -------------------------------------------------------


@cache
def _pendulum2_coulomb(coulomb: str):
    """pendulum2 with Coulomb friction ``coulomb`` (N·m) on both joints, nothing else."""
    robot = load_robot("pendulum2")
    c = sp.Rational(coulomb)
    links = tuple(replace(link, joint=replace(link.joint, coulomb=c)) for link in robot.links)
    return compile_model(replace(robot, links=links, name=f"pendulum2_coulomb_{coulomb}"))


@pytest.mark.parametrize("engine", ["c", "python"])
def test_a_joint_that_sticks_is_followed_in_few_steps(engine):
    """The run that crawled: pendulum2 with 0.5 N·m of Coulomb friction, its lower joint
    sticking from t ≈ 1 s on and off. Stick and slip take a step each; the history is the
    Filippov solution, which RK4 with 10 µs steps approaches to its O(dt) chatter."""
    model = _pendulum2_coulomb("1/2")
    start = time.perf_counter()
    traj = simulate(model, [0, 0], 5.0, [1, 0], engine=engine, progress=False)
    assert time.perf_counter() - start < 2.0
    assert traj.completed, traj.message
    assert traj.stats["steps"] < 500 and traj.stats["friction_switches"] >= 4
    stuck = (traj.qd[:, 1] == 0.0) & (traj.t > 0)  # exactly: no chatter (at t = 0 it slips)
    assert 100 < np.count_nonzero(stuck) < 900 and np.all(traj.qdd[stuck, 1] == 0.0)
    assert traj.relative_energy_residual < 1e-9  # the work of friction is the mode's
    fine = simulate(model, [0, 0], 5.0, [1, 0], dt=1e-5, progress=False)
    assert np.max(np.abs(traj.q[-1] - fine.q[-1])) < 1e-4
    assert np.max(np.abs(traj.qd[-1] - fine.qd[-1])) < 1e-4
    other = simulate(model, [0, 0], 5.0, [1, 0], engine="python" if engine == "c" else "c",
                     progress=False)  # fmt: skip
    assert np.max(np.abs(traj.q - other.q)) < 1e-9


def test_a_pendulum_that_comes_to_rest_stays_where_friction_holds_it():
    """2 N·m of Coulomb friction: the swing dies out and both joints stick at a q where the
    gravity torques are within it, q̇ = 0 exactly; the steps then grow to the end."""
    model = _pendulum2_coulomb("2")
    traj = simulate(model, [0, 0], 20.0, [1, 0], progress=False)
    assert traj.completed and traj.stats["steps"] < 200
    assert np.all(traj.qd[-100:] == 0.0) and np.all(traj.q[-100:] == traj.q[-1])
    assert np.all(np.abs(model.gravity(traj.q[-1])) <= 2.0)
    assert abs(traj.q[-1, 0]) > 1e-3  # held off the bottom, not slid down to it


def test_the_budget_says_when_a_joint_sticks():
    """Where the steps still had to follow a sticking joint's chatter, the message says so:
    Filippov's condition at the last state (friction turns the joint back either way)."""
    from robomodel.studies import stop_reasons

    model = _pendulum2_coulomb("2")
    q = np.array([0.05, -0.05])
    raw = {"t_stop": 1.0, "h": 1e-12, "steps": 10, "rejected": 5}
    arrays = tuple(np.array([x]) for x in (q, [0.0, 1e-13], [0.0, 0.0], [0.0, 0.0]))
    settings = {"t_span": [0.0, 5.0], "max_steps": 15}
    text = stop_reasons.budget_reason(model, raw, settings, arrays)
    assert re.search(r": q[12] sticks: its velocity \S+ rad/s chatters", text)
    assert "Coulomb friction (2 N·m) holds it" in text and "fixed step (dt)" in text
    moving = tuple(np.array([x]) for x in (q, [1.0, -1.0], [0.0, 0.0], [0.0, 0.0]))
    text = stop_reasons.budget_reason(model, raw, settings, moving)
    assert "sticks" not in text and "too fast to follow" in text


# -- memory: the kept samples are bounded -----------------------------------------------


def test_a_fine_fixed_step_is_decimated_to_the_default_bound():
    """2·10^6 RK4 steps keep one sample every 3 (10^6 at most), and say so."""
    traj = simulate(_pendulum2(), [0, 0], 2.0, [0.5, 0], dt=1e-6, progress=False)
    assert traj.completed, traj.message
    assert traj.t.size <= 10**6 and traj.t.size == 1 + -(-2_000_000 // 3)
    assert traj.settings["every"] == 3 and traj.t[-1] == 2.0
    assert "kept one sample every 3 of 2,000,000 steps" in traj.message
    assert traj.summary()["settings"]["decimated"] in traj.message


@pytest.mark.parametrize("engine", ["c", "python"])
def test_decimation_keeps_the_samples_of_every_kth_step(engine):
    model = _pendulum2()
    kept = simulate(model, [0, 0], 0.2, [0.5, 0], dt=1e-4, max_samples=101, engine=engine,
                    progress=False)  # fmt: skip
    asked = simulate(model, [0, 0], 0.2, [0.5, 0], dt=1e-4, every=20, progress=False)
    assert kept.settings["every"] == 20 and kept.t.size == 101
    assert np.allclose(kept.t, asked.t, rtol=0, atol=1e-15)
    assert np.max(np.abs(kept.q - asked.q)) <= 1e-12


def test_the_compiled_integrator_bounds_its_rows_by_itself():
    """Called directly with every=1 and 10^5 steps, it keeps max_samples rows at most."""
    model = _pendulum2()
    if model.integrator is None:
        pytest.skip("no C compiler: no compiled integrator")
    inf = np.full(2, np.inf)
    raw = model.integrator(
        y0=np.array([0.5, 0, 0, 0, 0.0]), t_eval=np.array([0.0]), t_end=1.0, rtol=1e-10,
        atol=1e-12, max_step=np.inf, first_step=0.0, dt=1e-5, every=1, force=np.zeros(2),
        force_kind=0, lower=-inf, upper=inf, velocity=inf, force_limit=inf, progress=None,
        progress_steps=64, max_samples=1000,
    )  # fmt: skip
    assert raw["status"] == Status.COMPLETED and raw["steps"] == 100_000
    assert len(raw["t"]) <= 1000 and raw["every"] == 101 and raw["t"][-1] == 1.0


def test_a_fixed_step_run_stops_at_an_explicit_budget():
    traj = simulate(_pendulum2(), [0, 0], 1.0, [0.5, 0], dt=1e-3, max_steps=250,
                    progress=False)  # fmt: skip
    assert traj.status == "step budget" and traj.stats["steps"] == 250
    assert traj.t[-1] == pytest.approx(0.25, abs=1e-12) and traj.t.size == 251
    assert "0.75 s before the end" in traj.message


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"dt": 1e-300}, "cannot advance"),
        ({"dt": 1e-12}, "needs 1,000,000,000,000 steps"),
        ({"samples": 2_000_001, "max_samples": 2_000_000}, "more than max_samples"),
        ({"max_steps": 0}, "max_steps"),
        ({"max_steps": 1.5}, "max_steps"),
        ({"max_samples": 1}, "max_samples"),
    ],
)
def test_runs_that_cannot_be_bounded_are_refused(kwargs, message):
    with pytest.raises(SimulationError, match=message):
        simulate(_pendulum2(), [0, 0], 1.0, progress=False, **kwargs)


# -- overflow is not a mass matrix that is not positive definite -------------------------


@pytest.mark.parametrize("engine", ["c", "python"])
def test_an_initial_velocity_of_1e308_is_an_overflow(mp5_compiled, engine):
    traj = simulate(mp5_compiled, [0] * 5, 1.0, qd0=[1e308] * 5, engine=engine, progress=False)
    assert traj.status == "non-finite state"
    assert "the velocity of q1 reached 1e308 rad/s: the state overflowed" in traj.message
    assert "positive definite" not in traj.message
    assert traj.t.size == 1 and np.all(np.isfinite(traj.qd))


def test_masses_of_1e300_kg_are_refused_naming_the_field(tmp_path):
    """Masses of 1e300: M's entries are representable, but products of the model (M's
    factorization, a mass times a squared length and rate) are not; the file is refused in
    one line per field instead of answering inf where it could (issue 25)."""
    with pytest.raises(RobotFileError) as caught:
        _mp5_with_masses(tmp_path, "1e300")
    first = caught.value.messages[0]
    assert "link 1 'column', field 'mass': too large (1e+300)" in first


def test_a_mass_matrix_that_is_not_positive_definite_says_where():
    """A link with neither mass nor inertia: M is singular at every q (refused where the
    robot is read for a study; the library's simulate reports it)."""
    data = {
        "name": "massless_tip",
        "links": [
            {"name": "a", "joint": "q1", "transform": "Rz(q1)", "mass": 1.0,
             "com": [0.5, 0, 0], "inertia": [0.1, 0.1, 0.1, 0, 0, 0]},
            {"name": "b", "joint": "q2", "transform": "Tx(1) Rz(q2)", "mass": 0.0,
             "com": [0, 0, 0], "inertia": [0, 0, 0, 0, 0, 0]},
        ],
    }  # fmt: skip
    try:
        robot = parse_robot(data, source="massless.toml")
    except ValueError:
        pytest.skip("the reader refuses a joint that moves nothing")
    traj = simulate(compile_model(robot), [1.0, 0.0], 1.0, progress=False)
    assert traj.status == "singular mass matrix"
    assert "not positive definite at q1 = 0, q2 = 0" in traj.message
    assert "overflow" not in traj.message


# -- fuzz: every run ends, in bounded time, with a known status ----------------------------


def _extreme(low: int = -300, high: int = 300):
    """Floats of any size and sign: ±10^k for k in [low, high], and 0."""
    return st.one_of(
        st.just(0.0),
        st.builds(lambda s, k, m: s * m * 10.0**k, st.sampled_from([-1.0, 1.0]),
                  st.integers(low, high), st.floats(1.0, 9.99)),
    )  # fmt: skip


@pytest.fixture(scope="module")
def fuzz_models(mp5_compiled):
    """mp5, and pendulum2 with bobs of 1e-12, 1 and 1e12 kg (each the mass of both)."""
    models = {"mp5": mp5_compiled, "pendulum2 1": _pendulum2()}
    data = tomllib.loads(catalog_path("pendulum2").read_text(encoding="utf-8"))
    for mass in ("1e-12", "1e12"):
        data["parameters"].update(m1=float(mass), m2=float(mass))
        data["name"] = f"pendulum2_bobs_{mass}"
        robot = parse_robot(data, source=f"pendulum2_bobs_{mass}.toml")
        models[f"pendulum2 {mass}"] = compile_model(robot)
    return models


@settings(max_examples=40, deadline=5000, suppress_health_check=[HealthCheck.too_slow])
@given(
    which=st.sampled_from(["pendulum2 1", "pendulum2 1e-12", "pendulum2 1e12", "mp5"]),
    engine=st.sampled_from(["c", "python"]),
    data=st.data(),
)
def test_extreme_runs_end_in_bounded_time_with_a_known_status(fuzz_models, which, engine,
                                                              data):  # fmt: skip
    """Forces and initial states of any size and sign (±10^-300 to ±10^300), light and
    heavy bobs, adaptive and fixed steps: every run ends within its budget of 2000 steps,
    with a known status, its history finite or the status saying it is not."""
    model = fuzz_models[which]
    n = model.n
    forces = data.draw(st.lists(_extreme(), min_size=n, max_size=n), label="forces")
    q0 = data.draw(st.lists(_extreme(-300, 3), min_size=n, max_size=n), label="q0")
    qd0 = data.draw(st.lists(_extreme(), min_size=n, max_size=n), label="qd0")
    dt = data.draw(st.sampled_from([None, None, 1e-3]), label="dt")
    start = time.perf_counter()
    traj = simulate(model, forces, 0.5, q0, qd0, dt=dt, engine=engine, max_steps=2000,
                    samples=51, progress=False)  # fmt: skip
    assert time.perf_counter() - start < 4.0
    assert traj.status in STATUSES and traj.message
    assert traj.t.size >= 1 and np.all(np.diff(traj.t) > 0) and traj.t[-1] <= 0.5
    finite = np.all(np.isfinite(traj.q)) and np.all(np.isfinite(traj.qd))
    assert finite or traj.status == "non-finite state"  # finite, or flagged
    if traj.status == "completed":
        assert traj.t[-1] == 0.5 and finite
    if traj.status == "non-finite state":
        assert "overflow" in traj.message or "non-finite" in traj.message
    assert "positive definite" not in traj.message or traj.status == "singular mass matrix"
