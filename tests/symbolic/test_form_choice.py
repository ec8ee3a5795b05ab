"""The automatic choice of form, decided from the frames before anything is derived, and the
canonical U_ij taken from the frames' Fourier terms.

A UR arm as its DH table is written (Robotics Toolbox: ``alpha = pi/2``, exactly) passes the
exact test and the frames' size, and its canonical dynamics ran for minutes before the
derivation's budget stopped them: the bound on M's expansion must send it to the general
form without one canonical product being taken."""

from __future__ import annotations

import pytest
import sympy as sp
from robots import chain_robot, wrist_arm

from robomodel.description.robot_file import load_robot, parse_robot
from robomodel.symbolic import lagrange
from robomodel.symbolic.form_choice import EXPANSION_BUDGET, FRAME_TERMS, choose_form
from robomodel.symbolic.kinematics import frames, revolute_angles, transition_matrices
from robomodel.symbolic.lagrange import SymbolicModel
from robomodel.symbolic.trigonometric import compact_matrix, expansion_size, fourier_terms

# UR5, Universal Robots' DH parameters (m) and masses (kg), centres of mass (m); the
# inertias are round guesses (the DH table publishes none).
UR5 = {
    "d": [0.089159, 0, 0, 0.10915, 0.09465, 0.0823],
    "a": [0, -0.425, -0.39225, 0, 0, 0],
    "alpha": ["pi/2", "0", "0", "pi/2", "-pi/2", "0"],
    "mass": [3.7, 8.393, 2.33, 1.219, 1.219, 0.1879],
    "com": [
        [0, -0.02561, 0.00193],
        [0.2125, 0, 0.11336],
        [0.15, 0, 0.0265],
        [0, -0.0018, 0.01634],
        [0, 0.0018, 0.01634],
        [0, 0, -0.001159],
    ],
}


def ur5_dh(alpha=None):
    alpha = alpha or UR5["alpha"]
    links = [
        {
            "name": f"l{i + 1}",
            "joint": f"q{i + 1}",
            "dh": {"theta": f"q{i + 1}", "d": UR5["d"][i], "a": UR5["a"][i], "alpha": alpha[i]},
            "mass": UR5["mass"][i],
            "com": UR5["com"][i],
            "inertia": [0.01, 0.01, 0.005, 0, 0, 0],
        }
        for i in range(6)
    ]
    return parse_robot({"name": "ur5_dh", "links": links}, source="ur5_dh.toml")


def _canonical_counts(robot):
    """Terms of every frame entry in the canonical form, by sympy: a (frequency, kind) per
    monomial of its coefficient in the prismatic variables."""
    r = robot.resolved()
    angles = revolute_angles(r)
    prismatic = [j.symbol for j in r.joints if j.kind == "prismatic"]
    out = []
    for f in frames(r):
        for e in f[:3, :]:
            terms = fourier_terms(e, angles)
            out.append(
                sum(len(sp.Poly(c, *prismatic).terms()) if prismatic else 1 for c in terms.values())
            )
    return out


@pytest.mark.parametrize(
    "robot",
    [load_robot("mp5"), load_robot("pendulum2"), chain_robot(3), chain_robot(4), wrist_arm()],
    ids=["mp5", "pendulum2", "chain3", "chain4", "wrist_arm"],
)
def test_the_frames_terms_are_those_of_the_canonical_form(robot):
    choice = choose_form(robot)
    assert choice.frame_terms == max(_canonical_counts(robot))


@pytest.mark.parametrize(
    "robot", [load_robot("mp5"), chain_robot(3)], ids=["mp5 (prismatic joints)", "chain3"]
)
def test_the_bound_on_m_bounds_the_canonical_derivations_own_expansion(robot):
    # The raw trace sums M_jk = Σ_i tr(U_ij H_i U_ikᵀ) the canonical derivation expands,
    # built from its own U: the bound is above their largest expansion, and close to it
    # (sympy merges a few like terms of its own).
    model = SymbolicModel(robot, simplify="fourier")
    n = model.n
    total = sp.zeros(n, n)
    for i in range(n):
        h = model.pseudo_inertias[i]
        for j in range(i + 1):
            uh = model.U[i][j][:3, :] * h
            for k in range(j, i + 1):
                uk = model.U[i][k]
                total[j, k] += sum((uh[a, c] * uk[a, c] for a in range(3) for c in range(4)), 0)
    actual = max(expansion_size(total[j, k]) for j in range(n) for k in range(j, n))
    bound = choose_form(robot).inertia_bound
    assert actual <= bound <= 2 * actual, (actual, bound)


