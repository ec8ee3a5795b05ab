"""The files of ``robomodel sweep`` (and ``robomodel sizing``): :func:`write_sweep` runs a
sweep (:mod:`robomodel.studies.sweep.run`: what the folder holds already, the chunks, their
execution) and writes it into one folder.

* ``results.parquet`` and ``results.csv`` — one row per point: ``point``, its inputs (the
  swept parameters, reaching also the target ``x, y, z`` in m), then its metrics
  (:data:`robomodel.studies.sweep.METRICS`: ``peak_Q1..`` and ``rms_Q1..`` N·m | N,
  ``q1_final..``, ``qd1_final..``, ``x_final..``, ``tool_error`` m, ``energy_residual`` J,
  ``status`` and ``message``); a CSV field left empty is a number the point has not;
* ``sweep.json`` — the sweep as asked, the counts of each status, the timing, and per
  drive the largest force any point needed and where;
* ``report.md`` and ``report.html`` with ``figures/`` (:mod:`robomodel.reports.sweep_figures`).

Points are kept as their chunks finish (``chunks/`` while the sweep runs): a sweep stopped
by Ctrl-C or SIGTERM leaves its folder marked incomplete with what it computed, and the same
sweep started again into the same folder computes only the points still missing. A folder
holding another sweep (other parameters, forces, robot) is replaced when the new one ends.
"""

from __future__ import annotations

import io
import json
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from robomodel.reports.figures import FORMATS
from robomodel.reports.results_folder import INCOMPLETE, ResultsFolder
from robomodel.reports.sweep_figures import sweep_figures
from robomodel.reports.view_page import VIEW_FILE, view_html, view_markdown
from robomodel.studies.sweep import OK, SweepSpec, model_and_inputs
from robomodel.studies.sweep.run import (
    CHUNKS,
    RESULTS,
    SWEEP,
    RunPlan,
    merge_results,
    plan_run,
    run_plan,
    status_counts,
)
from robomodel.studies.sweep.sizing import DriveSizing, drive_summary, payload_needs

__all__ = ["SweepOutcome", "limit_warnings", "sizing_section", "write_sweep"]


@dataclass
class SweepOutcome:
    """What :func:`write_sweep` did.

    Attributes
    ----------
    path : Path
        The results folder.
    points, computed, kept : int
        All points; those computed now; those found done in the folder.
    statuses : dict of str to int
        How many points ended each way.
    seconds : float
        The time the computed points took (without building the model).
    summary : dict
        What ``sweep.json`` holds.
    files : list of Path
    """

    path: Path
    points: int
    computed: int
    kept: int
    statuses: dict[str, int]
    seconds: float
    summary: dict
    files: list[Path] = field(default_factory=list)


def _arrow_table(columns: dict[str, np.ndarray]):
    """The columns as a pyarrow table: ``point`` whole numbers, ``status`` and ``message``
    text, every other column doubles with a missing value (NaN) as null."""
    import pyarrow as pa

    arrays = {}
    for name, values in columns.items():
        if name in ("status", "message"):
            arrays[name] = pa.array([str(v) for v in values], type=pa.string())
        elif name == "point":
            arrays[name] = pa.array(np.asarray(values, dtype=np.int64))
        else:
            numbers = np.asarray(values, dtype=float)
            arrays[name] = pa.array(numbers, mask=~np.isfinite(numbers))
    return pa.table(arrays)


def _table_bytes(columns: dict[str, np.ndarray]) -> bytes:
    """The columns as Parquet."""
    import pyarrow.parquet as pq

    sink = io.BytesIO()
    pq.write_table(_arrow_table(columns), sink)
    return sink.getvalue()


def _csv_bytes(columns: dict[str, np.ndarray]) -> bytes:
    """The columns as CSV (pyarrow: every number in its shortest exact digits, a missing
    one as an empty field, text quoted)."""
    import pyarrow.csv as pc

    sink = io.BytesIO()
    pc.write_csv(_arrow_table(columns), sink)
    return sink.getvalue()


