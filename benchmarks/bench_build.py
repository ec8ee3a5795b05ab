"""First-build benchmark: from a robot file to the first forward dynamics, cold, beside Pinocchio.

For the robots users have — public DH tables with decimal angles (``examples/``: PUMA 560,
the Stanford arm, KUKA KR5, ABB IRB 140), a random 7-link robot with arbitrary
full-precision angles, and the paper's mp5 — each case runs in a fresh process with a kernel
cache that holds nothing of the robot. It does hold the runtime (the integrator and the
bindings every robot shares, :mod:`robomodel.compiled.runtime`): that is built once per
robomodel version, not per robot, so it is built first, in a process of its own, and its
time and size are reported on a line of their own. Each case reports:

* ``derive+codegen``: the symbolic model and the C source (s);
* ``compile``: the rest of the build, mostly the C compiler (s); ``C KiB``: the size of
  the generated source of the robot's module (its kernels and their table);
* ``derive``: the readable model, as ``robomodel derive`` prints it (s), and its size;
* ``first FD``: the whole cold process, file to the first ``forward_dynamics`` result (s);
* ``cached``: the whole process of a second run: load the robot, the kernels from the cache,
  and the first ``forward_dynamics`` (s);
* ``pin``: the whole process of Pinocchio building the same model and answering its first
  ``aba`` (s), and the ratio ours / Pinocchio's for the cold and the cached process.

Targets (issue 11): a 7-link decimal robot, file to first FD <= 15 s; a second run <= 2 s;
the C of a 7-axis arm <= 200 KiB; ``derive`` of PUMA 560 <= 10 s, of a random 7-link robot
<= 30 s.

Run::

    .venv/bin/python benchmarks/bench_build.py
    .venv/bin/python benchmarks/bench_build.py --json build.json
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
import tempfile
from pathlib import Path

from processes import ROOT, TESTS, header, run_code  # beside this script

from robomodel.core.files import atomic_write_text
from robomodel.core.formatting import to_json

EXAMPLES = ROOT / "examples"
CASES = [
    ("puma560 (DH)", f"load_robot({str(EXAMPLES / 'puma560.toml')!r})"),
    ("stanford (DH, RRPRRR)", f"load_robot({str(EXAMPLES / 'stanford.toml')!r})"),
    ("kr5 (DH)", f"load_robot({str(EXAMPLES / 'kr5.toml')!r})"),
    ("irb140 (DH)", f"load_robot({str(EXAMPLES / 'irb140.toml')!r})"),
    ("random 7-link, arbitrary angles", "random_robot(22, 7, digits=None)"),
    ("7-link Rz/Ry chain, no fixed rot.", "chain_robot(7)"),
    ("6-axis, exact π/2 wrist", "wrist_arm()"),
    # UR arms as their DH tables are written (alpha = pi/2, exactly; examples/ur*_dh.toml)
    ("UR3 (DH, exact π/2)", f"load_robot({str(EXAMPLES / 'ur3_dh.toml')!r})"),
    ("UR5 (DH, exact π/2)", f"load_robot({str(EXAMPLES / 'ur5_dh.toml')!r})"),
    ("UR10 (DH, exact π/2)", f"load_robot({str(EXAMPLES / 'ur10_dh.toml')!r})"),
    ("mp5 (catalog)", "load_robot('mp5')"),
]
TARGET_FIRST, TARGET_CACHED, TARGET_KIB = 15.0, 2.0, 200.0

OURS = """
import time, json, sys
t0 = time.perf_counter()
sys.path.insert(0, {tests!r})
import numpy as np
from robots import chain_robot, random_robot, wrist_arm
from robomodel.description.robot_file import load_robot
from robomodel.compiled.model import compile_model
robot = {make}
t1 = time.perf_counter()
model = compile_model(robot)
n = robot.dof
model.forward_dynamics(np.zeros(n), np.zeros(n), np.zeros(n))
t2 = time.perf_counter()
print(json.dumps({{"load": t1 - t0, "build": t2 - t1, "mode": model.info.simplify}}))
"""

GENERATE = """
import time, json, sys
sys.path.insert(0, {tests!r})
from robots import chain_robot, random_robot, wrist_arm
from robomodel.description.robot_file import load_robot
from robomodel.symbolic.lagrange import SymbolicModel
from robomodel.compiled import codegen
from robomodel.symbolic.printing import render
robot = {make}
t0 = time.perf_counter()
source = codegen.module_source(SymbolicModel(robot), "_probe")
t1 = time.perf_counter()
text = render(SymbolicModel(robot), "text")  # what `robomodel derive` prints
t2 = time.perf_counter()
print(json.dumps({{"derive_codegen": t1 - t0, "bytes": len(source), "derive_printed": t2 - t1,
                  "printed_bytes": len(text)}}))
