"""The compiled derivatives of the dynamics beside Pinocchio's, in the same run.

On the 7-axis Franka Panda (example-robot-data's URDF, to ``panda_hand``) and mp5:

* the first build of :func:`robomodel.compiled.derivatives_module.compile_derivatives` in a
  fresh cache folder (derive, cse, print, compile), s;
* robomodel's ``inverse_dynamics_derivatives`` and ``forward_dynamics_derivatives`` from
  Python, one state per call, and per state in a batch of 10 000 (the loop in C);
* Pinocchio 4 from Python, ``pin.computeRNEADerivatives`` and ``pin.computeABADerivatives``
  per state (the model of ``tests/pinocchio_builder.py``), and, where its headers are found,
  the same two in a C++ loop (the pattern and the include search of ``bench_export.py``:
  Eigen's and urdfdom's headers are not in Pinocchio's wheel; without them the report says so
  and goes on with the Python peer).

The states are 1024 pseudo-random ones (positions in [-pi, pi), velocities in [-2, 2),
accelerations and torques in [-5, 5)), cycled; each figure is the best of 7 runs of >= 0.2 s,
garbage collection off. Before timing, every side is checked on 100 states against
Pinocchio's derivatives with the joints' viscous friction added (relative 1e-9); the script
exits with status 2 on a disagreement. Ratios are ours / Pinocchio's (below 1: faster).

Targets (issue 27): the batch from Python >= 10x a Python loop over Pinocchio; in C, <= 0.3x
Pinocchio's C++ (measured only where the C++ loop builds).

Run::

    .venv/bin/python benchmarks/bench_derivatives.py [--json FILE] [--cxx-include DIR]
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np
import pinocchio as pin

ROOT = Path(__file__).resolve().parent
sys.path.insert(0, str(ROOT.parent / "tests"))
sys.path.insert(0, str(ROOT))

from bench_export import best, cxx_command  # noqa: E402  (beside this script)
from drives import coefficients  # noqa: E402
from machine_info import machine  # noqa: E402
from pinocchio_builder import pinocchio_model  # noqa: E402
from urdf_arms import urdf_path  # noqa: E402

from robomodel.compiled import derivatives_module, kernel_cache  # noqa: E402
from robomodel.core.files import atomic_write_text  # noqa: E402
from robomodel.core.formatting import to_json  # noqa: E402
from robomodel.description.robot_file import load_robot  # noqa: E402
from robomodel.description.urdf_export import urdf_text  # noqa: E402

STATES, BATCH, CHECKED = 1024, 10_000, 100

CXX_LOOP = r"""// Pinocchio's computeRNEADerivatives and computeABADerivatives over a file's states.
#include <pinocchio/algorithm/aba-derivatives.hpp>
#include <pinocchio/algorithm/joint-configuration.hpp>
#include <pinocchio/algorithm/model.hpp>
#include <pinocchio/algorithm/rnea-derivatives.hpp>
#include <pinocchio/parsers/urdf.hpp>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

static double sink;

template <class F> static double run(long reps, std::size_t states, F f)
{
  double sum = 0.0;
  auto t0 = std::chrono::steady_clock::now();
  for (long r = 0; r < reps; r++)
    for (std::size_t s = 0; s < states; s++)
      sum += f(s);
  std::chrono::duration<double> t = std::chrono::steady_clock::now() - t0;
  sink += sum;
  return t.count() / (double(reps) * states);
}

// argv: URDF (every joint kept), states, states file (q, v, a, tau), runs, least seconds
int main(int argc, char ** argv)
{
  if (argc != 6)
    return 2;
  pinocchio::Model model;
  pinocchio::urdf::buildModel(argv[1], model);
  pinocchio::Data data(model);
  const std::size_t S = std::stoul(argv[2]);
  const int nv = model.nv;
  std::vector<Eigen::VectorXd> q(S, Eigen::VectorXd(model.nq)), v(S, Eigen::VectorXd(nv)),
    a(S, Eigen::VectorXd(nv)), tau(S, Eigen::VectorXd(nv));
  std::ifstream in(argv[3], std::ios::binary);
  for (auto * block : {&q, &v, &a, &tau})
    for (auto & row : *block)
      in.read(reinterpret_cast<char *>(row.data()), row.size() * sizeof(double));
  if (!in)
    return 3;
  auto report = [&](const char * name, auto f) {
    long reps = 1;
    while (run(reps, S, f) * reps * S < std::stod(argv[5]))
      reps *= 2;
    std::printf("%s", name);
    for (int k = 0; k < std::stoi(argv[4]); k++)
      std::printf(" %.3f", 1e9 * run(reps, S, f));
    std::printf("\n");
  };
  report("ID", [&](std::size_t s) {
    pinocchio::computeRNEADerivatives(model, data, q[s], v[s], a[s]);
    return data.dtau_dq(0, nv - 1);
  });
  report("FD", [&](std::size_t s) {
    pinocchio::computeABADerivatives(model, data, q[s], v[s], tau[s]);
    return data.ddq_dq(0, nv - 1);
  });
  std::printf("checksum %.17g\n", sink);
  return 0;
}
"""


def say(text: str) -> None:
    print(text, file=sys.stderr, flush=True)


class Disagreement(Exception):
    """Ours and Pinocchio's derivatives differ beyond the tolerance."""


