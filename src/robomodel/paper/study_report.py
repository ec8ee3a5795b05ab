"""The study's ``report.md`` and ``equations.md``: what :func:`~robomodel.paper.study.run_study`
derived, simulated, checked and compared, to read top to bottom."""

from __future__ import annotations

import numpy as np
import sympy as sp

from robomodel.core.formatting import format_number as fmt
from robomodel.symbolic.lagrange import SymbolicModel
from robomodel.symbolic.named_form import named_form
from robomodel.symbolic.printing import format_expression
from robomodel.symbolic.reductions import closed_forms

__all__ = ["equations_markdown", "study_report"]


def _latex_eq(eq: sp.Eq, model: SymbolicModel) -> str:
    lhs = format_expression(eq.lhs, "latex", model)
    return f"{lhs} = {format_expression(eq.rhs, 'latex', model)}"


def equations_markdown(model: SymbolicModel, forms: list[sp.Eq], forces_text) -> str:
    """``equations.md``: the equations of motion, M, g and friction, and the exact
    reductions found with the forces ``forces_text`` (LaTeX in Markdown).

    Parameters
    ----------
    model
        The symbolic model.
    forms
        The exact reductions (closed forms, first integrals) found.
    forces_text
        The generalized forces as written.

    Returns
    -------
    str
        The Markdown text.
    """
    from robomodel.symbolic.printing import reductions_note

    r = model.robot
    n = model.n
    friction = " + F(\\dot q)" if r.has_friction else ""
    lines = [
        f"# Equations of motion of {r.name}",
        "",
        f"Lagrange's equations $M(q)\\ddot q + C(q,\\dot q)\\dot q + g(q){friction} = Q$, "
        "derived by the matrix method ($T_i = \\tfrac12\\operatorname{tr}(\\dot A_{0i} H_i "
        "\\dot A_{0i}^T)$, $P_i = -m_i G^T A_{0i} R_i$"
        + (
            "; $F_i = F_{v,i}\\dot q_i + F_{c,i}\\operatorname{sign}\\dot q_i$, the joints' "
            "friction"
            if r.has_friction
            else ""
        )
        + "). SI units: m, kg, s, rad, N, N·m.",
        "",
    ]
    if model.simplify == "none":
        return "\n".join(lines + _named_markdown(model))
    for i, eq in enumerate(model.equations(), start=1):
        lines += [f"**Equation {i}** (joint {r.joints[i - 1].name}):", "", "$$"]
        lines += [_latex_eq(eq, model), "$$", ""]
    lines += ["## Inertia matrix (non-zero entries of the upper triangle)", ""]
    for j in range(n):
        for k in range(j, n):
            if model.M[j, k] != 0:
                value = format_expression(model.M[j, k], "latex", model)
                lines += [f"$$M_{{{j + 1}{k + 1}}} = {value}$$", ""]
    lines += ["## Gravity forces", ""]
    for i in range(n):
        lines += [f"$$g_{{{i + 1}}} = {format_expression(model.g[i], 'latex', model)}$$", ""]
    if r.has_friction:
        lines += ["## Joint friction (non-zero entries)", ""]
        for i, f in enumerate(model.friction, start=1):
            if f != 0:
                lines += [f"$$F_{{{i}}} = {format_expression(f, 'latex', model)}$$", ""]
    lines += ["## Exact reductions", ""]
    if forms:
        lines += [f"With the forces $Q = ({', '.join(forces_text)})$ from the initial state:", ""]
        for eq in forms:
            lines += [f"$${_latex_eq(eq, model)}$$", ""]
    elif closed_forms(model):  # there are some for constant forces: these vary in time
        lines += [
            "Not sought: the forces vary in time, and the closed forms need constant forces.",
            "",
        ]
    else:
        note = reductions_note(model)
        lines += [note[0].upper() + note[1:] + ".", ""]
    return "\n".join(lines)


def _named_markdown(model: SymbolicModel) -> list[str]:
    """A general arm's equations as its named form: the expanded entries would run to
    thousands of terms (see :mod:`robomodel.symbolic.named_form`)."""
    form = named_form(model)
    lines = [
        f"This robot takes the general form ({model.form_reason}): its entries are given in "
        f"{len(form.definitions)} named intermediate results $x_k$, each in $q$ and the names "
        "before it; C follows from M by the Christoffel symbols. No closed forms are sought.",
        "",
        "## Named intermediate results",
        "",
    ]
    lines += [
        f"$${format_expression(name, 'latex', model)} = "
        f"{format_expression(value, 'latex', model)}$$"
        for name, value in form.definitions
    ]
    lines += ["", "## Inertia matrix, gravity forces and gripper point in those names", ""]
    for label, value in form.outputs:
        size = form.sizes[label]
        lines += [
            f"$${label} = {format_expression(value, 'latex', model)}$$ ({size} operations)",
            "",
        ]
    return lines


