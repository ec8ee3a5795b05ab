"""What a results folder's figures cost: whole commands with and without ``--no-plots``.

Issue 23 ("results folders in a second"): a results folder with its figures should cost at
most 1.5 x the same command with ``--no-plots``. Each case below runs as a whole process,
``python -m robomodel.cli VERB ... --out DIR``, the two ways alternately (so that a change
in the machine's load touches both alike), after one untimed run of each to warm the kernel
cache and the file cache:

* ``simulate``: mp5 under the paper's forces for 0.5 s of motion (1001 samples, the
  default), the case of the issue;
* ``reach``: mp5 to (0.2, 0.3, 0.7) m with a PD controller following the plan (the
  workspace, the plan, its forces and the closed loop);
* ``run``: the study of mp5 under forces that are not the paper's, 1 s, 501 samples (the
  derivation, the closed forms, the simulation, the report).

For each case and way the best of ``--repeats`` runs is reported, as wall time and as the
CPU time the process used (user + system, from ``getrusage``): on a machine shared with
other work the CPU time is the steadier of the two. The ratio is figures over no figures;
the load average is printed beside them. Every run must exit 0 and the folder with figures
must hold PNG files and the other none, else the script exits with status 2.

Run::

    .venv/bin/python benchmarks/bench_figures.py               # ~1 min
    .venv/bin/python benchmarks/bench_figures.py --repeats 5 --cases simulate reach
"""

from __future__ import annotations

import argparse
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

TARGET = 1.5
"""The most a results folder with figures may cost, times the same one without (issue 23)."""

CASES: dict[str, list[str]] = {
    "simulate": ["simulate", "mp5", "--forces", "6000,1000,700,900,0.01", "--t-end", "0.5"],
    "reach": ["reach", "mp5", "--to", "0.2,0.3,0.7", "--control", "pd"],
    "run": ["run", "--robot", "mp5", "--forces", "10,5,700,2,0.01", "--t-end", "1"]
    + ["--samples", "501"],
}
"""Each case's command line, without ``--out`` and ``--no-plots``."""


def _run(argv: list[str], out: Path) -> tuple[float, float]:
    """Run the CLI once; (wall s, CPU s of the child)."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    done = subprocess.run(
        [sys.executable, "-m", "robomodel.cli", *argv, "--out", str(out)],
        capture_output=True,
        text=True,
        check=False,
        env=os.environ | {"PYTHONWARNINGS": "ignore"},
    )
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if done.returncode != 0:
        sys.exit(f"bench_figures: {' '.join(argv)} exited {done.returncode}:\n{done.stderr}")
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu


def _images(folder: Path) -> list[Path]:
    return [p for p in folder.rglob("*") if p.suffix in {".png", ".svg"}]


def measure(name: str, repeats: int, scratch: Path) -> dict[str, float]:
    """The best wall and CPU times of ``name`` with and without figures, s."""
    argv = CASES[name]
    ways = {"figures": argv, "no_plots": [*argv, "--no-plots"]}
    best = {f"{way}_{kind}": float("inf") for way in ways for kind in ("wall", "cpu")}
    for way, command in ways.items():  # warm: kernel cache, file cache
        _run(command, scratch / f"{name}-{way}")
    for _ in range(repeats):
        for way, command in ways.items():
            wall, cpu = _run(command, scratch / f"{name}-{way}")
            best[f"{way}_wall"] = min(best[f"{way}_wall"], wall)
            best[f"{way}_cpu"] = min(best[f"{way}_cpu"], cpu)
    with_figures = _images(scratch / f"{name}-figures")
    if not with_figures or any(p.suffix != ".png" for p in with_figures):
        sys.exit(f"bench_figures: {name}: expected PNG figures only, got {with_figures}")
    if _images(scratch / f"{name}-no_plots"):
        sys.exit(f"bench_figures: {name} --no-plots wrote images")
    best["figures_files"] = len(with_figures)
    return best


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3, help="runs per case and way")
    parser.add_argument("--cases", nargs="+", choices=sorted(CASES), default=list(CASES))
    args = parser.parse_args(argv)
    print(f"load average {os.getloadavg()[0]:.2f} {os.getloadavg()[1]:.2f} at the start")
    header = f"{'case':<9} {'figures':>14} {'--no-plots':>14} {'ratio':>13}  files"
    print(f"{header}\n{'':<9} {'wall / cpu s':>14} {'wall / cpu s':>14} {'wall / cpu':>13}")
    worst = 0.0
    with tempfile.TemporaryDirectory() as tmp:
        for name in args.cases:
            b = measure(name, args.repeats, Path(tmp))
            wall = b["figures_wall"] / b["no_plots_wall"]
            cpu = b["figures_cpu"] / b["no_plots_cpu"]
            worst = max(worst, cpu)
            print(
                f"{name:<9} {b['figures_wall']:6.2f} / {b['figures_cpu']:5.2f} "
                f"{b['no_plots_wall']:6.2f} / {b['no_plots_cpu']:5.2f} "
                f"{wall:5.2f} / {cpu:5.2f}  {b['figures_files']:4.0f} PNG",
                flush=True,
            )
    print(f"load average {os.getloadavg()[0]:.2f} {os.getloadavg()[1]:.2f} at the end")
    verdict = "met" if worst <= TARGET else "MISSED"
    print(f"target: figures <= {TARGET} x --no-plots (CPU): {verdict} (worst {worst:.2f} x)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
