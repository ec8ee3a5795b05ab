"""Joint friction and rotor inertia in the compiled kernels, against Pinocchio.

Pinocchio's CRBA, RNEA and ABA include ``model.armature`` (the rotor inertia
``armature·gear_ratio²`` per joint, set by ``tests/pinocchio_builder.py``); friction is in
none of them, so the oracle for ``h`` is ``rnea(q, q̇, 0) + viscous q̇ + coulomb sign(q̇)``
and for ``q̈`` it is ``aba(q, q̇, τ - F)``. Every route is checked: mp5 in the canonical form
(Lagrange kernels, and the recursive ones forced), PUMA 560 and a random 6-link arm in the
general form (M by Newton–Euler columns, h as velocity terms + g + F, C by polarization,
the articulated-body algorithm), each also through the lambdify fallback. A robot without
drives gets exactly the kernels it had.
"""

from __future__ import annotations

from dataclasses import replace
from functools import cache
from pathlib import Path

import numpy as np
import pytest
import sympy as sp
from drives import coefficients, friction, with_drives
from robots import random_robot

from robomodel.compiled import kernel_cache as build
from robomodel.compiled.codegen import kernel_source, module_source
from robomodel.compiled.model import BuildInfo, CompiledModel, compile_model
from robomodel.description.robot import Joint
from robomodel.description.robot_file import load_robot
from robomodel.numeric.newton_euler_numeric import Chain
from robomodel.symbolic.lagrange import SymbolicModel

pin = pytest.importorskip("pinocchio")
from pinocchio_builder import pinocchio_model  # noqa: E402

# PUMA 560 as published has two inertias no real body has (read with a warning each).
pytestmark = pytest.mark.filterwarnings("ignore::robomodel.description.validation.RobotFileWarning")

RTOL = 1e-9  # relative to the largest entry (at least 1), as the Pinocchio oracle tests
PUMA = Path(__file__).resolve().parents[2] / "examples" / "puma560.toml"

ROBOTS = ["mp5", "puma560", "random"]


@cache
def _robot(key: str):
    base = {
        "mp5": lambda: load_robot("mp5"),
        "puma560": lambda: load_robot(PUMA),
        "random": lambda: random_robot(4, 6, digits=None),
    }[key]()
    return with_drives(base, seed=len(key)).resolved()


@pytest.fixture(scope="module")
def compiled(tmp_path_factory):
    """``compiled(key, backend)``: the model of ``_robot(key)``, built once per module."""
    built: dict[tuple[str, str], CompiledModel] = {}

    def get(key: str, backend: str) -> CompiledModel:
        if backend != "python" and build.compiler() is None:
            pytest.skip("no C compiler")
        if (key, backend) in built:
            return built[key, backend]
        robot = _robot(key)
        if backend == "recursive":  # the Newton–Euler and articulated-body kernels forced
            symbolic = SymbolicModel(robot)
            name = f"_robomodel_test_drives_{key}"
            source = module_source(symbolic, name, recursive=True)
            module = build.build_module(name, source, tmp_path_factory.mktemp(key))
            info = BuildInfo("c", name, False, 0.0, symbolic.simplify)
            built[key, backend] = CompiledModel(robot, module, info)
        else:
            built[key, backend] = compile_model(robot, backend=backend)
        return built[key, backend]

    return get


def _states(robot, seed: int, count: int = 4):
    """Random ``(q, q̇, q̈, τ)``; one joint at rest in the last (sign(0) = 0 on both sides)."""
    rng = np.random.default_rng(seed)
    for k in range(count):
        q, qd, qdd = rng.uniform(-2, 2, size=(3, robot.dof))
        if k == count - 1:
            qd[1] = 0.0
        yield q, qd, qdd, 20 * rng.normal(size=robot.dof)


def _error(actual, expected) -> float:
    """``max|a - b| / max(1, max|b|)``."""
    actual, expected = np.asarray(actual, dtype=float), np.asarray(expected, dtype=float)
    assert actual.shape == expected.shape
    return float(np.max(np.abs(actual - expected)) / max(1.0, np.max(np.abs(expected))))


