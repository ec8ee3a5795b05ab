"""The exported C in a C loop (no Python), beside the same calls from Python and Pinocchio.

For mp5 and the 7-axis Franka Panda (example-robot-data's URDF, to ``panda_hand``), the
standalone C of ``robomodel export --lang c`` (:func:`robomodel.export.export_files`) is
built with the flags of its own Makefile and timed in a C loop: forward dynamics
(``NAME_forward_dynamics``), inverse dynamics, M(q) and C(q, qd) (``NAME_coriolis``, the
Coriolis matrix of the Christoffel symbols), each cycling over the same 1024
pseudo-random states (prepared before timing; positions in [-pi, pi) rad | m, velocities in
[-2, 2), torques and accelerations in [-5, 5)), the best of 7 runs of >= 0.2 s timed with
``clock_gettime(CLOCK_MONOTONIC)``, a checksum of the outputs printed so that no call is
optimized away. Beside it, in ns per call:

* the same C through ``ctypes`` (one state per call, pointers prepared beforehand);
* robomodel's own compiled model (``compile_model``) from Python, one state per call, and
  per state in a batch of 10 000;
* Pinocchio 4 from Python (``pin.aba``, ``pin.rnea``, ``pin.crba``,
  ``pin.computeCoriolisMatrix`` on the model of
  ``tests/pinocchio_builder.py``), and, the fair peer, Pinocchio's C++ in a C++ loop over the
  same states (``g++ -std=c++17 -O3 -DNDEBUG``, header-only templates; the model read from a
  URDF of the same robot by ``pinocchio::urdf::buildModel``, joints robomodel does not model
  locked by ``buildReducedModel``). The C++ loop needs Eigen's and urdfdom's headers, which
  Pinocchio's wheel lacks (``pip install -e ".[bench]"`` puts them beside its own; or
  ``pip install --target DIR cmeel-eigen cmeel-urdfdom-headers``,
  then ``--cxx-include DIR/cmeel.prefix/include``); without them, or if it does not build,
  the report says so in one line and goes on with the Python peer.

The Python loops add their own cost (the loop, each state's arguments); the C and C++ loops
time the call alone. Every side is checked on all 1024 states against the compiled model
(relative 1e-9) before timing: the script exits with status 2 if the export or the Python
peer disagree, and leaves out a C++ peer that does, with a line saying so. A missed target
does not change the exit status.

Targets (issue 14), on the exported C in its C loop: mp5 forward dynamics <= 100 ns; the
7-axis arm's inverse dynamics <= 300 ns.

The compiled models come from robomodel's normal kernel cache (``ROBOMODEL_CACHE_DIR``, else
the user's cache folder), built there on the first run; everything else is written to a
temporary folder and removed.

Run::

    .venv/bin/python benchmarks/bench_export.py
    .venv/bin/python benchmarks/bench_export.py --json export.json --cxx-include DIR
"""

from __future__ import annotations

import argparse
import ctypes
import gc
import os
import re
import shlex
import shutil
import subprocess
import sys
import tempfile
import time
import warnings
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))

from machine_info import machine  # noqa: E402  (beside this script)
from pinocchio_builder import pinocchio_model  # noqa: E402
from urdf_arms import pinocchio_chain, pinocchio_state, urdf_path  # noqa: E402

from robomodel.compiled.kernel_plan import KernelPlan, cholesky_operations  # noqa: E402
from robomodel.compiled.model import compile_model  # noqa: E402
from robomodel.core.files import atomic_write_text  # noqa: E402
from robomodel.core.formatting import to_json  # noqa: E402
from robomodel.description.robot_file import load_robot  # noqa: E402
from robomodel.description.urdf_export import urdf_names, urdf_text  # noqa: E402
from robomodel.export.c_code import c_files  # noqa: E402
from robomodel.export.interface import export_model  # noqa: E402

