"""The options of the verbs that study a robot's motion: ``excite``, ``identify``,
``simulate``, ``run``, ``reach``, ``sweep``, ``sizing``, ``analytic``."""

from __future__ import annotations

import argparse

from robomodel.cli.options import (
    Parser,
    Verb,
    choices,
    progress_args,
    robot_args,
    simulation_args,
    tolerance_args,
)

__all__ = ["FIGURE_VERBS", "STUDY_VERBS", "figure_args", "metrics_help"]


def figure_args(p: Parser) -> None:
    """``--no-plots`` and ``--svg``: every verb that writes figures takes both."""
    p.add_argument("--no-plots", action="store_true", help="write no figures (the data only)")
    p.add_argument(
        "--svg",
        action="store_true",
        help="write every figure as SVG as well as PNG (dense curves rasterized in it)",
    )


def _excite(p: Parser) -> None:
    """The options of ``robomodel excite``."""
    robot_args(p)
    p.add_argument(
        "--duration",
        type=float,
        required=True,
        metavar="T",
        help="the length of the motion, s, 0.01 to 10000 (--periods periods of it)",
    )
    p.add_argument("--out", required=True, metavar="DIR", help="the results folder")
    _excitation_args(p)
    _optimiser_args(p)
    figure_args(p)


def _excitation_args(p: Parser) -> None:
    """The shape of ``excite``'s motion: harmonics, periods, bounds, where it starts."""
    p.add_argument(
        "--harmonics",
        type=int,
        default=5,
        metavar="L",
        help="harmonics per joint, 1 to 50 (2 or more with rest; default: 5)",
    )
    p.add_argument(
        "--periods",
        type=int,
        default=1,
        metavar="K",
        help="periods within --duration, 1 to 100: base frequency K/T Hz (default: 1)",
    )
    p.add_argument(
        "--samples",
        type=int,
        default=200,
        help="samples per period for the criterion and the limits, 4 L + 1 to 10000, and "
        "--periods × --samples ≤ 100000 (default: 200)",
    )
    p.add_argument(
        "--rate",
        type=float,
        metavar="HZ",
        help="write trajectory.csv at this rate, Hz: the robot controller's (default: the "
        "--samples per period)",
    )
    p.add_argument(
        "--velocity",
        metavar="V1,...,Vn",
        help="velocity bound, rad/s | m/s, one number or one per joint (default: the file's "
        "limits, else 2 rad/s, 0.5 m/s)",
    )
    p.add_argument(
        "--acceleration",
        metavar="A1,...,An",
        help="acceleration bound, rad/s² | m/s², one number or one per joint (default: 10 "
        "rad/s², 2 m/s²)",
    )
    p.add_argument(
        "--q-start",
        metavar="Q1,...,Qn",
        help="the position the motion starts and ends at, rad | m (default: the middle of each "
        "range)",
    )
    p.add_argument("--no-rest", action="store_true", help="do not start and end at rest")


def _optimiser_args(p: Parser) -> None:
    """How ``excite`` searches: the seed, the starts, the iterations."""
    p.add_argument("--seed", type=int, default=0, help="of the random start (default: 0)")
    p.add_argument(
        "--starts",
        type=int,
        default=1,
        help="random starts, 1 to 1000; the best is kept (default: 1)",
    )
    p.add_argument(
        "--max-iterations",
        type=int,
        default=100,
        help="of the optimiser per start (default: 100)",
    )
    p.add_argument(
        "--tolerance",
        type=float,
        default=0.01,
        help="stop a start when the condition number falls by less than this fraction over "
        "--window iterations (default: 0.01)",
    )
    p.add_argument(
        "--window", type=int, default=10, help="iterations of the stopping rule (default: 10)"
    )


