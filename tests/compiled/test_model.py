"""The compiled C model against Pinocchio, against the lambdify model, against itself (batch vs
single, cached vs fresh), and its error paths."""

from __future__ import annotations

import dataclasses
import re
import warnings
from collections.abc import Mapping
from functools import cache

import numpy as np
import pytest
import sympy as sp
from robots import random_robot, random_robot_data

from robomodel.compiled import kernel_cache as build
from robomodel.compiled import model as compiled
from robomodel.compiled.codegen import kernel_source
from robomodel.compiled.model import NOT_IN_KERNELS, compile_model, robot_fingerprint
from robomodel.description.robot import Frame, Limits, Robot
from robomodel.description.robot_file import load_robot, parse_robot
from robomodel.description.transforms import Elementary
from robomodel.numeric.lambdified_model import NumericModel
from robomodel.symbolic.lagrange import SymbolicModel, choose_simplify

pin = pytest.importorskip("pinocchio")
from pinocchio_builder import pinocchio_model  # noqa: E402

# Robots whose derivation is cheap (see test_pinocchio_oracle), spread over 2..7 links.
ROBOTS = ["mp5", (5, 2), (6, 5), (0, 7)]
RTOL = 1e-9


def _robot(key):
    return load_robot("mp5") if key == "mp5" else random_robot(*key)


@cache
def _model(key):
    return compile_model(_robot(key))


@cache
def _peer(key):
    model, frame = pinocchio_model(_robot(key))
    return model, model.createData(), frame


def _states(n: int, count: int, seed: int = 0):
    rng = np.random.default_rng(seed)
    return (rng.uniform(-2, 2, size=(count, n)) for _ in range(3))


def _close(actual, expected, what):
    scale = max(1.0, float(np.max(np.abs(expected))))
    err = float(np.max(np.abs(np.asarray(actual) - expected)))
    assert err <= RTOL * scale, f"{what}: error {err:.3g} (scale {scale:.3g})"


@pytest.mark.parametrize("key", ROBOTS, ids=str)
def test_compiled_dynamics_match_pinocchio(key):
    m = _model(key)
    assert m.backend == "c"
    pm, pd, _ = _peer(key)
    qs, vs, ts = _states(m.n, 5, seed=1)
    for q, v, t in zip(qs, vs, ts, strict=True):
        _close(m.mass_matrix(q), pin.crba(pm, pd, q), f"{key} M")
        pd.M[:] = 0
        _close(m.bias(q, v), pin.nonLinearEffects(pm, pd, q, v), f"{key} h")
        _close(m.gravity(q), pin.computeGeneralizedGravity(pm, pd, q), f"{key} g")
        _close(m.forward_dynamics(q, v, t), pin.aba(pm, pd, q, v, t), f"{key} aba")
        _close(m.inverse_dynamics(q, v, t), pin.rnea(pm, pd, q, v, t), f"{key} rnea")
        _close(m.coriolis_matrix(q, v) @ v + m.gravity(q), m.bias(q, v), f"{key} C qd + g")


@pytest.mark.parametrize("key", ROBOTS, ids=str)
def test_coriolis_matrix_is_the_christoffel_one(key):
    # mp5 (canonical form) compiles C from its Christoffel symbols; the skew arms take it as
    # ½ ∂h/∂q̇ by composite bodies (spatial_derivatives.coriolis_matrix). Both must be the
    # Christoffel C, which is also the
    # one Pinocchio computes (so that Ṁ − 2C is skew), to a relative 1e-9 at any speed: C is
    # linear in q̇, so its size, not 1, is the scale. At rest it is exactly zero.
    m = _model(key)
    pm, pd, _ = _peer(key)
    symbolic = NumericModel(m.symbolic)
    rng = np.random.default_rng(4)
    q = rng.uniform(-2, 2, m.n)
    assert not np.any(m.coriolis_matrix(q, np.zeros(m.n)))
    for speed in (1e-6, 1.0, 1e3):
        q, v = rng.uniform(-2, 2, m.n), speed * rng.uniform(-1, 1, m.n)
        c = m.coriolis_matrix(q, v)
        for name, expected in (
            ("Pinocchio", pin.computeCoriolisMatrix(pm, pd, q, v)),
            ("Christoffel", symbolic.coriolis_matrix(q, v)),
        ):
            err = float(np.max(np.abs(c - expected)))
            assert err <= 1e-9 * float(np.max(np.abs(expected))), (key, name, speed, err)
    batch_q, batch_v = rng.uniform(-2, 2, (4, m.n)), rng.uniform(-3, 3, (4, m.n))
    batch = m.coriolis_matrix(batch_q, batch_v)
    for k in range(4):
        assert np.array_equal(batch[k], m.coriolis_matrix(batch_q[k], batch_v[k]))
    mass = m.mass_matrix(batch_q)
    assert np.array_equal(mass, np.swapaxes(mass, 1, 2))  # exactly symmetric


