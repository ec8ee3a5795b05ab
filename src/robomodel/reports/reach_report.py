"""The files of ``robomodel reach``: :func:`run_reach` computes a reach with
:func:`robomodel.studies.reach.reach` and writes it with :func:`write_reach`.

The folder holds ``view.html`` (the planned motion in 3D) and, with a controller,
``view_closed_loop.html`` (the closed-loop one), ``reach.json`` (the summary, SI units),
``trajectory.csv`` (the planned
motion with the required forces, in the columns of ``robomodel simulate``), with a controller
``closed_loop.csv`` and ``tracking.csv`` (``t, e1..en``, the error ``q_d − q``), and
``figures/``, one figure per quantity with a panel per joint: ``workspace`` (the reachable
workspace with the target), ``q``, ``qd``, ``qdd``, ``forces``, ``tool_path`` and, with a
controller, ``closed_loop_q`` (against the plan), ``closed_loop_forces`` and
``tracking_error``; PNG, and SVG when asked. ``formats=()`` draws none.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from robomodel.description.robot import Robot
from robomodel.reports import figures as plots
from robomodel.reports.figures import FORMATS
from robomodel.reports.results_folder import ResultsFolder
from robomodel.reports.view_page import VIEW_FILE, view_html
from robomodel.studies.reach import ReachResult, reach
from robomodel.studies.scene import trajectory_scene

CLOSED_LOOP_VIEW = "view_closed_loop.html"
"""The closed-loop motion's page, beside ``view.html`` (the plan's)."""

__all__ = ["run_reach", "write_reach"]


def write_reach(
    result: ReachResult, out: str | Path, *, formats: Sequence[str] = FORMATS, view: bool = True
) -> list[Path]:
    """Write ``result`` into the folder ``out`` (created); returns the paths, also kept in
    ``result.files``. ``view=False`` leaves out the 3D pages."""
    draw = bool(formats)
    with ResultsFolder(out) as folder:
        for traj, name, what in (
            (result.planned, VIEW_FILE, "the planned motion"),
            (result.closed_loop, CLOSED_LOOP_VIEW, "the closed-loop motion"),
        ):
            if view and traj is not None and traj.t.size:
                scene = trajectory_scene(traj.robot, traj.t, traj.q, what=what)
                folder.text(name, view_html(scene, title=f"{traj.robot.name}: reach, {what}"))
        figs = plots.workspace_figures(result.workspace, result.target) if draw else {}
        planned, closed, plan = result.planned, result.closed_loop, result.plan
        if planned is not None:
            folder.text("trajectory.csv", planned.csv())
        if planned is not None and draw:
            figs |= plots.joint_figures(planned) | plots.tool_figures(planned, target=result.target)
            figs["forces"] = plots.forces_figure(planned)
        if closed is not None and plan is not None:
            n = closed.q.shape[1]
            folder.text("closed_loop.csv", closed.csv())
            head = ",".join(["t", *(f"e{i + 1}" for i in range(n))])
            data = np.column_stack([closed.t, closed.tracking_error])
            rows = [",".join(repr(float(v)) for v in r) for r in data]
            folder.text("tracking.csv", "\n".join([head, *rows]) + "\n")
        if closed is not None and plan is not None and draw:
            overlays = {f"q{i + 1}": [("plan", plan.t, plan.q[:, i])] for i in range(n)}
            q = plots.joint_figures(closed, overlays=overlays, quantities=("q",))["q"]
            q.axes[0].set_title("closed loop: joint positions q(t) against the plan")
            figs["closed_loop_q"] = q
            figs["closed_loop_forces"] = plots.forces_figure(closed)
            figs["tracking_error"] = plots.tracking_figure(closed)
        folder.json("reach.json", result.summary)
        folder.figures(figs, formats=formats)
    result.files = folder.files
    return folder.files


def run_reach(
    robot: Robot,
    target: Sequence[float],
    out: str | Path,
    *,
    formats: Sequence[str] = FORMATS,
    view: bool = True,
    log: Callable[[str], None] = lambda m: None,
    **options: Any,
) -> ReachResult:
    """:func:`robomodel.studies.reach.reach` (``options`` are its keywords), written to
    ``out`` by :func:`write_reach`: what ``robomodel reach`` does."""
    result = reach(robot, target, log=log, **options)
    write_reach(result, out, formats=formats, view=view)
    return result
