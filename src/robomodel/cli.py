"""Command line: a thin shell over the library; every command is one library call.

``robomodel catalog`` · ``robomodel derive ROBOT`` · ``robomodel fk ROBOT --q ...`` ·
``robomodel dynamics ROBOT --q ... --qd ... [--tau ... | --qdd ...]``

A user mistake (bad file, bad vector, unknown robot) prints one line ``robomodel: error: ...``
to stderr and exits with status 2; it never shows a traceback.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from robomodel.description import DescriptionError
from robomodel.expressions import ExpressionError
from robomodel.files import atomic_write_text
from robomodel.robotfile import RobotFileError, catalog_names, catalog_path, load_robot

__all__ = ["main"]


class UsageError(Exception):
    """A mistake in the command line; its message is shown as one line."""


def _vector(text: str | None, n: int, name: str) -> np.ndarray | None:
    if text is None:
        return None
    parts = [p.strip() for p in text.split(",")]
    try:
        values = [float(p) for p in parts]
    except ValueError:
        bad = next(p for p in parts if not _is_float(p))
        raise UsageError(f"--{name}: '{bad}' is not a number") from None
    if len(values) != n:
        raise UsageError(f"--{name}: expected {n} comma-separated values, got {len(values)}")
    if not all(math.isfinite(v) for v in values):
        raise UsageError(f"--{name}: values must be finite")
    return np.array(values)


def _is_float(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def _settings(args: argparse.Namespace) -> tuple[list[str], dict[str, float]]:
    symbolic = [s.strip() for s in (args.symbolic or "").split(",") if s.strip()]
    values: dict[str, float] = {}
    for item in args.set or []:
        for part in item.split(","):
            if not part.strip():
                continue
            if "=" not in part:
                raise UsageError(f"--set: expected name=value, got '{part}'")
            key, val = (x.strip() for x in part.split("=", 1))
            if not _is_float(val) or not math.isfinite(float(val)):
                raise UsageError(f"--set {key}: '{val}' is not a finite number")
            values[key] = float(val)
    return symbolic, values


def _robot(args: argparse.Namespace):
    symbolic, values = _settings(args)
    return load_robot(args.robot, symbolic=symbolic, values=values)


def _write(text: str, out: str | None) -> None:
    if out is None:
        sys.stdout.write(text)
        return
    path = Path(out)
    if path.parent and not path.parent.exists():
        raise UsageError(f"--out: folder {path.parent} does not exist")
    atomic_write_text(path, text)
    print(f"wrote {path}", file=sys.stderr)


def _cmd_catalog(args: argparse.Namespace) -> None:
    for name in catalog_names():
        robot = load_robot(name)
        print(f"{name:<10} {robot.dof} joints  {robot.description}  ({catalog_path(name).name})")


def _cmd_derive(args: argparse.Namespace) -> None:
    from robomodel.dynamics import SymbolicModel
    from robomodel.printing import render

    robot = _robot(args)
    forces = _vector(args.forces, robot.dof, "forces")
    model = SymbolicModel(robot)
    _write(render(model, args.format, forces=None if forces is None else list(forces)), args.out)


def _numeric(robot):
    from robomodel.dynamics import SymbolicModel
    from robomodel.numeric import NumericModel

    try:
        return NumericModel(SymbolicModel(robot))
    except ValueError as exc:
        raise UsageError(str(exc)) from None


def _cmd_fk(args: argparse.Namespace) -> None:
    robot = _robot(args)
    q = _vector(args.q, robot.dof, "q")
    num = _numeric(robot)
    frames = [a.tolist() for a in num.frames(q)]
    tool = num.tool(q).tolist()
    if args.json:
        print(json.dumps({"robot": robot.name, "q": q.tolist(), "frames": frames, "tool": tool}))
        return
    for i, a in enumerate(frames, start=1):
        print(f"A_0{i} =")
        for row in a:
            print("    [" + ", ".join(f"{v: .6f}" for v in row) + "]")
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
    num = _numeric(robot)
    m = num.mass_matrix(q)
    c = num.coriolis_matrix(q, qd)
    g = num.gravity(q)
    result: dict[str, object] = {
        "robot": robot.name,
        "q": q.tolist(),
        "qd": qd.tolist(),
        "M": m.tolist(),
        "C": c.tolist(),
        "g": g.tolist(),
        "h": (c @ qd + g).tolist(),
    }
    if tau is not None:
        result["qdd"] = num.forward_dynamics(q, qd, tau).tolist()
    if qdd is not None:
        result["tau"] = num.inverse_dynamics(q, qd, qdd).tolist()
    if args.json:
        print(json.dumps(result))
        return
    for key, value in result.items():
        print(f"{key} = {value}")


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="robomodel",
        description="Mathematical models of serial robots: readable equations, trusted numbers.",
    )
    sub = parser.add_subparsers(dest="command", required=True)

    sub.add_parser("catalog", help="list the built-in robots").set_defaults(func=_cmd_catalog)

    def robot_args(p: argparse.ArgumentParser) -> None:
        p.add_argument("robot", help="catalog name (e.g. mp5) or path to a robot file (TOML)")
        p.add_argument("--symbolic", help="parameters to keep symbolic, e.g. a2,m5 (or 'all')")
        p.add_argument("--set", action="append", help="set parameters, e.g. a2=0.25,m5=10")

    d = sub.add_parser("derive", help="derive and print the symbolic model")
    robot_args(d)
    d.add_argument("--format", choices=["text", "latex", "mathematica", "json"], default="text")
    d.add_argument("--forces", help="constant generalized forces for the closed forms, Q1,...,Qn")
    d.add_argument("--out", help="write to this file instead of the terminal")
    d.set_defaults(func=_cmd_derive)

    f = sub.add_parser("fk", help="forward kinematics at one configuration")
    robot_args(f)
    f.add_argument("--q", required=True, help="joint values q1,...,qn (rad | m)")
    f.add_argument("--json", action="store_true", help="print JSON")
    f.set_defaults(func=_cmd_fk)

    y = sub.add_parser("dynamics", help="M, C, g, h and forward/inverse dynamics at one state")
    robot_args(y)
    y.add_argument("--q", required=True, help="joint values (rad | m)")
    y.add_argument("--qd", help="joint velocities (rad/s | m/s); default zero")
    y.add_argument("--tau", help="generalized forces (N·m | N): gives qdd")
    y.add_argument("--qdd", help="joint accelerations: gives tau")
    y.add_argument("--json", action="store_true", help="print JSON")
    y.set_defaults(func=_cmd_dynamics)
    return parser


def _normalise(argv: Sequence[str]) -> list[str]:
    """Let vectors start with a minus sign: ``--q -0.1,0.2`` as well as ``--q=-0.1,0.2``."""
    vector_options = {"--q", "--qd", "--qdd", "--tau", "--forces"}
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


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit status (0 ok, 2 user error)."""
    parser = _parser()
    args = parser.parse_args(_normalise(sys.argv[1:] if argv is None else argv))
    try:
        args.func(args)
    except (UsageError, RobotFileError, DescriptionError, ExpressionError) as exc:
        print(f"robomodel: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("robomodel: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        return 0
    return 0


if __name__ == "__main__":
    sys.exit(main())
