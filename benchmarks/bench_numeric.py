"""Numeric benchmark: robomodel's compiled model beside Pinocchio, in the same process.

Two robots: the paper's robot mp5 (4 revolute joints, 1 prismatic) and one random 7-link
robot (``random_robot(0, 7)`` of ``tests/robots.py``: skew constant rotations, revolute and
prismatic joints, full inertias). Pinocchio's model is rebuilt from the same description by
``tests/pinocchio_builder.py``; our model is ``compile_model(robot)`` (compiled, or loaded
from the cache, before any timing).

Cases, each timed in interleaved rounds (ours, peer, ours, peer, ...; the median round is
reported, garbage collection off while timing):

1. forward dynamics, one state from Python: ``m.forward_dynamics(q, v, tau)`` beside
   ``pin.aba(model, data, q, v, tau)``; target ours/peer <= 1;
2. inverse dynamics, one state: ``m.inverse_dynamics(q, v, a)`` beside ``pin.rnea``;
   target ours/peer <= 1;
3. forward dynamics of a batch of 100 000 states: ours on (N, n) arrays beside a Python loop
   over ``pin.aba`` (timed on 10 000 of the states and scaled; target peer/ours >= 30, issue
   30) and beside
   ``pin.abaInParallel(1, pin.ModelPool(model), q, v, tau, a)`` on (n, N) column-major
   arrays and ONE thread (Pinocchio writes into a preallocated ``a``; ours allocates its
   result); target peer/ours >= 10;
4. a 10 s simulation from rest under constant forces at rtol 1e-10, atol 1e-12:
   ``simulate(m, forces, 10.0, samples=2)`` (DOP853 in C) beside scipy's
   ``solve_ivp(..., method="DOP853")`` with ``pin.aba`` as the right-hand side; target
   ours/peer <= 0.1. The final states must agree to 1e-8 (absolute).

Before timing, ours and Pinocchio are checked to agree to a relative 1e-9 on random
states (also the batch, which checks the array layout Pinocchio expects); the script exits
with status 2 if they do not. A missed target does not change the exit status.

Run::

    .venv/bin/python benchmarks/bench_numeric.py
    .venv/bin/python benchmarks/bench_numeric.py --quick            # a smoke run, seconds
    .venv/bin/python benchmarks/bench_numeric.py --json numeric.json

The full run takes well under two minutes once the models are in the cache (compiling
the random robot the first time adds 10-20 s, outside the timings).
"""

from __future__ import annotations

import argparse
import gc
import statistics
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
import scipy
from scipy.integrate import solve_ivp

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))

from machine_info import machine  # noqa: E402  (beside this script)
from pinocchio_builder import pinocchio_model  # noqa: E402
from robots import random_robot  # noqa: E402

from robomodel.compiled.model import CompiledModel, compile_model  # noqa: E402
from robomodel.core.files import atomic_write_text
from robomodel.core.formatting import to_json  # noqa: E402
from robomodel.description.robot_file import load_robot  # noqa: E402
from robomodel.studies.simulation import simulate  # noqa: E402

LOOP_STATES = 10_000  # states of the Python loop over pin.aba (scaled to the batch)
RTOL = 1e-9  # ours against Pinocchio, relative to max(1, |Pinocchio's value|)
SIM_AGREEMENT = 1e-8  # final states of the two simulations, absolute
SIM_END = 10.0  # s
SIM_RTOL, SIM_ATOL = 1e-10, 1e-12
CHECK_STATES = 5

# (label, how to build the robot, constant generalized forces for the simulation)
ROBOTS: list[tuple[str, Callable[[], Any], list[float]]] = [
    ("mp5", lambda: load_robot("mp5"), [10.0, 5.0, 700.0, 2.0, 0.01]),
    ("random(0, 7)", lambda: random_robot(0, 7), [1.0] * 7),
]


