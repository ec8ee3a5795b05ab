"""Excitation trajectories: periodic, the exact derivatives of their closed form, within the
limits at every instant (not only at the samples), better conditioned than their random
start, reproducible; and the results folder holds what the issue lists."""

from __future__ import annotations

import json
import warnings
from pathlib import Path

import numpy as np
import pytest

import robomodel
from robomodel.description.robot_file import load_robot
from robomodel.numeric.base_parameters import base_parameters
from robomodel.numeric.newton_euler_numeric import Chain
from robomodel.numeric.regressor_numeric import Regressor
from robomodel.reports.excitation_report import excitation_summary, write_excitation
from robomodel.studies.identification.excitation import (
    DEFAULT_ACCELERATION,
    DEFAULT_HALF_RANGE,
    DEFAULT_VELOCITY,
    excitation,
    excitation_limits,
    fourier_motion,
)

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def _load(name: str):
    with warnings.catch_warnings():  # puma560's textbook inertias break the triangle rule
        warnings.simplefilter("ignore")
        return load_robot(name if name == "mp5" else EXAMPLES / f"{name}.toml")


# Each case once per module: (robot, duration, options); small enough for seconds in all.
CASES = {
    "mp5": ("mp5", 6.0, dict(harmonics=3, samples=60, max_iterations=15, seed=1)),
    "planar3": ("planar3", 8.0, dict(harmonics=4, samples=60, periods=2, max_iterations=15)),
    "planar3-free": (
        "planar3",
        5.0,
        dict(harmonics=2, samples=40, rest=False, scaled=True, max_iterations=15),
    ),  # fmt: skip
    "puma560": ("puma560", 10.0, dict(harmonics=3, samples=40, max_iterations=4)),
}


@pytest.fixture(scope="module")
def results():
    made = {}

    def get(key: str):
        if key not in made:
            name, duration, options = CASES[key]
            made[key] = excitation(_load(name), duration, **options)
        return made[key]

    return get


@pytest.mark.parametrize("key", CASES)
def test_the_motion_is_periodic_and_starts_where_asked(results, key):
    ex = results(key)
    q0, qd0, qdd0 = ex.at(0.0)
    qT, qdT, qddT = ex.at(ex.duration)
    for start, end in ((q0, qT), (qd0, qdT), (qdd0, qddT)):
        assert np.allclose(start, end, rtol=0, atol=1e-12 * max(1.0, np.max(np.abs(start))))
    assert np.allclose(ex.q[0], ex.q[-1], rtol=0, atol=1e-12) and np.allclose(q0, ex.q_start)
    assert np.allclose(ex.q_start, (ex.limits.lower + ex.limits.upper) / 2, rtol=0, atol=1e-15)
    if ex.rest:  # standstill at both ends
        assert np.max(np.abs(np.concatenate([qd0, qdd0, qdT, qddT]))) < 1e-12
    else:  # otherwise it moves there: the constraint is not applied by accident
        assert np.max(np.abs(qd0)) > 1e-3
    assert (
        ex.t[0] == 0.0
        and ex.t[-1] == ex.duration
        and ex.t.size == CASES[key][2].get("periods", 1) * ex.samples + 1
    )


@pytest.mark.parametrize("key", CASES)
def test_velocities_and_accelerations_are_the_derivatives_of_the_positions(results, key):
    ex = results(key)
    t = np.linspace(0.0, ex.duration, 97)
    h = 1e-4 * ex.period  # central differences: error h² f'''/6, about 1e-9 of the signal
    q, qd, qdd = ex.at(t)
    qp, qdp, _ = ex.at(t + h)
    qm, qdm, _ = ex.at(t - h)
    for exact, numeric in ((qd, (qp - qm) / (2 * h)), (qdd, (qdp - qdm) / (2 * h))):
        scale = np.max(np.abs(exact))
        assert scale > 1e-3  # it moves
        assert np.max(np.abs(exact - numeric)) < 1e-6 * scale
    # the samples are the closed form, and fourier_motion is it
    assert np.allclose(np.hstack(ex.at(ex.t)), np.hstack([ex.q, ex.qd, ex.qdd]), rtol=0, atol=1e-13)
    plan = ex.joint_trajectory()  # for the planning tools: the same samples, C² between
    assert plan.kind == "excitation" and np.allclose(plan.q, ex.q, rtol=0, atol=1e-12)
    assert np.allclose(plan.at(t)[0], q, rtol=0, atol=1e-6 * np.max(np.abs(q)))
    one = fourier_motion(ex.a, ex.b, ex.omega, ex.offset, 0.37)
    assert [x.shape for x in one] == [(ex.n,)] * 3
    assert np.allclose(np.hstack(one), np.hstack(ex.at(np.array([0.37]))).ravel(), atol=1e-15)


