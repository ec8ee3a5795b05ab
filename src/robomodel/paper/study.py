"""The paper's study, redone: derive, simulate, check, compare, plot and report.

:func:`run_study` is what ``robomodel run`` does. For a robot and constant (or expression)
generalized forces it writes, into one folder:

* ``equations.md`` — the equations of motion and the exact closed forms (LaTeX in Markdown);
  ``model.tex``, ``model.m`` (Mathematica) and ``model.json`` — the whole symbolic model;
* ``trajectory.csv`` (``t, q1..qn, qd1..qdn, qdd1..qddn, Q1..Qn, x, y, z``), ``energy.csv``
  and ``summary.json`` — the simulation;
* ``figures/`` — q_i(t), q̇_i(t), q̈_i(t) for every joint, the gripper's path in the xy, xz and
  yz planes and in 3D (the paper's figures 2–14), the forces and the energy balance, as PNG
  and SVG;
* ``comparison.json`` — the closed forms against the simulation, and for the paper's own case
  (mp5, Q = (6000, 1000, 700, 900, 0.01), from rest) its printed q1(t), q2(t), q4(t) against
  the simulation, against the correct equations and against its own equations (4);
* ``report.md`` and ``report.html`` (plots inline) — all of it, to read top to bottom.

Every file is written atomically. Progress goes to ``log`` (stderr by default).
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import sympy as sp

from robomodel.compiled.model import CompiledModel, compile_model
from robomodel.core.formatting import format_number as fmt
from robomodel.description.robot import Robot
from robomodel.paper import printed as paper
from robomodel.reports.results_folder import ResultsFolder
from robomodel.studies.forces import forces_from
from robomodel.studies.simulation import simulate
from robomodel.studies.trajectory import Trajectory
from robomodel.symbolic.lagrange import SymbolicModel
from robomodel.symbolic.named_form import named_form
from robomodel.symbolic.printing import format_expression, model_to_dict, render
from robomodel.symbolic.reductions import TIME, closed_forms

__all__ = ["StudyResult", "run_study", "DEFAULT_T_END"]

# The paper does not state its time span; its figures are read here as 0 <= t <= 10 s.
DEFAULT_T_END = 10.0
COMPARISON_TIMES = (0.0, 0.5, 1.0, 2.0, 5.0, 10.0)


@dataclass
class StudyResult:
    """What a study wrote and found."""

    folder: Path
    trajectory: Trajectory
    files: list[Path] = field(default_factory=list)
    comparison: dict = field(default_factory=dict)


def _stderr(message: str) -> None:
    print(message, file=sys.stderr, flush=True)


def _latex_eq(eq: sp.Eq, model: SymbolicModel) -> str:
    lhs = format_expression(eq.lhs, "latex", model)
    return f"{lhs} = {format_expression(eq.rhs, 'latex', model)}"


def _equations_markdown(model: SymbolicModel, forms: list[sp.Eq], forces_text) -> str:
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
        + ("; $F_i = F_{v,i}\\dot q_i + F_{c,i}\\operatorname{sign}\\dot q_i$, the joints' "
           "friction" if r.has_friction else "")
        + "). SI units: m, kg, s, rad, N, N·m.",
        "",
    ]  # fmt: skip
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
        lines += ["Not sought: the forces vary in time, and the closed forms need constant "
                  "forces.", ""]  # fmt: skip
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
        lines += [f"$${label} = {format_expression(value, 'latex', model)}$$ ({size} operations)",
                  ""]  # fmt: skip
    return lines


def _check_closed_forms(
    model: SymbolicModel, forms: list[sp.Eq], traj: Trajectory
) -> list[dict[str, Any]]:
    """Each exact reduction evaluated along the simulation: how far it is from holding."""
    out = []
    args = (TIME, model.q, model.qd)
    for eq in forms:
        lhs = sp.lambdify(args, eq.lhs, modules="numpy")
        rhs = sp.lambdify(args, eq.rhs, modules="numpy")
        a = np.broadcast_to(lhs(traj.t, traj.q.T, traj.qd.T), traj.t.shape)
        b = np.broadcast_to(rhs(traj.t, traj.q.T, traj.qd.T), traj.t.shape)
        err = float(np.max(np.abs(a - b)))
        scale = float(max(np.max(np.abs(b)), 1e-300))
        out.append(
            {"formula": f"{eq.lhs} = {eq.rhs}", "max_abs_error": err, "relative": err / scale}
        )
    return out


def _integrate_paper_equations(
    model: CompiledModel, symbolic: SymbolicModel, t: np.ndarray
) -> dict[str, Any]:
    """The paper's own equations (4), integrated from rest: what they would have given."""
    forces = paper.paper_equations_as_forces(model, symbolic)
    traj = simulate(model, forces, (t[0], t[-1]), t_eval=t, limits=False, progress=False)
    return {"success": traj.completed, "q": traj.q if traj.completed else None}


