"""M(q) and C(q, qd) by composite bodies beside Pinocchio's C++ ``crba`` and
``computeCoriolisMatrix``, in one run (issue 30).

For the KUKA iiwa 14 (MuJoCo Menagerie's MJCF, ``tests/data/menagerie``; Pinocchio reads the
URDF robomodel writes of its chain), the Franka Panda (example-robot-data's URDF, to
``panda_hand``) and the xArm 7 (example-robot-data's URDF), the exported C of
``robomodel export --lang c`` is timed in a C loop beside Pinocchio's C++ in a C++ loop over
the same 1024 states, with the machinery of :mod:`bench_export` (the same loops, checks,
flags and runs): every side is checked on all states first, and the report gives ns per
call of M(q), forward and inverse dynamics (for reference), and the operations of M before
(n Newton–Euler passes, one per column: the kernel plan's fallback) and now; then C(q, qd)
(``NAME_coriolis``, the Christoffel C) beside Pinocchio's ``computeCoriolisMatrix``, with
its operations.

Targets (issue 30), on each arm: M(q) in the C loop ≤ 0.5× Pinocchio's C++ ``crba``; C(q, qd)
in the C loop ≤ 1.0× Pinocchio's C++ ``computeCoriolisMatrix``.

Pinocchio's C++ loop needs Eigen's and urdfdom's headers (``pip install -e ".[bench]"``);
without them the report says so and gives the Python peer only (``pin.crba`` per call,
and ``pin.computeCoriolisMatrix`` per call, beside the compiled model's ``mass_matrix`` and
``coriolis_matrix`` per call and per state in a batch).

Run::

    .venv/bin/python benchmarks/bench_mass.py
    .venv/bin/python benchmarks/bench_mass.py --json mass.json
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import warnings
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import bench_export as bench  # noqa: E402  (beside this script; puts tests/ on the path)
from machine_info import machine  # noqa: E402
from urdf_arms import urdf_path  # noqa: E402

from robomodel.compiled.kernel_plan import Kernel  # noqa: E402
from robomodel.core.files import atomic_write_text  # noqa: E402
from robomodel.core.formatting import to_json  # noqa: E402
from robomodel.description.robot_file import load_robot  # noqa: E402
from robomodel.description.urdf_export import urdf_names, urdf_text  # noqa: E402
from robomodel.symbolic.newton_euler import inverse_dynamics  # noqa: E402

TARGET = 0.5  # M in the exported C's loop over Pinocchio's C++ crba
TARGET_C = 1.0  # C in the exported C's loop over Pinocchio's C++ computeCoriolisMatrix
IIWA = bench.ROOT / "tests/data/menagerie/kuka_iiwa_14/iiwa14.xml"


def robots(tmp: Path) -> list[dict[str, Any]]:
    """The three 7-axis arms, each with the URDF Pinocchio's C++ reads."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the files' own remarks
        iiwa = load_robot(IIWA)
        (tmp / "iiwa14.urdf").write_text(urdf_text(iiwa))
        panda = load_robot(urdf_path("panda-hand"), tip="panda_hand")
        xarm = load_robot(urdf_path("xarm7"))
    return [
        {"name": "iiwa", "label": "KUKA iiwa 14 (7 joints, Menagerie MJCF)", "robot": iiwa,
         "urdf": tmp / "iiwa14.urdf", "joints": list(urdf_names(iiwa).joints)},
        {"name": "panda", "label": "Franka Panda (7 joints, to panda_hand)", "robot": panda,
         "urdf": urdf_path("panda-hand"), "joints": [j.label for j in panda.joints]},
        {"name": "xarm", "label": "UFactory xArm 7 (7 joints, example-robot-data)",
         "robot": xarm, "urdf": urdf_path("xarm7"), "joints": [j.label for j in xarm.joints]},
    ]  # fmt: skip


def column_operations(robot) -> int:
    """Operations of M as n Newton–Euler passes without velocities and gravity (the plan's
    M before the composite-rigid-body kernel)."""
    n = robot.dof
    code = inverse_dynamics(robot, qd=[0] * n, gravity=False, prefix="_m")
    outputs = [(("out", k), e) for k, e in enumerate(code.tau)]
    return n * Kernel(outputs, code.definitions, regroup=False).operations