STATES, BATCH = 1024, 10_000
RUNS, MIN_RUN = 7, 0.2  # best of RUNS runs of at least MIN_RUN s each
RTOL = 1e-9  # relative to max(1, |compiled model's value|)
TARGETS = {("mp5", "FD"): 100.0, ("panda", "ID"): 300.0}  # ns, the exported C in a C loop
CXXFLAGS = ["-std=c++17", "-O3", "-DNDEBUG"]
# Pinocchio's exported compile definitions (its lib/cmake/pinocchio): its joint variant needs
# longer Boost.MPL lists than Boost's preprocessed default; urdfdom's headers as in its wheel.
CXX_DEFINES = [
    "-DBOOST_MPL_LIMIT_LIST_SIZE=30", "-DBOOST_MPL_LIMIT_VECTOR_SIZE=30",
    "-DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS", "-DBOOST_FUSION_INVOKE_MAX_ARITY=12",
    "-DPINOCCHIO_WITH_URDFDOM", "-DPINOCCHIO_URDFDOM_HEADERS_MAJOR_VERSION=3",
    "-DPINOCCHIO_URDFDOM_HEADERS_MINOR_VERSION=0", "-DPINOCCHIO_URDFDOM_HEADERS_PATCH_VERSION=0",
]  # fmt: skip
FUNCS = ("FD", "ID", "M", "C")  # C: C(q, qd), the Coriolis matrix


def say(text: str) -> None:
    print(text, file=sys.stderr, flush=True)


# -- the C timing program ------------------------------------------------------------------
C_LOOP = r"""/* Times NAME's exported functions over STATES states read from a file. */
#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <stdlib.h>
#include <time.h>
#include "NAME.h"
#define N NAME_UPPER_DOF
#define S STATES
static double q[S][N], qd[S][N], x[S][N], sink;

static double now(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

/* Seconds per call over `reps` passes of the S states; out[last] feeds the checksum. */
static double run(int which, long reps)
{
    double out[N * N], sum = 0.0, t0 = now();
    int status = 0;
    for (long r = 0; r < reps; r++)
        for (int s = 0; s < S; s++) {
            if (which == 0)
                status |= NAME_forward_dynamics(q[s], qd[s], x[s], out);
            else if (which == 1)
                NAME_inverse_dynamics(q[s], qd[s], x[s], out);
            else if (which == 2)
                NAME_mass_matrix(q[s], out);
            else
                NAME_coriolis(q[s], qd[s], out);
            sum += out[which >= 2 ? N * N - 1 : N - 1];
        }
    t0 = now() - t0;
    sink += sum + status;
    return t0 / ((double)reps * S);
}

/* argv: states file (q, qd, x), outputs file, runs, least seconds per run */
int main(int argc, char **argv)
{
    static const char *names[4] = {"FD", "ID", "M", "C"};
    FILE *f = argc == 5 ? fopen(argv[1], "rb") : NULL;
    if (!f || fread(q, sizeof q, 1, f) != 1 || fread(qd, sizeof qd, 1, f) != 1
        || fread(x, sizeof x, 1, f) != 1 || fclose(f) != 0 || !(f = fopen(argv[2], "wb")))
        return 2;
    for (int s = 0; s < S; s++) { /* every output once, for the check */
        double out[N * N];
        NAME_forward_dynamics(q[s], qd[s], x[s], out);
        fwrite(out, sizeof(double), N, f);
        NAME_inverse_dynamics(q[s], qd[s], x[s], out);
        fwrite(out, sizeof(double), N, f);
        NAME_mass_matrix(q[s], out);
        fwrite(out, sizeof(double), N * N, f);
        NAME_coriolis(q[s], qd[s], out);
        fwrite(out, sizeof(double), N * N, f);
    }
    fclose(f);
    for (int which = 0; which < 4; which++) {
        long reps = 1;
        while (run(which, reps) * (double)reps * S < atof(argv[4]))
            reps *= 2;
        printf("%s", names[which]);
        for (int k = 0; k < atoi(argv[3]); k++)
            printf(" %.3f", 1e9 * run(which, reps));
        printf("\n");
    }
    printf("checksum %.17g\n", sink);
    return 0;
}
"""

