"""Derivation benchmark: robomodel's SymbolicModel beside sympy.physics.mechanics (Kane).

Both sides derive the equations of motion of the paper's robot mp5 with every parameter
symbolic (lengths a1 a2 a4 a5; for each link i the mass m_i, centre of mass x_i y_i z_i in
O_i and inertia Ixx_i .. Iyz_i about the centre of mass in O_i axes; gravity 981/100 m/s²
along -z of O0), in the same process, in interleaved rounds (ours, theirs, ours, ...) with
sympy's cache cleared before each round.

* ours: ``m = SymbolicModel(robot); m.M; m.C; m.g`` (the simplified, canonical model);
* theirs: frames, points and rigid bodies built with ``sympy.physics.mechanics``, then
  ``KanesMethod(...).kanes_equations(bodies, loads)`` (unsimplified, no trigsimp).

Afterwards the two are checked to agree numerically (``M == KM.mass_matrix`` and
``C q̇ + g == -KM.forcing`` at random parameter values and states; the script exits with
status 2 if they do not), and the operation counts (``sympy.count_ops``) are compared. The
targets: our time <= Kane's time, and ops(our M) <= ops(Kane's M).

Run::

    .venv/bin/python benchmarks/bench_derive.py
    .venv/bin/python benchmarks/bench_derive.py --rounds 5 --json bench.json
    .venv/bin/python benchmarks/bench_derive.py --profile      # also profile our side

It takes about two minutes (most of it is the optional trigsimp of Kane's mass matrix,
which is cut off after ``--trigsimp-timeout`` seconds; 0 skips it).
"""

from __future__ import annotations

import argparse
import cProfile
import io
import pstats
import random
import signal
import statistics
import sys
import time
from typing import Any

import sympy as sp
from machine_info import machine  # beside this script
from sympy.core.cache import clear_cache
from sympy.physics import mechanics as me

from robomodel.core.files import atomic_write_text
from robomodel.core.formatting import to_json
from robomodel.description.robot_file import load_robot
from robomodel.symbolic import trigonometric
from robomodel.symbolic.lagrange import SymbolicModel

ROBOT = "mp5"
GRAVITY = sp.Rational(981, 100)  # the robot file's 9.81, as robomodel reads it (exactly)
TOLERANCE = 1e-10

# The transition A_{i-1,i} of each link of mp5 (src/robomodel/description/catalog/mp5.toml),
# left to right: ("R", axis, angle) rotates the current frame, ("T", axis, length) shifts the point.
# Joint variables are given as their index into q; lengths by name.
MP5_CHAIN: list[list[tuple[str, str, Any]]] = [
    [("R", "z", 0), ("T", "z", "a1"), ("R", "x", -sp.pi / 2)],
    [("R", "z", -sp.pi / 2), ("T", "z", "a2"), ("R", "x", 1)],
    [("T", "x", 2)],
    [("T", "x", "a4"), ("R", "x", 3)],
    [("R", "z", -sp.pi / 2), ("T", "z", "a5"), ("R", "x", 4)],
]
INERTIA_NAMES = ("Ixx", "Iyy", "Izz", "Ixy", "Ixz", "Iyz")


# -- the two derivations -----------------------------------------------------------------
def symbolic_robot():
    """mp5 with every link parameter and length symbolic (loaded once, outside timing)."""
    return load_robot(ROBOT).with_symbolic_inertia().with_parameters(symbolic=["all"])


def derive_ours(robot) -> tuple[SymbolicModel, dict[str, float]]:
    """Our derivation of M, C and g; returns the model and the time of each part."""
    stages: dict[str, float] = {}
    t0 = time.perf_counter()
    model = SymbolicModel(robot)
    for name in ("M", "C", "g"):
        getattr(model, name)
        t1 = time.perf_counter()
        stages[name] = t1 - t0
        t0 = t1
    return model, stages


