"""Files of an analysis by the method of polynomial transformations (``robomodel analytic``).

:func:`write_analytic` writes, into one folder:

* ``analytic.json`` — per group of joints: does the method apply and why, the spectrum,
  the smallest divisors, the normal form, the frequencies and their amplitude dependence,
  q(t) as a sum of harmonics (or the Taylor series in t and its radius), and the comparison
  with integration;
* ``normal_form.md``, ``normal_form.tex``, ``normal_form.m`` — the normal forms, their
  amplitude–phase equations and the q(t) formulas as text, LaTeX and Mathematica;
* ``comparison.csv`` — ``t`` and, per state, the approximation and the integrated value;
* ``figures/`` — per group of joints: ``analytic_GROUP`` (approximation against
  integration, a panel per joint), ``analytic_error_GROUP`` (its error) and
  ``backbone_GROUP`` (the amplitude–frequency curves), GROUP the joints' names joined by
  ``_`` (``q1_q2``); PNG, and SVG when asked;
* ``report.md`` and ``report.html``.

:func:`paper_section` is the part of the ``robomodel run`` report on the paper's method.
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import sympy as sp
from sympy.printing.mathematica import mathematica_code

from robomodel.analytic.robot_analysis import GroupAnalysis, RobotAnalysis
from robomodel.analytic.solution import FORMULA_THRESHOLD, Formula
from robomodel.core.formatting import format_number
from robomodel.reports.results_folder import ResultsFolder

__all__ = ["write_analytic", "paper_section", "group_markdown"]


# Significant digits of the q(t) formulas in the report and normal_form.md, and in the
# files meant to be computed with (normal_form.tex, normal_form.m, analytic.json).
REPORT_DIGITS = 6
FILE_DIGITS = 8


def _fmt(x: float) -> str:
    return format_number(x, digits=6)


def _g(x: float) -> str:
    return f"{x:.3g}"


@dataclass(frozen=True)
class _Printed:
    """One joint's printed q(t) and how far it is, as printed, from the integration."""

    name: str
    unit: str  # rad | m
    formula: Formula
    error: float  # max |formula as printed − integration| over the trajectory, unit

    def dropped_text(self, relative: str) -> str:
        """What the formula leaves out, ``relative`` naming the threshold's fraction."""
        f = self.formula
        below = f"below {_g(f.threshold)} {self.unit} ({relative} of the largest)"
        out = f"{self.name}: {f.printed} term{'s' * (f.printed != 1)} printed"
        if not f.dropped:
            return f"{out}, none {below}"
        return (
            f"{out}, {f.dropped} {below} left out; the largest of them "
            f"{_g(f.largest_dropped)} {self.unit}, together at most "
            f"{_g(f.dropped_sum)} {self.unit}"
        )


def _printed(analysis: RobotAnalysis, g: GroupAnalysis, digits: int) -> list[_Printed]:
    """The q(t) formulas of ``g`` as printed with ``digits``, each evaluated as printed
    against the integration over the trajectory's times."""
    if g.solution is None:
        return []
    traj = analysis.trajectory
    out = []
    for i, (j, name) in enumerate(zip(g.joints, g.names, strict=True)):
        f = g.solution.formula(i, digits=digits)
        with np.errstate(over="ignore", invalid="ignore"):
            err = float(np.max(np.abs(f(traj.t) - traj.q[:, j]), initial=0.0))
        out.append(_Printed(name, analysis.robot.joints[j].unit, f, err))
    return out


def _relative(x: float) -> str:
    """``1e-06`` as ``10⁻⁶`` (a power of ten), anything else as ``%g``."""
    k = round(math.log10(x)) if x > 0 else 0
    if x > 0 and math.isclose(x, 10.0**k, rel_tol=1e-12):
        sup = str.maketrans("-0123456789", "⁻⁰¹²³⁴⁵⁶⁷⁸⁹")
        return "10" + str(k).translate(sup)
    return f"{x:g}"


def _display_names(expr: sp.Expr, fmt: str) -> sp.Expr:
    swap = {}
    for s in expr.free_symbols:
        name = s.name
        if name.startswith("zb"):
            k = name[2:]
            swap[s] = sp.Symbol(rf"\bar{{z}}_{{{k}}}" if fmt == "latex" else f"Conjugate[z{k}]")
        elif name.startswith("z") and name[1:].isdigit() and fmt == "latex":
            swap[s] = sp.Symbol(f"z_{{{name[1:]}}}")
    return expr.xreplace(swap)


