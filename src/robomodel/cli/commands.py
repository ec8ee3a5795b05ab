"""Command line: a thin shell over the library; every command is one library call.

``robomodel run`` (the paper's study) · ``robomodel simulate ROBOT --forces ... --out DIR`` ·
``robomodel reach ROBOT --to x,y,z --out DIR`` ·
``robomodel analytic ROBOT [--controller pd --kp ... --kd ...] [--order N] --out DIR`` ·
``robomodel catalog`` · ``robomodel derive ROBOT`` · ``robomodel fk ROBOT --q ...`` ·
``robomodel dynamics ROBOT --q ... --qd ... [--tau ... | --qdd ...]`` ·
``robomodel export ROBOT --lang c|python|octave --out DIR`` · ``robomodel import`` ·
``robomodel export-urdf`` · ``robomodel export-mjcf`` · and, in
:mod:`robomodel.cli.identification`, ``regressor``,
``excite`` and ``identify``. The checks every verb shares are in :mod:`robomodel.cli.arguments`.

A user mistake (bad file, bad vector, unknown robot: a :class:`robomodel.Error`) prints one
line ``robomodel: error: ...`` to stderr and exits with status 2; it never shows a traceback.
Any other exception is a bug, reported by :func:`robomodel.cli.main` (status 3).
"""

from __future__ import annotations

import argparse
import math
import sys
import warnings
from collections.abc import Sequence

import numpy as np

from robomodel.cli import dynamics_derivatives as derivatives
from robomodel.cli.arguments import UsageError, forces_list, write_output
from robomodel.cli.arguments import out_folder as _out_folder
from robomodel.cli.arguments import positive as _positive
from robomodel.cli.arguments import robot_from_args as _robot
from robomodel.cli.arguments import vector as _vector
from robomodel.cli.failures import describe, error_lines
from robomodel.cli.file_verbs import (
    export_command,
    export_mjcf_command,
    export_urdf_command,
    import_command,
)
from robomodel.cli.identification import excite_command, identify_command, regressor_command
from robomodel.cli.parser import build_parser, normalise
from robomodel.cli.sweep import sizing_command, sweep_command
from robomodel.cli.view import view_command
from robomodel.core.errors import Error
from robomodel.core.formatting import to_json
from robomodel.core.precision import finite_or_refused, floating_point_refused
from robomodel.description.robot_file import (
    RobotFileWarning,
    catalog_names,
    catalog_path,
    load_robot,
)

__all__ = ["COMMANDS", "run_command"]


MAX_SAMPLES = 1_000_000
"""Most output samples (and the largest --every) a command takes: a million states of a
7-joint arm are ~0.5 GB of history; more is a mistake, not a study."""


MIN_DURATION = 1e-6
"""Shortest motion `reach` plans, s: the accelerations of a rest-to-rest motion grow as 1/T²."""

ENERGY_WARNING = 1e-3
"""A relative energy residual above this is said on the terminal: the integration is off."""


def _movable(robot) -> None:
    """Refuse, in one line, a robot whose mass matrix is singular by construction."""
    from robomodel.description.validation import idle_joints

    idle = idle_joints(robot)
    if idle:
        k = idle[0]
        raise UsageError(
            f"{robot.source}: joint {robot.joints[k - 1].name} moves no mass, inertia or rotor "
            f"(links {k}..{robot.dof} are empty), so M(q) is singular and the motion undefined; "
            f"give link {k} a mass or an inertia"
        )


def _cmd_catalog(args: argparse.Namespace) -> None:
    for name in catalog_names():
        robot = load_robot(name)
        print(f"{name:<10} {robot.dof} joints  {robot.description}  ({catalog_path(name).name})")


def _cmd_cache(args: argparse.Namespace) -> None:
    from robomodel.compiled import kernel_cache as build

    folder = build.cache_dir()
    if args.clear:
        from robomodel.paper.derivations import clear_derivations

        count = build.clear_cache() if folder.exists() else 0
        kept = clear_derivations()
        print(f"removed {count} compiled models and {kept} kept symbolic models from {folder}")
        return
    entries = build.cache_entries() if folder.exists() else []
    print(f"{folder}: {len(entries)} compiled models")
    for e in entries:
        what = e["label"]
        print(
            f"  {e['module']}  {what:<20} {e['bytes'] / 1024:8.0f} KiB  "
            f"built in {e.get('seconds', 0.0):.1f} s"
        )