def _paper_comparison(
    model: CompiledModel, symbolic: SymbolicModel, traj: Trajectory
) -> dict[str, Any]:
    t = traj.t
    pq, pqd, pqdd = paper.printed_solution(t)
    q3, q5 = paper.printed_closed_forms(t)
    times = [x for x in COMPARISON_TIMES if x <= t[-1]]
    idx = [int(np.argmin(np.abs(t - x))) for x in times]
    tau = np.array(paper.PAPER_FORCES)
    needed = model.inverse_dynamics(pq, pqd, pqdd)
    needed_printed = paper.paper_equations_forces(model, pq, pqd, pqdd)
    own = _integrate_paper_equations(model, symbolic, t)
    rows = []
    for i in idx:
        row = {"t": float(t[i])}
        for j in (0, 1, 3):
            name = f"q{j + 1}"
            row[f"{name}_printed"] = float(pq[i, j])
            row[f"{name}_simulated"] = float(traj.q[i, j])
            if own["q"] is not None:
                row[f"{name}_paper_equations"] = float(own["q"][i, j])
        row["Q_needed_by_printed_solution"] = needed[i].tolist()
        row["Q_needed_in_paper_equations"] = needed_printed[i].tolist()
        rows.append(row)
    at = {j: float(np.max(np.abs(pq[:, j] - traj.q[:, j]))) for j in (0, 1, 3)}
    return {
        "forces": list(paper.PAPER_FORCES),
        "closed_forms": {
            "q3 = 0.095 t^2": float(np.max(np.abs(traj.q[:, 2] - q3))),
            "q5 = 0.05 t^2": float(np.max(np.abs(traj.q[:, 4] - q5))),
        },
        "printed_initial_state": {"q": pq[0].tolist(), "qd": pqd[0].tolist()},
        "printed_vs_simulated_max_abs": {f"q{j + 1}": v for j, v in at.items()},
        "residual_of_printed_solution": {
            "correct_equations_max_abs": np.max(np.abs(needed - tau), axis=0).tolist(),
            "paper_equations_max_abs": np.max(np.abs(needed_printed - tau), axis=0).tolist(),
        },
        "paper_equations_integrated": own["success"],
        "paper_equations_vs_printed_max_abs": (
            {f"q{j + 1}": float(np.max(np.abs(own["q"][:, j] - pq[:, j]))) for j in (0, 1, 3)}
            if own["q"] is not None
            else None
        ),
        "table": rows,
        "_series": {"printed": pq, "own": own["q"], "q3": q3, "q5": q5},
    }


