"""The parameter-study verbs: ``sweep`` and its preset ``sizing`` (argument checks and
messages; the work is :func:`robomodel.reports.sweep.write_sweep`)."""

from __future__ import annotations

import argparse
import sys

from robomodel.cli.arguments import UsageError, forces_list, out_folder, robot_from_args, vector

__all__ = ["sizing_command", "sweep_command"]


def _tuple(values) -> tuple[float, ...] | None:
    return None if values is None else tuple(float(v) for v in values)


def _run(args: argparse.Namespace, spec_of, *, extra=None) -> int:
    """Build the spec (``spec_of(robot)``), run it, say in one line what was written."""
    from robomodel.reports.sweep import write_sweep
    from robomodel.studies.sweep import SweepError

    robot = robot_from_args(args)
    if robot.symbolic_parameters:
        names = ", ".join(map(str, robot.symbolic_parameters))
        raise UsageError(f"{args.command}: give values to {names} (--set)")
    if args.workers is not None and args.workers < 1:
        raise UsageError(f"--workers: must be at least 1, got {args.workers}")
    out = out_folder(args.out)
    try:
        spec = spec_of(robot)
        progress = args.progress

        def log(message: str) -> None:
            if progress is not False:
                print(f"robomodel: {message}", file=sys.stderr, flush=True)

        outcome = write_sweep(
            spec, out, scheduler=args.scheduler, workers=args.workers, progress=progress,
            log=log, report_extra=extra,
        )  # fmt: skip
    except SweepError as exc:
        raise UsageError(str(exc)) from None
    except ValueError as exc:  # the model cannot take the parameters as inputs
        raise UsageError(f"{args.command}: {exc}") from None
    counts = ", ".join(f"{v:,} {k}" for k, v in sorted(outcome.statuses.items()))
    rate = outcome.summary["timing"]["points_per_second"]
    kept = f" ({outcome.kept:,} kept from before)" if outcome.kept else ""
    print(f"{outcome.points:,} points{kept}: {counts}; {outcome.computed:,} computed in "
          f"{outcome.seconds:.2f} s ({rate:,.0f} points/s); wrote {outcome.path}")  # fmt: skip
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
        )

    if args.qd0 is not None and args.forces is None:
        raise UsageError("--qd0: a planned motion starts at rest (only with --forces)")
    return _run(args, spec_of)


def sizing_command(args: argparse.Namespace) -> int:
    from robomodel.reports.sweep import sizing_section
    from robomodel.studies.sweep import ParameterRange, SweepSpec

    if args.target_count < 1:
        raise UsageError(f"--target-count: need at least 1 target, got {args.target_count}")

    def spec_of(robot):
        payload = ParameterRange.parse(f"payload={args.payload}")
        if payload.lo < 0:
            raise UsageError(f"--payload: must not be negative, got {payload.lo:g} kg")
        return SweepSpec(
            robot,
            (payload, *_ranges(args.param)),
            seed=args.seed,
            workspace_targets=args.target_count,
            t_end=args.duration,
            samples=args.samples,
            q0=_tuple(vector(args.q0, robot.dof, "q0")),
        )

    return _run(args, spec_of, extra=sizing_section)