def _markdown(
    spec, robot, outcome: SweepOutcome, figures: Sequence[str], extra: str, view: bool = False
) -> str:
    s = outcome.summary
    lines = [f"# Sweep of {robot.name}", ""]
    if view:
        lines += view_markdown("the targets, coloured by the force they need")
    what = "simulated for" if spec.mode == "forces" else "reaching each target in"
    lines += [
        f"{outcome.points:,} points, each {what} {spec.t_end:g} s "
        f"({spec.samples} samples); {s['timing']['points_per_second']:,.0f} points/s "
        f"on {s['timing']['workers']} ({s['timing']['scheduler']}).",
        "",
    ]
    if spec.ranges:
        lines += ["| parameter | from | to | values |", "|---|---|---|---|"]
        for r in spec.ranges:
            values = r.count if spec.sample == "grid" else f"{spec.points} ({spec.sample})"
            lines.append(f"| {r.name} | {r.lo:g} | {r.hi:g} | {values} |")
        lines.append("")
    if spec.forces is not None:
        lines += [f"Forces (N·m | N): `{', '.join(spec.forces)}`.", ""]
    counts = ", ".join(f"{v:,} {k}" for k, v in sorted(outcome.statuses.items()))
    lines += [f"Points: {counts}.", ""]
    lines += [
        "| drive | largest peak force | at | largest RMS force | force limit | "
        "largest speed | velocity limit |",
        "|---|---|---|---|---|---|---|",
    ]
    for d in s["drives"]:
        if "largest_peak_force" not in d:
            continue
        at = ", ".join(f"{k} = {v:.4g}" for k, v in d["at_peak"].items() if k != "point")
        rms = d.get("largest_rms_force")
        rms = "" if rms is None else f"{rms:.4g} {d['unit']}"
        limit = "none" if d["force_limit"] is None else f"{d['force_limit']:g} {d['unit']}"
        if d.get("within_limit") is False:
            limit = f"**{limit}: exceeded**"
        speed = d.get("largest_peak_velocity")
        speed = "" if speed is None else f"{speed:.4g} {d['velocity_unit']}"
        vlimit = d["velocity_limit"]
        vlimit = "none" if vlimit is None else f"{vlimit:g} {d['velocity_unit']}"
        if d.get("within_velocity_limit") is False:
            vlimit = f"**{vlimit}: exceeded**"
        lines.append(
            f"| {d['joint']} | {d['largest_peak_force']:.4g} {d['unit']} | {at} | "
            f"{rms} | {limit} | {speed} | {vlimit} |"
        )
    lines.append("")
    warnings = limit_warnings(s)
    if warnings:
        lines += ["**Beyond the robot file's limits:** " + "; ".join(warnings) + ".", ""]
    finished = sum(v for k, v in outcome.statuses.items() if k in OK)
    if not finished:
        lines += [
            "**No point finished**: see `message` in `results.csv` for each point's reason.",
            "",
        ]
    if extra:
        lines += [extra, ""]
    for name in figures:
        lines += [f"![{name}](figures/{name}.png)", ""]
    lines += ["Every point's inputs and metrics: `results.parquet`, `results.csv`."]
    return "\n".join(lines) + "\n"


def sizing_section(spec: SweepSpec, robot, results: dict) -> str:
    """The report's sizing tables: per payload, each drive's largest peak and RMS force
    over the targets reached (a force beyond the file's limit marked), how many were, and
    the drives the payload does not load (it sits on their axes) (Markdown; empty for a
    sweep without payloads)."""
    sizing = payload_needs(robot, results)
    if sizing is None:
        return ""
    return "\n".join(_sizing_lines(robot, sizing))


