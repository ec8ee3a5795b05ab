"""Which form a robot's model is derived in, decided before anything is derived.

The canonical angle-sum form (:mod:`robomodel.symbolic.trigonometric`) is exact, unique and
readable where it stays small; past a size its derivation runs for minutes while the general
form (unexpanded trees over named intermediates) takes about a second. The size is a
property of the chain's structure, and it is read here from the frames alone, in a few
milliseconds:

1. every constant rotation must be an exact multiple of π/2 (a decimal ``1.57079632679`` is
   the rational it denotes, not π/2; anything else makes every frame dense);
2. the frames ``A_0i`` are multiplied up as Fourier series — exponentials ``e^{i k·q}``
   times monomials of the prismatic variables, floating-point coefficients, the symbols left
   in the robot at fixed generic values — which is exactly the support of their canonical
   form, found without sympy;
3. the support bounds the work of the inertia matrix: ``∂A_0i/∂q_j`` keeps exactly the
   terms of ``A_0i`` that hold ``q_j`` (a derivative of a Fourier series changes no
   frequency), and the trace formula ``M_jk = Σ_i tr(U_ij H_i U_ikᵀ)`` multiplies those
   term by term, so the monomials of its raw sum before anything cancels are a sum of
   products of term counts.

A chain past :data:`FRAME_TERMS` terms in a frame entry or :data:`EXPANSION_BUDGET`
monomials in an entry of M is sent to the general form at once. The three parallel axes and
the ±π/2 wrist of a UR arm written as its DH table pass the frames' test (16 terms) but not
the second (≥ 2 400 monomials, a derivation of minutes); mp5 needs 78, a 3-link Rz/Ry chain
620. The derivation itself still stops at the budget (for symbolic parameters the bound
counts each coefficient as one monomial).

Examples
--------
>>> from robomodel.description.robot_file import load_robot
>>> choose_form(load_robot("mp5")).simplify
'fourier'
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import sympy as sp

from robomodel.description.robot import Robot
from robomodel.description.transforms import Elementary

__all__ = [
    "EXPANSION_BUDGET",
    "FRAME_TERMS",
    "FormChoice",
    "choose_form",
    "inertia_expansion_bound",
]

# The most terms one entry of a frame A_0i may have in the canonical form for the model to
# take that form. mp5's frames have at most 3 terms per entry; a chain Rz(q1) Tx Ry(q2) Tx ...
# (no constant rotation) reaches 25 at 4 links (8 s in the canonical form) and 69 at 5 (55 s;
# 1.6 s in the general form).
FRAME_TERMS = 16

# The most monomials one expression may expand to (before cancelling) while a model chosen
# "auto"matically derives in the canonical form. mp5 peaks at 30, mp5 with every parameter
# symbolic at 480, a 3-link Rz/Ry chain at 382 (0.6 s); a 6-axis arm with a π/2 wrist
# reaches 5 000 within seconds and took 101 s to derive in the canonical form.
EXPANSION_BUDGET = 2000

# A term whose coefficient is this small beside the entry's largest has cancelled (the
# coefficients are sums of products of a chain's lengths: rounding leaves ~1e-16).
_CANCELLED = 1e-9

Key = tuple[tuple[int, ...], tuple[int, ...]]  # (frequencies of the angles, prismatic powers)
Series = dict[Key, complex]


@dataclass(frozen=True)
class FormChoice:
    """The form chosen and why.

    Attributes
    ----------
    simplify : {"fourier", "none"}
        The canonical form, or the general one.
    reason : str
        One line saying why, for ``SymbolicModel.form_reason``.
    frame_terms : int
        The most terms of one frame entry in the canonical form (0 where not multiplied up).
    inertia_bound : int
        :func:`inertia_expansion_bound` (0 where not computed).
    """

    simplify: str
    reason: str
    frame_terms: int = 0
    inertia_bound: int = 0


def choose_form(robot: Robot) -> FormChoice:
    """The form ``SymbolicModel(robot, simplify="auto")`` derives in, and why.

    Parameters
    ----------
    robot
        The description (resolved here).

    Returns
    -------
    FormChoice
        ``"fourier"`` where every constant rotation is an exact multiple of π/2, no frame
        entry has more than :data:`FRAME_TERMS` terms and no entry of M more than
        :data:`EXPANSION_BUDGET` monomials before cancelling; ``"none"`` otherwise.
    """
    r = robot.resolved()
    frames = _series_frames(r)
    if frames is None:
        return FormChoice("none", "a constant rotation that is not an exact multiple of π/2")
    terms = max(_count(e) for f in frames for row in f for e in row)
    if terms > FRAME_TERMS:
        return FormChoice(
            "none",
            f"frames of {terms} terms per entry in the canonical form (more than {FRAME_TERMS})",
            terms,
        )
    bound = _inertia_bound(r, frames)
    if bound > EXPANSION_BUDGET:
        return FormChoice(
            "none",
            f"an entry of M would expand to {bound} monomials in the canonical form (more "
            f"than {EXPANSION_BUDGET})",
            terms,
            bound,
        )
    return FormChoice(
        "fourier", "every constant rotation is an exact multiple of π/2", terms, bound
    )


def inertia_expansion_bound(robot: Robot) -> int:
    """The most monomials one entry of M takes in the canonical derivation before anything
    cancels (an upper bound for a robot whose parameters all have values), or ``-1`` where
    a constant rotation is not an exact multiple of π/2 (no canonical form to bound).

    Examples
    --------
    >>> from robomodel.description.robot_file import load_robot
    >>> inertia_expansion_bound(load_robot("mp5"))
    78
    """
    r = robot.resolved()
    frames = _series_frames(r)
    return -1 if frames is None else _inertia_bound(r, frames)


# -- Fourier series with float coefficients ---------------------------------------------


def _mul(a: Series, b: Series) -> Series:
    out: Series = {}
    for (ka, pa), ca in a.items():
        for (kb, pb), cb in b.items():
            key = (
                tuple(x + y for x, y in zip(ka, kb, strict=True)),
                tuple(x + y for x, y in zip(pa, pb, strict=True)),
            )
            out[key] = out.get(key, 0) + ca * cb
    return out


def _add(a: Series, b: Series) -> Series:
    out = dict(a)
    for key, c in b.items():
        out[key] = out.get(key, 0) + c
    return out


def _clean(a: Series) -> Series:
    scale = max((abs(c) for c in a.values()), default=0.0)
    return {k: c for k, c in a.items() if abs(c) > _CANCELLED * scale}


def _count(a: Series) -> int:
    """The terms of the canonical form of ``a``: ``A cos(k·q) + B sin(k·q)`` per frequency
    ``±k`` and power of the prismatic variables, each of ``A``, ``B`` where not zero."""
    scale = max((abs(c) for c in a.values()), default=0.0)
    tiny = _CANCELLED * scale
    seen: set[Key] = set()
    n = 0
    for k, p in a:
        minus = (tuple(-x for x in k), p)
        if (k, p) in seen or minus in seen:
            continue
        seen.add((k, p))
        plus_c, minus_c = a.get((k, p), 0), a.get(minus, 0)
        if not any(k):
            n += abs(plus_c) > tiny
            continue
        n += (abs(plus_c + minus_c) > tiny) + (abs(plus_c - minus_c) > tiny)
    return n


class _Chain:
    """The series of one robot's joint variables and constants (generic values for the
    symbols left in it)."""

    def __init__(self, r: Robot) -> None:
        self.revolute = [j.symbol for j in r.joints if j.kind == "revolute"]
        self.prismatic = [j.symbol for j in r.joints if j.kind == "prismatic"]
        self.zero_k = (0,) * len(self.revolute)
        self.zero_p = (0,) * len(self.prismatic)
        self.at_zero = {s: sp.Integer(0) for s in r.q}
        others = sorted(r.symbols_left(), key=str)
        # Generic values: distinct irrationals of the size of a link, so that nothing
        # cancels that would not cancel for every value.
        self.generic = {s: 0.3 + math.sqrt(2 + i) / 7 for i, s in enumerate(others)}

    def constant(self, c: complex) -> Series:
        return {(self.zero_k, self.zero_p): c} if c else {}

    def polynomial(self, expr: sp.Expr) -> Series:
        """A translation's value: a polynomial in the prismatic variables."""
        expr = sp.sympify(expr)
        if not expr.free_symbols:
            return self.constant(complex(expr))
        poly = sp.Poly(expr.xreplace(self.generic), *self.prismatic) if self.prismatic else None
        if poly is None:
            return self.constant(complex(expr.xreplace(self.generic)))
        return {(self.zero_k, m): complex(c) for m, c in poly.terms() if c != 0}

    def turn(self, f: Elementary) -> tuple[Series, Series] | None:
        """``(cos θ, sin θ)`` of a rotation factor ``θ = s q + m π/2``; ``None`` where its
        constant part is not an exact multiple of π/2 (decided exactly)."""
        value = sp.sympify(f.value)
        const = value.xreplace(self.at_zero)
        quarter = const / (sp.pi / 2)
        if const.free_symbols or not quarter.is_Integer:
            return None
        e = (1, 1j, -1, -1j)[int(quarter) % 4]  # exactly
        k = list(self.zero_k)
        for i, q in enumerate(self.revolute):
            if q in value.free_symbols:
                k[i] = int(value.coeff(q))
        if not any(k):
            return self.constant(e.real), self.constant(e.imag)
        plus, minus = (tuple(k), self.zero_p), (tuple(-x for x in k), self.zero_p)
        cos = {plus: e / 2, minus: e.conjugate() / 2}
        sin = {plus: e / 2j, minus: -e.conjugate() / 2j}
        return cos, sin