# -- Pinocchio's C++ in the same loop ------------------------------------------------------
CXX_LOOP = r"""// Times Pinocchio's aba, rnea, crba and computeCoriolisMatrix over a file's states.
#include <pinocchio/algorithm/aba.hpp>
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/joint-configuration.hpp>
#include <pinocchio/algorithm/model.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include <pinocchio/parsers/urdf.hpp>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

static double sink;

template <class F> static double run(long reps, std::size_t states, F f)
{
  double sum = 0.0;
  auto t0 = std::chrono::steady_clock::now(); // CLOCK_MONOTONIC in libstdc++
  for (long r = 0; r < reps; r++)
    for (std::size_t s = 0; s < states; s++)
      sum += f(s);
  std::chrono::duration<double> t = std::chrono::steady_clock::now() - t0;
  sink += sum;
  return t.count() / (double(reps) * states);
}

// argv: URDF, joints kept (comma-separated), states, states file, outputs file, runs, least s
int main(int argc, char ** argv)
{
  if (argc != 8)
    return 2;
  pinocchio::Model full;
  pinocchio::urdf::buildModel(argv[1], full);
  std::vector<std::string> keep;
  std::stringstream names(argv[2]);
  for (std::string name; std::getline(names, name, ',');)
    keep.push_back(name);
  std::vector<pinocchio::JointIndex> lock;
  for (pinocchio::JointIndex i = 1; i < pinocchio::JointIndex(full.njoints); i++)
    if (std::find(keep.begin(), keep.end(), full.names[i]) == keep.end())
      lock.push_back(i);
  pinocchio::Model model =
    lock.empty() ? full : pinocchio::buildReducedModel(full, lock, pinocchio::neutral(full));
  pinocchio::Data data(model);
  const std::size_t S = std::stoul(argv[3]);
  const int nq = model.nq, nv = model.nv;
  std::printf("nq %d nv %d\n", nq, nv);
  std::vector<Eigen::VectorXd> q(S, Eigen::VectorXd(nq)), v(S, Eigen::VectorXd(nv)),
    x(S, Eigen::VectorXd(nv));
  std::ifstream in(argv[4], std::ios::binary);
  for (auto * block : {&q, &v, &x})
    for (auto & row : *block)
      in.read(reinterpret_cast<char *>(row.data()), row.size() * sizeof(double));
  if (!in)
    return 3;
  std::ofstream out(argv[5], std::ios::binary);
  auto write = [&](const double * p, int k) {
    out.write(reinterpret_cast<const char *>(p), k * sizeof(double));
  };
  for (std::size_t s = 0; s < S; s++)
  {
    write(pinocchio::aba(model, data, q[s], v[s], x[s]).data(), nv);
    write(pinocchio::rnea(model, data, q[s], v[s], x[s]).data(), nv);
    data.M.setZero();
    write(pinocchio::crba(model, data, q[s]).data(), nv * nv);
    write(pinocchio::computeCoriolisMatrix(model, data, q[s], v[s]).data(), nv * nv);
  }
  out.close();
  auto report = [&](const char * name, auto f) {
    long reps = 1;
    while (run(reps, S, f) * reps * S < std::stod(argv[7]))
      reps *= 2;
    std::printf("%s", name);
    for (int k = 0; k < std::stoi(argv[6]); k++)
      std::printf(" %.3f", 1e9 * run(reps, S, f));
    std::printf("\n");
  };
  using pinocchio::aba, pinocchio::rnea, pinocchio::crba, pinocchio::computeCoriolisMatrix;
  report("FD", [&](std::size_t s) { return aba(model, data, q[s], v[s], x[s])[nv - 1]; });
  report("ID", [&](std::size_t s) { return rnea(model, data, q[s], v[s], x[s])[nv - 1]; });
  report("M", [&](std::size_t s) { return crba(model, data, q[s])(0, nv - 1); });
  report("C", [&](std::size_t s) {
    return computeCoriolisMatrix(model, data, q[s], v[s])(nv - 1, nv - 1);
  });
  std::printf("checksum %.17g\n", sink);
  return 0;
}
"""


def _cmeel_prefix() -> Path:
    """The folder of Pinocchio's C++ headers and libraries in its pip wheel (``cmeel``)."""
    here = Path(pin.__file__).resolve()
    return next((f for f in here.parents if f.name == "cmeel.prefix"), here.parents[1])


