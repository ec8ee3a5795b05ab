"""The files of ``robomodel sweep`` (and ``robomodel sizing``): :func:`write_sweep` runs a
sweep and writes it into one folder.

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

import hashlib
import io
import json
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from robomodel.reports.results_folder import ResultsFolder
from robomodel.reports.sweep_figures import OK, sweep_figures
from robomodel.studies.sweep import SweepSpec, chunk_size, model_and_inputs, run_chunks

__all__ = ["SweepOutcome", "limit_warnings", "read_results", "sizing_section", "write_sweep"]

RESULTS = "results.parquet"
SWEEP = "sweep.json"
CHUNKS = "chunks"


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


def read_results(path: str | Path) -> dict[str, np.ndarray]:
    """The columns of a sweep's ``results.parquet`` (or of one of its chunks)."""
    import pyarrow.parquet as pq

    table = pq.read_table(path)
    out = {}
    for name in table.column_names:
        values = table.column(name).to_numpy(zero_copy_only=False)
        out[name] = values.astype(object) if name in ("status", "message") else values
    return out


def _csv_bytes(columns: dict[str, np.ndarray]) -> bytes:
    """The columns as CSV (pyarrow: every number in its shortest exact digits, a missing
    one as an empty field, text quoted)."""
    import pyarrow.csv as pc

    sink = io.BytesIO()
    pc.write_csv(_arrow_table(columns), sink)
    return sink.getvalue()


def _merge(parts: list[dict[str, np.ndarray]], columns: list[str]) -> dict[str, np.ndarray]:
    """The parts' rows in the order of their points, each point once (the first)."""
    merged = {c: np.concatenate([p[c] for p in parts]) for c in columns}
    _, first = np.unique(merged["point"], return_index=True)  # sorted by point
    return {c: v[first] for c, v in merged.items()}


def _kept(path: Path) -> dict[str, np.ndarray]:
    """An earlier run's rows worth keeping: not those whose task failed (a worker lost),
    which a resumed sweep computes again."""
    part = read_results(path)
    keep = np.array([s != "error" for s in part["status"]], dtype=bool)
    return {c: v[keep] for c, v in part.items()}