_MATHEMATICA_EXP = re.compile(r"(?<![\w.])(\d+(?:\.\d*)?)e([+-]?\d+)(?![\w.])")


def _render(expr: sp.Expr, fmt: str) -> str:
    expr = _display_names(expr, fmt)
    if fmt == "latex":
        return sp.latex(expr)
    if fmt == "mathematica":
        # sympy writes 1.5e-7, which Mathematica reads as 1.5 e − 7 (e a symbol): 1.5*^-7.
        return _MATHEMATICA_EXP.sub(lambda m: f"{m[1]}*^{m[2].lstrip('+')}", mathematica_code(expr))
    return sp.sstr(expr)


def _eigen_rows(nf) -> list[str]:
    rows = [
        "| eigenvalue | decay rate σ (1/s) | frequency ω (rad/s) | period (s) |",
        "|---|---|---|---|",
    ]
    for v in nf.eigenvalues:
        w = abs(v.imag)
        period = f"{2 * math.pi / w:.6g}" if w > 1e-12 else "—"
        rows.append(
            f"| {v.real:.6g} {'+' if v.imag >= 0 else '−'} {w:.6g}i | {v.real:.6g} | "
            f"{w:.6g} | {period} |"
        )
    return rows


def group_markdown(
    g: GroupAnalysis,
    fig: Callable[[str, str], list[str]] | None = None,
    level: int = 2,
    transformation: bool = False,
    analysis: RobotAnalysis | None = None,
) -> list[str]:
    """The report section of one group of joints (Markdown lines); with
    ``transformation``, also the near-identity change of variables x(z).

    With the ``analysis`` the group belongs to, the q(t) formulas say, in the joints' units,
    what they leave out and how far they are, as printed, from the integration."""
    h = "#" * level
    names = ", ".join(g.names)
    lines = [f"{h} Joints {names}", ""]
    if g.applicable:
        lines += ["**The method applies.**", ""]
    else:
        lines += [f"**The method does not apply here:** {g.reason}.", ""]
    if g.normal_form is not None:
        lines += _normal_form_lines(g.normal_form, transformation)
    printed = _printed(analysis, g, REPORT_DIGITS) if analysis is not None else []
    if g.solution is not None:
        lines += _solution_lines(g, printed)
    if g.backbone:
        lines += _backbone_lines(g)
    if g.taylor is not None:
        lines += _taylor_lines(g)
    if g.comparison:
        lines += _comparison_lines(g, printed, analysis)
    if fig is not None:
        group = "_".join(g.names)
        names = ", ".join(g.names)
        lines += fig(f"analytic_{group}", f"{names}: approximation against integration")
        lines += fig(f"analytic_error_{group}", f"{names}: |approximation − integration|")
        if g.backbone:
            lines += fig(f"backbone_{group}", "amplitude–frequency relation")
    return lines


def _normal_form_lines(nf, transformation: bool) -> list[str]:
    """The normal form's part of a group's section: equilibrium, eigenvalues, notes,
    divisors, the field (and with ``transformation`` x(z)) and the amplitude–phase form."""
    lines: list[str] = []
    eq = ", ".join(f"{s} = {_fmt(v)}" for s, v in zip(nf.system.names, nf.equilibrium, strict=True))
    lines += [f"Equilibrium: {eq}. Eigenvalues of the linear part:", ""]
    lines += _eigen_rows(nf) + [""]
    for note in nf.notes:
        lines += [f"*Note:* {note}.", ""]
    if nf.small_divisors:
        d = nf.small_divisors[0]
        lines += [
            f"Smallest divisor divided by: |⟨m, λ⟩ − λ_j| = {d['divisor']:.3g} "
            f"(component {d['component'] + 1}, monomial {d['monomial']}, degree "
            f"{d['degree']}).",
            "",
        ]
    if nf.near_resonances:
        lines += [
            f"{len(nf.near_resonances)} near-resonant terms were kept in the normal "
            "form rather than divided by (see `analytic.json`).",
            "",
        ]
    ex = nf.expressions(digits=6)
    lines += [
        f"Normal form to degree {nf.order} (complex eigen-coordinates; `zbk` is the "
        "conjugate of `zk`):",
        "",
        "```text",
    ]
    for z, f in zip(ex["coordinates"], ex["field"], strict=True):
        lines.append(f"d{z}/dt = {sp.sstr(f)}")
    lines += ["```", ""]
    if transformation:
        lines += ["The polynomial transformation x = x* + V ψ(z):", "", "```text"]
        for name, e in zip(nf.system.names, ex["transformation"], strict=True):
            lines.append(f"{name} = {sp.sstr(e)}")
        lines += ["```", ""]
    polar = nf.polar_form(digits=6)
    if polar:
        lines += [
            "Amplitude–phase form ($z_k = r_k e^{i\\theta_k}$; the amplitude–frequency relations):",
            "",
        ]
        for p in polar:
            k = p["mode"][1:]
            lines.append(
                f"$$\\dot r_{{{k}}} = {sp.latex(p['amplitude_expr'])}, \\qquad "
                f"\\dot\\theta_{{{k}}} = {sp.latex(p['phase_expr'])}$$"
            )
        lines.append("")
    return lines


