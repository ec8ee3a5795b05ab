"""Parameters as run-time inputs of the compiled kernels (compile_model(parameters=...)): at
any values, one build computes what a build with those values folded in computes, for every
kernel, on mp5, PUMA 560 with a payload, the Franka Panda URDF with a payload and random
7-link arms with arbitrary angles; the values are per thread."""

from __future__ import annotations

import threading

import numpy as np
import pytest
import sympy as sp
from repo_paths import EXAMPLES
from robots import random_robot_data
from urdf_arms import urdf_path

from robomodel.compiled.model import compile_model
from robomodel.description.robot_file import load_robot, parse_robot
from robomodel.description.transforms import DescriptionError
from robomodel.description.variants import perturbed_robot, with_payload

KERNELS = [
    ("mass_matrix", 1),
    ("coriolis_matrix", 2),
    ("gravity", 1),
    ("bias", 2),
    ("inverse_dynamics", 3),
    ("forward_dynamics", 3),
    ("tool", 1),
    ("jacobian", 1),
    ("frames", 1),
    ("energy", 2),
]


def assert_same_kernels(bound, folded, seed: int, rtol: float = 1e-11) -> None:
    """Every kernel of ``bound`` equals ``folded``'s at random states (relative to the
    largest entry: the two builds differ in round-off only)."""
    rng = np.random.default_rng(seed)
    n = folded.n
    args = [rng.uniform(-np.pi, np.pi, (8, n)), rng.uniform(-2, 2, (8, n)),
            rng.uniform(-5, 5, (8, n))]  # fmt: skip
    for name, count in KERNELS:
        got = getattr(bound, name)(*args[:count])
        expected = getattr(folded, name)(*args[:count])
        scale = max(1.0, float(np.max(np.abs(expected))))
        # forward dynamics divides by M: its condition number scales the round-off
        tol = rtol * (1e3 if name == "forward_dynamics" else 1)
        assert np.max(np.abs(got - expected)) <= tol * scale, name


def test_mp5_at_other_values_is_the_build_with_them_folded_in():
    model = compile_model(load_robot("mp5"), parameters=["m5", "a4"])
    assert model.parameter_names == ("m5", "a4")
    assert model.parameter_values.tolist() == [20.0, 0.3]  # mp5.toml: kg, m
    for k, (m5, a4) in enumerate([(35.5, 0.45), (1.0, 0.05)]):
        folded = compile_model(load_robot("mp5", values={"m5": m5, "a4": a4}))
        assert_same_kernels(model.at({"m5": m5, "a4": a4}), folded, seed=k)


def test_the_bound_robot_and_a_mapping_keep_unnamed_values():
    model = compile_model(load_robot("mp5"), parameters=["m5", "a4"])
    heavier = model.at({"m5": 30.0})
    assert heavier.parameter_values.tolist() == [30.0, 0.3]
    assert float(heavier.robot.links[-1].mass) == pytest.approx(30.0, abs=1e-12)
    # binding does not change the model it came from
    assert model.parameter_values.tolist() == [20.0, 0.3]
    lift = np.zeros(5)
    assert heavier.gravity(lift)[2] - model.gravity(lift)[2] == pytest.approx(98.1, rel=1e-12)


def test_bad_parameters_are_refused_with_the_name():
    robot = load_robot("mp5")
    with pytest.raises(DescriptionError, match="no parameter 'm6'"):
        compile_model(robot, parameters=["m6"])
    with pytest.raises(ValueError, match="named twice"):
        compile_model(robot, parameters=["m5", "m5"])
    model = compile_model(robot, parameters=["m5"])
    with pytest.raises(ValueError, match="no run-time parameter 'a4'"):
        model.at({"a4": 0.2})
    with pytest.raises(ValueError, match="expected 1 values"):
        model.at([1.0, 2.0])
    with pytest.raises(ValueError, match="finite"):
        model.at([float("nan")])


def test_a_build_with_values_still_symbolic_is_refused():
    robot = load_robot("mp5", symbolic=["a2"])
    with pytest.raises(ValueError, match="a2"):
        compile_model(robot, parameters=["m5"])


def _tool_point(robot) -> list[float]:
    return [float(x) for x in robot.resolved().tool_matrix()[:3, 3]]


