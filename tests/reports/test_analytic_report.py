"""The q(t) formulas of ``robomodel analytic``'s files (report.md, normal_form.md, .tex, .m,
analytic.json): each holds no term below its stated threshold, says rightly how many it left
out, and — parsed back from the file and evaluated — is as far from the integration as the
file says."""

from __future__ import annotations

import csv
import json
import re

import numpy as np
import pytest
import sympy as sp
from sympy.parsing.sympy_parser import (
    implicit_multiplication_application,
    parse_expr,
    standard_transformations,
)

from robomodel.analytic.robot_analysis import analyse
from robomodel.description.robot_file import load_robot
from robomodel.reports.analytic import write_analytic

T = sp.Symbol("t")
NUMBER = r"-?\d+(?:\.\d*)?(?:e[+-]?\d+)?"


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    out = tmp_path_factory.mktemp("analytic") / "pend"
    analysis = analyse(load_robot("pendulum2"), q0=[0.2, 0.1], order=5, t_end=3.0, samples=301)
    write_analytic(analysis, out, formats=("png",))
    return out


@pytest.fixture(scope="module")
def integrated(folder):
    rows = list(csv.DictReader((folder / "comparison.csv").open()))
    col = {k: np.array([float(r[k]) for r in rows]) for k in rows[0]}
    return col


def _from_latex(text: str) -> sp.Expr:
    """The restricted LaTeX sympy prints for a sum of harmonics, as a sympy expression."""
    s = re.sub(r"\s*\\cdot 10\^\{(-?\d+)\}", r"e\1", text)
    s = re.sub(r"\\(cos|sin)\{\\left\((.*?) \\right\)\}", r" \1(\2)", s)
    s = re.sub(r"e\^\{(.*?)\}", r" exp(\1)", s)
    s = re.sub(r"t\^\{(\d+)\}", r"t**\1", s)
    assert "\\" not in s and "{" not in s, s
    tr = standard_transformations + (implicit_multiplication_application,)
    return parse_expr(s, local_dict={"t": T}, transformations=tr)


def _from_mathematica(text: str) -> sp.Expr:
    assert not re.search(r"\de-?\d", text), "Mathematica reads 1e-5 as 1·e − 5"
    s = text.replace("*^", "e").replace("[", "(").replace("]", ")").replace("^", "**")
    s = s.replace("Cos(", "cos(").replace("Sin(", "sin(").replace("Exp(", "exp(")
    return sp.sympify(s, locals={"t": T})


def _error(expr: sp.Expr, col: dict, name: str) -> float:
    value = np.broadcast_to(sp.lambdify(T, expr, "numpy")(col["t"]), col["t"].shape)
    return float(np.max(np.abs(value - col[f"{name}_integrated"])))


def _coefficients(expr: sp.Expr) -> list[float]:
    return [abs(float(a.as_coeff_Mul()[0])) for a in sp.Add.make_args(expr) if a.has(T)]


def test_json_formula_holds_no_term_below_the_threshold_and_counts_the_rest(folder, integrated):
    sol = json.loads((folder / "analytic.json").read_text())["groups"][0]["solution"]
    for name in ("q1", "q2"):
        p = sol["q(t)_printed"][name]
        assert p["formula"] == sol["q(t)"][name] and p["unit"] == "rad"
        # The full list of harmonics: every nonzero part is either printed or left out.
        parts = [abs(c) for h in sol["harmonics"][name] for c in (h["cos"], h["sin"]) if c]
        assert all(h["sigma"] == 0 and h["power"] == 0 for h in sol["harmonics"][name])
        thr = p["relative_threshold"] * max(parts)
        assert p["relative_threshold"] == 1e-6 and p["threshold"] == pytest.approx(thr, rel=1e-12)
        left = [a for a in parts if a < thr]
        assert len(left) > 5  # measured 25 and 23: round-off sine parts and small cosines
        assert (p["terms_printed"], p["terms_dropped"]) == (len(parts) - len(left), len(left))
        assert p["largest_dropped"] == pytest.approx(max(left), rel=1e-12)
        expr = sp.sympify(p["formula"], locals={"t": T})
        coeffs = _coefficients(expr)
        assert len(coeffs) == p["terms_printed"]
        assert min(coeffs) >= thr * (1 - 1e-7)  # 8 digits
        err = _error(expr, integrated, name)
        assert err == pytest.approx(p["max_abs_error_as_printed"], rel=1e-9)
        assert p["span_s"] == [0.0, 3.0]


