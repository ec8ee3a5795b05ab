"""The seed paper's printed formulas against the derivation in :mod:`robomodel.symbolic.lagrange`.

Paper: S. Ivanov, T. Zudilova, I. Osetrova, I. Anantchenko, A. Mikalauskas, "Automated
Robotic System with Five Degrees of Freedom" (ITMO University); the OCR text is
``../shared/seed/000_79844ad96fe7bbfb.txt`` (beside the repository). Its formulas are
transcribed here by hand as sympy expressions (``q_i'`` is ``qd_i``, ``q_i''`` is
``qdd_i``, printed decimals are exact rationals: ``0.005`` is ``1/200``). Where the OCR is
garbled the comment says so and the plausible intent is transcribed; the literal reading
is kept too where it is testable.

Where the paper is wrong, the tests assert that ``derived - paper`` equals the specific
missing terms, so they document the error and fail if the derivation changes.
Comparisons are symbolic (``expand`` after ``expand_trig``, ``simplify`` as a fallback) or
numeric, never by strings. A plain-words account is ``docs/paper-notes.md``.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import sympy as sp
from scipy.integrate import solve_ivp

from robomodel.description.robot_file import load_robot
from robomodel.symbolic.lagrange import SymbolicModel

R = sp.Rational
sin, cos = sp.sin, sp.cos
K = R(1, 200)  # the paper's 0.005 = i^2/2 with i = 0.1 m
G = R(981, 100)  # g, m/s^2 (the paper's 9.81)
Q_PAPER = (6000, 1000, 700, 900, R(1, 100))  # the paper's generalized forces Q1..Q5
CATALOG = {"a1": R(3, 10), "a2": R(1, 5), "a4": R(3, 10), "a5": R(1, 5)}
MASSES = (200, 60, 30, 20, 20)  # m1..m5, kg


def rsym(name: str) -> sp.Symbol:
    return sp.Symbol(name, real=True)


A1, A2, A4, A5 = (rsym(n) for n in ("a1", "a2", "a4", "a5"))
T_ = rsym("t")


def is_zero(expr) -> bool:
    e = sp.expand(sp.expand_trig(sp.sympify(expr)))
    return e == 0 or sp.simplify(e) == 0


def assert_same(a, b, what: str = "") -> None:
    assert is_zero(a - b), f"{what}: {sp.expand(sp.expand_trig(a - b))}"


# -- models ---------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def model() -> SymbolicModel:
    """Catalog inertia (COM at the origins, 0.005 m_i moments), lengths and masses symbolic."""
    names = ["a1", "a2", "a4", "a5", "m1", "m2", "m3", "m4", "m5"]
    return SymbolicModel(load_robot("mp5", symbolic=names))


@pytest.fixture(scope="module")
def inertia_model() -> SymbolicModel:
    """Every mass, centre of mass and inertia symbolic (for the paper's z_i terms)."""
    return SymbolicModel(
        load_robot("mp5").with_symbolic_inertia().with_parameters(symbolic=["all"])
    )


@pytest.fixture(scope="module")
def eqs(model) -> list[sp.Eq]:
    """``model.equations()`` (not cached by the model; it takes about a second)."""
    return model.equations()


def masses(m: SymbolicModel) -> list[sp.Expr]:
    # Taken from the model: with_symbolic_inertia makes m_i positive=True, load_robot real=True.
    return [sp.sympify(link.mass) for link in m.robot.links]


def values(m: SymbolicModel) -> dict:
    """The catalog's numbers for the symbolic parameters of ``m``."""
    out = {rsym(k): v for k, v in CATALOG.items()}
    out.update(dict(zip(masses(m), MASSES, strict=True)))
    return out


# The paper's convention: the centre of gravity of link k is on its local z axis,
# R_k = [0 0 z_k 1]^T (its T and P have z_k only), and the moments of inertia "with respect to
# its own axes" are about the axes of O_k, all equal: J_xk = J_yk = J_zk = m_k i_k^2 / 2, so
# that H_k = diag(m_k i_k^2/4, m_k i_k^2/4, m_k i_k^2/4, m_k) plus the m_k z_k column — this
# is what gives the paper's 0.25 i_k^2 (q')^2 terms. with_symbolic_inertia takes Ixx_k.. about
# the centre of mass, so the parallel-axis shift m_k z_k^2 is taken off Ixx_k and Iyy_k.
GYR = [sp.Symbol(f"i{k}", positive=True) for k in range(1, 6)]  # the paper's i_1..i_5


def paper_convention(m: SymbolicModel) -> dict:
    sub = {}
    for k, link in enumerate(m.robot.links):
        mk, z = sp.sympify(link.mass), link.com[2]
        sub.update({link.com[0]: 0, link.com[1]: 0})
        ixx, iyy, izz, ixy, ixz, iyz = link.inertia
        iso = mk * GYR[k] ** 2 / 2
        sub.update({ixx: iso - mk * z**2, iyy: iso - mk * z**2, izz: iso, ixy: 0, ixz: 0, iyz: 0})
    return sub


def lagrange(t_expr, p_expr, q, qd, qdd) -> list[sp.Expr]:
    """d/dt dT/dq' - dT/dq + dP/dq, the time derivative by the chain rule."""
    out = []
    for j in range(len(q)):
        p = t_expr.diff(qd[j])
        dp = sum(p.diff(q[k]) * qd[k] + p.diff(qd[k]) * qdd[k] for k in range(len(q)))
        out.append(dp - t_expr.diff(q[j]) + p_expr.diff(q[j]))
    return out


# -- 1. transition matrices ----------------------------------------------------------------
def cs(m: SymbolicModel):
    q = m.q
    return [cos(x) for x in q], [sin(x) for x in q]


def paper_transitions(m: SymbolicModel) -> list[sp.Matrix]:
    (C1, C2, _, C4, C5), (S1, S2, _, S4, S5) = cs(m)
    q3 = m.q[2]
    return [
        sp.Matrix([[C1, 0, -S1, 0], [S1, 0, C1, 0], [0, -1, 0, A1], [0, 0, 0, 1]]),
        sp.Matrix([[0, C2, -S2, 0], [-1, 0, 0, 0], [0, S2, C2, A2], [0, 0, 0, 1]]),
        sp.Matrix([[1, 0, 0, q3], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]),
        sp.Matrix([[1, 0, 0, A4], [0, C4, -S4, 0], [0, S4, C4, 0], [0, 0, 0, 1]]),
        sp.Matrix([[0, C5, -S5, 0], [-1, 0, 0, 0], [0, S5, C5, A5], [0, 0, 0, 1]]),
    ]


def test_transition_matrices_A01_to_A45_agree_exactly(model):
    for k, (ours, paper) in enumerate(
        zip(model.transitions, paper_transitions(model), strict=True)
    ):
        for r in range(4):
            for c in range(4):
                assert_same(ours[r, c], paper[r, c], f"A{k}{k + 1}[{r},{c}]")


def paper_a02_a03(m: SymbolicModel) -> tuple[sp.Matrix, sp.Matrix]:
    (C1, C2, *_), (S1, S2, *_) = cs(m)
    rows = [
        [0, C1 * C2 - S1 * S2, -C2 * S1 - C1 * S2, -A2 * S1],
        [0, C2 * S1 + C1 * S2, C1 * C2 - S1 * S2, A2 * C1],
        [1, 0, 0, A1],
        [0, 0, 0, 1],
    ]
    a02 = sp.Matrix(rows)
    a03 = a02.copy()
    a03[2, 3] = A1 + m.q[2]
    return a02, a03


def test_A02_A03_agree_exactly(model):
    a02, a03 = paper_a02_a03(model)
    t = paper_transitions(model)
    for r in range(4):
        for c in range(4):
            assert_same(model.frames[1][r, c], a02[r, c], f"A02[{r},{c}]")
            assert_same(model.frames[2][r, c], a03[r, c], f"A03[{r},{c}]")
            # and the paper's products are consistent with its own A01, A12, A23
            assert_same((t[0] * t[1])[r, c], a02[r, c])
            assert_same((t[0] * t[1] * t[2])[r, c], a03[r, c])


def paper_a04_a05(m: SymbolicModel):
    """The legible entries of the printed A04 and A05, and the garbled ones read two ways.

    The print splits both matrices into column blocks and the OCR scrambles them.
    Abbreviations: c12 = C1C2 - S1S2 (= cos(q1+q2)), s12 = C2S1 + C1S2 (= sin(q1+q2)).
    """
    (C1, C2, _, C4, C5), (S1, S2, _, S4, S5) = cs(m)
    q3 = m.q[2]
    c12, s12 = C1 * C2 - S1 * S2, C2 * S1 + C1 * S2
    a04 = {
        (0, 0): 0,
        (1, 0): 0,
        (2, 0): 1,
        (3, 0): 0,
        (0, 1): C4 * c12 + (-C2 * S1 - C1 * S2) * S4,
        (1, 1): C4 * s12 + c12 * S4,
        (2, 1): 0,
        (3, 1): 0,
        (1, 2): C4 * c12 - s12 * S4,
        (2, 2): 0,
        (3, 2): 0,
        (0, 3): -A2 * S1,
        (1, 3): A2 * C1,
        (2, 3): A1 + A4 + q3,  # printed "a1 + a4 + q": the index of q3 is cut off
        (3, 3): 1,
    }
    # A04[0,2] printed "C4 (C1C2 - S1S2) - (C1C2 - S1S2) S4" = c12 (C4 - S4): garbled; the
    # pattern of the A05 column 4 entries gives the intent C4 (-C2S1 - C1S2) - (C1C2 - S1S2) S4.
    a04_garbled = {(0, 2): (c12 * (C4 - S4), C4 * (-C2 * S1 - C1 * S2) - c12 * S4)}
    a05 = {
        # column 1, printed line 3 (= row 2): "-C4 (C2S1 + C1S2) - (C1C2 - S1S2) S4"
        (1, 0): -C4 * s12 - c12 * S4,
        (3, 0): 0,  # "0 & 0" row
        # column 3 (printed 5 lines for 4 rows; line 2 is row 2, line 4 is "-S5", line 5 "0")
        (1, 2): C5 * (C4 * c12 - s12 * S4),
        (2, 2): -S5,
        (3, 2): 0,
        # column 4
        (0, 3): A5 * (C4 * (-C2 * S1 - C1 * S2) - c12 * S4) - A2 * S1,
        (1, 3): A2 * C1 + A5 * (C4 * c12 - s12 * S4),
        (2, 3): A1 + A4 + q3,
        (3, 3): 1,
    }
    a05_garbled = {
        # column 1, printed line 1 "-C4 (C1C2 - S1S2) - (C2S1 - C1S2) S4": a sign slip inside;
        # the x5 coefficient of the printed x05 has the intended -(-C2S1 - C1S2) S4.
        (0, 0): (-C4 * c12 - (C2 * S1 - C1 * S2) * S4, -C4 * c12 - (-C2 * S1 - C1 * S2) * S4),
        # column 3, printed line 1 "C5 (C4 (-C2S1 - C1S2) - (C2S1 + C1S2) S4)"; intent from
        # A05[0,3]: C5 (C4 (-C2S1 - C1S2) - (C1C2 - S1S2) S4).
        (0, 2): (C5 * (C4 * (-C2 * S1 - C1 * S2) - s12 * S4), C5 * (C4 * (-s12) - c12 * S4)),
    }
    # Not printed at all: A05 column 2 (the sin q5 / cos q5 column) and A05[2,0] = 0; the
    # printed column-1 line 2 "-C4 (C2S1 - C1S2) - (C1C2 - S1S2) S4" and column-3 line 3 are
    # OCR copies of row 2.
    return a04, a04_garbled, a05, a05_garbled


def test_A04_A05_legible_entries_agree(model):
    a04, a04_garbled, a05, a05_garbled = paper_a04_a05(model)
    for (r, c), e in a04.items():
        assert_same(model.frames[3][r, c], e, f"A04[{r},{c}]")
    for (r, c), e in a05.items():
        assert_same(model.frames[4][r, c], e, f"A05[{r},{c}]")
    for frame, garbled in ((model.frames[3], a04_garbled), (model.frames[4], a05_garbled)):
        for (r, c), (literal, intent) in garbled.items():
            assert not is_zero(frame[r, c] - literal)  # the print as it reads is wrong...
            assert_same(frame[r, c], intent, f"[{r},{c}]")  # ...the plausible intent is right


def test_A04_A05_compact_forms(model):
    """What the derivation prints: only q1 + q2 + q4 (and q5 in A05) appear."""
    q1, q2, q3, q4, q5 = model.q
    th = q1 + q2 + q4
    a04 = sp.Matrix(
        [
            [0, cos(th), -sin(th), -A2 * sin(q1)],
            [0, sin(th), cos(th), A2 * cos(q1)],
            [1, 0, 0, A1 + A4 + q3],
            [0, 0, 0, 1],
        ]
    )
    a05 = sp.Matrix(
        [
            [-cos(th), -sin(q5) * sin(th), -cos(q5) * sin(th), -A2 * sin(q1) - A5 * sin(th)],
            [-sin(th), sin(q5) * cos(th), cos(q5) * cos(th), A2 * cos(q1) + A5 * cos(th)],
            [0, cos(q5), -sin(q5), A1 + A4 + q3],
            [0, 0, 0, 1],
        ]
    )
    for r in range(4):
        for c in range(4):
            assert_same(model.frames[3][r, c], a04[r, c])
            assert_same(model.frames[4][r, c], a05[r, c])


def test_gripper_coordinates(model):
    x5, y5, z5 = rsym("x5"), rsym("y5"), rsym("z5")
    robot = dataclasses.replace(model.robot, tool=(x5, y5, z5))
    tool = SymbolicModel(robot).tool
    q1, q2, q3, q4, q5 = model.q
    (C1, C2, _, C4, C5), (S1, S2, _, S4, S5) = cs(model)
    c12 = C1 * C2 - S1 * S2
    # x05, the legible part: -S1 a2 + (C4 (-C2S1 - C1S2) - c12 S4) a5 + (-C4 c12 -
    # (-C2S1 - C1S2) S4) x5 + ... ; the y5 and z5 terms are an OCR loop of fragments
    # "Sin[q5] y5 + (Cos[q4](Cos[q1] - Sin[q1]Sin[q2]) Sin[q4]) ..." and are not transcribable.
    x05_legible = -S1 * A2 + (C4 * (-C2 * S1 - C1 * S2) - c12 * S4) * A5
    x05_legible += (-C4 * c12 - (-C2 * S1 - C1 * S2) * S4) * x5
    assert_same(tool[0].subs({y5: 0, z5: 0}), x05_legible, "x05")
    # the fragments' "Sin[q5] y5": the y5 coefficient of x05 vanishes with sin q5
    assert_same(tool[0].diff(y5), -sin(q5) * sin(q1 + q2 + q4))
    # the tail "... - Sin[q5] z5.": the z5 coefficient of z05 (z05 = a1 + a4 + q3 + C5 y5 - S5 z5)
    assert_same(tool[2], A1 + A4 + q3 + cos(q5) * y5 - sin(q5) * z5)
    # the catalog's gripper point is the origin of O5: the printed A05 column 4
    _, _, a05, _ = paper_a04_a05(model)
    for r in range(3):
        assert_same(model.tool[r], a05[(r, 3)], f"tool[{r}]")
    assert is_zero(model.tool[0] - (-A2 * sin(q1) - A5 * sin(q1 + q2 + q4)))


# -- 2. kinetic energy ------------------------------------------------------------------------
def paper_T(qd, q, mass, z, gyr) -> list[sp.Expr]:
    """The printed T_1..T_5 (z_k, i_k as in the paper)."""
    m1, m2, m3, m4, m5 = mass
    _, z2, z3, z4, z5 = z
    i1, i2, i3, i4, i5 = gyr
    d1, d2, d3, d4, d5 = qd
    _, q2, _, q4, q5 = q
    f, h = R(1, 4), R(1, 2)
    t1 = f * i1**2 * m1 * d1**2
    t2 = m2 * (A2 * (h * A2 + cos(q2) * z2) * d1**2 + i2**2 * (f * d1**2 + f * d2**2))
    t3 = m3 * (
        h * A2**2 * d1**2 + cos(q2) * A2 * z3 * d1**2 + i3**2 * (f * d1**2 + f * d2**2) + h * d3**2
    )
    # T4: the print lacks the closing parenthesis after i4^2 (...)
    t4 = (
        h
        * m4
        * (
            A2**2 * d1**2
            + 2 * cos(q2 + q4) * A2 * z4 * d1**2
            + d3**2
            + i4**2 * (h * d1**2 + h * d2**2 + h * d4**2)
        )
    )
    # T5: split over two lines, the '+' at the break and the primes on the second line are
    # lost, and a stray ")^2" ends it; read as a sum (the printed total T confirms it).
    t5 = m5 * (
        h * A2**2 * d1**2
        + cos(q2 + q4) * A2 * (A5 + cos(q5) * z5) * d1**2
        + h * d3**2
        + A5**2 * (h * d1**2 + h * d2**2 + h * d4**2)
        + cos(q5) * A5 * z5 * (d1**2 + d2**2 + d4**2)
        + i5**2 * (f * d1**2 + f * d2**2 + f * d4**2 + f * d5**2)
    )
    return [t1, t2, t3, t4, t5]


def paper_T_total(qd, q, mass, z, gyr) -> sp.Expr:
    """The printed total T, transcribed separately."""
    m1, m2, m3, m4, m5 = mass
    _, z2, z3, z4, z5 = z
    i1, i2, i3, i4, i5 = gyr
    d1, d2, d3, d4, d5 = qd
    _, q2, _, q4, q5 = q
    f, h = R(1, 4), R(1, 2)
    return (
        f * i1**2 * m1 * d1**2
        + cos(q2) * A2 * (m2 * z2 + m3 * z3) * d1**2
        + A2**2 * (h * m2 + h * m3 + h * m4 + h * m5) * d1**2
        + cos(q2 + q4) * A2 * (A5 * m5 + m4 * z4 + cos(q5) * m5 * z5) * d1**2
        + (i2**2 * m2 + i3**2 * m3) * (f * d1**2 + f * d2**2)
        + (h * m3 + h * m4 + h * m5) * d3**2
        + i4**2 * m4 * (f * d1**2 + f * d2**2 + f * d4**2)
        + A5**2 * m5 * (h * d1**2 + h * d2**2 + h * d4**2)
        + cos(q5) * A5 * m5 * z5 * (d1**2 + d2**2 + d4**2)
        + i5**2 * m5 * (f * d1**2 + f * d2**2 + f * d4**2 + f * d5**2)
    )


def kinetic_missing_terms(qd, q, mass, z, gyr) -> list[sp.Expr]:
    """derived T_k - paper T_k: the velocity cross terms the paper drops (see the notes)."""
    _, m2, m3, m4, m5 = mass
    _, z2, z3, z4, z5 = z
    _, i2, i3, i4, i5 = gyr
    d1, d2, d3, d4, d5 = qd
    _, q2, _, q4, q5 = q
    cross = d1 * d2 + d1 * d4 + d2 * d4  # the cross part of (q1' + q2' + q4')^2 / 2
    return [
        sp.Integer(0),
        m2 * d1 * d2 * (A2 * z2 * cos(q2) + i2**2 / 2),
        m3 * d1 * d2 * (A2 * z3 * cos(q2) + i3**2 / 2),
        m4 * (A2 * z4 * cos(q2 + q4) * d1 * (d2 + d4) + i4**2 / 2 * cross),
        m5
        * (
            A2 * (A5 + z5 * cos(q5)) * cos(q2 + q4) * d1 * (d2 + d4)
            - A2 * z5 * sin(q2 + q4) * sin(q5) * d1 * d5
            + (A5**2 + 2 * A5 * z5 * cos(q5) + i5**2 / 2) * cross
            - z5 * cos(q5) * d3 * d5
        ),
    ]


@pytest.fixture(scope="module")
def paper_kinetic(inertia_model):
    m = inertia_model
    sub = paper_convention(m)
    derived = [sp.expand(t.xreplace(sub)) for t in m.link_kinetic_energies]
    args = (m.qd, m.q, masses(m), [link.com[2] for link in m.robot.links], GYR)
    return derived, args


def test_paper_total_T_is_the_sum_of_its_T_i(inertia_model, paper_kinetic):
    _, args = paper_kinetic
    assert_same(sum(paper_T(*args)), paper_T_total(*args), "sum T_i")


def test_T1_agrees(inertia_model, paper_kinetic):
    derived, args = paper_kinetic
    assert_same(derived[0], paper_T(*args)[0], "T1")


@pytest.mark.parametrize("k", [2, 3, 4, 5])
def test_Tk_paper_drops_velocity_cross_terms(inertia_model, paper_kinetic, k):
    derived, args = paper_kinetic
    paper = paper_T(*args)[k - 1]
    missing = kinetic_missing_terms(*args)[k - 1]
    assert not is_zero(derived[k - 1] - paper)
    assert_same(derived[k - 1] - paper, missing, f"T{k}")


def test_total_T_difference(inertia_model, paper_kinetic):
    derived, args = paper_kinetic
    total = sp.expand(inertia_model.T.xreplace(paper_convention(inertia_model)))
    assert_same(total, sum(derived), "T = sum T_i")
    assert_same(total - paper_T_total(*args), sum(kinetic_missing_terms(*args)), "T")


def test_paper_T_is_diagonal_in_velocities(inertia_model, paper_kinetic):
    """The paper's T has no product q_j' q_k' (j != k) at all; the correct one has five."""
    derived, args = paper_kinetic
    qd = inertia_model.qd
    paper = sp.expand(paper_T_total(*args))
    total = sum(derived)
    pairs = [(j, k) for j in range(5) for k in range(j + 1, 5)]
    assert all(paper.diff(qd[j]).diff(qd[k]) == 0 for j, k in pairs)
    # the cross coefficients of the derived T, evaluated at one random point
    point = dict(zip(sorted(total.free_symbols, key=str), np.linspace(0.3, 1.7, 40), strict=False))
    nonzero = [
        (j, k)
        for j, k in pairs
        if abs(float(total.diff(qd[j]).diff(qd[k]).evalf(subs=point))) > 1e-9
    ]
    # q1'q2', q1'q4', q2'q4' (rotations about one vertical axis direction) and, through z5,
    # q1'q5' and q3'q5'.
    assert nonzero == [(0, 1), (0, 3), (0, 4), (1, 3), (2, 4)]


def test_catalog_inertia_is_the_paper_convention_with_i_01(model, inertia_model, paper_kinetic):
    """Catalog T = symbolic-inertia T with z_k = 0, i_k = 0.1 (masses matched by name)."""
    derived, _ = paper_kinetic
    sub = {z: 0 for z in (link.com[2] for link in inertia_model.robot.links)}
    sub.update({g: R(1, 10) for g in GYR})
    sub.update(dict(zip(masses(inertia_model), masses(model), strict=True)))
    assert_same(model.T, sum(d.xreplace(sub) for d in derived), "catalog T")


# -- 3. potential energy ----------------------------------------------------------------------
def test_potential_energy(model, inertia_model):
    m1, m2, m3, m4, m5 = masses(inertia_model)
    q3, q5 = inertia_model.q[2], inertia_model.q[4]
    links = inertia_model.robot.links
    z5 = links[4].com[2]
    paper = G * (
        A1 * (m1 + m2 + m3 + m4 + m5) + m3 * q3 + (m4 + m5) * (A4 + q3) - sin(q5) * m5 * z5
    )
    derived = inertia_model.P
    assert_same(derived.xreplace(paper_convention(inertia_model)), paper, "P")
    # With a general centre of mass the height gets the COM coordinates along the axes that
    # are (or can turn) vertical: -y1 (y of O1 is -z0), x2, x3, x4 (vertical joint axes), and
    # y5 cos q5 (the y axis of O5 tilts with q5); the paper's z_k-only convention drops them.
    x = [link.com[0] for link in links]
    y = [link.com[1] for link in links]
    extra = G * (-m1 * y[0] + m2 * x[1] + m3 * x[2] + m4 * x[3] + m5 * y[4] * cos(q5))
    assert_same(derived - paper, extra, "P general COM")
    # catalog (z5 = 0)
    mm = masses(model)
    paper0 = G * (A1 * sum(mm) + mm[2] * q3 + (mm[3] + mm[4]) * (A4 + q3))
    assert_same(model.P, paper0, "catalog P")


# -- 4. equations of motion -------------------------------------------------------------------
def paper_equations(m: SymbolicModel) -> list[sp.Expr]:
    """Left-hand sides of the printed equations (4) (the paper's Q_i on the right)."""
    m1, m2, m3, m4, m5 = masses(m)
    _, q2, _, q4, _ = m.q
    d1, d2, _, d4, _ = m.qd
    dd1, dd2, dd3, dd4, dd5 = m.qdd
    s, c = sin(q2 + q4), cos(q2 + q4)
    return [
        # eq 1 prints "((0.005 + a2^2)(m2 + m3 + m4) +) + (... ) m5) q1''": stray brackets.
        d1 * (-2 * s * A2 * A5 * m5 * (d2 + d4))
        + K * m1 * dd1
        + ((K + A2**2) * (m2 + m3 + m4) + (K + A2**2 + A5**2 + 2 * c * A2 * A5) * m5) * dd1,
        A5**2 * m5 * dd2 + s * A2 * A5 * m5 * d1**2 + K * (m2 + m3 + m4 + m5) * dd2,
        (m3 + m4 + m5) * (G + dd3),
        K * m4 * dd4 + m5 * (s * A2 * A5 * d1**2 + (K + A5**2) * dd4),
        K * m5 * dd5,
    ]


def missing_equation_terms(m: SymbolicModel) -> list[sp.Expr]:
    """derived lhs - paper lhs, equation by equation."""
    _, m2, m3, m4, m5 = masses(m)
    _, q2, _, q4, _ = m.q
    _, d2, _, d4, _ = m.qd
    dd1, dd2, _, dd4, _ = m.qdd
    s, c = sin(q2 + q4), cos(q2 + q4)
    m12 = A2 * A5 * m5 * c + A5**2 * m5 + K * (m2 + m3 + m4 + m5)  # = M21
    m14 = A2 * A5 * m5 * c + A5**2 * m5 + K * (m4 + m5)  # = M41
    m24 = A5**2 * m5 + K * (m4 + m5)  # = M42
    return [
        m12 * dd2 + m14 * dd4 - A2 * A5 * m5 * s * (d2 + d4) ** 2,
        m12 * dd1 + m24 * dd4,
        sp.Integer(0),
        m14 * dd1 + m24 * dd2,
        sp.Integer(0),
    ]


def test_equations_rhs_are_the_generalized_forces(model, eqs):
    assert [e.rhs for e in eqs] == list(model.tau)


def test_equations_differences(model, eqs):
    derived = [e.lhs for e in eqs]
    paper = paper_equations(model)
    missing = missing_equation_terms(model)
    for k in range(5):
        assert_same(derived[k] - paper[k], missing[k], f"eq {k + 1}")
    # what is right: M11 of eq 1, the gravity of eq 3, eq 5, and the sign and factor of the
    # a2 a5 m5 sin(q2 + q4) q1'^2 terms of eqs 2 and 4
    dd1 = model.qdd[0]
    assert_same(derived[0].diff(dd1), paper[0].diff(dd1), "M11")
    d1 = model.qd[0]
    for k in (1, 3):
        assert_same(derived[k].diff(d1, 2) / 2, paper[k].diff(d1, 2) / 2, f"eq {k + 1} q1'^2")
    assert_same(paper[1].diff(d1, 2) / 2, A2 * A5 * masses(model)[4] * sin(model.q[1] + model.q[3]))


def test_papers_inertia_matrix_is_the_diagonal_of_M(model, eqs):
    """The qdd coefficients of (4) are exactly diag(M): right diagonal, no off-diagonal."""
    paper = paper_equations(model)
    for k in range(5):
        for j in range(5):
            coeff = paper[k].diff(model.qdd[j])
            expected = model.M[k, j] if j == k else 0
            assert_same(coeff, expected, f"eq {k + 1}, q{j + 1}''")
            assert_same(eqs[k].lhs.diff(model.qdd[j]), model.M[k, j])
    # the catalog numbers of the missing off-diagonal entries
    vals = values(model)
    c = cos(model.q[1] + model.q[3])
    assert_same(model.M[0, 1].xreplace(vals), R(29, 20) + R(4, 5) * c, "M12")
    assert_same(model.M[0, 3].xreplace(vals), 1 + R(4, 5) * c, "M14")
    assert model.M[1, 3].xreplace(vals) == 1
    assert_same(model.M[0, 0].xreplace(vals), R(153, 20) + R(8, 5) * c, "M11")
    assert [model.M[k, k].xreplace(vals) for k in (1, 2, 3, 4)] == [R(29, 20), 70, 1, R(1, 10)]


def test_equations_4_are_the_lagrange_equations_of_the_papers_T(model):
    """The printed (4) follow correctly from the printed T (z_k = 0, i_k = 0.1) and P: every
    error of (4) comes from the cross terms missing in T."""
    mm = masses(model)
    t_paper = sum(paper_T(model.qd, model.q, mm, [0] * 5, [R(1, 10)] * 5))
    p_paper = G * (A1 * sum(mm) + mm[2] * model.q[2] + (mm[3] + mm[4]) * (A4 + model.q[2]))
    eqs = lagrange(t_paper, p_paper, model.q, model.qd, model.qdd)
    for k, (ours, printed) in enumerate(zip(eqs, paper_equations(model), strict=True)):
        assert_same(ours, printed, f"eq {k + 1}")


def test_equations_numeric_discrepancy_at_random_states(model, eqs):
    derived = [e.lhs for e in eqs]
    paper = paper_equations(model)
    vals = values(model)
    args = (*model.q, *model.qd, *model.qdd)
    f = sp.lambdify(args, [sp.Matrix(derived).xreplace(vals), sp.Matrix(paper).xreplace(vals)])
    rng = np.random.default_rng(2024)
    diffs, sizes = [], []
    for _ in range(5):
        q = rng.uniform(-np.pi, np.pi, 5)
        qd = rng.uniform(-1, 1, 5)
        qdd = rng.uniform(-1, 1, 5)
        ours, printed = (np.asarray(x, float).ravel() for x in f(*q, *qd, *qdd))
        diffs.append(ours - printed)
        sizes.append(np.abs(ours))
    diffs, sizes = np.abs(diffs), np.array(sizes)
    assert np.all(diffs[:, [2, 4]] < 1e-12)  # eqs 3 and 5 are right
    # eqs 1, 2, 4 are off by an amount of the order of the terms themselves (N m)
    assert np.all(diffs.max(axis=0)[[0, 1, 3]] > 0.5)
    assert np.max(diffs[:, [0, 1, 3]] / sizes[:, [0, 1, 3]]) > 0.5
    assert diffs.max() < 10


# -- 5. closed forms q3(t), q5(t) ---------------------------------------------------------------
def _dsolve_row(model, eqs, k):
    """Solve derived equation k (it decouples) from rest, as a function of t."""
    eq = eqs[k]
    row = model.M[k, :]
    assert all(row[j] == 0 for j in range(5) if j != k)  # constant, decoupled inertia row
    assert not (model.bias[k].free_symbols & set(model.q + model.qd))  # constant bias
    f = sp.Function(f"q{k + 1}")
    lhs = eq.lhs.subs(model.qdd[k], f(T_).diff(T_, 2))
    sol = sp.dsolve(sp.Eq(lhs, eq.rhs), f(T_), ics={f(0): 0, f(T_).diff(T_).subs(T_, 0): 0})
    return sol.rhs


def test_q3_closed_form(model, eqs):
    m3, m4, m5 = masses(model)[2:]
    q3 = _dsolve_row(model, eqs, 2)
    assert_same(q3, T_**2 / 2 * (model.tau[2] / (m3 + m4 + m5) - G), "q3(t)")
    num = q3.xreplace(values(model)).subs(model.tau[2], Q_PAPER[2])
    assert_same(num, R(95, 1000) * T_**2, "0.095 t^2")


def test_q5_closed_form(model, eqs):
    m5 = masses(model)[4]
    q5 = _dsolve_row(model, eqs, 4)
    assert_same(q5, 100 * T_**2 * model.tau[4] / m5, "q5(t)")  # the paper's 100 t^2 Q5 / m5
    num = q5.xreplace(values(model)).subs(model.tau[4], Q_PAPER[4])
    assert_same(num, R(5, 100) * T_**2, "0.05 t^2")


# -- 6. the printed q1(t), q2(t), q4(t) -----------------------------------------------------------
def paper_solution():
    t = T_
    q1 = (
        -0.254272 * cos(0.175 * t)
        + 0.180296 * cos(1.128 * t)
        + 1.48213 * sin(0.175 * t)
        - 0.0133503 * sin(1.128 * t)
    )
    q2 = (
        -0.247989 * cos(0.223 * t)
        + 0.0348912 * cos(1.83 * t)
        + 1.28984 * sin(0.223 * t)
        + 0.090897 * sin(1.83 * t)
    )
    q4 = (
        -0.207264 * cos(0.196 * t)
        + 0.0341508 * cos(1.833 * t)
        + 1.27545 * sin(0.196 * t)
        + 0.0722937 * sin(1.833 * t)
    )
    return [q1, q2, 0.095 * t**2, q4, 0.05 * t**2]


def _along(model, traj):
    sub = {}
    for k, x in enumerate(traj):
        sub[model.q[k]] = x
        sub[model.qd[k]] = x.diff(T_)
        sub[model.qdd[k]] = x.diff(T_, 2)
    return sub


def test_paper_solution_does_not_start_at_rest():
    traj = paper_solution()
    q0 = [float(x.subs(T_, 0)) for x in traj]
    qd0 = [float(x.diff(T_).subs(T_, 0)) for x in traj]
    assert q0 == pytest.approx([-0.073976, -0.2130978, 0, -0.1731132, 0], abs=1e-9)
    assert qd0 == pytest.approx([0.2443136, 0.4539758, 0, 0.3825026, 0], abs=1e-6)


@pytest.mark.parametrize("t", [0.0, 1.0, 5.0])
def test_paper_solution_leaves_the_drive_forces_unbalanced(model, eqs, t):
    """Along the printed q(t) the left sides of (4) — printed or derived — stay within a few
    N m of zero, while Q = (6000, 1000, 700, 900, 0.01): the residual is about -Q."""
    sub = _along(model, paper_solution())
    vals = values(model)
    printed = [float(e.xreplace(vals).xreplace(sub).subs(T_, t)) for e in paper_equations(model)]
    derived = [float(e.lhs.xreplace(vals).xreplace(sub).subs(T_, t)) for e in eqs]
    for lhs in (printed, derived):
        res = np.array(lhs) - np.array(Q_PAPER, float)
        assert abs(res[2]) < 1e-9 and abs(res[4]) < 1e-12  # q3, q5 are right
        for k in (0, 1, 3):
            assert abs(res[k] + Q_PAPER[k]) < 5  # |lhs| < 5 N m
            assert abs(res[k]) > 0.99 * Q_PAPER[k]
    if t == 1.0:
        assert derived[0] - Q_PAPER[0] == pytest.approx(-6001.758, abs=1e-2)
        assert derived[1] - Q_PAPER[1] == pytest.approx(-1000.777, abs=1e-2)
        assert derived[3] - Q_PAPER[3] == pytest.approx(-900.620, abs=1e-2)
        assert printed[0] - Q_PAPER[0] == pytest.approx(-6000.775, abs=1e-2)


def test_paper_solution_violates_the_eq2_minus_eq4_integral(model, eqs):
    """Correct equations give 0.45 (q1'' + q2'') = Q2 - Q4 = 100, q1'' + q2'' = 222.2 rad/s^2;
    along the printed solution |q1'' + q2''| < 0.5 rad/s^2."""
    q1, q2 = paper_solution()[:2]
    acc = [float((q1 + q2).diff(T_, 2).subs(T_, t)) for t in (0, 1, 2, 5)]
    assert max(abs(a) for a in acc) < 0.5
    combo = (eqs[1].lhs - eqs[3].lhs).xreplace(values(model))
    assert_same(combo, R(45, 100) * (model.qdd[0] + model.qdd[1]), "eq2 - eq4")
    res = float(combo.xreplace(_along(model, paper_solution())).subs(T_, 1))
    assert res - (Q_PAPER[1] - Q_PAPER[3]) == pytest.approx(-100, abs=0.25)


# -- 7. structure and first integrals --------------------------------------------------------------
def test_q2_and_q4_turn_about_one_vertical_line(model):
    q1, q2, q3, q4, q5 = model.q
    delta = rsym("delta")
    a02, a04 = model.frames[1], model.frames[3]
    vertical = sp.Matrix([0, 0, 1])
    assert a02[:3, 0] == vertical and a04[:3, 0] == vertical  # the x axes of O2, O4: joint axes
    assert a02[:2, 3] == a04[:2, 3]  # O2 and O4 on one vertical line
    shift = {q2: q2 + delta, q4: q4 - delta}
    for a in (model.frames[3], model.frames[4]):
        assert all(is_zero(e.xreplace(shift) - e) for e in a)  # only q2 + q4 matters
    assert all(is_zero(e.xreplace(shift) - e) for e in list(model.M) + list(model.bias))
    # q1 is cyclic, q3 only lifts: neither appears in M or C; g = (0, 0, g(m3+m4+m5), 0, 0)
    free = set().union(*(e.free_symbols for e in list(model.M) + list(model.C)))
    assert q1 not in free and q3 not in free and q5 not in free
    mm = masses(model)
    expected_g = [0, 0, G * (mm[2] + mm[3] + mm[4]), 0, 0]
    assert all(is_zero(a - b) for a, b in zip(model.g, expected_g, strict=True))


def test_q5_decouples_only_because_of_link5s_inertia(model, inertia_model, paper_kinetic):
    assert all(model.M[4, j] == 0 for j in range(4))
    assert is_zero(model.M[4, 4] - masses(model)[4] / 200) and model.bias[4] == 0
    # with the centre of gravity of link 5 off its axis (z5 != 0) q5 couples to q1 and q3:
    # M15 = -m5 a2 z5 sin(q2 + q4) sin q5, M35 = -m5 z5 cos q5
    derived, _ = paper_kinetic
    qd, q = inertia_model.qd, inertia_model.q
    t5 = derived[4]
    m5, z5 = masses(inertia_model)[4], inertia_model.robot.links[4].com[2]
    assert_same(t5.diff(qd[0]).diff(qd[4]), -m5 * A2 * z5 * sin(q[1] + q[3]) * sin(q[4]))
    assert_same(t5.diff(qd[2]).diff(qd[4]), -m5 * z5 * cos(q[4]))


def test_first_integral_p1(model, eqs):
    """d/dt (dT/dq1') is the whole left side of eq 1: from rest, p1 = (M q')_1 = Q1 t."""
    p1 = (model.M[0, :] * sp.Matrix(model.qd))[0, 0]
    assert_same(p1, model.T.diff(model.qd[0]), "p1 = dT/dq1'")
    dp1 = sum(
        p1.diff(model.q[k]) * model.qd[k] + p1.diff(model.qd[k]) * model.qdd[k] for k in range(5)
    )
    assert_same(dp1, eqs[0].lhs, "dp1/dt")


def test_eq2_minus_eq4_has_constant_inertia_row_and_no_bias(model):
    row = model.M[1, :] - model.M[3, :]
    mm = masses(model)
    k = (mm[1] + mm[2]) / 200  # (m2 + m3) i^2 / 2
    assert all(is_zero(row[j] - e) for j, e in enumerate([k, k, 0, 0, 0]))
    assert is_zero(model.bias[1] - model.bias[3])
    assert k.xreplace(values(model)) == R(45, 100)  # 0.45 (q1'' + q2'') = Q2 - Q4


@pytest.fixture(scope="module")
def correct_motion(model):
    """The derived equations with the catalog values and the paper's Q, from rest, to 1 s."""
    vals = values(model)
    mf = sp.lambdify([model.q], model.M.xreplace(vals))
    hf = sp.lambdify([model.q, model.qd], model.bias.xreplace(vals))
    p1f = sp.lambdify([model.q, model.qd], (model.M[0, :] * sp.Matrix(model.qd)).xreplace(vals))
    tau = np.array(Q_PAPER, float)

    def rhs(_, y):
        q, v = y[:5], y[5:]
        a = np.linalg.solve(np.asarray(mf(q), float), tau - np.asarray(hf(q, v), float).ravel())
        return np.concatenate([v, a])

    sol = solve_ivp(rhs, (0, 1), np.zeros(10), rtol=1e-10, atol=1e-10)
    y = sol.y[:, -1]
    return y[:5], y[5:], float(np.asarray(p1f(y[:5], y[5:])).ravel()[0])


def test_correct_motion_from_rest(correct_motion):
    q, v, p1 = correct_motion
    assert p1 == pytest.approx(6000.0, rel=1e-7)  # p1 = Q1 t
    assert 0.45 * (v[0] + v[1]) == pytest.approx(100.0, rel=1e-7)  # Q2 - Q4 = 100
    assert q[0] + q[1] == pytest.approx(100 / 0.45 / 2, rel=1e-7)  # 111.1 rad
    assert q[2] == pytest.approx(0.095, rel=1e-7) and q[4] == pytest.approx(0.05, rel=1e-7)
    # q1, q2, q4 after 1 s: hundreds of radians, nothing like the printed |q| < 1.6 rad
    assert q[[0, 1, 3]] == pytest.approx([335.894, -224.783, 224.892], abs=2e-3)
    printed = [float(x.subs(T_, 1)) for x in paper_solution()]
    assert printed[0] == pytest.approx(0.07285, abs=1e-4)


# -- 7. robomodel.paper.printed: the printed results as numbers, for the study
# ---------------------------
def test_paper_module_printed_solution_is_the_transcription():
    from robomodel.paper import printed

    times = np.array([0.0, 0.7, 3.0, 10.0])
    q, qd, qdd = printed.printed_solution(times)
    for k, x in enumerate(paper_solution()):
        f = [sp.lambdify(T_, e) for e in (x, x.diff(T_), x.diff(T_, 2))]
        for got, fn in zip((q, qd, qdd), f, strict=True):
            assert np.allclose(got[:, k], [float(fn(t)) for t in times], rtol=1e-13, atol=1e-13)


def test_paper_module_equations_are_the_printed_equations(model, mp5_compiled):
    from robomodel.paper import printed

    compiled = mp5_compiled
    vals = values(model)
    lhs = [e.xreplace(vals) for e in paper_equations(model)]
    rng = np.random.default_rng(11)
    for _ in range(4):
        q, qd, qdd = rng.uniform(-2, 2, size=(3, 5))
        sub = dict(zip(model.q, q, strict=True)) | dict(zip(model.qd, qd, strict=True))
        sub |= dict(zip(model.qdd, qdd, strict=True))
        expected = [float(e.xreplace(sub)) for e in lhs]
        got = printed.paper_equations_forces(compiled, q, qd, qdd)
        assert np.allclose(got, expected, rtol=1e-12, atol=1e-12)
        # and the acceleration form inverts it
        acc = printed.paper_equations_acceleration(compiled, q, qd, got)
        assert np.allclose(acc, qdd, rtol=1e-10, atol=1e-10)


def test_paper_case_is_recognised(mp5_compiled):
    from robomodel.paper import printed

    compiled = mp5_compiled
    assert printed.is_paper_case(compiled, printed.PAPER_FORCES, None, None)
    assert not printed.is_paper_case(compiled, [1, 2, 3, 4, 5], None, None)
    assert not printed.is_paper_case(compiled, printed.PAPER_FORCES, [0.1, 0, 0, 0, 0], None)


def test_paper_equations_as_forces_move_the_robot_as_the_paper_says(mp5_compiled, mp5_symbolic):
    from robomodel.paper import printed

    compiled, symbolic = mp5_compiled, mp5_symbolic
    forces = sp.lambdify(
        (symbolic.q, symbolic.qd), printed.paper_equations_as_forces(compiled, symbolic)
    )
    rng = np.random.default_rng(5)
    for _ in range(4):
        q, qd = rng.uniform(-2, 2, size=(2, 5))
        qdd = compiled.forward_dynamics(q, qd, np.array(forces(q, qd), dtype=float))
        expected = printed.paper_equations_acceleration(compiled, q, qd, printed.PAPER_FORCES)
        assert np.allclose(qdd, expected, rtol=1e-10, atol=1e-10)