def _solution_lines(g: GroupAnalysis, printed: list[_Printed]) -> list[str]:
    """The q(t) formulas of a group's closed-form solution, with what each leaves out."""
    sol = g.solution
    lines = [
        "q(t) as a finite sum of harmonics, frequencies "
        + ", ".join(f"{w:.6g}" for w in sol.frequencies)
        + f" rad/s. Each formula leaves out its terms whose amplitude is below "
        f"{_relative(FORMULA_THRESHOLD)} of its largest term (a harmonic's cosine and sine "
        f"parts are two terms) and rounds its numbers to {REPORT_DIGITS} significant "
        "digits; the full sum, every term at full precision (in `analytic.json`), is what "
        "the table, the figures and `comparison.csv` evaluate:",
        "",
    ]
    k = len(g.joints)
    for i in range(k):
        e = sol.formula(i, digits=REPORT_DIGITS).expr
        lines.append(f"$${_render(sp.Symbol(g.names[i]), 'latex')}(t) = {sp.latex(e)}$$")
    lines.append("")
    if printed:
        rel = _relative(FORMULA_THRESHOLD)
        lines += [f"- {p.dropped_text(rel)}." for p in printed] + [""]
    return lines


def _backbone_lines(g: GroupAnalysis) -> list[str]:
    """The backbone table of a group: amplitude against frequency for each mode."""
    lines = [
        "Amplitude–frequency relation (backbone) of each mode, from the normal form:",
        "",
        "| mode | I = abs(z)² | frequency (rad/s) | amplitudes "
        + ", ".join(g.names)
        + " | truncation ratio |",
        "|---|---|---|---|---|",
    ]
    k = len(g.joints)
    for row in g.backbone:
        amps = ", ".join(_fmt(a) for a in row["amplitude"][:k])
        lines.append(
            f"| z{row['mode'] + 1} | {row['invariant']:.4g} | "
            f"{row['frequency']:.8g} | {amps} | {row['truncation_ratio']:.1e} |"
        )
    lines.append("")
    return lines


def _taylor_lines(g: GroupAnalysis) -> list[str]:
    """The Taylor series' radius and how long it stays near the integration."""
    rad = g.taylor.radius()
    c = g.comparison
    lines = [
        f"Taylor series in t to degree {g.taylor.degree} (computed recursively from "
        f"the equations): estimated radius of convergence {_fmt(rad['overall'])} s."
    ]
    for tol in ("1e-6", "1e-3"):
        v = c.get(f"valid_until_{tol}")
        if v:
            span = " (the whole span)" if v["whole_span"] else ""
            lines.append(
                f"Against integration it stays within {tol} (relative) up to "
                f"t = {_fmt(v['t_valid'])} s{span}."
            )
    lines.append("")
    return lines


