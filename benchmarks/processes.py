"""Whole processes of this checkout's Python, timed, with a kernel cache of their own (shared
by the benchmarks that measure a first use: bench_build.py, bench_first_use.py)."""

from __future__ import annotations

import subprocess
import sys
import time
from pathlib import Path

from machine_info import machine  # beside this script

ROOT = Path(__file__).resolve().parents[1]
TESTS = ROOT / "tests"  # the random robots, the arms and the Pinocchio builder of the tests


def run_python(args: list[str], cache: str) -> tuple[str, str, float]:
    """``python *args`` in a fresh process with the kernel cache folder ``cache``: its
    stdout, its stderr and its wall time (s, the whole process). This checkout's source,
    whichever robomodel the environment has installed; ``RuntimeError`` with the last line of
    stderr where it fails."""
    env = {"ROBOMODEL_CACHE_DIR": cache, "PATH": "/usr/bin:/bin", "PYTHONPATH": str(ROOT / "src")}
    start = time.perf_counter()
    done = subprocess.run(
        [sys.executable, *args], capture_output=True, text=True, env=env, check=False
    )
    wall = time.perf_counter() - start
    if done.returncode != 0:
        raise RuntimeError(done.stderr.strip().splitlines()[-1] if done.stderr else "failed")
    return done.stdout, done.stderr, wall


def run_code(code: str, cache: str) -> tuple[str, float]:
    """``python -c code`` (see :func:`run_python`): the last line it printed, its wall time."""
    out, _, wall = run_python(["-c", code], cache)
    return out.strip().splitlines()[-1], wall


def header() -> tuple[dict, str]:
    """The machine (:func:`machine_info.machine`) and a line saying it, with the load."""
    info = machine()
    load = f", load {info['load_average']}" if "load_average" in info else ""
    line = f"machine: {info['processor']}, {info['cpu_count']} CPUs{load}; Python {info['python']}"
    return info, line