@pytest.mark.parametrize("source", ["puma560.toml", "panda-hand"])  # examples/, a URDF
def test_a_payload_parameter_is_the_payload_added_by_hand(source):
    # the general form (Newton-Euler kernels with the payload a symbol), against
    # perturbed_robot's numeric payload at the tool point, which folds every number
    if source == "panda-hand":
        robot = load_robot(urdf_path("panda-hand"), tip="panda_hand")
    else:
        with pytest.warns(UserWarning):  # PUMA's published inertias, as the file says
            robot = load_robot(EXAMPLES / source)
    model = compile_model(with_payload(robot), parameters=["payload"])
    assert model.parameter_values.tolist() == [0.0]
    for k, payload in enumerate([7.0]):  # kg (0 is the robot as published: other tests)
        folded = compile_model(
            perturbed_robot(robot, 1.0, payload=payload, payload_at=_tool_point(robot))
        )
        assert_same_kernels(model.at([payload]), folded, seed=10 + k)


def _random_with_parameters(seed: int):
    """A random 7-link arm with arbitrary angles (full floats), its last mass and an angle
    of its first transform made parameters."""
    data = random_robot_data(seed, n=7, digits=None)
    data["parameters"] = {"mtip": data["links"][-1]["mass"], "tilt": 0.7316204873}
    data["links"][-1]["mass"] = "mtip"
    data["links"][0]["transform"] = "Ry(tilt) " + data["links"][0]["transform"]
    return parse_robot(data, source=f"random{seed}.toml")


@pytest.mark.parametrize("seed", [3])
def test_random_arms_with_arbitrary_angles(seed):
    robot = _random_with_parameters(seed)
    model = compile_model(robot, parameters=["mtip", "tilt"])
    for k, (mtip, tilt) in enumerate([(0.4, -1.2)]):  # kg, rad (a 7-link build is seconds)
        folded = compile_model(robot.with_parameters(values={"mtip": mtip, "tilt": tilt}))
        assert_same_kernels(model.at([mtip, tilt]), folded, seed=20 + k)


def test_each_thread_has_its_own_values():
    # One thread integrates a batch at m5 = 5 kg without the GIL while another evaluates the
    # same module at m5 = 50 kg over and over: without the per-thread array the batch would
    # compute with the other's values part of the time (checked: it does, with a plain
    # static array).
    from robomodel.studies.batch import simulate_batch

    model = compile_model(load_robot("mp5"), parameters=["m5"])
    forces = ["10*sin(t)", "5", "800", "sin(3*t)", "0"]
    light = np.full((256, 1), 5.0)  # kg
    expected = simulate_batch(model, forces, 2.0, params=light, samples=11).raw["y"]
    heavy, q = model.at([50.0]), np.zeros((20, 5))
    gravity = heavy.gravity(q)
    barrier, got, seen = threading.Barrier(2), {}, []

    def batch() -> None:
        barrier.wait()
        got["y"] = simulate_batch(model, forces, 2.0, params=light, samples=11).raw["y"]

    def other() -> None:
        barrier.wait()
        while "y" not in got:
            seen.append(np.array_equal(heavy.gravity(q), gravity))

    threads = [threading.Thread(target=batch), threading.Thread(target=other)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert len(seen) > 10  # the two ran at once
    assert all(seen)
    assert np.array_equal(got["y"], expected)


def test_the_symbolic_steps_equal_the_numeric_ones():
    # The joint-frame constants of the recursive passes, parameters left as symbols, are the
    # numeric ones at the file's values.
    from robomodel.symbolic.recursive_code import joint_steps

    robot = load_robot(EXAMPLES / "planar3.toml")
    names = list(robot.parameters)
    symbolic = joint_steps(robot.with_parameters(symbolic=names))
    values = robot.parameter_values()  # symbol -> value, m and kg
    for a, b in zip(joint_steps(robot), symbolic, strict=True):
        for field in ("pos", "first_moment"):
            for x, y in zip(getattr(a, field), getattr(b, field), strict=True):
                assert float(sp.sympify(y).subs(values)) == pytest.approx(float(x), abs=1e-14)
        for field in ("rot", "inertia"):
            for row_a, row_b in zip(getattr(a, field), getattr(b, field), strict=True):
                for x, y in zip(row_a, row_b, strict=True):
                    assert float(sp.sympify(y).subs(values)) == pytest.approx(float(x), abs=1e-14)
        assert float(sp.sympify(b.mass).subs(values)) == pytest.approx(float(a.mass))
