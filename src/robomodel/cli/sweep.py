"""The parameter-study verbs: ``sweep`` and its preset ``sizing`` (argument checks and
messages; the work is :func:`robomodel.reports.sweep_report.write_sweep`)."""

from __future__ import annotations

import argparse
import sys

from robomodel.cli.arguments import UsageError, forces_list, out_folder, robot_from_args, vector

__all__ = ["sizing_command", "sweep_command"]


def _tuple(values) -> tuple[float, ...] | None:
    return None if values is None else tuple(float(v) for v in values)


def _run(args: argparse.Namespace, spec_of, *, extra=None) -> int:
    """Build the spec (``spec_of(robot)``), run it, say in one line what was written."""
    from robomodel.cli.arguments import settings
    from robomodel.reports.figures import figure_formats
    from robomodel.reports.sweep_report import write_sweep

    swept = {text.partition("=")[0].strip() for text in getattr(args, "param", [])}
    if args.command == "sizing":
        swept.add("payload")
    both = sorted(swept & set(settings(args)[1]))
    if both:
        raise UsageError(f"--set {both[0]}: the parameter is also swept (--param); give one")
    robot = robot_from_args(args)
    if robot.symbolic_parameters:
        names = ", ".join(map(str, robot.symbolic_parameters))
        raise UsageError(f"{args.command}: give values to {names} (--set)")
    if args.workers is not None and args.workers < 1:
        raise UsageError(f"--workers: must be at least 1, got {args.workers}")
    out = out_folder(args.out)
    spec = spec_of(robot)
    progress = args.progress

    def log(message: str) -> None:
        if progress is not False:
            print(f"robomodel: {message}", file=sys.stderr, flush=True)

    outcome = write_sweep(
        spec,
        out,
        scheduler=args.scheduler,
        workers=args.workers,
        progress=progress,
        log=log,
        report_extra=extra,
        formats=figure_formats(plots=not args.no_plots, svg=args.svg),
    )
    from robomodel.reports.sweep_report import limit_warnings
    from robomodel.studies.sweep import OK

    counts = ", ".join(f"{v:,} {k}" for k, v in sorted(outcome.statuses.items()))
    kept = f" ({outcome.kept:,} kept from before)" if outcome.kept else ""
    noun = "point" if outcome.points == 1 else "points"
    if outcome.computed:
        rate = outcome.computed / outcome.seconds if outcome.seconds > 0 else 0.0
        work = f"{outcome.computed:,} computed in {outcome.seconds:.2f} s ({rate:,.0f} points/s)"
    else:
        work = "0 computed"
    print(f"{outcome.points:,} {noun}{kept}: {counts}; {work}; wrote {outcome.path}")
    for warning in limit_warnings(outcome.summary):
        print(f"robomodel: warning: {warning}", file=sys.stderr)
    if not any(k in OK for k in outcome.statuses):
        print(
            "robomodel: no point finished: each point's reason is in results.csv (message)",
            file=sys.stderr,
        )
        return 1
    return 0


def _ranges(texts):
    from robomodel.studies.sweep import ParameterRange

    return tuple(ParameterRange.parse(t) for t in texts)


def sweep_command(args: argparse.Namespace) -> int:
    from robomodel.studies.sweep import SweepSpec

    def spec_of(robot):
        n = robot.dof
        targets = tuple(tuple(vector(t, 3, "reach").tolist()) for t in args.reach or [])
        forces = forces_list(args.forces, robot)
        metrics = None
        if args.metrics:
            metrics = tuple(m.strip() for m in args.metrics.split(",") if m.strip())
        return SweepSpec(
            robot,
            _ranges(args.param),
            sample=args.sample,
            points=args.points,
            seed=args.seed,
            forces=tuple(forces) if forces is not None else None,
            targets=targets,
            workspace_targets=args.target_count if args.targets == "workspace" else 0,
            t_end=args.t_end,
            samples=args.samples,
            q0=_tuple(vector(args.q0, n, "q0")),
            qd0=_tuple(vector(args.qd0, n, "qd0")),
            metrics=metrics,
            rtol=args.rtol,
            atol=args.atol,
            payload_at=_tuple(vector(args.payload_at, 3, "payload-at")),
        )

    if args.qd0 is not None and args.forces is None:
        raise UsageError("--qd0: a planned motion starts at rest (only with --forces)")
    if args.targets == "workspace" and args.target_count < 1:
        raise UsageError(f"--target-count: need at least 1 target, got {args.target_count}")
    return _run(args, spec_of)


def sizing_command(args: argparse.Namespace) -> int:
    from robomodel.reports.sweep_report import sizing_section
    from robomodel.studies.sweep import ParameterRange, SweepSpec

    if args.target_count < 1:
        raise UsageError(f"--target-count: need at least 1 target, got {args.target_count}")
    if args.cycle is not None and args.motion != "fastest":
        raise UsageError("--cycle: goes with --motion fastest")

    def spec_of(robot):
        limited = any(link.limits.force is not None for link in robot.links)
        if args.motion == "fastest" and args.cycle is None and not limited:
            raise UsageError(
                "--motion fastest: the robot file gives no force limits, so no drives to be "
                "fastest with; give --cycle T for the drives a T-second move needs"
            )
        payload = ParameterRange.parse(f"payload={args.payload}")
        if payload.lo < 0:
            raise UsageError(f"--payload: must not be negative, got {payload.lo:g} kg")
        return SweepSpec(
            robot,
            (payload, *_ranges(args.param)),
            seed=args.seed,
            workspace_targets=args.target_count,
            t_end=args.cycle if args.cycle is not None else args.duration,
            samples=args.samples,
            q0=_tuple(vector(args.q0, robot.dof, "q0")),
            payload_at=_tuple(vector(args.payload_at, 3, "payload-at")),
            motion=args.motion,
            cycle=args.cycle,
        )

    return _run(args, spec_of, extra=sizing_section)
