"""Safe parsing of the arithmetic expressions that robot files and the CLI accept.

Values such as ``"-pi/2"``, ``"a2 + 0.05"`` or ``"m5*i^2/2"`` are parsed with Python's
:mod:`ast` parser (which only builds a syntax tree, it never runs code) and then translated
node by node into sympy, accepting only numbers, known names, ``+ - * / ^ **``, parentheses
and a short list of functions. Anything else is rejected with a message that names it.

Examples
--------
>>> import sympy as sp
>>> a2 = sp.Symbol("a2")
>>> parse_expression("a2 + 0.05", {"a2": a2})  # decimals are exact
a2 + 1/20
>>> parse_expression("-pi/2", {})
-pi/2
"""

from __future__ import annotations

import ast
import difflib
import math
import re
import unicodedata
from collections.abc import Callable, Mapping
from fractions import Fraction

import sympy as sp
from sympy.printing.str import StrPrinter

from robomodel.core.errors import Error

__all__ = [
    "ExpressionError",
    "decimal_text",
    "exact",
    "readable_text",
    "nearest_exact",
    "parse_expression",
    "did_you_mean",
    "plain_name",
    "FUNCTIONS",
    "CONSTANTS",
]

FUNCTIONS: dict[str, Callable[..., sp.Expr]] = {
    "sin": sp.sin,
    "cos": sp.cos,
    "tan": sp.tan,
    "asin": sp.asin,
    "acos": sp.acos,
    "atan": sp.atan,
    "atan2": sp.atan2,
    "sinh": sp.sinh,
    "cosh": sp.cosh,
    "tanh": sp.tanh,
    "exp": sp.exp,
    "log": sp.log,
    "sqrt": sp.sqrt,
    "abs": sp.Abs,
    "sign": sp.sign,
}
"""Functions an expression may call, by the name it is written with."""

CONSTANTS: dict[str, sp.Expr] = {"pi": sp.pi}

MAX_EXPONENT = 64
"""Largest power allowed: ``9^9^9`` would otherwise compute a number with 10^8 digits."""
"""Names that always mean the same constant."""

_BINARY = {
    ast.Add: lambda a, b: a + b,
    ast.Sub: lambda a, b: a - b,
    ast.Mult: lambda a, b: a * b,
    ast.Div: lambda a, b: a / b,
    ast.Pow: lambda a, b: a**b,
}


class ExpressionError(Error, ValueError):
    """An expression could not be parsed; the message says what and where."""


def did_you_mean(name: str, known: list[str] | tuple[str, ...] | set[str]) -> str:
    """Return ``" (did you mean 'x'?)"`` for the closest known name, or ``""``."""
    close = difflib.get_close_matches(name, sorted(known), n=1, cutoff=0.6)
    return f" (did you mean '{close[0]}'?)" if close else ""