"""

CACHED = """
import time, sys
t0 = time.perf_counter()
sys.path.insert(0, {tests!r})
import numpy as np
from robots import chain_robot, random_robot, wrist_arm
from robomodel.description.robot_file import load_robot
from robomodel.compiled.model import compile_model
robot = {make}
model = compile_model(robot)
assert model.info.from_cache
n = robot.dof
model.forward_dynamics(np.zeros(n), np.zeros(n), np.zeros(n))
print(time.perf_counter() - t0)
"""

RUNTIME = """
import time, json
t0 = time.perf_counter()
from robomodel.compiled.codegen import runtime_source
from robomodel.compiled.runtime import runtime_module
runtime_module()
print(json.dumps({"seconds": time.perf_counter() - t0, "bytes": len(runtime_source("_x"))}))
"""

PEER = """
import time, sys
t0 = time.perf_counter()
sys.path.insert(0, {tests!r})
import numpy as np
import pinocchio as pin
from robots import chain_robot, random_robot, wrist_arm
from pinocchio_builder import pinocchio_model
from robomodel.description.robot_file import load_robot
robot = {make}
pm, _ = pinocchio_model(robot)
pd = pm.createData()
n = robot.dof
pin.aba(pm, pd, np.zeros(n), np.zeros(n), np.zeros(n))
print(time.perf_counter() - t0)
"""


def bench(label: str, make: str, runtime: str) -> dict:
    """One robot's case, in a cache holding only the runtime (copied from ``runtime``)."""
    with tempfile.TemporaryDirectory(prefix="robomodel-bench-") as cache:
        shutil.copytree(runtime, cache, dirs_exist_ok=True)
        out, first_fd = run_code(OURS.format(tests=str(TESTS), make=make), cache)
        built = json.loads(out)
        _, cached = run_code(CACHED.format(tests=str(TESTS), make=make), cache)
        out, _ = run_code(GENERATE.format(tests=str(TESTS), make=make), cache)
        generated = json.loads(out)
    _, peer = run_code(PEER.format(tests=str(TESTS), make=make), tempfile.gettempdir())
    return {
        "robot": label,
        "form": built["mode"],
        "derive_codegen_s": generated["derive_codegen"],
        # the build less its derivation and generation, timed alone in another process
        "compile_s": max(built["build"] - generated["derive_codegen"], 0.0),
        "c_kib": generated["bytes"] / 1024,
        "derive_printed_s": generated["derive_printed"],
        "printed_kib": generated["printed_bytes"] / 1024,
        "first_fd_s": first_fd,
        "cached_s": cached,
        "pinocchio_s": peer,
        "ratio_first": first_fd / peer,
        "ratio_cached": cached / peer,
    }


def _cases(runtime: str) -> list[dict]:
    """Every case of :data:`CASES`, printed as it finishes."""
    head = (
        f"{'robot':<34} {'form':<8} {'derive+gen':>10} {'compile':>8} {'C KiB':>7} "
        f"{'derive':>7} "
        f"{'first FD':>9} {'cached':>7} {'pin':>6} {'first/pin':>10} {'cached/pin':>10}"
    )
    print(head)
    print("-" * len(head))
    rows = []
    for label, make in CASES:
        r = bench(label, make, runtime)
        rows.append(r)
        print(
            f"{r['robot']:<34} {r['form']:<8} {r['derive_codegen_s']:>10.2f} "
            f"{r['compile_s']:>8.2f} {r['c_kib']:>7.0f} {r['derive_printed_s']:>7.2f} "
            f"{r['first_fd_s']:>9.2f} "
            f"{r['cached_s']:>7.2f} {r['pinocchio_s']:>6.2f} {r['ratio_first']:>10.1f} "
            f"{r['ratio_cached']:>10.1f}",
            flush=True,
        )
    return rows


def _compare(rows: list[dict], baseline: list[dict]) -> None:
    """Each robot's C size and compile time as a fraction of ``baseline``'s (issue 22: the
    7-axis arm's C <= 60 %, its compile time <= 50 % of the module that carried the
    runtime)."""
    before = {r["robot"]: r for r in baseline}
    print("\nbeside the baseline:   C KiB now/before   compile now/before")
    for r in rows:
        b = before.get(r["robot"])
        if b is None:
            continue
        size, seconds = r["c_kib"] / b["c_kib"], r["compile_s"] / max(b["compile_s"], 1e-9)
        print(f"  {r['robot']:<34} {size:>8.0%} {seconds:>18.0%}")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--json", metavar="PATH", help="write the results as JSON here")
    parser.add_argument(
        "--baseline",
        metavar="PATH",
        help="the --json of another run (another version, measured beside this one): "
        "print each robot's C size and compile time as a fraction of its",
    )
    args = parser.parse_args(argv)
    info, line = header()
    print(line)
    print("every case in fresh processes, a kernel cache with nothing of the robot; times in s")
    with tempfile.TemporaryDirectory(prefix="robomodel-bench-runtime-") as runtime:
        out, wall = run_code(RUNTIME, runtime)
        built = json.loads(out)
        print(
            f"runtime (integrator and bindings, once per version): {built['bytes'] / 1024:.0f} "
            f"KiB of C, built in {built['seconds']:.2f} s ({wall:.2f} s with the process)"
        )
        rows = _cases(runtime)
    runtime_row = {"c_kib": built["bytes"] / 1024, "build_s": built["seconds"], "process_s": wall}
    if args.baseline:
        _compare(rows, json.loads(Path(args.baseline).read_text(encoding="utf-8"))["rows"])
    seven = next(r for r in rows if r["robot"].startswith("random 7"))
    checks = {
        "7-link file to first FD": (seven["first_fd_s"], TARGET_FIRST, "s"),
        "second dynamics (cached), worst robot": (
            max(r["cached_s"] for r in rows),
            TARGET_CACHED,
            "s",
        ),
        "C of the 7-axis arm": (seven["c_kib"], TARGET_KIB, "KiB"),
        "derive of PUMA 560": (rows[0]["derive_printed_s"], 10.0, "s"),
        "derive of the random 7-link robot": (seven["derive_printed_s"], 30.0, "s"),
    }
    print()
    for name, (value, target, unit) in checks.items():
        verdict = "met" if value <= target else "MISSED"
        print(f"target {name}: {value:.2f} {unit} (target <= {target:g} {unit}): {verdict}")
    if args.json:
        atomic_write_text(
            args.json, to_json({"machine": info, "runtime": runtime_row, "rows": rows})
        )
        print(f"figures written to {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
