"""Where a sweep's chunks run: on this machine's cores through Dask's local scheduler, or on
an existing Dask cluster (``distributed``), each chunk one task.

:func:`run_chunks` hands every finished chunk to a callback as it comes (the results
writer keeps it at once, so an interrupted sweep keeps what it did). Locally, a sweep that
simulates runs in threads (the batch integrator releases the GIL); one that reaches, in
processes (inverse kinematics is numpy in Python, which holds it). On a cluster the sweep is
sent to every worker once, and each worker builds the compiled model once
(:func:`robomodel.studies.sweep.points.sweep_model`). A chunk whose task fails (a worker
lost, robomodel missing there) records the error for its points, and the sweep goes on.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Sequence

import numpy as np

from robomodel.studies.sweep.points import evaluate_chunk
from robomodel.studies.sweep.sampling import SweepError
from robomodel.studies.sweep.spec import SweepSpec

__all__ = ["ROWS_PER_CHUNK", "chunk_size", "evaluate_or_record", "failed_chunk", "run_chunks"]

Done = Callable[[Sequence[int], dict], None]


ROWS_PER_CHUNK = 2_000_000
"""The most samples a chunk's runs keep together (some 50 doubles each, 0.8 GB)."""


def chunk_size(spec: SweepSpec, points: int, workers: int) -> int:
    """Points per task: large enough that a task is a batch (256 simulations, 16 reaches),
    small enough that every worker gets several and that a chunk's samples fit in memory
    (:data:`ROWS_PER_CHUNK`)."""
    largest = 256 if spec.mode == "forces" else 16
    largest = min(largest, max(1, ROWS_PER_CHUNK // spec.samples))
    return max(1, min(largest, math.ceil(points / (4 * max(workers, 1)))))


def evaluate_or_record(spec: SweepSpec, rows: dict[str, np.ndarray]) -> dict:
    """:func:`evaluate_chunk`, or, where it fails as a whole (memory, a bug), the error
    recorded for its points: the sweep goes on and keeps what it did."""
    try:
        return evaluate_chunk(spec, rows)
    except Exception as exc:  # noqa: BLE001 - recorded per point, as a lost worker's chunk
        return failed_chunk(spec, rows, exc)


def failed_chunk(spec: SweepSpec, rows: dict[str, np.ndarray], error: BaseException) -> dict:
    """The result columns of a chunk whose task failed: its inputs, ``status`` ``error`` and
    the reason."""
    count = len(rows["point"])
    out = {c: np.full(count, np.nan) for c in spec.columns()}
    out |= rows
    out["status"] = np.full(count, "error", dtype=object)
    out["message"] = np.full(count, f"{type(error).__name__}: {error}", dtype=object)
    return {c: out[c] for c in spec.columns()}


def _rows(table: dict[str, np.ndarray], chunk: Sequence[int]) -> dict[str, np.ndarray]:
    index = np.asarray(chunk, dtype=int)
    return {k: v[index] for k, v in table.items()}


def run_chunks(
    spec: SweepSpec,
    table: dict[str, np.ndarray],
    chunks: Sequence[Sequence[int]],
    done: Done,
    *,
    scheduler: str = "local",
    workers: int | None = None,
) -> None:
    """Compute ``chunks`` of the points in ``table`` and call ``done(chunk, columns)`` for
    each as it finishes (in the calling thread).

    Parameters
    ----------
    spec
        The sweep.
    table
        Every point's inputs (:func:`robomodel.studies.sweep.spec.inputs_table`).
    chunks
        The chunks to compute (each the rows of ``table`` it holds: a range or an array).
    done
        Called once per chunk with its result columns.
    scheduler
        ``"local"`` (this machine, Dask's local scheduler; ``workers`` threads or processes,
        default one per core) or the address of a Dask scheduler, ``tcp://HOST:PORT``.
    workers
        Local workers; for a cluster, unused (its workers are what it has).

    Raises
    ------
    SweepError
        No scheduler answers at the address, or bad options.
    """
    if not chunks:
        return
    if scheduler == "local":
        _local(spec, table, chunks, done, workers or os.cpu_count() or 1)
    elif "://" in scheduler:
        _distributed(spec, table, chunks, done, scheduler)
    else:
        raise SweepError(
            f"'local' or a Dask address tcp://HOST:PORT, not '{scheduler}'", argument="scheduler"
        )


def _local(spec, table, chunks, done: Done, workers: int) -> None:
    if workers < 1:
        raise SweepError(f"must be at least 1, got {workers}", argument="workers")
    threads = spec.mode == "forces"
    points = sum(len(chunk) for chunk in chunks)
    # Reaching runs in processes, each of which starts Python and loads the model (a second
    # or two, some hundred points' work): for fewer points one process is faster.
    if workers == 1 or len(chunks) == 1 or (not threads and points < 200 * workers):
        for chunk in chunks:
            rows = _rows(table, chunk)
            done(chunk, evaluate_or_record(spec, rows))
        return
    import dask
    from dask.callbacks import Callback

    tasks = {f"chunk-{i}": chunk for i, chunk in enumerate(chunks)}
    graph = {key: (evaluate_or_record, spec, _rows(table, chunk)) for key, chunk in tasks.items()}

    def finished(key, result, dsk, state, worker_id) -> None:
        done(tasks[key], result)

    get = dask.threaded.get if threads else dask.multiprocessing.get
    with Callback(posttask=finished):
        get(graph, list(tasks), num_workers=workers)


def _distributed(spec, table, chunks, done: Done, address: str) -> None:
    # a missing 'sweep' extra is core.extras.MissingExtra: one line with its pip install
    from distributed import Client, as_completed

    try:
        client = Client(address, timeout="5s", set_as_default=False)
    except (OSError, TimeoutError) as exc:
        raise SweepError(
            f"no Dask scheduler answers there ({exc})", argument="scheduler", item=address
        ) from None
    try:
        if not client.scheduler_info().get("workers"):
            client.wait_for_workers(1, timeout=30)
        shared = client.scatter(spec, broadcast=True)
        futures = {}
        for chunk in chunks:
            rows = _rows(table, chunk)
            future = client.submit(evaluate_chunk, shared, rows, pure=False)
            futures[future] = (chunk, rows)
        for future in as_completed(futures, loop=client.loop):
            chunk, rows = futures.pop(future)
            try:
                result = future.result()
            except Exception as exc:  # noqa: BLE001 - the chunk's points record it
                result = failed_chunk(spec, rows, exc)
            done(chunk, result)
    finally:
        client.close()
