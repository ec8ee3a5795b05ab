"""A parameter sweep of mp5 simulations: points per second, beside a scipy + Pinocchio loop.

The sweep (issue 16): mp5 at 10 000 points of a 100 x 100 grid of the gripper's mass
``m5`` (5 to 40 kg) and the arm length ``a4`` (0.2 to 0.5 m), each point a 1 s simulation
from rest under the same forces (``FORCES``: ``10*sin(t)`` N·m on the column, constants on
the others), DOP853 at rtol 1e-10, atol 1e-12, 101 samples kept. One compiled model serves
every point (``compile_model(robot, parameters=["m5", "a4"])``, loaded from the cache or
built before any timing). Points per second, each way the best of ``--repeats`` runs:

* **scipy + Pinocchio** (the peer): a Python loop over 100 of the points spread over the
  grid, each ``scipy.integrate.solve_ivp(method="DOP853")`` with ``pin.aba`` as the
  right-hand side (the forces evaluated in Python) on the Pinocchio model of
  ``tests/pinocchio_builder.py``, built at the point's values (``robot.with_parameters``);
  only the integration is timed, the model building is reported beside it;
* **simulate loop**: :func:`robomodel.studies.simulation.simulate` on ``model.at(p)``, one
  call per point, over 500 points spread over the grid;
* **batched**: :func:`robomodel.studies.batch.simulate_batch`, one call per chunk of 256
  points, in one thread, over every point (the runs alone, no metrics);
* **Dask local, 1 and 2 workers**: the sweep as ``robomodel sweep`` runs it,
  :func:`robomodel.studies.sweep.run_chunks` over every point (chunks of
  :func:`~robomodel.studies.sweep.chunk_size`, each one batch and its metrics); 1 worker
  runs the chunks in this process one after the other, 2 in Dask's threaded scheduler
  (the batch integrator releases the GIL). Not the results folder: no files are written.

``--points N`` takes the first N points of a square grid over the same ranges
(``ceil(sqrt(N))`` values each). Each row of the report also gives the cores this process
used over its best run and those the rest of the machine used meanwhile (``/proc/stat``): on
a machine shared with other work the 2-worker figure is only as good as the second core
was free, and the report says so when others used more than 0.2 of a core.

The ratios are to the scipy + Pinocchio loop, and the scaling is 2 workers over 1. Before
the verdict the final positions are checked: the peer against the batch at its points
(the two integrate the same equations at the same tolerances; robomodel also carries the
drives' work, so their steps differ slightly); the simulate loop and both sweeps against
the batch (the same code in C, so to the last bit). The script exits with status 2 if
any of them differ by more than 1e-5 (rad | m) or a run did not complete. A missed target
does not change the exit status.

Target (issue 16): the sweep on Dask with 2 local workers >= 50 x the scipy + Pinocchio
loop, points per second on this machine.

The compiled model comes from robomodel's normal kernel cache (``ROBOMODEL_CACHE_DIR``, else
the user's cache folder), built there on the first run (seconds).

Run::

    .venv/bin/python benchmarks/bench_sweep.py                      # 10 000 points, ~15 s
    .venv/bin/python benchmarks/bench_sweep.py --points 2000 --json sweep.json
"""

from __future__ import annotations

import argparse
import gc
import math
import os
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import dask
import numpy as np
import pinocchio as pin
import scipy
from scipy.integrate import solve_ivp

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))

from machine_info import machine  # noqa: E402  (beside this script)
from pinocchio_builder import pinocchio_model  # noqa: E402

from robomodel.core.files import atomic_write_text  # noqa: E402
from robomodel.core.formatting import to_json  # noqa: E402
from robomodel.description.robot_file import load_robot  # noqa: E402
from robomodel.studies.batch import simulate_batch  # noqa: E402
from robomodel.studies.simulation import simulate  # noqa: E402
from robomodel.studies.sweep import (  # noqa: E402
    ParameterRange,
    SweepSpec,
    chunk_size,
    chunks,
    model_and_inputs,
    run_chunks,
)

