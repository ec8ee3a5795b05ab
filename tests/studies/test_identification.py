"""Identification from data (issue 15, parts 3 and 4): reading and preparing a log, least
squares on the base parameters, the physically consistent option, the identified robot file,
and the closed loop on simulated data — a robot with friction driven along a sum-of-sines
motion, identified starting from a file whose masses and inertias are 20 % off."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from drives import with_drives

from robomodel.compiled.model import compile_model
from robomodel.description.robot_file import load_robot
from robomodel.description.variants import perturbed_robot
from robomodel.numeric.newton_euler_numeric import Chain
from robomodel.numeric.regressor_numeric import Regressor
from robomodel.reports.identification_report import write_identification
from robomodel.studies.identification.estimation import identify, pseudo_inertia
from robomodel.studies.identification.measurements import (
    MeasurementError,
    measurements_from_arrays,
    read_measurements,
    regressor_samples,
)
from robomodel.studies.simulation import simulate

PLANAR3 = Path(__file__).parents[2] / "examples" / "planar3.toml"
QUANTUM = 2.0**-16  # rad: a 16-bit encoder step


def fourier(t: np.ndarray, n: int, seed: int, *, base: float = 0.2, harmonics: int = 4,
            amplitude: float = 0.5) -> tuple[np.ndarray, np.ndarray, np.ndarray]:  # fmt: skip
    """A finite Fourier series per joint (the excitation trajectories' form): q, q̇, q̈."""
    rng = np.random.default_rng(seed)
    q, qd, qdd = (np.zeros((t.size, n)) for _ in range(3))
    for j in range(n):
        for k in range(1, harmonics + 1):
            w = 2 * np.pi * base * k
            a, b = rng.normal(0.0, amplitude / k, 2)
            s, c = np.sin(w * t), np.cos(w * t)
            q[:, j] += a * s + b * c
            qd[:, j] += w * (a * c - b * s)
            qdd[:, j] -= w * w * (a * s + b * c)
    return q, qd, qdd


def off_by_20_percent(robot):
    """The file identification starts from: masses and inertias 20 % off, friction too."""
    start = perturbed_robot(robot, [1.2, 0.8, 1.2, 0.8, 1.2, 0.8][: robot.dof])
    y = Regressor(start)
    return start, y


def write_log(path: Path, t, q, tau, qd=None, qdd=None) -> Path:
    n = q.shape[1]
    cols = {"t": t[:, None], "q": q, "tau": tau, "qd": qd, "qdd": qdd}
    header, data = [], []
    for name, x in cols.items():
        if x is None:
            continue
        header += [name] if name == "t" else [f"{name}{j}" for j in range(1, n + 1)]
        data.append(x)
    rows = [",".join(header)] + [",".join(repr(float(v)) for v in r) for r in np.hstack(data)]
    path.write_text("\n".join(rows) + "\n", encoding="utf-8")
    return path


@pytest.fixture(scope="module")
def planar3():
    return load_robot(PLANAR3)


@pytest.fixture(scope="module")
def planar3_model(planar3):
    return compile_model(planar3)


def test_closed_loop_through_simulate_noise_free(planar3, planar3_model, tmp_path):
    """Simulated with friction (viscous) under a tracking controller, written as a log,
    identified from the 20 %-off file: the identified file's torques equal the true ones
    to 1e-6 on another trajectory."""
    model = planar3_model

    rng = np.random.default_rng(11)
    w = 2 * np.pi * 0.2 * np.arange(1, 5)  # rad/s: four harmonics of 0.2 Hz
    a, b = rng.normal(0.0, 0.5 / np.arange(1, 5), (2, 3, 4))  # rad, per joint and harmonic

    def reference(t):
        s, c = np.sin(w * t), np.cos(w * t)
        return a @ s + b @ c, a @ (w * c) - b @ (w * s), -(a @ (w * w * s) + b @ (w * w * c))

    def force(t, q, qd):  # computed torque: the error obeys ë + 10 ė + 25 e = 0
        qr, qdr, qddr = reference(t)
        return model.inverse_dynamics(q, qd, qddr + 25 * (qr - q) + 10 * (qdr - qd))

    q0, qd0, _ = reference(0.0)
    t = np.arange(0.0, 6.0, 2e-3)
    traj = simulate(model, force, (0.0, 6.0), q0, qd0, t_eval=t, progress=False)
    assert traj.status == "completed", traj.message
    assert np.max(np.abs(traj.qd)) > 0.5  # it moved
    log = write_log(tmp_path / "log.csv", traj.t, traj.q, traj.tau, traj.qd, traj.qdd)
    start, _ = off_by_20_percent(planar3)
    result = identify(start, read_measurements(log, dof=3), method="wls")
    truth = result.base.values(Regressor(planar3).values)
    assert np.max(np.abs(result.estimates - truth)) < 1e-7 * np.max(np.abs(truth))
    files = write_identification(result, tmp_path / "out", formats=("png",))
    names = {p.relative_to(tmp_path / "out").as_posix() for p in files}
    assert {"identified.json", "identified.toml", "prediction.csv", "report.md",
            "report.html", "figures/tau.png"} <= names  # fmt: skip
    summary = json.loads((tmp_path / "out" / "identified.json").read_text())
    assert summary["base"]["count"] == result.base.count == len(summary["base"]["estimates"])
    assert summary["samples"] == t.size and summary["method"] == "wls"
    assert len(summary["residual_rms"]) == 3 and max(summary["residual_rms"]) < 1e-6
    prediction = np.loadtxt(tmp_path / "out" / "prediction.csv", delimiter=",", skiprows=1)
    assert prediction.shape == (t.size, 7)
    assert np.allclose(prediction[:, 1:4], prediction[:, 4:], atol=1e-6)
    identified = load_robot(tmp_path / "out" / "identified.toml")
    assert identified.dof == 3
    tt = np.linspace(0.0, 5.0, 200)
    q, qd, qdd = fourier(tt, 3, seed=99, base=0.3)
    expected = model.inverse_dynamics(q, qd, qdd)
    got = compile_model(identified).inverse_dynamics(q, qd, qdd)
    assert np.max(np.abs(got - expected)) < 1e-6 * np.max(np.abs(expected))
    # ... where the file it started from was off by far more.
    chain = Chain.from_robot(start)
    before = np.array([chain.inverse_dynamics(*x) for x in zip(q, qd, qdd, strict=True)])
    off = np.max(np.abs(before - expected), axis=0) / np.max(np.abs(expected), axis=0)
    assert np.max(off) > 0.1


@pytest.mark.parametrize("method", ["ols", "wls"])
def test_noise_free_with_drives(method):
    """mp5 (a prismatic lift among revolute joints) with viscous and Coulomb friction and
    rotors: exact data identifies a file whose inverse dynamics match on other states."""
    true = with_drives(load_robot("mp5"), seed=3)
    y = Regressor(true)
    t = np.arange(0.0, 5.0, 0.01)
    q, qd, qdd = fourier(t, 5, seed=5, amplitude=0.3)
    tau = y(q, qd, qdd) @ y.values
    start, _ = off_by_20_percent(true)
    result = identify(start, measurements_from_arrays(t, q, tau, qd, qdd), method=method)
    # 15 inertial, fv and fc of each joint, Ia of joints 2-4 (Ia1 and Ia5 act only with
    # the link inertias Iyy1 and Ixx5 about the same axes, and fold into them)
    assert result.base.count == 15 + 5 + 5 + 3
    q2, qd2, qdd2 = fourier(t[:100], 5, seed=8, base=0.35, amplitude=0.3)
    chains = Chain.from_robot(true), Chain.from_robot(result.identified)
    states = list(zip(q2, qd2, qdd2, strict=True))
    expected, got = (np.array([c.inverse_dynamics(*x) for x in states]) for c in chains)
    assert np.max(np.abs(got - expected)) < 1e-6 * np.max(np.abs(expected))
    assert np.all(result.deviations < 1e-6 * np.maximum(1.0, np.abs(result.estimates)))


@pytest.fixture(scope="module")
def noisy_log(planar3):
    """10 s at 1 kHz: positions quantised to 2^-16 rad, torques with 1 % noise, no rates."""
    y = Regressor(planar3)
    t = np.arange(0.0, 10.0, 1e-3)
    q, qd, qdd = fourier(t, 3, seed=1, base=0.1, harmonics=5)
    tau = y(q, qd, qdd) @ y.values
    rng = np.random.default_rng(7)
    noise = 0.01 * np.std(tau, axis=0)
    errors = noise * rng.standard_normal(tau.shape)
    data = measurements_from_arrays(t, np.round(q / QUANTUM) * QUANTUM, tau + errors)
    # The noise as the estimate sees it: through the same filter (4 Hz) as the torques.
    seen = regressor_samples(measurements_from_arrays(t, np.zeros_like(q), errors), cutoff=4.0).tau
    return data, noise, np.sqrt(np.mean(seen**2, axis=0))


@pytest.mark.parametrize("method", ["ols", "wls"])
def test_quantised_and_noisy(planar3, planar3_model, noisy_log, method):
    """Rates derived from quantised positions, 1 % torque noise: the residual near the noise
    level, the true base parameters within 3 stated deviations, and the identified robot's
    torques on another trajectory within the noise level of the true ones."""
    data, noise, filtered = noisy_log
    start, _ = off_by_20_percent(planar3)
    result = identify(start, data, method=method, cutoff=4.0)
    assert result.samples.derived and result.samples.cutoff == 4.0
    assert result.fit_samples < result.samples.size / 100  # decimated to about 2 × 4 Hz
    # Near the noise level: the torque noise through the filter, and the differentiated
    # encoder steps on top (they show on joint 3, whose torques are smallest).
    assert np.all(result.residual_rms < 2.0 * filtered) and np.all(filtered < 0.2 * noise)
    truth = result.base.values(Regressor(planar3).values)
    z = (result.estimates - truth) / result.deviations
    assert np.max(np.abs(z)) < 3.0, z
    # Without decimation the same data claim deviations 10 times smaller, and miss by 20 σ.
    well_seen = [result.base.names.index(k) for k in ("mx1", "Izz1", "mx2", "Izz2", "fv1")]
    assert np.all(result.relative_deviations[well_seen] < 2.0)  # %
    tt = np.linspace(0.0, 5.0, 500)
    q, qd, qdd = fourier(tt, 3, seed=21, base=0.15, harmonics=4)
    expected = planar3_model.inverse_dynamics(q, qd, qdd)
    chain = Chain.from_robot(result.identified)
    got = np.array([chain.inverse_dynamics(*x) for x in zip(q, qd, qdd, strict=True)])
    assert np.all(np.sqrt(np.mean((got - expected) ** 2, axis=0)) < noise)


def test_consistent_where_least_squares_is_not(planar3, noisy_log):
    """planar3 has no Coulomb friction: its noisy least-squares estimates fall on both sides
    of zero. The consistent fit keeps every friction ≥ 0, masses > 0 and the pseudo-inertias
    positive semi-definite, and fits about as well."""
    data, _, _ = noisy_log
    start, _ = off_by_20_percent(planar3)
    plain = identify(start, data, method="ols", cutoff=4.0, consistent=False)
    fc = [plain.base.names.index(f"fc{j}") for j in (1, 2, 3)]
    assert np.min(plain.estimates[fc]) < 0  # non-physical: negative dry friction
    result = identify(start, data, method="ols", cutoff=4.0, consistent=True)
    pi = result.parameters
    assert np.all(pi[30:] >= 0)
    for i in range(3):
        link = pi[10 * i : 10 * i + 10]
        assert link[0] > 0
        j = pseudo_inertia(link)
        assert np.min(np.linalg.eigvalsh(j)) >= -1e-12 * np.max(np.abs(j))
    assert np.allclose(result.estimates, result.base.values(pi), rtol=1e-12, atol=1e-15)
    assert np.all(result.residual_rms < 1.05 * plain.residual_rms)
    truth = result.base.values(Regressor(planar3).values)
    assert np.max(np.abs((result.estimates - truth) / result.deviations)) < 3.0


def test_the_consistent_fit_converges_and_the_two_solvers_agree(planar3, noisy_log):
    """The barrier solve says it converged (duality gap below 1e-9 of the objective), its
    residual at least the least-squares one and within 5 % of it; the log-Cholesky
    trust region, from the same start, reaches no lower residual (to 1e-9: the gap is
    relative to the whole least-squares objective) and the same estimates to 1 % of their
    deviations."""
    data, _, _ = noisy_log
    start, _ = off_by_20_percent(planar3)
    result = identify(start, data, method="ols", cutoff=4.0, consistent=True)
    fit = result.fit
    assert fit is not None and fit.converged and fit.solver == "barrier"
    assert fit.evaluations < 200  # Newton steps: tens where it works as designed
    assert 1 - 1e-12 <= fit.ratio < 1.05
    assert "consistent fit (barrier) converged" in fit.summary() and "\n" not in fit.summary()
    assert any("converged" in note for note in result.notes)
    other = identify(start, data, method="ols", cutoff=4.0, consistent=True, solver="log-cholesky")
    assert other.fit.solver == "log-cholesky"
    assert other.fit.residual >= fit.residual * (1 - 1e-9)
    gap = np.abs(other.estimates - result.estimates) / result.deviations
    assert np.max(gap) < 0.01
    plain = identify(start, data, method="ols", cutoff=4.0, consistent=False)
    assert plain.fit is None and not plain.consistent  # least squares only
    assert identify(start, data, method="ols", cutoff=4.0).consistent  # the default
    with pytest.raises(ValueError, match="solver must be one of barrier, log-cholesky"):
        identify(start, data, cutoff=4.0, consistent=True, solver="sdp")


def test_filtering_recovers_rates():
    """No qd/qdd columns: a 1 kHz log of a motion up to 2 Hz gives q̇ to 1e-5 of its size
    and q̈ to 1e-4 away from the edges, at the default cut-off (20 Hz); tau is filtered the
    same way."""
    t = np.arange(0.0, 4.0, 1e-3)
    q, qd, qdd = fourier(t, 2, seed=4, base=0.5)
    data = measurements_from_arrays(t, q, 3.0 * q)
    p = regressor_samples(data)
    assert p.cutoff == pytest.approx(20.0) and p.edge == 202 and p.derived
    keep = slice(p.edge, t.size - p.edge)
    assert np.allclose(p.t, t[keep])
    assert np.max(np.abs(p.qd - qd[keep])) < 1e-5 * np.max(np.abs(qd))
    assert np.max(np.abs(p.qdd - qdd[keep])) < 1e-4 * np.max(np.abs(qdd))
    assert np.max(np.abs(p.tau - 3.0 * p.q)) < 1e-10
    # Measured rates are used as given, unfiltered.
    given = regressor_samples(measurements_from_arrays(t, q, q, qd, qdd))
    assert given.cutoff is None and given.edge == 0 and np.array_equal(given.qdd, qdd)
    with pytest.raises(MeasurementError, match="sampling step changes"):
        regressor_samples(measurements_from_arrays(np.r_[t[:100], t[100:] + 0.01], q, q))


def _csv(path: Path, text: str) -> Path:
    path.write_text(text, encoding="utf-8")
    return path


GOOD_ROWS = "".join(f"{0.1 * k},{0.01 * k},{0.02 * k},1.0,2.0\n" for k in range(12))
H = "t,q1,q2,tau1,tau2\n"
REORDERED = "tau2,q1,q2,tau1,t\n" + "".join(
    f"2.0,{0.01 * k},{0.02 * k},1.0,{0.1 * k}\n" for k in range(12)
)


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("t,q1,q2,tau1\n" + GOOD_ROWS, "column 'tau2': missing"),
        (REORDERED, None),  # any order: read by name
        (H + GOOD_ROWS.replace("2.0\n", "x\n", 1), "row 2, column 'tau2': not a number: 'x'"),
        (H + GOOD_ROWS + "0.5,0,0,0,0\n", "row 14, column 't': time does not increase"),
        (H + "0,0,0,0,0\n0.1,0,0,0,0\n", "2 rows: too few samples"),
        (H + GOOD_ROWS.replace("1.0,", "nan,", 1), "row 2, column 'tau1': not a finite number"),
        ("t,q1,tau1,tau2\n" + GOOD_ROWS, "the robot has 2 joints, the log has q1..q1"),
        (
            "t,q1,q2,qd1,tau1,tau2\n" + GOOD_ROWS.replace(",1.0,", ",0,1.0,"),
            "column 'qd2': missing",
        ),
        (H + GOOD_ROWS + "1.3,0,0\n", "row 14: 3 values for 5 columns"),
        ("", "empty"),
    ],
)
def test_reader_errors_are_one_line(tmp_path, text, expected):
    path = _csv(tmp_path / "log.csv", text)
    if expected is None:
        data = read_measurements(path, dof=2)
        assert data.n == 2 and data.size == 12 and data.qd is None
        assert data.tau[3, 1] == 2.0 and data.t[2] == pytest.approx(0.2)
        return
    with pytest.raises(MeasurementError) as info:
        read_measurements(path, dof=2)
    message = str(info.value)
    assert "\n" not in message and message.startswith(f"{path}: ")
    assert expected in message