@pytest.mark.parametrize("key", CASES)
def test_the_limits_hold_between_the_samples(results, key):
    ex = results(key)
    lim = ex.limits
    t = np.linspace(0.0, ex.duration, 10 * ex.t.size + 7)  # 10x finer, off the sample grid
    q, qd, qdd = ex.at(t)
    assert np.all(q >= lim.lower) and np.all(q <= lim.upper)
    assert np.all(np.abs(qd) <= lim.velocity) and np.all(np.abs(qdd) <= lim.acceleration)
    # and it uses them: at an optimum (or the start, 90 % of the room) some limit binds
    room = np.concatenate([
        np.max(np.abs(qd), axis=0) / lim.velocity,
        np.max(np.abs(qdd), axis=0) / lim.acceleration,
        (np.max(q, axis=0) - ex.q_start) / (lim.upper - ex.q_start),
        (ex.q_start - np.min(q, axis=0)) / (ex.q_start - lim.lower),
    ])  # fmt: skip
    assert np.max(room) > 0.85


@pytest.mark.parametrize("key", CASES)
def test_the_condition_number_falls_and_is_that_of_the_stacked_base_regressor(results, key):
    ex = results(key)
    assert np.isfinite(ex.condition) and 1 <= ex.condition < ex.initial_condition
    assert ex.iterations > 0 and ex.status in ("converged", "iteration limit")
    regressor = Regressor(ex.robot)
    base = base_parameters(regressor)
    assert ex.base_names == base.names
    t = np.arange(ex.samples) * ex.period / ex.samples  # the criterion's grid: one period
    w = base.regressor(regressor(*ex.at(t))).reshape(-1, base.count)
    assert np.linalg.cond(w) == pytest.approx(ex.conditions["unscaled"], rel=1e-9)
    scaled = np.linalg.cond(w / np.linalg.norm(w, axis=0))
    assert scaled == pytest.approx(ex.conditions["scaled"], rel=1e-9)
    assert ex.condition == ex.conditions["scaled" if ex.scaled else "unscaled"]
    # the forces are the robot's inverse dynamics along the motion
    chain = Chain.from_robot(ex.robot.resolved())
    k = [0, ex.t.size // 3, ex.t.size - 1]
    tau = np.array([chain.inverse_dynamics(ex.q[i], ex.qd[i], ex.qdd[i]) for i in k])
    assert np.allclose(ex.tau[k], tau, rtol=1e-10, atol=1e-10 * np.max(np.abs(tau)))


def test_the_same_seed_gives_the_same_trajectory(results):
    name, duration, options = CASES["planar3-free"]
    again = excitation(_load(name), duration, **options)
    first = results("planar3-free")
    assert np.array_equal(again.a, first.a) and np.array_equal(again.b, first.b)
    assert again.condition == first.condition
    other = excitation(_load(name), duration, **(options | {"seed": 7, "max_iterations": 0}))
    assert not np.allclose(other.a, first.a, rtol=0, atol=1e-3)


def test_more_starts_keep_the_best_and_an_interrupt_keeps_the_best_so_far():
    robot = _load("planar3")
    options = dict(harmonics=2, samples=30, rest=False, max_iterations=3)
    one = excitation(robot, 4.0, **options)
    three = excitation(robot, 4.0, starts=3, **options)
    assert three.condition <= one.condition * (1 + 1e-9)  # the first start is the same one

    def stop(message: str) -> None:
        if "iteration 2" in message:
            raise KeyboardInterrupt

    cut = excitation(robot, 4.0, log=stop, **(options | {"max_iterations": 10}))
    assert cut.status == "interrupted" and cut.condition < cut.initial_condition
    q, qd, qdd = cut.at(np.linspace(0, 4.0, 1001))
    assert np.all(np.abs(qd) <= cut.limits.velocity) and np.all(q <= cut.limits.upper)
    start_only = excitation(robot, 4.0, **(options | {"max_iterations": 0}))
    assert start_only.iterations == 0
    assert start_only.condition == pytest.approx(start_only.initial_condition, rel=1e-9)


def test_the_limits_come_from_the_file_the_arguments_or_the_defaults():
    mp5 = excitation_limits(_load("mp5"))  # no limits in the file; q3 is prismatic
    assert mp5.sources["position"] == ("default",) * 5
    assert mp5.upper[2] == DEFAULT_HALF_RANGE["prismatic"] and mp5.lower[0] == -np.pi
    assert mp5.velocity[2] == DEFAULT_VELOCITY["prismatic"] and mp5.velocity[0] == 2.0
    assert (
        mp5.acceleration.tolist()
        == [DEFAULT_ACCELERATION["revolute"]] * 2
        + [DEFAULT_ACCELERATION["prismatic"]]
        + [DEFAULT_ACCELERATION["revolute"]] * 2
    )
    planar = excitation_limits(_load("planar3"), velocity=3.5, acceleration=[5, 6, 7])
    assert planar.lower.tolist() == [-3.1, -2.6, -2.6] and planar.sources["position"][0] == "file"
    assert planar.velocity.tolist() == [3.0, 3.0, 3.5]  # the smaller of the file's and given
    assert planar.sources["velocity"] == ("file", "file", "given")
    assert planar.acceleration.tolist() == [5.0, 6.0, 7.0]
    assert json.loads(json.dumps(planar.as_dict()))["velocity"] == [3.0, 3.0, 3.5]


@pytest.mark.parametrize(
    "options, words",
    [
        ({"duration": 0.0}, r"duration: seconds in \[0.01, 10000\]"),
        ({"duration": -2.0}, "duration: seconds in"),
        ({"duration": float("nan")}, "duration: seconds in"),
        ({"duration": 1e308}, r"duration: seconds in \[0.01, 10000\], got 1e\+308"),
        ({"duration": 1e-300}, "duration: seconds in"),  # was: eigenvalues did not converge
        ({"harmonics": 0, "rest": False}, r"harmonics: an integer in \[1, 50\]"),
        ({"harmonics": 1}, r"harmonics: an integer in \[2, 50\] \(with rest\)"),
        ({"harmonics": 2.5}, "harmonics: an integer"),
        ({"harmonics": float("nan")}, "harmonics: an integer"),  # not int()'s own words
        ({"harmonics": 10**8, "samples": 10**9}, r"harmonics: an integer in \[2, 50\]"),
        ({"samples": 8, "harmonics": 3}, "samples: must be at least"),
        ({"samples": 10**9}, r"samples: an integer in \[1, 10000\], got 1000000000$"),
        ({"periods": 100, "samples": 1001}, "samples: 100 periods × 1001 samples > 100000"),
        ({"periods": 0}, r"periods: an integer in \[1, 100\]"),
        ({"periods": 10**9}, r"periods: an integer in \[1, 100\]"),
        ({"starts": 10**12}, r"starts: an integer in \[1, 1000\]"),
        ({"starts": float("inf")}, "starts: an integer"),
        ({"max_iterations": -1}, "max_iterations: an integer in \\[0, 1000000\\]"),
        ({"max_iterations": 10**23}, "max_iterations: an integer in \\[0, 1000000\\]"),  # C int
        ({"q_start": [0.0, 3.0, 0.0]}, "q_start: joint 2"),
        ({"q_start": [0.0, 0.0]}, "q_start: must have 3"),
        ({"velocity": 0.0}, "velocity: positive"),
        ({"acceleration": [1.0, -1.0, 1.0]}, "acceleration: positive"),
    ],
)
def test_bad_input_is_refused_in_one_line(options, words):
    options = {"duration": 4.0, "max_iterations": 0} | options
    with pytest.raises(ValueError, match=words) as info:
        excitation(_load("planar3"), options.pop("duration"), **options)
    assert "\n" not in str(info.value)
    assert isinstance(info.value, robomodel.Error) and info.value.argument == words.split(":")[0]


def test_the_writer_writes_the_trajectory_the_summary_the_figures_and_the_report(results, tmp_path):
    ex = results("mp5")
    files = write_excitation(ex, tmp_path / "excite", formats=("png",))
    names = {p.relative_to(tmp_path / "excite").as_posix() for p in files}
    for name in ("trajectory.csv", "excitation.json", "report.md", "report.html"):
        assert name in names and (tmp_path / "excite" / name).stat().st_size > 0
    assert {f"figures/{k}.png" for k in ("q", "qd", "qdd", "tau")} <= names
    text = (tmp_path / "excite" / "trajectory.csv").read_text(encoding="utf-8")
    header = text.splitlines()[0].split(",")
    assert (
        header[:4] == ["t [s]", "q1 [rad]", "q2 [rad]", "q3 [m]"] and header[-1] == "qdd5 [rad/s²]"
    )
    data = np.loadtxt(tmp_path / "excite" / "trajectory.csv", delimiter=",", skiprows=1)
    assert data.shape == (ex.t.size, 1 + 3 * ex.n)
    assert np.array_equal(data, np.column_stack([ex.t, ex.q, ex.qd, ex.qdd]))  # full precision
    assert ex.csv(units=False).splitlines()[0].startswith("t,q1,q2,q3,q4,q5,qd1")
    summary = json.loads((tmp_path / "excite" / "excitation.json").read_text(encoding="utf-8"))
    assert summary["condition"] == ex.condition and summary["condition_initial"] > ex.condition
    assert np.array_equal(np.array(summary["coefficients"]["a"]), ex.a)
    assert summary["omega"] == pytest.approx(2 * np.pi / 6.0)
    assert summary["base_parameters"]["count"] == 15 == len(summary["base_parameters"]["names"])
    assert summary["limits"]["sources"]["position"] == ["default"] * 5
    assert summary == json.loads(json.dumps(excitation_summary(ex), default=lambda o: o.tolist()))
    report = (tmp_path / "excite" / "report.md").read_text(encoding="utf-8")
    assert "figures/qd.png" in report and f"{ex.condition:.4g}" in report


def _gradient_case(robot, scaled: bool, seed: int):
    """An excitation problem and a random point within its limits."""
    from robomodel.compiled.regressor_module import compile_regressor
    from robomodel.studies.identification.excitation_problem import ExcitationProblem

    y = compile_regressor(robot)
    base = base_parameters(y)
    lim = excitation_limits(robot)
    start = (lim.lower + lim.upper) / 2
    problem = ExcitationProblem(y, base.independent, lim, start, 6.0, 3, 40, True, scaled)
    z = np.random.default_rng(seed).standard_normal(problem.n * problem.m) * 0.3
    return problem, z * 0.9 * problem.fit(z)


def _panda():
    from urdf_arms import ARMS, urdf_path

    with warnings.catch_warnings():  # the fingers are locked: said, and beside the point
        warnings.simplefilter("ignore")
        return load_robot(urdf_path("panda-hand"), tip=ARMS["panda-hand"][1])


@pytest.mark.parametrize("name", ["mp5", "puma560", "panda"])
@pytest.mark.parametrize("scaled", [False, True])
def test_the_analytic_gradient_equals_finite_differences(name, scaled):
    """d log cond / dz from dσ = uᵀ dW v and the regressor's exact derivatives (mp5 has a
    prismatic joint, PUMA 560 rotors, the Panda seven axes) against a five-point central
    difference of log cond by SVD (step 1e-4: truncation ~h⁴, rounding ~1e-12/h): equal to
    1e-7 of the gradient's largest entry (they agreed to 1e-9 when this was written)."""
    robot = _panda() if name == "panda" else _load(name)
    problem, z = _gradient_case(robot, scaled, seed=3)
    assert problem.derivatives.exact.all()  # the degree-2 rules apply to every joint
    gradient = problem.gradient(z)

    def f(x):
        return np.log(problem.condition(x, scaled))

    h = 1e-4
    numeric = np.array([
        (-f(z + 2 * h * e) + 8 * f(z + h * e) - 8 * f(z - h * e) + f(z - 2 * h * e)) / (12 * h)
        for e in np.eye(z.size)
    ])  # fmt: skip
    assert np.max(np.abs(numeric)) > 1e-2  # it is not flat there
    assert np.max(np.abs(gradient - numeric)) < 1e-7 * np.max(np.abs(numeric))


def test_the_regressor_derivatives_are_exact_for_each_joint_kind():
    """∂φ/∂q, ∂φ/∂q̇, ∂φ/∂q̈ of φ = Σ X ⊙ Y_b at random states against central differences
    of Y (step 1e-5 in q, 1e-3 in q̇ and q̈): mp5's prismatic q3 and its revolute joints,
    equal to 1e-8 of the largest."""
    from robomodel.compiled.regressor_module import compile_regressor
    from robomodel.studies.identification.excitation_problem import RegressorDerivatives

    robot = _load("mp5")
    y = compile_regressor(robot)
    columns = base_parameters(y).independent
    kinds = np.array([j.kind == "revolute" for j in robot.joints])
    derivatives = RegressorDerivatives(y, columns, kinds)
    assert derivatives.exact.all() and not kinds[2]
    rng = np.random.default_rng(8)
    q, qd, qdd = rng.uniform(-1, 1, (3, 6, 5))
    x = rng.standard_normal((6, 5, len(columns)))
    got = derivatives.contracted(q, qd, qdd, x, x)

    def phi(a, b, c):
        return np.einsum("tik,tik->t", y(a, b, c)[..., list(columns)], x)

    for k, (step, got_k) in enumerate(zip((1e-5, 1e-3, 1e-3), got, strict=True)):
        numeric = np.empty_like(q)
        for j in range(5):
            e = np.zeros(5)
            e[j] = step
            plus = [s + e if i == k else s for i, s in enumerate((q, qd, qdd))]
            minus = [s - e if i == k else s for i, s in enumerate((q, qd, qdd))]
            numeric[:, j] = (phi(*plus) - phi(*minus)) / (2 * step)
        assert np.max(np.abs(got_k - numeric)) < 1e-8 * np.max(np.abs(numeric))


def test_the_stopping_rule_and_the_verdict():
    """A start stops where the condition number fell by less than ``tolerance`` over
    ``window`` iterations, and says so; the verdict is one line against cond ≤ 100, with
    what to change above it."""
    robot = _load("planar3")
    options = dict(harmonics=3, samples=40, max_iterations=100)
    loose = excitation(robot, 6.0, tolerance=0.2, window=2, **options)
    assert loose.status == "converged" and "over the last 2 iterations (< 20 %)" in loose.message
    assert loose.iterations < 100
    full = excitation(robot, 6.0, tolerance=0.0, **options)  # no rule: SLSQP's own stop
    assert full.iterations > loose.iterations and full.condition <= loose.condition
    assert full.good == (full.condition <= 100) and "\n" not in full.verdict()
    if full.good:
        assert full.verdict() == f"cond {full.condition:.3g}: good for identification (≤ 100)"
    poor = excitation(_load("puma560"), 4.0, harmonics=2, samples=20, max_iterations=0)
    assert not poor.good  # the random start of a short, slow motion
    text = poor.verdict({"harmonics": "--harmonics"})
    assert text.startswith(f"cond {poor.condition:.3g}: above 100")
    assert "more --harmonics (now 2)" in text and "a longer duration (now 4 s)" in text
    for bad, words in (({"tolerance": 1.0}, "tolerance: a fraction"), ({"window": 0}, "window")):
        with pytest.raises(ValueError, match=words):
            excitation(robot, 4.0, max_iterations=0, **bad)