def cxx_command(source: Path, binary: Path, extra: list[str]) -> tuple[list[str] | None, str]:
    """The g++ command line of the C++ loop, or None and why it cannot be built."""
    cxx = shutil.which(os.environ.get("CXX", "g++"))
    if cxx is None:
        return None, "no C++ compiler (g++)"
    prefix = _cmeel_prefix()
    roots = [Path(d) for d in extra] + [prefix / "include", Path("/usr/local/include"),
                                        Path("/usr/include")]  # fmt: skip
    includes = []
    for header in ("pinocchio/algorithm/aba.hpp", "Eigen/Core", "urdf_model/model.h",
                   "urdf_parser/urdf_parser.h"):  # fmt: skip
        found = [f for r in roots for f in (r, r / "eigen3", r / "urdfdom", r / "urdfdom_headers")
                 if (f / header).is_file()]  # fmt: skip
        if not found:
            return None, f"no {header} in {', '.join(str(r) for r in roots)}"
        includes.append(f"-I{found[0]}")
    lib = prefix / "lib"
    return [
        cxx, *CXXFLAGS, *CXX_DEFINES, *dict.fromkeys(includes), str(source), "-o", str(binary),
        f"-L{lib}", "-lpinocchio_parsers", "-lpinocchio_default", "-lurdfdom_model",
        f"-Wl,-rpath,{lib}",
    ], ""  # fmt: skip


# -- the robots ----------------------------------------------------------------------------
def robots(tmp: Path) -> list[dict[str, Any]]:
    """mp5 (its URDF written by robomodel) and the Panda to its hand (example-robot-data)."""
    mp5 = load_robot("mp5")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the unlimited prismatic joint, said in the docs
        (tmp / "mp5.urdf").write_text(urdf_text(mp5))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        panda = load_robot(urdf_path("panda-hand"), tip="panda_hand")
    return [
        {"name": "mp5", "label": "mp5 (5 joints, RRPRR)", "robot": mp5,
         "urdf": tmp / "mp5.urdf", "joints": list(urdf_names(mp5).joints)},
        {"name": "panda", "label": "Franka Panda (7 joints, to panda_hand)", "robot": panda,
         "urdf": urdf_path("panda-hand"), "joints": [j.label for j in panda.joints]},
    ]  # fmt: skip


def operations(plan: KernelPlan) -> dict[str, int]:
    """Arithmetic operations and calls of each exported function's kernels (as the plan
    counts them: a division or square root is one)."""
    n = plan.n
    mass = plan.mass.operations if plan.mass else n * plan.mass_columns.operations
    if plan.bias is not None:
        bias = plan.bias.operations
    else:
        parts = (plan.velocity, plan.gravity, plan.friction)
        bias = sum(k.operations for k in parts if k is not None)
    forward = plan.forward.operations if plan.forward else mass + bias + cholesky_operations(n)
    inverse = plan.inverse.operations if plan.inverse else mass + bias + 2 * n * n
    if plan.coriolis is not None:
        coriolis = plan.coriolis.operations
    else:  # polarized from the velocity terms, 2n passes (the kernel plan's count)
        velocity = plan.velocity.operations if plan.velocity is not None else 0
        coriolis = 2 * n * velocity + 3 * n * n
    return {"FD": forward, "ID": inverse, "M": mass, "C": coriolis}


class Disagreement(Exception):
    """A side computes other numbers than the compiled model."""


def _rel(ours: np.ndarray, reference: np.ndarray) -> float:
    scale = np.maximum(1.0, np.abs(reference))
    return float(np.max(np.abs(ours - reference) / scale))


def _check(what: str, got: dict[str, np.ndarray], ref: dict[str, np.ndarray]) -> dict:
    worst = {f: _rel(got[f], ref[f]) for f in FUNCS}
    bad = {f: w for f, w in worst.items() if not w <= RTOL}
    if bad:
        listed = ", ".join(f"{f} {w:.2e}" for f, w in bad.items())
        raise Disagreement(f"{what} disagrees with the compiled model: {listed} (> {RTOL:g})")
    return worst


def _outputs(path: Path, n: int) -> dict[str, np.ndarray]:
    raw = np.fromfile(path, dtype=np.float64).reshape(STATES, 2 * n + 2 * n * n)
    return {"FD": raw[:, :n], "ID": raw[:, n : 2 * n],
            "M": raw[:, 2 * n : 2 * n + n * n].reshape(-1, n, n),
            "C": raw[:, 2 * n + n * n :].reshape(-1, n, n)}  # fmt: skip


