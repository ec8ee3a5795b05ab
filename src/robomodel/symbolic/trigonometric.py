"""Compact, canonical form of trigonometric polynomials in the joint angles.

Every entry of a robot's kinematic and dynamic model is a polynomial in ``cos q_j`` and
``sin q_j`` of its revolute joint angles. Blanket ``trigsimp`` on such expressions is slow
and gives no guarantee of a canonical result. Here each expression is rewritten exactly as a
finite Fourier sum

    f(q) = Σ_k  A_k cos(k·q) + B_k sin(k·q),     k ∈ Z^n, first non-zero entry of k positive,

whose coefficients ``A_k, B_k`` are expanded polynomials in everything else (lengths, masses,
prismatic joint variables, velocities). This is the angle-sum form the paper prints
(``cos(q2 + q4)`` rather than products of sums), it is unique — two expressions are equal iff
their Fourier terms are — and it is cheap: the expansion is done by sympy's sparse polynomial
arithmetic, and the product-to-sum step by exact rational arithmetic on exponents.

Simplification happens only where a caller asks for it (:func:`compact`); nothing in this
module simplifies silently.

Examples
--------
>>> import sympy as sp
>>> q1, q2, a = sp.symbols("q1 q2 a", real=True)
>>> compact(sp.cos(q1)*sp.cos(q2) - sp.sin(q1)*sp.sin(q2), [q1, q2])
cos(q1 + q2)
>>> compact(a*sp.sin(q1)**2 + a*sp.cos(q1)**2, [q1])
a
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from fractions import Fraction
from functools import cache
from itertools import product
from math import comb

import sympy as sp

__all__ = [
    "clear_caches",
    "expansion_size",
    "fourier_terms",
    "from_terms",
    "compact",
    "compact_matrix",
    "derivative_terms",
    "basis_coefficients",
    "readable",
]

Key = tuple[tuple[int, ...], str]
Gaussian = tuple[Fraction, Fraction]  # a + b i


def clear_caches() -> None:
    """Forget the power expansions kept between calls (for timing a derivation from cold)."""
    _power_expansion.cache_clear()


@cache
def _power_expansion(a: int, b: int) -> dict[int, Gaussian]:
    """cos(θ)^a sin(θ)^b = Σ_m c_m e^{imθ}: the exact Gaussian-rational c_m."""
    # cos = (z + 1/z)/2, sin = -i (z - 1/z)/2
    out: dict[int, list[Fraction]] = {}
    scale = Fraction(1, 2 ** (a + b))
    ib_re, ib_im = [(1, 0), (0, -1), (-1, 0), (0, 1)][b % 4]  # (-i)^b
    for r in range(a + 1):
        for s in range(b + 1):
            m = (a - 2 * r) + (b - 2 * s)
            c = scale * comb(a, r) * comb(b, s) * (-1) ** s
            acc = out.setdefault(m, [Fraction(0), Fraction(0)])
            acc[0] += c * ib_re
            acc[1] += c * ib_im
    return {m: (v[0], v[1]) for m, v in out.items() if v[0] or v[1]}


def _canonical(k: tuple[int, ...]) -> int:
    """+1 if k's first non-zero entry is positive, -1 if negative, 0 for k = 0."""
    for v in k:
        if v:
            return 1 if v > 0 else -1
    return 0


def _linear_in(arg: sp.Expr, angles: Sequence[sp.Symbol]) -> bool:
    poly = sp.Poly(arg, *angles)
    return poly.total_degree() <= 1 and all(c.is_integer for m, c in poly.terms() if sum(m) == 1)


