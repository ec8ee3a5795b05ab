"""The command line's arguments: every verb, option, unit and default, in one place.

Examples
--------
>>> args = build_parser().parse_args(normalise(["fk", "mp5", "--q", "-0.1,0,0,0,0"]))
>>> args.command, args.q
('fk', '-0.1,0,0,0,0')
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from typing import NoReturn

__all__ = ["build_parser", "normalise"]


class _Parser(argparse.ArgumentParser):
    """argparse, but a mistake is one line (``robomodel: error: ...``), as every other is."""

    def error(self, message: str) -> NoReturn:
        text = " ".join(message.split())[:300]
        if "--symbolic" in text:
            text += "; only 'derive' can keep parameters symbolic"
        self.exit(2, f"robomodel: error: {self.prog}: {text} (see '{self.prog} --help')\n")


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of every verb; ``args.command`` names the verb."""
    from robomodel.core.version import __version__

    parser = _Parser(
        prog="robomodel",
        description="Mathematical models of serial robots: readable equations, trusted "
        "numbers. SI units throughout: m, rad, kg, s, N, N·m. 'robomodel VERB --help' "
        "describes each verb.",
    )
    parser.add_argument("--version", action="version", version=f"robomodel {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="VERB", parser_class=_Parser)

    sub.add_parser(
        "catalog", help="list the built-in robots", description="List the built-in robots."
    )
    c = sub.add_parser(
        "cache",
        help="list (or --clear) the compiled models on disk",
        description="List the compiled kernels in the cache folder (ROBOMODEL_CACHE_DIR, "
        "default the user cache), or delete them with --clear.",
    )
    c.add_argument("--clear", action="store_true", help="delete every cached build")

    def robot_args(p: argparse.ArgumentParser, *, symbolic: bool = False) -> None:
        p.add_argument(
            "robot", help="catalog name (e.g. mp5), or a robot file: TOML, or URDF (.urdf)"
        )
        if symbolic:
            p.add_argument(
                "--symbolic", metavar="NAMES",
                help="parameters to keep symbolic, e.g. a2,m5 (or 'all'); default none",
            )  # fmt: skip
        p.add_argument("--set", action="append", metavar="NAME=VALUE",
                       help="set parameters, e.g. a2=0.25,m5=10, SI units; repeatable")  # fmt: skip
        p.add_argument("--base", metavar="LINK", help="URDF: the link the chain starts at "
                       "(default: the root)")  # fmt: skip
        p.add_argument("--tip", metavar="LINK", help="URDF: the link the chain ends at "
                       "(default: the tip of the only chain)")  # fmt: skip

    im = sub.add_parser(
        "import",
        help="write a URDF arm as a robot file (TOML) a person can read and edit",
        description="Read the chain --base .. --tip of a URDF file and write it as a robomodel "
        "robot file: joint transforms as factors, names kept, numbers as the URDF gives them.",
    )
    robot_args(im)
    im.add_argument("-o", "--out", metavar="FILE",
                    help="the .toml file to write (default: the terminal)")  # fmt: skip

    ex = sub.add_parser(
        "export-urdf",
        help="write a robot as URDF (kinematics and inertias, no meshes)",
        description="Write the robot as a URDF file that Pinocchio and MuJoCo load with the "
        "same dynamics. Named frames and the tool become fixed links.",
    )
    robot_args(ex)
    ex.add_argument("-o", "--out", metavar="FILE",
                    help="the .urdf file to write (default: the terminal)")  # fmt: skip

    xc = sub.add_parser(
        "export",
        help="write the model as standalone code: C, Python (numpy) or Octave/MATLAB",
        description="Write controller-ready code of the model that needs nothing of robomodel "
        "at run time: M(q), C(q, qd), g(q), friction, the bias, inverse and forward dynamics, "
        "the tool frame, the Jacobian, the link frames and P(q), in SI units. C: NAME.h, "
        "NAME.c (C99, no allocation, no globals, only libm), example.c and a Makefile; "
        "Python: NAME.py (numpy; one state or a batch); Octave: NAME_<function>.m files.",
    )
    robot_args(xc)
    xc.add_argument("--lang", required=True, choices=["c", "python", "octave"],
                    help="the language of the code")  # fmt: skip
    xc.add_argument("--out", required=True, metavar="DIR",
                    help="the folder to write (new, empty, or an earlier export)")  # fmt: skip
    xc.add_argument("--name", metavar="NAME", help="the identifier that prefixes the code "
                    "(default: the robot's name made one, e.g. mp5)")  # fmt: skip

    d = sub.add_parser(
        "derive",
        help="derive and print the symbolic model",
        description="Derive the model symbolically and print it: transition matrices, M(q), "
        "C(q, qd), g(q), friction, Lagrange's equations and, with --forces, the exact "
        "reductions. Parameters may stay symbolic (--symbolic).",
    )
    robot_args(d, symbolic=True)
    d.add_argument("--format", choices=["text", "latex", "mathematica", "json"], default="text",
                   help="output format (default: text)")  # fmt: skip
    d.add_argument("--forces", metavar="Q1,...,Qn",
                   help="constant generalized forces for the closed forms, N·m | N "
                        "(default: the symbols Q1..Qn)")  # fmt: skip
    d.add_argument("--out", metavar="FILE", help="write to this file (default: the terminal)")

    f = sub.add_parser(
        "fk",
        help="forward kinematics at one configuration",
        description="The frames A_0i of every link, the named frames, the tool frame and the "
        "gripper point at one configuration q, in the base frame O0 (m).",
    )
    robot_args(f)
    f.add_argument("--q", required=True, metavar="Q1,...,Qn", help="joint values, rad | m")
    f.add_argument("--json", action="store_true", help="print JSON (default: a table)")

    y = sub.add_parser(
        "dynamics",
        help="M, C, g, h and forward/inverse dynamics at one state",
        description="The mass matrix M (kg·m² | kg), Coriolis matrix C, gravity g and bias "
        "h = C qd + g + F (N·m | N) at one state; with --tau the accelerations, with --qdd "
        "the forces.",
    )
    robot_args(y)
    y.add_argument("--q", required=True, metavar="Q1,...,Qn", help="joint values, rad | m")
    y.add_argument("--qd", metavar="QD1,...,QDn",
                   help="joint velocities, rad/s | m/s (default: zero)")  # fmt: skip
    y.add_argument("--tau", metavar="Q1,...,Qn",
                   help="generalized forces, N·m | N: gives qdd (default: none)")  # fmt: skip
    y.add_argument("--qdd", metavar="QDD1,...,QDDn",
                   help="joint accelerations, rad/s² | m/s²: gives tau (default: none)"
                   )  # fmt: skip
    y.add_argument("--json", action="store_true", help="print JSON (default: text)")

    rg = sub.add_parser(
        "regressor",
        help="the dynamics as Y(q, qd, qdd) times the parameters, and the base parameters",
        description="The regressor Y (n x p) with tau = Y pi at one state: per link m, mx, my, "
        "mz (kg, kg·m), Ixx, Ixy, Iyy, Ixz, Iyz, Izz (kg·m² about O_i in O_i's axes), then "
        "per joint viscous and Coulomb friction and rotor armature where the file has them; "
        "and the base parameters, the combinations a motion can reveal, with their exact "
        "expressions.",
    )
    robot_args(rg)
    rg.add_argument("--q", required=True, metavar="Q1,...,Qn", help="joint values, rad | m")
    rg.add_argument("--qd", metavar="QD1,...,QDn",
                    help="joint velocities, rad/s | m/s (default: zero)")  # fmt: skip
    rg.add_argument("--qdd", metavar="QDD1,...,QDDn",
                    help="joint accelerations, rad/s² | m/s² (default: zero)")  # fmt: skip
    rg.add_argument("--json", action="store_true", help="print JSON (default: text)")

    exc = sub.add_parser(
        "excite",
        help="an excitation trajectory for identification (periodic Fourier series)",
        description="Optimise periodic finite-Fourier-series joint trajectories for the "
        "condition number of the stacked base regressor, within the robot file's position "
        "and velocity limits and an acceleration bound; write trajectory.csv (t, q, qd, qdd), "
        "excitation.json, figures (with the forces the file's parameters need) and a "
        "report. Run trajectory.csv on the robot, log its forces, then robomodel identify.",
    )
    robot_args(exc)
    exc.add_argument("--duration", type=float, required=True, metavar="T",
                     help="the length of the motion, s (--periods periods of it)")  # fmt: skip
    exc.add_argument("--out", required=True, metavar="DIR", help="the results folder")
    exc.add_argument("--harmonics", type=int, default=5, metavar="L",
                     help="harmonics per joint (default: 5)")  # fmt: skip
    exc.add_argument("--periods", type=int, default=1, metavar="K",
                     help="periods within --duration: base frequency K/T Hz "
                     "(default: 1)")  # fmt: skip
    exc.add_argument("--samples", type=int, default=200,
                     help="samples per period for the criterion and the limits "
                     "(default: 200)")  # fmt: skip
    exc.add_argument("--rate", type=float, metavar="HZ",
                     help="write trajectory.csv at this rate, Hz: the robot controller's "
                     "(default: the --samples per period)")  # fmt: skip
    exc.add_argument("--velocity", metavar="V1,...,Vn",
                     help="velocity bound, rad/s | m/s, one number or one per joint "
                     "(default: the file's limits, else 2 rad/s, 0.5 m/s)")  # fmt: skip
    exc.add_argument("--acceleration", metavar="A1,...,An",
                     help="acceleration bound, rad/s² | m/s², one number or one per joint "
                     "(default: 10 rad/s², 2 m/s²)")  # fmt: skip
    exc.add_argument("--q-start", metavar="Q1,...,Qn",
                     help="the position the motion starts and ends at, rad | m "
                     "(default: the middle of each range)")  # fmt: skip
    exc.add_argument("--no-rest", action="store_true",
                     help="do not start and end at rest")  # fmt: skip
    exc.add_argument("--seed", type=int, default=0, help="of the random start (default: 0)")
    exc.add_argument("--starts", type=int, default=1,
                     help="random starts; the best is kept (default: 1)")  # fmt: skip
    exc.add_argument("--max-iterations", type=int, default=100,
                     help="of the optimiser per start (default: 100)")  # fmt: skip
    exc.add_argument("--no-plots", action="store_true", help="write no figures")

    idf = sub.add_parser(
        "identify",
        help="estimate the base parameters from a log of measured motion and drive forces",
        description="Read a log (CSV: t, q1..qn, tau1..taun, optionally qd1..qdn, qdd1..qddn; "
        "SI units), filter and differentiate it where the rates are missing (zero-phase "
        "Butterworth), estimate the base parameters by least squares with their standard "
        "deviations, and write identified.json, identified.toml (the robot file corrected as "
        "little as possible to those estimates), prediction.csv and a report.",
    )
    robot_args(idf)
    idf.add_argument("--data", required=True, metavar="LOG.csv", help="the measured log")
    idf.add_argument("--out", required=True, metavar="DIR", help="the results folder")
    idf.add_argument("--method", choices=["ols", "wls"], default="wls",
                     help="ordinary or weighted (per joint) least squares "
                     "(default: wls)")  # fmt: skip
    idf.add_argument("--consistent", action="store_true",
                     help="physically consistent estimates: positive definite inertias, "
                     "friction and armature not negative")  # fmt: skip
    idf.add_argument("--friction", action="store_true",
                     help="estimate viscous and Coulomb friction also where the file "
                     "has none")  # fmt: skip
    idf.add_argument("--cutoff", type=float, metavar="HZ",
                     help="low-pass cut-off for the log, Hz (default: 2%% of the sampling rate; "
                     "a few times the highest frequency of the motion)")  # fmt: skip
    idf.add_argument("--decimate", type=int, metavar="K",
                     help="fit on every K-th sample (default: rate / (2 cutoff) for a "
                     "filtered log, else 1)")  # fmt: skip
    idf.add_argument("--no-plots", action="store_true", help="write no figures")

    def progress_args(p: argparse.ArgumentParser) -> None:
        bar = p.add_mutually_exclusive_group()
        bar.add_argument("--progress", dest="progress", action="store_true", default=None,
                         help="show a progress bar (default: on a terminal)")  # fmt: skip
        bar.add_argument("--no-progress", dest="progress", action="store_false",
                         help="never show a progress bar")  # fmt: skip

    def simulation_args(p: argparse.ArgumentParser) -> None:
        p.add_argument("--q0", metavar="Q1,...,Qn",
                       help="initial joint values, rad | m (default: zero)")  # fmt: skip
        p.add_argument("--qd0", metavar="QD1,...,QDn",
                       help="initial joint velocities, rad/s | m/s (default: zero)")  # fmt: skip
        p.add_argument("--rtol", type=float, default=1e-10,
                       help="relative tolerance of the integrator (default: 1e-10)")  # fmt: skip
        p.add_argument("--atol", type=float, default=1e-12,
                       help="absolute tolerance of the integrator (default: 1e-12)")  # fmt: skip
        p.add_argument("--samples", type=int, metavar="N",
                       help="output samples over the run (default: 1001; run: 2001)")  # fmt: skip
        progress_args(p)

    s = sub.add_parser(
        "simulate",
        help="simulate the robot under given generalized forces",
        description="Integrate M(q) qdd + C(q, qd) qd + g(q) + F(qd) = Q from (q0, qd0) and write "
        "trajectory.csv (t,q1..,qd1..,qdd1..,Q1..,x,y,z), energy.csv, summary.json and plots.",
    )
    robot_args(s)
    s.add_argument("--forces", required=True, metavar="Q1,...,Qn",
                   help="numbers (N·m | N) or expressions of t, q1.., qd1.., "
                        "e.g. '6000*sin(t),1000,700,-10*qd4,0.01'")  # fmt: skip
    s.add_argument("--t-end", type=float, default=10.0, help="end time, s (default: 10)")
    s.add_argument("--t0", type=float, default=0.0, help="start time, s (default: 0)")
    s.add_argument("--dt", type=float, help="fixed-step RK4 with this step, s, forces held "
                   "over each step (default: adaptive DOP853)")  # fmt: skip
    s.add_argument("--every", type=int, default=1, metavar="K",
                   help="with --dt: keep every K-th step (default: 1)")  # fmt: skip
    s.add_argument("--no-limits", action="store_true",
                   help="ignore the joint limits (default: stop at a limit)")  # fmt: skip
    s.add_argument("--no-plots", action="store_true", help="write the data only")
    s.add_argument("--out", metavar="FOLDER",
                   help="folder to write (default: print the summary as JSON)")  # fmt: skip
    simulation_args(s)
    s.set_defaults(samples=1001)

    r = sub.add_parser(
        "run",
        help="the paper's study (default: mp5 with the paper's forces) or any robot's",
        description="Derive, simulate, check the closed forms, compare with the paper, plot "
        "and write report.md/report.html. With no arguments: the seed paper's robot and forces.",
    )
    r.add_argument("--robot", help="catalog name or robot file (default: mp5)")
    r.add_argument("--set", action="append", metavar="NAME=VALUE",
                   help="set parameters, e.g. a2=0.25,m5=10 (SI units); repeatable")  # fmt: skip
    r.add_argument("--base", metavar="LINK", help="URDF: the link the chain starts at")
    r.add_argument("--tip", metavar="LINK", help="URDF: the link the chain ends at")
    r.add_argument("--forces", metavar="Q1,...,Qn",
                   help="generalized forces, N·m | N (default for mp5: the paper's "
                        "6000,1000,700,900,0.01)")  # fmt: skip
    r.add_argument("--t-end", type=float, help="end time, s (default: 10)")
    r.add_argument("--out", metavar="FOLDER",
                   help="folder (default: results/<robot>-paper or -study)")  # fmt: skip
    simulation_args(r)

    h = sub.add_parser(
        "reach",
        help="move the gripper to a point: IK, planned motion, drive forces, closed loop",
        description="Solve the inverse kinematics, plan the motion, compute the forces each "
        "drive must create (checked against the robot file's limits) and optionally simulate "
        "a controller following it. Writes reach.json, trajectory.csv and figures.",
    )
    robot_args(h)
    h.add_argument("--to", required=True, metavar="X,Y,Z",
                   help="target gripper point in O0, m")  # fmt: skip
    h.add_argument("--from", dest="from_", metavar="Q1,...,Qn",
                   help="start configuration, rad | m (default: zero)")  # fmt: skip
    when = h.add_mutually_exclusive_group()
    when.add_argument("--duration", type=float, default=2.0,
                      help="motion time, s (default: 2)")  # fmt: skip
    when.add_argument(
        "--fastest", action="store_true", help="the shortest time within the drives' limits"
    )
    h.add_argument("--profile", choices=["quintic", "trapezoid", "line"], default="quintic",
                   help="the path in time (default: quintic)")  # fmt: skip
    h.add_argument("--control", choices=["none", "computed-torque", "pd"], default="none",
                   help="simulate a controller following the plan (default: none)")  # fmt: skip
    h.add_argument("--omega", type=float, default=20.0,
                   help="controller bandwidth, rad/s (default: 20)")  # fmt: skip
    h.add_argument("--mismatch", type=float, default=0.0,
                   help="simulated link masses off the model's, %% (default: 0)")  # fmt: skip
    h.add_argument("--out", required=True, metavar="FOLDER", help="folder to write")

    def scale_args(p: argparse.ArgumentParser) -> None:
        p.add_argument("--out", required=True, metavar="DIR",
                       help="the results folder (the same sweep in it is resumed)")  # fmt: skip
        p.add_argument("--scheduler", default="local", metavar="local|ADDRESS",
                       help="where the points run: this machine's cores (default) or a Dask "
                       "scheduler, e.g. tcp://10.0.0.5:8786")  # fmt: skip
        p.add_argument("--workers", type=int, metavar="N",
                       help="local workers (default: one per core)")  # fmt: skip
        p.add_argument("--seed", type=int, default=0,
                       help="of random and Latin-hypercube points and of workspace targets "
                       "(default: 0)")  # fmt: skip
        p.add_argument("--q0", metavar="Q1,...,Qn",
                       help="the start of every run, rad | m (default: zero)")  # fmt: skip
        p.add_argument("--payload-at", metavar="X,Y,Z",
                       help="where a swept payload sits in the last link's frame, m "
                       "(default: the tool point)")  # fmt: skip
        p.add_argument(
            "--samples",
            type=int,
            default=501,
            metavar="N",
            help="samples per run; the metrics are taken over them (default: 501, as "
            "robomodel reach)",
        )
        progress_args(p)

    sw = sub.add_parser(
        "sweep",
        help="a parameter study: simulate or reach at every point of a parameter grid",
        description="Vary parameters of the robot file (and 'payload', a mass at the tool "
        "point, kg) over a grid, a Latin hypercube or random points, with one compiled model "
        "for the whole sweep; at every point simulate under --forces, or move the gripper to "
        "each target and measure the drive forces. Writes results.parquet and results.csv "
        "(one row per point: inputs, then metrics), sweep.json and a report with figures.",
    )
    robot_args(sw)
    sw.add_argument("--param", action="append", default=[], metavar="NAME=LO:HI:N",
                    help="a swept parameter, its units; N grid values (default 5); "
                    "repeatable")  # fmt: skip
    sw.add_argument("--sample", choices=["grid", "lhs", "random"], default="grid",
                    help="grid of the --param values, Latin hypercube or uniform random "
                    "points (default: grid)")  # fmt: skip
    sw.add_argument("--points", type=int, metavar="K",
                    help="points of --sample lhs or random")  # fmt: skip
    what = sw.add_mutually_exclusive_group(required=True)
    what.add_argument("--forces", metavar="Q1,...,Qn",
                      help="simulate every point under these forces: numbers (N·m | N) or "
                      "expressions of t, q1.., qd1..")  # fmt: skip
    what.add_argument(
        "--reach",
        action="append",
        metavar="X,Y,Z",
        help="reach this target in O0, m, from every point; repeatable",
    )
    what.add_argument("--targets", choices=["workspace"],
                      help="reach targets drawn from the reachable workspace")  # fmt: skip
    sw.add_argument("--target-count", type=int, default=100, metavar="M",
                    help="with --targets workspace: how many (default: 100)")  # fmt: skip
    sw.add_argument("--t-end", type=float, default=1.0,
                    help="simulated time, or the duration of each planned motion, s "
                    "(default: 1)")  # fmt: skip
    sw.add_argument(
        "--qd0",
        metavar="QD1,...,QDn",
        help="with --forces: initial velocities, rad/s | m/s (default: 0)",
    )
    sw.add_argument("--rtol", type=float, default=1e-10,
                    help="relative tolerance of the integrator (default: 1e-10)")  # fmt: skip
    sw.add_argument("--atol", type=float, default=1e-12,
                    help="absolute tolerance of the integrator (default: 1e-12)")  # fmt: skip
    sw.add_argument(
        "--metrics",
        metavar="NAMES",
        help="peak_force, rms_force, final_state, tool_error (reaching), "
        "energy_residual (simulating), status (default: all that apply)",
    )
    scale_args(sw)

    sz = sub.add_parser(
        "sizing",
        help="which drive force each joint needs over a workspace and payload range",
        description="A sweep preset: move the gripper to targets drawn from the reachable "
        "workspace with every payload (a mass at the tool point) in the range, along planned "
        "motions of --duration, and report each drive's largest peak and RMS force per "
        "payload, where it occurs and whether the robot file's force limit holds.",
    )
    robot_args(sz)
    sz.add_argument("--payload", required=True, metavar="LO:HI[:N]",
                    help="payload range, kg (N values, default 5)")  # fmt: skip
    sz.add_argument("--target-count", type=int, default=200, metavar="M",
                    help="workspace targets (default: 200)")  # fmt: skip
    sz.add_argument("--duration", type=float, default=2.0,
                    help="the time of each motion, s (default: 2)")  # fmt: skip
    sz.add_argument("--param", action="append", default=[], metavar="NAME=LO:HI:N",
                    help="other parameters to vary as well; repeatable")  # fmt: skip
    scale_args(sz)

    a = sub.add_parser(
        "analytic",
        help="approximate analytic solutions by the method of polynomial transformations",
        description="Apply the method of polynomial transformations (Poincaré–Dulac normal "
        "form) to each group of coupled joints: says whether it applies and why; gives the "
        "frequencies, their amplitude dependence and q(t) as a sum of harmonics where it "
        "does, a Taylor series in t with its radius of validity where it does not, all "
        "compared with integration. Writes analytic.json, normal_form.*, comparison.csv, "
        "figures and a report. Exit status 1 when the method applies to no group.",
    )
    robot_args(a)
    a.add_argument("--forces", metavar="Q1,...,Qn",
                   help="constant generalized forces, N·m | N (default: 0)")  # fmt: skip
    a.add_argument("--controller", choices=["none", "pd"], default="none",
                   help="close the loop with a PD controller (default: none)")  # fmt: skip
    a.add_argument("--kp", metavar="K", help="PD stiffness, one value or n values, "
                   "N·m/rad | N/m (required with --controller pd)")  # fmt: skip
    a.add_argument("--kd", metavar="K", help="PD damping, one value or n values, "
                   "N·m·s/rad | N·s/m (default: 0)")  # fmt: skip
    a.add_argument("--reference", metavar="Q1,...,Qn",
                   help="PD set point, rad | m (default: 0)")  # fmt: skip
    a.add_argument("--no-gravity-compensation", action="store_true",
                   help="PD without the + g(q) term (default: with it)")  # fmt: skip
    a.add_argument("--q0", metavar="Q1,...,Qn", help="initial positions, rad | m (default: "
                   "rest at 0, or 0.1 off the equilibrium where it is elsewhere or with "
                   "PD)")  # fmt: skip
    a.add_argument("--qd0", metavar="QD1,...,QDn",
                   help="initial velocities, rad/s | m/s (default: 0)")  # fmt: skip
    a.add_argument("--about", metavar="Q1,...,Qn",
                   help="expand about this equilibrium q*, rad | m (default: searched for: "
                        "the stable one nearest the set point, or q = 0 without PD)")  # fmt: skip
    a.add_argument("--order", type=int, default=5, metavar="N",
                   help="truncation degree (default: 5); the cost grows as C(2k+N, N) "
                        "coefficients for a group of k joints")  # fmt: skip
    a.add_argument("--t-end", type=float, default=10.0,
                   help="comparison span, s (default: 10)")  # fmt: skip
    a.add_argument("--out", metavar="FOLDER",
                   help="folder to write (default: results/ROBOT-analytic)")  # fmt: skip
    return parser


def normalise(argv: Sequence[str]) -> list[str]:
    """Let vectors start with a minus sign: ``--q -0.1,0.2`` as well as ``--q=-0.1,0.2``."""
    vector_options = {"--q", "--qd", "--qdd", "--tau", "--forces", "--q0", "--qd0", "--to"}
    vector_options |= {"--from", "--reference", "--kp", "--kd", "--about"}
    vector_options |= {"--reach", "--payload", "--payload-at", "--param"}
    out, items = [], list(argv)
    i = 0
    while i < len(items):
        if items[i] in vector_options and i + 1 < len(items):
            out.append(f"{items[i]}={items[i + 1]}")
            i += 2
            continue
        out.append(items[i])
        i += 1
    return out