class _Oracle:
    """Pinocchio's answers with the drives: armature in the model, friction added here."""

    def __init__(self, robot) -> None:
        self.robot = robot
        self.model, _ = pinocchio_model(robot)
        assert np.array_equal(self.model.armature, coefficients(robot)[2])

    def _data(self):
        return self.model.createData()

    def mass_matrix(self, q):
        m = pin.crba(self.model, self._data(), q)
        return np.triu(m) + np.triu(m, 1).T

    def rigid_bias(self, q, qd):
        return pin.rnea(self.model, self._data(), q, qd, np.zeros_like(qd))

    def gravity(self, q):
        return pin.computeGeneralizedGravity(self.model, self._data(), q)

    def bias(self, q, qd):
        return self.rigid_bias(q, qd) + friction(self.robot, qd)

    def inverse_dynamics(self, q, qd, qdd):
        return pin.rnea(self.model, self._data(), q, qd, qdd) + friction(self.robot, qd)

    def forward_dynamics(self, q, qd, tau):
        return pin.aba(self.model, self._data(), q, qd, tau - friction(self.robot, qd))


# (a general arm takes the recursive kernels anyway: "recursive" only for mp5)
ROUTES = [(key, backend) for key in ROBOTS for backend in ("c", "python")] + [("mp5", "recursive")]


@pytest.mark.parametrize(("key", "backend"), ROUTES, ids=str)
def test_kernels_with_drives_match_pinocchio(compiled, key, backend):
    model, robot = compiled(key, backend), _robot(key)
    assert model.info.simplify == ("fourier" if key == "mp5" else "none")
    oracle, chain = _Oracle(robot), Chain.from_robot(robot)
    worst: dict[str, float] = {}
    for q, qd, qdd, tau in _states(robot, seed=len(key) + len(backend)):
        m, pin_g = model.mass_matrix(q), oracle.gravity(q)
        pairs = {
            "M": (m, oracle.mass_matrix(q)),
            "g": (model.gravity(q), pin_g),
            "h": (model.bias(q, qd), oracle.bias(q, qd)),
            "C q̇": (model.coriolis_matrix(q, qd) @ qd, oracle.rigid_bias(q, qd) - pin_g),
            "τ": (model.inverse_dynamics(q, qd, qdd), oracle.inverse_dynamics(q, qd, qdd)),
            "q̈": (model.forward_dynamics(q, qd, tau), oracle.forward_dynamics(q, qd, tau)),
            "T": (model.energy(q, qd)[0], 0.5 * qd @ oracle.mass_matrix(q) @ qd),
            "F": (model.friction(qd), friction(robot, qd)),
            "chain h": (chain.bias(q, qd), oracle.bias(q, qd)),
            "chain q̈": (chain.forward_dynamics(q, qd, tau), oracle.forward_dynamics(q, qd, tau)),
        }  # fmt: skip
        for what, (ours, theirs) in pairs.items():
            worst[what] = max(worst.get(what, 0.0), _error(ours, theirs))
        assert np.array_equal(m, m.T)
        assert np.linalg.eigvalsh(m).min() > 0
    bad = {k: f"{v:.2e}" for k, v in worst.items() if v > RTOL}
    assert not bad, f"{key} ({backend}): {bad}"


@pytest.mark.parametrize("key", ROBOTS)
def test_mdot_minus_2c_stays_skew_with_rotors(compiled, key):
    """Ṁ by a central difference along q̇: ``N = Ṁ - 2C`` has ``N + Nᵀ = 0`` (to the
    difference's truncation, 1e-6 relative), the drives being constant in q."""
    model, robot = compiled(key, "c"), _robot(key)
    for q, qd, _, _ in _states(robot, seed=11, count=3):
        s = 1e-5
        mdot = (model.mass_matrix(q + s * qd) - model.mass_matrix(q - s * qd)) / (2 * s)
        n = mdot - 2 * model.coriolis_matrix(q, qd)
        scale = max(1.0, float(np.max(np.abs(mdot))))
        assert np.max(np.abs(n + n.T)) < 1e-6 * scale