@pytest.mark.parametrize("key", ROBOTS, ids=str)
def test_compiled_kinematics_match_pinocchio(key):
    m = _model(key)
    pm, pd, frame = _peer(key)
    for q in _states(m.n, 3, seed=2):
        q = q[0]
        pin.forwardKinematics(pm, pd, q)
        pin.updateFramePlacements(pm, pd)
        _close(m.tool(q), pd.oMf[frame].translation, f"{key} tool")
        jac = pin.computeFrameJacobian(pm, pd, q, frame, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        _close(m.jacobian(q), jac, f"{key} Jacobian")
        last = m.frames(q)[-1]
        _close(last[:3, :3], pd.oMf[frame].rotation, f"{key} last frame")


@pytest.mark.parametrize("key", ROBOTS, ids=str)
def test_batch_matches_single_state(key):
    m = _model(key)
    qs, vs, ts = _states(m.n, 50, seed=3)
    checks = {
        "forward_dynamics": (m.forward_dynamics, (qs, vs, ts)),
        "inverse_dynamics": (m.inverse_dynamics, (qs, vs, ts)),
        "mass_matrix": (m.mass_matrix, (qs,)),
        "bias": (m.bias, (qs, vs)),
        "tool": (m.tool, (qs,)),
        "jacobian": (m.jacobian, (qs,)),
        "energy": (m.energy, (qs, vs)),
    }
    for name, (fn, args) in checks.items():
        batch = fn(*args)
        assert batch.shape[0] == 50, name
        for i in range(50):
            one = fn(*(a[i] for a in args))
            scale = max(1.0, float(np.max(np.abs(one))))
            assert np.max(np.abs(batch[i] - one)) <= 1e-12 * scale, f"{name} state {i}"


def test_python_fallback_agrees_with_c():
    m = _model((5, 2))
    py = compile_model(_robot((5, 2)), backend="python")
    assert py.backend == "python"
    qs, vs, ts = _states(m.n, 4, seed=4)
    _close(py.forward_dynamics(qs, vs, ts), m.forward_dynamics(qs, vs, ts), "fallback aba")
    _close(py.inverse_dynamics(qs[0], vs[0], ts[0]), m.inverse_dynamics(qs[0], vs[0], ts[0]), "id")
    _close(py.energy(qs, vs), m.energy(qs, vs), "fallback energy")


def test_no_compiler_falls_back_and_says_so_once(monkeypatch, tmp_path):
    monkeypatch.setenv(build.CACHE_ENV, str(tmp_path))
    monkeypatch.setattr(build, "compiler", lambda: None)
    monkeypatch.setattr(compiled, "_warned", False)
    robot = _robot((5, 2))
    with pytest.warns(RuntimeWarning, match="no C compiler"):
        first = compile_model(robot, cache=False)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        second = compile_model(robot, cache=False)
    assert first.backend == second.backend == "python"
    q = np.array([0.3, -0.2])
    _close(first.mass_matrix(q), _model((5, 2)).mass_matrix(q), "fallback M")
    with pytest.raises(build.BuildError, match="no C compiler"):
        compile_model(robot, cache=False, backend="c")


def test_cached_and_fresh_kernels_agree_exactly(monkeypatch, tmp_path):
    monkeypatch.setenv(build.CACHE_ENV, str(tmp_path))
    robot = _robot((5, 2))
    fresh = compile_model(robot)
    assert not fresh.info.from_cache
    files = sorted(p.name for p in tmp_path.iterdir())
    assert any(f.endswith(".so") for f in files) and any(f.endswith(".json") for f in files)
    assert not any(f.startswith(".") for f in files), f"temporary files left: {files}"
    cached = compile_model(robot)
    assert cached.info.from_cache and cached.info.module == fresh.info.module
    qs, vs, ts = _states(2, 20, seed=5)
    assert np.array_equal(cached.forward_dynamics(qs, vs, ts), fresh.forward_dynamics(qs, vs, ts))
    assert np.array_equal(cached.jacobian(qs), fresh.jacobian(qs))


def test_cache_key_follows_the_robot_content():
    data = random_robot_data(5, 2)
    a = parse_robot(data, source="a.toml")
    data["links"][1]["mass"] = float(data["links"][1]["mass"]) + 0.5
    b = parse_robot(data, source="b.toml")
    assert robot_fingerprint(a) != robot_fingerprint(b)
    assert robot_fingerprint(a) == robot_fingerprint(parse_robot(random_robot_data(5, 2)))


def test_simplify_choice():
    assert choose_simplify(load_robot("mp5")) == "fourier"
    assert choose_simplify(random_robot(0, 7)) == "none"


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda m: m.forward_dynamics(np.zeros(4), np.zeros(5), np.zeros(5)), "5 entries"),
        (
            lambda m: m.forward_dynamics(np.zeros((3, 5)), np.zeros((2, 5)), np.zeros((3, 5))),
            "same",
        ),
        (lambda m: m.mass_matrix(np.zeros((2, 2, 5))), "3 dimensions"),
        (lambda m: m.mass_matrix(["a"] * 5), "real numbers"),
        (lambda m: m.mass_matrix(np.zeros(6)), "got 6"),
    ],
)
def test_bad_arrays_give_clear_errors(call, message):
    with pytest.raises(ValueError, match=message):
        call(_model("mp5"))