# -- timing --------------------------------------------------------------------------------
def _time_calls(fn: Callable, args: tuple, calls: int) -> float:
    """Seconds per call of ``fn(*args)`` over ``calls`` calls (arguments passed directly,
    so that neither side pays for argument unpacking)."""
    perf = time.perf_counter
    if len(args) == 0:
        t0 = perf()
        for _ in range(calls):
            fn()
        return (perf() - t0) / calls
    if len(args) == 3:
        a, b, c = args
        t0 = perf()
        for _ in range(calls):
            fn(a, b, c)
        return (perf() - t0) / calls
    if len(args) == 5:
        a, b, c, d, e = args
        t0 = perf()
        for _ in range(calls):
            fn(a, b, c, d, e)
        return (perf() - t0) / calls
    raise ValueError(f"unsupported number of arguments: {len(args)}")


def _calls_for(fn: Callable, args: tuple, budget: float) -> int:
    """How many calls of ``fn`` take about ``budget`` seconds (after a warm-up)."""
    calls = 1
    while True:
        per = _time_calls(fn, args, calls)
        if per * calls >= min(0.01, budget) or calls >= 1 << 24:
            return max(1, int(budget / per))
        calls *= 4


def interleaved(
    sides: dict[str, tuple[Callable, tuple]], rounds: int, budget: float
) -> dict[str, list[float]]:
    """Per-call seconds of each side in ``rounds`` interleaved rounds of ~``budget`` s."""
    calls = {name: _calls_for(fn, args, budget) for name, (fn, args) in sides.items()}
    out: dict[str, list[float]] = {name: [] for name in sides}
    enabled = gc.isenabled()
    gc.disable()
    try:
        for _ in range(rounds):
            for name, (fn, args) in sides.items():
                out[name].append(_time_calls(fn, args, calls[name]))
    finally:
        if enabled:
            gc.enable()
    return out


def fmt_time(seconds: float) -> str:
    if seconds < 1e-6:
        return f"{seconds * 1e9:.0f} ns"
    if seconds < 1e-3:
        return f"{seconds * 1e6:.3g} us"
    if seconds < 1:
        return f"{seconds * 1e3:.3g} ms"
    return f"{seconds:.3g} s"


# -- correctness ---------------------------------------------------------------------------
class Disagreement(Exception):
    pass


def _rel(ours: np.ndarray, peer: np.ndarray) -> float:
    ours, peer = np.asarray(ours, dtype=float), np.asarray(peer, dtype=float)
    if ours.shape != peer.shape:
        raise Disagreement(f"shapes differ: ours {ours.shape}, Pinocchio {peer.shape}")
    scale = max(1.0, float(np.max(np.abs(peer))))
    return float(np.max(np.abs(ours - peer))) / scale


def random_states(rng: np.random.Generator, count: int, n: int) -> tuple[np.ndarray, ...]:
    """Positions in [-pi, pi) (rad | m), velocities in [-2, 2), forces/accelerations in
    [-5, 5), each of shape (count, n)."""
    q = rng.uniform(-np.pi, np.pi, (count, n))
    v = rng.uniform(-2.0, 2.0, (count, n))
    third = rng.uniform(-5.0, 5.0, (count, n))
    return q, v, third


def check(m: CompiledModel, pmodel, pdata, rng: np.random.Generator) -> dict[str, float]:
    """Largest relative differences, ours against Pinocchio; raises Disagreement."""
    n = m.n
    q, v, x = random_states(rng, CHECK_STATES, n)
    worst = {"forward": 0.0, "inverse": 0.0, "batch forward": 0.0, "batch layout": 0.0}
    for k in range(CHECK_STATES):
        worst["forward"] = max(
            worst["forward"],
            _rel(m.forward_dynamics(q[k], v[k], x[k]), pin.aba(pmodel, pdata, q[k], v[k], x[k])),
        )
        worst["inverse"] = max(
            worst["inverse"],
            _rel(m.inverse_dynamics(q[k], v[k], x[k]), pin.rnea(pmodel, pdata, q[k], v[k], x[k])),
        )
    per_state = np.array([pin.aba(pmodel, pdata, q[k], v[k], x[k]) for k in range(CHECK_STATES)])
    worst["batch forward"] = _rel(m.forward_dynamics(q, v, x), per_state)
    # Pinocchio's batch takes one state per column, (n, N), column-major.
    cols = [np.asfortranarray(a.T) for a in (q, v, x)]
    a = np.zeros((n, CHECK_STATES), order="F")
    pin.abaInParallel(1, pin.ModelPool(pmodel), *cols, a)
    worst["batch layout"] = _rel(a.T, per_state)
    bad = {k: w for k, w in worst.items() if not w <= RTOL}
    if bad:
        raise Disagreement(
            "robomodel and Pinocchio disagree (max relative difference "
            + ", ".join(f"{k} {w:.2e}" for k, w in bad.items())
            + f"; tolerance {RTOL:g})"
        )
    return worst


