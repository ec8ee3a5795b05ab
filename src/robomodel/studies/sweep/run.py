"""A sweep run resumably into a results folder's chunk store.

A sweep's folder holds ``sweep.json`` (the sweep's :func:`sweep_key` and whether it is
complete) and, while the sweep runs, ``chunks/*.parquet``: the result columns of every
chunk that finished. :func:`plan_run` reads what the folder holds of this same sweep (a
complete ``results.parquet``, or the chunks of an interrupted run, less the points whose
task failed) and cuts the points still missing into chunks; :func:`run_plan` computes them
(:func:`robomodel.studies.sweep.execution.run_chunks`), handing each chunk to the writer
as it finishes, so that a sweep stopped by Ctrl-C keeps what it did. The writer of the
folder is :func:`robomodel.reports.sweep_report.write_sweep`.
"""

from __future__ import annotations

import hashlib
import json
import os
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from robomodel.studies.sweep.execution import chunk_size, run_chunks
from robomodel.studies.sweep.spec import SweepSpec

__all__ = [
    "CHUNKS",
    "RESULTS",
    "SWEEP",
    "RunPlan",
    "merge_results",
    "plan_run",
    "read_results",
    "run_plan",
    "status_counts",
    "sweep_key",
]

RESULTS = "results.parquet"
"""Every point's inputs and metrics, in a complete sweep's folder."""
SWEEP = "sweep.json"
"""The sweep's key, whether it is complete, what was asked and (complete) its summary."""
CHUNKS = "chunks"
"""The folder of the finished chunks while a sweep runs."""

Keep = Callable[[np.ndarray, dict], None]


def read_results(path: str | Path) -> dict[str, np.ndarray]:
    """The columns of a sweep's ``results.parquet`` (or of one of its chunks): ``status``
    and ``message`` as arrays of text objects, the rest as numbers (NaN where missing)."""
    import pyarrow.parquet as pq

    table = pq.read_table(path)
    out = {}
    for name in table.column_names:
        values = table.column(name).to_numpy(zero_copy_only=False)
        out[name] = values.astype(object) if name in ("status", "message") else values
    return out


def sweep_key(spec: SweepSpec, table: dict[str, np.ndarray]) -> str:
    """The key that says whether a folder's points are this sweep's: the sweep's
    description, the robot's fingerprint and a hash of every point's inputs."""
    inputs = hashlib.sha256(b"".join(np.ascontiguousarray(v).tobytes() for v in table.values()))
    return spec.key(inputs.hexdigest())


@dataclass
class RunPlan:
    """What a run of a sweep into a folder computes.

    Attributes
    ----------
    key : str
        :func:`sweep_key`.
    total : int
        All points of the sweep.
    kept : list of dict
        The result columns found done in the folder, one dict per file.
    done : numpy.ndarray of bool, shape (total,)
        The points found done.
    chunks : list of numpy.ndarray
        The points still to compute (rows of the inputs table), one array per task.
    workers : int
        The workers the chunks are cut for.
    complete : bool
        The folder holds this sweep complete: nothing to compute, nothing to write.
    """

    key: str
    total: int
    kept: list[dict]
    done: np.ndarray
    chunks: list[np.ndarray]
    workers: int
    complete: bool

    @property
    def computed(self) -> int:
        """The points this run computes."""
        return self.total - int(self.done.sum())


