"""The files of ``robomodel excite``: :func:`run_excitation` computes an excitation trajectory
with :func:`robomodel.studies.identification.excitation.excitation` and writes it with
:func:`write_excitation`.

The folder holds ``trajectory.csv`` (``t, q1..qn, qd1..qdn, qdd1..qddn``, each header naming
its unit, one period or ``periods`` of them, both ends included), ``excitation.json``
(:func:`excitation_summary`: settings, the Fourier coefficients, ω_f, the condition number
before and after, the limits used and where they came from, the peaks, the base parameters),
``figures/`` (q, q̇, q̈ and the forces the file's parameters need, per joint, with the limits
drawn) and ``report.md`` with its page ``report.html``.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from robomodel.core.formatting import format_number
from robomodel.description.robot import Robot
from robomodel.reports.figures import FORMATS, stacked_figure
from robomodel.reports.results_folder import ResultsFolder
from robomodel.reports.view_page import VIEW_FILE, view_html, view_markdown
from robomodel.studies.identification.excitation import Excitation, excitation
from robomodel.studies.scene import trajectory_scene

__all__ = ["excitation_figures", "excitation_summary", "run_excitation", "write_excitation"]

_UNITS = {"revolute": ("rad", "rad/s", "rad/s²", "N·m"), "prismatic": ("m", "m/s", "m/s²", "N")}


def excitation_summary(result: Excitation) -> dict[str, Any]:
    """What ``excitation.json`` holds: settings, coefficients, conditions, limits, peaks and
    the base parameters, JSON-ready, SI units (lists per joint)."""
    joints = result.robot.joints
    force_limit = [link.limits.force for link in result.robot.links]
    peak_force = np.max(np.abs(result.tau), axis=0)
    return {
        "robot": result.robot.name,
        "joints": [j.name for j in joints],
        "units": [j.unit for j in joints],
        "duration": result.duration,
        "period": result.period,
        "periods": round(result.duration / result.period),
        "omega": result.omega,
        "base_frequency": result.omega / (2 * np.pi),
        "harmonics": result.harmonics,
        "samples_per_period": result.samples,
        "rest": result.rest,
        "criterion": "cond(W_b D), unit-norm columns" if result.scaled else "cond(W_b)",
        "condition_initial": result.initial_condition,
        "condition": result.condition,
        "conditions": result.conditions,
        "status": result.status,
        "message": result.message,
        "verdict": result.verdict(),
        "good": result.good,
        "stopping": {"tolerance": result.tolerance, "window": result.window},
        "iterations": result.iterations,
        "evaluations": result.evaluations,
        "seed": result.seed,
        "starts": result.starts,
        "q_start": result.q_start,
        "coefficients": {
            "a": result.a,
            "b": result.b,
            "offset": result.offset,
            "units": [f"{j.unit}/s" for j in joints],
        },
        "limits": result.limits.as_dict(),
        "peaks": {
            "q_min": result.q.min(axis=0),
            "q_max": result.q.max(axis=0),
            "velocity": np.max(np.abs(result.qd), axis=0),
            "acceleration": np.max(np.abs(result.qdd), axis=0),
            "force": peak_force,
        },
        "force_limit": force_limit,
        "force_within_limits": [
            lim is None or bool(p <= lim) for p, lim in zip(peak_force, force_limit, strict=True)
        ],
        "base_parameters": {
            "count": len(result.base_names),
            "names": list(result.base_names),
            "expressions": list(result.base_expressions),
        },
    }


def excitation_figures(result: Excitation) -> dict[str, Figure]:
    """One figure each for ``q``, ``qd``, ``qdd`` and ``tau``: a panel per joint over time,
    the limits dashed (the force limits where the file has them)."""
    lim = result.limits
    kinds = [j.kind for j in result.robot.joints]
    forces = [link.limits.force for link in result.robot.links]
    series = {
        "q": (result.q, "q", [(lo, hi) for lo, hi in zip(lim.lower, lim.upper, strict=True)]),
        "qd": (result.qd, "q̇", [(-v, v) for v in lim.velocity]),
        "qdd": (result.qdd, "q̈", [(-a, a) for a in lim.acceleration]),
        "tau": (result.tau, "τ", [None if f is None else (-f, f) for f in forces]),
    }
    figures = {}
    for order, (key, (data, symbol, bounds)) in enumerate(series.items()):
        fig, axes = stacked_figure(result.n, result.t)
        for i, ax in enumerate(axes):
            ax.plot(result.t, data[:, i], lw=1.0)
            if bounds[i] is not None:
                for value in bounds[i]:
                    ax.axhline(value, color="tab:red", ls="--", lw=0.8)
            ax.set_ylabel(f"{symbol}{i + 1} ({_UNITS[kinds[i]][order]})")
            ax.grid(True)
        axes[-1].set_xlabel("t (s)")
        name = "forces the file's parameters need" if key == "tau" else "excitation"
        axes[0].set_title(f"{result.robot.name}: {symbol}(t), {name}; limits dashed")
        figures[key] = fig
    return figures


def _markdown(
    result: Excitation, summary: dict[str, Any], image: str | None, view: bool = False
) -> str:
    g = format_number
    lim, peaks = result.limits, summary["peaks"]
    kinds = [j.kind for j in result.robot.joints]
    lines = [
        f"# {result.robot.name}: excitation trajectory",
        "",
        *(view_markdown("the excitation trajectory") if view else []),
        f"Periodic joint motion for identifying the {len(result.base_names)} base parameters: "
        f"a finite Fourier series of {result.harmonics} harmonics of "
        f"{g(result.omega / (2 * np.pi))} Hz (ω_f = {g(result.omega)} rad/s) per joint, "
        f"{summary['periods']} period(s) of {g(result.period)} s"
        + (", starting and ending at rest" if result.rest else "")
        + f"; q(0) = q(T) = ({', '.join(g(x) for x in result.q_start)}).",
        "",
        f"Criterion {summary['criterion']} over {result.samples} samples of a period: "
        f"**{g(result.initial_condition)} → {g(result.condition)}** "
        f"({result.status}, {result.iterations} SLSQP iterations, {result.starts} start(s), "
        f"seed {result.seed}). Both criteria at the result: cond(W_b) = "
        f"{g(result.conditions['unscaled'])}, with unit-norm columns "
        f"{g(result.conditions['scaled'])}. **{result.verdict()}**",
        "",
        "The limits hold at every instant (checked between samples from the coefficients); "
        "the forces are not constrained and are shown against the file's limits.",
        "",
        "| joint | range used | q min … max | peak abs q̇ / limit | peak abs q̈ / limit "
        "| peak abs τ / limit |",
        "|---|---|---|---|---|---|",
    ]
    for i, joint in enumerate(result.robot.joints):
        u = _UNITS[kinds[i]]
        src = lim.sources
        force = summary["force_limit"][i]
        lines.append(
            f"| {joint.name} | {g(lim.lower[i])} … {g(lim.upper[i])} {u[0]} ({src['position'][i]}) "
            f"| {g(peaks['q_min'][i])} … {g(peaks['q_max'][i])} "
            f"| {g(peaks['velocity'][i])} / {g(lim.velocity[i])} {u[1]} ({src['velocity'][i]}) "
            f"| {g(peaks['acceleration'][i])} / {g(lim.acceleration[i])} {u[2]} "
            f"({src['acceleration'][i]}) "
            f"| {g(peaks['force'][i])} / {'—' if force is None else g(force)} {u[3]} |"
        )
    lines += ["", "## Base parameters", "", "```"]
    pairs = zip(result.base_names, result.base_expressions, strict=True)
    lines += [f"{name:>8}: {e}" for name, e in pairs]
    lines += ["```", ""]
    if image:
        lines += ["## Figures", ""]
        for key, caption in (
            ("q", "positions"),
            ("qd", "velocities"),
            ("qdd", "accelerations"),
            ("tau", "forces"),
        ):
            lines += [f"![{caption}](figures/{key}.{image})", ""]
    figures = ", `figures/`" if image is not None else ""
    page = ", `view.html` (the robot in 3D)" if view else ""
    lines += [f"Files: `trajectory.csv` (t, q, q̇, q̈), `excitation.json`{figures}{page}.", ""]
    return "\n".join(lines)


def write_excitation(
    result: Excitation,
    out: str | Path,
    *,
    formats: Sequence[str] = FORMATS,
    rate: float | None = None,
    view: bool = True,
) -> list[Path]:
    """Write ``result`` into the folder ``out`` (created, or an earlier results folder
    replaced); returns the paths written. ``formats=()`` writes no figures; ``rate`` (Hz)
    samples ``trajectory.csv`` at that rate (default: the optimisation's samples);
    ``view=False`` leaves out ``view.html`` (the trajectory in 3D, linked first)."""
    summary = excitation_summary(result)
    trajectory = result.csv(rate=rate)
    with ResultsFolder(out) as folder:
        if view:
            scene = trajectory_scene(
                result.robot, result.t, result.q, what="the excitation trajectory"
            )
            folder.text(VIEW_FILE, view_html(scene, title=f"{result.robot.name}: excitation"))
        folder.text("trajectory.csv", trajectory)
        folder.json("excitation.json", summary)
        if formats:
            folder.figures(excitation_figures(result), formats=formats)
        image = next((f for f in ("png", "svg") if f in formats), None)
        markdown = _markdown(result, summary, image, view)
        folder.report(markdown, title=f"{result.robot.name}: excitation")
    return folder.files


def run_excitation(
    robot: Robot,
    duration: float,
    out: str | Path,
    *,
    formats: Sequence[str] = FORMATS,
    rate: float | None = None,
    view: bool = True,
    log: Callable[[str], None] = lambda message: None,
    **options: Any,
) -> Excitation:
    """:func:`~robomodel.studies.identification.excitation.excitation` (``options`` are its
    keywords) written to ``out`` by :func:`write_excitation`: what ``robomodel excite`` does."""
    result = excitation(robot, duration, log=log, **options)
    log("writing the results")
    write_excitation(result, out, formats=formats, rate=rate, view=view)
    return result