def _cmd_derive(args: argparse.Namespace) -> None:
    from robomodel.symbolic.lagrange import SymbolicModel
    from robomodel.symbolic.printing import render

    robot = _robot(args)
    forces = _vector(args.forces, robot.dof, "forces")
    model = SymbolicModel(robot)
    write_output(
        render(model, args.format, forces=None if forces is None else list(forces)), args.out
    )


def _cmd_fk(args: argparse.Namespace) -> None:
    robot = _robot(args)
    q = _vector(args.q, robot.dof, "q")
    from robomodel.compiled.frames import LinkFrames, frame_placements

    # Kinematics alone, in numpy: nothing is derived or compiled (the dynamics kernels are
    # built by the verbs that need them).
    model = LinkFrames(robot)
    frames = model.frames(q).tolist()
    tool = model.tool(q).tolist()
    named = {k: v.tolist() for k, v in frame_placements(model, q).items()}
    finite_or_refused({"a link frame": frames, "the tool": tool} | named, "fk")
    if args.json:
        result = {"robot": robot.name, "q": q, "frames": frames, "tool": tool}
        result |= {"tool_frame": named.pop("tool"), "named_frames": named}
        print(to_json(result, indent=None), end="")
        return

    def show(title: str, a) -> None:
        print(title)
        for row in a:
            print("    [" + ", ".join(f"{v: .6f}" for v in row) + "]")

    for i, a in enumerate(frames, start=1):
        show(f"A_0{i} ({robot.links[i - 1].name}) =", a)
    tool_frame = named.pop("tool")
    if robot.tool_transform:
        show("tool frame =", tool_frame)
    for name, a in named.items():
        show(f"frame {name} =", a)
    print("tool (m) = [" + ", ".join(f"{v:.6f}" for v in tool) + "]")


def _cmd_dynamics(args: argparse.Namespace) -> None:
    robot = _robot(args)
    n = robot.dof
    q = _vector(args.q, n, "q")
    qd = _vector(args.qd, n, "qd")
    if qd is None:
        qd = np.zeros(n)
    tau = _vector(args.tau, n, "tau")
    qdd = _vector(args.qdd, n, "qdd")
    if tau is not None:
        _movable(robot)
    model = _compiled(robot)  # cached: derives nothing; a build speaks on stderr only
    m = model.mass_matrix(q)
    # F on its own line: comparing h or tau with Pinocchio's rnea (rigid bodies only) shows
    # the friction as the difference; --friction off leaves it out of h, tau and qdd
    f = model.friction(qd) if robot.has_friction else np.zeros(n)
    on = args.friction == "on"
    removed = 0.0 if on else f  # what --friction off takes out of h and tau (adds to tau)
    result: dict[str, object] = {
        "robot": robot.name,
        "q": q.tolist(),
        "qd": qd.tolist(),
        "M": m.tolist(),
        "C": model.coriolis_matrix(q, qd).tolist(),
        "g": model.gravity(q).tolist(),
    }
    if on and robot.has_friction:
        result["F"] = f.tolist()
    result["h"] = (model.bias(q, qd) - removed).tolist()
    if args.qd is not None:  # the tool's acceleration at qdd = 0 (operational-space control)
        result["jacobian_dot_qd"] = model.jacobian_dot_qd(q, qd).tolist()
    finite_or_refused(result, "dynamics")  # M before its Cholesky factor, and each one after
    if tau is not None:
        if not _positive_definite(m):  # no accelerations at q: say so, not as a bug
            raise UsageError("--tau: no accelerations at this q: M(q) is not positive definite")
        # without friction: M q̈ + h − F = τ, i.e. the model's q̈ under τ + F
        result["qdd"] = model.forward_dynamics(q, qd, tau + removed).tolist()
    if qdd is not None:
        result["tau"] = (model.inverse_dynamics(q, qd, qdd) - removed).tolist()
    if args.derivatives:  # their own build, only when asked
        result.update(derivatives.at(robot, model, q, qd, qdd, tau, removed, friction=on))
    finite_or_refused(result, "dynamics")
    if args.json:
        print(to_json(result, indent=None), end="")
        return
    _print_dynamics(robot, result)