def decimal_text(value: sp.Rational | int) -> str | None:
    """The decimal that denotes ``value`` exactly, or ``None`` if there is none the reader keeps.

    A number is read through Python's ``float`` and its shortest ``repr`` (see
    :func:`~robomodel.description.expressions.exact`), so a decimal is only returned when it
    reads back as exactly ``value``: every decimal of up to 15 significant digits does, and
    every shortest ``repr`` of a float.

    Examples
    --------
    >>> import sympy as sp
    >>> decimal_text(sp.Rational(-123, 1000000)), decimal_text(sp.Rational("6.12323e-17"))
    ('-0.000123', '6.12323e-17')
    >>> decimal_text(sp.Rational(1, 3)) is None, decimal_text(sp.Integer(-42))
    (True, '-42')
    """
    r = sp.Rational(value)
    if r.q == 1:
        return str(r.p)
    twos, fives, rest = 0, 0, r.q
    while rest % 2 == 0:
        rest, twos = rest // 2, twos + 1
    while rest % 5 == 0:
        rest, fives = rest // 5, fives + 1
    if rest != 1:
        return None  # 1/3: no terminating expansion
    places = max(twos, fives)
    digits = str(abs(r.p) * 10**places // r.q)  # value = ±digits·10^-places, no trailing 0
    sign = "-" if r.p < 0 else ""
    exponent = len(digits) - 1 - places
    if -4 <= exponent < 16:  # where repr writes fixed notation
        whole = digits[:-places] if len(digits) > places else "0"
        text = f"{sign}{whole}.{digits[-places:].rjust(places, '0')}"
    else:
        tail = digits[1:]
        text = f"{sign}{digits[0]}{'.' + tail if tail else ''}e{exponent}"
    try:
        back = sp.Rational(repr(float(text)))
    except (OverflowError, ValueError):  # pragma: no cover - float() of a decimal is finite
        return None
    return text if back == r else None


class _DecimalPrinter(StrPrinter):
    """sympy's text, with a rational that is a finite decimal written as that decimal."""

    def _print_Rational(self, expr: sp.Rational) -> str:
        return decimal_text(expr) or super()._print_Rational(expr)


def readable_text(expr: sp.Expr) -> str:
    """``expr`` as text, its decimals as decimals: what a file wrote as ``1.57079632679``
    reads back as that, not as ``157079632679/100000000000`` (the value is the same exact
    rational, :func:`exact`); other rationals stay fractions.

    Examples
    --------
    >>> readable_text(exact(1.57079632679)), readable_text(exact(-0.425) + sp.Symbol("q1"))
    ('1.57079632679', 'q1 - 0.425')
    >>> readable_text(sp.Rational(1, 3) * sp.pi)
    'pi/3'
    """
    return _DecimalPrinter().doprint(expr)


def exact(value: float | int | sp.Expr) -> sp.Expr:
    """A number as the exact value it denotes: the project's one rule for numbers.

    A decimal is the rational it is written as (``0.1`` is 1/10, ``1.57079632679`` is
    157079632679/10¹¹ — never rounded to π/2, as ``sympy.nsimplify`` would), so the symbolic
    model cancels exactly instead of keeping 1e-17 residues of binary rounding. Sympy
    expressions keep their exact numbers; their floats are replaced in the same way.

    Examples
    --------
    >>> exact(0.1), exact(3), exact(1.4142135623730951)
    (1/10, 3, 14142135623730951/10000000000000000)

    Raises
    ------
    ExpressionError
        A boolean, or a non-finite number.
    """
    if isinstance(value, bool):
        raise ExpressionError("a boolean is not a number")
    if isinstance(value, int):
        return sp.Integer(value)
    if isinstance(value, sp.Basic):
        floats = {f: exact(float(f)) for f in value.atoms(sp.Float)}
        return value.xreplace(floats) if floats else value
    value = float(value)
    if not math.isfinite(value):
        raise ExpressionError(f"{value!r} is not a finite number")
    return sp.Rational(repr(value))


def nearest_exact(value: float, *, relative: float = 1e-10) -> sp.Expr:
    """A computed number (a least-squares coefficient, a product of lengths) as the exact
    value it approximates, by the rule of :func:`exact`: the shortest decimal of up to ten
    places within ``relative`` of it (``exact`` of that decimal), else a fraction of a
    denominator up to 1000, else a float of 12 significant digits.

    Examples
    --------
    >>> nearest_exact(0.0625000000000001), nearest_exact(0.4318 * 0.4318)
    (1/16, 4661281/25000000)
    """
    tolerance = relative * max(1.0, abs(value))
    for places in range(11):
        rounded = round(value, places)
        if abs(rounded - value) <= tolerance:
            return exact(rounded)
    fraction = Fraction(value).limit_denominator(1000)
    if abs(float(fraction) - value) <= tolerance:
        return sp.Rational(fraction.numerator, fraction.denominator)
    return sp.Float(f"{value:.12g}")


MAX_MAGNITUDE = 308
"""Largest power of ten a constant may reach (a float's range): ``((10^64)^64)^64`` would
otherwise be a number of 262 144 digits, and one more ``^64`` would not finish."""


def plain_name(name: str) -> bool:
    """Whether ``name`` is an identifier that means only itself.

    Python reads identifiers in their NFKC form, so a fullwidth ``ｍ1`` would silently be
    ``m1``; such names are refused rather than taken for another.

    Examples
    --------
    >>> plain_name("m1"), plain_name("α1"), plain_name("ｍ1"), plain_name("1m")
    (True, True, False, False)
    """
    return name.isidentifier() and unicodedata.normalize("NFKC", name) == name


def parse_expression(
    text: str | float | int,
    names: Mapping[str, sp.Expr],
    *,
    functions: bool = True,
) -> sp.Expr:
    """Parse ``text`` into a sympy expression.

    Parameters
    ----------
    text
        The expression, or a plain number (returned as a sympy number).
    names
        The names the expression may use, mapped to what they stand for (usually symbols).
        ``pi`` is always known.
    functions
        Whether calls such as ``sin(t)`` are allowed.

    Returns
    -------
    sympy.Expr

    Raises
    ------
    ExpressionError
        On a syntax error, an unknown name (with a "did you mean" hint), a disallowed
        construct, or a non-finite number.
    """
    if isinstance(text, int | float) and not isinstance(text, bool):
        return exact(text)
    if not isinstance(text, str):
        raise ExpressionError(f"expected a number or an expression string, got {text!r}")
    source = text.strip()
    if not source:
        raise ExpressionError("empty expression")
    for word in re.findall(r"\w+", source):
        if not word.isascii() and not plain_name(word) and word.isidentifier():
            plain = unicodedata.normalize("NFKC", word)
            raise ExpressionError(
                f"name '{word[:40]}' is written with compatibility characters and would read "
                f"as '{plain[:40]}'; write it in plain letters"
            )
    try:
        # "^" is power, as in Mathematica and most papers; replacing it in the text (not
        # mapping BitXor) keeps power's precedence above * and /.
        tree = ast.parse(source.replace("^", "**"), mode="eval")
    except SyntaxError as exc:
        raise ExpressionError(f"cannot parse {text!r}: {exc.msg}") from None
    except (RecursionError, MemoryError):
        raise ExpressionError(f"expression too deeply nested: {text[:40]!r}...") from None

    known = {**CONSTANTS, **names}

    def visit(node: ast.AST) -> sp.Expr:
        if isinstance(node, ast.Expression):
            return visit(node.body)
        if isinstance(node, ast.Constant):
            if isinstance(node.value, int | float) and not isinstance(node.value, bool):
                return exact(node.value)
            raise ExpressionError(f"{node.value!r} is not a number in {text!r}")
        if isinstance(node, ast.Name):
            if node.id in known:
                return known[node.id]
            hint = did_you_mean(node.id, list(known))
            raise ExpressionError(f"unknown name '{node.id}' in {text!r}{hint}")
        if isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub | ast.UAdd):
            operand = visit(node.operand)
            return -operand if isinstance(node.op, ast.USub) else operand
        if isinstance(node, ast.BinOp) and type(node.op) in _BINARY:
            left, right = visit(node.left), visit(node.right)
            if isinstance(node.op, ast.Pow) and right.is_number and abs(right) > MAX_EXPONENT:
                raise ExpressionError(f"exponent {right} too large in {text[:80]!r}")
            if isinstance(node.op, ast.Pow) and _too_large(left, right):
                raise ExpressionError(f"{text[:80]!r} is too large a number (beyond 1e308)")
            if isinstance(node.op, ast.Div) and right == 0:
                raise ExpressionError(f"division by zero in {text!r}")
            return _BINARY[type(node.op)](left, right)
        if isinstance(node, ast.Call) and functions:
            if not isinstance(node.func, ast.Name) or node.func.id not in FUNCTIONS:
                name = getattr(node.func, "id", ast.unparse(node.func))
                hint = did_you_mean(str(name), list(FUNCTIONS))
                raise ExpressionError(f"unknown function '{name}' in {text!r}{hint}")
            if node.keywords:
                raise ExpressionError(f"keyword arguments are not allowed in {text!r}")
            return FUNCTIONS[node.func.id](*[visit(arg) for arg in node.args])
        raise ExpressionError(f"'{ast.unparse(node)}' is not allowed in {text!r}")

    try:
        result = visit(tree)
    except RecursionError:
        raise ExpressionError(f"expression too deeply nested: {text[:40]!r}...") from None
    except TypeError as exc:  # wrong number of arguments to a function
        raise ExpressionError(f"bad function call in {text!r}: {exc}") from None
    if result.has(sp.zoo, sp.oo, -sp.oo, sp.nan):
        raise ExpressionError(f"{text[:80]!r} is not finite")
    if result.is_number and not _is_real(result):
        raise ExpressionError(f"{text[:80]!r} is not a real number ({sp.N(result, 6)})")
    return result


def _too_large(base: sp.Expr, exponent: sp.Expr) -> bool:
    if not (base.is_number and exponent.is_number) or base == 0:
        return False
    try:
        return float(abs(exponent) * sp.log(abs(base), 10)) > MAX_MAGNITUDE
    except (TypeError, ValueError):
        return False


def _is_real(value: sp.Expr) -> bool:
    if value.is_real is not None:
        return bool(value.is_real)
    z = complex(sp.N(value, 30))
    return abs(z.imag) <= 1e-25 * max(1.0, abs(z.real))
