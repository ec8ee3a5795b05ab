"""The identification verbs: ``regressor``, ``excite`` and ``identify`` (argument checks and
messages; the work is library calls)."""

from __future__ import annotations

import argparse
import sys

import numpy as np

from robomodel.cli.arguments import UsageError, out_folder, positive, robot_from_args, vector
from robomodel.core.formatting import to_json
from robomodel.core.precision import finite_or_refused

__all__ = ["excite_command", "identify_command", "regressor_command"]


def regressor_command(args: argparse.Namespace) -> None:
    from robomodel.numeric.base_parameters import base_parameters
    from robomodel.numeric.regressor_numeric import Regressor

    robot = robot_from_args(args)
    if robot.symbolic_parameters:
        names = ", ".join(map(str, robot.symbolic_parameters))
        raise UsageError(f"regressor: give values to {names} (--set)")
    n = robot.dof
    q = vector(args.q, n, "q")
    qd = vector(args.qd, n, "qd")
    qdd = vector(args.qdd, n, "qdd")
    qd = np.zeros(n) if qd is None else qd
    qdd = np.zeros(n) if qdd is None else qdd
    regressor = Regressor(robot)
    y = regressor(q, qd, qdd)
    base = base_parameters(regressor)
    result = {
        "robot": robot.name,
        "q": q.tolist(),
        "qd": qd.tolist(),
        "qdd": qdd.tolist(),
        "Y": y.tolist(),
        "parameters": list(regressor.names),
        "units": list(regressor.units),
        "values": regressor.values.tolist(),
        "tau": (y @ regressor.values).tolist(),
        "base": {
            "count": base.count,
            "names": list(base.names),
            "expressions": list(base.expressions),
            "values": base.values(regressor.values).tolist(),
        },
    }
    finite_or_refused(result | {"base values": result["base"]["values"]}, "regressor")
    if args.json:
        print(to_json(result, indent=None), end="")
        return
    print(
        f"{robot.name}: {regressor.p} parameters, {base.count} base parameters; "
        f"tau = Y pi = {result['tau']} (N·m | N)"
    )
    scale = max(float(np.max(np.abs(result["base"]["values"]), initial=0.0)), 1e-300)
    for name, expression, value in zip(
        base.names, base.expressions, result["base"]["values"], strict=True
    ):
        shown = 0.0 if abs(value) <= 1e-12 * scale else value  # rounding, not a value
        print(f"  {name:>6} = {expression} = {shown:.6g}")


def _bound(text: str | None, n: int, name: str):
    """One number for every joint, or one per joint."""
    if text is None:
        return None
    parts = [p for p in text.split(",") if p.strip()]
    values = vector(text, len(parts), name.replace("_", "-"))
    if len(values) not in (1, n):
        raise UsageError(f"--{name}: one number or {n} (one per joint), got {len(values)}")
    for v in values:
        positive(float(v), name)
    return float(values[0]) if len(values) == 1 else np.asarray(values, dtype=float)


def excite_command(args: argparse.Namespace) -> int:
    from robomodel.reports.excitation_report import run_excitation

    robot = robot_from_args(args)
    if robot.symbolic_parameters:
        names = ", ".join(map(str, robot.symbolic_parameters))
        raise UsageError(f"excite: give values to {names} (--set)")
    positive(args.rate, "rate")
    if args.seed < 0:  # --duration, --harmonics, ... : the library states their ranges
        raise UsageError(f"--seed: a whole number of at least 0, got {args.seed}")
    if args.max_iterations < 0:
        raise UsageError(f"--max-iterations: 0 or more, got {args.max_iterations}")
    options = {
        "harmonics": args.harmonics,
        "periods": args.periods,
        "samples": args.samples,
        "velocity": _bound(args.velocity, robot.dof, "velocity"),
        "acceleration": _bound(args.acceleration, robot.dof, "acceleration"),
        "q_start": vector(args.q_start, robot.dof, "q-start"),
        "rest": not args.no_rest,
        "seed": args.seed,
        "starts": args.starts,
        "max_iterations": args.max_iterations,
    }
    # the stopping rule's options, where the parser has them (--tolerance, --window)
    for name in ("tolerance", "window"):
        if getattr(args, name, None) is not None:
            options[name] = getattr(args, name)
    out = out_folder(args.out)
    from robomodel.reports.figures import figure_formats

    formats = figure_formats(plots=not args.no_plots, svg=args.svg)

    def log(message: str) -> None:
        print(f"robomodel: {message}", file=sys.stderr)

    result = run_excitation(
        robot, args.duration, out, formats=formats, rate=args.rate, log=log, **options
    )
    flags = {k: f"--{k}" for k in ("harmonics", "duration", "velocity", "acceleration")}
    if not result.condition < result.initial_condition:
        print(
            f"robomodel: the optimiser did not lower the condition number "
            f"({result.initial_condition:.4g} -> {result.condition:.4g}): a longer --duration "
            f"or more --harmonics may help; wrote {out} all the same",
            file=sys.stderr,
        )
        print(f"robomodel: {result.verdict(flags)}", file=sys.stderr)
        return 1
    print(
        f"robomodel: condition number {result.initial_condition:.4g} -> {result.condition:.4g} "
        f"({result.status}: {result.message}); wrote {out}",
        file=sys.stderr,
    )
    print(f"robomodel: {result.verdict(flags)}", file=sys.stderr)
    return 1 if result.status == "interrupted" else 0


def identify_command(args: argparse.Namespace) -> None:
    from robomodel.reports.identification_report import write_identification
    from robomodel.studies.identification.estimation import identify
    from robomodel.studies.identification.measurements import read_measurements

    robot = robot_from_args(args)
    if robot.symbolic_parameters:
        names = ", ".join(map(str, robot.symbolic_parameters))
        raise UsageError(f"identify: give values to {names} (--set)")
    if args.cutoff is not None:
        positive(args.cutoff, "cutoff")
    if args.decimate is not None and args.decimate < 1:
        raise UsageError(f"--decimate: a whole number of at least 1, got {args.decimate}")
    out = out_folder(args.out)
    data = read_measurements(args.data, dof=robot.dof)
    print(
        f"robomodel: {data.size} samples of {robot.dof} joints from {args.data}; "
        "estimating the base parameters",
        file=sys.stderr,
    )
    options = {
        key: getattr(args, key)
        for key in ("method", "consistent", "friction", "cutoff", "decimate")
    }
    result = identify(robot, data, **options)
    if result.fit is not None:
        print(f"robomodel: {result.fit.summary()}", file=sys.stderr)
    from robomodel.reports.figures import figure_formats

    files = write_identification(
        result, out, figures=not args.no_plots, formats=figure_formats(svg=args.svg)
    )
    print(f"wrote {len(files)} files to {out}", file=sys.stderr)
