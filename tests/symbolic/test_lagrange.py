"""Properties of the Lagrange model on random robots (hypothesis), and agreement with the
independent recursive Newton-Euler algorithm. Tolerances are relative, stated per test."""

from __future__ import annotations

from functools import cache

import numpy as np
import pytest
import sympy as sp
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from robots import random_robot

from robomodel.description.robot_file import load_robot
from robomodel.numeric.lambdified_model import NumericModel
from robomodel.numeric.newton_euler_numeric import Chain
from robomodel.symbolic.lagrange import SymbolicModel, pseudo_inertia

# Random chains covering 1, 3, 4, 5, 6 and 7 links (joint mixes r, ppr, prpr, rrpp, rprpp,
# rpprrr, prrrpr, rrrrrrp), chosen to derive in a few seconds each with simplify="none".
SEEDS = [11, 9, 1, 6, 5, 3, 8, 7]


@cache
def models(seed: int, simplify: str = "none"):
    robot = random_robot(seed)
    model = SymbolicModel(robot, simplify=simplify)
    return robot, model, NumericModel(model), Chain.from_robot(robot)


def states(n: int, rng: np.random.Generator):
    return rng.uniform(-2, 2, n), rng.uniform(-2, 2, n), rng.uniform(-2, 2, n)


def rel(a, b) -> float:
    return float(np.max(np.abs(np.asarray(a) - np.asarray(b))) / max(1.0, np.max(np.abs(b))))


hyp = settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow])


@hyp
@given(seed=st.sampled_from(SEEDS), state=st.integers(0, 2**31))
def test_mass_matrix_symmetric_positive_definite(seed, state):
    robot, _, num, _ = models(seed)
    q, _, _ = states(robot.dof, np.random.default_rng(state))
    m = num.mass_matrix(q)
    assert np.allclose(m, m.T, rtol=0, atol=1e-12 * max(1, np.abs(m).max()))
    assert np.linalg.eigvalsh(m).min() > 0


@hyp
@given(seed=st.sampled_from(SEEDS), state=st.integers(0, 2**31))
def test_mdot_minus_2c_is_skew(seed, state):
    """Ṁ - 2C is skew-symmetric; Ṁ by a central difference along q̇ (error ~ h² ≈ 1e-10)."""
    robot, _, num, _ = models(seed)
    q, qd, _ = states(robot.dof, np.random.default_rng(state))
    h = 1e-5
    mdot = (num.mass_matrix(q + h * qd) - num.mass_matrix(q - h * qd)) / (2 * h)
    n = mdot - 2 * num.coriolis_matrix(q, qd)
    assert rel(n + n.T, np.zeros_like(n)) < 1e-7 * max(1.0, np.abs(n).max())


@hyp
@given(seed=st.sampled_from(SEEDS), state=st.integers(0, 2**31))
def test_energy_balance(seed, state):
    """d(T + P)/dt = q̇·Q along the motion q̈ = FD(q, q̇, Q), by a central difference in t."""
    robot, _, num, _ = models(seed)
    rng = np.random.default_rng(state)
    q, qd, tau = states(robot.dof, rng)
    qdd = num.forward_dynamics(q, qd, tau)
    dt = 1e-5

    def energy(s):
        return sum(num.energy(q + s * qd + 0.5 * s**2 * qdd, qd + s * qdd))

    de = (energy(dt) - energy(-dt)) / (2 * dt)
    assert abs(de - qd @ tau) < 1e-6 * max(1.0, abs(qd @ tau), np.abs(tau).max())


@pytest.mark.parametrize("seed", SEEDS)
def test_lagrange_agrees_with_newton_euler(seed):
    robot, _, num, chain = models(seed)
    rng = np.random.default_rng(seed)
    for _ in range(3):
        q, qd, qdd = states(robot.dof, rng)
        assert rel(num.mass_matrix(q), chain.mass_matrix(q)) < 1e-9
        assert rel(num.bias(q, qd), chain.bias(q, qd)) < 1e-9
        assert rel(num.inverse_dynamics(q, qd, qdd), chain.inverse_dynamics(q, qd, qdd)) < 1e-9
        t_rnea = chain.kinetic_energy(q, qd)
        assert abs(num.energy(q, qd)[0] - t_rnea) < 1e-9 * max(1.0, t_rnea)


@pytest.mark.parametrize("seed", [0, 5])
def test_canonical_and_raw_models_agree(seed):
    """The Fourier-compacted model equals the unsimplified one (small random robots)."""
    robot = random_robot(seed, n=2)
    fast = NumericModel(SymbolicModel(robot, simplify="fourier"))
    raw = NumericModel(SymbolicModel(robot, simplify="none"))
    rng = np.random.default_rng(seed)
    q, qd, _ = states(2, rng)
    assert rel(fast.mass_matrix(q), raw.mass_matrix(q)) < 1e-12
    assert rel(fast.coriolis_matrix(q, qd), raw.coriolis_matrix(q, qd)) < 1e-12
    assert rel(fast.gravity(q), raw.gravity(q)) < 1e-12


def test_pseudo_inertia_matches_the_papers_relations():
    """J_yy + J_zz = J_x etc., and the mp5 values give the paper's 0.005 m terms."""
    link = load_robot("mp5").resolved().links[1]  # m = 60 kg, i = 0.1 m
    h = pseudo_inertia(link)
    assert h[0, 0] == h[1, 1] == h[2, 2] == sp.Rational(60, 400)  # m i^2 / 4
    assert h[1, 1] + h[2, 2] == sp.Rational(60 * 5, 1000)  # J_x = m i^2 / 2 = 0.005 m
    assert h[3, 3] == 60


def test_pseudo_inertia_of_an_offset_point_mass():
    link = random_robot(1, n=1).links[0]
    m = sp.Symbol("m", positive=True)
    x, y, z = sp.symbols("x y z", real=True)
    from dataclasses import replace

    point = replace(link, mass=m, com=(x, y, z), inertia=(0,) * 6)
    h = pseudo_inertia(point)
    r = sp.Matrix([x, y, z, 1])
    assert sp.simplify(h - m * r * r.T) == sp.zeros(4, 4)


def test_mp5_model_structure():
    model = SymbolicModel(load_robot("mp5", symbolic=["a2", "a5", "m5", "i"]))
    a2, a5, m5, i = (sp.Symbol(s, real=True) for s in ("a2", "a5", "m5", "i"))
    q2, q4 = model.q[1], model.q[3]
    # Only q2 + q4 appears: q2 and q4 turn about the same vertical axis line.
    assert model.M.free_symbols & set(model.q) == {q2, q4}
    assert (
        sp.simplify(
            model.M[0, 3] - (a2 * a5 * m5 * sp.cos(q2 + q4) + a5**2 * m5 + i**2 * (20 + m5) / 2)
        )
        == 0
    )
    assert sp.simplify(model.M[4, 4] - i**2 * m5 / 2) == 0
    assert sp.expand(model.g[2] - sp.Rational(981, 100) * (50 + m5)) == 0