def study_report(
    robot, symbolic, traj, spec, forms, checks, comparison, figure_files, folder, seconds
) -> str:
    """``report.md``: the summary, the robot, its equations, the simulation, the figures,
    the comparison with the paper (its own case) and the files written.

    Parameters
    ----------
    robot, symbolic, traj, spec
        The robot, its symbolic model, the simulation and its forces.
    forms, checks
        The exact reductions and their checks along the simulation.
    comparison
        The comparison with the paper (``comparison["paper"]`` for its own case).
    figure_files
        The figures written; the PNGs are linked, relative to ``folder``.
    folder
        The results folder (its files are listed).
    seconds
        How long the study took.

    Returns
    -------
    str
        The Markdown text.
    """
    p = comparison.get("paper")
    lines = _summary_lines(robot, traj, spec, checks, p)
    if (folder / "view.html").is_file():  # the view comes first, the figures stay
        from robomodel.reports.view_page import view_markdown

        lines[4:4] = view_markdown("the simulated motion")
    lines += ["", "## The robot", "", "```", str(robot), "```", ""]
    lines += _equation_lines(symbolic, forms, checks)
    lines += _simulation_lines(robot, traj)
    pngs = [f for f in figure_files if f.suffix == ".png"]
    rel_path = {f.name: f.relative_to(folder).as_posix() for f in pngs}

    def fig(key: str, caption: str) -> list[str]:
        name = f"{key}.png"
        if name not in rel_path:
            return []
        return [f"![{caption}]({rel_path[name]})", "", f"*{caption}*", ""]

    lines += _figure_lines(robot.dof, fig, paper=p is not None)
    if p is not None:
        lines += _paper_section(p, fig)
        if "_analysis" in p:
            from robomodel.reports.analytic import paper_section

            lines += paper_section(p["_analysis"], p["_printed_at"], fig)
    lines += ["## Files", ""]
    for f in sorted(folder.glob("*")):
        if f.is_file() and not f.name.startswith("."):
            lines.append(f"* `{f.name}`")
    if figure_files:
        kinds = " and ".join(sorted({f.suffix[1:].upper() for f in figure_files}))
        lines.append(f"* `figures/` — every figure as {kinds}")
    lines += ["", f"Study time: {seconds:.1f} s.", ""]
    return "\n".join(lines)


def _summary_lines(robot, traj, spec, checks, p: dict | None) -> list[str]:
    """The report's title and summary: the forces, the run, the reductions and, for the
    paper's own case, the verdict on its printed solution and its method."""
    rel = traj.relative_energy_residual
    lines = [
        f"# {robot.name}: the study",
        "",
        f"{robot.description or robot.name}. Generated by robomodel; SI units throughout "
        "(m, kg, s, rad, N, N·m).",
        "",
        "## Summary",
        "",
        f"* Forces $Q = ({', '.join(spec.text)})$, from "
        + (
            "rest at $q = 0$"
            if not (np.any(traj.q[0]) or np.any(traj.qd[0]))
            else "the given state"
        )
        + f", over $0 \\le t \\le {traj.t[-1]:g}$ s.",
        f"* Simulation: {traj.message}. Energy balance "
        f"$\\max|W - \\Delta E| / E_{{scale}} = {rel:.1e}$ "
        f"({traj.stats['steps']} steps, {traj.stats['wall_seconds'] * 1e3:.1f} ms).",
    ]
    if checks:
        worst = max(c["max_abs_error"] for c in checks)
        lines.append(
            f"* {len(checks)} exact reductions hold along the simulation to {worst:.1e} "
            "(integration tolerance)."
        )
    if p is None:
        return lines
    cf = p["closed_forms"]
    lines += [
        f"* The paper's closed forms are **right**: $q_3 = 0.095t^2$ and $q_5 = 0.05t^2$ "
        f"match the simulation to {cf['q3 = 0.095 t^2']:.1e} m and "
        f"{cf['q5 = 0.05 t^2']:.1e} rad.",
        "* The paper's printed $q_1(t), q_2(t), q_4(t)$ are **wrong**: they are not "
        "solutions of the correct equations, nor of the paper's own equations (4) "
        "(details below).",
    ]
    method = p.get("method_of_polynomial_transformations", {})
    coupled = next((v for k, v in method.items() if "," in k), None)
    if coupled is not None:
        lines.append(
            "* The paper's own method (polynomial transformations) **does not apply** to "
            f"its case: {coupled['reason']}. The exact reductions and integration are the "
            "answer (see *The paper's method, applied honestly*)."
        )
    return lines