# -- the cases -----------------------------------------------------------------------------
def _case(
    name: str,
    times: dict[str, list[float]],
    ratio_name: str,
    target: float,
    extra: dict | None = None,
) -> dict[str, Any]:
    ours, peer = statistics.median(times["ours"]), statistics.median(times["peer"])
    if ratio_name == "ours/peer":
        ratio = ours / peer
        met = ratio <= target
        text = f"<= {target:g}"
    else:
        ratio = peer / ours
        met = ratio >= target
        text = f">= {target:g}"
    return {
        "case": name,
        "ours_seconds": ours,
        "peer_seconds": peer,
        "ours_rounds": times["ours"],
        "peer_rounds": times["peer"],
        "ratio_name": ratio_name,
        "ratio": ratio,
        "target": f"{ratio_name} {text}",
        "met": met,
        **(extra or {}),
    }


def bench_robot(label, make, forces, args, rng) -> dict[str, Any]:
    robot = make()
    t0 = time.perf_counter()
    m = compile_model(robot)
    load_seconds = time.perf_counter() - t0
    pmodel, _ = pinocchio_model(robot)
    pdata = pmodel.createData()
    n = m.n
    agreement = check(m, pmodel, pdata, rng)
    rounds, budget = args.rounds, args.budget
    cases = []

    # 1, 2: one state.
    q, v, x = (a[0] for a in random_states(rng, 1, n))
    times = interleaved(
        {
            "ours": (m.forward_dynamics, (q, v, x)),
            "peer": (pin.aba, (pmodel, pdata, q, v, x)),
        },
        rounds,
        budget,
    )
    cases.append(_case("forward dynamics, 1 state", times, "ours/peer", 1.0))
    times = interleaved(
        {
            "ours": (m.inverse_dynamics, (q, v, x)),
            "peer": (pin.rnea, (pmodel, pdata, q, v, x)),
        },
        rounds,
        budget,
    )
    cases.append(_case("inverse dynamics, 1 state", times, "ours/peer", 1.0))

    # 3: a batch, one thread on Pinocchio's side.
    N = args.states
    Q, V, T = random_states(rng, N, n)
    Qc, Vc, Tc = (np.asfortranarray(a.T) for a in (Q, V, T))
    A = np.zeros((n, N), order="F")
    pool = pin.ModelPool(pmodel)
    times = interleaved(
        {
            "ours": (m.forward_dynamics, (Q, V, T)),
            "peer": (lambda: pin.abaInParallel(1, pool, Qc, Vc, Tc, A), ()),
        },
        rounds,
        budget,
    )
    batch_diff = _rel(m.forward_dynamics(Q, V, T), A.T)
    if not batch_diff <= RTOL:
        raise Disagreement(f"batch of {N} states: max relative difference {batch_diff:.2e}")
    cases.append(
        _case(
            f"forward dynamics, {N} states",
            times,
            "peer/ours",
            10.0,
            {"states": N, "max_relative_difference": batch_diff},
        )
    )
    # 3b: the same batch beside a Python loop over pin.aba (issue 30: >= 30x), the loop run
    # over LOOP_STATES of the states and scaled to N (it is the same call N times).
    k = min(N, LOOP_STATES)
    rows = [(pmodel, pdata, Q[i], V[i], T[i]) for i in range(k)]

    def python_loop():
        for r in rows:
            pin.aba(*r)

    looped = interleaved(
        {"ours": (m.forward_dynamics, (Q, V, T)), "peer": (python_loop, ())}, rounds, budget
    )
    looped["peer"] = [t * N / k for t in looped["peer"]]
    cases.append(
        _case(f"forward dynamics, {N} states, vs a Python loop over pin.aba", looped,
              "peer/ours", 30.0, {"states": N, "loop_states": k})
    )  # fmt: skip
    # Where our batch time goes: M(q) and h(q, q̇) batches beside the whole (diagnostic).
    split = interleaved(
        {
            "forward": (m.forward_dynamics, (Q, V, T)),
            "mass_matrix": (lambda: m.mass_matrix(Q), ()),
            "bias": (lambda: m.bias(Q, V), ()),
        },
        max(3, rounds // 2),
        budget,
    )
    split = {k: statistics.median(t) for k, t in split.items()}

    # 4: a simulation from rest under constant forces.
    tau = np.asarray(forces, dtype=float)
    y0 = np.zeros(2 * n)
    last: dict[str, Any] = {}

    def ours_sim():
        last["ours"] = simulate(
            m, forces, SIM_END, samples=2, rtol=SIM_RTOL, atol=SIM_ATOL, progress=False
        )

    def rhs(t, y):
        return np.concatenate((y[n:], pin.aba(pmodel, pdata, y[:n], y[n:], tau)))

    def peer_sim():
        last["peer"] = solve_ivp(
            rhs, (0.0, SIM_END), y0, method="DOP853", rtol=SIM_RTOL, atol=SIM_ATOL
        )

    times = interleaved({"ours": (ours_sim, ()), "peer": (peer_sim, ())}, rounds, budget)
    traj, sol = last["ours"], last["peer"]
    if not traj.completed or not sol.success:
        raise Disagreement(
            f"simulation failed: ours {traj.status!r} ({traj.message}), "
            f"scipy {sol.status} ({sol.message})"
        )
    final_ours = np.concatenate((traj.q[-1], traj.qd[-1]))
    final_peer = sol.y[:, -1]
    diff = float(np.max(np.abs(final_ours - final_peer)))
    sim = _case(
        f"simulation {SIM_END:g} s, DOP853",
        times,
        "ours/peer",
        0.1,
        {
            "forces": list(map(float, forces)),
            "final_state_max_abs_difference": diff,
            "final_state_agrees": diff <= SIM_AGREEMENT,
            "rhs_evaluations_ours": int(traj.stats["rhs_evaluations"]),
            "rhs_evaluations_peer": int(sol.nfev),
            "steps_ours": int(traj.stats["steps"]),
            "final_state_peer": final_peer.tolist(),
        },
    )
    cases.append(sim)
    return {
        "robot": label,
        "name": m.robot.name,
        "dof": n,
        "backend": m.backend,
        "from_cache": m.info.from_cache,
        "simplify": m.info.simplify,
        "build_seconds": m.info.seconds,
        "load_seconds": load_seconds,
        "agreement_max_relative_difference": agreement,
        "cases": cases,
        "batch_split_seconds": split,
    }


# -- output --------------------------------------------------------------------------------


def report(res: dict[str, Any]) -> str:
    lines = [
        f"robot {res['robot']} ({res['dof']} joints): backend {res['backend']}, "
        + (
            "from the cache"
            if res["from_cache"]
            else f"built now in {res['build_seconds']:.1f} s (not from the cache)"
        )
        + f", simplify {res['simplify']}; agreement with Pinocchio "
        + ", ".join(f"{k} {v:.1e}" for k, v in res["agreement_max_relative_difference"].items())
    ]

    def row(*cols):
        line = f"  {cols[0]:<32} {cols[1]:>9} {cols[2]:>9}  {cols[3]:<16} {cols[4]:<17} {cols[5]}"
        return line.rstrip()

    lines.append(row("case", "ours", "peer", "ratio", "target", "result"))
    for c in res["cases"]:
        lines.append(
            row(
                c["case"],
                fmt_time(c["ours_seconds"]),
                fmt_time(c["peer_seconds"]),
                f"{c['ratio_name']} {c['ratio']:.3g}",
                c["target"],
                "MET" if c["met"] else "MISSED",
            )
        )
    sim = res["cases"][-1]
    lines.append(
        row(
            "  final state |ours - peer|",
            f"{sim['final_state_max_abs_difference']:.1e}",
            "",
            "",
            f"<= {SIM_AGREEMENT:g}",
            "MET" if sim["final_state_agrees"] else "MISSED",
        )
    )
    ev_o, ev_p = sim["rhs_evaluations_ours"], sim["rhs_evaluations_peer"]
    lines.append(row("  rhs evaluations", str(ev_o), str(ev_p), "", "", ""))
    lines.append(
        row(
            "  run time / rhs evaluations",
            fmt_time(sim["ours_seconds"] / ev_o),
            fmt_time(sim["peer_seconds"] / ev_p),
            "",
            "",
            "",
        )
    )
    batch = res["cases"][2]
    states = batch["states"]
    lines.append(
        row(
            "  batch, per state",
            fmt_time(batch["ours_seconds"] / states),
            fmt_time(batch["peer_seconds"] / states),
            "",
            "",
            "",
        )
    )
    s = res["batch_split_seconds"]
    lines.append(
        f"  our batch of {states} (diagnostic): forward dynamics {fmt_time(s['forward'])} = "
        f"{fmt_time(s['forward'] / states)}/state; alone, M(q) {fmt_time(s['mass_matrix'])} "
        f"(writes N*n*n numbers) + h(q, qd) {fmt_time(s['bias'])} = "
        f"{fmt_time(s['mass_matrix'] + s['bias'])}"
    )
    return "\n".join(lines)


# -- main ----------------------------------------------------------------------------------
def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="fewer rounds and states (smoke)")
    parser.add_argument("--rounds", type=int, help="interleaved rounds per case (default 7)")
    parser.add_argument("--states", type=int, help="states of the batch case (default 100000)")
    parser.add_argument("--json", metavar="PATH", help="write the results as JSON here")
    parser.add_argument("--seed", type=int, default=20240531, help="seed of the random states")
    args = parser.parse_args(argv)
    args.rounds = args.rounds or (3 if args.quick else 7)
    args.states = args.states or (10_000 if args.quick else 100_000)
    args.budget = 0.02 if args.quick else 0.15  # seconds per side per round (at least 1 call)
    if args.rounds < 1 or args.states < 1:
        parser.error("--rounds and --states must be at least 1")

    info = machine(numpy=np.__version__, scipy=scipy.__version__, pinocchio=pin.__version__)
    load = f", load {info['load_average']}" if "load_average" in info else ""
    print(
        f"machine: {info['processor']} ({info['machine']}), {info['cpu_count']} CPUs{load}; "
        f"Python {info['python']}, numpy {info['numpy']}, scipy {info['scipy']}, "
        f"pinocchio {info['pinocchio']}"
    )
    print(
        f"{args.rounds} interleaved rounds per case (median shown), batch of {args.states} "
        f"states{' (--quick)' if args.quick else ''}; peer = Pinocchio, one thread"
    )
    rng = np.random.default_rng(args.seed)
    results = []
    start = time.perf_counter()
    for label, make, forces in ROBOTS:
        try:
            res = bench_robot(label, make, forces, args, rng)
        except Disagreement as exc:
            print(f"error: robot {label}: {exc}", file=sys.stderr)
            return 2
        results.append(res)
        print()
        print(report(res))
    total = time.perf_counter() - start
    print()
    missed = [f"{r['robot']}: {c['case']}" for r in results for c in r["cases"] if not c["met"]]
    print(f"targets missed: {len(missed)}" + (f" ({'; '.join(missed)})" if missed else ""))
    print(f"total {total:.1f} s")

    if args.json:
        figures = {
            "machine": info,
            "rounds": args.rounds,
            "states": args.states,
            "quick": args.quick,
            "seed": args.seed,
            "seconds_total": total,
            "robots": results,
        }
        atomic_write_text(args.json, to_json(figures))
        print(f"results written to {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
