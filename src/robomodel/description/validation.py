"""Checking a robot description: the errors a file can hold, and the physics its numbers obey.

Readers (TOML robot files, URDF) report every mistake of a file in one run: each check runs
inside :meth:`Mistakes.check`, which keeps the message of a :class:`RobotFileError` and goes
on; :meth:`Mistakes.raise_any` then raises one error that holds them all, one line each.
Doubtful but possible values (an inertia that no homogeneous body has) are warnings
(:class:`RobotFileWarning`), not errors.

Examples
--------
>>> mistakes = Mistakes()
>>> with mistakes.check():
...     raise RobotFileError("arm.toml: link 1 'a', field 'mass': must not be negative")
>>> with mistakes.check():
...     raise RobotFileError("arm.toml: link 2 'b', field 'com': not finite")
>>> try:
...     mistakes.raise_any()
... except RobotFileError as exc:
...     print(len(exc.messages), exc.messages[1])
2 arm.toml: link 2 'b', field 'com': not finite
"""

from __future__ import annotations

import math
import re
import warnings
from collections.abc import Iterator
from contextlib import contextmanager

import numpy as np
import sympy as sp

from robomodel.core.errors import Error
from robomodel.description.robot import DescriptionError, Robot

__all__ = [
    "RobotFileError",
    "RobotFileWarning",
    "Mistakes",
    "validate_values",
    "check_inertia",
    "as_float",
    "idle_joints",
    "MAX_MESSAGE",
    "LARGEST",
    "SMALLEST",
    "magnitude_problem",
]

MAX_MESSAGE = 300
"""Longest message line kept, in characters: a mistake never echoes kilobytes of input."""

LARGEST = 1e60
"""The largest magnitude a robot's number may have (m, kg, kg·m², m/s², N·m …). The model's
terms multiply up to five of them (a mass, two lengths, two rates): beyond 1e60 such a
product can overflow double precision (1.8e308), and no real robot comes near."""
SMALLEST = 1e-60
"""The smallest magnitude a robot's non-zero number may have: below it the products of a
few such numbers fall under double precision's normal range (2.2e-308) and lose their digits
or vanish, where the file meant something physical (or meant 0: write 0)."""


def magnitude_problem(value: float) -> str | None:
    """Why ``value`` cannot be one of a robot's numbers, or None where it can.

    Examples
    --------
    >>> magnitude_problem(0.425), magnitude_problem(0.0)
    (None, None)
    >>> magnitude_problem(1e308)
    'too large (1e+308): products of the model overflow double precision; at most 1e+60'
    """
    if not math.isfinite(value):
        return "not a finite number"
    size = abs(value)
    if size > LARGEST:
        return (
            f"too large ({value:g}): products of the model overflow double precision; "
            f"at most {LARGEST:g}"
        )
    if 0 < size < SMALLEST:
        return (
            f"too small ({value:g}): products of the model underflow double precision; "
            f"write 0, or at least {SMALLEST:g}"
        )
    return None


def _check_magnitude(value: float | None, where: str) -> None:
    problem = None if value is None else magnitude_problem(value)
    if problem is not None:
        raise RobotFileError(f"{where}: {problem}")


class RobotFileError(Error, ValueError):
    """A robot file is invalid: each message names the file, the place and the reason.

    Attributes
    ----------
    messages : list of str
        One line per mistake found, in the order of the file.
    """

    def __init__(
        self, messages: str | list[str], *, argument: str | None = None, item: str = ""
    ) -> None:
        lines = [messages] if isinstance(messages, str) else list(messages)
        self.messages = [_one_line(m) for m in lines]
        super().__init__("\n".join(self.messages), argument=argument, item=item)


class RobotFileWarning(UserWarning):
    """A value in a robot file that is possible but doubtful; the message says why."""


def _one_line(message: str) -> str:
    text = " ".join(str(message).split())
    return text if len(text) <= MAX_MESSAGE else text[: MAX_MESSAGE - 1] + "…"