def test_reader_optional_columns_and_extras(tmp_path):
    rows = "".join(f"{0.1 * k},{k},{2 * k},{3 * k},7,{k % 3}\n" for k in range(12))
    path = _csv(tmp_path / "log.csv", "t,q1,qd1,qdd1,temperature,tau1\n" + rows)
    with pytest.warns(UserWarning, match="ignoring columns temperature"):
        data = read_measurements(path)
    assert data.n == 1 and data.qd[5, 0] == 10 and data.qdd[5, 0] == 15 and data.tau[5, 0] == 2


def test_coulomb_friction_from_a_filtered_log_is_unbiased():
    """τ filtered across each velocity reversal against sign(q̇), a step: the regressor's
    Coulomb columns go through the same filter, or the friction comes out 5-10 % off."""
    from dataclasses import replace

    planar = load_robot(PLANAR3)
    links = tuple(
        replace(link, joint=replace(link.joint, coulomb=0.2 + 0.1 * k))
        for k, link in enumerate(planar.links)
    )
    robot = replace(planar, links=links)
    y = Regressor(robot)
    t = np.arange(0.0, 10.0, 1e-3)
    q, qd, qdd = fourier(t, 3, seed=1, base=0.1, harmonics=5, amplitude=0.3)
    tau = y(q, qd, qdd) @ y.values
    result = identify(robot, measurements_from_arrays(t, q, tau), method="ols", cutoff=4.0)
    truth = result.base.values(y.values)
    err = np.abs(result.estimates - truth)
    assert np.max(err) <= 1e-4 * np.max(np.abs(truth)), np.max(err)
    coulomb = [k for k, name in enumerate(result.base.names) if name.startswith("fc")]
    np.testing.assert_allclose(result.estimates[coulomb], [0.2, 0.3, 0.4], rtol=1e-3)