def fourier_terms(expr: sp.Expr, angles: Sequence[sp.Symbol]) -> dict[Key, sp.Expr] | None:
    """Exact Fourier terms of ``expr`` in ``angles``.

    Parameters
    ----------
    expr
        A polynomial in sines and cosines of integer combinations of ``angles`` (plus
        constant offsets), with coefficients free of ``angles``.
    angles
        The revolute joint variables.

    Returns
    -------
    dict or None
        ``{(k, "cos"|"sin"): coefficient}`` with ``k`` canonical (first non-zero entry
        positive; ``k = 0`` only with ``"cos"``), zero coefficients omitted; ``None`` if
        ``expr`` is not of that form (then it is best left as it is).
    """
    expr = sp.sympify(expr)
    angles = list(angles)
    aset = set(angles)
    if not (expr.free_symbols & aset):
        return {} if expr == 0 else {((0,) * len(angles), "cos"): expr}
    cs = [sp.Dummy(f"C{j}") for j in range(len(angles))]
    ss = [sp.Dummy(f"S{j}") for j in range(len(angles))]
    basic = {}
    for j, q in enumerate(angles):
        basic[sp.cos(q)] = cs[j]
        basic[sp.sin(q)] = ss[j]
    replace: dict[sp.Expr, sp.Expr] = {}
    for atom in expr.atoms(sp.sin, sp.cos):
        arg = atom.args[0]
        if not (arg.free_symbols & aset):
            continue
        if not _linear_in(arg, angles):
            return None
        replace[atom] = sp.expand_trig(atom).xreplace(basic)
    poly_expr = expr.xreplace(replace)
    try:
        poly = sp.Poly(poly_expr, *cs, *ss)
    except sp.PolynomialError:
        return None
    dom = poly.domain
    if dom.is_ZZ or (dom.is_PolynomialRing and dom.domain.is_ZZ):
        poly = poly.set_domain(_rational(dom))
        dom = poly.domain
    n = len(angles)
    acc: dict[tuple[int, ...], list] = {}
    zero = dom.zero
    for monom, coeff in poly.rep.terms():
        expansions = [_power_expansion(monom[j], monom[n + j]) for j in range(n)]
        for combo in product(*[e.items() for e in expansions]):
            k = tuple(m for m, _ in combo)
            if _canonical(k) < 0:
                continue
            re, im = Fraction(1), Fraction(0)
            for _, (cr, ci) in combo:
                re, im = re * cr - im * ci, re * ci + im * cr
            slot = acc.setdefault(k, [zero, zero])
            if re:
                slot[0] += coeff * dom.convert(sp.Rational(re.numerator, re.denominator))
            if im:
                slot[1] += coeff * dom.convert(sp.Rational(im.numerator, im.denominator))
    terms: dict[Key, sp.Expr] = {}
    for k, (re, im) in acc.items():
        is_zero = _canonical(k) == 0
        a = dom.to_sympy(re if is_zero else 2 * re)
        b = dom.to_sympy(-2 * im)
        if a.free_symbols & aset or b.free_symbols & aset:
            return None
        if a != 0:
            terms[(k, "cos")] = a
        if b != 0 and not is_zero:
            terms[(k, "sin")] = b
    return terms


def _rational(dom):
    """The same domain over QQ instead of ZZ, so that halves stay polynomial."""
    if dom.is_ZZ:
        return sp.QQ
    return sp.QQ[tuple(dom.symbols)]


def from_terms(terms: dict[Key, sp.Expr], angles: Sequence[sp.Symbol]) -> sp.Expr:
    """Build ``Σ A_k cos(k·q) + B_k sin(k·q)`` from Fourier terms."""
    parts = []
    for (k, kind), coeff in sorted(terms.items(), key=lambda kv: (sum(map(abs, kv[0][0])), kv[0])):
        arg = sp.Add(*[kj * q for kj, q in zip(k, angles, strict=True)])
        if arg == 0:
            parts.append(coeff)
        else:
            parts.append(coeff * (sp.cos(arg) if kind == "cos" else sp.sin(arg)))
    return sp.Add(*parts)


def derivative_terms(
    terms: dict[Key, sp.Expr], angles: Sequence[sp.Symbol], variable: sp.Symbol
) -> dict[Key, sp.Expr]:
    """The Fourier terms of ``∂f/∂variable`` from those of ``f``, exactly: a derivative
    changes no frequency (``∂/∂q_j A cos(k·q) = -k_j A sin(k·q)``, ``∂/∂q_j B sin(k·q) =
    k_j B cos(k·q)``) and differentiates the coefficients in any other variable (a
    prismatic joint's), so the result is canonical without expanding anything.

    Examples
    --------
    >>> q1, q2, d = sp.symbols("q1 q2 d", real=True)
    >>> t = fourier_terms(d * sp.cos(q1 + q2), [q1, q2])
    >>> from_terms(derivative_terms(t, [q1, q2], q2), [q1, q2])
    -d*sin(q1 + q2)
    """
    angles = list(angles)
    slot = angles.index(variable) if variable in angles else None
    out: dict[Key, sp.Expr] = {}
    for (k, kind), coeff in terms.items():
        if slot is not None:
            if not k[slot]:
                continue
            key = (k, "sin" if kind == "cos" else "cos")
            value = (-k[slot] if kind == "cos" else k[slot]) * coeff
        else:
            key, value = (k, kind), sp.expand(coeff.diff(variable))
        if value != 0:
            out[key] = out.get(key, 0) + value
    return {key: c for key, c in out.items() if c != 0}


