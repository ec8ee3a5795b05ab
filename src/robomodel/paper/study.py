"""The paper's study, redone: derive, simulate, check, compare, plot and report.

:func:`run_study` is what ``robomodel run`` does. For a robot and constant (or expression)
generalized forces it writes, into one folder:

* ``equations.md`` — the equations of motion and the exact closed forms (LaTeX in Markdown);
  ``model.tex``, ``model.m`` (Mathematica) and ``model.json`` — the whole symbolic model;
* ``trajectory.csv`` (``t, q1..qn, qd1..qdn, qdd1..qddn, Q1..Qn, x, y, z``), ``energy.csv``
  and ``summary.json`` — the simulation;
* ``figures/`` — q_i(t), q̇_i(t), q̈_i(t) for every joint, the gripper's path in the xy, xz and
  yz planes and in 3D (the paper's figures 2–14), the forces and the energy balance, as PNG
  (SVG beside them on request);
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
from robomodel.description.robot import Robot
from robomodel.paper import printed as paper
from robomodel.paper.derivations import derived_model
from robomodel.paper.study_report import equations_markdown, study_report
from robomodel.reports.results_folder import ResultsFolder
from robomodel.studies.forces import forces_from
from robomodel.studies.simulation import simulate
from robomodel.studies.trajectory import Trajectory
from robomodel.symbolic.lagrange import SymbolicModel
from robomodel.symbolic.printing import model_to_dict, render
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


def _check_closed_forms(
    model: SymbolicModel, forms: list[sp.Eq], traj: Trajectory
) -> list[dict[str, Any]]:
    """Each exact reduction evaluated along the simulation: how far it is from holding."""
    out = []
    args = (TIME, model.q, model.qd)
    for eq in forms:
        # numpy the module, not "numpy": lambdify then reads its namespace instead of running
        # `from numpy import *`, which loads numpy.testing and numpy.f2py (0.15 s)
        lhs = sp.lambdify(args, eq.lhs, modules=[np])
        rhs = sp.lambdify(args, eq.rhs, modules=[np])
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

    analysis = analyse(
        robot,
        forces=list(spec.value),
        order=5,
        t_end=t_end,
        samples=2001,
        model=symbolic,
        compiled=model,
    )
    coupled = next(g for g in analysis.groups if len(g.joints) > 1)
    v3 = coupled.comparison.get("valid_until_1e-3", {}).get("t_valid", 0.1)
    t_short = np.linspace(0.0, max(3 * v3, 1e-3), 401)
    short = simulate(
        model,
        spec,
        (0.0, float(t_short[-1])),
        t_eval=t_short,
        rtol=1e-12,
        atol=1e-12,
        limits=False,
        progress=False,
    )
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
        "_method_series": {
            "t": t_short,
            "simulated": short.q[:, 0],
            "taylor": coupled.taylor(t_short)[:, 0] if coupled.taylor else None,
            "printed": printed_short[:, 0],
        },
    }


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
    formats: Sequence[str] = ("png",),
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
        traj, public = _study(
            results, robot, spec, t_end, q0, qd0, samples, rtol, atol, progress, formats, log, start
        )
    log(f"wrote {len(results.files)} files to {results.path}")
    return StudyResult(results.path, traj, results.files, public)


def _study(
    results, robot, spec, t_end, q0, qd0, samples, rtol, atol, progress, formats, log, start
) -> tuple[Trajectory, dict]:
    """The study's steps, writing into ``results`` (a folder not yet in its place)."""
    folder = results.path
    write = results.text

    log(f"[1/5] deriving the symbolic model of {robot.name} ({robot.dof} joints)")
    symbolic, keep = derived_model(robot)  # the automatic, bounded choice; kept (derivations.py)
    mode = symbolic.simplify
    constant = spec.kind == "constant"
    exact = constant and mode == "fourier"
    forms = closed_forms(symbolic, list(spec.value), q0, qd0) if exact else []
    write("equations.md", equations_markdown(symbolic, forms, spec.text))
    write("model.tex", render(symbolic, "latex", forces=list(spec.value) if constant else None))
    write("model.m", render(symbolic, "mathematica", forces=list(spec.value) if constant else None))
    results.json("model.json", (model_to_dict(symbolic, list(spec.value) if constant else None)))

    log("[2/5] compiling the numeric model")
    model = compile_model(robot, symbolic=symbolic)  # derived above: not again
    log(f"      {model!r}")

    log(f"[3/5] simulating 0 ≤ t ≤ {t_end:g} s (DOP853, rtol {rtol:g})")
    traj = simulate(
        model, spec, t_end, q0, qd0, samples=samples, rtol=rtol, atol=atol, progress=progress
    )
    log(f"      {traj.message}; energy balance {traj.relative_energy_residual:.1e} (relative)")
    write("trajectory.csv", traj.csv())
    write("energy.csv", traj.energy_csv())
    results.json("summary.json", traj.summary())
    if traj.t.size:  # the motion in 3D, linked first in the report
        from robomodel.reports.view_page import VIEW_FILE, view_html
        from robomodel.studies.scene import trajectory_scene

        scene = trajectory_scene(robot, traj.t, traj.q, what="the simulated motion")
        write(VIEW_FILE, view_html(scene, title=f"{robot.name}: the study's motion"))
    if traj.status == "interrupted":  # Ctrl-C: keep what is done, draw nothing more
        results.finish(incomplete=traj.message)
        return traj, {}

    is_paper = paper.is_paper_case(model, spec.value if constant else None, q0, qd0)
    # the paper's formulas are compared only for its own robot and case
    log("[4/5] checking the closed forms" + (" and comparing with the paper" if is_paper else ""))
    checks = _check_closed_forms(symbolic, forms, traj) if traj.completed else []
    comparison: dict[str, Any] = {"closed_forms_vs_simulation": checks}
    if is_paper:
        comparison["paper"] = _paper_comparison(model, symbolic, traj)
        log("      applying the paper's method (polynomial transformations) to its case")
        comparison["paper"] |= _paper_method(robot, symbolic, model, spec, t_end)
    public = {k: v for k, v in comparison.items() if k != "paper"}
    if is_paper:
        public["paper"] = {k: v for k, v in comparison["paper"].items() if not k.startswith("_")}
    results.json("comparison.json", public)

    log("[5/5] plotting and writing the report")
    # no formats (--no-plots): no figure is drawn at all
    figure_files = results.figures(_figures(traj, comparison), formats=formats) if formats else []
    report = study_report(
        robot,
        symbolic,
        traj,
        spec,
        forms,
        checks,
        comparison,
        figure_files,
        folder,
        time.perf_counter() - start,
    )
    results.report(report, title=f"{robot.name}: the study")
    keep()  # the model, with all that printing and comparing derived, for the next study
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
            curves = [
                ("simulation (correct equations)", traj.q[:, j]),
                ("paper, printed", s["printed"][:, j]),
            ]
            if s["own"] is not None:
                curves.append(("paper's equations (4), integrated", s["own"][:, j]))
            figs[f"paper_q{j + 1}"] = plots.comparison_figure(
                traj.t, curves, f"q{j + 1}(t): simulation against the paper", f"q{j + 1} (rad)"
            )
        m = p.get("_method_series")
        if m is not None and m["taylor"] is not None:
            figs["paper_method_taylor"] = plots.comparison_figure(
                m["t"],
                [
                    ("integration", m["simulated"]),
                    ("Taylor series in t", m["taylor"]),
                    ("paper, printed", m["printed"]),
                ],
                "q1(t) at the start: the Taylor series and its radius",
                "q1 (rad)",
            )
    return figs
