"""Many runs in one call (robomodel.studies.batch): each run of a batch is, bit for bit, the
run simulate gives it alone — adaptive and fixed steps, expressions and constants per run,
run-time parameters, Coulomb friction's stick and slip, a run stopped at a joint limit —
and what simulate refuses, a batch refuses."""

from __future__ import annotations

import threading
import time
from dataclasses import replace

import numpy as np
import pytest
import sympy as sp
from drives import with_drives
from repo_paths import EXAMPLES

from robomodel.compiled.model import compile_model
from robomodel.description.robot import Limits
from robomodel.description.robot_file import load_robot
from robomodel.studies.batch import simulate_batch
from robomodel.studies.forces import SimulationError
from robomodel.studies.simulation import simulate

FORCES = ["10*sin(t)", "5", "800", "sin(3*t)", "0.01*qd5"]


def assert_same_run(runs, k, alone) -> None:
    got = runs.trajectory(k)
    for name in ("t", "q", "qd", "qdd", "tau", "work", "T", "P", "tool"):
        assert np.array_equal(getattr(got, name), getattr(alone, name)), name
    assert got.status == alone.status
    assert got.message == alone.message
    assert got.stats["steps"] == alone.stats["steps"]


@pytest.fixture(scope="module")
def mp5_parametric():
    return compile_model(load_robot("mp5"), parameters=["m5", "a4"])


def test_each_run_is_the_run_alone(mp5_parametric):
    params = np.array([[10.0, 0.3], [20.0, 0.3], [40.0, 0.5]])  # kg, m
    q0 = np.array([[0, 0, 0.1, 0, 0], [0.2, 0, 0, 0, 0], [0, -0.3, 0, 0.5, 0]], dtype=float)
    runs = simulate_batch(mp5_parametric, FORCES, 0.8, q0, params=params, samples=41)
    assert len(runs) == 3
    for k in range(3):
        alone = simulate(mp5_parametric.at(params[k]), FORCES, 0.8, q0[k], samples=41,
                         progress=False)  # fmt: skip
        assert_same_run(runs, k, alone)
        assert runs.status_text(k) == "completed"


def test_runs_equal_simulate_with_the_values_set(mp5_parametric):
    # against builds with the values folded in (what `simulate --set` runs): round-off only
    params = np.array([[12.5, 0.25], [33.0, 0.41]])
    runs = simulate_batch(mp5_parametric, FORCES, 1.0, params=params, samples=11)
    for k, (m5, a4) in enumerate(params):
        folded = load_robot("mp5", values={"m5": m5, "a4": a4})
        alone = simulate(folded, FORCES, 1.0, samples=11, progress=False)
        got = runs.trajectory(k)
        assert np.max(np.abs(got.q - alone.q)) < 1e-10  # rad | m
        assert np.max(np.abs(got.qd - alone.qd)) < 1e-10  # rad/s | m/s
        assert np.max(np.abs(got.tau - alone.tau)) < 1e-9  # N·m | N


def test_constant_forces_per_run_and_fixed_steps():
    with pytest.warns(UserWarning):
        puma = compile_model(load_robot(EXAMPLES / "puma560.toml"))
    forces = np.array([[0.0] * 6, [5.0, 40.0, 10.0, 0.0, 0.5, 0.0], [-3.0, 0, 0, 1, 0, 0]])
    for dt in (None, 1e-3):
        runs = simulate_batch(puma, forces, 0.3, samples=31, dt=dt)
        for k in range(3):
            alone = simulate(puma, forces[k], 0.3, samples=31, dt=dt, progress=False)
            assert_same_run(runs, k, alone)


def test_coulomb_friction_sticks_and_slips_as_alone():
    robot = with_drives(load_robot("mp5"), seed=4)
    model = compile_model(robot)
    starts = np.array([[0.0] * 5, [0.1, 0.2, 0.0, -0.1, 0.0]])
    speeds = np.array([[0.0] * 5, [0.5, -0.5, 0.1, 0.3, 0.0]])
    runs = simulate_batch(model, [0.2, 30, 700, 0.1, 0], 0.5, starts, speeds, samples=21)
    for k in range(2):
        alone = simulate(model, [0.2, 30, 700, 0.1, 0], 0.5, starts[k], speeds[k], samples=21,
                         progress=False)  # fmt: skip
        assert_same_run(runs, k, alone)
    assert np.any(runs.raw["switches"] > 0)  # the friction modes did change