def test_a_link_the_file_gives_no_mass_keeps_none():
    """PUMA 560's first link has no published mass: its mass is in no base parameter, and
    the identified file keeps it at 0 (it used to be refused as -6e-24 kg)."""
    robot = load_robot(Path(__file__).resolve().parents[2] / "examples" / "puma560.toml")
    y = Regressor(robot)
    t = np.arange(0.0, 4.0, 2e-3)
    q, qd, qdd = fourier(t, 6, seed=3, base=0.25, harmonics=3, amplitude=0.3)
    tau = y(q, qd, qdd) @ y.values
    data = measurements_from_arrays(t, q, tau, qd, qdd)
    # the file breaks the triangle inequality (links 1, 3): the consistent fit cannot be it,
    # but it keeps the massless link massless too
    assert identify(robot, data, method="ols").identified.links[0].mass == 0
    result = identify(robot, data, method="ols", consistent=False)  # reproduces the file
    assert result.identified.links[0].mass == 0
    true, identified = compile_model(robot), compile_model(result.identified)
    q2, qd2, qdd2 = fourier(t[:50], 6, seed=8)
    expected = true.inverse_dynamics(q2, qd2, qdd2)
    got = identified.inverse_dynamics(q2, qd2, qdd2)
    assert np.max(np.abs(got - expected)) <= 1e-6 * np.max(np.abs(expected))