def _identify(p: Parser) -> None:
    """The options of ``robomodel identify``."""
    robot_args(p)
    p.add_argument("--data", required=True, metavar="LOG.csv", help="the measured log")
    p.add_argument("--out", required=True, metavar="DIR", help="the results folder")
    p.add_argument(
        "--method",
        choices=choices("identify", "--method"),
        default="wls",
        help="ordinary or weighted (per joint) least squares (default: wls)",
    )
    p.add_argument(
        "--consistent",
        action=argparse.BooleanOptionalAction,
        default=True,
        help="physically consistent estimates: positive semi-definite pseudo-inertias, "
        "friction and armature not negative, so the written robot file loads (the default; "
        "--no-consistent: least squares alone)",
    )
    p.add_argument(
        "--friction",
        action="store_true",
        help="estimate viscous and Coulomb friction also where the file has none",
    )
    p.add_argument(
        "--cutoff",
        type=float,
        metavar="HZ",
        help="low-pass cut-off for the log, Hz (default: 2%% of the sampling rate; a few times "
        "the highest frequency of the motion)",
    )
    p.add_argument(
        "--decimate",
        type=int,
        metavar="K",
        help="fit on every K-th sample (default: rate / (2 cutoff) for a filtered log, else 1)",
    )
    figure_args(p)


def _simulate(p: Parser) -> None:
    """The options of ``robomodel simulate``."""
    robot_args(p)
    p.add_argument(
        "--forces",
        required=True,
        metavar="Q1,...,Qn",
        help="numbers (N·m | N) or expressions of t, q1.., qd1.., e.g. "
        "'6000*sin(t),1000,700,-10*qd4,0.01'",
    )
    p.add_argument("--t-end", type=float, default=10.0, help="end time, s (default: 10)")
    p.add_argument("--t0", type=float, default=0.0, help="start time, s (default: 0)")
    p.add_argument(
        "--dt",
        type=float,
        help="fixed-step RK4 with this step, s, forces held over each step (default: adaptive "
        "DOP853)",
    )
    p.add_argument(
        "--method",
        choices=choices("simulate", "--method"),
        help="the integrator: dop853 (adaptive, explicit), radau (adaptive, implicit, the exact "
        "Jacobian: for stiff motions, a high-gain controller) or rk4 (needs --dt); default: "
        "rk4 with --dt, else dop853",
    )
    p.add_argument(
        "--every",
        type=int,
        default=1,
        metavar="K",
        help="with --dt: keep every K-th step (default: 1)",
    )
    p.add_argument(
        "--no-limits",
        action="store_true",
        help="ignore the joint limits (default: stop at a limit)",
    )
    p.add_argument(
        "--saturate",
        action="store_true",
        help="clip each drive at its force limit instead of stopping the run there",
    )
    figure_args(p)
    p.add_argument(
        "--out", metavar="FOLDER", help="folder to write (default: print the summary as JSON)"
    )
    simulation_args(p)
    p.set_defaults(samples=1001)


def _run(p: Parser) -> None:
    """The options of ``robomodel run``."""
    p.add_argument("--robot", help="catalog name or robot file (default: mp5)")
    p.add_argument(
        "--set",
        action="append",
        metavar="NAME=VALUE",
        help="set parameters, e.g. a2=0.25,m5=10 (SI units); repeatable",
    )
    p.add_argument("--base", metavar="LINK", help="URDF/MJCF: the link (body) the chain starts at")
    p.add_argument("--tip", metavar="LINK", help="URDF/MJCF: the link (body) the chain ends at")
    p.add_argument(
        "--forces",
        metavar="Q1,...,Qn",
        help="generalized forces, N·m | N (default for mp5: the paper's 6000,1000,700,900,0.01)",
    )
    p.add_argument("--t-end", type=float, help="end time, s (default: 10)")
    p.add_argument(
        "--out", metavar="FOLDER", help="folder (default: results/<robot>-paper or -study)"
    )
    figure_args(p)
    simulation_args(p)