def _parse(stdout: str) -> dict[str, list[float]]:
    """ns of each run, per function, from the output of a C or C++ loop."""
    rows = (line.split() for line in stdout.splitlines())
    return {w[0]: [float(v) for v in w[1:]] for w in rows if w and w[0] in FUNCS}


# -- timing from Python --------------------------------------------------------------------
def _loop(fn, args: list[tuple], reps: int) -> float:
    """Seconds per call of ``fn`` over ``reps`` passes of ``args`` (one arity per loop, so
    that no side pays for ``*args``)."""
    perf = time.perf_counter
    arity = len(args[0])
    t0 = perf()
    for _ in range(reps):
        if arity == 1:
            for (a,) in args:
                fn(a)
        elif arity == 2:
            for a, b in args:
                fn(a, b)
        elif arity == 3:
            for a, b, c in args:
                fn(a, b, c)
        elif arity == 4:
            for a, b, c, d in args:
                fn(a, b, c, d)
        else:
            for a, b, c, d, e in args:
                fn(a, b, c, d, e)
    return (perf() - t0) / (reps * len(args))


def best(fn, args: list[tuple]) -> list[float]:
    """ns per call in RUNS runs of >= MIN_RUN s each (garbage collection off)."""
    enabled = gc.isenabled()
    gc.disable()
    try:
        reps = 1
        while _loop(fn, args, reps) * reps * len(args) < MIN_RUN:
            reps *= 2
        return [1e9 * _loop(fn, args, reps) for _ in range(RUNS)]
    finally:
        if enabled:
            gc.enable()


def _run(command: list[str], what: str) -> str:
    done = subprocess.run(command, capture_output=True, text=True, check=False)
    if done.returncode != 0:
        tail = (done.stderr or done.stdout).strip().splitlines()[-3:]
        raise RuntimeError(f"{what} failed (status {done.returncode}): {' | '.join(tail)}")
    return done.stdout


# -- one robot -----------------------------------------------------------------------------
def build(spec: dict[str, Any], tmp: Path, cc: str) -> dict[str, Any]:
    """Derive, export and compile one robot (seconds: nothing here is timed)."""
    name, robot, folder = spec["name"], spec["robot"], tmp / spec["name"]
    folder.mkdir()
    t0 = time.perf_counter()
    say(f"{name}: deriving and exporting the C ...")
    exported = export_model(robot, name=name)
    files = c_files(exported)
    for file, text in files.items():
        (folder / file).write_text(text)
    flags = re.search(r"^CFLAGS \?= (.*)$", files["Makefile"], re.M)
    cflags = shlex.split(flags.group(1)) if flags else ["-std=c99", "-O2"]
    say(f"{name}: exported in {time.perf_counter() - t0:.1f} s; compiling the model ...")
    t0 = time.perf_counter()
    model = compile_model(robot, progress=False)
    src = "from the cache" if model.info.from_cache else "built"
    say(f"{name}: compiled model {src} in {time.perf_counter() - t0:.1f} s")
    t0 = time.perf_counter()
    say(f"{name}: cc {' '.join(cflags)} ...")
    (folder / "loop.c").write_text(
        C_LOOP.replace("NAME_UPPER", name.upper()).replace("NAME", name)
        .replace("STATES", str(STATES))
    )  # fmt: skip
    _run([cc, *cflags, "-o", str(folder / "loop"), str(folder / "loop.c"),
          str(folder / f"{name}.c"), "-lm"], "compiling the C loop")  # fmt: skip
    library = folder / f"lib{name}.so"
    _run([cc, *cflags, "-fPIC", "-shared", "-o", str(library), str(folder / f"{name}.c"),
          "-lm"], "compiling the shared library")  # fmt: skip
    say(f"{name}: C built in {time.perf_counter() - t0:.1f} s")
    return {**spec, "n": robot.dof, "folder": folder, "model": model, "cflags": cflags,
            "operations": operations(exported.plan), "library": library}  # fmt: skip