@pytest.mark.parametrize("noise", [0.0, 0.05])
def test_the_written_file_of_a_real_arm_always_loads_and_is_consistent(tmp_path, noise):
    """examples/ur5.toml (UR5 from its URDF), a log with and without 5 % torque noise:
    identify's default writes an identified.toml that robomodel loads (every inertia
    physically consistent), and noise-free it predicts held-out torques to 1e-8 (issue 24:
    at 2 % noise an xArm 6's file was refused by robomodel itself)."""
    from repo_paths import EXAMPLES

    from robomodel.description.validation import check_inertia

    robot = load_robot(EXAMPLES / "ur5.toml")
    model = compile_model(robot)
    t = np.linspace(0.0, 10.0, 1500)
    q, qd, qdd = fourier(t, 6, seed=5, base=0.6)
    tau = model.inverse_dynamics(q, qd, qdd)
    rng = np.random.default_rng(3)
    tau = tau + noise * rng.normal(size=tau.shape) * np.std(tau, axis=0)
    log = write_log(tmp_path / "log.csv", t, q, tau, qd, qdd)
    start, _ = off_by_20_percent(robot)
    result = identify(start, read_measurements(log, dof=6))
    write_identification(result, tmp_path / "out", figures=False)
    identified = load_robot(tmp_path / "out" / "identified.toml")  # refused before, noisy
    for link in identified.links:
        assert float(link.mass) >= 0
        check_inertia(np.array([float(v) for v in link.inertia]), link.name)  # raises if not
    if noise == 0.0:
        tt = np.linspace(0.0, 5.0, 200)
        q2, qd2, qdd2 = fourier(tt, 6, seed=99, base=0.5)
        expected = model.inverse_dynamics(q2, qd2, qdd2)
        got = compile_model(identified).inverse_dynamics(q2, qd2, qdd2)
        assert np.max(np.abs(got - expected)) <= 1e-8 * np.max(np.abs(expected))