@pytest.mark.parametrize("key", ["mp5", "random"])
def test_batches_with_friction_are_the_single_states_bit_for_bit(compiled, key):
    """The batch path of forward dynamics (two states per instruction where the
    articulated-body kernel is used: ``lanes_sign`` for Coulomb friction) and of h."""
    model, robot = compiled(key, "c"), _robot(key)
    rng = np.random.default_rng(5)
    q, qd, tau = rng.uniform(-2, 2, size=(3, 9, robot.dof))
    qd[::3, 0] = 0.0  # sign(0) = 0 in both lanes
    batch = model.forward_dynamics(q, qd, tau)
    single = np.array([model.forward_dynamics(*row) for row in zip(q, qd, tau, strict=True)])
    assert np.array_equal(batch, single)
    each = np.array([model.bias(a, b) for a, b in zip(q, qd, strict=True)])
    assert np.array_equal(model.bias(q, qd), each)
    assert np.array_equal(model.friction(qd), friction(robot, qd))


def _zero_drives(robot):
    """The fields set explicitly, to values that add nothing (a geared rotor of no inertia)."""
    zero = sp.Integer(0)
    links = tuple(
        replace(
            link,
            joint=replace(link.joint, viscous=zero, coulomb=zero, armature=zero, gear_ratio=7),
        )
        for link in robot.links
    )
    return replace(robot, links=links)


def _no_drives(robot):
    """The robot with every drive field at its default (examples/puma560.toml has drives)."""
    plain = Joint("q", "revolute", "z", 0)
    defaults = {k: getattr(plain, k) for k in ("viscous", "coulomb", "armature", "gear_ratio")}
    links = tuple(replace(link, joint=replace(link.joint, **defaults)) for link in robot.links)
    return replace(robot, links=links)


@pytest.mark.parametrize("key", ["mp5", "puma560"])
def test_without_drives_the_kernels_are_unchanged(key):
    base = _no_drives(load_robot("mp5") if key == "mp5" else load_robot(PUMA))
    plain = kernel_source(SymbolicModel(base))
    assert kernel_source(SymbolicModel(_zero_drives(base))) == plain
    assert "k_friction" not in plain and "ROBOMODEL_FRICTION" not in plain
    assert "sign" not in plain and "(qd[0]) > 0" not in plain
    drives = kernel_source(SymbolicModel(_robot(key)))
    assert "#define ROBOMODEL_FRICTION 1" in drives
    assert "k_friction(const double *qd, double *out)" in drives
    if key == "puma560":  # a general arm: h is velocity terms + g + F, C from the first alone
        assert "k_friction(qd, f);" in drives
    if build.compiler() is None:
        return
    # The same numbers bit for bit from the two builds (different cache entries: the key
    # holds the drive fields).
    a, b = compile_model(base), compile_model(_zero_drives(base))
    assert a.info.module != b.info.module
    for q, qd, qdd, tau in _states(base, seed=3, count=2):
        for name, args in (
            ("mass_matrix", (q,)), ("bias", (q, qd)), ("coriolis_matrix", (q, qd)),
            ("inverse_dynamics", (q, qd, qdd)), ("forward_dynamics", (q, qd, tau)),
            ("energy", (q, qd)),
        ):  # fmt: skip
            assert np.array_equal(getattr(a, name)(*args), getattr(b, name)(*args)), name


def test_friction_of_a_compiled_model_checks_its_input(compiled):
    model = compiled("mp5", "python")
    with pytest.raises(ValueError, match="friction: qd must have 5 entries per state"):
        model.friction(np.zeros(4))
    with pytest.raises(ValueError, match="friction: qd must have 5 entries per state"):
        model.friction(np.zeros((2, 3, 5)))
    qd = np.array([[1.0, -2.0, 0.0, 3.0, -0.5]] * 3)
    assert np.array_equal(model.friction(qd), friction(model.robot, qd))
    plain = CompiledModel(load_robot("mp5"), None, model.info, SymbolicModel(load_robot("mp5")))
    assert np.array_equal(plain.friction(qd), np.zeros((3, 5)))