def _print_dynamics(robot, result: dict) -> None:
    """The text of ``dynamics``: matrices as aligned rows, vectors on a line, SI units."""
    units = f"{' | '.join(sorted({j.force_unit for j in robot.joints}))}"
    titles = {
        "M": "M(q), mass matrix (kg·m² | kg)",
        "C": "C(q, qd), Coriolis and centrifugal (N·m·s | N·s)",
        "g": f"g(q), gravity ({units})",
        "F": f"F(qd), friction ({units})",
        "h": f"h = C qd + g{' + F' if 'F' in result else ''} ({units})",
        "jacobian_dot_qd": "Jdot qd, the tool point's (m/s²) and last link's angular "
        "(rad/s²) acceleration at qdd = 0, in O0",
        "qdd": "qdd (rad/s² | m/s²)",
        "tau": f"tau ({units})",
        **derivatives.titles(robot),
    }
    print(f"{result['robot']}: q = {_row(result['q'])}, qd = {_row(result['qd'])}")
    for key in ("M", "C", "g", "F", "h", "jacobian_dot_qd", "qdd", "tau", *derivatives.KEYS):
        if key not in result:
            continue
        value = np.asarray(result[key], dtype=float)
        if value.ndim == 1:
            print(f"{key} = {_row(value)}    # {titles[key]}")
            continue
        print(f"{key} =    # {titles[key]}")
        texts = [[f"{float(v) + 0.0: .6g}" for v in row] for row in value]  # -0.0 prints 0
        width = max(len(t) for row in texts for t in row)
        for row in texts:
            print("    [" + ", ".join(t.rjust(width) for t in row) + "]")


def _row(values) -> str:
    return "[" + ", ".join(f"{float(v) + 0.0:.6g}" for v in values) + "]"  # -0.0 prints 0


def _positive_definite(m: np.ndarray) -> bool:
    try:
        np.linalg.cholesky(m)
    except np.linalg.LinAlgError:
        return False
    return True


def _simulation_options(args: argparse.Namespace, robot) -> dict:
    for name in ("t_end", "rtol", "atol", "dt"):
        _positive(getattr(args, name, None), name.replace("_", "-"))
    if args.samples is not None and not 2 <= args.samples <= MAX_SAMPLES:
        raise UsageError(
            f"--samples: need 2 to {MAX_SAMPLES:,} output samples, got {args.samples:,}"
        )
    every = getattr(args, "every", 1)
    if not 1 <= every <= MAX_SAMPLES:
        raise UsageError(f"--every: need 1 to {MAX_SAMPLES:,} steps, got {every:,}")
    return {
        "q0": _vector(args.q0, robot.dof, "q0"),
        "qd0": _vector(args.qd0, robot.dof, "qd0"),
        "rtol": args.rtol,
        "atol": args.atol,
    }