def _comparison_lines(
    g: GroupAnalysis, printed: list[_Printed], analysis: RobotAnalysis | None
) -> list[str]:
    """The table of the approximation against the integration, and the largest deviation
    of the full sum and of the printed formulas."""
    c = g.comparison
    lines: list[str] = []
    k = len(g.joints)
    what = "analytic" if g.solution is not None else "Taylor series"
    head = " | ".join(f"{s} {what} | {s} integrated" for s in g.names)
    lines += [f"| t (s) | {head} |", "|---|" + "---|---|" * k]
    for row in c["table"]:
        cells = " | ".join(
            f"{_fmt(a)} | {_fmt(b)}"
            for a, b in zip(row["approximation"][:k], row["integration"][:k], strict=True)
        )
        lines.append(f"| {row['t']:g} | {cells} |")
    units = [p.unit for p in printed] or [""] * k
    full = ", ".join(
        f"{s}: {_fmt(e)}{' ' * bool(u)}{u}"
        for s, e, u in zip(c["states"][:k], c["max_abs_error"][:k], units, strict=True)
    )
    if printed:
        span = f"0..{analysis.trajectory.t[-1]:g} s"
        lines += [
            "",
            f"Largest deviation from the integration over {span}: of the full "
            f"sum (the table), {full}; of the formulas above as printed (small terms "
            f"left out, {REPORT_DIGITS} digits), "
            + ", ".join(f"{p.name}: {_fmt(p.error)} {p.unit}" for p in printed)
            + ".",
            "",
        ]
    else:
        lines += [
            "",
            f"Largest deviation from the integration over the whole span: {full}.",
            "",
        ]
    return lines


def _figures(analysis: RobotAnalysis) -> dict[str, Any]:
    from robomodel.reports import figures as plots

    traj = analysis.trajectory
    t = traj.t
    figs: dict[str, Any] = {}
    for g in analysis.groups:
        approx = g.approximation(t)
        if approx is None:
            continue
        what = (
            "normal form" if g.solution is not None else f"Taylor series (degree {g.taylor.degree})"
        )
        group = "_".join(g.names)
        values, errors = [], []
        for a, (j, name) in enumerate(zip(g.joints, g.names, strict=True)):
            unit = analysis.robot.joints[j].unit
            ref = traj.q[:, j]
            values.append((f"{name} ({unit})", [("integration", ref), (what, approx[:, a])]))
            errors.append((f"{name}: |error| ({unit})", [(what, approx[:, a] - ref)]))
        names = ", ".join(g.names)
        figs[f"analytic_{group}"] = plots.comparison_panels(
            t, values, f"{names}(t): {what} against integration"
        )
        figs[f"analytic_error_{group}"] = plots.comparison_panels(
            t, errors, f"{names}: deviation from integration", log=True
        )
        if g.backbone:
            curves = []
            for mode in sorted({r["mode"] for r in g.backbone}):
                rows = [r for r in g.backbone if r["mode"] == mode]
                amp = np.array([r["amplitude"][: len(g.joints)] for r in rows])
                k = int(np.argmax(amp[-1]))
                curves.append(
                    (
                        f"mode z{mode + 1} ({g.names[k]})",
                        amp[:, k],
                        np.array([r["frequency"] for r in rows]),
                    )
                )
            figs[f"backbone_{group}"] = plots.backbone_figure(
                curves, g.linear_frequencies, "amplitude of the dominant joint (rad | m)"
            )
    return figs


def _csv(analysis: RobotAnalysis) -> str:
    t = analysis.trajectory.t
    cols = [t]
    header = ["t"]
    ref = np.concatenate([analysis.trajectory.q, analysis.trajectory.qd], axis=1)
    n = analysis.robot.dof
    for g in analysis.groups:
        approx = g.approximation(t)
        if approx is None:
            continue
        idx = list(g.joints) + [n + j for j in g.joints]
        names = list(g.names) + [str(analysis.robot.qd[j]) for j in g.joints]
        for a, name in enumerate(names):
            header += [f"{name}_approx", f"{name}_integrated"]
            cols += [approx[:, a], ref[:, idx[a]]]
    data = np.column_stack(cols)
    lines = [",".join(header)]
    lines += [",".join(f"{v:.17g}" for v in row) for row in data]
    return "\n".join(lines) + "\n"


