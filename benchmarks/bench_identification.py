"""``robomodel excite`` and ``robomodel identify --consistent`` on a 7-axis arm, as whole
commands, beside the same commands of an earlier commit (the peer), against issue 23's
targets (excite ≤ 30 s with its defaults, identify --consistent ≤ 20 s and saying that it
converged).

The arm is the Franka Panda of example-robot-data to its hand (7 revolute joints, 57 base
parameters). The steps:

1. ``excite panda.urdf --tip panda_hand --duration 10 --out …``: every other option at its
   default (5 harmonics, 200 samples a period, figures written);
2. the log: that trajectory at 500 Hz, run by the Panda with random friction and rotors on
   every joint (``tests/drives.py``; 78 base parameters), its torques from the compiled
   inverse dynamics with 1 % noise, its positions quantised to 2⁻¹⁶ rad; the prior: that robot
   with its masses and inertias 20 % off, as a TOML file;
3. ``identify prior.toml --data log.csv --consistent --out …`` (figures written).

Each command runs in a fresh interpreter with a kernel cache of its own, once cold (the
regressor and model compiled) and ``--repeats`` times warm; the peer runs the same commands
with the package's source of ``--baseline`` (``git archive``; default the commit this work
started from) on the same log. Timings on a shared machine mean little alone: the ratio to
the peer of the same run is the figure, with the load average beside it. Run::

    .venv/bin/python benchmarks/bench_identification.py [--json FILE] [--baseline REV]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tarfile
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np
from machine_info import machine  # beside this script

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))

from drives import with_drives  # noqa: E402
from urdf_arms import ARMS, urdf_path  # noqa: E402

from robomodel.compiled.model import compile_model  # noqa: E402
from robomodel.core.files import atomic_write_text  # noqa: E402
from robomodel.core.formatting import to_json  # noqa: E402
from robomodel.description.robot_file import load_robot  # noqa: E402
from robomodel.description.robot_file_writer import write_robot_file  # noqa: E402
from robomodel.description.variants import perturbed_robot  # noqa: E402
from robomodel.studies.identification.excitation import fourier_motion  # noqa: E402

BASELINE = "a481e4f"
"""The commit before issue 23's identification work (excite 99 s, identify 113 s here)."""
TARGETS = {"excite": 30.0, "identify": 20.0}
"""Issue 23's targets for the whole commands, s."""


def _command(source: Path, cache: Path, *args: str) -> tuple[float, str, int]:
    """``python -m robomodel.cli ARGS`` with ``source`` on the path: (wall s, stderr, code)."""
    env = os.environ | {"PYTHONPATH": str(source), "ROBOMODEL_CACHE_DIR": str(cache)}
    start = time.perf_counter()
    done = subprocess.run(
        [sys.executable, "-m", "robomodel.cli", *map(str, args)],
        env=env,
        capture_output=True,
        text=True,
        check=False,
    )
    return time.perf_counter() - start, done.stderr, done.returncode


def _timed(label: str, source: Path, work: Path, repeats: int, *args: str) -> dict:
    """The command cold (a new cache) and then ``repeats`` times warm; the last stderr."""
    cache = work / f"cache-{label}"
    times, err = [], ""
    for k in range(repeats + 1):
        out = work / f"{label}-{k}"
        wall, err, code = _command(source, cache, *args, "--out", out)
        if code != 0:
            raise SystemExit(f"{label}: exit {code}\n{err}")
        times.append(wall)
        print(
            f"  {label} {'cold' if k == 0 else 'warm'}: {wall:.2f} s", file=sys.stderr, flush=True
        )
    warm = min(times[1:]) if len(times) > 1 else None
    return {"cold_s": times[0], "warm_s": warm, "stderr": err, "out": out}


def _log(excitation: Path, robot, folder: Path) -> tuple[Path, Path]:
    """The log of ``robot`` along the excitation, and the prior 20 % off (see the notes)."""
    summary = json.loads((excitation / "excitation.json").read_text(encoding="utf-8"))
    c = summary["coefficients"]
    t = np.arange(round(summary["duration"] * 500) + 1) / 500
    q, qd, qdd = fourier_motion(
        np.array(c["a"]), np.array(c["b"]), summary["omega"], np.array(c["offset"]), t
    )
    tau = compile_model(robot).inverse_dynamics(q, qd, qdd)
    rng = np.random.default_rng(1)
    quantum = 2.0**-16
    measured = tau + 0.01 * np.sqrt(np.mean(tau**2, axis=0)) * rng.standard_normal(tau.shape)
    n = robot.dof
    header = ["t", *(f"q{i}" for i in range(1, n + 1)), *(f"tau{i}" for i in range(1, n + 1))]
    rows = np.column_stack([t, np.round(q / quantum) * quantum, measured])
    log = folder / "log.csv"
    lines = [",".join(header), *(",".join(repr(float(v)) for v in row) for row in rows)]
    log.write_text("\n".join(lines) + "\n", encoding="utf-8")
    prior = folder / "prior.toml"
    write_robot_file(perturbed_robot(robot, [1.2, 0.8] * 3 + [1.2]), prior)
    return log, prior


