"""The files of ``robomodel simulate``: a :class:`~robomodel.studies.trajectory.Trajectory`
as ``trajectory.csv`` (``t, q1..qn, qd1..qdn, qdd1..qddn, Q1..Qn, x, y, z``, SI units),
``energy.csv``, ``summary.json``, ``view.html`` (the motion in 3D,
:mod:`robomodel.reports.view_page`, at most
:data:`~robomodel.studies.scene.MAX_PAGE_SAMPLES` samples) and ``figures/``: ``q``,
``qd``, ``qdd`` and ``forces`` (a panel per joint), ``tool_path`` and ``energy``, as PNG
(and SVG when asked)."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from robomodel.reports import figures as plots
from robomodel.reports.figures import FORMATS
from robomodel.reports.results_folder import ResultsFolder
from robomodel.reports.view_page import VIEW_FILE, view_html
from robomodel.studies.scene import trajectory_scene
from robomodel.studies.trajectory import Trajectory

__all__ = ["write_simulation"]


def write_simulation(
    traj: Trajectory,
    out: str | Path,
    *,
    figures: bool = True,
    formats: Sequence[str] = FORMATS,
    view: bool = True,
) -> list[Path]:
    """Write ``traj`` into the folder ``out`` (created); returns the paths written.

    Figures need at least two samples; ``figures=False`` or ``formats=()`` leaves them out
    (nothing is drawn); ``formats=("png", "svg")`` adds SVG. ``view=False`` leaves out
    ``view.html``.
    """
    with ResultsFolder(out) as folder:
        folder.text("trajectory.csv", traj.csv())
        if view and traj.t.size:
            scene = trajectory_scene(traj.robot, traj.t, traj.q, what="the simulated motion")
            folder.text(VIEW_FILE, view_html(scene, title=f"{traj.robot.name}: simulation"))
        folder.text("energy.csv", traj.energy_csv())
        folder.json("summary.json", traj.summary())
        stopped = traj.status == "interrupted"  # Ctrl-C: keep the data, draw nothing more
        if figures and formats and traj.t.size >= 2 and not stopped:
            figs = plots.joint_figures(traj) | plots.tool_figures(traj)
            figs["energy"] = plots.energy_figure(traj)
            figs["forces"] = plots.forces_figure(traj)
            folder.figures(figs, formats=formats)
        if stopped:
            folder.finish(incomplete=traj.message)
    return folder.files