def _equation_lines(symbolic: SymbolicModel, forms, checks) -> list[str]:
    """The equations of motion and the exact reductions, with their checks."""
    lines = [
        "## Equations of motion",
        "",
        "The full derivation (transition matrices, frames, energies, M, C, g) is in "
        "`model.tex`, `model.m` and `model.json`; the equations are in `equations.md`.",
        "",
    ]
    if symbolic.simplify == "none":  # expanded, a general arm's equations run to megabytes
        lines += [
            f"This robot takes the general form ({symbolic.form_reason}); its equations "
            "are given in named intermediate results in `equations.md`.",
            "",
        ]
    else:
        for i, eq in enumerate(symbolic.equations(), start=1):
            lines += [f"$$({i})\\quad {_latex_eq(eq, symbolic)}$$", ""]
    if forms:
        lines += ["### Exact reductions (closed forms and first integrals)", ""]
        for eq, c in zip(forms, checks or [{}] * len(forms), strict=True):
            err = f" — along the simulation: max error {c['max_abs_error']:.1e}" if c else ""
            lines += [f"* $${_latex_eq(eq, symbolic)}$${err}", ""]
    return lines


def _simulation_lines(robot, traj) -> list[str]:
    """The simulation's settings and counts, the final state and the gripper's position."""
    s = traj.settings
    lines = [
        "## Simulation",
        "",
        "| setting | value |",
        "|---|---|",
        f"| integrator | {s['integrator']} |",
        f"| tolerances | rtol {s['rtol']}, atol {s['atol']} |",
        f"| samples | {traj.t.size} |",
        f"| steps (rejected) | {traj.stats['steps']} ({traj.stats['rejected_steps']}) |",
        f"| right-hand sides | {traj.stats['rhs_evaluations']} |",
        f"| energy residual (max, J) | {np.max(np.abs(traj.energy_residual)):.3e} |",
        f"| energy residual (relative) | {traj.relative_energy_residual:.3e} |",
        "",
        "Final state:",
        "",
        "| joint | q | q' | q'' | Q |",
        "|---|---|---|---|---|",
    ]
    units = traj.units()
    for i, j in enumerate(robot.joints):
        lines.append(
            f"| {j.name} | {fmt(traj.q[-1, i])} {units[f'q{i + 1}']} | "
            f"{fmt(traj.qd[-1, i])} {units[f'qd{i + 1}']} | "
            f"{fmt(traj.qdd[-1, i])} {units[f'qdd{i + 1}']} | "
            f"{fmt(traj.tau[-1, i])} {units[f'Q{i + 1}']} |"
        )
    x, y, z = traj.tool[-1]
    lines += ["", f"Gripper at the end: ({fmt(x)}, {fmt(y)}, {fmt(z)}) m.", ""]
    return lines


# The paper's figure numbers of the study's figures (its own case reproduces them): the
# paper draws one figure per joint and quantity, the study one per quantity (a panel per joint).
_PAPER_FIGURES = {
    "q": "2–6 (q1–q5)",
    "qd": "7 and 9 (qd1, qd2)",
    "qdd": "8 and 10 (qdd1, qdd2)",
    "tool_path": "11–14 (xy, xz, yz, space)",
}
_FIGURES = (
    ("q", "the generalized coordinates q(t), a panel per joint"),
    ("qd", "their velocities qd(t)"),
    ("qdd", "their accelerations qdd(t)"),
    ("tool_path", "the gripper's trajectory in the xy, xz and yz planes and in space"),
)