def test_an_exact_pi_half_ur_table_takes_the_general_form_without_a_canonical_attempt(
    monkeypatch,
):
    def no_canonical(*args, **kwargs):
        raise AssertionError("a canonical product was taken")

    monkeypatch.setattr(lagrange, "compact", no_canonical)
    robot = ur5_dh()
    choice = choose_form(robot)
    assert choice.simplify == "none"
    assert choice.frame_terms <= FRAME_TERMS  # the frames pass
    assert choice.inertia_bound > EXPANSION_BUDGET  # M would not: 2 220 monomials
    model = SymbolicModel(robot)
    assert model.simplify == "none"
    assert "an entry of M would expand to" in model.form_reason
    assert str(choice.inertia_bound) in model.form_reason
    assert choose_form(wrist_arm()).simplify == "none"


def test_the_exact_test_comes_first_and_decimals_are_not_pi_half():
    decimal = ur5_dh(["1.57079632679", "0", "0", "1.57079632679", "-1.57079632679", "0"])
    choice = choose_form(decimal)
    assert choice.simplify == "none" and "not an exact multiple of π/2" in choice.reason
    assert choice.frame_terms == 0  # nothing multiplied up


@pytest.mark.parametrize(
    ("robot", "form"),
    [
        (load_robot("mp5"), "fourier"),
        (load_robot("mp5", symbolic=["all"]), "fourier"),
        (load_robot("pendulum2"), "fourier"),
        (chain_robot(3), "fourier"),
        (chain_robot(4), "none"),  # by the frames: 25 terms an entry
    ],
    ids=["mp5", "mp5 symbolic", "pendulum2", "chain3", "chain4"],
)
def test_small_canonical_models_keep_their_form(robot, form):
    choice = choose_form(robot)
    assert choice.simplify == form
    assert lagrange.choose_simplify(robot) == form
    if form == "fourier":
        assert 0 < choice.inertia_bound <= EXPANSION_BUDGET
        assert 0 < choice.coriolis_bound <= EXPANSION_BUDGET


def test_a_derivation_past_the_budget_still_falls_back(monkeypatch):
    # Symbolic coefficients count as one monomial in the bound: the derivation's own budget
    # is the net for what the bound under-counts.
    robot = load_robot("mp5", symbolic=["all"])
    assert choose_form(robot).simplify == "fourier"
    monkeypatch.setattr(lagrange, "EXPANSION_BUDGET", 30)  # it peaks at 40
    model = SymbolicModel(robot)
    assert model.simplify == "none"
    assert "ran past its budget" in model.form_reason


@pytest.mark.parametrize(
    "robot",
    [load_robot("mp5"), load_robot("mp5", symbolic=["a2", "m5"]), chain_robot(3)],
    ids=["mp5", "mp5 symbolic", "chain3"],
)
def test_canonical_u_from_the_frames_terms_is_the_product_formula(robot):
    # U_ij = A_0,j-1 · ∂A_{j-1,j}/∂q_j · A_{j,i}, each product brought to the canonical form:
    # the same expressions, structurally, as the frames' terms differentiated.
    model = SymbolicModel(robot, simplify="fourier", pretty=False)
    a, prefix = transition_matrices(model.robot), [sp.eye(4), *model.frames]
    canonical = lambda m: compact_matrix(m, model.angles)  # noqa: E731
    for i in range(model.n):
        for j in range(i + 1):
            tail = sp.eye(4)
            for k in range(i, j, -1):
                tail = canonical(a[k] * tail)
            u = canonical(canonical(prefix[j] * a[j].diff(model.q[j])) * tail)
            assert sp.srepr(u) == sp.srepr(model.U[i][j]), (i, j)