def _paper_method(robot, symbolic, model, spec, t_end) -> dict[str, Any]:
    """What the method of polynomial transformations gives for the paper's own case."""
    from robomodel.analytic.robot_analysis import analyse

    analysis = analyse(robot, forces=list(spec.value), order=5, t_end=t_end, samples=2001,
                       model=symbolic, compiled=model)  # fmt: skip
    coupled = next(g for g in analysis.groups if len(g.joints) > 1)
    v3 = coupled.comparison.get("valid_until_1e-3", {}).get("t_valid", 0.1)
    t_short = np.linspace(0.0, max(3 * v3, 1e-3), 401)
    short = simulate(model, spec, (0.0, float(t_short[-1])), t_eval=t_short, rtol=1e-12,
                     atol=1e-12, limits=False, progress=False)  # fmt: skip
    printed_short, _, _ = paper.printed_solution(t_short)
    times = np.array([t for t in COMPARISON_TIMES if t <= t_end])
    printed, _, _ = paper.printed_solution(times)
    summary: dict[str, dict] = {}
    for g in analysis.groups:
        full = g.summary()
        entry = {"method_applies": full["method_applies"], "reason": full["reason"]}
        if g.taylor is not None:
            entry["taylor_series"] = full["taylor_series"]
            entry["taylor_valid_until_s"] = {
                tol: g.comparison[f"valid_until_{tol}"]["t_valid"] for tol in ("1e-6", "1e-3")
            }
        summary[", ".join(g.names)] = entry
    return {
        "method_of_polynomial_transformations": summary,
        "_analysis": analysis,
        "_printed_at": {"t": times} | {f"q{j + 1}": printed[:, j] for j in (0, 1, 3)},
        "_method_series": {"t": t_short, "simulated": short.q[:, 0],
                           "taylor": coupled.taylor(t_short)[:, 0] if coupled.taylor else None,
                           "printed": printed_short[:, 0]},
    }  # fmt: skip


def run_study(
    robot: Robot,
    forces: Any = paper.PAPER_FORCES,
    t_end: float = DEFAULT_T_END,
    out: str | Path = "results/mp5-paper",
    *,
    q0: Sequence[float] | None = None,
    qd0: Sequence[float] | None = None,
    samples: int = 2001,
    rtol: float = 1e-10,
    atol: float = 1e-12,
    progress: bool | None = None,
    formats: Sequence[str] = ("png", "svg"),
    log: Callable[[str], None] = _stderr,
) -> StudyResult:
    """Run the whole study of ``robot`` under ``forces`` and write it to ``out``.

    Parameters
    ----------
    robot
        A numeric robot description.
    forces
        As for :func:`robomodel.studies.simulation.simulate` (N·m | N).
    t_end
        Simulated time from rest (or from ``q0``, ``qd0``), s.
    out
        The folder to write: new, empty or an earlier results folder, which it replaces
        as a whole when the study ends (see ``reports.results_folder.ResultsFolder``).
    samples, rtol, atol
        Output samples and integrator tolerances.
    formats
        Picture formats of the figures (PNG is needed for the report).
    log
        Where progress messages go.

    Returns
    -------
    StudyResult
    """
    start = time.perf_counter()
    spec = forces_from(forces, robot)
    with ResultsFolder(out) as results:
        traj, public = _study(results, robot, spec, t_end, q0, qd0, samples, rtol, atol,
                              progress, formats, log, start)  # fmt: skip
    log(f"wrote {len(results.files)} files to {results.path}")
    return StudyResult(results.path, traj, results.files, public)