def measure(built: dict[str, Any], cxx: Path | None) -> dict[str, Any]:
    """Check every side on the same states, then time each."""
    name, robot, n, folder = built["name"], built["robot"], built["n"], built["folder"]
    model = built["model"]
    rng = np.random.default_rng(14)
    q = rng.uniform(-np.pi, np.pi, (STATES, n))
    qd = rng.uniform(-2.0, 2.0, (STATES, n))
    x = rng.uniform(-5.0, 5.0, (STATES, n))
    reference = {
        "FD": model.forward_dynamics(q, qd, x),
        "ID": model.inverse_dynamics(q, qd, x),
        "M": model.mass_matrix(q),
        "C": model.coriolis_matrix(q, qd),
    }
    # Pinocchio has no joint friction (the Panda's URDF gives viscous damping): the peer is
    # checked against the rigid body's answers, M qdd + C qd + g = x (C has no friction).
    friction = model.friction(qd)
    rigid = {
        "FD": model.forward_dynamics(q, qd, x + friction),
        "ID": reference["ID"] - friction,
        "M": reference["M"],
        "C": reference["C"],
    }
    (folder / "states.bin").write_bytes(np.concatenate([q, qd, x]).tobytes())
    say(f"{name}: timing the C loop ...")
    out = _run([str(folder / "loop"), str(folder / "states.bin"), str(folder / "out.bin"),
                str(RUNS), str(MIN_RUN)], "the C loop")  # fmt: skip
    agreement = {"exported C": _check("the exported C", _outputs(folder / "out.bin", n), reference)}
    times: dict[str, dict[str, list[float]]] = {"c_loop": _parse(out)}

    # the same C through ctypes, pointers to each state's rows prepared beforehand
    lib = ctypes.CDLL(str(built["library"]))
    outs = {f: np.zeros(n * n) for f in FUNCS}
    c_names = ("forward_dynamics", "inverse_dynamics", "mass_matrix", "coriolis")
    functions = {f: getattr(lib, f"{name}_{c}") for f, c in zip(FUNCS, c_names, strict=True)}
    inputs = {"FD": 3, "ID": 3, "M": 1, "C": 2}  # q, qd, x: the first so many
    for f, fn in functions.items():
        fn.argtypes = [ctypes.c_void_p] * (inputs[f] + 1)
        fn.restype = ctypes.c_int if f == "FD" else None
    rows = [tuple(a.ctypes.data + s * n * 8 for a in (q, qd, x)) for s in range(STATES)]
    ctypes_args = {f: [(*r[: inputs[f]], outs[f].ctypes.data) for r in rows] for f in FUNCS}
    got = {f: np.zeros((STATES, n * n if f in ("M", "C") else n)) for f in FUNCS}
    for s in range(STATES):
        for f in FUNCS:
            functions[f](*ctypes_args[f][s])
            got[f][s] = outs[f][: got[f].shape[1]]
    got = {f: v.reshape(reference[f].shape) for f, v in got.items()}
    agreement["ctypes"] = _check("ctypes", got, reference)

    # Pinocchio from Python, on the model the tests build
    pmodel, _ = pinocchio_model(robot)
    pdata = pmodel.createData()
    one = [tuple(s) for s in zip(q, qd, x, strict=True)]
    peer = {
        "FD": np.array([pin.aba(pmodel, pdata, *s) for s in one]),
        "ID": np.array([pin.rnea(pmodel, pdata, *s) for s in one]),
        "M": np.array([pin.crba(pmodel, pdata, s).copy() for s in q]),
        "C": np.array([pin.computeCoriolisMatrix(pmodel, pdata, *s[:2]).copy() for s in one]),
    }
    agreement["Pinocchio (Python)"] = _check("Pinocchio from Python", peer, rigid)

    say(f"{name}: timing from Python ...")
    model_args = {"FD": one, "ID": one, "M": [(s,) for s in q], "C": [s[:2] for s in one]}
    model_fn = {"FD": model.forward_dynamics, "ID": model.inverse_dynamics,
                "M": model.mass_matrix, "C": model.coriolis_matrix}  # fmt: skip
    pin_fn = {"FD": pin.aba, "ID": pin.rnea, "M": pin.crba, "C": pin.computeCoriolisMatrix}
    pin_args = {f: [(pmodel, pdata, *s) for s in model_args[f]] for f in FUNCS}
    big = [np.resize(a, (BATCH, n)) for a in (q, qd, x)]
    batch_args = {"FD": [tuple(big)], "ID": [tuple(big)], "M": [(big[0],)],
                  "C": [tuple(big[:2])]}  # fmt: skip
    times["ctypes"], times["model"], times["batch"], times["pin_python"] = {}, {}, {}, {}
    for f in FUNCS:
        times["ctypes"][f] = best(functions[f], ctypes_args[f])
        times["model"][f] = best(model_fn[f], model_args[f])
        times["batch"][f] = [t / BATCH for t in best(model_fn[f], batch_args[f])]
        times["pin_python"][f] = best(pin_fn[f], pin_args[f])

    # Pinocchio's C++ in its loop, from the URDF of the same robot
    cxx_note = ""
    if cxx is not None:
        say(f"{name}: timing Pinocchio's C++ loop ...")
        try:
            pmodel_u, _ = pinocchio_chain(built["urdf"], built["joints"])
            nq, nv = pmodel_u.nq, pmodel_u.nv
            mapped = [pinocchio_state(pmodel_u, built["joints"], *s) for s in one]
            order = mapped[0][3]
            states = np.concatenate([np.array([m[k] for m in mapped]).ravel() for k in range(3)])
            (folder / "pin_states.bin").write_bytes(states.tobytes())
            out = _run([str(cxx), str(built["urdf"]), ",".join(built["joints"]), str(STATES),
                        str(folder / "pin_states.bin"), str(folder / "pin_out.bin"),
                        str(RUNS), str(MIN_RUN)], "the C++ loop")  # fmt: skip
            if f"nq {nq} nv {nv}" not in out:
                raise Disagreement(f"the C++ model is not Pinocchio's Python one: {out[:40]!r}")
            raw = _outputs(folder / "pin_out.bin", nv)
            # Pinocchio's matrices are column-major and crba fills the upper triangle
            m_full = np.triu(raw["M"].transpose(0, 2, 1))
            m_full = m_full + np.triu(m_full, 1).transpose(0, 2, 1)
            c_full = raw["C"].transpose(0, 2, 1)  # computeCoriolisMatrix fills all of C
            cxx_out = {"FD": raw["FD"][:, order], "ID": raw["ID"][:, order],
                       "M": m_full[:, order][:, :, order],
                       "C": c_full[:, order][:, :, order]}  # fmt: skip
            agreement["Pinocchio (C++)"] = _check("Pinocchio's C++", cxx_out, rigid)
            times["pin_cxx"] = _parse(out)
        except (RuntimeError, Disagreement, OSError) as error:
            cxx_note = str(error)
            say(f"{name}: Pinocchio's C++ loop left out: {error}")
    return {
        "robot": name, "label": built["label"], "dof": n, "form": model.info.simplify,
        "operations": built["operations"], "agreement": agreement,
        "runs_ns": times, "cxx_note": cxx_note,
        "ns": {side: {f: min(v) for f, v in per.items()} for side, per in times.items()},
    }  # fmt: skip