def test_a_log_too_short_for_the_base_parameters_is_refused_as_such():
    """A 6-axis arm has 52 base parameters: a fit on 5 samples (30 equations) used to end in
    an identified mass of -30 kg or so; now it says what is missing (issue 25.5)."""
    robot = load_robot(Path(__file__).resolve().parents[2] / "examples" / "puma560.toml")
    y = Regressor(robot)
    t = np.arange(12) * 1e-2
    q, qd, qdd = fourier(t, 6, seed=5, base=0.25, harmonics=3, amplitude=0.3)
    data = measurements_from_arrays(t[:10], q[:10], (y(q, qd, qdd) @ y.values)[:10],
                                    qd[:10], qdd[:10])  # fmt: skip
    with pytest.raises(MeasurementError) as info:
        identify(robot, data, method="ols", decimate=2)
    message = str(info.value)
    assert "\n" not in message
    assert "5 samples (one in 2 kept) × 6 joints = 30 equations for 52 base parameters" in message
    assert "(cond inf, at most 1e+12)" in message and "record a longer or richer motion" in message
    # 12 samples hold 72 equations, but the first joint's rows hold 38 of the base parameters:
    # weighted least squares cannot estimate its noise from 12 of them
    data = measurements_from_arrays(t, q, y(q, qd, qdd) @ y.values, qd, qdd)
    with pytest.raises(MeasurementError, match="72 equations for 52 base parameters") as info:
        identify(robot, data, method="wls")
    assert "more samples than the 38 base parameters of a joint's rows" in str(info.value)