def _robots() -> list[tuple[str, object]]:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the locked fingers, said by the reader
        panda = load_robot(urdf_path("panda-hand"), tip="panda_hand").resolved()
    return [("panda", panda), ("mp5", load_robot("mp5").resolved())]


def _states(model, n: int) -> dict[str, np.ndarray]:
    rng = np.random.default_rng(27)
    q = rng.uniform(-np.pi, np.pi, size=(STATES, n))
    qd = rng.uniform(-2, 2, size=(STATES, n))
    qdd = rng.uniform(-5, 5, size=(STATES, n))
    tau = rng.uniform(-5, 5, size=(STATES, n))
    return {"q": q, "qd": qd, "qdd": qdd, "tau": tau}


def _check(d, robot, model, s: dict[str, np.ndarray]) -> float:
    """The largest relative difference from Pinocchio (friction added) on CHECKED states."""
    data = model.createData()
    viscous = np.diag(coefficients(robot)[0])
    worst = 0.0
    for k in range(CHECKED):
        q, qd, qdd, tau = (s[x][k] for x in ("q", "qd", "qdd", "tau"))
        ours = [*d.inverse_dynamics_derivatives(q, qd, qdd)]
        ours += d.forward_dynamics_derivatives(q, qd, tau)
        # copies: Pinocchio's results are views of its data, which the next call overwrites
        dq, dv, _ = (np.array(x) for x in pin.computeRNEADerivatives(model, data, q, qd, qdd))
        coulomb = coefficients(robot)[1] * np.sign(qd)
        fq, fv, minv = pin.computeABADerivatives(model, data, q, qd, tau - viscous @ qd - coulomb)
        minv = np.triu(minv) + np.triu(minv, 1).T
        refs = [dq, dv + viscous, fq, fv - minv @ viscous, minv]
        for a, b in zip(ours, refs, strict=True):
            worst = max(worst, float(np.max(np.abs(a - b)) / max(1.0, np.max(np.abs(b)))))
    if worst > 1e-9:
        raise Disagreement(f"{robot.name}: {worst:.1e} relative")
    return worst


def _first_build(robot) -> float:
    """Seconds of a first build in a fresh cache folder (nothing reused)."""
    saved = os.environ.get(kernel_cache.CACHE_ENV)
    with tempfile.TemporaryDirectory(prefix="robomodel-bench-derivatives-") as folder:
        os.environ[kernel_cache.CACHE_ENV] = folder
        try:
            kept = dict(derivatives_module._modules)  # noqa: SLF001 - a fresh build on purpose
            derivatives_module._modules.clear()  # noqa: SLF001
            start = time.perf_counter()
            derivatives_module.compile_derivatives(robot, progress=False)
            seconds = time.perf_counter() - start
            derivatives_module._modules.clear()  # noqa: SLF001
            derivatives_module._modules.update(kept)  # noqa: SLF001
        finally:
            if saved is None:
                os.environ.pop(kernel_cache.CACHE_ENV, None)
            else:
                os.environ[kernel_cache.CACHE_ENV] = saved
    return seconds


