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
from robomodel.description.snap import right_angle_hint
from robomodel.description.transforms import Elementary

__all__ = [
    "EXPANSION_BUDGET",
    "FRAME_TERMS",
    "FormChoice",
    "choose_form",
]

# The most terms one entry of a frame A_0i may have in the canonical form for the model to
# take that form. mp5's frames have at most 3 terms per entry; a chain Rz(q1) Tx Ry(q2) Tx ...
# (no constant rotation) reaches 25 at 4 links (8 s in the canonical form) and 69 at 5 (55 s;
# 1.6 s in the general form).
FRAME_TERMS = 16

# The most monomials one expression may expand to (before cancelling) while a model chosen
# "auto"matically derives in the canonical form: the bounds of choose_form, and the net of the
# derivation itself. mp5 peaks at 30 (bound 48), mp5 with every parameter symbolic at 40, a
# 3-link Rz/Ry chain at 382 (bound 396); a UR arm's DH table would reach 2 200 in M alone
# (bound; 2 218 seen before the derivation stopped, 20 s in), a 6-axis arm with three
# parallel axes and a π/2 wrist 5 340 (101 s to derive in the canonical form), and UR5's
# URDF with its right angles snapped exact (import --snap-angles) 1 556 (3.5 min canonical,
# 2.6 s general): above 1 000 the canonical form costs minutes.
EXPANSION_BUDGET = 1000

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
    inertia_bound, coriolis_bound : int
        The most monomials one entry of M (of C, or of a Christoffel symbol) takes in the
        canonical derivation before anything cancels (0 where not computed): an upper
        bound, exact but for the like terms sympy merges on its own, where every parameter
        has a value (a symbolic coefficient counts as one).
    """

    simplify: str
    reason: str
    frame_terms: int = 0
    inertia_bound: int = 0
    coriolis_bound: int = 0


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
    chain = _Chain(r)
    frames = _series_frames(r, chain)
    if frames is None:
        hint = right_angle_hint(r)  # a URDF's decimal quarter turn: say how to make it exact
        return FormChoice(
            "none",
            "a constant rotation that is not an exact multiple of π/2"
            + (f" — {hint}" if hint else ""),
        )
    terms = max(_count(e) for f in frames for row in f for e in row)
    if terms > FRAME_TERMS:
        return FormChoice(
            "none",
            f"frames of {terms} terms per entry in the canonical form (more than {FRAME_TERMS})",
            terms,
        )
    parts, bound = _inertia_bound(r, frames, chain)
    if bound > EXPANSION_BUDGET:
        return FormChoice(
            "none",
            f"an entry of M would expand to {bound} monomials in the canonical form (more "
            f"than {EXPANSION_BUDGET})",
            terms,
            bound,
        )
    cor = _coriolis_bound(r, parts)
    if cor > EXPANSION_BUDGET:
        return FormChoice(
            "none",
            f"an entry of C would expand to {cor} monomials in the canonical form (more "
            f"than {EXPANSION_BUDGET})",
            terms,
            bound,
            cor,
        )
    why = "every constant rotation is an exact multiple of π/2"
    return FormChoice("fourier", why, terms, bound, cor)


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


def _series_frames(r: Robot, chain: _Chain) -> list[list[list[Series]]] | None:
    """``A_01 … A_0n`` as nested lists of series, rows 0-2 (row 3 is constant); ``None``
    where a constant rotation is not an exact multiple of π/2."""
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


def _derivative(a: Series, slot: int, revolute: bool) -> Series:
    """``∂a/∂q`` for the joint variable in ``slot`` of the angles (``revolute``) or of the
    prismatic variables: the same terms, less those without ``q``."""
    out: Series = {}
    for (k, p), c in a.items():
        if revolute and k[slot]:
            out[k, p] = c * 1j * k[slot]
        elif not revolute and p[slot]:
            out[k, p[:slot] + (p[slot] - 1,) + p[slot + 1 :]] = c * p[slot]
    return out


def _slots(r: Robot) -> list[tuple[int, bool]]:
    """Each joint's slot among the angles or the prismatic variables, and whether revolute."""
    out = []
    for j, joint in enumerate(r.joints):
        kind = joint.kind == "revolute"
        out.append((sum(1 for o in r.joints[:j] if (o.kind == "revolute") == kind), kind))
    return out


