"""Printers: every format renders, and JSON reads back to the same model."""

from __future__ import annotations

import json

import sympy as sp

from robomodel.description.robot_file import load_robot
from robomodel.symbolic.lagrange import SymbolicModel
from robomodel.symbolic.printing import format_expression, render

MODEL = SymbolicModel(load_robot("mp5", symbolic=["a2", "a5"]))


def test_json_round_trip():
    data = json.loads(render(MODEL, "json"))
    names = {str(s): s for s in (*MODEL.q, *MODEL.qd, *MODEL.robot.symbolic_parameters)}
    for j in range(5):
        for k in range(5):
            back = sp.sympify(data["M"][j][k], locals=names)
            assert sp.simplify(back - MODEL.M[j, k]) == 0
    assert sp.simplify(sp.sympify(data["potential_energy"], locals=names) - MODEL.P) == 0
    assert data["joints"][2]["type"] == "prismatic"
    assert {"lhs": "q5", "rhs": "5*Q5*t**2"} in data["reductions"]


def test_mathematica_style_like_the_paper():
    text = format_expression(MODEL.M[0, 1], "mathematica", MODEL)
    assert "Cos[q2 + q4]" in text and "a2*a5" in text
    eq = render(MODEL, "mathematica")
    assert "q1'" in eq and "Sin[q2 + q4]" in eq and " == Q1" in eq


def test_latex_and_text_render_every_section():
    latex = render(MODEL, "latex")
    assert r"\ddot{q_{1}}" in latex and r"\section*{Inertia matrix" in latex
    text = render(MODEL, "text", forces=[6000, 1000, 700, 900, 0.01])
    for heading in (
        "Transition matrices",
        "Kinetic energy",
        "Equations of motion",
        "Exact reductions",
    ):
        assert heading in text
    assert "q3 = 0.095*t**2" in text