def test_a_log_too_long_to_hold_is_refused_while_it_is_read(tmp_path, monkeypatch):
    """10 million rows ended in a MemoryError (issue 25.7): the reader parses blocks of rows
    and stops at MAX_ROWS (made 1000 here, with blocks of 64 rows, to stay quick)."""
    import robomodel.studies.identification.measurements as measurements

    monkeypatch.setattr(measurements, "MAX_ROWS", 1000)
    monkeypatch.setattr(measurements, "_CHUNK", 64)
    rng = np.random.default_rng(2)
    rows = np.column_stack([np.arange(1001) * 1e-3, rng.uniform(-1, 1, (1001, 4))])
    path = tmp_path / "log.csv"
    np.savetxt(path, rows[:1000], delimiter=",", header="t,q1,q2,tau1,tau2", comments="")
    data = read_measurements(path, dof=2)  # at the bound: read, every block in place
    assert data.size == 1000
    np.testing.assert_allclose(data.q, rows[:1000, 1:3], rtol=1e-15)
    np.testing.assert_allclose(data.tau, rows[:1000, 3:], rtol=1e-15)
    np.savetxt(path, rows, delimiter=",", header="t,q1,q2,tau1,tau2", comments="")
    with pytest.raises(MeasurementError) as info:
        read_measurements(path, dof=2)
    message = str(info.value)
    assert "\n" not in message
    assert message.startswith(f"{path}: row 1002: more than 1000 samples: too long a log")


def test_finite_values_too_large_to_square_are_refused_not_a_failed_svd(planar3):
    """qd = 1e308 rad/s is a finite number, but its regressor overflowed: 'SVD did not
    converge' (issue 25.5); forces of 1e300 N·m a ZeroDivisionError."""
    t = np.arange(0.0, 2.0, 2e-3)
    q, qd, qdd = fourier(t, 3, seed=1)
    y = Regressor(planar3)
    tau = y(q, qd, qdd) @ y.values
    for array, words in ((qd, "the regressor of its q, qd, qdd beyond"), (tau, "its forces")):
        array[5, 1] = 1e300 if array is tau else 1e308
        data = measurements_from_arrays(t, q, tau, qd, qdd)
        with pytest.raises(MeasurementError, match=f"sample 6 \\(t = 0.01 s\\): {words}"):
            identify(planar3, data)
        array[5, 1] = 0.0