class Mistakes:
    """Collects the mistakes of one file, so that a run reports all of them."""

    def __init__(self) -> None:
        self.messages: list[str] = []

    @contextmanager
    def check(self) -> Iterator[None]:
        """Run a block; a :class:`RobotFileError` it raises is kept instead of raised."""
        try:
            yield
        except RobotFileError as exc:
            self.messages.extend(exc.messages)

    def __bool__(self) -> bool:
        return bool(self.messages)

    def raise_any(self) -> None:
        """Raise one :class:`RobotFileError` with every mistake kept, if there is any.

        Messages about links are put in the order of the links (a link's value checks may
        run after a later link's structure was found wrong); the others keep their places.
        """
        if not self.messages:
            return
        messages = list(dict.fromkeys(self.messages))
        slots = [k for k, m in enumerate(messages) if _LINK.search(m)]
        ordered = sorted((messages[k] for k in slots), key=lambda m: int(_LINK.search(m)[1]))
        for k, m in zip(slots, ordered, strict=True):
            messages[k] = m
        raise RobotFileError(messages)


_LINK = re.compile(r": link (\d+)\b")


def as_float(expr: sp.Expr) -> float | None:
    """The value of a constant expression as a float (nan if complex); None if symbolic."""
    expr = sp.sympify(expr)
    if expr.free_symbols:
        return None
    try:
        value = complex(sp.N(expr))
    except (TypeError, ValueError, OverflowError):
        return float("nan")
    return value.real if abs(value.imag) <= 1e-12 * max(1.0, abs(value.real)) else float("nan")


def validate_values(robot: Robot, *, numbers: list[int] | None = None) -> None:
    """Check the physical values that are numeric once parameters are resolved.

    Masses must be non-negative; inertia tensors positive semi-definite (an inertia that
    breaks the triangle inequality of principal moments is accepted with a
    :class:`RobotFileWarning`); friction, rotor inertias and gear ratios non-negative (gear
    ratios positive); every number finite. Symbolic values are checked once they get numbers.

    Parameters
    ----------
    numbers
        The link numbers to name in messages, when ``robot`` holds only some links of a file
        (default 1..n).

    Raises
    ------
    RobotFileError
        With one message per mistake.
    """
    try:
        r = robot.resolved()
    except DescriptionError as exc:
        raise RobotFileError(str(exc)) from None
    src = robot.source
    mistakes = Mistakes()
    numbers = numbers or list(range(1, r.dof + 1))
    for i, link in zip(numbers, r.links, strict=True):
        where = f"{src}: link {i} '{link.name}'"
        with mistakes.check():
            for f in link.transform:
                v = as_float(f.value.subs(link.joint.symbol, 0))
                if v is not None and not math.isfinite(v):
                    raise RobotFileError(f"{where}, field 'transform': {f} is not finite")
                _check_magnitude(v, f"{where}, field 'transform': {f.kind}{f.axis}")
        with mistakes.check():
            m = as_float(link.mass)
            if m is not None:
                if not math.isfinite(m):
                    raise RobotFileError(f"{where}, field 'mass': not a finite number")
                if m < 0:
                    raise RobotFileError(
                        f"{where}, field 'mass': must not be negative (got {m:g} kg)"
                    )
                _check_magnitude(m, f"{where}, field 'mass'")
        with mistakes.check():
            com = [as_float(c) for c in link.com]
            if any(c is not None and not math.isfinite(c) for c in com):
                raise RobotFileError(f"{where}, field 'com': not finite")
            for c in com:
                _check_magnitude(c, f"{where}, field 'com'")
        with mistakes.check():
            inertia = [as_float(c) for c in link.inertia]
            for c in inertia:
                _check_magnitude(c, f"{where}, field 'inertia'")
            if all(c is not None for c in inertia):
                check_inertia(np.array(inertia, dtype=float), f"{where}, field 'inertia'")
        j = link.joint
        per = "rad" if j.kind == "revolute" else "m"
        force = j.force_unit
        for field_name, value, unit, strict in (
            ("friction.viscous", j.viscous, f" {force}·s/{per}", False),
            ("friction.coulomb", j.coulomb, f" {force}", False),
            ("armature", j.armature, " kg·m²" if j.kind == "revolute" else " kg", False),
            ("gear_ratio", j.gear_ratio, "", True),
        ):
            with mistakes.check():
                v = as_float(value)
                if v is None:
                    continue
                if not math.isfinite(v):
                    raise RobotFileError(f"{where}, field '{field_name}': not a finite number")
                _check_magnitude(v, f"{where}, field '{field_name}'")
                if v < 0 or (strict and v == 0):
                    need = "positive" if strict else "not negative"
                    raise RobotFileError(
                        f"{where}, field '{field_name}': must be {need} (got {v:g}{unit})"
                    )
    idle = idle_joints(r)
    if idle:
        k = idle[0]
        link = r.links[k - 1]
        warnings.warn(
            f"{src}: link {k} '{link.name}': joint {link.joint.name} moves no mass, inertia or "
            f"rotor (links {k}..{r.dof} are empty): M(q) is singular and forward dynamics "
            "impossible",
            RobotFileWarning,
            stacklevel=2,
        )
    for label, vec in (("gravity", r.gravity), ("tool.point", r.tool)):
        with mistakes.check():
            vals = [as_float(v) for v in vec]
            if any(v is not None and not math.isfinite(v) for v in vals):
                raise RobotFileError(f"{src}: {label}: not finite")
            for v in vals:
                _check_magnitude(v, f"{src}: {label}")
    mistakes.raise_any()