Parts = list[tuple[list, list]]  # per link i: U_ij and U_ij H_i (j ≤ i), rows 0-2


def _inertia_bound(r: Robot, frames: list[list[list[Series]]], chain: _Chain) -> tuple[Parts, int]:
    """``U_ij`` and ``U_ij H_i`` as series, and the most monomials of an entry of M's raw
    trace sum ``Σ_i tr(U_ij H_i U_ikᵀ)``: ``Σ_i Σ_rc |(U_ij H_i)_rc| |(U_ik)_rc|``, each
    factor's terms counted in the canonical form (like terms of ``U_ij H_i`` merged, as
    sympy's sums merge them)."""
    from robomodel.symbolic.lagrange import pseudo_inertia  # (lagrange imports this module)

    slots = _slots(r)
    totals: dict[tuple[int, int], int] = {}
    parts: Parts = []
    for i, link in enumerate(r.links):
        h = pseudo_inertia(link).xreplace(chain.generic)
        u = [[[_derivative(e, *slots[j]) for e in row] for row in frames[i]] for j in range(i + 1)]
        uh = [
            [
                [
                    _clean(_sum(_scale(uj[a][c2], complex(h[c2, c])) for c2 in range(4)))
                    for c in range(4)
                ]
                for a in range(3)
            ]
            for uj in u
        ]
        parts.append((u, uh))
        sizes = [[[_count(e) for e in row] for row in uj] for uj in u]
        for j in range(i + 1):
            left = [[_count(e) for e in row] for row in uh[j]]
            for k in range(j, i + 1):
                s = sum(left[a][c] * sizes[k][a][c] for a in range(3) for c in range(4))
                totals[j, k] = totals.get((j, k), 0) + s
    return parts, max(totals.values(), default=0)


def _coriolis_bound(r: Robot, parts: Parts) -> int:
    """The most monomials of a Christoffel symbol's or an entry of C's sum in the canonical
    derivation: M as series (its canonical terms), then ``Γ_kji = ½(∂_i M_kj + ∂_j M_ki −
    ∂_k M_ji)`` and ``C_kj = Σ_i Γ_kji q̇_i``."""
    n, slots = r.dof, _slots(r)
    m: dict[tuple[int, int], Series] = {}
    for i, (u, uh) in enumerate(parts):
        for j in range(i + 1):
            for k in range(j, i + 1):
                acc = m.get((j, k), {})
                for a in range(3):
                    for c in range(4):
                        acc = _add(acc, _mul(uh[j][a][c], u[k][a][c]))
                m[j, k] = acc
    m = {key: _clean(v) for key, v in m.items()}
    entry = lambda a, b: m[min(a, b), max(a, b)]  # noqa: E731
    dm = {
        (a, b, l): _derivative(entry(a, b), *slots[l])
        for a in range(n)
        for b in range(a, n)
        for l in range(n)
    }
    d = lambda a, b, l: dm[min(a, b), max(a, b), l]  # noqa: E731
    worst = 0
    for k in range(n):
        for j in range(n):
            c_kj = 0
            for i in range(n):
                terms = (d(k, j, i), d(k, i, j), d(j, i, k))
                worst = max(worst, sum(_count(t) for t in terms))
                c_kj += _count(_clean(_add(_add(terms[0], terms[1]), _scale(terms[2], -1))))
            worst = max(worst, c_kj)
    return worst


def _scale(a: Series, c: complex) -> Series:
    return {k: v * c for k, v in a.items()} if c else {}


def _sum(parts) -> Series:
    out: Series = {}
    for a in parts:
        out = _add(out, a)
    return out