def expansion_size(expr: sp.Expr) -> int:
    """An upper bound on the monomials of ``expr`` fully expanded (before anything cancels):
    the work the canonical form of ``expr`` costs, found in one pass over its tree.

    Examples
    --------
    >>> x, y = sp.symbols("x y")
    >>> expansion_size((x + y) ** 2 * (x + 1) + sp.cos(x))
    9
    """
    memo: dict[sp.Basic, int] = {}

    def size(e: sp.Basic) -> int:
        if e in memo:
            return memo[e]
        if e.is_Add:
            n = sum(size(a) for a in e.args)
        elif e.is_Mul:
            n = 1
            for a in e.args:
                n *= size(a)
        elif e.is_Pow and e.args[1].is_Integer and e.args[1] > 0:
            n = size(e.args[0]) ** int(e.args[1])
        else:  # atoms, sin, cos and anything else: one factor
            n = 1
        memo[e] = n
        return n

    return size(sp.sympify(expr))


def compact(expr: sp.Expr, angles: Sequence[sp.Symbol], *, factor: bool = True) -> sp.Expr:
    """The canonical angle-sum form of ``expr`` (or ``expr`` unchanged if it has none).

    Parameters
    ----------
    factor
        Pull common factors out of each coefficient (``a2*m5*(...)``) for readability.
    """
    terms = fourier_terms(expr, angles)
    if terms is None:
        return sp.sympify(expr)
    if factor:
        terms = {key: sp.factor_terms(c) for key, c in terms.items()}
    return from_terms(terms, angles)


def compact_matrix(
    matrix: sp.MatrixBase, angles: Sequence[sp.Symbol], *, factor: bool = True
) -> sp.Matrix:
    """:func:`compact` applied to every entry of a matrix."""
    return sp.Matrix(matrix.rows, matrix.cols, [compact(e, angles, factor=factor) for e in matrix])


def basis_coefficients(
    expr: sp.Expr, angles: Sequence[sp.Symbol], variables: Iterable[sp.Symbol] = ()
) -> dict[tuple, sp.Expr]:
    """Coefficients of ``expr`` on the basis ``cos(k·q)·v^a``, ``sin(k·q)·v^a``.

    ``variables`` are further (polynomial) variables such as prismatic joints or
    velocities. The result maps ``(k, kind, a)`` to a coefficient free of ``angles`` and
    ``variables``; it is the linear-algebra view used to find first integrals.

    Raises
    ------
    ValueError
        If ``expr`` is not a trigonometric polynomial in ``angles``.
    """
    terms = fourier_terms(expr, angles)
    if terms is None:
        raise ValueError(f"not a trigonometric polynomial in {list(angles)}: {expr}")
    variables = list(variables)
    out: dict[tuple, sp.Expr] = {}
    for (k, kind), coeff in terms.items():
        if variables:
            poly = sp.Poly(coeff, *variables)
            for monom, c in poly.terms():
                out[(k, kind, monom)] = poly.domain.to_sympy(c) if hasattr(c, "parent") else c
        else:
            out[(k, kind, ())] = coeff
    return out


def readable(expr: sp.Expr, *, max_ops: int = 60) -> sp.Expr:
    """A shorter equivalent for display: ``-cos(A - q5)/2 + cos(A + q5)/2`` becomes
    ``-sin(A)*sin(q5)``.

    Uses sympy's Fu et al. trigonometric simplifier on expressions of at most ``max_ops``
    operations (it is quick there and unpredictable beyond); the result is kept only if it is
    shorter. The input should already be in the :func:`compact` form.
    """
    expr = sp.sympify(expr)
    if not expr.has(sp.sin, sp.cos) or sp.count_ops(expr) > max_ops:
        return expr
    from sympy.simplify.fu import fu

    candidate = fu(expr)
    return candidate if sp.count_ops(candidate) < sp.count_ops(expr) else expr