def _series_frames(r: Robot) -> list[list[list[Series]]] | None:
    """``A_01 … A_0n`` as nested lists of series, rows 0-2 (row 3 is constant); ``None``
    where a constant rotation is not an exact multiple of π/2."""
    chain = _Chain(r)
    one, nothing = chain.constant(1), {}
    acc: list[list[Series]] = [[one if i == j else nothing for j in range(4)] for i in range(3)]
    out = []
    for link in r.links:
        for f in link.transform:
            axis = "xyz".index(f.axis)
            if f.kind == "T":
                v = chain.polynomial(f.value)
                for row in acc:
                    row[3] = _clean(_add(row[3], _mul(row[axis], v)))
                continue
            i, j = [(1, 2), (2, 0), (0, 1)][axis]
            turned = chain.turn(f)
            if turned is None:
                return None
            cos, sin = turned
            minus_sin = {key: -c for key, c in sin.items()}
            for row in acc:
                ci, cj = row[i], row[j]
                row[i] = _clean(_add(_mul(ci, cos), _mul(cj, sin)))
                row[j] = _clean(_add(_mul(ci, minus_sin), _mul(cj, cos)))
        out.append([list(row) for row in acc])
    return out


def _inertia_bound(r: Robot, frames: list[list[list[Series]]]) -> int:
    """The most monomials of an entry of M's raw trace sum, from the frames' term counts."""
    from robomodel.symbolic.lagrange import pseudo_inertia  # (lagrange imports this module)

    n = r.dof
    revolute = [j.kind == "revolute" for j in r.joints]
    index = {}  # joint -> its slot among the revolute or the prismatic variables
    for kind in (True, False):
        for pos in [p for p in range(n) if revolute[p] == kind]:
            index[pos] = sum(1 for p in range(pos) if revolute[p] == kind)

    def holds(key: Key, j: int) -> bool:
        k, p = key
        return k[index[j]] != 0 if revolute[j] else p[index[j]] > 0

    totals: dict[tuple[int, int], int] = {}
    for i in range(n):
        h = pseudo_inertia(r.links[i])
        nonzero = [[h[a, b] != 0 for b in range(4)] for a in range(4)]
        sizes = []  # sizes[j][row][col]: terms of U_ij = ∂A_0i/∂q_j
        for j in range(i + 1):
            sizes.append(
                [
                    [_count({k: c for k, c in e.items() if holds(k, j)}) for e in row]
                    for row in frames[i]
                ]
            )
        for j in range(i + 1):
            uh = [
                [sum(sizes[j][a][c2] for c2 in range(4) if nonzero[c2][c]) for c in range(4)]
                for a in range(3)
            ]
            for k in range(j, i + 1):
                s = sum(uh[a][c] * sizes[k][a][c] for a in range(3) for c in range(4))
                totals[j, k] = totals.get((j, k), 0) + s
    return max(totals.values(), default=0)
