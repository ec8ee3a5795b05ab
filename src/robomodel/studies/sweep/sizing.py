"""What a sweep's points say about the drives: per drive the largest force and speed any
finished point needed, and where (:func:`drive_summary`); per payload, what each drive needs
to reach the targets (:func:`payload_needs`, ``robomodel sizing``).

Both read the result columns of :func:`robomodel.studies.sweep.points.evaluate_chunk`
(``peak_Q1..``, ``rms_Q1..`` N·m | N, ``peak_qd1..`` rad/s | m/s, ``status``) and count only
the points whose ``status`` is one of :data:`OK`. The report's tables and sentences are
written from them by :mod:`robomodel.reports.sweep_report`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from robomodel.description.robot import Robot
from robomodel.studies.sweep.spec import SweepSpec

__all__ = ["OK", "DriveSizing", "PayloadRow", "drive_summary", "payload_needs"]

OK = ("completed", "reached")
"""The statuses of a point that finished (simulated to the end, or the target reached)."""


def drive_summary(spec: SweepSpec, robot: Robot, results: dict) -> dict:
    """Per drive, the largest peak and RMS force and the largest speed of the points that
    finished, where (the point's inputs), and the robot file's limits.

    Parameters
    ----------
    spec
        The sweep (its swept parameters name the inputs).
    robot
        The robot (joint names, units and limits).
    results
        The sweep's result columns, one entry per point.

    Returns
    -------
    dict
        ``{"drives": [...]}``, one entry per joint: ``joint``, ``unit``, ``force_limit``,
        ``velocity_unit``, ``velocity_limit``; where any point finished also
        ``largest_peak_force``, ``largest_rms_force``, ``largest_peak_velocity`` with
        ``at_peak``, ``at_rms``, ``at_peak_velocity`` (the inputs of the point), and
        ``within_limit``, ``within_velocity_limit`` where the file gives a limit.
    """
    ok = np.isin(results["status"], OK)
    inputs = [c for c in ("point", *spec.names, "x", "y", "z") if c in results]
    drives = []
    for j, joint in enumerate(robot.joints):
        limits = robot.links[j].limits
        entry = {
            "joint": joint.name,
            "unit": joint.force_unit,
            "force_limit": limits.force,
            "velocity_unit": f"{joint.unit}/s",
            "velocity_limit": limits.velocity,
        }
        for metric, column in (
            ("peak", f"peak_Q{j + 1}"),
            ("rms", f"rms_Q{j + 1}"),
            ("peak_velocity", f"peak_qd{j + 1}"),
        ):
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


@dataclass(frozen=True)
class PayloadRow:
    """What the drives need at one payload.

    Attributes
    ----------
    payload : float
        The payload, kg.
    reached, points : int
        The targets reached at this payload, of all its points.
    needs : tuple of (float or None)
        Per drive, the largest force over the targets reached (N·m | N); ``None`` where
        no point gives one.
    """

    payload: float
    reached: int
    points: int
    needs: tuple[float | None, ...]


@dataclass(frozen=True)
class DriveSizing:
    """Per payload, what each drive needs (``robomodel sizing``).

    Attributes
    ----------
    peak, rms : tuple of PayloadRow
        The largest peak and the largest RMS force, one row per payload (ascending).
    unloaded : tuple of str
        The joints whose peak need does not change with the payload (to 1e-9 relative): the
        payload sits on their axes.
    quintic_peak : tuple of PayloadRow
        With the fastest motion: the quintic's largest peak for the same cycle (empty
        otherwise).
    cycle : tuple of (float or None)
        With the fastest motion, per payload: the longest of the targets' durations, s (the
        shortest cycle the drives allow for every target); empty otherwise.
    """

    peak: tuple[PayloadRow, ...]
    rms: tuple[PayloadRow, ...]
    unloaded: tuple[str, ...]
    quintic_peak: tuple[PayloadRow, ...] = ()
    cycle: tuple[float | None, ...] = ()


def payload_needs(robot: Robot, results: dict) -> DriveSizing | None:
    """Each drive's largest peak and RMS force over the targets reached, per payload.

    Parameters
    ----------
    robot
        The robot (its joints).
    results
        The sweep's result columns, with ``payload`` (kg) among the inputs.

    Returns
    -------
    DriveSizing or None
        ``None`` for a sweep without a ``payload`` input or without forces.
    """
    if "payload" not in results or "peak_Q1" not in results:
        return None
    ok = np.isin(results["status"], OK)
    metrics = ("peak", "rms", *(("quintic_peak",) if "quintic_peak_Q1" in results else ()))
    tables = {metric: _rows(robot.dof, results, ok, metric) for metric in metrics}
    cycle: tuple[float | None, ...] = ()
    if "quintic_peak_Q1" in results and "duration" in results:
        cycle = tuple(
            float(np.nanmax(np.where(ok & (results["payload"] == v), results["duration"], np.nan)))
            if np.any(ok & (results["payload"] == v))
            else None
            for v in np.unique(results["payload"])
        )
    return DriveSizing(
        tables["peak"],
        tables["rms"],
        _unloaded(robot, tables["peak"]),
        tables.get("quintic_peak", ()),
        cycle,
    )


def _rows(dof: int, results: dict, ok: np.ndarray, metric: str) -> tuple[PayloadRow, ...]:
    """One :class:`PayloadRow` per payload of the largest ``metric`` force (peak, rms)."""
    rows = []
    for value in np.unique(results["payload"]):
        mine = results["payload"] == value
        here = mine & ok
        needs: list[float | None] = []
        for j in range(dof):
            column = np.where(here, results[f"{metric}_Q{j + 1}"], np.nan)
            needs.append(float(np.nanmax(column)) if np.any(np.isfinite(column)) else None)
        rows.append(PayloadRow(float(value), int(here.sum()), int(mine.sum()), tuple(needs)))
    return tuple(rows)


def _unloaded(robot: Robot, rows: tuple[PayloadRow, ...]) -> tuple[str, ...]:
    """The joints whose need is the same at every payload that gives one (more than one)."""
    out = []
    for j, joint in enumerate(robot.joints):
        needs = [row.needs[j] for row in rows if row.needs[j] is not None]
        if len(needs) > 1 and np.ptp(needs) <= 1e-9 * max(needs):
            out.append(joint.name)
    return tuple(out)
