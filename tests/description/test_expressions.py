"""The safe expression parser of :mod:`robomodel.description.expressions`.

It reads the values of robot files (``"-pi/2"``, ``"a2 + 0.05"``, ``"m1*i^2/2"``) with
Python's :mod:`ast` parser and translates the tree into sympy, never running code. ``^`` is
power and binds tighter than ``*`` and ``/``; decimals become exact rationals.
"""

from __future__ import annotations

import math
import re
from fractions import Fraction

import pytest
import sympy as sp
from hypothesis import given, settings
from hypothesis import strategies as st

from robomodel.description.expressions import (
    ExpressionError,
    did_you_mean,
    nearest_exact,
    parse_expression,
    plain_name,
)

R = sp.Rational
m1, i, a2 = sp.symbols("m1 i a2", real=True)
NAMES = {"m1": m1, "i": i, "a2": a2}


def parse(text, names=None):
    return parse_expression(text, NAMES if names is None else names)


# --- numbers -----------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("0", 0),
        ("7", 7),
        ("1_000", 1000),
        ("0.1", R(1, 10)),
        ("0.30", R(3, 10)),
        ("2.5", R(5, 2)),
        ("1e-05", R(1, 100000)),
        ("1.5e3", 1500),
        ("  12  ", 12),
    ],
)
def test_number_literals(text, expected):
    value = parse(text)
    assert value == expected
    assert isinstance(value, sp.Rational)  # exact: Integer is a Rational too


@pytest.mark.parametrize(
    ("number", "expected"), [(3, 3), (0.1, R(1, 10)), (0.2, R(1, 5)), (-9.81, R(-981, 100))]
)
def test_plain_python_numbers_are_exact(number, expected):
    value = parse_expression(number, {})
    assert value == expected
    assert not value.has(sp.Float)


def test_decimals_cancel_exactly():
    # 0.1 + 0.2 - 0.3 is 5.55e-17 in floating point; a robot file means exactly zero.
    assert parse("0.1 + 0.2 - 0.3") == 0
    assert parse("0.1") == R(1, 10)
    assert parse("a2 + 0.05") == a2 + R(1, 20)


@pytest.mark.parametrize("value", [True, False, None, [1], {"a": 1}, (1, 2)])
def test_non_numbers_are_rejected(value):
    with pytest.raises(ExpressionError):
        parse_expression(value, {})


# --- names, constants, functions ------------------------------------------------------------


def test_names_map_to_given_symbols():
    assert parse("a2") is a2
    assert parse("m1 * i") == m1 * i


def test_pi_is_always_known():
    assert parse_expression("pi", {}) is sp.pi
    assert parse_expression("-pi/2", {}) == -sp.pi / 2


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("sin(pi/2)", 1),
        ("cos(0)", 1),
        ("tan(pi/4)", 1),
        ("asin(1)", sp.pi / 2),
        ("acos(1)", 0),
        ("atan(1)", sp.pi / 4),
        ("atan2(1, 1)", sp.pi / 4),
        ("sinh(0)", 0),
        ("cosh(0)", 1),
        ("tanh(0)", 0),
        ("exp(0)", 1),
        ("log(1)", 0),
        ("sqrt(4)", 2),
        ("abs(-3)", 3),
        ("sign(-2.5)", -1),
        ("sqrt(a2^2)", sp.Abs(a2)),
        ("cos(a2)^2 + sin(a2)^2", sp.cos(a2) ** 2 + sp.sin(a2) ** 2),
    ],
)
def test_functions(text, expected):
    assert sp.simplify(parse(text) - expected) == 0


def test_functions_can_be_disallowed():
    with pytest.raises(ExpressionError):
        parse_expression("sin(1)", {}, functions=False)


# --- operators and precedence -------------------------------------------------------------