ROBOT = "mp5"
# (name, low, high) of the swept parameters, in the robot file's units (kg, m)
RANGES = (("m5", 5.0, 40.0), ("a4", 0.2, 0.5))
FORCES = ("10*sin(t)", "5", "800", "1", "0")  # N·m | N, joints q1..q5


def forces_at(t: float) -> np.ndarray:
    """``FORCES`` evaluated in Python, for the peer's right-hand side (5,), N·m | N."""
    return np.array([10.0 * math.sin(t), 5.0, 800.0, 1.0, 0.0])


T_END, SAMPLES, RTOL, ATOL = 1.0, 101, 1e-10, 1e-12
PEER_POINTS, SERIAL_POINTS, BATCH = 100, 500, 256
TOLERANCE = 1e-5  # rad | m, on the final positions
TARGET = 50.0  # Dask 2 workers / scipy + Pinocchio, points per second
SHARED = 0.2  # cores that other processes may use before the report warns


class Disagreement(RuntimeError):
    """Two ways of computing the same runs differ beyond ``TOLERANCE``."""


def say(text: str) -> None:
    print(text, file=sys.stderr, flush=True)


def sweep_spec(points: int) -> tuple[SweepSpec, int]:
    """The sweep's spec on a square grid of at least ``points`` points, and its side."""
    side = math.isqrt(points - 1) + 1 if points > 1 else 1
    ranges = tuple(ParameterRange.parse(f"{n}={lo}:{hi}:{side}") for n, lo, hi in RANGES)
    spec = SweepSpec(load_robot(ROBOT), ranges, forces=FORCES, t_end=T_END, samples=SAMPLES,
                     rtol=RTOL, atol=ATOL)  # fmt: skip
    return spec, side


def spread(count: int, k: int) -> np.ndarray:
    """``k`` (at most ``count``) indices spread evenly over ``0..count-1``."""
    return np.unique(np.linspace(0, count - 1, min(k, count)).round().astype(int))


def cpu_seconds() -> tuple[float, float]:
    """CPU time so far of this process (all its threads) and of the whole machine, s (the
    machine's NaN where ``/proc/stat`` is missing)."""
    own = sum(os.times()[:2])
    try:
        with open("/proc/stat") as f:
            ticks = [int(x) for x in f.readline().split()[1:9]]
        busy = (sum(ticks) - ticks[3] - ticks[4]) / os.sysconf("SC_CLK_TCK")  # less idle, I/O
    except (OSError, ValueError, IndexError):
        busy = math.nan
    return own, busy


def best(fn: Callable[[int], Any], repeats: int) -> dict[str, Any]:
    """The shortest of ``repeats`` runs ``fn(0)``, ``fn(1)``, ... (garbage collection off):
    ``seconds``, the cores this process used over it (``cores``) and the cores the rest of
    the machine used meanwhile (``others``), and the last run's result (``out``)."""
    runs, out = [], None
    for r in range(repeats):
        gc.collect()
        gc.disable()
        try:
            own, busy = cpu_seconds()
            start = time.perf_counter()
            out = fn(r)
            wall = time.perf_counter() - start
            own2, busy2 = cpu_seconds()
        finally:
            gc.enable()
        mine = own2 - own
        runs.append((wall, mine / wall, max(busy2 - busy - mine, 0.0) / wall))
    seconds, cores, others = min(runs)
    return {"seconds": seconds, "cores": cores, "others": others, "out": out}