def _sizing_lines(robot, sizing: DriveSizing) -> list[str]:
    """The lines of :func:`sizing_section`."""
    limits = [link.limits.force for link in robot.links]
    head = " | ".join(f"{j.name} ({j.force_unit})" for j in robot.joints)
    lines = [
        "## Drive sizing",
        "",
        "The largest peak force each drive needs to reach the targets, per payload (a "
        "point mass at the tool point; bold: beyond the robot file's force limit), then "
        "the largest RMS force (what heats a motor):",
        "",
    ]
    if sizing.quintic_peak:
        lines[2] = (
            "The largest peak force each drive needs to reach the targets on the fastest "
            "motion (time-optimal along the joint line), per payload (a point mass at the tool "
            "point; bold: beyond the robot file's force limit), then the same for today's "
            "quintic of the same duration, then the largest RMS force (what heats a motor):"
        )
    tables = [("peak", sizing.peak)]
    if sizing.quintic_peak:
        tables.append(("quintic peak", sizing.quintic_peak))
    for metric, rows in (*tables, ("rms", sizing.rms)):
        if metric != "peak":
            lines += [f"{metric.capitalize()}:", ""]
        lines += [f"| payload (kg) | targets reached | {head} |", "|---|---|" + "---|" * robot.dof]
        for row in rows:
            cells = []
            for need, limit in zip(row.needs, limits, strict=True):
                if need is None:
                    cells.append("")
                    continue
                beyond = metric != "rms" and limit is not None and need > limit
                cells.append(f"**{need:.4g}**" if beyond else f"{need:.4g}")
            lines.append(
                f"| {row.payload:g} | {row.reached} of {row.points} | {' | '.join(cells)} |"
            )
        if metric == "peak" and any(v is not None for v in limits):
            shown = " | ".join("none" if v is None else f"{v:g}" for v in limits)
            lines.append(f"| force limit | | {shown} |")
        lines.append("")
    if sizing.cycle:
        cycles = ", ".join(
            f"{row.payload:g} kg: {c:.4g} s" if c is not None else f"{row.payload:g} kg: none"
            for row, c in zip(sizing.peak, sizing.cycle, strict=True)
        )
        lines += [
            f"The longest move of the fastest motion, per payload: {cycles}. The fastest "
            "motion keeps the robot file's velocity limits and the quintic does not (its "
            "speeds are reported, not bounded): where a quintic of the cycle is too fast for "
            "a joint, the fastest motion needs more force than it.",
            "",
        ]
    if sizing.unloaded:
        lines += [
            f"The payload does not change what {', '.join(sizing.unloaded)} need: it sits on "
            "their axes (the tool point). A payload held away from the tool point loads "
            "them too: give its place with --payload-at.",
            "",
        ]
    return lines