def coriolis_table(rows: list[dict[str, Any]]) -> dict[str, dict[str, Any]]:
    """Print C(q, qd)'s table (ns per call) and return each arm's verdict on TARGET_C."""
    head = (f"{'arm':<7} {'ops':>5} {'C loop':>7} {'pin C++':>8} {'ratio':>6} {'model':>6} "
            f"{'batch':>6} {'pin py':>7}")  # fmt: skip
    print("\nC(q, qd), ns per call (best of 7 runs); ratio: exported C / Pinocchio's C++ "
          "computeCoriolisMatrix")  # fmt: skip
    print(head)
    print("-" * len(head))
    verdicts = {}
    for row in rows:
        ns = row["ns"]
        c, cxx_ns = ns["c_loop"]["C"], ns.get("pin_cxx", {}).get("C")
        ratio = None if cxx_ns is None else c / cxx_ns
        peer = "—" if cxx_ns is None else f"{cxx_ns:.0f}"
        shown = "—" if ratio is None else f"{ratio:.2f}"
        print(f"{row['robot']:<7} {row['operations']['C']:>5} {c:>7.0f} {peer:>8} {shown:>6} "
              f"{ns['model']['C']:>6.0f} {ns['batch']['C']:>6.0f} "
              f"{ns['pin_python']['C']:>7.0f}")  # fmt: skip
        if ratio is not None:
            verdict = "met" if ratio <= TARGET_C else "MISSED"
            verdicts[row["robot"]] = {"ratio": ratio, "target": TARGET_C, "verdict": verdict}
    return verdicts


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--json", metavar="PATH", help="write the figures as JSON here")
    parser.add_argument("--cxx-include", metavar="DIR", action="append", default=[],
                        help="a folder to search for Eigen's and urdfdom's headers")  # fmt: skip
    args = parser.parse_args(argv)
    cc = os.environ.get("CC", "cc")
    info = machine(numpy=np.__version__, pinocchio=pin.__version__)
    rows, status, cxx = [], 0, None
    with tempfile.TemporaryDirectory(prefix="robomodel-bench-mass-") as name:
        tmp = Path(name)
        (tmp / "loop.cpp").write_text(bench.CXX_LOOP)
        command, cxx_why = bench.cxx_command(tmp / "loop.cpp", tmp / "loop", args.cxx_include)
        compiling = None
        if command is not None:
            bench.say("compiling Pinocchio's C++ loop in the background (g++ -O3) ...")
            compiling = subprocess.Popen(command, stdout=subprocess.PIPE,
                                         stderr=subprocess.STDOUT, text=True)  # fmt: skip
        try:
            specs = robots(tmp)
            prepared = [bench.build(spec, tmp, cc) for spec in specs]
            if compiling is not None:
                log = compiling.communicate()[0].splitlines()
                if compiling.returncode == 0:
                    cxx = tmp / "loop"
                else:
                    first = ([ln for ln in log if "error" in ln] or log or ["?"])[0]
                    cxx_why = f"g++ failed: {first[:200]}"
        finally:
            if compiling is not None and compiling.poll() is None:
                compiling.kill()
        before = [round(v, 2) for v in os.getloadavg()]
        bench.say(f"load before timing: {before}")
        try:
            for built in prepared:
                row = bench.measure(built, cxx)
                row["operations"]["M before"] = column_operations(built["robot"])
                rows.append(row)
        except bench.Disagreement as error:
            print(f"DISAGREEMENT: {error}", file=sys.stderr)
            status = 2
    after = [round(v, 2) for v in os.getloadavg()]
    print(f"machine: {info['processor']}, {info['cpu_count']} CPUs, load {before} before "
          f"timing, {after} after; Python {info['python']}, "
          f"Pinocchio {pin.__version__}")  # fmt: skip
    if cxx is None:
        print(f"Pinocchio's C++ loop: not built ({cxx_why}); Python peer only")
    head = (f"{'arm':<7} {'ops before':>10} {'ops':>5} {'C loop':>7} {'pin C++':>8} "
            f"{'ratio':>6} {'model':>6} {'batch':>6} {'pin py':>7}"
            "  FD ratio  ID ratio")  # fmt: skip
    print("\nM(q), ns per call (best of 7 runs); ratio: exported C / Pinocchio's C++")
    print(head)
    print("-" * len(head))
    verdicts = {}
    for row in rows:
        ns, ops = row["ns"], row["operations"]
        c, cxx_ns = ns["c_loop"]["M"], ns.get("pin_cxx", {}).get("M")
        ratio = None if cxx_ns is None else c / cxx_ns
        others = [
            "—" if "pin_cxx" not in ns else f"{ns['c_loop'][f] / ns['pin_cxx'][f]:.2f}"
            for f in ("FD", "ID")
        ]
        peer = "—" if cxx_ns is None else f"{cxx_ns:.0f}"
        shown = "—" if ratio is None else f"{ratio:.2f}"
        print(f"{row['robot']:<7} {ops['M before']:>10} {ops['M']:>5} {c:>7.0f} "
              f"{peer:>8} {shown:>6} "
              f"{ns['model']['M']:>6.0f} {ns['batch']['M']:>6.0f} {ns['pin_python']['M']:>7.0f}"
              f"  {others[0]:>8}  {others[1]:>8}")  # fmt: skip
        if ratio is not None:
            verdict = "met" if ratio <= TARGET else "MISSED"
            verdicts[row["robot"]] = {"ratio": ratio, "target": TARGET, "verdict": verdict}
    coriolis = coriolis_table(rows)
    for robot, v in verdicts.items():
        print(f"target {robot} M <= {TARGET}x Pinocchio's C++ crba: {v['ratio']:.2f}: "
              f"{v['verdict']}")  # fmt: skip
    for robot, v in coriolis.items():
        print(f"target {robot} C <= {TARGET_C}x Pinocchio's C++ computeCoriolisMatrix: "
              f"{v['ratio']:.2f}: {v['verdict']}")  # fmt: skip
    for row in rows:
        if row["cxx_note"]:
            print(f"{row['robot']}: Pinocchio's C++ loop: {row['cxx_note']}")
    if args.json:
        figures = {"machine": {**info, "load_before": before, "load_after": after},
                   "rows": rows, "targets": verdicts, "targets_coriolis": coriolis,
                   "cxx_note": cxx_why}  # fmt: skip
        atomic_write_text(args.json, to_json(figures))
    return status


if __name__ == "__main__":
    sys.exit(main())