def _tex(analysis: RobotAnalysis, fmt: str) -> str:
    out = []
    comment = "%" if fmt == "latex" else "(*"
    end = "" if fmt == "latex" else " *)"
    for g in analysis.groups:
        out.append(
            f"{comment} joints {', '.join(g.names)}: "
            f"{'the method applies' if g.applicable else 'not applicable: ' + g.reason}"
            f"{end}"
        )
        nf = g.normal_form
        if nf is not None:
            ex = nf.expressions(digits=8)
            for z, f in zip(ex["coordinates"], ex["field"], strict=True):
                lhs = _render(z, fmt)
                rhs = _render(f, fmt)
                out.append(
                    f"\\dot{{{lhs}}} = {rhs} \\\\" if fmt == "latex" else f"D[{lhs}, t] == {rhs}"
                )
        for p in _printed(analysis, g, FILE_DIGITS):
            span = f"0..{analysis.trajectory.t[-1]:g} s"
            out.append(
                f"{comment} {p.dropped_text(f'{FORMULA_THRESHOLD:g}')}; as printed it "
                f"is within {_g(p.error)} {p.unit} of the integration over {span}{end}"
            )
            rhs = _render(p.formula.expr, fmt)
            out.append(f"{p.name}(t) = {rhs} \\\\" if fmt == "latex" else f"{p.name}[t_] := {rhs}")
        out.append("")
    return "\n".join(out)


def write_analytic(
    analysis: RobotAnalysis,
    out: str | Path,
    *,
    formats: Sequence[str] = ("png",),
    log: Callable[[str], None] | None = None,
) -> list[Path]:
    """Write the files of ``analysis`` to ``out`` (created); returns the paths written.

    ``formats``: of the figures, PNG by default, ``("png", "svg")`` adds SVG; empty: none are
    drawn and the report shows none."""
    with ResultsFolder(out) as folder:
        folder.json("analytic.json", _summary(analysis))
        folder.text("normal_form.tex", _tex(analysis, "latex"))
        folder.text("normal_form.m", _tex(analysis, "mathematica"))
        folder.text("comparison.csv", _csv(analysis))
        if log and formats:
            log("drawing the figures")
        figs = _figures(analysis) if formats else {}
        folder.figures(figs, formats=formats)
        folder.text(
            "normal_form.md",
            "\n".join(
                line
                for g in analysis.groups
                for line in group_markdown(g, transformation=True, analysis=analysis)
            )
            + "\n",
        )
        folder.report(
            _markdown(analysis, set(figs)),
            title=f"{analysis.robot.name}: polynomial transformations",
        )
    return folder.files


def _markdown(analysis: RobotAnalysis, figures: set[str]) -> str:
    def fig(key: str, caption: str) -> list[str]:
        if key not in figures:
            return []
        return [f"![{caption}](figures/{key}.png)", ""]

    r = analysis.robot
    lines = [f"# {r.name}: the method of polynomial transformations", ""]
    ctl = analysis.controller
    if ctl:
        lines.append(
            f"PD position control, Kp = {ctl['kp']}, Kd = {ctl['kd']}, set point "
            f"{ctl['reference']}"
            + (" with gravity compensation" if ctl["gravity_compensation"] else "")
            + "."
        )
    lines += [
        f"Generalized forces (N·m | N): {', '.join(sp.sstr(f) for f in analysis.forces)}.",
        f"Initial state: q0 = {analysis.q0.tolist()}, q̇0 = {analysis.qd0.tolist()}; "
        f"truncation degree N = {analysis.order}; integration over "
        f"0..{analysis.trajectory.t[-1]:g} s (DOP853, rtol 1e-12) for comparison.",
        "",
        "The method (a Poincaré–Dulac normal form) needs an equilibrium to expand about "
        "and a linear part with oscillating or decaying modes; it is applied to each "
        "group of joints whose equations involve each other.",
        "",
    ]
    if analysis.reductions:
        lines += [
            "## Exact reductions",
            "",
            "These hold exactly (closed forms and first integrals of the model, no approximation):",
            "",
        ]
        lines += [f"- `{e}`" for e in analysis.reductions] + [""]
    for g in analysis.groups:
        lines += group_markdown(g, fig, analysis=analysis)
    return "\n".join(lines) + "\n"


