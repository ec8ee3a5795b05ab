"""``robomodel sweep --scheduler tcp://...`` on a real Dask ``distributed`` cluster.

A scheduler and two single-threaded workers are started as subprocesses on 127.0.0.1 (the
``dask`` command of this Python's environment), with the test session's kernel cache. A
sweep run on them must give the same results, bit for bit, as the same sweep run locally,
and its tasks must have run on the cluster's workers (the scheduler's task stream says
where). An address where no scheduler listens is a user error: exit status 2, one line.
"""

from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

# A dependency of robomodel: imported, never skipped (a missing one is a failure).
import distributed
import numpy as np
import pytest
from cli_runner import run_cli
from distributed import get_task_stream

from robomodel.studies.sweep.run import read_results

# A real cluster of three processes and whole sweeps, ~25 s (10 s of it the client's connect
# timeout on an address where nothing listens).
pytestmark = pytest.mark.slow

# The forces sweep: 4 x 3 = 12 points of the seed robot, 0.5 s each.
FORCES_SWEEP = ["sweep", "mp5", "--param", "m5=5:40:4", "--param", "a4=0.2:0.5:3",
                "--forces", "10*sin(t),5,800,sin(3*t),0", "--t-end", "0.5",
                "--samples", "21", "--no-progress"]  # fmt: skip
# The reach sweep: 2 payloads x 2 targets = 4 points.
REACH_SWEEP = ["sweep", "mp5", "--param", "payload=0:5:2", "--reach", "0.3,0.2,0.9",
               "--reach", "0.2,-0.2,1.0", "--t-end", "1", "--samples", "51",
               "--no-progress"]  # fmt: skip
TEXT_COLUMNS = ("status", "message")
START_TIMEOUT = 60.0  # s, for the scheduler to write its file and the workers to connect


def _stop(proc: subprocess.Popen) -> None:
    """Terminate a process this module started (its own session), kill it if it lingers."""
    if proc.poll() is not None:
        return
    proc.terminate()
    try:
        proc.wait(timeout=10)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)  # its own process group: only what it started
        proc.wait(timeout=10)


def _scheduler_address(path: Path, proc: subprocess.Popen) -> str:
    """The address the scheduler wrote to its scheduler file, once it is there."""
    deadline = time.monotonic() + START_TIMEOUT
    while time.monotonic() < deadline:
        if proc.poll() is not None:
            raise RuntimeError(f"the dask scheduler exited with status {proc.returncode}")
        try:
            return json.loads(path.read_text())["address"]
        except (OSError, ValueError, KeyError):  # not written yet, or half written
            time.sleep(0.1)
    raise RuntimeError(f"the dask scheduler wrote no {path.name} in {START_TIMEOUT:.0f} s")


@pytest.fixture(scope="module")
def cluster(tmp_path_factory, isolated_kernel_cache) -> Iterator[tuple[str, object]]:
    """A scheduler and two workers (one thread each) on 127.0.0.1; yields the scheduler's
    address and a client of it. Every process is stopped afterwards, whatever happened."""
    folder = tmp_path_factory.mktemp("dask-cluster")
    scheduler_file = folder / "scheduler.json"
    dask = str(Path(sys.executable).parent / "dask")
    # The workers build the sweep's model: they must use this session's kernel cache, not
    # the user's (and Dask's scratch space stays in the test's folder).
    env = {**os.environ, "ROBOMODEL_CACHE_DIR": str(isolated_kernel_cache)}
    logs = []
    procs: list[subprocess.Popen] = []
    client = None

    def start(name: str, args: list[str]) -> subprocess.Popen:
        log = open(folder / f"{name}.log", "wb")  # noqa: SIM115 - closed in finally
        logs.append(log)
        proc = subprocess.Popen([dask, *args], env=env, cwd=folder, stdout=log,
                                stderr=subprocess.STDOUT, start_new_session=True)  # fmt: skip
        procs.append(proc)
        return proc

    try:
        scheduler = start("scheduler", ["scheduler", "--host", "127.0.0.1", "--port", "0",
                                        "--no-dashboard", "--scheduler-file",
                                        str(scheduler_file)])  # fmt: skip
        address = _scheduler_address(scheduler_file, scheduler)
        for k in range(2):
            start(f"worker-{k}", ["worker", "--scheduler-file", str(scheduler_file),
                                  "--nworkers", "1", "--nthreads", "1", "--no-dashboard",
                                  "--no-nanny", "--local-directory",
                                  str(folder / f"scratch-{k}")])  # fmt: skip
        client = distributed.Client(address, timeout="30s", set_as_default=False)
        try:
            client.wait_for_workers(2, timeout=START_TIMEOUT)
        except TimeoutError:
            text = "\n".join((folder / f"{p}.log").read_text(errors="replace")
                             for p in ("scheduler", "worker-0", "worker-1"))  # fmt: skip
            raise RuntimeError(f"the two dask workers did not connect:\n{text}") from None
        yield address, client
    finally:
        if client is not None:
            client.close()
        for proc in reversed(procs):  # the workers first, then the scheduler
            _stop(proc)
        for log in logs:
            log.close()