def peer_loop(spec: SweepSpec, params: np.ndarray, repeats: int) -> dict[str, Any]:
    """solve_ivp + pin.aba at each row of ``params``: the integration timed, the models
    built beforehand (and that timed apart)."""
    names = [n for n, _, _ in RANGES]
    start = time.perf_counter()
    models = []
    for p in params:
        values = {k: float(v) for k, v in zip(names, p, strict=True)}
        model, _ = pinocchio_model(spec.robot.with_parameters(values=values))
        models.append((model, model.createData()))
    build = time.perf_counter() - start
    n = spec.robot.dof
    times = np.linspace(0.0, T_END, SAMPLES)

    def loop(_: int) -> list:
        out = []
        for model, data in models:

            def rhs(t, y, model=model, data=data):
                q, v = y[:n], y[n:]
                return np.concatenate([v, pin.aba(model, data, q, v, forces_at(t))])

            out.append(solve_ivp(rhs, (0.0, T_END), np.zeros(2 * n), method="DOP853",
                                 t_eval=times, rtol=RTOL, atol=ATOL))  # fmt: skip
        return out

    timed = best(loop, repeats)
    runs = timed.pop("out")
    if not all(r.success for r in runs):
        raise Disagreement("scipy + Pinocchio: a run failed: " + next(r.message for r in runs))
    return {
        **timed,
        "points": len(params),
        "build_seconds": build,
        "final_q": np.array([r.y[:n, -1] for r in runs]),
        "rhs_evaluations": float(np.mean([r.nfev for r in runs])),
    }


def simulate_loop(model, params: np.ndarray, rows: np.ndarray, repeats: int) -> dict[str, Any]:
    """One :func:`simulate` per point of ``rows`` on the model bound there; each repeat on
    the points next to the last one's (``model.at(p).robot`` is sympy, whose cache would
    make the same points again cheaper than new ones)."""
    count = len(params)

    def loop(r: int) -> tuple[np.ndarray, list]:
        these = (rows + r) % count
        return these, [simulate(model.at(p), list(FORCES), T_END, samples=SAMPLES, rtol=RTOL,
                                atol=ATOL, progress=False) for p in params[these]]  # fmt: skip

    timed = best(loop, repeats)
    these, runs = timed.pop("out")
    return {
        **timed,
        "points": len(rows),
        "rows": these,
        "final_q": np.array([r.q[-1] for r in runs]),
        "status": [r.status for r in runs],
    }


def batched(model, params: np.ndarray, repeats: int) -> dict[str, Any]:
    """``simulate_batch`` over chunks of ``BATCH`` rows of ``params``, in this thread."""
    parts = chunks(len(params), BATCH)

    def loop(_: int) -> list:
        return [simulate_batch(model, list(FORCES), T_END, params=params[c], samples=SAMPLES,
                               rtol=RTOL, atol=ATOL) for c in parts]  # fmt: skip

    timed = best(loop, repeats)
    runs = timed.pop("out")
    raw = [r.raw for r in runs]
    return {
        **timed,
        "points": len(params),
        "final_q": np.vstack([[r.final_q(k) for k in range(len(r))] for r in runs]),
        "status": np.concatenate([x["status"] for x in raw]),
        "rhs_evaluations": np.concatenate([x["nfev"] for x in raw]).astype(float),
        "steps": np.concatenate([x["steps"] for x in raw]).astype(float),
    }


def swept(spec: SweepSpec, table: dict, workers: int, repeats: int) -> dict[str, Any]:
    """The sweep through ``run_chunks`` on the local scheduler with ``workers``."""
    count = len(table["point"])
    size = chunk_size(spec, count, workers)
    parts = chunks(count, size)
    n = spec.robot.dof

    def loop(_: int) -> tuple[np.ndarray, np.ndarray]:
        final = np.full((count, n), np.nan)
        status = np.full(count, "", dtype=object)

        def done(chunk, columns) -> None:
            rows = np.asarray(chunk, dtype=int)
            final[rows] = np.column_stack([columns[f"q{j}_final"] for j in range(1, n + 1)])
            status[rows] = columns["status"]

        run_chunks(spec, table, parts, done, scheduler="local", workers=workers)
        return final, status

    timed = best(loop, repeats)
    final, status = timed.pop("out")
    return {**timed, "points": count, "chunk": size, "chunks": len(parts),
            "final_q": final, "status": status}  # fmt: skip


