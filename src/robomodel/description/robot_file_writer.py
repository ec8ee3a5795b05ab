"""Writing robot files: a :class:`~robomodel.description.robot.Robot` as TOML text.

The text is a robot file in the format of docs/robot-file.md, laid out for a person to read
and edit, and :func:`~robomodel.description.robot_file.parse_robot` reads it back into the
same model: the same factors, masses, inertias, joints, limits, frames and tool, equal as
exact sympy values. Its main use is turning a URDF arm into a robot file
(``robomodel import arm.urdf -o arm.toml``).

Numbers are written as the source gave them. A value is an exact sympy number (a URDF's or a
file's ``0.089159`` is the rational 89159/1000000), so a rational with a terminating decimal
expansion is written as that decimal, ``0.089159``, ``1.57079632679`` or ``6.12323e-17``
(scientific where Python's ``repr`` would use it: exponents below -4). Other exact values are
written as expressions of the reader's grammar (:mod:`robomodel.description.expressions`):
``pi/2``, ``1/3``, ``sqrt(2)/2``, ``acos(0.8)``. Every value written is parsed back and
compared with the original before the text is returned, so a value the grammar cannot
spell is an error, never a silently different model.

Examples
--------
>>> import sympy as sp
>>> expression_text(sp.Rational(89159, 1000000)), expression_text(sp.pi / 2)
('0.089159', 'pi/2')
>>> from robomodel.description.robot_file import load_robot
>>> text = robot_file_text(load_robot("pendulum2"), header="A double pendulum")
>>> print("\\n".join(text.splitlines()[:6]))
# A double pendulum
name = "pendulum2"
description = "double pendulum (2 revolute joints, point masses), for the analytic solver"
gravity = [0, 0, -9.81]                 # m/s² in the base frame O0
<BLANKLINE>
[parameters]
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable
from pathlib import Path

import sympy as sp
from sympy.printing.precedence import PRECEDENCE
from sympy.printing.str import StrPrinter

from robomodel.core.files import atomic_write_text
from robomodel.description.expressions import FUNCTIONS, ExpressionError, decimal_text, exact
from robomodel.description.expressions import parse_expression as _parse
from robomodel.description.robot import (
    DescriptionError,
    Elementary,
    Frame,
    Joint,
    Link,
    Robot,
    axis_factors,
)
from robomodel.description.validation import SMALLEST

__all__ = [
    "RobotFilePrinter",
    "expression_text",
    "toml_string",
    "toml_value",
    "robot_file_text",
    "write_robot_file",
]

_FUNCTION_NAMES: dict[type, str] = {f: n for n, f in FUNCTIONS.items() if isinstance(f, type)}
"""Sympy function class -> the name the reader knows it by (``Abs`` is written ``abs``)."""

_ATOMS = (sp.Symbol, sp.Rational, sp.Add, sp.Mul, sp.Pow, type(sp.pi), type(sp.E))
"""What an expression may be built of besides the functions; anything else has no spelling."""

SMALL_DENOMINATOR = 16
"""A coefficient ``p/q`` with ``q`` up to this stays a fraction (``m1*i^2/2``, ``3*pi/4``);
a larger one that terminates is the decimal a source wrote (``0.005*m5``, not ``m5/200``)."""

COMMENT_COLUMN = 40
"""Where the comments after a value start, when the value leaves room."""

LINE_LENGTH = 100
"""A value whose comment would run past this gets the comment on the line above."""

_BARE_KEY = re.compile(r"[A-Za-z0-9_-]+")


class RobotFilePrinter(StrPrinter):
    """Prints exact sympy values in the grammar of robot-file expressions.

    Terminating rationals are decimals (:func:`decimal_text`), other rationals ``p/q``;
    powers are written ``^``; ``E`` is ``exp(1)`` and ``Abs`` is ``abs``. A node the reader has
    no spelling for (``I``, ``oo``, ``cot``, a ``Piecewise``) raises :class:`DescriptionError`.

    Examples
    --------
    >>> import sympy as sp
    >>> m, i = sp.symbols("m i")
    >>> RobotFilePrinter().doprint(m * i**2 / 2 + sp.Rational(1, 200) * m)
    'i^2*m/2 + 0.005*m'
    """

    printmethod = "_robot_file"

    def _print(self, expr, **kwargs) -> str:
        if isinstance(expr, sp.Basic):
            if isinstance(expr, sp.Function):
                if type(expr) not in _FUNCTION_NAMES:
                    raise DescriptionError(f"no robot-file spelling for the function {expr.func}")
                args = ", ".join(self._print(a) for a in expr.args)
                return f"{_FUNCTION_NAMES[type(expr)]}({args})"
            if not isinstance(expr, _ATOMS):
                raise DescriptionError(f"no robot-file spelling for {type(expr).__name__} {expr}")
        return super()._print(expr, **kwargs)

    def _print_Exp1(self, expr) -> str:
        return "exp(1)"

    def _print_Pi(self, expr) -> str:
        return "pi"

    def _print_Integer(self, expr) -> str:
        return str(expr.p)

    def _print_Rational(self, expr) -> str:
        text = decimal_text(expr)
        return text if text is not None else f"{expr.p}/{expr.q}"

    def _print_Mul(self, expr) -> str:
        coeff, rest = expr.as_coeff_Mul()
        if (
            coeff.is_Rational
            and coeff.q > SMALL_DENOMINATOR
            and not rest.has(sp.pi)
            and decimal_text(abs(coeff)) is not None
        ):
            sign = "-" if coeff < 0 else ""
            body = self.parenthesize(rest, PRECEDENCE["Mul"], strict=True)
            return f"{sign}{decimal_text(abs(coeff))}*{body}"
        return super()._print_Mul(expr)

    def _print_Pow(self, expr, rational: bool = False) -> str:
        base, exp = expr.base, expr.exp
        if exp is sp.S.Half:
            return f"sqrt({self._print(base)})"
        if -exp is sp.S.Half:
            return f"1/sqrt({self._print(base)})"
        if exp is sp.S.NegativeOne:
            return f"1/{self.parenthesize(base, PRECEDENCE['Pow'], strict=False)}"
        # the base in parentheses even at equal precedence: x^y^z is x^(y^z), as in Python
        left = self.parenthesize(base, PRECEDENCE["Pow"], strict=False)
        if exp.is_Rational and not exp.is_Integer:
            right = f"({exp.p}/{exp.q})"  # x^(3/2) reads better than x^1.5
        else:
            right = self.parenthesize(exp, PRECEDENCE["Pow"], strict=False)
        return f"{left}^{right}"


_PRINTER = RobotFilePrinter()


def expression_text(value: sp.Expr | float | int) -> str:
    """``value`` written as a robot-file expression that reads back as exactly ``value``.

    Floats are first made exact (:func:`~robomodel.description.expressions.exact`: the
    decimal of their shortest repr).

    Raises
    ------
    DescriptionError
        If the grammar has no spelling for ``value`` (see :class:`RobotFilePrinter`), or the
        text would read back as a different value.
    """
    value = exact(value)
    if value.is_Rational and 0 < abs(value) < SMALLEST:
        # a residue of rounding (an identified centre of mass of -3.8e-222 m): the reader
        # refuses such a number (validation.SMALLEST), and robomodel writes what it reads
        return "0"
    text = _PRINTER.doprint(value)
    names = {s.name: s for s in value.free_symbols}
    try:
        back = _parse(text, names)
    except ExpressionError as exc:
        raise DescriptionError(f"{value} written as {text!r} does not read back: {exc}") from None
    if back != value:
        raise DescriptionError(f"{value} written as {text!r} reads back as {back}")
    return text


def toml_value(value: sp.Expr | float | int) -> str:
    """``value`` as a TOML value: a number where a TOML integer or float keeps it exactly,
    else a string holding its :func:`expression_text`.

    Examples
    --------
    >>> import sympy as sp
    >>> toml_value(sp.Rational(-981, 100)), toml_value(sp.Integer(3)), toml_value(sp.pi / 2)
    ('-9.81', '3', '"pi/2"')
    """
    value = exact(value)
    if value.is_Integer and abs(int(value)) < 2**63:  # TOML integers are 64-bit
        return str(int(value))
    if value.is_Rational and 0 < abs(value) < SMALLEST:
        return "0"  # a residue of rounding, which the reader refuses: see expression_text
    if value.is_Rational:
        text = decimal_text(value)
        if text is not None:
            return text
    return toml_string(expression_text(value))


def toml_string(text: str) -> str:
    """``text`` as a TOML basic string, quotes, backslashes and control characters escaped.

    Examples
    --------
    >>> print(toml_string('say "hi"\\\\now'))
    "say \\"hi\\"\\\\now"
    """
    escapes = {'"': '\\"', "\\": "\\\\", "\n": "\\n", "\t": "\\t", "\r": "\\r"}
    escapes |= {"\b": "\\b", "\f": "\\f"}
    out = []
    for ch in text:
        if ch in escapes:
            out.append(escapes[ch])
        elif ord(ch) < 0x20 or ord(ch) == 0x7F:
            out.append(f"\\u{ord(ch):04x}")
        else:
            out.append(ch)
    return '"' + "".join(out) + '"'


def _key(name: str) -> str:
    return name if _BARE_KEY.fullmatch(name) else toml_string(name)


def _comment(text: str) -> str:
    """A comment's text on one line: TOML comments hold no control characters but tab."""
    return "".join(" " if (ord(c) < 0x20 and c != "\t") or ord(c) == 0x7F else c for c in text)