def _batch_ns(fn, *arrays) -> float:
    """ns per state of one call on a batch of BATCH states (best of 7)."""
    reps = -(-BATCH // STATES)
    big = [np.ascontiguousarray(np.tile(a, (reps, 1))[:BATCH]) for a in arrays]
    times = []
    for _ in range(7):
        t0 = time.perf_counter()
        fn(*big)
        times.append(time.perf_counter() - t0)
    return 1e9 * min(times) / BATCH


def _cxx(robot, s, tmp: Path, include: list[str]) -> tuple[dict[str, float] | None, str]:
    """Pinocchio's C++ loop (ns per call), or None and why not."""
    (tmp / "loop.cpp").write_text(CXX_LOOP)
    command, why = cxx_command(tmp / "loop.cpp", tmp / "loop", include)
    if command is None:
        return None, why
    (tmp / "robot.urdf").write_text(urdf_text(robot))
    say("compiling Pinocchio's C++ loop (g++ -O3, ~1.5 min) ...")
    built = subprocess.run(command, capture_output=True, text=True, check=False)
    if built.returncode != 0:
        return None, f"g++ failed: {(built.stderr or '?').splitlines()[0][:200]}"
    with open(tmp / "states.bin", "wb") as f:
        for key in ("q", "qd", "qdd", "tau"):
            f.write(np.ascontiguousarray(s[key]).tobytes())
    out = subprocess.run(
        [str(tmp / "loop"), str(tmp / "robot.urdf"), str(STATES), str(tmp / "states.bin"), "7",
         "0.2"], capture_output=True, text=True, check=False,
    )  # fmt: skip
    if out.returncode != 0:
        return None, f"the C++ loop failed ({out.returncode})"
    figures = {}
    for line in out.stdout.splitlines():
        name, *values = line.split()
        if name in ("ID", "FD"):
            figures[name] = min(float(v) for v in values)
    return figures, ""


def measure(name: str, robot, cxx_include: list[str], cxx: bool) -> dict:
    model, _ = pinocchio_model(robot)
    data = model.createData()
    s = _states(model, robot.dof)
    build = _first_build(robot)
    d = derivatives_module.compile_derivatives(robot, progress=False)
    worst = _check(d, robot, model, s)
    rows = list(zip(s["q"], s["qd"], s["qdd"], strict=True))
    rows_tau = list(zip(s["q"], s["qd"], s["tau"], strict=True))

    def rnea_derivatives(q, qd, qdd):
        return pin.computeRNEADerivatives(model, data, q, qd, qdd)

    def aba_derivatives(q, qd, tau):
        return pin.computeABADerivatives(model, data, q, qd, tau)

    ns = {
        "ours_one": {
            "ID": min(best(d.inverse_dynamics_derivatives, rows)),
            "FD": min(best(d.forward_dynamics_derivatives, rows_tau)),
        },
        "ours_batch": {
            "ID": _batch_ns(d.inverse_dynamics_derivatives, s["q"], s["qd"], s["qdd"]),
            "FD": _batch_ns(d.forward_dynamics_derivatives, s["q"], s["qd"], s["tau"]),
        },
        "pinocchio_python": {
            "ID": min(best(rnea_derivatives, rows)),
            "FD": min(best(aba_derivatives, rows_tau)),
        },
    }
    why = "--no-cxx"
    if cxx:
        with tempfile.TemporaryDirectory(prefix="robomodel-bench-derivatives-") as tmp:
            figures, why = _cxx(robot, s, Path(tmp), cxx_include)
        if figures:
            ns["pinocchio_cxx"] = figures
    return {"robot": name, "dof": robot.dof, "first_build_s": build, "checked": worst,
            "ns": ns, "cxx_note": why}  # fmt: skip


def report(row: dict) -> None:
    ns = row["ns"]
    print(f"\n{row['robot']} ({row['dof']} joints): first build {row['first_build_s']:.1f} s; "
          f"agrees with Pinocchio to {row['checked']:.1e}")  # fmt: skip
    for f, label in (
        ("ID", "inverse-dynamics derivatives"),
        ("FD", "forward-dynamics derivatives"),
    ):
        pin_py = ns["pinocchio_python"][f]
        one, batch = ns["ours_one"][f], ns["ours_batch"][f]
        print(f"  {label}: ours {one:.0f} ns per call from Python ({one / pin_py:.2f}x "
              f"Pinocchio's {pin_py:.0f} ns), {batch:.0f} ns per state in a batch of {BATCH} "
              f"(Pinocchio's Python loop is {pin_py / batch:.1f}x that)")  # fmt: skip
        if "pinocchio_cxx" in ns:
            cxx = ns["pinocchio_cxx"][f]
            print(f"    C level: our batch per state {batch:.0f} ns vs Pinocchio's C++ loop "
                  f"{cxx:.0f} ns: {batch / cxx:.2f}x (target <= 0.3x)")  # fmt: skip
    if "pinocchio_cxx" not in ns:
        print(f"  Pinocchio's C++ loop: not measured ({row['cxx_note']})")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--json", metavar="PATH", help="write the figures as JSON here")
    parser.add_argument("--cxx-include", metavar="DIR", action="append", default=[])
    parser.add_argument("--no-cxx", action="store_true", help="leave out Pinocchio's C++ loop")
    args = parser.parse_args(argv)
    info = machine(numpy=np.__version__, pinocchio=pin.__version__)
    try:
        rows = [measure(n, r, args.cxx_include, not args.no_cxx) for n, r in _robots()]
    except Disagreement as error:
        print(f"DISAGREEMENT: {error}", file=sys.stderr)
        return 2
    after = [round(v, 2) for v in os.getloadavg()]
    print(f"machine: {info['processor']}, {info['cpu_count']} CPUs, load "
          f"{info.get('load_average')} before, {after} after; Python {info['python']}, "
          f"Pinocchio {pin.__version__}")  # fmt: skip
    for row in rows:
        report(row)
    if args.json:
        atomic_write_text(args.json, to_json({"machine": {**info, "load_after": after},
                                              "rows": rows}))  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main())