def _reach(p: Parser) -> None:
    """The options of ``robomodel reach``."""
    robot_args(p)
    p.add_argument("--to", required=True, metavar="X,Y,Z", help="target gripper point in O0, m")
    p.add_argument(
        "--orientation",
        metavar="KIND=VALUES",
        help="the tool frame's orientation at the target too: rpy=R,P,Y (rad, URDF's fixed "
        "x, y, z axes), quat=W,X,Y,Z, axis=X,Y,Z,ANGLE (rad) or matrix=9 numbers row by row",
    )
    p.add_argument(
        "--redundancy",
        choices=choices("reach", "--redundancy"),
        default="start",
        help="which solution an arm with joints to spare takes: nearest the start or nearest "
        "the joint-range centres (default: start)",
    )
    p.add_argument(
        "--from",
        dest="from_",
        metavar="Q1,...,Qn",
        help="start configuration, rad | m (default: zero)",
    )
    when = p.add_mutually_exclusive_group()
    when.add_argument("--duration", type=float, help="motion time, s (default: 2)")
    when.add_argument(
        "--fastest",
        action="store_true",
        help="the shortest time within the drives' force and velocity limits: the "
        "time-optimal motion along --path (with --profile quintic|trapezoid|line: that "
        "profile stretched until its limits hold)",
    )
    p.add_argument(
        "--profile",
        choices=choices("reach", "--profile"),
        help="the motion in time (default: quintic; with --fastest: time-optimal)",
    )
    p.add_argument(
        "--path",
        choices=choices("reach", "--path"),
        default="free",
        help="the time-optimal motion's path: free (the fastest motion of all, by "
        "collocation; needs casadi), the straight joint-space line or the tool's straight "
        "line (default: free)",
    )
    p.add_argument(
        "--control",
        choices=choices("reach", "--control"),
        default="none",
        help="simulate a controller following the plan (default: none)",
    )
    p.add_argument(
        "--omega", type=float, default=20.0, help="controller bandwidth, rad/s (default: 20)"
    )
    p.add_argument(
        "--method",
        choices=choices("reach", "--method"),
        default="dop853",
        help="the closed loop's integrator: dop853 (explicit; refuses an --omega too fast to "
        "follow) or radau (implicit, the exact Jacobian: any --omega; default: dop853)",
    )
    p.add_argument(
        "--mismatch",
        type=float,
        default=0.0,
        help="simulated link masses off the model's, %% (default: 0)",
    )
    p.add_argument("--out", required=True, metavar="FOLDER", help="folder to write")
    figure_args(p)


def _scale_args(p: Parser) -> None:
    """What ``sweep`` and ``sizing`` share: the folder, where the points run, each run."""
    p.add_argument(
        "--out",
        required=True,
        metavar="DIR",
        help="the results folder (the same sweep in it is resumed)",
    )
    p.add_argument(
        "--scheduler",
        default="local",
        metavar="local|ADDRESS",
        help="where the points run: this machine's cores (default) or a Dask scheduler, e.g. "
        "tcp://10.0.0.5:8786",
    )
    p.add_argument("--workers", type=int, metavar="N", help="local workers (default: one per core)")
    p.add_argument(
        "--seed",
        type=int,
        default=0,
        help="of random and Latin-hypercube points and of workspace targets (default: 0)",
    )
    p.add_argument(
        "--q0", metavar="Q1,...,Qn", help="the start of every run, rad | m (default: zero)"
    )
    p.add_argument(
        "--payload-at",
        metavar="X,Y,Z",
        help="where a swept payload sits in the last link's frame, m (default: the tool point)",
    )
    p.add_argument(
        "--samples",
        type=int,
        default=501,
        metavar="N",
        help="samples per run; the metrics are taken over them (default: 501, as robomodel reach)",
    )
    figure_args(p)
    progress_args(p)


def metrics_help() -> str:
    """``sweep --metrics``: every metric of the library, and where each applies."""
    from robomodel.studies.sweep.spec import METRICS, ONLY

    where = {"reach": " (reaching)", "forces": " (simulating)"}
    names = ", ".join(f"{m}{where.get(ONLY.get(m, ''), '')}" for m in METRICS)
    return f"{names} (default: all that apply)"


def _sweep(p: Parser) -> None:
    """The options of ``robomodel sweep``."""
    robot_args(p)
    p.add_argument(
        "--param",
        action="append",
        default=[],
        metavar="NAME=LO:HI:N",
        help="a swept parameter, its units; N grid values (default 5); repeatable",
    )
    p.add_argument(
        "--sample",
        choices=choices("sweep", "--sample"),
        default="grid",
        help="grid of the --param values, Latin hypercube or uniform random points (default: grid)",
    )
    p.add_argument("--points", type=int, metavar="K", help="points of --sample lhs or random")
    _sweep_task_args(p)
    tolerance_args(p)
    p.add_argument("--metrics", metavar="NAMES", help=metrics_help())
    _scale_args(p)