def test_power_binds_tighter_than_mul_and_div():
    # A real bug once: "^" mapped to BitXor kept XOR's low precedence, so m1*i^2/2 was read
    # as (m1*i)^(2/2).
    assert parse("m1*i^2/2") == m1 * i**2 / 2
    assert parse("m1*i**2/2") == m1 * i**2 / 2
    assert parse("m1*0.1^2/2") == m1 / 200
    assert parse("3*2^2/2") == 6
    assert parse("2^3*2") == 16
    assert parse("2/2^2") == R(1, 2)


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("1 + 2*3", 7),
        ("(1 + 2)*3", 9),
        ("2 - 3 - 4", -5),  # left-associative
        ("2/4/2", R(1, 4)),
        ("2^3^2", 512),  # right-associative, as in mathematics: 2^(3^2)
        ("(2^3)^2", 64),
        ("2^-1", R(1, 2)),
        ("2**-2", R(1, 4)),
        ("-2^2", -4),  # minus applies to the power, as in Python and in print
        ("(-2)^2", 4),
        ("4^0.5", 2),
    ],
)
def test_precedence_and_associativity(text, expected):
    assert parse(text) == expected


@pytest.mark.parametrize(
    ("text", "expected"),
    [("-3", -3), ("--3", 3), ("+3", 3), ("-(1 + 2)", -3), ("2 * -3", -6), ("2 - -3", 5)],
)
def test_unary_minus_and_plus(text, expected):
    assert parse(text) == expected


def test_unary_minus_of_names():
    assert parse("-a2") == -a2
    assert parse("-m1*i^2") == -m1 * i**2


# --- rejections ---------------------------------------------------------------------------


@pytest.mark.parametrize(
    "text",
    [
        "a2.real",  # attribute access
        "().__class__",
        "a2.__class__.__bases__",
        "__import__('os')",
        "__import__('os').system('true')",
        "eval('1')",
        "exec('x = 1')",
        "open('/etc/passwd')",
        "lambda: 1",
        "(lambda x: x)(1)",
        "[x for x in (1, 2)]",  # comprehensions
        "{x for x in (1, 2)}",
        "{x: 1 for x in (1, 2)}",
        "sum(x for x in (1, 2))",
        "'abc'",  # strings
        "b'abc'",
        "f'{1}'",
        "sin(x=1)",  # keyword arguments
        "1 if 1 else 2",
        "if",  # keywords
        "import os",
        "True",
        "None",
        "not 1",
        "1 and 2",
        "1 < 2",
        "1 // 2",
        "1 % 2",
        "1 & 2",
        "~1",
        "1j",
        "...",
        "[1, 2]",
        "(1, 2)",
        "a2[0]",
        "(x := 1)",
        "a2 = 1",
        "1 +",
        "(1",
        "",
        "   ",
    ],
)
def test_disallowed_constructs_raise_expression_error(text):
    with pytest.raises(ExpressionError):
        parse(text)


def test_expression_error_is_a_value_error():
    assert issubclass(ExpressionError, ValueError)


def test_rejection_names_the_construct():
    with pytest.raises(ExpressionError, match=r"'a2\.real' is not allowed"):
        parse("a2.real")
    with pytest.raises(ExpressionError, match="unknown function '__import__'"):
        parse("__import__('os')")
    with pytest.raises(ExpressionError, match="not a number"):
        parse("'abc'")
    with pytest.raises(ExpressionError, match="keyword arguments"):
        parse("sin(x=1)")
    with pytest.raises(ExpressionError, match="cannot parse"):
        parse("1 +")


def test_unknown_name_with_hint():
    with pytest.raises(ExpressionError, match=r"unknown name 'm11'.*did you mean 'm1'\?"):
        parse("m11*2")
    with pytest.raises(ExpressionError, match=r"unknown name 'a22'.*did you mean 'a2'\?"):
        parse("a22 + 1")


