"""Elementary transforms: the factors ``Rx Ry Rz Tx Ty Tz`` of a transition matrix, their
products as exact matrices, DH rows, and turns about a general axis.

Examples
--------
>>> import sympy as sp
>>> q1, a1 = sp.symbols("q1 a1")
>>> factors = parse_transform("Rz(q1) Tz(a1) Rx(-pi/2)", {"q1": q1, "a1": a1})
>>> [str(f) for f in factors]
['Rz(q1)', 'Tz(a1)', 'Rx(-pi/2)']
>>> transform_matrix(factors[1:2])[2, 3]
a1
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from dataclasses import dataclass, replace
from typing import Literal

import sympy as sp

from robomodel.core.errors import Error
from robomodel.description.expressions import (
    ExpressionError,
    exact,
    parse_expression,
    readable_text,
)

__all__ = [
    "Axis",
    "Kind",
    "DescriptionError",
    "Elementary",
    "parse_transform",
    "axis_factors",
    "dh_transform",
    "mdh_transform",
    "elementary_matrix",
    "transform_matrix",
    "rotation_matrix",
]

Axis = Literal["x", "y", "z"]
Kind = Literal["R", "T"]


class DescriptionError(Error, ValueError):
    """A robot description is inconsistent; the message names the place and the reason."""


@dataclass(frozen=True)
class Elementary:
    """One elementary transform: a rotation ``R`` (rad) or a shift ``T`` (m) along an axis.

    Attributes
    ----------
    kind : {"R", "T"}
    axis : {"x", "y", "z"}
    value : sympy.Expr
        The angle (rad) or the distance (m); may hold a joint variable and parameters.
    """

    kind: Kind
    axis: Axis
    value: sp.Expr

    def __str__(self) -> str:
        return f"{self.kind}{self.axis}({readable_text(self.value)})"  # decimals as written

    def subs(self, values: Mapping[sp.Symbol, sp.Expr]) -> Elementary:
        """Return the factor with ``values`` substituted into its value."""
        return replace(self, value=sp.sympify(self.value).xreplace(dict(values)))


_FACTOR = re.compile(r"\s*([RT])([xyzu])\s*\(")


def parse_transform(
    text: str,
    names: Mapping[str, sp.Expr],
    axis: tuple[sp.Expr, sp.Expr, sp.Expr] | None = None,
) -> list[Elementary]:
    """Parse a product of elementary transforms such as ``"Rz(q1) Tz(a1) Rx(-pi/2)"``.

    Factors may be separated by spaces or ``*``. Each argument is an expression of ``names``.
    ``Ru(v)`` and ``Tu(v)`` turn about and shift along the unit vector ``axis`` (in the frame
    the factor acts in); they are written out as elementary factors, see
    :func:`axis_factors`.

    Raises
    ------
    DescriptionError
        For an unknown factor, unbalanced parentheses, a bad argument, or ``Ru``/``Tu``
        without an ``axis``.
    """
    factors: list[Elementary] = []
    pos = 0
    text = text.strip()
    if not text:
        raise DescriptionError("empty transform")
    while pos < len(text):
        while pos < len(text) and text[pos] in " \t*·":
            pos += 1
        if pos >= len(text):
            break
        match = _FACTOR.match(text, pos)
        if not match:
            word = re.match(r"[^\s(*]*", text[pos:]).group(0) or text[pos]
            raise DescriptionError(
                f"unknown transform '{word[:40]}' in {text[:80]!r}: use Rx Ry Rz Tx Ty Tz "
                "(or Ru Tu with an 'axis'), e.g. 'Rz(q1)'"
            )
        depth, end = 1, match.end()
        while end < len(text) and depth:
            depth += {"(": 1, ")": -1}.get(text[end], 0)
            end += 1
        if depth:
            raise DescriptionError(f"unbalanced parentheses in {text[:80]!r}")
        argument = text[match.end() : end - 1]
        try:
            value = parse_expression(argument, names)
        except ExpressionError as exc:
            raise DescriptionError(str(exc)) from None
        kind, which = match.group(1), match.group(2)
        if which == "u":
            if axis is None:
                raise DescriptionError(f"{kind}u({argument}) needs the link's 'axis' = [x, y, z]")
            factors.extend(axis_factors(kind, axis, value))  # type: ignore[arg-type]
        else:
            factors.append(Elementary(kind, which, value))  # type: ignore[arg-type]
        pos = end
    return factors


def axis_factors(
    kind: Kind, axis: tuple[sp.Expr, sp.Expr, sp.Expr] | list, value: sp.Expr
) -> list[Elementary]:
    """A turn about (``"R"``) or shift along (``"T"``) a general direction, as elementary factors.

    Along ``±x``, ``±y`` or ``±z`` that is one factor (``-z``: ``Rz(-v)``). Otherwise, with
    ``u = (sinθ cosφ, sinθ sinφ, cosθ)`` the normalised direction, it is
    ``Rz(φ) Ry(θ) Rz(v) Ry(-θ) Rz(-φ)`` (or ``Tz(v)`` in the middle): the frame after it has
    the axes of the frame before it, as a URDF joint's child link has.

    Examples
    --------
    >>> import sympy as sp
    >>> q = sp.Symbol("q1", real=True)
    >>> [str(f) for f in axis_factors("R", (0, 0, -1), q)]
    ['Rz(-q1)']
    >>> [str(f) for f in axis_factors("R", (0, 0.6, 0.8), q)]
    ['Rz(pi/2)', 'Ry(acos(0.8))', 'Rz(q1)', 'Ry(-acos(0.8))', 'Rz(-pi/2)']
    >>> [str(f) for f in axis_factors("T", (1, 0, 1), q)]
    ['Rz(0)', 'Ry(pi/4)', 'Tz(q1)', 'Ry(-pi/4)', 'Rz(0)']

    Raises
    ------
    DescriptionError
        For a zero or non-finite direction.
    """
    try:
        u = [exact(c) for c in axis]
    except ExpressionError as exc:
        raise DescriptionError(f"axis: {exc}") from None
    norm2 = sum(c**2 for c in u)
    if len(u) != 3 or norm2 == 0 or not norm2.is_finite:
        raise DescriptionError(f"axis: needs a non-zero direction [x, y, z], got {list(axis)}")
    nonzero = [k for k in range(3) if u[k] != 0]
    if len(nonzero) == 1:
        k = nonzero[0]
        sign = 1 if u[k] > 0 else -1
        return [Elementary(kind, "xyz"[k], sign * value)]
    norm = sp.sqrt(norm2)
    ux, uy, uz = (c / norm for c in u)
    phi = sp.atan2(uy, ux)
    theta = sp.acos(uz)
    out = [
        Elementary("R", "z", phi),
        Elementary("R", "y", theta),
        Elementary(kind, "z", value),
        Elementary("R", "y", -theta),
        Elementary("R", "z", -phi),
    ]
    return out  # all five, zeros too: a writer finds the joint's turn by position


def dh_transform(theta: sp.Expr, d: sp.Expr, a: sp.Expr, alpha: sp.Expr) -> list[Elementary]:
    """Standard Denavit–Hartenberg: ``Rz(theta) Tz(d) Tx(a) Rx(alpha)``; zero factors dropped
    unless they hold a symbol."""
    return _nonzero(
        [
            Elementary("R", "z", theta),
            Elementary("T", "z", d),
            Elementary("T", "x", a),
            Elementary("R", "x", alpha),
        ]
    )


def mdh_transform(theta: sp.Expr, d: sp.Expr, a: sp.Expr, alpha: sp.Expr) -> list[Elementary]:
    """Modified (Craig) Denavit–Hartenberg: ``Rx(alpha) Tx(a) Rz(theta) Tz(d)``."""
    return _nonzero(
        [
            Elementary("R", "x", alpha),
            Elementary("T", "x", a),
            Elementary("R", "z", theta),
            Elementary("T", "z", d),
        ]
    )


def _nonzero(factors: list[Elementary]) -> list[Elementary]:
    kept = [f for f in factors if sp.sympify(f.value) != 0]
    return kept or [factors[0]]


def elementary_matrix(factor: Elementary) -> sp.Matrix:
    """The exact 4x4 matrix of one elementary transform."""
    v = sp.sympify(factor.value)
    out = sp.eye(4)
    k = "xyz".index(factor.axis)
    if factor.kind == "T":
        out[k, 3] = v
        return out
    i, j = [(1, 2), (2, 0), (0, 1)][k]
    c, s = sp.cos(v), sp.sin(v)
    out[i, i], out[i, j], out[j, i], out[j, j] = c, -s, s, c
    return out


def transform_matrix(factors: tuple[Elementary, ...] | list[Elementary]) -> sp.Matrix:
    """The exact 4x4 product of elementary transforms, left to right."""
    out = sp.eye(4)
    for f in factors:
        out = out * elementary_matrix(f)
    return out


def rotation_matrix(factors: tuple[Elementary, ...] | list[Elementary]) -> sp.Matrix:
    """The 3x3 rotation of a product of elementary transforms."""
    return transform_matrix(factors)[:3, :3]