def _with_comment(line: str, comment: str = "") -> str:
    """``line`` with ``comment`` after it, or on the line above where that would be long."""
    if not comment:
        return line
    after = f"{line.ljust(COMMENT_COLUMN - 2)}  # {_comment(comment)}"
    return after if len(after) <= LINE_LENGTH else f"# {_comment(comment)}\n{line}"


class _Writer:
    """Writes one robot; knows its names, so that each value's symbols are checked."""

    def __init__(self, robot: Robot) -> None:
        self.robot = robot
        self.parameters = set(robot.parameters)
        self.joints = [j.name for j in robot.joints]

    def fail(self, where: str, reason: str) -> DescriptionError:
        return DescriptionError(f"{self.robot.name}: {where}: {reason}")

    def expression(self, value: sp.Expr | float | int, where: str, joint: str = "") -> str:
        """The expression text of ``value``, after checking it names only what the reader
        knows there: the parameters, and in a transform its own link's joint variable."""
        value = exact(value)
        allowed = self.parameters | ({joint} if joint else set())
        for s in sorted(value.free_symbols, key=str):
            if s.name in allowed and s != sp.Symbol(s.name, real=True):
                raise self.fail(
                    where,
                    f"'{s.name}' is a symbol with other assumptions than the real symbol a "
                    "robot file reads (its parameter or joint variable of that name)",
                )
            if s.name not in allowed:
                what = (
                    "another link's joint variable"
                    if s.name in self.joints
                    else ("neither a parameter nor a joint variable")
                )
                raise self.fail(where, f"'{s.name}' is {what}; a robot file cannot name it here")
        try:
            return expression_text(value)
        except DescriptionError as exc:
            raise self.fail(where, str(exc)) from None

    def value(self, value: sp.Expr | float | int, where: str) -> str:
        """:func:`toml_value` of ``value``, its symbols checked."""
        self.expression(value, where)
        return toml_value(value)

    def vector(self, values, where: str) -> str:
        return "[" + ", ".join(self.value(v, where) for v in values) + "]"

    def factors(self, factors, where: str, joint: str = "") -> str:
        if not factors:
            return "Tx(0)"  # the identity; the reader has no empty product
        return " ".join(
            f"{f.kind}{f.axis}({self.expression(f.value, where, joint)})" for f in factors
        )

    def text(self, header: str) -> str:
        robot = self.robot
        if not robot.name:
            raise DescriptionError("a robot file needs the robot's name; this robot has none")
        lines = [_comment(f"# {line}".rstrip()) for line in header.splitlines()]
        lines.append(f"name = {toml_string(robot.name)}")
        if robot.description:
            lines.append(f"description = {toml_string(robot.description)}")
        gravity = "gravity = " + self.vector(robot.gravity, "field 'gravity'")
        lines.append(_with_comment(gravity, "m/s² in the base frame O0"))
        if robot.parameters:
            lines += ["", "[parameters]"]
            for name, value in robot.parameters.items():
                where = f"parameter '{name}'"
                text = '"symbolic"' if value is None else self.value(value, where)
                lines.append(f"{_key(name)} = {text}")
        units_done: set[str] = set()
        for i, link in enumerate(robot.links, start=1):
            lines += ["", *self.link(i, link, units_done)]
        lines += ["", *self.tool()]
        for k, frame in enumerate(robot.frames, start=1):
            lines += ["", *self.frame(k, frame)]
        return "\n".join(lines) + "\n"

    def link(self, i: int, link: Link, units_done: set[str]) -> list[str]:
        where = f"link {i} '{link.name}'"
        field = lambda name: f"{where}, field '{name}'"  # noqa: E731
        if not link.name:
            raise self.fail(f"link {i}", "has no name; a robot file needs one")
        joint = link.joint
        first = i == 1
        out = [_with_comment("[[links]]", f"link {i}, O{i - 1} -> O{i}")]
        out.append(f"name = {toml_string(link.name)}")
        out.append(f"joint = {toml_string(joint.name)}")
        if joint.label:
            note = (
                "the joint's name in its source (URDF, MJCF)" if "label" not in units_done else ""
            )
            units_done.add("label")
            out.append(_with_comment(f"joint_name = {toml_string(joint.label)}", note))
        transform, axis = self.transform(link, field("transform"))
        along = " about 'axis'" if joint.kind == "revolute" else " along 'axis'"
        note = f"A_{i - 1},{i}: {joint.kind} joint {joint.name}" + (along if axis else "")
        out.append(_with_comment(f"transform = {toml_string(transform)}", note))
        if axis:
            axis_text = f"axis = {self.vector(axis, field('axis'))}"
            out.append(_with_comment(axis_text, "the direction of its Ru/Tu, x y z"))
        mass = f"mass = {self.value(link.mass, field('mass'))}"
        out.append(_with_comment(mass, "kg" if first else ""))
        com = f"com = {self.vector(link.com, field('com'))}"
        out.append(_with_comment(com, f"m, centre of mass in O{i}" if first else ""))
        inertia = f"inertia = {self.vector(link.inertia, field('inertia'))}"
        axes = "inertia_frame" if link.inertia_frame else f"O{i}"
        note = f"kg·m²: Ixx Iyy Izz Ixy Ixz Iyz about the centre of mass, in the axes of {axes}"
        note = note if first else ""
        out.append(_with_comment(inertia, note))
        if link.inertia_frame:
            frame = self.factors(link.inertia_frame, field("inertia_frame"))
            note = "the axes the inertia is given in" if "inertia_frame" not in units_done else ""
            units_done.add("inertia_frame")
            out.append(_with_comment(f"inertia_frame = {toml_string(frame)}", note))
        out += self.drive(joint, field, units_done)
        limits = [(k, getattr(link.limits, k)) for k in ("lower", "upper", "velocity", "force")]
        given = [(k, v) for k, v in limits if v is not None]
        if given:
            table = ", ".join(f"{k} = {self.limit(v, field('limits.' + k))}" for k, v in given)
            tag = f"limits {joint.kind}"
            revolute = joint.kind == "revolute"
            note = "rad, rad/s, N·m" if revolute else "m, m/s, N"
            out.append(_with_comment(f"limits = {{{table}}}", note * (tag not in units_done)))
            units_done.add(tag)
        return out

    def limit(self, value: float, where: str) -> str:
        """A limit: a plain TOML float, as the reader wants limits (never expressions)."""
        number = float(value)
        if not math.isfinite(number):
            raise self.fail(where, f"{value!r} is not a finite number")
        return repr(number)

    def transform(self, link: Link, where: str) -> tuple[str, tuple]:
        """The link's factors as text, with a general axis collapsed into ``Ru``/``Tu``."""
        joint, factors = link.joint, list(link.transform)
        at = joint.position
        if not 0 <= at < len(factors):
            raise self.fail(where, f"the joint's position {at} is not one of its factors")
        if joint.direction and at >= 2:
            turn = factors[at]
            try:
                spelled = axis_factors(turn.kind, joint.direction, turn.value)
            except DescriptionError:
                spelled = []
            if len(spelled) == 5 and factors[at - 2 : at + 3] == spelled:
                mark = Elementary(turn.kind, "u", turn.value)  # type: ignore[arg-type]
                shown = [*factors[: at - 2], mark, *factors[at + 3 :]]
                return self.factors(shown, where, joint.name), tuple(joint.direction)
        return self.factors(factors, where, joint.name), ()

    def drive(self, joint: Joint, field: Callable[[str], str], units_done: set[str]) -> list[str]:
        """Friction, armature and gear ratio, where they are not the defaults."""
        out = []
        revolute = joint.kind == "revolute"
        if joint.has_friction:
            table = (
                f"{{viscous = {self.value(joint.viscous, field('friction.viscous'))}, "
                f"coulomb = {self.value(joint.coulomb, field('friction.coulomb'))}}}"
            )
            tag = f"friction {joint.kind}"
            note = "N·m·s/rad and N·m" if revolute else "N·s/m and N"
            out.append(_with_comment(f"friction = {table}", note * (tag not in units_done)))
            units_done.add(tag)
        if sp.sympify(joint.armature) != 0:
            tag = f"armature {joint.kind}"
            note = "kg·m², the rotor's inertia" if revolute else "kg, the rotor's inertia"
            text = f"armature = {self.value(joint.armature, field('armature'))}"
            out.append(_with_comment(text, note * (tag not in units_done)))
            units_done.add(tag)
        if sp.sympify(joint.gear_ratio) != 1:
            text = f"gear_ratio = {self.value(joint.gear_ratio, field('gear_ratio'))}"
            note = "motor turns per joint turn" if "gear" not in units_done else ""
            out.append(_with_comment(text, note))
            units_done.add("gear")
        return out

    def tool(self) -> list[str]:
        robot = self.robot
        out = ["[tool]"]
        if robot.tool_transform:
            text = self.factors(robot.tool_transform, "field 'tool.transform'")
            out.append(_with_comment(f"transform = {toml_string(text)}", f"from O{robot.dof}"))
        else:
            point = "point = " + self.vector(robot.tool, "field 'tool.point'")
            out.append(_with_comment(point, f"m, the gripper point in O{robot.dof}"))
        return out

    def frame(self, k: int, frame: Frame) -> list[str]:
        names = [link.name for link in self.robot.links]
        where = f"frame {k} '{frame.name}'"
        if frame.parent == 0:
            parent = "base"
        elif 1 <= frame.parent <= len(names):
            parent = names[frame.parent - 1]
            if parent == "base" or names.index(parent) != frame.parent - 1:
                raise self.fail(
                    where,
                    f"its link {frame.parent} is called '{parent}', which a robot file reads as "
                    + ("the base" if parent == "base" else f"link {names.index(parent) + 1}"),
                )
        else:
            raise self.fail(where, f"its link {frame.parent} is not a link of the robot")
        lines = ["[[frames]]", f"name = {toml_string(frame.name)}"]
        if not frame.transform:  # no transform: the link's own frame
            return [*lines, _with_comment(f"link = {toml_string(parent)}", f"{parent}'s own frame")]
        text = self.factors(frame.transform, f"{where}, field 'transform'")
        return [*lines, f"link = {toml_string(parent)}", f"transform = {toml_string(text)}"]


