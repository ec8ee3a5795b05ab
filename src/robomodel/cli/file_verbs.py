"""The verbs that write a robot or its model as files: ``import`` (URDF or MJCF to a robot
file), ``export-urdf``, ``export-mjcf`` and ``export`` (standalone code)."""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

from robomodel.cli.arguments import UsageError, robot_from_args, write_output

__all__ = ["export_command", "export_mjcf_command", "export_urdf_command", "import_command"]


def import_command(args: argparse.Namespace) -> None:
    from robomodel.description.mjcf import is_mjcf
    from robomodel.description.robot_file_writer import robot_file_text

    mjcf = is_mjcf(args.robot)
    if not mjcf and Path(args.robot).suffix.lower() != ".urdf":
        raise UsageError(f"import: expected a .urdf or MJCF .xml file, got {args.robot[:200]}")
    robot = robot_from_args(args)
    chain = f" --base {args.base}" if args.base else ""
    chain += f" --tip {args.tip}" if args.tip else ""
    merged = (
        "MJCF bodies without joints are merged into the moving body that carries them; "
        "armature,\ndamping and frictionloss are the joints' armature, viscous and coulomb "
        "friction (see [[frames]])."
        if mjcf
        else "Fixed URDF links are merged into the moving link that carries them (see [[frames]])."
    )
    header = (
        f"{robot.name}: imported from {Path(args.robot).name} by robomodel import{chain}\n"
        f"{robot.description}. Units SI: m, rad, kg, kg·m².\n{merged}"
    )
    if args.snap_angles is not None:
        from robomodel.description.snap import snapped_right_angles

        tol = args.snap_angles
        if not 0 < tol < math.pi / 4:
            raise UsageError(f"--snap-angles: TOL must lie in (0, π/4) rad, got {tol!r}")
        robot, changes = snapped_right_angles(robot, tol)
        header += f"\n--snap-angles {tol:g}: " + (
            f"{len(changes)} constant rotation{'s' * (len(changes) != 1)} within {tol:g} rad "
            "of a multiple of π/2\nwritten as that exact multiple (the largest change "
            f"{max(c.change for c in changes):.2g} rad):\n" + "\n".join(f"  {c}" for c in changes)
            if changes
            else f"no constant rotation within {tol:g} rad of a multiple of π/2 needed it."
        )
    write_output(robot_file_text(robot, header=header), args.out)


def export_urdf_command(args: argparse.Namespace) -> None:
    from robomodel.description.urdf_export import urdf_text

    robot = robot_from_args(args)
    if robot.symbolic_parameters:
        names = ", ".join(map(str, robot.symbolic_parameters))
        raise UsageError(f"export-urdf: URDF holds numbers; give values to {names} (--set)")
    write_output(urdf_text(robot), args.out)


def export_mjcf_command(args: argparse.Namespace) -> None:
    from robomodel.description.mjcf_export import mjcf_text

    robot = robot_from_args(args)
    if robot.symbolic_parameters:
        names = ", ".join(map(str, robot.symbolic_parameters))
        raise UsageError(f"export-mjcf: MJCF holds numbers; give values to {names} (--set)")
    write_output(mjcf_text(robot), args.out)


def export_command(args: argparse.Namespace) -> None:
    from robomodel.export import export_files, write_export
    from robomodel.export.interface import name_problem

    robot = robot_from_args(args)
    if robot.symbolic_parameters:
        names = ", ".join(map(str, robot.symbolic_parameters))
        raise UsageError(f"export: the code computes numbers; give values to {names} (--set)")
    if args.name is not None and name_problem(args.name) is not None:
        raise UsageError(f"--name: {args.name[:80]!r}: {name_problem(args.name)}")
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise UsageError(f"--out: {str(out)[:200]} exists and is not a folder")
    print(
        f"robomodel: deriving the model of {robot.name} ({robot.dof} joints) and choosing "
        "the shortest formulation of each function",
        file=sys.stderr,
    )
    files = export_files(robot, args.lang, name=args.name)
    write_export(files, out)
    count = "1 file" if len(files) == 1 else f"{len(files)} files"
    print(f"wrote {count} to {out}: {', '.join(files)}", file=sys.stderr)