def _baseline_source(rev: str, folder: Path) -> Path:
    """The package's source at ``rev``, unpacked into ``folder``."""
    folder.mkdir(parents=True, exist_ok=True)
    archive = folder / "baseline.tar"
    subprocess.run(
        ["git", "-C", str(ROOT), "archive", "--output", str(archive), rev, "src"], check=True
    )
    with tarfile.open(archive) as tar:
        tar.extractall(folder, filter="data")
    return folder / "src"


def _line(stderr: str, start: str) -> str | None:
    """The last line of ``stderr`` that begins with ``start``."""
    found = [line for line in stderr.splitlines() if line.startswith(start)]
    return found[-1] if found else None


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", metavar="FILE", help="write the figures as JSON too")
    parser.add_argument("--baseline", default=BASELINE, metavar="REV", help="the peer's commit")
    parser.add_argument("--no-baseline", action="store_true", help="time this source alone")
    parser.add_argument("--repeats", type=int, default=1, help="warm runs of each command")
    args = parser.parse_args()
    info = machine()
    print(f"machine: {info}", file=sys.stderr)
    urdf = urdf_path("panda-hand")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the locked fingers
        arm = with_drives(load_robot(urdf, tip=ARMS["panda-hand"][1]))
    excite = ["excite", urdf, "--tip", ARMS["panda-hand"][1], "--duration", "10"]
    sources = {"this": ROOT / "src"}
    results: dict = {}
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        if not args.no_baseline:
            sources["baseline"] = _baseline_source(args.baseline, work / "baseline")
        results["this"] = {
            "excite": _timed("excite-this", sources["this"], work, args.repeats, *excite)
        }
        log, prior = _log(results["this"]["excite"]["out"], arm, work)
        identify = ["identify", prior, "--data", log, "--consistent"]
        results["this"]["identify"] = _timed(
            "identify-this", sources["this"], work, args.repeats, *identify
        )
        if "baseline" in sources:
            results["baseline"] = {
                verb: _timed(f"{verb}-baseline", sources["baseline"], work, 0, *cmd)
                for verb, cmd in (("excite", excite), ("identify", identify))
            }
        report = _report(results, info, args)
    print(json.dumps(report, indent=2, default=str))
    if args.json:
        atomic_write_text(Path(args.json), to_json(report))


def _report(results: dict, info: dict, args: argparse.Namespace) -> dict:
    """The figures: times, ratios to the peer, the targets, what each command said."""
    this = results["this"]
    out: dict = {"machine": info | {"load_after": [round(x, 2) for x in os.getloadavg()]}}
    excitation = json.loads((this["excite"]["out"] / "excitation.json").read_text())
    identified = json.loads((this["identify"]["out"] / "identified.json").read_text())
    out["excite"] = {
        "cold_s": this["excite"]["cold_s"],
        "warm_s": this["excite"]["warm_s"],
        "target_s": TARGETS["excite"],
        "met": this["excite"]["cold_s"] <= TARGETS["excite"],
        "condition": excitation["condition"],
        "iterations": excitation["iterations"],
        "status": excitation["status"],
        "verdict": _line(this["excite"]["stderr"], "robomodel: cond "),
    }
    out["identify"] = {
        "cold_s": this["identify"]["cold_s"],
        "warm_s": this["identify"]["warm_s"],
        "target_s": TARGETS["identify"],
        "met": this["identify"]["cold_s"] <= TARGETS["identify"],
        "fit": _line(this["identify"]["stderr"], "robomodel: consistent fit"),
        "residual_rms": identified["residual_rms"],
    }
    if "baseline" in results:
        peer = results["baseline"]
        out["baseline"] = {"rev": args.baseline}
        for verb in ("excite", "identify"):
            out["baseline"][f"{verb}_cold_s"] = peer[verb]["cold_s"]
            out[verb]["ratio_to_baseline"] = this[verb]["cold_s"] / peer[verb]["cold_s"]
        old = json.loads((peer["excite"]["out"] / "excitation.json").read_text())
        out["baseline"]["excite_condition"] = old["condition"]
        out["baseline"]["excite_status"] = old["status"]
        old = json.loads((peer["identify"]["out"] / "identified.json").read_text())
        out["baseline"]["identify_notes"] = old["notes"]
        out["baseline"]["identify_residual_rms"] = old["residual_rms"]
    return out


if __name__ == "__main__":
    main()