def test_unknown_name_without_close_match_has_no_hint():
    with pytest.raises(ExpressionError) as err:
        parse("zzzzzz")
    assert "unknown name 'zzzzzz'" in str(err.value)
    assert "did you mean" not in str(err.value)


def test_unknown_function_with_hint():
    with pytest.raises(ExpressionError, match=r"unknown function 'sinn'.*did you mean 'sin'\?"):
        parse("sinn(1)")


def test_bad_function_call():
    with pytest.raises(ExpressionError, match="bad function call"):
        parse("atan2(1)")
    with pytest.raises(ExpressionError, match="bad function call"):
        parse("sqrt()")


def test_did_you_mean():
    assert did_you_mean("mass", ["mas", "com"]) == " (did you mean 'mas'?)"
    assert did_you_mean("xyz", ["mass", "com"]) == ""


@pytest.mark.parametrize(
    "text", ["1/0", "1/0.0", "a2/(2 - 2)", "1/(pi - pi)", "1/sin(pi)", "1/(0.1 + 0.2 - 0.3)"]
)
def test_division_by_zero(text):
    with pytest.raises(ExpressionError, match="division by zero"):
        parse(text)


@pytest.mark.parametrize(
    "text", ["1e999", "-1e999", "1e999 - 1e999", "0^-1", "log(0)", "tan(pi/2)"]
)
def test_non_finite(text):
    with pytest.raises(ExpressionError, match="finite"):
        parse(text)


@pytest.mark.parametrize("number", [math.inf, -math.inf, math.nan])
def test_non_finite_python_numbers(number):
    with pytest.raises(ExpressionError, match="finite"):
        parse_expression(number, {})


@pytest.mark.parametrize("text", ["(" * 300 + "1" + ")" * 300, "sin(" * 300 + "1" + ")" * 300])
def test_deep_nesting_is_an_expression_error(text):
    with pytest.raises(ExpressionError):
        parse(text)


@pytest.mark.parametrize("text", ["1+" * 3000 + "1", "-" * 10000 + "1"])
def test_very_long_expression_is_an_expression_error(text):
    with pytest.raises(ExpressionError):
        parse(text)


# --- property: the same value as Python's own arithmetic ----------------------------------

# An expression is generated with its text, its precedence (5 number, 4 power, 3 unary
# minus, 2 * and /, 1 + and -), its exact value and a bound on the magnitudes involved
# (what the rounding error of a floating-point evaluation scales with).

_ATOM, _POW, _UNARY, _MUL, _ADD = 5, 4, 3, 2, 1

integers = st.integers(0, 30).map(lambda n: (str(n), _ATOM, Fraction(n)))
decimals = st.integers(0, 999).map(
    lambda k: (f"{k // 10}.{k % 10}", _ATOM, Fraction(k, 10))
)  # 0.0 .. 99.9 with one decimal
numbers = st.one_of(integers, decimals).map(lambda t: (*t, abs(t[2])))
nonzero_numbers = numbers.filter(lambda t: t[2] != 0)


def _wrap(node, needs_parens):
    return f"({node[0]})" if needs_parens else node[0]


