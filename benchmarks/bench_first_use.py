"""First use of a real arm, from its file to the answer, beside Pinocchio (issue 23).

Every figure is a whole process, started the way a user starts one, with a kernel cache of
its own that is empty (the runtime included: its build runs in a background thread while
the robot is derived, :mod:`robomodel.compiled.runtime`):

* ``FD cold``: ``robomodel dynamics FILE --q 0,... --tau 0,... --json``, the file to the
  first forward dynamics (M, C, g, h and q̈ printed) with nothing cached (s);
* ``FD cached``: the same command again, the kernels in the cache (best of 3, s);
* ``fk cold``: ``robomodel fk FILE --q 0.1,... --json`` with an empty cache (best of 3, s);
* ``pin``: Pinocchio's process reading the same robot (the URDF itself; for a robot file,
  the URDF that ``robomodel export-urdf`` writes of it, written beforehand) and answering
  its first ``aba`` (best of 3, s); each ratio is ours / Pinocchio's.

The arms: example-robot-data's URDFs that ``tests/urdf_arms.py`` names (UR3/5/10, Panda,
xArm 7, Kinova, Z1), MuJoCo Menagerie's MJCF files that ``tests/mjcf_arms.py`` names (Panda,
FR3, UR5e, xArm 7, Gen3, iiwa 14: Pinocchio reads the URDF robomodel writes of the chain),
``examples/`` (PUMA 560, the Stanford arm, KUKA KR5, ABB IRB 140, the
imported UR5), and UR3/UR5/UR10 as Universal Robots publish their standard DH tables, with
exact ``pi/2`` (``examples/ur*_dh.toml``). Targets: FD cold <= 4x Pinocchio's process, FD
cached <= 1.0x, fk cold <= 1.5x.

Run::

    .venv/bin/python benchmarks/bench_first_use.py            # every arm
    .venv/bin/python benchmarks/bench_first_use.py --quick    # four arms
    .venv/bin/python benchmarks/bench_first_use.py --json first_use.json
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import tempfile
from pathlib import Path

from processes import ROOT, TESTS, header, run_code, run_python  # beside this script

from robomodel.core.files import atomic_write_text
from robomodel.core.formatting import to_json

sys.path.insert(0, str(TESTS))
from mjcf_arms import ARMS as MJCF  # noqa: E402  (MuJoCo Menagerie's arms)
from mjcf_arms import arm_path  # noqa: E402
from urdf_arms import ARMS, robots_folder  # noqa: E402  (the tests' list of arms)

EXAMPLES = ROOT / "examples"
URDF_ARMS = ["ur3", "ur5", "ur10", "panda-hand", "xarm7", "kinova", "z1"]
MJCF_ARMS = ["panda", "fr3", "ur5e", "xarm7", "gen3", "iiwa14"]
FILES = ["puma560", "stanford", "kr5", "irb140", "ur5", "ur3_dh", "ur5_dh", "ur10_dh"]
QUICK = {"urdf ur5", "urdf panda-hand", "mjcf panda", "puma560", "ur5_dh"}
TARGETS = {"cold": 4.0, "cached": 1.0, "fk": 1.5}
REPEATS = 3

PEER = """
import numpy as np
import pinocchio as pin
full = pin.buildModelFromUrdf({urdf!r})
labels = {labels!r}
lock = [i for i in range(1, full.njoints) if labels is not None and full.names[i] not in labels]
model = pin.buildReducedModel(full, lock, pin.neutral(full)) if lock else full
data = model.createData()
pin.aba(model, data, pin.neutral(model), np.zeros(model.nv), np.zeros(model.nv))
"""

LABELS = """
import json
from robomodel.description.robot_file import load_robot
robot = load_robot({path!r}, tip={tip!r}) if {tip!r} else load_robot({path!r})
print(json.dumps({{"dof": robot.dof, "labels": [j.label for j in robot.joints]}}))
"""


def _cases(quick: bool) -> list[dict]:
    """Each arm: its label, the file and the ``--tip`` robomodel reads, the URDF Pinocchio
    reads (``None``: written from the robot file by export-urdf)."""
    folder = robots_folder() if any(a in ARMS for a in URDF_ARMS) else None
    cases = []
    for arm in URDF_ARMS:
        path = folder / ARMS[arm][0]
        if path.is_file():
            cases.append({"robot": f"urdf {arm}", "file": path, "tip": ARMS[arm][1]})
    for arm in MJCF_ARMS:
        if arm in MJCF:
            cases.append({"robot": f"mjcf {arm}", "file": arm_path(arm), "tip": MJCF[arm].tip})
    for name in FILES:
        cases.append({"robot": name, "file": EXAMPLES / f"{name}.toml", "tip": None})
    return [c for c in cases if not quick or c["robot"] in QUICK]


def _cli(case: dict, *words: str) -> list[str]:
    tip = ["--tip", case["tip"]] if case["tip"] else []
    return ["-m", "robomodel.cli", words[0], str(case["file"]), *tip, *words[1:]]


def _best(args: list[str], cache: str) -> float:
    return min(run_python(args, cache)[2] for _ in range(REPEATS))


def bench(case: dict, scratch: Path) -> dict:
    """One arm's figures (see the module's text), each process in a fresh cache folder."""
    out, _ = run_code(LABELS.format(path=str(case["file"]), tip=case["tip"]), str(scratch))
    info = json.loads(out)
    n = info["dof"]
    zeros, q = ",".join(["0"] * n), ",".join(f"{0.1 * (i + 1):g}" for i in range(n))
    urdf, labels = str(case["file"]), info["labels"]
    if case["file"].suffix != ".urdf":  # Pinocchio reads the robot as robomodel writes it
        urdf = str(scratch / f"{case['file'].stem}.urdf")
        run_python(_cli(case, "export-urdf", "-o", urdf), str(scratch))
        labels = None
    dynamics = _cli(case, "dynamics", "--q", zeros, "--tau", zeros, "--json")
    with tempfile.TemporaryDirectory(dir=scratch) as cache:
        out, err, cold = run_python(dynamics, cache)
        cached = _best(dynamics, cache)
        entry = next(p for p in Path(cache).glob("_robomodel_*.json") if "runtime" not in p.name)
        form = json.loads(entry.read_text(encoding="utf-8")).get("simplify", "?")
    fk = []
    for _ in range(REPEATS):
        with tempfile.TemporaryDirectory(dir=scratch) as cache:
            fk.append(run_python(_cli(case, "fk", "--q", q, "--json"), cache)[2])
    # the whole process too (its own clock from its first line would leave out the start)
    peer = _best(["-c", PEER.format(urdf=urdf, labels=labels)], str(scratch))
    return {
        "robot": case["robot"],
        "dof": n,
        "form": form,
        "fd_cold_s": cold,
        "fd_cached_s": cached,
        "fk_cold_s": min(fk),
        "pinocchio_s": peer,
        "ratio_cold": cold / peer,
        "ratio_cached": cached / peer,
        "ratio_fk": min(fk) / peer,
        "build_lines": len([line for line in err.splitlines() if line.startswith("robomodel:")]),
    }


def floors(scratch: Path) -> dict:
    """What a process costs before it does anything (best of 3, s): the interpreter with
    numpy and sympy (which the robot reader needs), with numpy and Pinocchio."""
    cases = {"numpy+sympy": "import numpy, sympy", "numpy+pinocchio": "import numpy, pinocchio"}
    return {k: _best(["-c", code], str(scratch)) for k, code in cases.items()}


def table(rows: list[dict], load_before: list, load_after: list, floor: dict) -> str:
    """The figures as a markdown table, with the targets, the import floors and the load."""
    lines = [
        f"load average before {load_before}, after {load_after} (1, 5, 15 min); a process "
        f"that imports numpy and sympy takes {floor['numpy+sympy']:.2f} s, numpy and "
        f"Pinocchio {floor['numpy+pinocchio']:.2f} s",
        "",
        "| arm | joints | form | FD cold (s) | ×pin | FD cached (s) | ×pin | fk cold (s) | ×pin "
        "| Pinocchio (s) |",
        "|---|---:|---|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for r in rows:
        lines.append(
            f"| {r['robot']} | {r['dof']} | {r['form']} | {r['fd_cold_s']:.2f} | "
            f"{r['ratio_cold']:.1f} | {r['fd_cached_s']:.2f} | {r['ratio_cached']:.2f} | "
            f"{r['fk_cold_s']:.2f} | {r['ratio_fk']:.2f} | {r['pinocchio_s']:.2f} |"
        )
    lines.append("")
    for key, name in (("cold", "FD cold"), ("cached", "FD cached"), ("fk", "fk cold")):
        ratios = [r[f"ratio_{key}"] for r in rows]
        worst = max(rows, key=lambda r: r[f"ratio_{key}"])
        met = sum(x <= TARGETS[key] for x in ratios)
        lines.append(
            f"- {name} ≤ {TARGETS[key]:g}× Pinocchio: met for {met} of {len(rows)} arms "
            f"(median {statistics.median(ratios):.2f}×, worst {worst['robot']} "
            f"{worst[f'ratio_{key}']:.2f}×)"
        )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help=f"only {', '.join(sorted(QUICK))}")
    parser.add_argument("--json", metavar="PATH", help="write the results as JSON here")
    args = parser.parse_args(argv)
    info, line = header()
    print(line)
    print("whole processes, each with an empty kernel cache (runtime included); times in s")
    rows = []
    with tempfile.TemporaryDirectory(prefix="robomodel-first-use-") as scratch:
        floor = floors(Path(scratch))
        for case in _cases(args.quick):
            try:
                rows.append(bench(case, Path(scratch)))
            except RuntimeError as exc:  # one arm failing is reported, the others still run
                print(f"{case['robot']}: failed: {exc}", flush=True)
                continue
            r = rows[-1]
            print(
                f"{r['robot']:<18} {r['dof']} {r['form']:<8} cold {r['fd_cold_s']:6.2f} "
                f"({r['ratio_cold']:4.1f}x)  cached {r['fd_cached_s']:5.2f} "
                f"({r['ratio_cached']:4.2f}x)  fk {r['fk_cold_s']:5.2f} ({r['ratio_fk']:4.2f}x)"
                f"  pin {r['pinocchio_s']:5.2f}",
                flush=True,
            )
    after, _ = header()
    print()
    print(table(rows, info.get("load_average"), after.get("load_average"), floor))
    if args.json:
        record = {"machine": info, "load_after": after.get("load_average"), "floors": floor}
        atomic_write_text(args.json, to_json({**record, "rows": rows}))
        print(f"figures written to {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