def plan_run(
    spec: SweepSpec,
    table: dict[str, np.ndarray],
    out: Path,
    *,
    scheduler: str = "local",
    workers: int | None = None,
    partials: Sequence[Path] = (),
) -> RunPlan:
    """What the folder ``out`` holds of this sweep, and the chunks of the points missing.

    Parameters
    ----------
    spec
        The sweep.
    table
        Every point's inputs (:func:`robomodel.studies.sweep.spec.inputs_table`).
    out
        The results folder (it may not exist yet, or hold another sweep: then nothing is kept).
    scheduler, workers
        Where the points will run (:func:`robomodel.studies.sweep.execution.run_chunks`):
        the chunks are cut for the local workers (default one per core), or for 16 on a
        cluster, whose workers are not known before it answers (a chunk of a large sweep is
        a full batch either way).
    partials
        Folders a killed run of the same sweep was writing (``.NAME.partial-PID``): their
        chunks are kept too, so a sweep killed by SIGKILL resumes instead of starting over.

    Returns
    -------
    RunPlan
    """
    key = sweep_key(spec, table)
    total = len(table["point"])
    files = _previous(out, key)
    resumed = [f for folder in partials for f in _previous(Path(folder), key, complete=False)]
    kept = [_kept(p) for p in files + resumed]
    done = np.zeros(total, dtype=bool)
    for part in kept:
        done[np.asarray(part["point"], dtype=int)] = True
    remaining = np.flatnonzero(~done)
    count = workers or 1
    if workers is None:
        count = (os.cpu_count() or 1) if scheduler == "local" else 16
    size = chunk_size(spec, len(remaining), count)
    chunks = [remaining[i : i + size] for i in range(0, len(remaining), size)]
    complete = files == [out / RESULTS] and bool(done.all())
    return RunPlan(key, total, kept, done, chunks, count, complete)


def _kept(path: Path) -> dict[str, np.ndarray]:
    """An earlier run's rows worth keeping: not those whose task failed (a worker lost),
    which a resumed sweep computes again."""
    part = read_results(path)
    keep = np.array([s != "error" for s in part["status"]], dtype=bool)
    return {c: v[keep] for c, v in part.items()}


def _previous(out: Path, key: str, *, complete: bool = True) -> list[Path]:
    """The result files of the same sweep already in ``out`` (none if it holds another):
    its results where it is ``complete`` (and that is asked), else its chunks."""
    try:
        earlier = json.loads((out / SWEEP).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return []
    if earlier.get("key") != key:
        return []
    if complete and earlier.get("complete") and (out / RESULTS).is_file():
        return [out / RESULTS]
    return sorted((out / CHUNKS).glob("*.parquet"))


def run_plan(
    spec: SweepSpec,
    table: dict[str, np.ndarray],
    plan: RunPlan,
    keep: Keep,
    *,
    scheduler: str = "local",
    workers: int | None = None,
    progress: bool | None = None,
) -> None:
    """Compute the chunks of ``plan``, calling ``keep(points, columns)`` for each as it
    finishes (the writer stores it in the chunk store).

    Parameters
    ----------
    spec, table
        The sweep and every point's inputs.
    plan
        :func:`plan_run`'s.
    keep
        Called once per chunk, in the calling thread, with its points and result columns.
    scheduler, workers
        Where the chunks run (:func:`robomodel.studies.sweep.execution.run_chunks`).
    progress
        A progress bar over the points on stderr; default when stderr is a terminal.
    """
    bar = _bar(plan.total, plan.total - plan.computed, progress)

    def finished(points: np.ndarray, result: dict) -> None:
        keep(points, result)
        bar(len(points))

    try:
        run_chunks(spec, table, plan.chunks, finished, scheduler=scheduler, workers=workers)
    finally:
        bar(0, close=True)


def merge_results(parts: Sequence[dict[str, np.ndarray]], columns: list[str]) -> dict:
    """The parts' rows in the order of their points, each point once (the first); empty
    columns without parts."""
    if not parts:
        return {c: np.array([]) for c in columns}
    merged = {c: np.concatenate([p[c] for p in parts]) for c in columns}
    _, first = np.unique(merged["point"], return_index=True)  # sorted by point
    return {c: v[first] for c, v in merged.items()}


def status_counts(results: dict[str, np.ndarray]) -> dict[str, int]:
    """How many points ended each way, in the order the statuses first appear."""
    counts: dict[str, int] = {}
    for s in results["status"]:
        counts[str(s)] = counts.get(str(s), 0) + 1
    return counts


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