def _cmd_simulate(args: argparse.Namespace) -> int:
    from robomodel.reports.figures import figure_formats
    from robomodel.reports.simulate import write_simulation
    from robomodel.studies.simulation import simulate

    robot = _robot(args)
    _movable(robot)
    forces = forces_list(args.forces, robot)
    options = _simulation_options(args, robot)
    out = _out_folder(args.out) if args.out else None
    traj = simulate(
        _compiled(robot),
        forces,
        (args.t0, args.t_end),
        samples=args.samples,
        dt=args.dt,
        method=args.method,
        every=args.every,
        limits=not args.no_limits,
        saturate=args.saturate,
        progress=None if args.progress is None else args.progress,
        **options,
    )
    residual = traj.relative_energy_residual
    if traj.completed and np.isfinite(residual) and residual > ENERGY_WARNING:
        step = f"the step --dt {args.dt:g} s is too coarse" if args.dt else "check the tolerances"
        print(
            f"robomodel: warning: the energy balance is off by {residual:.1e} (relative): "
            f"{step} for this motion; the numbers are not to be trusted",
            file=sys.stderr,
        )
    if out is None:
        print(to_json(traj.summary()), end="")
    else:
        formats = figure_formats(plots=not args.no_plots, svg=args.svg)
        files = write_simulation(traj, out, formats=formats)
        if traj.completed:
            print(f"robomodel: {traj.message}", file=sys.stderr)
        print(f"wrote {len(files)} files to {out}", file=sys.stderr)
    if not traj.completed:
        print(f"robomodel: stopped early: {traj.message}", file=sys.stderr)
        return 1
    return 0


def _cmd_run(args: argparse.Namespace) -> int:
    from robomodel.paper import printed as paper
    from robomodel.paper.study import DEFAULT_T_END, run_study
    from robomodel.reports.figures import figure_formats

    args.robot = args.robot or "mp5"
    robot = _robot(args)
    _movable(robot)
    forces = forces_list(args.forces, robot)
    if forces is None:
        if robot.name != "mp5" or robot.dof != 5:
            raise UsageError("--forces: give the generalized forces for this robot")
        forces = list(paper.PAPER_FORCES)
    options = _simulation_options(args, robot)
    model = _compiled(robot)  # a user mistake (symbolic parameters) is reported before any work
    t_end = args.t_end if args.t_end is not None else DEFAULT_T_END
    out = args.out
    if out is None:
        is_paper = paper.is_paper_case(model, forces, options["q0"], options["qd0"])
        out = f"results/{robot.name}-paper" if is_paper else f"results/{robot.name}-study"
    _out_folder(out)
    result = run_study(
        robot,
        forces,
        t_end,
        out,
        samples=args.samples or 2001,
        progress=args.progress,
        formats=figure_formats(plots=not args.no_plots, svg=args.svg),
        **options,
    )
    print(f"{result.folder / 'report.html'}")
    if not result.trajectory.completed:
        print(f"robomodel: stopped early: {result.trajectory.message}", file=sys.stderr)
        return 1
    return 0


def _cmd_reach(args: argparse.Namespace) -> int:
    from robomodel.reports.figures import figure_formats
    from robomodel.reports.reach_report import run_reach
    from robomodel.studies.planning_errors import PlanningError

    robot = _robot(args)
    _movable(robot)
    target = _vector(args.to, 3, "to")
    q_start = _vector(args.from_, robot.dof, "from")
    profile = args.profile or ("time-optimal" if args.fastest else "quintic")
    if profile == "time-optimal" and args.duration is not None:
        raise UsageError("--duration: the time-optimal profile is the shortest; leave it out")
    duration = 2.0 if args.duration is None else args.duration
    _positive(duration, "duration")
    if duration < MIN_DURATION:
        raise UsageError(
            f"--duration: at least {MIN_DURATION:g} s (the forces of a faster motion overflow), "
            f"got {duration:g} s"
        )
    _positive(args.omega, "omega")
    if not (math.isfinite(args.mismatch) and args.mismatch > -100):
        raise UsageError(f"--mismatch: must be a percentage above -100, got {args.mismatch}")
    orientation = _orientation(args.orientation)
    _out_folder(args.out)
    _compiled(robot)
    try:
        result = run_reach(
            robot,
            target,
            args.out,
            q_start=q_start,
            duration=duration,
            fastest=args.fastest,
            profile=profile,
            path=args.path,
            controller=args.control,
            natural_frequency=args.omega,
            mismatch=args.mismatch,
            method=args.method,
            orientation=orientation,
            redundancy=args.redundancy,
            formats=figure_formats(plots=not args.no_plots, svg=args.svg),
            log=lambda m: print(m, file=sys.stderr),
        )
    except PlanningError as exc:  # a singular line, limits never met: say it is the plan
        raise UsageError(f"cannot plan this motion: {describe(exc, 'reach')}") from None
    return _say_reached(robot, result, args.out)