def _figure_lines(n: int, fig, paper: bool) -> list[str]:
    """The figures of the joints, the gripper's path, the forces and the energy (with the
    paper's figure numbers for its own case)."""
    # only the paper's own case is a reproduction of its figures
    lines = ["## Figures (as the paper's figures 2–14)" if paper else "## Figures", ""]
    for key, what in _FIGURES:
        ref = f" (paper: Figs. {_PAPER_FIGURES[key]})" if paper else ""
        lines += fig(key, f"{what}{ref}")
    lines += fig("forces", "the generalized forces Q(t)")
    lines += fig("energy", "energies, the drives' work and the energy balance")
    return lines


def _paper_section(p: dict, fig) -> list[str]:
    q0 = p["printed_initial_state"]["q"]
    res = p["residual_of_printed_solution"]
    lines = [
        "## Comparison with the paper",
        "",
        "### The closed forms $q_3(t)$ and $q_5(t)$",
        "",
        "Rows 3 and 5 of $M$ are constant and decoupled, so these two equations have exact "
        "solutions; the paper's agree with the simulation to integration tolerance:",
        "",
        "| formula | max deviation from the simulation |",
        "|---|---|",
    ]
    for k, v in p["closed_forms"].items():
        lines.append(f"| ${k.replace('^2', '^2')}$ | {v:.2e} |")
    lines += [
        "",
        "### The printed $q_1(t), q_2(t), q_4(t)$",
        "",
        'The paper prints, from its "method of polynomial transformations", '
        "$q_1(t) = -0.254272\\cos 0.175t + 0.180296\\cos 1.128t + 1.48213\\sin 0.175t "
        "- 0.0133503\\sin 1.128t$ and similar sums for $q_2$ and $q_4$. They fail on every "
        "count:",
        "",
        f"1. **They do not start where the motion starts.** At $t = 0$ they give "
        f"$q_1 = {q0[0]:.4f}$, $q_2 = {q0[1]:.4f}$, $q_4 = {q0[3]:.4f}$ rad, not rest at zero.",
        "2. **They do not satisfy the correct equations.** Along them the drives would have to "
        "produce the forces in the table below (column *Q needed*), not "
        "$Q = (6000, 1000, 700, 900, 0.01)$: the residual is about $-Q$ "
        f"(max $|Q_{{needed}} - Q|$ = {', '.join(map(fmt, res['correct_equations_max_abs']))}).",
        "3. **They do not satisfy the paper's own equations (4) either** (max residual "
        f"{', '.join(fmt(x) for x in res['paper_equations_max_abs'])}). Those equations have "
        "the diagonal of $M$ only and lack one velocity term, because the paper's $T$ lost "
        "every velocity cross term (see `docs/paper-notes.md`).",
        "4. **The motion under these forces is nothing like them.** $Q_1 = 6000$ N·m on an "
        "inertia of about 9 kg·m² spins the column up to thousands of rad/s; the exact "
        "integral $0.45(q_1+q_2) = 50t^2$ alone rules out a bounded oscillation.",
        "",
        "| t (s) | q1 printed | q1 simulated | q2 printed | q2 simulated | q4 printed "
        "| q4 simulated | Q1, Q2, Q4 needed by the printed q(t) |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for row in p["table"]:
        need = row["Q_needed_by_printed_solution"]
        lines.append(
            f"| {row['t']:g} | {fmt(row['q1_printed'])} | {fmt(row['q1_simulated'])} | "
            f"{fmt(row['q2_printed'])} | {fmt(row['q2_simulated'])} | "
            f"{fmt(row['q4_printed'])} | {fmt(row['q4_simulated'])} | "
            f"{fmt(need[0])}, {fmt(need[1])}, {fmt(need[3])} |"
        )
    own = p["paper_equations_vs_printed_max_abs"]
    if own:
        lines += [
            "",
            "Integrating the paper's own equations (4) from rest gives yet another motion; its "
            "largest distance from the printed solution is "
            + ", ".join(f"{k}: {fmt(v)} rad" for k, v in own.items())
            + ".",
        ]
    lines += [
        "",
        "**Verdict.** The paper's kinematics, potential energy, equations 3 and 5 and "
        "the closed forms $q_3$, $q_5$ are right. Its kinetic energy, the coupled "
        "equations 1, 2, 4 and their printed solutions are wrong; the figures here are "
        "the correct motion.",
        "",
    ]
    for j in (1, 2, 4):
        lines += fig(
            f"paper_q{j}",
            f"q{j}(t): the simulation, the paper's printed formula and "
            "the paper's equations (4) integrated",
        )
    return lines