def robot_file_text(robot: Robot, *, header: str = "") -> str:
    """The robot file of ``robot``, as TOML text the robot-file reader reads back exactly.

    Parameters
    ----------
    robot
        Any robot: read from a robot file, from URDF, or built in Python.
    header
        Comment lines for the top of the file (each written ``# line``), e.g. where the
        robot came from.

    Returns
    -------
    str
        The text, ending in a newline. Units are SI (m, rad, kg, kg·m², m/s²), as in the
        robot.

    Raises
    ------
    DescriptionError
        For a value a robot file cannot hold: a symbol that is neither a parameter nor the
        link's joint variable, a function the expression grammar does not have, a frame fixed
        to a link whose name a robot file would read as another one. The message names the
        robot, the link or frame, and the field.
    """
    if not robot.links:
        raise DescriptionError(f"{robot.name}: a robot file needs at least one link")
    return _Writer(robot).text(header)


def write_robot_file(robot: Robot, path: str | Path, *, header: str = "") -> Path:
    """Write :func:`robot_file_text` of ``robot`` to ``path`` (UTF-8), atomically.

    Returns
    -------
    pathlib.Path
        The file written.

    Raises
    ------
    DescriptionError
        As :func:`robot_file_text`; nothing is written then.
    """
    return atomic_write_text(path, robot_file_text(robot, header=header))