def idle_joints(robot: Robot) -> list[int]:
    """The joints (1-based) that move nothing: every link from theirs to the tip has exactly
    zero mass and inertia, and their drives no rotor. Each makes ``M(q)`` singular.

    Examples
    --------
    >>> from robomodel.description.robot_file import load_robot
    >>> idle_joints(load_robot("mp5"))
    []
    """
    r = robot.resolved()
    out: list[int] = []
    for k in range(r.dof, 0, -1):
        link = r.links[k - 1]
        values = [link.mass, *link.inertia, link.joint.reflected_inertia]
        if any(as_float(v) != 0.0 for v in values):
            break
        out.append(k)
    return out[::-1]


def check_inertia(values: np.ndarray, where: str) -> None:
    """Check six inertia numbers ``Ixx Iyy Izz Ixy Ixz Iyz`` (kg·m²) of one body.

    A principal moment below zero (relative to the largest, beyond rounding) is an error;
    one that exceeds the sum of the other two is possible only for no real body, and is
    accepted with a warning, as published tables (PUMA 560's) hold such values.

    Raises
    ------
    RobotFileError
    """
    if not np.all(np.isfinite(values)):
        raise RobotFileError(f"{where}: not finite")
    ixx, iyy, izz, ixy, ixz, iyz = values
    tensor = np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
    principal = np.linalg.eigvalsh(tensor)
    # relative: a body's moments are tiny or huge in SI, and rounding scales with them
    tol = 1e-12 * float(np.max(np.abs(principal)))
    if principal[0] < -tol:
        raise RobotFileError(
            f"{where}: not positive semi-definite (principal moments "
            f"{', '.join(f'{p:.4g}' for p in principal)} kg·m²)"
        )
    p1, p2, p3 = principal
    if p3 > p1 + p2 + 1e-9 * p3:
        warnings.warn(
            f"{where}: breaks the triangle inequality of principal moments "
            f"({p3:.4g} > {p1:.4g} + {p2:.4g} kg·m²): no real body has it; used as given",
            RobotFileWarning,
            stacklevel=2,
        )
