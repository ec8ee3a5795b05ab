"""Parameter sweeps (robomodel.studies.sweep): the points sampled as asked; every point of a
sweep equals `simulate` or `reach` with the same parameters set (to 1e-10); serial and
Dask-local runs give identical results; a failed point records its error and the others go
on; mistakes are refused naming the option."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from repo_paths import EXAMPLES

from robomodel.compiled.model import compile_model
from robomodel.description.robot_file import load_robot
from robomodel.description.variants import perturbed_robot
from robomodel.studies import sweep as sweep_module
from robomodel.studies.drive_forces import force_statistics
from robomodel.studies.reach import reach_forces
from robomodel.studies.simulation import simulate
from robomodel.studies.sweep import (
    ParameterRange,
    SweepError,
    SweepSpec,
    chunks,
    evaluate_chunk,
    model_and_inputs,
    run_chunks,
    sample_points,
)

FORCES = ("10*sin(t)", "5", "800", "sin(3*t)", "0")


def test_a_grid_has_every_combination_the_last_fastest():
    ranges = [ParameterRange.parse("m5=10:30:3"), ParameterRange.parse("a4=0.2:0.4:2")]
    points = sample_points(ranges, "grid")
    assert points.tolist() == [[10, 0.2], [10, 0.4], [20, 0.2], [20, 0.4], [30, 0.2], [30, 0.4]]
    assert ParameterRange.parse("m5=7").grid().tolist() == [7.0]
    assert ParameterRange.parse("m5=0:1").count == 5


@given(st.integers(2, 40), st.integers(0, 10**6))
@settings(max_examples=25, deadline=None)
def test_a_latin_hypercube_hits_every_stratum_once(points, seed):
    ranges = [ParameterRange("a", -1.0, 3.0), ParameterRange("b", 10.0, 20.0)]
    values = sample_points(ranges, "lhs", points=points, seed=seed)
    for k, r in enumerate(ranges):
        strata = np.floor((values[:, k] - r.lo) / (r.hi - r.lo) * points).astype(int)
        assert sorted(strata.tolist()) == list(range(points))
    again = sample_points(ranges, "lhs", points=points, seed=seed)
    assert np.array_equal(values, again)  # the same seed, the same points


def test_random_points_lie_in_the_ranges_and_repeat_with_the_seed():
    ranges = [ParameterRange("a", 2.0, 3.0)]
    values = sample_points(ranges, "random", points=500, seed=4)
    assert values.min() >= 2.0 and values.max() <= 3.0
    assert np.array_equal(values, sample_points(ranges, "random", points=500, seed=4))
    assert not np.array_equal(values, sample_points(ranges, "random", points=500, seed=5))


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("m5", "expected NAME=LO:HI:N"),
        ("m5=a:b", "not a number"),
        ("m5=1:2:x", "whole number"),
        ("m5=1:2:0", "at least 1"),
        ("m5=3:2", "below the lower"),
        ("m5=2:2:4", "between equal bounds"),
        ("m5=1:inf", "finite"),
        ("m5=1:2:3:4", "LO:HI:N"),
    ],
)
def test_a_bad_range_is_refused_naming_it(text, message):
    with pytest.raises(SweepError, match=message):
        ParameterRange.parse(text)


def test_a_bad_sweep_is_refused_naming_the_option(mp5_robot):
    m5 = (ParameterRange.parse("m5=10:30:3"),)
    with pytest.raises(SweepError, match="no parameter 'm55'.*did you mean 'm5'"):
        SweepSpec(mp5_robot, (ParameterRange.parse("m55=1:2:2"),), forces=FORCES)
    with pytest.raises(SweepError, match="^targets: give either forces"):
        SweepSpec(mp5_robot, m5)
    with pytest.raises(SweepError, match="^targets: give either forces"):
        SweepSpec(mp5_robot, m5, forces=FORCES, targets=((0.3, 0.2, 0.9),))
    with pytest.raises(SweepError, match="expected 5 values"):
        SweepSpec(mp5_robot, m5, forces=FORCES[:3])
    with pytest.raises(SweepError, match="metrics tool_error: needs targets"):
        SweepSpec(mp5_robot, m5, forces=FORCES, metrics=("tool_error",))
    with pytest.raises(SweepError, match="metrics energy_residual: needs forces"):
        SweepSpec(mp5_robot, m5, targets=((0.3, 0.2, 0.9),), metrics=("energy_residual",))
    with pytest.raises(SweepError, match="no metric 'peak'"):
        SweepSpec(mp5_robot, m5, forces=FORCES, metrics=("peak",))
    with pytest.raises(SweepError, match="^points: "):
        SweepSpec(mp5_robot, m5, forces=FORCES, sample="lhs")
    with pytest.raises(SweepError, match="a grid has the points of its ranges"):
        SweepSpec(mp5_robot, m5, forces=FORCES, points=10)
    with pytest.raises(SweepError, match="given twice"):
        SweepSpec(mp5_robot, m5 * 2, forces=FORCES)
    with pytest.raises(SweepError, match="^t_end: must be a positive time") as info:
        SweepSpec(mp5_robot, m5, forces=FORCES, t_end=0.0)
    assert info.value.argument == "t_end"  # the library names its argument, not an option


@pytest.fixture(scope="module")
def simulated():
    spec = SweepSpec(
        load_robot("mp5"),
        (ParameterRange.parse("m5=5:40:4"), ParameterRange.parse("a4=0.2:0.5:3")),
        forces=FORCES,
        t_end=1.0,
        samples=51,
    )
    model, table = model_and_inputs(spec)
    return spec, table, evaluate_chunk(spec, table)


def test_each_simulated_point_is_simulate_with_its_values_set(simulated):
    spec, table, result = simulated
    for k in (0, 11):  # the grid's corners (each folded build is seconds)
        m5, a4 = result["m5"][k], result["a4"][k]
        alone = simulate(load_robot("mp5", values={"m5": m5, "a4": a4}), list(FORCES), 1.0,
                         samples=51, progress=False)  # fmt: skip
        peak, rms = force_statistics(alone.t, alone.tau)
        assert result["status"][k] == "completed"
        for j in range(5):
            assert result[f"q{j + 1}_final"][k] == pytest.approx(alone.q[-1, j], abs=1e-10)
            assert result[f"qd{j + 1}_final"][k] == pytest.approx(alone.qd[-1, j], abs=1e-10)
            assert result[f"peak_Q{j + 1}"][k] == pytest.approx(peak[j], rel=1e-10, abs=1e-10)
            assert result[f"rms_Q{j + 1}"][k] == pytest.approx(rms[j], rel=1e-10, abs=1e-10)
        for i, axis in enumerate("xyz"):
            assert result[f"{axis}_final"][k] == pytest.approx(alone.tool[-1, i], abs=1e-10)
        # the energy balance W - (E(t) - E(0)) of the run alone, J
        residual = alone.work[-1] - (alone.T[-1] + alone.P[-1] - alone.T[0] - alone.P[0])
        assert result["energy_residual"][k] == pytest.approx(residual, abs=1e-9)
        assert abs(result["energy_residual"][k]) < 1e-6  # the integration error only


def test_serial_and_dask_local_give_identical_results(simulated):
    spec, table, whole = simulated
    for workers in (1, 2):
        got: dict[int, dict] = {}

        def keep(chunk, result, got=got) -> None:
            got[int(chunk[0])] = result

        run_chunks(spec, table, chunks(len(table["point"]), 5), keep, workers=workers)
        merged = {c: np.concatenate([got[k][c] for k in sorted(got)]) for c in spec.columns()}
        for c in spec.columns():
            if c in ("status", "message"):
                assert list(merged[c]) == list(whole[c])
            else:
                assert np.array_equal(merged[c], whole[c]), c


def test_each_reach_point_is_reach_with_its_values_set(mp5_robot):
    targets = ((0.3, 0.2, 0.9), (5.0, 5.0, 5.0))  # the second is out of reach, m
    spec = SweepSpec(mp5_robot, (ParameterRange.parse("payload=0:6:2"),), targets=targets,
                     t_end=1.5, samples=61)  # fmt: skip
    model, table = model_and_inputs(spec)
    result = evaluate_chunk(spec, table)
    assert list(result["status"]) == ["reached", "unreachable"] * 2
    assert "unreachable" in result["message"][1]
    assert np.isnan(result["peak_Q1"][1])
    tool = [float(x) for x in mp5_robot.resolved().tool_matrix()[:3, 3]]
    for k in (0, 2):
        alone = compile_model(perturbed_robot(mp5_robot, 1.0, payload=result["payload"][k],
                                              payload_at=tool))  # fmt: skip
        _, summary, plan, _ = reach_forces(alone, targets[0], duration=1.5, samples=61)
        assert result["tool_error"][k] == pytest.approx(summary["error"], abs=1e-10)
        for j in range(5):
            assert result[f"peak_Q{j + 1}"][k] == pytest.approx(
                summary["peak_force"][j], rel=1e-10, abs=1e-10
            )
            assert result[f"rms_Q{j + 1}"][k] == pytest.approx(
                summary["rms_force"][j], rel=1e-10, abs=1e-10
            )
            assert result[f"q{j + 1}_final"][k] == pytest.approx(plan.q[-1, j], abs=1e-10)
    assert result["peak_Q3"][2] > result["peak_Q3"][0]  # the lift carries 6 kg more


def test_a_point_that_fails_records_its_error_and_the_others_go_on(mp5_robot, monkeypatch):
    spec = SweepSpec(mp5_robot, (ParameterRange.parse("m5=10:30:3"),),
                     targets=((0.3, 0.2, 0.9),), t_end=1.0, samples=21)  # fmt: skip
    model, table = model_and_inputs(spec)
    real = sweep_module.points.reach_forces

    def flaky(model, target, **options):
        if model.parameter_values[0] == 20.0:
            raise RuntimeError("the drive caught fire")
        return real(model, target, **options)

    monkeypatch.setattr(sweep_module.points, "reach_forces", flaky)
    result = evaluate_chunk(spec, table)
    assert list(result["status"]) == ["reached", "error", "reached"]
    assert result["message"][1] == "RuntimeError: the drive caught fire"
    assert np.isnan(result["peak_Q1"][1]) and np.isfinite(result["peak_Q1"][2])


def test_workspace_targets_are_reachable_and_repeat_with_the_seed(mp5_robot):
    spec = SweepSpec(mp5_robot, (), workspace_targets=6, t_end=1.0, samples=21, seed=3)
    _, table = model_and_inputs(spec)
    _, again = model_and_inputs(spec)
    assert np.array_equal(table["x"], again["x"]) and len(table["x"]) == 6
    result = evaluate_chunk(spec, table)
    assert set(result["status"]) == {"reached"}
    assert np.max(result["tool_error"]) < 1e-9  # m


def test_a_point_whose_values_make_no_robot_is_an_error_the_others_go_on(tmp_path):
    # The hand's mass (w - 1)^2 - 0.05 kg is positive at both ends of w = 0..2 but negative
    # near w = 1: the corners pass the file's checks, the points inside do not.
    text = (EXAMPLES / "planar3.toml").read_text()
    text = text.replace("r = 0.02", "r = 0.02\nw = 0.0").replace(
        'mass = "m3"', 'mass = "(w - 1)^2 - 0.05"'
    )
    (tmp_path / "p3.toml").write_text(text)
    robot = load_robot(tmp_path / "p3.toml")
    spec = SweepSpec(robot, (ParameterRange.parse("w=0:2:5"),), forces=("0", "0", "0"),
                     t_end=0.2, samples=11, q0=(-1.5, 0.0, 0.0))  # fmt: skip
    _, table = model_and_inputs(spec)
    result = evaluate_chunk(spec, table)
    assert list(result["status"]) == ["completed", "completed", "error", "completed", "completed"]
    assert "link 3 'hand': mass must not be negative (got -0.05)" in result["message"][2]
    assert np.isnan(result["q1_final"][2]) and np.isfinite(result["q1_final"][1])
    # the rows of the good points are those the sweep gives without the bad one
    alone = evaluate_chunk(spec, {k: v[[0, 1]] for k, v in table.items()})
    assert np.array_equal(alone["q1_final"], result["q1_final"][:2])
