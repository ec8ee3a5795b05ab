"""What every verb checks in its arguments: numbers, vectors, settings, the robot, the results
folder. Each mistake is a :class:`UsageError`, shown as one line by :func:`robomodel.cli.main`."""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np

from robomodel.core.errors import Error
from robomodel.core.files import atomic_write_text
from robomodel.description.robot_file import load_robot
from robomodel.description.validation import LARGEST

__all__ = [
    "UsageError",
    "forces_list",
    "split_forces",
    "is_float",
    "out_folder",
    "positive",
    "robot_from_args",
    "settings",
    "vector",
    "write_output",
]


class UsageError(Error):
    """A mistake in the command line; its message is shown as one line."""


def vector(text: str | None, n: int, name: str) -> np.ndarray | None:
    if text is None:
        return None
    parts = [p.strip() for p in text.split(",")]
    try:
        values = [float(p) for p in parts]
    except ValueError:
        bad = next(p for p in parts if not is_float(p))
        raise UsageError(f"--{name}: '{bad}' is not a number") from None
    if len(values) != n:
        raise UsageError(f"--{name}: expected {n} comma-separated values, got {len(values)}")
    if not all(math.isfinite(v) for v in values):
        raise UsageError(f"--{name}: values must be finite")
    big = max(values, key=abs, default=0.0)
    if abs(big) > LARGEST:  # the robot file's own rule: products of the model stay finite
        raise UsageError(
            f"--{name}: {big:g} is too large: products of the model overflow double "
            f"precision; at most {LARGEST:g}"
        )
    return np.array(values)


def is_float(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def settings(args: argparse.Namespace) -> tuple[list[str], dict[str, float]]:
    text = getattr(args, "symbolic", None) or ""  # only `derive` can keep parameters symbolic
    symbolic = [s.strip() for s in text.split(",") if s.strip()]
    values: dict[str, float] = {}
    for item in args.set or []:
        for part in item.split(","):
            if not part.strip():
                continue
            if "=" not in part:
                raise UsageError(f"--set: expected name=value, got '{part}'")
            key, val = (x.strip() for x in part.split("=", 1))
            if not is_float(val) or not math.isfinite(float(val)):
                raise UsageError(f"--set {key}: '{val}' is not a finite number")
            values[key] = float(val)
    return symbolic, values


def robot_from_args(args: argparse.Namespace):
    """The robot the verb names, with --set, --base and --tip applied."""
    symbolic, values = settings(args)
    chain = {"base": getattr(args, "base", None), "tip": getattr(args, "tip", None)}
    return load_robot(args.robot, symbolic=symbolic, values=values, **chain)


def out_folder(out: str | Path) -> Path:
    """``--out`` as a results folder, checked before any work is done."""
    from robomodel.reports.results_folder import MARKER

    path = Path(out)
    if path.exists() and not path.is_dir():
        raise UsageError(f"--out: {str(path)[:200]} exists and is not a folder")
    if path.resolve() == Path.cwd().resolve() or path.resolve() in Path.cwd().resolve().parents:
        raise UsageError(
            f"--out: {str(path)[:200]} is the current folder or above it; a results folder is "
            "replaced as a whole: name a folder for it"
        )
    if path.is_dir() and not (path / MARKER).exists() and any(path.iterdir()):
        raise UsageError(
            f"--out: {str(path)[:200]} holds files robomodel did not write; choose a new or an "
            "empty folder (a results folder is replaced as a whole)"
        )
    return path


def positive(value: float | None, name: str) -> None:
    if value is not None and not (math.isfinite(value) and value > 0):
        raise UsageError(f"--{name}: must be a positive number, got {value}")


def split_forces(text: str) -> list[str]:
    """Split ``"6000*sin(t), 0, atan2(q1, 1)"`` at the commas outside brackets."""
    parts, depth, current = [], 0, []
    for ch in text:
        if ch in "([":
            depth += 1
        elif ch in ")]":
            depth -= 1
        if ch == "," and depth == 0:
            parts.append("".join(current).strip())
            current = []
        else:
            current.append(ch)
    parts.append("".join(current).strip())
    return parts


def forces_list(text: str | None, robot) -> list[str] | None:
    """``--forces`` as one text per joint (None where not given)."""
    if text is None:
        return None
    parts = split_forces(text)
    if len(parts) != robot.dof:
        raise UsageError(f"--forces: expected {robot.dof} comma-separated values, got {len(parts)}")
    return parts


def write_output(text: str, out: str | None) -> None:
    """``text`` to the file ``out`` (``--out``, written atomically), or to the terminal."""
    if out is None:
        sys.stdout.write(text)
        return
    path = Path(out)
    if path.is_dir():
        raise UsageError(f"--out: {str(path)[:200]} is a folder; give a file name")
    if path.parent and not path.parent.is_dir():
        raise UsageError(f"--out: folder {str(path.parent)[:200]} does not exist")
    atomic_write_text(path, text)
    print(f"wrote {path}", file=sys.stderr)