def _study(results, robot, spec, t_end, q0, qd0, samples, rtol, atol, progress, formats, log,
           start) -> tuple[Trajectory, dict]:  # fmt: skip
    """The study's steps, writing into ``results`` (a folder not yet in its place)."""
    folder = results.path
    write = results.text

    log(f"[1/5] deriving the symbolic model of {robot.name} ({robot.dof} joints)")
    symbolic = SymbolicModel(robot)  # the automatic, bounded choice of form
    mode = symbolic.simplify
    constant = spec.kind == "constant"
    exact = constant and mode == "fourier"
    forms = closed_forms(symbolic, list(spec.value), q0, qd0) if exact else []
    write("equations.md", _equations_markdown(symbolic, forms, spec.text))
    write("model.tex", render(symbolic, "latex", forces=list(spec.value) if constant else None))
    write("model.m", render(symbolic, "mathematica", forces=list(spec.value) if constant else None))
    results.json("model.json", (model_to_dict(symbolic, list(spec.value) if constant else None)))

    log("[2/5] compiling the numeric model")
    model = compile_model(robot, simplify=mode)
    log(f"      {model!r}")

    log(f"[3/5] simulating 0 ≤ t ≤ {t_end:g} s (DOP853, rtol {rtol:g})")
    traj = simulate(model, spec, t_end, q0, qd0, samples=samples, rtol=rtol, atol=atol,
                    progress=progress)  # fmt: skip
    log(f"      {traj.message}; energy balance {traj.relative_energy_residual:.1e} (relative)")
    write("trajectory.csv", traj.csv())
    write("energy.csv", traj.energy_csv())
    results.json("summary.json", traj.summary())
    if traj.status == "interrupted":  # Ctrl-C: keep what is done, draw nothing more
        results.finish(incomplete=traj.message)
        return traj, {}

    log("[4/5] checking the closed forms and comparing with the paper")
    checks = _check_closed_forms(symbolic, forms, traj) if traj.completed else []
    comparison: dict[str, Any] = {"closed_forms_vs_simulation": checks}
    is_paper = paper.is_paper_case(model, spec.value if constant else None, q0, qd0)
    if is_paper:
        comparison["paper"] = _paper_comparison(model, symbolic, traj)
        log("      applying the paper's method (polynomial transformations) to its case")
        comparison["paper"] |= _paper_method(robot, symbolic, model, spec, t_end)
    public = {k: v for k, v in comparison.items() if k != "paper"}
    if is_paper:
        public["paper"] = {k: v for k, v in comparison["paper"].items() if not k.startswith("_")}
    results.json("comparison.json", public)

    log("[5/5] plotting and writing the report")
    figure_files = results.figures(_figures(traj, comparison), formats=formats)
    report = _report(robot, symbolic, traj, spec, forms, checks, comparison, figure_files,
                     folder, time.perf_counter() - start)  # fmt: skip
    results.report(report, title=f"{robot.name}: the study")
    return traj, public


def _figures(traj: Trajectory, comparison: dict) -> dict[str, Any]:
    from robomodel.reports import figures as plots

    overlays: dict[str, list] = {}
    p = comparison.get("paper")
    if p is not None:
        s = p["_series"]
        for j in (0, 1, 3):
            overlays[f"q{j + 1}"] = [("paper, printed q(t)", traj.t, s["printed"][:, j])]
        overlays["q3"] = [("paper: 0.095 t²", traj.t, s["q3"])]
        overlays["q5"] = [("paper: 0.05 t²", traj.t, s["q5"])]
    figs = plots.joint_figures(traj, overlays=overlays or None)
    figs |= plots.tool_figures(traj)
    figs["energy"] = plots.energy_figure(traj)
    figs["forces"] = plots.forces_figure(traj)
    if p is not None:
        s = p["_series"]
        for j in (0, 1, 3):
            curves = [("simulation (correct equations)", traj.q[:, j]),
                      ("paper, printed", s["printed"][:, j])]  # fmt: skip
            if s["own"] is not None:
                curves.append(("paper's equations (4), integrated", s["own"][:, j]))
            figs[f"paper_q{j + 1}"] = plots.comparison_figure(
                traj.t, curves, f"q{j + 1}(t): simulation against the paper", f"q{j + 1} (rad)"
            )
        m = p.get("_method_series")
        if m is not None and m["taylor"] is not None:
            figs["paper_method_taylor"] = plots.comparison_figure(
                m["t"], [("integration", m["simulated"]), ("Taylor series in t", m["taylor"]),
                         ("paper, printed", m["printed"])],
                "q1(t) at the start: the Taylor series and its radius", "q1 (rad)")  # fmt: skip
    return figs


