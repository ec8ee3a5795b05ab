"""The regressor Y(q, q̇, q̈) per state, beside Pinocchio's ``computeJointTorqueRegressor``.

For mp5, PUMA 560 and the 7-axis Franka Panda (example-robot-data, to its hand) it times, in
µs per state over the same 1000 random states:

* ``compiled``: robomodel's compiled regressor (``compile_regressor``), one state per call;
* ``batch``: the same, one call for all 1000 states (per state);
* ``numeric``: the numeric recursion (``Regressor``, numpy), one state per call;
* ``pin``: ``pin.computeJointTorqueRegressor`` from Python, one state per call
  (its columns are the parameters in Pinocchio's joint frames: the same count, the same
  τ = Y π).

Before timing, each side's Y π is checked against ``pin.rnea`` (friction added) on every
state. Run::

    .venv/bin/python benchmarks/bench_regressor.py [--json FILE]
"""

from __future__ import annotations

import argparse
import sys
import time
import warnings
from pathlib import Path

import numpy as np
import pinocchio as pin
from machine_info import machine  # beside this script

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))

from drives import friction as joint_friction  # noqa: E402
from pinocchio_builder import pinocchio_model  # noqa: E402
from urdf_arms import urdf_path  # noqa: E402

from robomodel.compiled.regressor_module import compile_regressor  # noqa: E402
from robomodel.core.files import atomic_write_text  # noqa: E402
from robomodel.core.formatting import to_json  # noqa: E402
from robomodel.description.robot_file import load_robot  # noqa: E402
from robomodel.numeric.regressor_numeric import Regressor  # noqa: E402


def _best(fn, repeats: int = 5) -> float:
    best = np.inf
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - start)
    return best


def run(robot, label: str) -> dict:
    print(f"{label}: compiling the regressor ...", file=sys.stderr, flush=True)
    start = time.perf_counter()
    compiled = compile_regressor(robot)
    build = time.perf_counter() - start
    numeric = Regressor(robot)
    pm, _ = pinocchio_model(robot)
    pd = pm.createData()
    rng = np.random.default_rng(0)
    count = 1000
    q, qd, qdd = rng.uniform(-1.5, 1.5, (3, count, robot.dof))
    tau = np.array(
        [pin.rnea(pm, pd, q[k], qd[k], qdd[k]) + joint_friction(robot, qd[k]) for k in range(count)]
    )
    worst = 0.0
    for y in (compiled(q, qd, qdd), numeric(q, qd, qdd)):
        worst = max(worst, float(np.max(np.abs(y @ numeric.values - tau))))
    scale = max(1.0, float(np.max(np.abs(tau))))
    assert worst <= 1e-9 * scale, f"{label}: Y pi is off pin.rnea by {worst:.2e}"
    few = 200
    figures = {
        "compiled": _best(lambda: [compiled(q[k], qd[k], qdd[k]) for k in range(count)]) / count,
        "batch": _best(lambda: compiled(q, qd, qdd)) / count,
        "numeric": _best(lambda: [numeric(q[k], qd[k], qdd[k]) for k in range(few)], 3) / few,
        "pin": _best(
            lambda: [
                pin.computeJointTorqueRegressor(pm, pd, q[k], qd[k], qdd[k]) for k in range(count)
            ]
        )
        / count,
    }
    return {
        "robot": label,
        "dof": robot.dof,
        "parameters": numeric.p,
        "backend": compiled.backend,
        "build_s": build,
        "agreement": worst / scale,
        "us_per_state": {k: v * 1e6 for k, v in figures.items()},
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", metavar="FILE", help="write the figures as JSON too")
    args = parser.parse_args()
    warnings.simplefilter("ignore")
    info = machine()
    robots = [
        (load_robot("mp5"), "mp5"),
        (load_robot(ROOT / "examples" / "puma560.toml"), "puma560"),
        (load_robot(urdf_path("panda-hand"), tip="panda_hand"), "panda"),
    ]
    results = [run(r, label) for r, label in robots]
    print(f"machine: {info}")
    print("µs per state; Y π checked against pin.rnea on 1000 states")
    print(f"{'robot':<9}{'n':>3}{'p':>5}{'compiled':>10}{'batch':>8}{'numeric':>9}{'pin':>8}"
          f"{'pin/compiled':>14}{'pin/batch':>11}")  # fmt: skip
    for r in results:
        t = r["us_per_state"]
        print(f"{r['robot']:<9}{r['dof']:>3}{r['parameters']:>5}{t['compiled']:>10.2f}"
              f"{t['batch']:>8.2f}{t['numeric']:>9.0f}{t['pin']:>8.2f}"
              f"{t['pin'] / t['compiled']:>14.2f}{t['pin'] / t['batch']:>11.2f}")  # fmt: skip
    if args.json:
        atomic_write_text(Path(args.json), to_json({"machine": info, "results": results}))


if __name__ == "__main__":
    main()