def derive_kane() -> tuple[me.KanesMethod, list, list]:
    """mp5 with sympy.physics.mechanics and Kane's method (unsimplified).

    Returns the KanesMethod object, the joint coordinates q(t) and the speeds u(t) = q̇(t).
    """
    n = len(MP5_CHAIN)
    q = me.dynamicsymbols(f"q1:{n + 1}")
    u = me.dynamicsymbols(f"u1:{n + 1}")
    t = me.dynamicsymbols._t
    lengths = {name: sp.Symbol(name, real=True) for name in ("a1", "a2", "a4", "a5")}

    frame_n = me.ReferenceFrame("N")
    origin = me.Point("O0")
    origin.set_vel(frame_n, 0)
    frame, point = frame_n, origin
    bodies, loads = [], []
    count = 0
    for i, factors in enumerate(MP5_CHAIN, start=1):
        for kind, axis, arg in factors:
            count += 1
            value = q[arg] if isinstance(arg, int) else lengths.get(arg, arg)
            direction = getattr(frame, axis)
            if kind == "R":
                new_frame = me.ReferenceFrame(f"F{count}")
                new_frame.orient_axis(frame, direction, value)
                frame = new_frame
            else:
                offset = value * direction
                new_point = point.locatenew(f"P{count}", offset)
                new_point.set_vel(frame_n, point.vel(frame_n) + offset.dt(frame_n))
                point = new_point
        # frame is O_i and point its origin: the link's body.
        mass = sp.Symbol(f"m{i}", positive=True)
        x, y, z = (sp.Symbol(f"{c}{i}", real=True) for c in "xyz")
        ixx, iyy, izz, ixy, ixz, iyz = (sp.Symbol(f"{s}{i}", real=True) for s in INERTIA_NAMES)
        com = point.locatenew(f"G{i}", x * frame.x + y * frame.y + z * frame.z)
        com.v2pt_theory(point, frame_n, frame)
        dyadic = me.inertia(frame, ixx, iyy, izz, ixy=ixy, iyz=iyz, izx=ixz)
        bodies.append(me.RigidBody(f"B{i}", com, frame, mass, (dyadic, com)))
        loads.append((com, -mass * GRAVITY * frame_n.z))

    kd_eqs = [q[j].diff(t) - u[j] for j in range(n)]
    kane = me.KanesMethod(frame_n, q_ind=q, u_ind=u, kd_eqs=kd_eqs)
    kane.kanes_equations(bodies, loads)
    return kane, q, u


def kane_plain(kane: me.KanesMethod, q, u, model: SymbolicModel) -> tuple[sp.Matrix, sp.Matrix]:
    """Kane's mass matrix and forcing with q(t), u(t) replaced by our plain q, q̇ symbols
    (so that operation counts do not count the function applications q1(t))."""
    t = me.dynamicsymbols._t
    rep = {}
    for j in range(len(q)):
        rep[q[j].diff(t)] = model.qd[j]
        rep[q[j]] = model.q[j]
        rep[u[j]] = model.qd[j]
    return kane.mass_matrix.xreplace(rep), kane.forcing.xreplace(rep)


# -- checks and counts --------------------------------------------------------------------
def _numeric(matrix: sp.Matrix, values: dict[str, sp.Float]) -> list[sp.Float]:
    rep = {s: values[s.name] for s in matrix.free_symbols}
    return [sp.N(e.xreplace(rep), 30) for e in matrix]


def check_equivalence(model: SymbolicModel, mass: sp.Matrix, forcing: sp.Matrix, points: int = 3):
    """Largest relative differences of M and of h = C q̇ + g against Kane's -forcing, at
    ``points`` random parameter values and states; also g against -forcing at q̇ = 0."""
    h = model.C * sp.Matrix(model.qd) + model.g
    names = {s.name for m in (model.M, h, mass, forcing) for s in m.free_symbols}
    rng = random.Random(20240531)
    worst = {"M": 0.0, "h": 0.0, "g": 0.0}
    for _ in range(points):
        values = {name: sp.Float(rng.uniform(0.3, 2.0), 30) for name in sorted(names)}
        still = dict(values, **{s.name: sp.Float(0) for s in model.qd})
        pairs = {
            "M": (_numeric(model.M, values), _numeric(mass, values)),
            "h": (_numeric(h, values), [-v for v in _numeric(forcing, values)]),
            "g": (_numeric(model.g, still), [-v for v in _numeric(forcing, still)]),
        }
        for key, (ours, theirs) in pairs.items():
            scale = max(1.0, *(abs(float(v)) for v in theirs))
            diff = max(abs(float(a - b)) for a, b in zip(ours, theirs, strict=True)) / scale
            worst[key] = max(worst[key], diff)
    return worst