def _orientation(text: str | None):
    """``--orientation KIND=VALUES`` as a rotation matrix (None where not given)."""
    if text is None:
        return None
    from robomodel.studies.orientation import KINDS, rotation_matrix

    kind, sep, values = text.partition("=")
    if not sep:
        raise UsageError(
            f"--orientation: expected KIND=VALUES with KIND one of {', '.join(KINDS)}, "
            f"got {text[:40]!r}"
        )
    kind = kind.strip()
    if kind not in KINDS:
        return rotation_matrix(kind, [])  # refused, naming the kinds
    return rotation_matrix(kind, _vector(values, KINDS[kind], f"orientation {kind}="))


def _say_reached(robot, result, out: str) -> int:
    """Say in a line or two what ``reach`` did; the exit status (1: the point is unreachable)."""
    s = result.summary
    if not result.ik.reached:
        message = result.ik.message
        prefix = "" if message.startswith("unreachable") else "unreachable: "
        print(f"robomodel: {prefix}{message}", file=sys.stderr)
        return 1
    limited = any(
        v is not None for link in robot.links for v in (link.limits.velocity, link.limits.force)
    )
    if not limited:
        limits = "the robot file gives no drive limits to check them against"
    else:
        limits = "within their limits" if s["within_limits"] else "NOT within their limits"
    pose = s.get("orientation_error")
    turned = "" if pose is None else f", orientation error {pose:.1e} rad"
    print(
        f"reached {s['reached']} m (error {s['error']:.1e} m{turned}) in {s['duration']:.6g} s; "
        f"drives: {limits}; wrote {len(result.files)} files to {out}",
        file=sys.stderr,
    )
    fastest = s.get("time_optimal")
    if fastest is not None and fastest["quintic_fastest_duration"] is not None:
        print(
            f"time-optimal along the {fastest['path']} path: {s['duration']:.4g} s, "
            f"{fastest['shorter_than_quintic_percent']:.0f} % shorter than the fastest quintic "
            f"({fastest['quintic_fastest_duration']:.4g} s)",
            file=sys.stderr,
        )
    loop = s.get("closed_loop")
    if loop is not None:
        worst = loop["tracking"]["max_overall"]
        units = sorted({j.unit for j in robot.joints})
        print(
            f"closed loop ({loop['controller']}): {loop['message']}; max tracking error "
            f"{worst:.3g} {' | '.join(units)}",
            file=sys.stderr,
        )
    return 0


def _cmd_analytic(args: argparse.Namespace) -> int:
    from robomodel.analytic.robot_analysis import analyse
    from robomodel.reports.analytic import write_analytic
    from robomodel.reports.figures import figure_formats

    robot = _robot(args)
    _movable(robot)
    n = robot.dof
    if args.order < 2:
        raise UsageError(f"--order: must be at least 2, got {args.order}")
    _positive(args.t_end, "t-end")
    forces = _vector(args.forces, n, "forces")
    kp = kd = None
    if args.controller == "pd":
        if args.kp is None:
            raise UsageError("--controller pd needs --kp (stiffness per joint, N·m/rad | N/m)")
        kp = _gains_arg(args.kp, n, "kp")
        kd = _gains_arg(args.kd, n, "kd") if args.kd is not None else np.zeros(n)
    elif args.kp is not None or args.kd is not None:
        raise UsageError("--kp/--kd need --controller pd")
    elif args.reference is not None or args.no_gravity_compensation:
        raise UsageError("--reference/--no-gravity-compensation need --controller pd")
    out = _out_folder(args.out or f"results/{robot.name}-analytic")
    compiled = _compiled(robot)
    log = lambda m: print(m, file=sys.stderr)  # noqa: E731
    analysis = analyse(
        robot,
        forces=forces,
        kp=kp,
        kd=kd,
        reference=_vector(args.reference, n, "reference"),
        gravity_compensation=not args.no_gravity_compensation,
        q0=_vector(args.q0, n, "q0"),
        qd0=_vector(args.qd0, n, "qd0"),
        order=args.order,
        about=_vector(args.about, n, "about"),
        t_end=args.t_end,
        compiled=compiled,
        log=log,
    )
    formats = figure_formats(plots=not args.no_plots, svg=args.svg)
    files = write_analytic(analysis, out, log=log, formats=formats)
    for g in analysis.groups:
        verdict = "the method applies" if g.applicable else f"not applicable: {g.reason}"
        freqs = ""
        if g.solution is not None and g.solution.frequencies:
            freqs = " (frequencies " + ", ".join(f"{w:.6g}" for w in g.solution.frequencies)
            freqs += " rad/s)"
        print(f"{', '.join(g.names)}: {verdict}{freqs}", file=sys.stderr)
    print(f"wrote {len(files)} files to {out}", file=sys.stderr)
    return 0 if analysis.applicable else 1