@pytest.mark.parametrize("page", ["report.md", "normal_form.md"])
def test_markdown_formula_is_as_far_from_the_integration_as_it_says(folder, integrated, page):
    text = (folder / page).read_text()
    sol = json.loads((folder / "analytic.json").read_text())["groups"][0]["solution"]
    stated = re.search(r"of the formulas above as printed \([^)]*\), q1: (\S+) rad, "
                       r"q2: (\S+) rad\.", text)  # fmt: skip
    full = re.search(r"of the full sum \(the table\), q1: (\S+) rad, q2: (\S+) rad;", text)
    assert stated and full, text
    for k, name in enumerate(("q1", "q2"), start=1):
        (latex,) = re.findall(re.escape(f"$$q_{{{k}}}(t) = ") + r"(.*)\$\$", text)
        expr = _from_latex(latex)
        p = sol["q(t)_printed"][name]
        coeffs = _coefficients(expr)
        count = re.search(rf"- {name}: (\d+) terms printed, (\d+) below ({NUMBER}) rad", text)
        assert count, text
        assert (int(count[1]), int(count[2])) == (len(coeffs), p["terms_dropped"])
        assert len(coeffs) == p["terms_printed"]
        assert min(coeffs) >= p["threshold"] * (1 - 5e-6)  # 6 digits
        assert float(count[3]) == pytest.approx(p["threshold"], rel=5e-3)
        # The stated error is this formula's, evaluated as printed, to its 4 stated digits.
        assert _error(expr, integrated, name) == pytest.approx(float(stated[k]), rel=5e-4)
        approx = integrated[f"{name}_approx"] - integrated[f"{name}_integrated"]
        assert np.max(np.abs(approx)) == pytest.approx(float(full[k]), rel=5e-4)
        # Measured at 6 digits: 1.8e-6 and 4.1e-6 rad; the full sum 2.1e-6 and 4.0e-6 rad.
        assert float(stated[k]) < 1e-5


@pytest.mark.parametrize(("name", "parse"), [("normal_form.tex", _from_latex),
                                              ("normal_form.m", _from_mathematica)])  # fmt: skip
def test_tex_and_mathematica_formulas_are_as_far_from_the_integration_as_they_say(
    folder, integrated, name, parse
):
    lines = (folder / name).read_text().splitlines()
    sol = json.loads((folder / "analytic.json").read_text())["groups"][0]["solution"]
    for q in ("q1", "q2"):
        (i,) = [i for i, s in enumerate(lines) if s.startswith((f"{q}(t) = ", f"{q}[t_] := "))]
        rhs = re.sub(r"^\S+ (=|:=) ", "", lines[i]).removesuffix(" \\\\")
        note = lines[i - 1]
        p = sol["q(t)_printed"][q]
        assert f"{p['terms_printed']} terms printed, {p['terms_dropped']} below" in note
        stated = re.search(rf"within ({NUMBER}) rad of the integration over 0\.\.3 s", note)
        assert stated, note
        expr = parse(rhs)
        assert len(_coefficients(expr)) == p["terms_printed"]
        assert min(_coefficients(expr)) >= p["threshold"] * (1 - 1e-7)
        assert _error(expr, integrated, q) == pytest.approx(float(stated[1]), rel=5e-3)