def _sweep_task_args(p: Parser) -> None:
    """What a sweep does at each point: simulate under forces, or reach targets."""
    what = p.add_mutually_exclusive_group(required=True)
    what.add_argument(
        "--forces",
        metavar="Q1,...,Qn",
        help="simulate every point under these forces: numbers (N·m | N) or expressions of t, "
        "q1.., qd1..",
    )
    what.add_argument(
        "--reach",
        action="append",
        metavar="X,Y,Z",
        help="reach this target in O0, m, from every point; repeatable",
    )
    what.add_argument(
        "--targets",
        choices=choices("sweep", "--targets"),
        help="reach targets drawn from the reachable workspace",
    )
    p.add_argument(
        "--target-count",
        type=int,
        default=100,
        metavar="M",
        help="with --targets workspace: how many (default: 100)",
    )
    p.add_argument(
        "--t-end",
        type=float,
        default=1.0,
        help="simulated time, or the duration of each planned motion, s (default: 1)",
    )
    p.add_argument(
        "--qd0",
        metavar="QD1,...,QDn",
        help="with --forces: initial velocities, rad/s | m/s (default: 0)",
    )


def _sizing(p: Parser) -> None:
    """The options of ``robomodel sizing``."""
    robot_args(p)
    p.add_argument(
        "--payload",
        required=True,
        metavar="LO:HI[:N]",
        help="payload range, kg (N values, default 5)",
    )
    p.add_argument(
        "--target-count",
        type=int,
        default=200,
        metavar="M",
        help="workspace targets (default: 200)",
    )
    p.add_argument(
        "--duration", type=float, default=2.0, help="the time of each motion, s (default: 2)"
    )
    p.add_argument(
        "--motion",
        choices=choices("sizing", "--motion"),
        default="quintic",
        help="quintic: each move a quintic of --duration s; fastest: the time-optimal motion "
        "along the joint line, within --cycle s on the least drives (beside the quintic's), "
        "or without --cycle as fast as the robot file's drives allow (default: quintic)",
    )
    p.add_argument(
        "--cycle",
        type=float,
        metavar="T",
        help="with --motion fastest: each move within T s, the drives it needs",
    )
    p.add_argument(
        "--param",
        action="append",
        default=[],
        metavar="NAME=LO:HI:N",
        help="other parameters to vary as well; repeatable",
    )
    _scale_args(p)


def _analytic(p: Parser) -> None:
    """The options of ``robomodel analytic``."""
    robot_args(p)
    p.add_argument(
        "--forces",
        metavar="Q1,...,Qn",
        help="constant generalized forces, N·m | N (default: 0)",
    )
    _controller_args(p)
    p.add_argument(
        "--q0",
        metavar="Q1,...,Qn",
        help="initial positions, rad | m (default: rest at 0, or 0.1 off the equilibrium where "
        "it is elsewhere or with PD)",
    )
    p.add_argument(
        "--qd0", metavar="QD1,...,QDn", help="initial velocities, rad/s | m/s (default: 0)"
    )
    _expansion_args(p)
    p.add_argument(
        "--out", metavar="FOLDER", help="folder to write (default: results/ROBOT-analytic)"
    )
    figure_args(p)


def _controller_args(p: Parser) -> None:
    """``analytic``'s closed loop: a PD law, its gains and set point."""
    p.add_argument(
        "--controller",
        choices=choices("analytic", "--controller"),
        default="none",
        help="close the loop with a PD controller (default: none)",
    )
    p.add_argument(
        "--kp",
        metavar="K",
        help="PD stiffness, one value or n values, N·m/rad | N/m (required with --controller pd)",
    )
    p.add_argument(
        "--kd",
        metavar="K",
        help="PD damping, one value or n values, N·m·s/rad | N·s/m (default: 0)",
    )
    p.add_argument("--reference", metavar="Q1,...,Qn", help="PD set point, rad | m (default: 0)")
    p.add_argument(
        "--no-gravity-compensation",
        action="store_true",
        help="PD without the + g(q) term (default: with it)",
    )


