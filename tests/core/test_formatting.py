"""The one JSON encoder and number formatter: strict JSON whatever the numbers are."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
import sympy as sp
from hypothesis import given
from hypothesis import strategies as st

from robomodel.core.formatting import format_number, json_ready, to_json


def _strict(text: str):
    """Parse as RFC 8259 JSON: NaN, Infinity and -Infinity are refused."""

    def refuse(token):
        raise ValueError(f"not JSON: {token}")

    return json.loads(text, parse_constant=refuse)


def test_numpy_sympy_complex_and_paths_become_plain_data():
    data = {
        1: np.array([[1.5, 2.0], [3.0, 4.0]]),
        "scalars": (np.float32(0.25), np.int64(7), np.bool_(True)),
        "exact": [sp.Integer(3), sp.Rational(1, 4), sp.Float(0.5)],
        "symbolic": sp.Symbol("q1") + 1,
        "z": 1 - 2j,
        "where": Path("results") / "run",
        "none": None,
    }
    assert json_ready(data) == {
        "1": [[1.5, 2.0], [3.0, 4.0]],
        "scalars": [0.25, 7, True],
        "exact": [3, 0.25, 0.5],
        "symbolic": "q1 + 1",
        "z": [1.0, -2.0],
        "where": "results/run",
        "none": None,
    }


def test_non_finite_numbers_are_strings_and_the_text_is_strict_json():
    text = to_json({"a": [math.nan, math.inf, -math.inf], "b": np.array([np.nan])})
    assert text.endswith("\n")
    assert _strict(text) == {"a": ["nan", "inf", "-inf"], "b": ["nan"]}


@given(st.lists(st.floats(allow_nan=True, allow_infinity=True), max_size=20))
def test_any_floats_give_strict_json_that_keeps_every_finite_value(values):
    back = _strict(to_json({"v": np.array(values, dtype=float)}))["v"]
    assert len(back) == len(values)
    for x, y in zip(values, back, strict=True):
        assert y == x if math.isfinite(x) else y == str(x)


@pytest.mark.parametrize(
    ("x", "digits", "text"),
    [
        (0.0, 4, "0"),
        (6000.0, 4, "6000"),
        (0.09999999999999999, 4, "0.1"),
        (123456.0, 4, "1.235e+05"),
        (-1.23456e-7, 4, "-1.235e-07"),
        (3.14159265, 6, "3.14159"),
        (math.nan, 4, "nan"),
        (-math.inf, 6, "-inf"),
    ],
)
def test_format_number(x, digits, text):
    assert format_number(x, digits=digits) == text