def test_lists_are_accepted():
    m = _model("mp5")
    assert np.allclose(m.gravity([0, 0, 0, 0, 0]), m.gravity(np.zeros(5)))


def test_singular_mass_matrix_is_reported(monkeypatch, tmp_path):
    monkeypatch.setenv(build.CACHE_ENV, str(tmp_path))
    data = random_robot_data(5, 2)
    data["links"][1]["mass"] = 0.0
    data["links"][1]["inertia"] = [0.0] * 6
    m = compile_model(parse_robot(data))
    with pytest.raises(ValueError, match="not positive definite at this state"):
        m.forward_dynamics(np.zeros(2), np.zeros(2), np.ones(2))
    with pytest.raises(ValueError, match="at state 0"):
        m.forward_dynamics(np.zeros((3, 2)), np.zeros((3, 2)), np.ones((3, 2)))


def test_symbolic_parameters_are_refused():
    with pytest.raises(ValueError, match="a2"):
        compile_model(load_robot("mp5", symbolic=["a2"]))


def test_a_build_says_each_stage_when_asked(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv(build.CACHE_ENV, str(tmp_path))
    robot = random_robot(8, 2)
    compile_model(robot, progress=True)
    err = capsys.readouterr().err
    stages = [line for line in err.splitlines() if line.startswith("robomodel: ")]
    assert len(stages) == 4, err
    assert "deriving the model" in stages[0] and "2 joints" in stages[0]
    assert re.search(r"takes about \d+ s", stages[0])  # a rough estimate, said first
    assert "form: " in stages[1]  # which form, and why
    assert "KiB of C" in stages[2] and "kept in the cache" in stages[3]
    compile_model(robot, progress=True)  # from the cache: nothing to say
    compile_model(random_robot(9, 2), progress=False)
    assert capsys.readouterr().err == ""


def test_a_build_is_never_silent_off_a_terminal(tmp_path, monkeypatch, capsys):
    # stderr captured (not a terminal), nothing asked: one line when the build starts,
    # with its rough duration, and one when it ends; nothing on stdout; a cached load is
    # silent.
    monkeypatch.setenv(build.CACHE_ENV, str(tmp_path))
    robot = random_robot(10, 2)
    compile_model(robot)
    out, err = capsys.readouterr()
    assert out == ""
    lines = err.splitlines()
    assert len(lines) == 2, err
    assert "building the kernels of random10 (2 joints)" in lines[0]
    assert re.search(r"takes about \d+ s", lines[0])
    assert re.search(r"built the kernels of random10 in \d+\.\d s", lines[1])
    compile_model(robot)
    assert capsys.readouterr() == ("", "")


def test_the_estimate_of_a_build_is_the_last_one_of_that_size(tmp_path, monkeypatch):
    from robomodel.compiled.build_progress import TYPICAL_SECONDS, rough_seconds

    monkeypatch.setenv(build.CACHE_ENV, str(tmp_path))
    assert rough_seconds(2, build.cache_entries()) == TYPICAL_SECONDS[2]  # nothing built yet
    compile_model(random_robot(11, 2), progress=False)
    (entry,) = [e for e in build.cache_entries() if e.get("dof") == 2]
    total = entry["derive_seconds"] + entry["seconds"]
    assert rough_seconds(2, build.cache_entries()) == pytest.approx(total, rel=1e-12)
    assert rough_seconds(3, build.cache_entries()) == TYPICAL_SECONDS[3]


def test_a_cached_load_decides_nothing_and_keeps_the_form_the_build_chose(tmp_path, monkeypatch):
    from robomodel.symbolic import lagrange

    monkeypatch.setenv(build.CACHE_ENV, str(tmp_path))
    robot = random_robot(8, 3)
    first = compile_model(robot)
    assert not first.info.from_cache and first.info.simplify == "none"

    def no_decision(*args, **kwargs):
        raise AssertionError("a cached load derived or probed the model")

    monkeypatch.setattr(compiled, "choose_simplify", no_decision)
    monkeypatch.setattr(lagrange.SymbolicModel, "__init__", no_decision)
    again = compile_model(robot)
    assert again.info.from_cache and again.info.simplify == "none"


def _changed(value, annotation: str):
    """A value of the kind ``annotation`` names that differs from ``value``."""
    swaps = {"revolute": "prismatic", "prismatic": "revolute", "x": "y", "y": "z", "z": "x"}
    swaps |= {"R": "T", "T": "R"}
    if isinstance(value, bool):
        return not value
    if isinstance(value, str):
        return swaps.get(value, value + "_changed")
    if isinstance(value, int):
        return -value if value in (1, -1) else value + 1
    if isinstance(value, sp.Basic | float):
        return sp.sympify(value) + sp.Rational(1, 7)
    if isinstance(value, Limits):
        return Limits(lower=-1.0, upper=1.0)
    if isinstance(value, Mapping):
        return {**value, "changed": sp.Integer(1)}
    if dataclasses.is_dataclass(value):  # a joint: one of its own fields
        return dataclasses.replace(value, viscous=value.viscous + 1)
    if isinstance(value, tuple):
        if "Elementary" in annotation:
            return (*value, Elementary("R", "x", sp.Rational(1, 7)))
        if "Frame" in annotation:
            return (*value, Frame("changed", 1, (Elementary("T", "z", sp.Rational(1, 7)),)))
        if "Link" in annotation:
            return (*value[:-1], dataclasses.replace(value[-1], mass=value[-1].mass + 1))
        if not value:  # a direction of sympy numbers
            return (sp.Integer(0), sp.Integer(0), sp.Integer(1))
        return (_changed(value[0], annotation), *value[1:])
    raise AssertionError(f"no change known for a {type(value).__name__} ({annotation})")


def _with(robot: Robot, owner: str, name: str, value) -> Robot:
    """``robot`` with the field ``name`` of its ``owner`` (its first link's ...) set."""
    link = robot.links[0]
    if owner == "Robot":
        return dataclasses.replace(robot, **{name: value})
    if owner == "Frame":
        frames = (dataclasses.replace(robot.frames[0], **{name: value}), *robot.frames[1:])
        return dataclasses.replace(robot, frames=frames)
    if owner == "Elementary":
        transform = (dataclasses.replace(link.transform[0], **{name: value}), *link.transform[1:])
        link = dataclasses.replace(link, transform=transform)
    elif owner == "Joint":
        link = dataclasses.replace(link, joint=dataclasses.replace(link.joint, **{name: value}))
    else:
        link = dataclasses.replace(link, **{name: value})
    return dataclasses.replace(robot, links=(link, *robot.links[1:]))


def test_the_fingerprint_holds_every_field_that_the_kernels_depend_on():
    # Every field of the description's dataclasses, a field added later too: each changed
    # in turn changes the key, except the ones named as not in the kernels.
    base = load_robot("mp5")
    frame = Frame("probe", 2, (Elementary("T", "x", sp.Rational(1, 10)),))
    base = dataclasses.replace(base, frames=(*base.frames, frame))
    key = robot_fingerprint(base)
    link = base.links[0]
    owners = {"Robot": base, "Link": link, "Joint": link.joint}
    owners |= {"Elementary": link.transform[0], "Frame": base.frames[0]}
    seen = set()
    for owner, instance in owners.items():
        for f in dataclasses.fields(instance):
            value = _changed(getattr(instance, f.name), str(f.type))
            changed = robot_fingerprint(_with(base, owner, f.name, value)) != key
            seen.add((owner, f.name))
            if (owner, f.name) in NOT_IN_KERNELS:
                assert not changed, f"{owner}.{f.name} changed the key but is not in the kernels"
            else:
                assert changed, f"{owner}.{f.name} is not in the fingerprint"
    assert seen >= NOT_IN_KERNELS  # no stale name in the list


def test_the_fields_left_out_of_the_fingerprint_change_no_kernel():
    base = load_robot("pendulum2")
    code = kernel_source(SymbolicModel(base))
    owners = {"Robot": base, "Link": base.links[0], "Joint": base.links[0].joint}
    for owner, name in sorted(NOT_IN_KERNELS):
        field = next(f for f in dataclasses.fields(owners[owner]) if f.name == name)
        value = _changed(getattr(owners[owner], name), str(field.type))
        robot = _with(base, owner, name, value)
        assert kernel_source(SymbolicModel(robot)) == code, f"{owner}.{name} changes the C"


def test_one_form_one_entry_whoever_names_it(tmp_path, monkeypatch):
    # "auto" and the form it chose are the same entry, in either order; a second "auto"
    # after an explicit build derives nothing (an alias keeps the decision).
    from robomodel.symbolic import lagrange

    monkeypatch.setenv(build.CACHE_ENV, str(tmp_path / "a"))
    robot = random_robot(8, 3)
    auto = compile_model(robot, progress=False)
    named = compile_model(robot, simplify=auto.info.simplify, progress=False)
    assert named.info.from_cache and named.info.module == auto.info.module
    assert len(_kernel_entries()) == 1  # (and the runtime, where this process built it)

    monkeypatch.setenv(build.CACHE_ENV, str(tmp_path / "b"))
    named = compile_model(robot, simplify=auto.info.simplify, progress=False)
    assert not named.info.from_cache
    again = compile_model(robot, progress=False)  # derives (to decide), compiles nothing
    assert again.info.from_cache and again.info.module == named.info.module
    assert len(_kernel_entries()) == 1

    def no_decision(*args, **kwargs):
        raise AssertionError("a cached load derived or probed the model")

    monkeypatch.setattr(compiled, "choose_simplify", no_decision)
    monkeypatch.setattr(lagrange.SymbolicModel, "__init__", no_decision)
    third = compile_model(robot, progress=False)
    assert third.info.from_cache and third.info.module == named.info.module
    other = "fourier" if named.info.simplify == "none" else "none"
    with pytest.raises(AssertionError, match="derived"):  # another form: another build
        compile_model(robot, simplify=other, progress=False)


def _kernel_entries() -> list[dict]:
    """The cache's entries of robots (not the runtime's)."""
    return [e for e in build.cache_entries() if e.get("robot")]


def test_a_model_derived_already_is_not_derived_again(tmp_path, monkeypatch):
    from robomodel.symbolic import lagrange

    monkeypatch.setenv(build.CACHE_ENV, str(tmp_path))
    robot = random_robot(12, 2)
    symbolic = SymbolicModel(robot)

    def no_derivation(*args, **kwargs):
        raise AssertionError("derived the model again")

    with monkeypatch.context() as m:
        m.setattr(lagrange.SymbolicModel, "__init__", no_derivation)
        model = compile_model(robot, symbolic=symbolic, progress=False)
    assert not model.info.from_cache and model.info.simplify == symbolic.simplify
    assert model.symbolic is symbolic
    again = compile_model(robot, simplify=symbolic.simplify, progress=False)
    assert again.info.from_cache and again.info.module == model.info.module
    with pytest.raises(ValueError, match="another robot"):
        compile_model(random_robot(13, 2), symbolic=symbolic)
    with pytest.raises(ValueError, match="run-time parameters"):
        compile_model(
            load_robot("mp5"), symbolic=SymbolicModel(load_robot("mp5")), parameters=["m5"]
        )