class _Timeout(Exception):
    pass


def trigsimp_ops(matrix: sp.Matrix, timeout: float) -> dict[str, Any]:
    """count_ops of ``trigsimp`` applied entry by entry, given up after ``timeout`` s."""
    if timeout <= 0:
        return {"ops": None, "seconds": None, "status": "skipped (--trigsimp-timeout 0)"}
    if not hasattr(signal, "setitimer"):
        return {"ops": None, "seconds": None, "status": "skipped (no signal.setitimer)"}

    def alarm(signum, frame):
        raise _Timeout

    old = signal.signal(signal.SIGALRM, alarm)
    done: list[sp.Expr] = []
    t0 = time.perf_counter()
    try:
        signal.setitimer(signal.ITIMER_REAL, timeout)
        for entry in matrix:
            done.append(sp.trigsimp(entry))
        signal.setitimer(signal.ITIMER_REAL, 0)
    except _Timeout:
        return {
            "ops": None,
            "seconds": time.perf_counter() - t0,
            "status": f"skipped (timed out after {timeout:g} s, {len(done)}/{len(matrix)} "
            "entries simplified)",
        }
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)
    simplified = sp.Matrix(matrix.rows, matrix.cols, done)
    return {"ops": sp.count_ops(simplified), "seconds": time.perf_counter() - t0, "status": "ok"}


def profile_ours(robot, top: int) -> str:
    """cProfile of one of our derivations: the ``top`` functions by cumulative time."""
    clear_cache()
    profiler = cProfile.Profile()
    profiler.enable()
    derive_ours(robot)
    profiler.disable()
    out = io.StringIO()
    stats = pstats.Stats(profiler, stream=out)
    stats.sort_stats("cumulative").print_stats(top)
    stats.sort_stats("tottime").print_stats(top)
    return out.getvalue()


def _clear_all_caches() -> None:
    clear_cache()
    trigonometric.clear_caches()  # the canonical form's own cache of power expansions