def check(what: str, got: np.ndarray, reference: np.ndarray) -> float:
    """The largest difference of ``got`` from ``reference``; raises beyond ``TOLERANCE``."""
    worst = float(np.max(np.abs(got - reference)))
    if not worst <= TOLERANCE:
        raise Disagreement(f"{what}: final positions differ by {worst:.3e} (> {TOLERANCE:g})")
    return worst


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--points", type=int, default=10_000,
                        help="points of the sweep (the first of a square grid)")  # fmt: skip
    parser.add_argument("--repeats", type=int, default=3, help="runs of each way (the best)")
    parser.add_argument("--json", metavar="PATH", help="write the figures as JSON here")
    args = parser.parse_args(argv)
    if args.points < 1 or args.repeats < 1:
        parser.error("--points and --repeats must be at least 1")
    info = machine(numpy=np.__version__, scipy=scipy.__version__, pinocchio=pin.__version__,
                   dask=dask.__version__)  # fmt: skip
    spec, side = sweep_spec(args.points)
    start = time.perf_counter()
    model, table = model_and_inputs(spec)  # the compiled model: from the cache, or built now
    load_seconds = time.perf_counter() - start
    table = {k: v[: args.points] for k, v in table.items()}
    count = len(table["point"])
    params = np.column_stack([table[n] for n, _, _ in RANGES])
    # Warm up what a long sweep pays once: the forces' C, Dask's thread pool.
    simulate(model.at(params[0]), list(FORCES), T_END, samples=SAMPLES, progress=False)
    warm = {k: v[:4] for k, v in table.items()}
    run_chunks(spec, warm, chunks(len(warm["point"]), 2), lambda c, r: None, workers=2)
    say(f"{count} points; load before timing: {[round(v, 2) for v in os.getloadavg()]}")

    status, rows = 0, {}
    peer_rows, serial_rows = spread(count, PEER_POINTS), spread(count, SERIAL_POINTS)
    say("scipy + Pinocchio loop ...")
    rows["peer"] = peer_loop(spec, params[peer_rows], args.repeats)
    say("simulate loop ...")
    rows["serial"] = simulate_loop(model, params, serial_rows, args.repeats)
    say("batched ...")
    rows["batched"] = batched(model, params, args.repeats)
    for workers in (1, 2):
        say(f"Dask local, {workers} worker(s) ...")
        rows[f"dask{workers}"] = swept(spec, table, workers, args.repeats)
    after = [round(v, 2) for v in os.getloadavg()]

    ref = rows["batched"]["final_q"]
    agreement = {}
    try:
        incomplete = sum(int(s) != 0 for s in rows["batched"]["status"])
        incomplete += sum(s != "completed" for s in rows["serial"]["status"])
        incomplete += sum(s != "completed" for w in (1, 2) for s in rows[f"dask{w}"]["status"])
        if incomplete:
            raise Disagreement(f"{incomplete} runs did not complete")
        agreement["peer"] = check("scipy + Pinocchio vs batch", rows["peer"]["final_q"],
                                  ref[peer_rows])  # fmt: skip
        agreement["serial"] = check("simulate vs batch", rows["serial"]["final_q"],
                                    ref[rows["serial"]["rows"]])  # fmt: skip
        for w in (1, 2):
            agreement[f"dask{w}"] = check(f"Dask {w} vs batch", rows[f"dask{w}"]["final_q"], ref)
    except Disagreement as error:
        print(f"DISAGREEMENT: {error}", file=sys.stderr)
        status = 2

    rate = {k: r["points"] / r["seconds"] for k, r in rows.items()}
    ratio = {k: v / rate["peer"] for k, v in rate.items()}
    scaling = rate["dask2"] / rate["dask1"]
    load = f", load {info['load_average']} before, {after} after" if "load_average" in info else ""
    print(f"machine: {info['processor']}, {info['cpu_count']} CPUs{load}; Python "
          f"{info['python']}, numpy {np.__version__}, scipy {scipy.__version__}, "
          f"Pinocchio {pin.__version__}, Dask {dask.__version__}")  # fmt: skip
    print(f"sweep: {ROBOT}, {count} points of a {side} x {side} grid of "
          + " x ".join(f"{n} {lo:g}..{hi:g}" for n, lo, hi in RANGES)
          + f"; {T_END:g} s from rest each, forces [{', '.join(FORCES)}]; DOP853 rtol "
          f"{RTOL:g}, atol {ATOL:g}, {SAMPLES} samples; best of {args.repeats}")  # fmt: skip
    peer = rows["peer"]
    print(f"compiled model (m5, a4 at run time) loaded in {load_seconds:.2f} s; Pinocchio "
          f"models built in {1e3 * peer['build_seconds'] / peer['points']:.2f} ms a point "
          "(not in the peer's time)")  # fmt: skip
    labels = {
        "peer": "scipy solve_ivp + pin.aba loop",
        "serial": "robomodel simulate loop",
        "batched": f"batched, one thread ({BATCH}/call)",
        "dask1": f"Dask local, 1 worker ({rows['dask1']['chunk']}/chunk)",
        "dask2": f"Dask local, 2 workers ({rows['dask2']['chunk']}/chunk)",
    }
    print("cores: CPU time over the best run's wall time, this process and the rest of the "
          "machine meanwhile")  # fmt: skip
    print(f"\n{'way':<38}{'points':>7}{'seconds':>9}{'points/s':>10}{'x peer':>8}"
          f"{'cores':>7}{'others':>8}")  # fmt: skip
    for key, label in labels.items():
        r = rows[key]
        print(f"{label:<38}{r['points']:>7}{r['seconds']:>9.3f}{rate[key]:>10.0f}"
              f"{ratio[key]:>8.1f}{r['cores']:>7.2f}{r['others']:>8.2f}")  # fmt: skip
    print(f"\nscaling, Dask 2 workers / 1 worker: {scaling:.2f} x")
    busy = max(r["others"] for r in rows.values())
    if busy > SHARED:
        print(f"NOTE: other processes used up to {busy:.2f} cores during the runs: the "
              "figures, the 2-worker one and the scaling above all, are low by that")  # fmt: skip
    b = rows["batched"]
    print(f"work per run: peer {peer['rhs_evaluations']:.0f} right-hand sides (mean of its "
          f"points); robomodel {b['rhs_evaluations'][peer_rows].mean():.0f} at the same "
          f"points, {b['rhs_evaluations'].mean():.0f} over all ({b['steps'].mean():.1f} "
          "steps)")  # fmt: skip
    if agreement:
        print("final positions vs the batch, largest difference: " + ", ".join(
            f"{labels[k].split(' (')[0]} {v:.1e}" for k, v in agreement.items()))  # fmt: skip
    verdict = "met" if ratio["dask2"] >= TARGET else "MISSED"
    print(f"target: Dask 2 workers >= {TARGET:g} x the scipy + Pinocchio loop: "
          f"{ratio['dask2']:.1f} x, {verdict}")  # fmt: skip
    if args.json:
        figures = {
            "machine": {**info, "load_after": after},
            "sweep": {**spec.describe(), "points": count, "grid_side": side},
            "repeats": args.repeats,
            "model_load_seconds": load_seconds,
            "peer_build_seconds": peer["build_seconds"],
            "ways": {
                k: {
                    "label": labels[k],
                    "points": r["points"],
                    "seconds": r["seconds"],
                    "points_per_second": rate[k],
                    "ratio_to_peer": ratio[k],
                    "cores": r["cores"],
                    "other_cores": r["others"],
                    **({"chunk": r["chunk"]} if "chunk" in r else {}),
                }
                for k, r in rows.items()
            },  # fmt: skip
            "scaling_2_over_1": scaling,
            "agreement": agreement,
            "target": {"ratio": ratio["dask2"], "target": TARGET, "verdict": verdict},
            "status": status,
        }
        atomic_write_text(args.json, to_json(figures))
        print(f"figures written to {args.json}")
    return status


if __name__ == "__main__":
    sys.exit(main())