def _expansion_args(p: Parser) -> None:
    """``analytic``'s series: about which equilibrium, to which order, compared how long."""
    p.add_argument(
        "--about",
        metavar="Q1,...,Qn",
        help="expand about this equilibrium q*, rad | m (default: searched for: the stable one "
        "nearest the set point, or q = 0 without PD)",
    )
    p.add_argument(
        "--order",
        type=int,
        default=5,
        metavar="N",
        help="truncation degree (default: 5); the cost grows as C(2k+N, N) coefficients for a "
        "group of k joints",
    )
    p.add_argument("--t-end", type=float, default=10.0, help="comparison span, s (default: 10)")


STUDY_VERBS: dict[str, Verb] = {
    "excite": Verb(
        "an excitation trajectory for identification (periodic Fourier series)",
        "Optimise periodic finite-Fourier-series joint trajectories for the condition number of "
        "the stacked base regressor, within the robot file's position and velocity limits and "
        "an acceleration bound; write trajectory.csv (t, q, qd, qdd), excitation.json, figures "
        "(with the forces the file's parameters need) and a report. Run trajectory.csv on the "
        "robot, log its forces, then robomodel identify.",
        _excite,
    ),
    "identify": Verb(
        "estimate the base parameters from a log of measured motion and drive forces",
        "Read a log (CSV: t, q1..qn, tau1..taun, optionally qd1..qdn, qdd1..qddn; SI units), "
        "filter and differentiate it where the rates are missing (zero-phase Butterworth), "
        "estimate the base parameters by least squares with their standard deviations, and "
        "write identified.json, identified.toml (the robot file corrected as little as "
        "possible to those estimates), prediction.csv, figures (measured and predicted forces) "
        "and a report.",
        _identify,
    ),
    "simulate": Verb(
        "simulate the robot under given generalized forces",
        "Integrate M(q) qdd + C(q, qd) qd + g(q) + F(qd) = Q from (q0, qd0) and write "
        "trajectory.csv (t,q1..,qd1..,qdd1..,Q1..,x,y,z), energy.csv, summary.json and plots.",
        _simulate,
    ),
    "run": Verb(
        "the paper's study (default: mp5 with the paper's forces) or any robot's",
        "Derive, simulate, check the closed forms, compare with the paper, plot and write "
        "report.md/report.html. With no arguments: the seed paper's robot and forces.",
        _run,
    ),
    "reach": Verb(
        "move the gripper to a point: IK, planned motion, drive forces, closed loop",
        "Solve the inverse kinematics, plan the motion, compute the forces each drive must "
        "create (checked against the robot file's limits) and optionally simulate a controller "
        "following it. Writes reach.json, trajectory.csv and figures.",
        _reach,
    ),
    "sweep": Verb(
        "a parameter study: simulate or reach at every point of a parameter grid",
        "Vary parameters of the robot file (and 'payload', a mass at the tool point, kg) over a "
        "grid, a Latin hypercube or random points, with one compiled model for the whole "
        "sweep; at every point simulate under --forces, or move the gripper to each target and "
        "measure the drive forces. Writes results.parquet and results.csv (one row per point: "
        "inputs, then metrics), sweep.json and a report with figures.",
        _sweep,
    ),
    "sizing": Verb(
        "which drive force each joint needs over a workspace and payload range",
        "A sweep preset: move the gripper to targets drawn from the reachable workspace with "
        "every payload (a mass at the tool point) in the range, along planned motions of "
        "--duration, and report each drive's largest peak and RMS force per payload, where it "
        "occurs and whether the robot file's force limit holds, in tables, figures and a report.",
        _sizing,
    ),
    "analytic": Verb(
        "approximate analytic solutions by the method of polynomial transformations",
        "Apply the method of polynomial transformations (Poincaré–Dulac normal form) to each "
        "group of coupled joints: says whether it applies and why; gives the frequencies, their "
        "amplitude dependence and q(t) as a sum of harmonics where it does, a Taylor series in "
        "t with its radius of validity where it does not, all compared with integration. "
        "Writes analytic.json, normal_form.*, comparison.csv, figures and a report. Exit status "
        "1 when the method applies to no group.",
        _analytic,
    ),
}
"""These verbs: their line in ``robomodel --help``, their description, their options."""

FIGURE_VERBS = frozenset(
    {"excite", "identify", "simulate", "run", "reach", "sweep", "sizing", "analytic"}
)
"""The verbs that write figures into a results folder: each takes ``--no-plots`` (none) and
``--svg`` (SVG beside the PNG)."""
