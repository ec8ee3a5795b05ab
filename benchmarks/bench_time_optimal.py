"""The fastest motion along a path: robomodel's TOPP-RA beside toppra's, in the same run (issue 28).

Each case is a straight joint-space path between two seeded random configurations, with the
same force and velocity limits and the same grid (400 intervals) for both; toppra's torque
constraint calls robomodel's compiled inverse dynamics (the same model: what is timed is
the parameterisation, not the dynamics). Friction is off, as toppra has no viscous term.
Figures are the best of 7 runs, ms; the ratio is ours / toppra's (target: ≤ 1). Then the
free-path optimum of the 7-axis Panda, once, graph and solver together (target: ≤ 10 s).

Run::

    .venv/bin/python benchmarks/bench_time_optimal.py [--json time_optimal.json]
"""

from __future__ import annotations

import argparse
import sys
import time
import warnings
from dataclasses import replace
from pathlib import Path

import numpy as np
import sympy as sp
from processes import ROOT, TESTS, header  # beside this script

from robomodel.compiled.model import compile_model
from robomodel.core.files import atomic_write_text
from robomodel.core.formatting import to_json
from robomodel.description.robot_file import load_robot
from robomodel.studies.time_optimal import JointPath, time_optimal

sys.path.insert(0, str(TESTS))
from urdf_arms import ARMS, robots_folder  # noqa: E402  (the tests' list of arms)

GRID = 400
REPEATS = 7


def _frictionless(robot):
    zero = sp.Integer(0)
    links = tuple(
        replace(link, joint=replace(link.joint, viscous=zero, coulomb=zero)) for link in robot.links
    )
    return replace(robot, links=links)


def _cases() -> list[tuple[str, object, float, float]]:
    """(label, robot, force limit N·m, velocity limit rad/s)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        cases = [
            ("puma560", load_robot(ROOT / "examples" / "puma560.toml"), 50.0, 2.0),
            ("ur5 (examples)", load_robot(ROOT / "examples" / "ur5.toml"), 150.0, 3.15),
        ]
        path, tip = ARMS["panda-hand"]
        urdf = robots_folder() / path
        if urdf.is_file():
            cases.append(("panda (URDF)", load_robot(urdf, tip=tip), 87.0, 2.175))
    return [(label, _frictionless(robot), f, v) for label, robot, f, v in cases]


def _best(run) -> tuple[float, object]:
    best, out = float("inf"), None
    for _ in range(REPEATS):
        start = time.perf_counter()
        out = run()
        best = min(best, time.perf_counter() - start)
    return best * 1e3, out


def _toppra(model, q0, q1, force, velocity):
    import toppra
    import toppra.algorithm as algo
    import toppra.constraint as constraint

    toppra.setup_logging("WARNING")
    s = np.linspace(0.0, 1.0, 5)
    path = toppra.SplineInterpolator(s, q0 + s[:, None] * (q1 - q0))

    def run():
        limits = [
            constraint.JointVelocityConstraint(np.vstack([-velocity, velocity]).T),
            constraint.JointTorqueConstraint(
                lambda q, qd, qdd: model.inverse_dynamics(q, qd, qdd),
                np.vstack([-force, force]).T,
                np.zeros(len(q0)),
            ),
        ]
        problem = algo.TOPPRA(
            limits,
            path,
            gridpoints=np.linspace(0, 1, GRID + 1),
            parametrizer="ParametrizeConstAccel",
        )
        return problem.compute_trajectory(0, 0).duration

    return run


def _free_path() -> dict | None:
    """The free-path optimum of the 7-axis Panda (its URDF's limits, friction as it is)."""
    try:
        import casadi  # noqa: F401
    except ImportError:
        print("- free path: not measured (casadi is not installed)")
        return None
    from robomodel.export.casadi_code import casadi_functions
    from robomodel.studies.time_optimal_free import free_time_optimal

    path, tip = ARMS["panda-hand"]
    urdf = robots_folder() / path
    if not urdf.is_file():
        return None
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        robot = load_robot(urdf, tip=tip)
    model = compile_model(robot)
    q0 = np.array([0.0, -0.4, 0.0, -2.0, 0.0, 1.6, 0.8])
    q1 = np.array([1.0, 0.3, -0.5, -1.2, 0.6, 2.2, -0.3])
    start = time.perf_counter()
    functions = casadi_functions(robot)
    graph = time.perf_counter() - start
    best = free_time_optimal(model, q0, q1, functions=functions)
    return {
        "robot": "panda (URDF)",
        "joints": model.n,
        "seconds": time.perf_counter() - start,
        "graph_s": graph,
        "ipopt_s": best.seconds,
        "duration_s": best.duration,
        "line_s": best.path_duration,
        "converged": best.converged,
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", type=Path, help="also write the figures as JSON")
    args = parser.parse_args(argv)
    info, line = header()
    print(line)
    rows = []
    for label, robot, force, velocity in _cases():
        model = compile_model(robot)
        rng = np.random.default_rng(28)
        q0, q1 = rng.uniform(-1, 1, (2, model.n))
        f, v = np.full(model.n, force), np.full(model.n, velocity)
        path = JointPath.line(q0, q1)
        ours_ms, best = _best(
            lambda m=model, p=path, f=f, v=v: time_optimal(m, p, force=f, velocity=v, grid=GRID)
        )
        peer_ms, duration = _best(_toppra(model, q0, q1, f, v))
        rows.append(
            {
                "robot": label,
                "joints": model.n,
                "ours_ms": ours_ms,
                "toppra_ms": peer_ms,
                "ratio": ours_ms / peer_ms,
                "duration_s": best.duration,
                "toppra_duration_s": float(duration),
                "duration_difference_percent": 100 * (best.duration / duration - 1),
            }
        )
        r = rows[-1]
        print(
            f"{label:<16} {r['joints']} joints: ours {ours_ms:7.2f} ms, toppra {peer_ms:7.2f} ms "
            f"(ratio {r['ratio']:.3f}); durations {best.duration:.5f} s vs {duration:.5f} s "
            f"({r['duration_difference_percent']:+.3f} %)"
        )
    met = sum(r["ratio"] <= 1.0 for r in rows)
    print(f"- path level <= toppra's time: met for {met} of {len(rows)} arms")
    free = _free_path()
    if free is not None:
        print(
            f"- free path, {free['robot']} ({free['joints']} joints): {free['seconds']:.2f} s "
            f"(CasADi graph {free['graph_s']:.2f} s, IPOPT {free['ipopt_s']:.2f} s), "
            f"{free['duration_s']:.4f} s against the joint line's {free['line_s']:.4f} s "
            f"(target: <= 10 s)"
        )
    if args.json:
        atomic_write_text(args.json, to_json({"machine": info, "rows": rows, "free": free}))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