def _sweep(args: list[str], out: Path, *where: str) -> dict[str, np.ndarray]:
    """Run ``robomodel sweep`` in this process into ``out``; its results' columns."""
    status, _, err = run_cli(*args, "--out", out, *where)
    assert status == 0, f"robomodel {' '.join(args)} {' '.join(where)} exited {status}: {err}"
    return read_results(out / "results.parquet")


def _assert_same(got: dict[str, np.ndarray], want: dict[str, np.ndarray], what: str) -> None:
    """The same columns, the numbers bitwise equal (the runs are, by design), the text
    columns equal."""
    assert list(got) == list(want), what
    for name in want:
        if name in TEXT_COLUMNS:
            assert list(got[name]) == list(want[name]), f"{what}: column {name}"
        else:
            assert got[name].dtype == want[name].dtype, f"{what}: column {name}"
            assert np.array_equal(got[name], want[name], equal_nan=True), (
                f"{what}: column {name} differs by up to "
                f"{np.nanmax(np.abs(got[name] - want[name]))}"
            )


def _assert_ran_on_cluster(stream: list[dict], client, *, at_least: int) -> None:
    """The scheduler's task stream holds at least ``at_least`` sweep tasks (one per chunk),
    each run without error by a worker of the cluster."""
    tasks = [t for t in stream if str(t["key"]).startswith("evaluate_chunk")]
    assert len(tasks) >= at_least, stream
    workers = set(client.scheduler_info()["workers"])
    assert {t["worker"] for t in tasks} <= workers, (tasks, workers)
    assert {t["status"] for t in tasks} == {"OK"}, tasks


def test_forces_sweep_on_cluster_equals_local(cluster, tmp_path):
    address, client = cluster
    with get_task_stream(client) as stream:
        dist = _sweep(FORCES_SWEEP, tmp_path / "dist", "--scheduler", address)
    local2 = _sweep(FORCES_SWEEP, tmp_path / "local2", "--workers", "2")
    local1 = _sweep(FORCES_SWEEP, tmp_path / "local1", "--workers", "1")

    # Every point, once, in order, each simulated to its end.
    np.testing.assert_array_equal(dist["point"], np.arange(12))
    assert set(dist["status"]) == {"completed"}, set(dist["message"])
    assert {"m5", "a4", "q3_final"} <= set(dist)
    _assert_same(dist, local1, "cluster vs --workers 1")
    _assert_same(local2, local1, "--workers 2 vs --workers 1")

    # The chunks (several: 12 points over the cluster) ran as tasks on the cluster's
    # workers. Which worker takes which is Dask's choice: with the model in the disk cache a
    # chunk takes milliseconds and one worker may well take them all, so that is not
    # asserted. (Nor is "robomodel.studies.sweep.points in the worker's sys.modules": the
    # sweep scattered to every worker imports it there before any chunk runs.)
    _assert_ran_on_cluster(stream.data, client, at_least=2)


def test_reach_sweep_on_cluster_equals_local(cluster, tmp_path):
    address, client = cluster
    with get_task_stream(client) as stream:
        dist = _sweep(REACH_SWEEP, tmp_path / "dist", "--scheduler", address)
    local = _sweep(REACH_SWEEP, tmp_path / "local", "--workers", "1")

    np.testing.assert_array_equal(dist["point"], np.arange(4))
    np.testing.assert_array_equal(np.sort(dist["payload"]), [0.0, 0.0, 5.0, 5.0])
    assert set(dist["status"]) <= {"reached", "unreachable"}, set(dist["message"])
    assert "reached" in set(dist["status"])
    _assert_same(dist, local, "cluster vs --workers 1")
    _assert_ran_on_cluster(stream.data, client, at_least=2)


def test_no_scheduler_at_address_is_a_user_error(tmp_path):
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    address = f"tcp://127.0.0.1:{port}"  # closed again: nothing listens there
    start = time.monotonic()
    status, _, err = run_cli(*FORCES_SWEEP, "--out", tmp_path / "none", "--scheduler", address)
    seconds = time.monotonic() - start
    assert status == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("robomodel: error:"), err
    assert address in lines[0], err
    assert "Traceback" not in err
    # The client gives up after its 10 s connect timeout, plus building the model.
    assert seconds < 60, f"{seconds:.1f} s to give up on {address}"