def write_sweep(
    spec: SweepSpec,
    out: str | Path,
    *,
    scheduler: str = "local",
    workers: int | None = None,
    progress: bool | None = None,
    formats: Sequence[str] = FORMATS,
    log: Callable[[str], None] = lambda m: None,
    report_extra: Callable[[SweepSpec, object, dict], str] | None = None,
    view: bool = True,
) -> SweepOutcome:
    """Run ``spec`` and write its folder ``out`` (see the module's text).

    Parameters
    ----------
    spec
        The sweep.
    out
        The results folder: new, empty, or an earlier robomodel results folder (the same
        sweep's is resumed).
    scheduler, workers
        Where the points run (:func:`robomodel.studies.sweep.run_chunks`).
    progress
        A progress bar over the points on stderr; default when stderr is a terminal.
    formats
        Picture formats of the figures (PNG by default, ``("png", "svg")`` adds SVG); empty:
        none drawn, and the report shows none.
    report_extra
        A section more for the report, made from ``(spec, robot, results)`` (``sizing``).
    view
        For a reaching sweep, ``view.html``: the robot at rest among the targets, each
        coloured by the load it needs (:func:`robomodel.studies.sweep.view_targets.target_loads`),
        linked first in the report.

    Returns
    -------
    SweepOutcome
    """
    out = Path(out)
    model, table = model_and_inputs(spec, progress=progress)
    robot = model.robot
    with ResultsFolder(out) as folder:  # held: a second sweep into out is refused
        plan = plan_run(
            spec, table, out, scheduler=scheduler, workers=workers,
            partials=folder.stale_partials,
        )  # fmt: skip
        total, computed = plan.total, plan.computed
        if plan.complete and not (out / INCOMPLETE).exists():
            log(f"{out} holds this sweep, complete: nothing to compute")
            folder.abandon()
            return _unchanged(out, total)
        if plan.kept:  # an interrupted run's chunks, a killed one's, or all (no report yet)
            log(f"{total - computed:,} of {total:,} points already in {out}; computing the rest")
        parts = list(plan.kept)
        start = time.perf_counter()
        folder.json(SWEEP, {"key": plan.key, "complete": False, "sweep": spec.describe()})
        chunk_names = [
            folder.bytes(f"{CHUNKS}/kept-{i:06d}.parquet", _table_bytes(part)).name
            for i, part in enumerate(parts)
        ]

        def keep(points: np.ndarray, result: dict) -> None:
            name = f"{CHUNKS}/points-{int(points[0]):09d}.parquet"
            folder.bytes(name, _table_bytes(result))
            chunk_names.append(Path(name).name)
            parts.append(result)

        run_plan(spec, table, plan, keep, scheduler=scheduler, workers=workers, progress=progress)
        seconds = time.perf_counter() - start
        results = merge_results(parts, spec.columns())
        statuses = status_counts(results)
        log(f"writing {total:,} points' results, the figures and the report")
        folder.bytes(RESULTS, _table_bytes(results))
        folder.bytes("results.csv", _csv_bytes(results))
        timing = _timing(plan, seconds, scheduler)
        summary = {
            "key": plan.key,
            "complete": True,
            "sweep": spec.describe(),
            "points": total,
            "statuses": statuses,
            "timing": timing,
        } | drive_summary(spec, robot, results)
        folder.json(SWEEP, summary)  # the results in place first, then the chunks go
        for name in chunk_names:
            folder.remove(f"{CHUNKS}/{name}")
        outcome = SweepOutcome(
            folder.target, total, computed, total - computed, statuses, seconds, summary
        )
        figs = sweep_figures(spec, robot, results) if total and formats else {}
        folder.figures(figs, formats=formats)
        extra = report_extra(spec, robot, results) if report_extra else ""
        view = view and spec.mode == "reach" and total > 0
        if view:
            from robomodel.studies.scene import workspace_scene
            from robomodel.studies.sweep.view_targets import target_loads

            scene = workspace_scene(robot, *target_loads(robot, results))
            folder.text(VIEW_FILE, view_html(scene, title=f"{robot.name}: the sweep's targets"))
        folder.report(
            _markdown(spec, robot, outcome, list(figs), extra, view),
            title=f"sweep of {robot.name}",
        )
    outcome.files = folder.files
    return outcome


def _timing(plan: RunPlan, seconds: float, scheduler: str) -> dict:
    """``sweep.json``'s ``timing``: the points computed and kept, the seconds (s) the
    computed ones took, their rate (points/s) and where they ran."""
    computed = plan.computed
    return {
        "computed_points": computed,
        "kept_points": plan.total - computed,
        "seconds": seconds,
        "points_per_second": computed / seconds if seconds > 0 else 0.0,
        "scheduler": scheduler,
        "workers": f"{plan.workers} local workers" if scheduler == "local" else "the cluster",
    }


def _unchanged(out: Path, total: int) -> SweepOutcome:
    """The outcome of a sweep found complete in ``out`` (its files left as they are)."""
    summary = json.loads((out / SWEEP).read_text(encoding="utf-8"))
    files = sorted(p for p in out.rglob("*") if p.is_file() and not p.name.startswith("."))
    return SweepOutcome(
        out.resolve(), total, 0, total, dict(summary.get("statuses", {})), 0.0, summary, files
    )


def limit_warnings(summary: dict) -> list[str]:
    """One sentence per drive whose largest need is beyond the robot file's limit."""
    out = []
    for d in summary.get("drives", []):
        at = ", ".join(f"{k} = {v:.4g}" for k, v in d.get("at_peak", {}).items() if k != "point")
        if d.get("within_limit") is False:
            out.append(
                f"{d['joint']} needs {d['largest_peak_force']:.4g} {d['unit']} ({at}), "
                f"beyond its force limit {d['force_limit']:g} {d['unit']}"
            )
        if d.get("within_velocity_limit") is False:
            out.append(
                f"{d['joint']} moves at up to {d['largest_peak_velocity']:.4g} "
                f"{d['velocity_unit']}, beyond its velocity limit "
                f"{d['velocity_limit']:g} {d['velocity_unit']}"
            )
    return out