def _previous(out: Path, key: str) -> list[Path]:
    """The result files of the same sweep already in ``out`` (none if it holds another)."""
    try:
        earlier = json.loads((out / SWEEP).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return []
    if earlier.get("key") != key:
        return []
    if earlier.get("complete") and (out / RESULTS).is_file():
        return [out / RESULTS]
    return sorted((out / CHUNKS).glob("*.parquet"))


def _summary(spec: SweepSpec, robot, results: dict) -> dict:
    """Per drive, the largest peak and RMS force of the points that finished, where, and
    the robot file's force limit."""
    ok = np.isin(results["status"], OK)
    inputs = [c for c in ("point", *spec.names, "x", "y", "z") if c in results]
    drives = []
    for j, joint in enumerate(robot.joints):
        limits = robot.links[j].limits
        entry = {"joint": joint.name, "unit": joint.force_unit, "force_limit": limits.force,
                 "velocity_unit": f"{joint.unit}/s", "velocity_limit": limits.velocity}  # fmt: skip
        for metric, column in (("peak", f"peak_Q{j + 1}"), ("rms", f"rms_Q{j + 1}"),
                               ("peak_velocity", f"peak_qd{j + 1}")):  # fmt: skip
            if column not in results:
                continue
            values = np.where(ok, results[column], np.nan)
            if not np.any(np.isfinite(values)):
                continue
            k = int(np.nanargmax(values))
            name = (
                "largest_peak_velocity" if metric == "peak_velocity" else f"largest_{metric}_force"
            )
            entry[name] = float(values[k])
            entry[f"at_{metric}"] = {c: results[c][k].item() for c in inputs}
        limit = entry["force_limit"]
        if limit is not None and "largest_peak_force" in entry:
            entry["within_limit"] = bool(entry["largest_peak_force"] <= limit)
        limit = entry["velocity_limit"]
        if limit is not None and "largest_peak_velocity" in entry:
            entry["within_velocity_limit"] = bool(entry["largest_peak_velocity"] <= limit)
        drives.append(entry)
    return {"drives": drives}


def _markdown(spec, robot, outcome: SweepOutcome, figures: Sequence[str], extra: str) -> str:
    s = outcome.summary
    lines = [f"# Sweep of {robot.name}", ""]
    what = "simulated for" if spec.mode == "forces" else "reaching each target in"
    lines += [f"{outcome.points:,} points, each {what} {spec.t_end:g} s "
              f"({spec.samples} samples); {s['timing']['points_per_second']:,.0f} points/s "
              f"on {s['timing']['workers']} ({s['timing']['scheduler']}).", ""]  # fmt: skip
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
    lines += ["| drive | largest peak force | at | largest RMS force | force limit | "
              "largest speed | velocity limit |", "|---|---|---|---|---|---|---|"]  # fmt: skip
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
        lines.append(f"| {d['joint']} | {d['largest_peak_force']:.4g} {d['unit']} | {at} | "
                     f"{rms} | {limit} | {speed} | {vlimit} |")  # fmt: skip
    lines.append("")
    warnings = limit_warnings(s)
    if warnings:
        lines += ["**Beyond the robot file's limits:** " + "; ".join(warnings) + ".", ""]
    finished = sum(v for k, v in outcome.statuses.items() if k in OK)
    if not finished:
        lines += ["**No point finished**: see `message` in `results.csv` for each point's "
                  "reason.", ""]  # fmt: skip
    if extra:
        lines += [extra, ""]
    for name in figures:
        lines += [f"![{name}](figures/{name}.png)", ""]
    lines += ["Every point's inputs and metrics: `results.parquet`, `results.csv`."]
    return "\n".join(lines) + "\n"


def sizing_section(spec: SweepSpec, robot, results: dict) -> str:
    """The report's sizing tables: per payload, each drive's largest peak and RMS force
    over the targets reached (a force beyond the file's limit marked), how many were, and
    the drives the payload does not load (it sits on their axes) (Markdown)."""
    if "payload" not in results or "peak_Q1" not in results:
        return ""
    ok = np.isin(results["status"], OK)
    limits = [link.limits.force for link in robot.links]
    head = " | ".join(f"{j.name} ({j.force_unit})" for j in robot.joints)
    lines = ["## Drive sizing", "",
             "The largest peak force each drive needs to reach the targets, per payload (a "
             "point mass at the tool point; bold: beyond the robot file's force limit), then "
             "the largest RMS force (what heats a motor):", ""]  # fmt: skip
    unloaded = []
    for metric in ("peak", "rms"):
        lines += [f"| payload (kg) | targets reached | {head} |", "|---|---|" + "---|" * robot.dof]
        per_joint = [[] for _ in range(robot.dof)]
        for value in np.unique(results["payload"]):
            mine = results["payload"] == value
            here = mine & ok
            cells = []
            for j in range(robot.dof):
                column = np.where(here, results[f"{metric}_Q{j + 1}"], np.nan)
                if not np.any(np.isfinite(column)):
                    cells.append("")
                    continue
                need = float(np.nanmax(column))
                per_joint[j].append(need)
                beyond = metric == "peak" and limits[j] is not None and need > limits[j]
                cells.append(f"**{need:.4g}**" if beyond else f"{need:.4g}")
            lines.append(f"| {value:g} | {int(here.sum())} of {int(mine.sum())} | "
                         f"{' | '.join(cells)} |")  # fmt: skip
        if metric == "peak" and any(v is not None for v in limits):
            shown = " | ".join("none" if v is None else f"{v:g}" for v in limits)
            lines.append(f"| force limit | | {shown} |")
        lines.append("")
        if metric == "peak":
            unloaded = [robot.joints[j].name for j, needs in enumerate(per_joint)
                        if len(needs) > 1 and np.ptp(needs) <= 1e-9 * max(needs)]  # fmt: skip
    if unloaded:
        lines += [f"The payload does not change what {', '.join(unloaded)} need: it sits on "
                  "their axes (the tool point). A payload held away from the tool point loads "
                  "them too: give its place with --payload-at.", ""]  # fmt: skip
    return "\n".join(lines)


def write_sweep(
    spec: SweepSpec,
    out: str | Path,
    *,
    scheduler: str = "local",
    workers: int | None = None,
    progress: bool | None = None,
    formats: Sequence[str] = ("png", "svg"),
    log: Callable[[str], None] = lambda m: None,
    report_extra: Callable[[SweepSpec, object, dict], str] | None = None,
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
    report_extra
        A section more for the report, made from ``(spec, robot, results)`` (``sizing``).

    Returns
    -------
    SweepOutcome
    """
    out = Path(out)
    model, table = model_and_inputs(spec, progress=progress)
    robot = model.robot
    inputs = hashlib.sha256(b"".join(np.ascontiguousarray(v).tobytes() for v in table.values()))
    key = spec.key(inputs.hexdigest())
    total = len(table["point"])
    kept_files = _previous(out, key)
    columns = spec.columns()
    parts = [_kept(p) for p in kept_files]
    done = np.zeros(total, dtype=bool)
    for part in parts:
        done[np.asarray(part["point"], dtype=int)] = True
    remaining = np.flatnonzero(~done)
    # the workers the chunks are cut for: a cluster's are not known before it answers, so
    # small sweeps are cut for 16 (a chunk of a large one is a full batch either way)
    count = workers or 1
    if workers is None:
        import os

        count = (os.cpu_count() or 1) if scheduler == "local" else 16
    size = chunk_size(spec, len(remaining), count)
    todo = [remaining[i : i + size] for i in range(0, len(remaining), size)]
    if kept_files == [out / RESULTS] and done.all():
        log(f"{out} holds this sweep, complete: nothing to compute")
        return _unchanged(out, total)
    if kept_files:
        log(f"{int(done.sum()):,} of {total:,} points already in {out}; computing the rest")
    bar = _bar(total, int(done.sum()), progress)
    statuses: dict[str, int] = {}
    start = time.perf_counter()
    with ResultsFolder(out) as folder:
        folder.json(SWEEP, {"key": key, "complete": False, "sweep": spec.describe()})
        chunk_names = [folder.bytes(f"{CHUNKS}/kept-{i:06d}.parquet", _table_bytes(part)).name
                       for i, part in enumerate(parts)]  # fmt: skip

        def finished(points: np.ndarray, result: dict) -> None:
            name = f"{CHUNKS}/points-{int(points[0]):09d}.parquet"
            folder.bytes(name, _table_bytes(result))
            chunk_names.append(Path(name).name)
            parts.append(result)
            bar(len(points))

        try:
            run_chunks(spec, table, todo, finished, scheduler=scheduler, workers=workers)
        finally:
            bar(0, close=True)
        seconds = time.perf_counter() - start
        results = _merge(parts, columns) if parts else {c: np.array([]) for c in columns}
        for s in results["status"]:
            statuses[str(s)] = statuses.get(str(s), 0) + 1
        log(f"writing {total:,} points' results, the figures and the report")
        folder.bytes(RESULTS, _table_bytes(results))
        folder.bytes("results.csv", _csv_bytes(results))
        computed = len(remaining)
        summary = {
            "key": key,
            "complete": True,
            "sweep": spec.describe(),
            "points": total,
            "statuses": statuses,
            "timing": {
                "computed_points": computed,
                "kept_points": total - computed,
                "seconds": seconds,
                "points_per_second": computed / seconds if seconds > 0 else 0.0,
                "scheduler": scheduler,
                "workers": f"{count} local workers" if scheduler == "local" else "the cluster",
            },
        } | _summary(spec, robot, results)
        folder.json(SWEEP, summary)  # the results in place first, then the chunks go
        for name in chunk_names:
            folder.remove(f"{CHUNKS}/{name}")
        outcome = SweepOutcome(folder.target, total, computed, total - computed, statuses,
                               seconds, summary)  # fmt: skip
        figs = sweep_figures(spec, robot, results) if total else {}
        folder.figures(figs, formats=formats)
        extra = report_extra(spec, robot, results) if report_extra else ""
        folder.report(_markdown(spec, robot, outcome, list(figs), extra),
                      title=f"sweep of {robot.name}")  # fmt: skip
    outcome.files = folder.files
    return outcome


def _unchanged(out: Path, total: int) -> SweepOutcome:
    """The outcome of a sweep found complete in ``out`` (its files left as they are)."""
    summary = json.loads((out / SWEEP).read_text(encoding="utf-8"))
    files = sorted(p for p in out.rglob("*") if p.is_file() and not p.name.startswith("."))
    return SweepOutcome(out.resolve(), total, 0, total, dict(summary.get("statuses", {})), 0.0,
                        summary, files)  # fmt: skip


def limit_warnings(summary: dict) -> list[str]:
    """One sentence per drive whose largest need is beyond the robot file's limit."""
    out = []
    for d in summary.get("drives", []):
        at = ", ".join(f"{k} = {v:.4g}" for k, v in d.get("at_peak", {}).items() if k != "point")
        if d.get("within_limit") is False:
            out.append(f"{d['joint']} needs {d['largest_peak_force']:.4g} {d['unit']} ({at}), "
                       f"beyond its force limit {d['force_limit']:g} {d['unit']}")  # fmt: skip
        if d.get("within_velocity_limit") is False:
            out.append(f"{d['joint']} moves at up to {d['largest_peak_velocity']:.4g} "
                       f"{d['velocity_unit']}, beyond its velocity limit "
                       f"{d['velocity_limit']:g} {d['velocity_unit']}")  # fmt: skip
    return out


def _bar(total: int, initial: int, enabled: bool | None) -> Callable[..., None]:
    """A progress bar over the points (quiet when stderr is not a terminal)."""
    if enabled is None:
        enabled = sys.stderr.isatty()
    if not enabled:
        return lambda k, close=False: None
    from tqdm import tqdm

    bar = tqdm(total=total, initial=initial, unit="point", desc="sweep", leave=False)

    def update(k: int, close: bool = False) -> None:
        bar.update(k)
        if close:
            bar.close()

    return update