def _gains_arg(text: str, n: int, name: str) -> np.ndarray:
    values = _vector(text, len(text.split(",")), name)
    if values.size == 1:
        values = np.full(n, values[0])
    elif values.size != n:
        raise UsageError(f"--{name}: expected 1 or {n} comma-separated values, got {values.size}")
    if np.any(values < 0):
        raise UsageError(f"--{name}: gains must not be negative")
    return values


def _compiled(robot, progress: bool | None = None):
    """The compiled, cached model, the same entry for every verb (the form the library
    chooses); a build says what it does on stderr (every stage on a terminal, else a line
    when it starts and one when it ends), so ``--json`` on stdout stays clean."""
    from robomodel.compiled.model import compile_model

    return compile_model(robot, progress=progress)


def run_command(argv: Sequence[str] | None = None) -> int:
    """Parse ``argv`` and run the verb; returns the exit status (0 ok, 1 stopped early, 2 a
    user's mistake: a :class:`robomodel.Error`, or a file the system refused).

    Any other exception propagates: :func:`robomodel.cli.main` reports it as a bug.

    A ``KeyboardInterrupt`` (Ctrl-C, or SIGTERM as :func:`robomodel.cli.main` maps it)
    propagates, after the verb has kept what it did.
    """
    argv = list(sys.argv[1:] if argv is None else argv)
    verb = next((a for a in argv if not a.startswith("-")), "")  # the options of it alone
    args = build_parser(only=verb).parse_args(normalise(argv))
    command = COMMANDS[args.command]
    with warnings.catch_warnings():
        warnings.simplefilter("always", RobotFileWarning)
        warnings.showwarning = _show_warning
        try:
            with floating_point_refused(args.command):  # numpy's inf or NaN: one line
                status = command(args)
        except Error as exc:  # a mistake of the user's; anything else is a bug (main)
            for line in error_lines(exc, args.command):
                print(line, file=sys.stderr)
            return 2
        except BrokenPipeError:
            return 0
        except OSError as exc:
            if exc.filename is None or exc.strerror is None:
                raise  # no file the system refused: a bug (main)
            # the system refused a file (no permission, disk full): no defect of robomodel
            print(f"robomodel: error: {exc.filename}: {exc.strerror}", file=sys.stderr)
            return 2
    return status or 0


COMMANDS = {
    "catalog": _cmd_catalog,
    "cache": _cmd_cache,
    "import": import_command,
    "export-urdf": export_urdf_command,
    "export-mjcf": export_mjcf_command,
    "export": export_command,
    "derive": _cmd_derive,
    "fk": _cmd_fk,
    "view": view_command,
    "dynamics": _cmd_dynamics,
    "regressor": regressor_command,
    "excite": excite_command,
    "identify": identify_command,
    "sweep": sweep_command,
    "sizing": sizing_command,
    "simulate": _cmd_simulate,
    "run": _cmd_run,
    "reach": _cmd_reach,
    "analytic": _cmd_analytic,
}


def _show_warning(message, category, filename, lineno, file=None, line=None) -> None:
    """A warning is one line on stderr, as an error is: no file names of robomodel's code."""
    text = " ".join(str(message).split())
    print(f"robomodel: warning: {text}", file=sys.stderr)