def _summary(analysis: RobotAnalysis) -> dict[str, Any]:
    """``analysis.summary()`` with each solution's q(t) as :data:`FILE_DIGITS`-digit formulas
    that say what they leave out and how far they are, as printed, from the integration,
    and with every harmonic of every joint (the formulas' full sum)."""
    data = analysis.summary()
    for g, gs in zip(analysis.groups, data["groups"], strict=True):
        if g.solution is None:
            continue
        block = gs["solution"]
        printed = _printed(analysis, g, FILE_DIGITS)
        block["q(t)"] = {p.name: p.formula.text for p in printed}
        block["q(t)_printed"] = {
            p.name: p.formula.summary()
            | {
                "unit": p.unit,
                "max_abs_error_as_printed": p.error,
                "span_s": [0.0, float(analysis.trajectory.t[-1])],
            }
            for p in printed
        }
        block["harmonics"] = {name: g.solution.harmonics(i) for i, name in enumerate(g.names)}
    return data


def paper_section(
    analysis: RobotAnalysis, printed: dict[str, np.ndarray], fig: Callable[[str, str], list[str]]
) -> list[str]:
    """The ``robomodel run`` report section: the paper's printed q1, q2, q4 against what
    its own method gives and against integration.

    Parameters
    ----------
    analysis : the analysis of the paper's case (constant forces from rest)
    printed : ``{"t": (m,), "q1": (m,), "q2": (m,), "q4": (m,)}``, the printed formulas at
        the analysis's comparison times
    """
    coupled = next(g for g in analysis.groups if len(g.joints) > 1)
    lines = [
        "## The paper's method, applied honestly",
        "",
        'The paper obtains $q_1, q_2, q_4$ by "the method of polynomial transformations" '
        "(a Poincaré–Dulac normal form). `robomodel` implements that method "
        "(`robomodel analytic`, `docs/analytic.md`) and applies it to the paper's own "
        "case:",
        "",
        f"- **Joints {', '.join(coupled.names)}: the method does not apply.** "
        f"{coupled.reason[0].upper() + coupled.reason[1:]}. A normal form is an "
        "expansion about an equilibrium; with constant drive forces on joints that no "
        "position-dependent force opposes, the state never comes to rest, so there is "
        "no point to expand about and no harmonics with constant frequencies can "
        "describe the motion. A sum of cosines and sines like the printed one is not "
        "what the method gives here — it gives nothing.",
    ]
    for g in analysis.groups:
        if g is coupled:
            continue
        lines.append(f"- Joint {', '.join(g.names)}: {g.reason}; its exact closed form is below.")
    if analysis.reductions:
        lines += [
            "",
            "What does exist exactly: " + "; ".join(f"`{e}`" for e in analysis.reductions) + ".",
        ]
    ts = coupled.taylor
    c = coupled.comparison
    if ts is not None:
        v6, v3 = c.get("valid_until_1e-6", {}), c.get("valid_until_1e-3", {})
        lines += [
            "",
            "The honest polynomial alternative is the Taylor series of the solution in "
            f"t, computed recursively from the equations (degree {ts.degree}). Its radius "
            f"of convergence is about {_fmt(ts.radius()['overall'])} s (root test); "
            f"against integration it stays within 10⁻⁶ up to t = "
            f"{_fmt(v6.get('t_valid', float('nan')))} s and within 10⁻³ up to "
            f"{_fmt(v3.get('t_valid', float('nan')))} s — it describes the start of the "
            "motion and nothing more. Beyond that only integration gives the answer.",
            "",
        ]
    k = len(coupled.joints)
    t = analysis.trajectory.t
    approx = coupled.approximation(t)
    head = " | ".join(f"{s} printed | {s} Taylor | {s} integrated" for s in coupled.names)
    lines += [f"| t (s) | {head} |", "|---|" + "---|---|---|" * k]
    for a, tc in enumerate(printed["t"]):
        i = int(np.argmin(np.abs(t - tc)))
        cells = []
        for b, (j, name) in enumerate(zip(coupled.joints, coupled.names, strict=True)):
            tay = approx[i, b] if approx is not None else float("nan")
            cells.append(
                f"{_fmt(float(printed[name][a]))} | {_fmt(float(tay))} | "
                f"{_fmt(float(analysis.trajectory.q[i, j]))}"
            )
        lines.append(f"| {tc:g} | " + " | ".join(cells) + " |")
    lines += [
        "",
        "Columns in rad. The printed formulas are neither the method's result (it has "
        "none here) nor the motion.",
        "",
    ]
    lines += fig(
        "paper_method_taylor",
        "q1(t): integration, the Taylor series in t (inside "
        "its radius of validity) and the paper's printed formula",
    )
    return lines