# -- main ---------------------------------------------------------------------------------
def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--rounds", type=int, default=3, help="timed rounds per side (>= 1)")
    parser.add_argument("--json", metavar="PATH", help="write the figures as JSON here")
    parser.add_argument(
        "--trigsimp-timeout",
        type=float,
        default=60.0,
        metavar="S",
        help="seconds allowed for trigsimp of Kane's mass matrix (0 skips it)",
    )
    parser.add_argument(
        "--profile", action="store_true", help="also cProfile one of our derivations"
    )
    parser.add_argument("--profile-top", type=int, default=25, help="rows of the profile")
    args = parser.parse_args(argv)
    if args.rounds < 1:
        parser.error("--rounds must be at least 1")

    robot = symbolic_robot()
    info = machine(sympy=sp.__version__)
    print(f"robot {ROBOT}, all parameters symbolic; {args.rounds} interleaved rounds per side")
    load = f", load {info['load_average']}" if "load_average" in info else ""
    print(
        f"machine: {info['processor']}, {info['cpu_count']} CPUs, Python {info['python']}, "
        f"sympy {info['sympy']}{load}"
    )

    ours_times, kane_times, stage_times = [], [], []
    model = kane = None
    for r in range(1, args.rounds + 1):
        _clear_all_caches()
        t0 = time.perf_counter()
        model, stages = derive_ours(robot)
        ours_times.append(time.perf_counter() - t0)
        stage_times.append(stages)

        _clear_all_caches()
        t0 = time.perf_counter()
        kane, q, u = derive_kane()
        kane_times.append(time.perf_counter() - t0)
        print(f"  round {r}: ours {ours_times[-1]:7.2f} s   Kane {kane_times[-1]:7.2f} s")

    mass, forcing = kane_plain(kane, q, u, model)
    worst = check_equivalence(model, mass, forcing)
    agree = all(v <= TOLERANCE for v in worst.values())

    ops = {
        "ours_M": sp.count_ops(model.M),
        "ours_C": sp.count_ops(model.C),
        "ours_g": sp.count_ops(model.g),
        "ours_h": sp.count_ops(model.bias),
        "kane_M": sp.count_ops(mass),
        "kane_forcing": sp.count_ops(forcing),
    }
    simp = trigsimp_ops(mass, args.trigsimp_timeout)
    ops["kane_M_trigsimp"] = simp["ops"]

    ours_med = statistics.median(ours_times)
    kane_med = statistics.median(kane_times)
    time_ratio = ours_med / kane_med
    ops_ratio = ops["ours_M"] / ops["kane_M"]
    stage_med = {k: statistics.median(s[k] for s in stage_times) for k in ("M", "C", "g")}

    def row(label: str, ours: Any, theirs: Any, ratio: Any) -> str:
        return f"{label:<34} {ours!s:>12} {theirs!s:>12} {ratio!s:>9}"

    print()
    print(row("", "robomodel", "Kane", "ratio"))
    print(row("derive time, median (s)", f"{ours_med:.2f}", f"{kane_med:.2f}", f"{time_ratio:.2f}"))
    print(row("  all rounds (s)", "", "", ""))
    for a, b in zip(ours_times, kane_times, strict=True):
        print(row("", f"{a:.2f}", f"{b:.2f}", ""))
    print(
        row(
            "  ours by part: M / C / g (s)",
            "/".join(f"{stage_med[k]:.1f}" for k in "MCg"),
            "",
            "",
        )
    )
    print(row("count_ops(M)", ops["ours_M"], ops["kane_M"], f"{ops_ratio:.2f}"))
    if simp["ops"] is not None:
        print(
            row(
                f"count_ops(M), Kane trigsimp ({simp['seconds']:.0f} s)",
                ops["ours_M"],
                simp["ops"],
                f"{ops['ours_M'] / simp['ops']:.2f}",
            )
        )
    else:
        print(f"{'count_ops(M), Kane trigsimp':<34} {simp['status']}")
    print(
        row(
            "count_ops(h = Cq'+g) / (forcing)",
            ops["ours_h"],
            ops["kane_forcing"],
            f"{ops['ours_h'] / ops['kane_forcing']:.2f}",
        )
    )
    print(row("count_ops(C), count_ops(g)", f"{ops['ours_C']}, {ops['ours_g']}", "", ""))
    print()
    print(
        "equivalence (max relative difference): "
        + ", ".join(f"{k} {v:.1e}" for k, v in worst.items())
        + (" -> agree" if agree else f" -> DISAGREE (tolerance {TOLERANCE:g})")
    )
    time_met = ours_med <= kane_med
    ops_met = ops["ours_M"] <= ops["kane_M"] and (
        simp["ops"] is None or ops["ours_M"] <= simp["ops"]
    )
    print(f"target time  (ours <= Kane):       {'met' if time_met else 'NOT met'}")
    print(f"target ops M (ours <= Kane's):     {'met' if ops_met else 'NOT met'}")

    if args.profile:
        print()
        print("cProfile of one of our derivations:")
        print(profile_ours(robot, args.profile_top))

    if args.json:
        figures = {
            "robot": ROBOT,
            "rounds": args.rounds,
            "machine": info,
            "seconds": {
                "ours": ours_times,
                "kane": kane_times,
                "ours_median": ours_med,
                "kane_median": kane_med,
                "ratio_ours_over_kane": time_ratio,
                "ours_median_by_part": stage_med,
            },
            "count_ops": ops,
            "count_ops_ratio_M": ops_ratio,
            "kane_trigsimp": simp,
            "equivalence_max_relative_difference": worst,
            "equivalent": agree,
            "targets": {"time": time_met, "ops_M": ops_met},
        }
        atomic_write_text(args.json, to_json(figures))
        print(f"figures written to {args.json}")

    if not agree:
        print("error: robomodel and Kane's method disagree", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