def _ns(value: float | None) -> str:
    return "—" if value is None else f"{value:,.0f}".replace(",", " ")


def report(row: dict[str, Any]) -> None:
    ns = row["ns"]
    form = {"fourier": "canonical", "none": "general"}.get(row["form"], row["form"])
    print(f"\n{row['label']}, {form} form; best of {RUNS} runs, ns per call")
    head = (
        f"{'':<3} {'ops':>6} {'C loop':>7} {'ctypes':>7} {'model':>7} {'batch':>6} "
        f"{'pin C++':>8} {'pin py':>7} {'C++/C':>6} {'py/ctypes':>9}"
    )
    print(head)
    print("-" * len(head))
    for f in FUNCS:
        c, cxx = ns["c_loop"][f], ns.get("pin_cxx", {}).get(f)
        ratio = "—" if cxx is None else f"{cxx / c:.1f}"
        print(
            f"{f:<3} {row['operations'][f]:>6} {_ns(c):>7} {_ns(ns['ctypes'][f]):>7} "
            f"{_ns(ns['model'][f]):>7} {_ns(ns['batch'][f]):>6} {_ns(cxx):>8} "
            f"{_ns(ns['pin_python'][f]):>7} {ratio:>6} "
            f"{ns['pin_python'][f] / ns['ctypes'][f]:>9.1f}"
        )
    if row["cxx_note"]:
        print(f"Pinocchio's C++ loop: {row['cxx_note']}")
    worst = max(max(v.values()) for v in row["agreement"].values())
    print(f"agreement with the compiled model, all {STATES} states: {worst:.1e} at worst")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--json", metavar="PATH", help="write the figures as JSON here")
    parser.add_argument("--cxx-include", metavar="DIR", action="append", default=[],
                        help="a folder to search for Eigen's and urdfdom's headers")  # fmt: skip
    parser.add_argument("--no-cxx", action="store_true", help="leave out Pinocchio's C++ loop")
    args = parser.parse_args(argv)
    cc = os.environ.get("CC", "cc")
    info = machine(numpy=np.__version__, pinocchio=pin.__version__)
    rows, status, cxx, compiling, command = [], 0, None, None, None
    with tempfile.TemporaryDirectory(prefix="robomodel-bench-export-") as name:
        tmp = Path(name)
        cxx_why = "--no-cxx"
        if not args.no_cxx:
            (tmp / "loop.cpp").write_text(CXX_LOOP)
            command, cxx_why = cxx_command(tmp / "loop.cpp", tmp / "loop", args.cxx_include)
        if command is not None:  # it compiles (~1.5 min) while the robots are derived
            say("compiling Pinocchio's C++ loop in the background (g++ -O3, ~1.5 min) ...")
            compiling = subprocess.Popen(command, stdout=subprocess.PIPE,
                                         stderr=subprocess.STDOUT, text=True)  # fmt: skip
        try:
            prepared = [build(spec, tmp, cc) for spec in robots(tmp)]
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
        cxx_version = _run([command[0], "--version"], "g++").splitlines()[0] if cxx else ""
        cc_version = _run([cc, "--version"], "cc").splitlines()[0]
        cflags = prepared[0]["cflags"]
        say(f"load before timing: {[round(v, 2) for v in os.getloadavg()]}")
        try:
            rows = [measure(built, cxx) for built in prepared]
        except Disagreement as error:
            print(f"DISAGREEMENT: {error}", file=sys.stderr)
            status = 2
    after = [round(v, 2) for v in os.getloadavg()]
    load = f", load {info['load_average']} before, {after} after" if "load_average" in info else ""
    print(f"machine: {info['processor']}, {info['cpu_count']} CPUs{load}; Python {info['python']}")
    print(f"exported C: {cc_version}, {' '.join(cflags)} (its Makefile's CFLAGS)")
    if cxx is not None:
        print(f"Pinocchio {pin.__version__} C++: {cxx_version}, {' '.join(CXXFLAGS)}")
    else:
        print(f"Pinocchio's C++ loop: not built ({cxx_why}); Python peer only")
    print("model: robomodel's compiled model from Python; batch: per state in a batch of "
          f"{BATCH}; ops: operations of the exported kernels")  # fmt: skip
    for row in rows:
        report(row)
    print()
    verdicts = {}
    for (robot, f), target in TARGETS.items():
        for row in (r for r in rows if r["robot"] == robot):
            value = row["ns"]["c_loop"][f]
            verdict = "met" if value <= target else "MISSED"
            verdicts[f"{robot} {f}"] = {"ns": value, "target_ns": target, "verdict": verdict}
            print(f"target {robot} {f}, exported C in a C loop: {value:.0f} ns "
                  f"(<= {target:g} ns): {verdict}")  # fmt: skip
    if args.json:
        figures = {
            "machine": {**info, "load_after": after}, "cc": cc_version, "cflags": cflags,
            "cxx": cxx_version, "cxxflags": CXXFLAGS if cxx else None, "cxx_note": cxx_why,
            "states": STATES, "runs": RUNS, "min_run_s": MIN_RUN, "rows": rows,
            "targets": verdicts,
        }  # fmt: skip
        atomic_write_text(args.json, to_json(figures))
        print(f"figures written to {args.json}")
    return status


if __name__ == "__main__":
    sys.exit(main())