def _report(robot, symbolic, traj, spec, forms, checks, comparison, figure_files, folder,
            seconds) -> str:  # fmt: skip
    rel = traj.relative_energy_residual
    n = robot.dof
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
    p = comparison.get("paper")
    if p is not None:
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
    lines += ["", "## The robot", "", "```", str(robot), "```", ""]
    lines += [
        "## Equations of motion",
        "",
        "The full derivation (transition matrices, frames, energies, M, C, g) is in "
        "`model.tex`, `model.m` and `model.json`; the equations are in `equations.md`.",
        "",
    ]
    if symbolic.simplify == "none":  # expanded, a general arm's equations run to megabytes
        lines += [f"This robot takes the general form ({symbolic.form_reason}); its equations "
                  "are given in named intermediate results in `equations.md`.", ""]  # fmt: skip
    else:
        for i, eq in enumerate(symbolic.equations(), start=1):
            lines += [f"$$({i})\\quad {_latex_eq(eq, symbolic)}$$", ""]
    if forms:
        lines += ["### Exact reductions (closed forms and first integrals)", ""]
        for eq, c in zip(forms, checks or [{}] * len(forms), strict=True):
            err = f" — along the simulation: max error {c['max_abs_error']:.1e}" if c else ""
            lines += [f"* $${_latex_eq(eq, symbolic)}$${err}", ""]
    lines += ["## Simulation", ""]
    s = traj.settings
    lines += [
        "| setting | value |",
        "|---|---|",
        f"| integrator | {s['integrator']} |",
        f"| tolerances | rtol {s['rtol']}, atol {s['atol']} |",
        f"| samples | {traj.t.size} |",
        f"| steps (rejected) | {traj.stats['steps']} ({traj.stats['rejected_steps']}) |",
        f"| right-hand sides | {traj.stats['rhs_evaluations']} |",
        f"| energy residual (max, J) | {np.max(np.abs(traj.energy_residual)):.3e} |",
        f"| energy residual (relative) | {rel:.3e} |",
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
    pngs = [f for f in figure_files if f.suffix == ".png"]
    rel_path = {f.name: f.relative_to(folder).as_posix() for f in pngs}

    def fig(key: str, caption: str) -> list[str]:
        name = f"{key}.png"
        if name not in rel_path:
            return []
        return [f"![{caption}]({rel_path[name]})", "", f"*{caption}*", ""]

    # only the paper's own case is a reproduction of its figures
    lines += ["## Figures (as the paper's figures 2–14)" if p is not None else "## Figures", ""]
    paper_no = {f"q{i}": i + 1 for i in range(1, 6)} | {"qd1": 7, "qdd1": 8, "qd2": 9, "qdd2": 10}
    paper_no |= {"xy": 11, "xz": 12, "yz": 13, "3d": 14}
    for i in range(1, n + 1):
        for kind, what in (("q", "generalized coordinate"), ("qd", "velocity"),
                           ("qdd", "acceleration")):  # fmt: skip
            key = f"{kind}{i}"
            ref = f" (paper: Fig. {paper_no[key]})" if key in paper_no and p is not None else ""
            lines += fig(key, f"{key}(t), the {what} of joint {i}{ref}")
    for key, what in (("xy", "xy plane"), ("xz", "xz plane"), ("yz", "yz plane"), ("3d", "space")):
        ref = f" (paper: Fig. {paper_no[key]})" if p is not None else ""
        lines += fig(key, f"the gripper's trajectory in the {what}{ref}")
    lines += fig("forces", "the generalized forces Q(t)")
    lines += fig("energy", "energies, the drives' work and the energy balance")
    if p is not None:
        lines += _paper_section(p, fig)
        if "_analysis" in p:
            from robomodel.reports.analytic import paper_section

            lines += paper_section(p["_analysis"], p["_printed_at"], fig)
    lines += ["## Files", ""]
    for f in sorted(folder.glob("*")):
        if f.is_file() and not f.name.startswith("."):
            lines.append(f"* `{f.name}`")
    lines += ["* `figures/` — every figure as PNG and SVG", "",
              f"Study time: {seconds:.1f} s.", ""]  # fmt: skip
    return "\n".join(lines)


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
    lines += ["", "**Verdict.** The paper's kinematics, potential energy, equations 3 and 5 and "
              "the closed forms $q_3$, $q_5$ are right. Its kinetic energy, the coupled "
              "equations 1, 2, 4 and their printed solutions are wrong; the figures here are "
              "the correct motion.", ""]  # fmt: skip
    for j in (1, 2, 4):
        lines += fig(f"paper_q{j}", f"q{j}(t): the simulation, the paper's printed formula and "
                     "the paper's equations (4) integrated")  # fmt: skip
    return lines