def test_a_run_stopped_at_a_limit_keeps_its_status_and_the_others_go_on():
    robot = load_robot("mp5")
    lift = robot.links[2]
    limited = replace(lift, limits=Limits(lower=-1.0, upper=0.05))  # m
    robot = replace(robot, links=(*robot.links[:2], limited, *robot.links[3:]))
    model = compile_model(robot, parameters=["m5"])
    params = np.array([[5.0], [200.0]])  # light: the lift rises into its limit; heavy: falls
    runs = simulate_batch(model, [0, 0, 800, 0, 0], 0.5, params=params, samples=11)
    assert runs.status_text(0) == "upper limit"
    assert runs.status_text(1) == "completed"
    for k in range(2):
        alone = simulate(model.at(params[k]), [0, 0, 800, 0, 0], 0.5, samples=11,
                         progress=False)  # fmt: skip
        assert_same_run(runs, k, alone)
    assert "q3" in runs.trajectory(0).message and "upper limit" in runs.trajectory(0).message


def test_two_batches_in_two_threads_give_their_own_results(mp5_parametric):
    # The batch integrator releases the GIL and keeps each thread's parameters apart: two
    # batches started together (a barrier), each long enough to overlap the other.
    params = {k: np.column_stack([np.linspace(5 + 20 * k, 40, 256), np.full(256, 0.3)])
              for k in (0, 1)}  # fmt: skip
    expected = {k: simulate_batch(mp5_parametric, FORCES, 2.0, params=params[k],
                                  samples=11).raw["y"] for k in (0, 1)}  # fmt: skip
    barrier, got, spans = threading.Barrier(2), {}, {}

    def work(k: int) -> None:
        barrier.wait()
        start = time.perf_counter()
        got[k] = simulate_batch(mp5_parametric, FORCES, 2.0, params=params[k], samples=11).raw["y"]
        spans[k] = (start, time.perf_counter())

    threads = [threading.Thread(target=work, args=(k,)) for k in (0, 1)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert max(s for s, _ in spans.values()) < min(e for _, e in spans.values())  # overlapped
    for k in (0, 1):
        assert np.array_equal(got[k], expected[k])


def test_what_a_batch_refuses(mp5_parametric):
    with pytest.raises(SimulationError, match="a Python function or a controller"):
        simulate_batch(mp5_parametric, lambda t, q, qd: np.zeros(5), 1.0)
    with pytest.raises(SimulationError, match="params: expected 2 values per run"):
        simulate_batch(mp5_parametric, FORCES, 1.0, params=np.zeros((3, 3)))
    with pytest.raises(
        SimulationError, match=r"params: expected 2 values per run for 3 runs, got shape \(2, 2\)"
    ):
        simulate_batch(mp5_parametric, FORCES, 1.0, np.zeros((3, 5)), params=np.ones((2, 2)))
    with pytest.raises(SimulationError, match="finite"):
        simulate_batch(mp5_parametric, FORCES, 1.0, params=[[np.nan, 0.3]])
    with pytest.raises(SimulationError, match="t_span"):
        simulate_batch(mp5_parametric, FORCES, -1.0)
    with pytest.raises(SimulationError, match="expected 5"):
        simulate_batch(mp5_parametric, [1, 2], 1.0)


def test_a_swept_friction_is_each_run_s_own():
    # Coulomb and viscous friction as run-time parameters, one of them swept through zero:
    # the stick and slip of each run follows its own coefficient, and a run whose friction
    # is zero keeps the friction-work state the kernels carry.
    robot = with_drives(load_robot("mp5"), seed=2, joints=(0,), armature=False)
    j = robot.links[0].joint
    params = {"c1": j.coulomb, "v1": j.viscous}
    joint = replace(j, coulomb=sp.Symbol("c1", real=True), viscous=sp.Symbol("v1", real=True))
    link = replace(robot.links[0], joint=joint)
    robot = replace(robot, links=(link, *robot.links[1:]),
                    parameters={**robot.parameters, **params})  # fmt: skip
    model = compile_model(robot, parameters=["c1", "v1"])
    values = np.array([[0.0, 0.0], [0.5, 0.2], [3.0, 1.0]])  # N·m, N·m·s/rad
    forces = ["2*sin(5*t)", 0, 700, 0, 0]
    start_speed = [0.1, 0, 0, 0, 0]  # rad/s: the column comes to rest against 3 N·m within the run
    runs = simulate_batch(model, forces, 0.6, qd0=start_speed, params=values, samples=31)
    for k in range(3):
        alone = simulate(model.at(values[k]), forces, 0.6, qd0=start_speed, samples=31,
                         progress=False)  # fmt: skip
        assert_same_run(runs, k, alone)
        c1, v1 = values[k]
        folded = simulate(robot.with_parameters(values={"c1": c1, "v1": v1}), forces, 0.6,
                          qd0=start_speed, samples=31, progress=False)  # fmt: skip
        assert np.max(np.abs(alone.q - folded.q)) < 1e-9  # rad | m
    assert runs.raw["switches"][2] > 0 and runs.raw["switches"][0] == 0