@st.composite
def expressions(draw, depth=3):
    if depth == 0 or draw(st.integers(0, 3)) == 0:
        return draw(numbers)
    kind = draw(st.sampled_from(["+", "-", "*", "/", "^", "neg"]))
    if kind == "neg":
        a = draw(expressions(depth - 1))
        return (f"-{_wrap(a, a[1] < _UNARY)}", _UNARY, -a[2], a[3])
    if kind == "^":
        base = draw(expressions(depth - 1))
        k = draw(st.integers(0, 3))
        # "^" is right-associative and binds tighter than unary minus on its left.
        return (f"{_wrap(base, base[1] <= _POW)}^{k}", _POW, base[2] ** k, base[3] ** k)
    a = draw(expressions(depth - 1))
    if kind == "/":
        # Divisors are non-zero numbers, possibly negated, so that no cancellation in a
        # divisor can blow up floating-point rounding; division by zero is tested above.
        b = draw(nonzero_numbers)
        if draw(st.booleans()):
            b = (f"-{b[0]}", _UNARY, -b[2], b[3])
        text = f"{_wrap(a, a[1] < _MUL)} / {b[0]}"
        return (text, _MUL, a[2] / b[2], a[3] / abs(b[2]))
    b = draw(expressions(depth - 1))
    prec = _MUL if kind == "*" else _ADD
    # Left-associative: the right operand needs parentheses at equal precedence.
    text = f"{_wrap(a, a[1] < prec)} {kind} {_wrap(b, b[1] <= prec)}"
    if kind == "+":
        value, scale = a[2] + b[2], a[3] + b[3]
    elif kind == "-":
        value, scale = a[2] - b[2], a[3] + b[3]
    else:
        value, scale = a[2] * b[2], a[3] * b[3]
    return (text, prec, value, scale)


def _python_value(text: str) -> float:
    # The generated text holds only digits, dots, spaces, parentheses and + - * / ^; the
    # reference is CPython's own arithmetic on it (which is what the parser must agree with).
    code = compile(text.replace("^", "**"), "<generated>", "eval")
    assert not code.co_names  # no names at all: nothing but number arithmetic
    return float(eval(code, {"__builtins__": {}}))


@settings(max_examples=150, deadline=None)
@given(expressions())
def test_random_arithmetic_matches_python(expr):
    text, _, exact, scale = expr
    value = parse_expression(text, {})
    # Exact: decimals are rationals, so the result is the exact rational value.
    assert value == sp.Rational(exact.numerator, exact.denominator)
    # And the same number as Python computes from the same text, up to float rounding.
    expected = _python_value(text)
    assert abs(float(value) - expected) <= 1e-9 * scale + 1e-12, text


@settings(max_examples=50, deadline=None)
@given(expressions(depth=2), expressions(depth=2))
def test_random_arithmetic_with_a_symbol(e1, e2):
    # x*e1 + e2 with a symbol x: the coefficient and constant come out exactly.
    x = sp.Symbol("x", real=True)
    value = parse_expression(f"x*({e1[0]}) + ({e2[0]})", {"x": x})
    assert sp.expand(value).coeff(x, 1) == sp.Rational(e1[2].numerator, e1[2].denominator)
    assert value.subs(x, 0) == sp.Rational(e2[2].numerator, e2[2].denominator)


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("sqrt(-1)", "is not a real number"),
        ("log(-2)", "is not a real number"),
        ("asin(2)", "is not a real number"),
        ("((10^64)^64)^64", "too large a number"),
        ("(((10^64)^64)^64)^64", "too large a number"),
        ("ｍ1 + 1", "would read as 'm1'"),
    ],
)
def test_values_that_are_no_real_number_or_another_name_are_refused(text, expected):
    with pytest.raises(ExpressionError, match=re.escape(expected)):
        parse_expression(text, {"m1": sp.Symbol("m1")})


def test_large_but_finite_powers_and_plain_unicode_names_are_kept():
    assert parse_expression("(10^60)^5", {}) == sp.Integer(10) ** 300
    alpha = sp.Symbol("α1")
    assert parse_expression("2*α1", {"α1": alpha}) == 2 * alpha
    assert plain_name("α1") and not plain_name("ｍ1")


def test_nearest_exact_takes_the_shortest_decimal_within_rounding():
    assert nearest_exact(0.0625 + 1e-15) == R(1, 16)
    assert nearest_exact(0.4318**2) == R(4661281, 25000000)  # 0.4318² exactly
    assert nearest_exact(-2.5) == R(-5, 2)
    assert nearest_exact(3.0) == 3 and isinstance(nearest_exact(3.0), sp.Integer)
    assert nearest_exact(1 / 3) == R(3333333333, 10**10)  # ten places, within 1e-10
