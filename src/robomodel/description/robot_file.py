"""Reading and validating robot files (TOML). The format is documented in docs/robot-file.md.

Every mistake in a file is reported as a :class:`RobotFileError` whose message names the
file, the link and the field, and says what is wrong; nothing half-valid is returned.

Examples
--------
>>> robot = load_robot("mp5")
>>> robot.dof, [j.kind for j in robot.joints]
(5, ['revolute', 'revolute', 'prismatic', 'revolute', 'revolute'])
"""

from __future__ import annotations

import math
import tomllib
from collections.abc import Mapping
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
import sympy as sp

from robomodel.description.expressions import CONSTANTS, FUNCTIONS, ExpressionError, did_you_mean
from robomodel.description.expressions import parse_expression as _parse
from robomodel.description.robot import (
    DescriptionError,
    Elementary,
    Joint,
    Limits,
    Link,
    Robot,
    dh_transform,
    mdh_transform,
    parse_transform,
)

__all__ = ["RobotFileError", "load_robot", "parse_robot", "catalog_names", "catalog_path"]

TOP_KEYS = {"name", "description", "gravity", "parameters", "links", "tool"}
LINK_KEYS = {"name", "joint", "transform", "dh", "mdh", "mass", "com", "inertia", "limits"}
DH_KEYS = {"theta", "d", "a", "alpha"}
TOOL_KEYS = {"point"}
LIMIT_KEYS = {"lower", "upper", "velocity", "force"}
RESERVED = {"t", "I", "E", "S", "N", "O", "Q", *CONSTANTS, *FUNCTIONS}


class RobotFileError(ValueError):
    """A robot file is invalid: the message names the file, the place and the reason."""


def catalog_names() -> list[str]:
    """Names of the built-in robots."""
    folder = resources.files("robomodel.description.catalog")
    return sorted(p.name[:-5] for p in folder.iterdir() if p.name.endswith(".toml"))


def catalog_path(name: str) -> Path:
    """Path of a built-in robot file."""
    return Path(str(resources.files("robomodel.description.catalog").joinpath(f"{name}.toml")))


def load_robot(
    robot: str | Path,
    *,
    symbolic: tuple[str, ...] | list[str] = (),
    values: Mapping[str, float] | None = None,
) -> Robot:
    """Load a robot by catalog name or file path.

    Parameters
    ----------
    robot
        A catalog name (``"mp5"``) or a path to a TOML robot file.
    symbolic
        Parameters to leave symbolic (``["all"]`` for every one).
    values
        Parameter values that replace those in the file.

    Raises
    ------
    RobotFileError
        If the file does not exist, is not TOML, or is not a valid robot.
    """
    text_name = str(robot)
    path = Path(text_name)
    if not path.suffix and text_name in catalog_names():
        path = catalog_path(text_name)
    if not path.is_file():
        known = ", ".join(catalog_names())
        hint = did_you_mean(text_name, catalog_names())
        raise RobotFileError(
            f"{text_name}: no such robot file or catalog robot{hint} (catalog: {known})"
        )
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as exc:
        raise RobotFileError(f"{path.name}: not valid TOML: {exc}") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise RobotFileError(f"{path.name}: cannot read: {exc}") from None
    robot_obj = parse_robot(data, source=path.name)
    if symbolic or values:
        try:
            robot_obj = robot_obj.with_parameters(symbolic=symbolic, values=values)
        except DescriptionError as exc:
            raise RobotFileError(str(exc)) from None
        validate_values(robot_obj)
    return robot_obj


def _check_keys(table: Mapping[str, Any], allowed: set[str], where: str) -> None:
    for key in table:
        if key not in allowed:
            raise RobotFileError(f"{where}: unknown key '{key}'{did_you_mean(key, allowed)}")


def _vector(value: Any, length: int, names: Mapping[str, sp.Expr], where: str) -> tuple:
    if not isinstance(value, list) or len(value) != length:
        raise RobotFileError(f"{where}: expected a list of {length} values, got {value!r}")
    return tuple(_expr(v, names, where) for v in value)


def _expr(value: Any, names: Mapping[str, sp.Expr], where: str) -> sp.Expr:
    try:
        return _parse(value, names)
    except ExpressionError as exc:
        raise RobotFileError(f"{where}: {exc}") from None


def parse_robot(data: Mapping[str, Any], *, source: str = "<robot>") -> Robot:
    """Build a validated :class:`Robot` from the parsed TOML tables of a robot file."""
    _check_keys(data, TOP_KEYS, source)
    name = data.get("name", Path(source).stem)
    if not isinstance(name, str) or not name:
        raise RobotFileError(f"{source}: field 'name': must be a non-empty string")

    raw_params = data.get("parameters", {})
    if not isinstance(raw_params, dict):
        raise RobotFileError(f"{source}: [parameters] must be a table of name = value")
    param_symbols = {p: sp.Symbol(p, real=True) for p in raw_params}
    for p in raw_params:
        if p in RESERVED or not p.isidentifier():
            raise RobotFileError(f"{source}: parameter '{p}': this name is reserved or invalid")
    parameters: dict[str, sp.Expr | None] = {}
    for p, value in raw_params.items():
        if isinstance(value, str) and value.strip() == "symbolic":
            parameters[p] = None
        else:
            where = f"{source}: parameter '{p}'"
            parameters[p] = _expr(value, {k: s for k, s in param_symbols.items() if k != p}, where)

    links_data = data.get("links")
    if not isinstance(links_data, list) or not links_data:
        raise RobotFileError(f"{source}: needs at least one [[links]] table")

    joint_names: dict[str, int] = {}
    for i, ld in enumerate(links_data, start=1):
        if not isinstance(ld, dict):
            raise RobotFileError(f"{source}: link {i} must be a table")
        jn = ld.get("joint")
        if not isinstance(jn, str) or not jn.isidentifier():
            raise RobotFileError(
                f"{source}: link {i}, field 'joint': needs the name of the joint variable, "
                f'e.g. joint = "q{i}"'
            )
        if jn in joint_names:
            raise RobotFileError(
                f"{source}: link {i}, field 'joint': '{jn}' is already the joint of "
                f"link {joint_names[jn]}"
            )
        if jn in param_symbols or jn in RESERVED:
            raise RobotFileError(
                f"{source}: link {i}, field 'joint': '{jn}' is a parameter or a reserved name"
            )
        joint_names[jn] = i
    derived = {}
    for jn, index in joint_names.items():
        probe = Joint(jn, "revolute", "z", 0)
        for sym in (probe.velocity, probe.acceleration, probe.force):
            derived[str(sym)] = index
    for taken in [*joint_names, *param_symbols]:
        if taken in derived:
            raise RobotFileError(
                f"{source}: name '{taken}' is taken by the velocity, acceleration or force "
                f"symbol of joint {derived[taken]}; choose another name"
            )

    links = [
        _parse_link(i, ld, param_symbols, joint_names, source)
        for i, ld in enumerate(links_data, start=1)
    ]

    gravity = _vector(
        data.get("gravity", [0.0, 0.0, -9.81]), 3, param_symbols, f"{source}: gravity"
    )
    tool_data = data.get("tool", {})
    if not isinstance(tool_data, dict):
        raise RobotFileError(f"{source}: [tool] must be a table")
    _check_keys(tool_data, TOOL_KEYS, f"{source}: [tool]")
    tool = _vector(
        tool_data.get("point", [0.0, 0.0, 0.0]), 3, param_symbols, f"{source}: tool.point"
    )
    description = data.get("description", "")
    if not isinstance(description, str):
        raise RobotFileError(f"{source}: field 'description': must be a string")

    robot = Robot(
        name=name,
        links=tuple(links),
        gravity=gravity,
        tool=tool,
        parameters=parameters,
        description=description,
        source=source,
    )
    validate_values(robot)
    return robot


def _parse_link(
    i: int,
    ld: Mapping[str, Any],
    params: Mapping[str, sp.Symbol],
    joint_names: Mapping[str, int],
    source: str,
) -> Link:
    name = ld.get("name", f"link{i}")
    if not isinstance(name, str) or not name:
        raise RobotFileError(f"{source}: link {i}, field 'name': must be a non-empty string")
    where = f"{source}: link {i} '{name}'"
    _check_keys(ld, LINK_KEYS, where)
    jn = ld["joint"]
    jsym = sp.Symbol(jn, real=True)
    names = {**params, **{n: sp.Symbol(n, real=True) for n in joint_names}}

    given = [k for k in ("transform", "dh", "mdh") if k in ld]
    if len(given) != 1:
        raise RobotFileError(f"{where}: give exactly one of 'transform', 'dh' or 'mdh'")
    kind = given[0]
    if kind == "transform":
        if not isinstance(ld["transform"], str):
            raise RobotFileError(f"{where}, field 'transform': must be a string")
        try:
            factors = parse_transform(ld["transform"], names)
        except DescriptionError as exc:
            raise RobotFileError(f"{where}, field 'transform': {exc}") from None
    else:
        table = ld[kind]
        if not isinstance(table, dict):
            raise RobotFileError(f"{where}, field '{kind}': must be a table {{theta, d, a, alpha}}")
        _check_keys(table, DH_KEYS, f"{where}, field '{kind}'")
        vals = {k: _expr(table.get(k, 0), names, f"{where}, field '{kind}.{k}'") for k in DH_KEYS}
        build = dh_transform if kind == "dh" else mdh_transform
        factors = build(vals["theta"], vals["d"], vals["a"], vals["alpha"])

    field_name = f"{where}, field '{kind}'"
    others = {sp.Symbol(n, real=True) for n in joint_names if n != jn}
    for f in factors:
        stray = f.value.free_symbols & others
        if stray:
            s = sorted(str(x) for x in stray)[0]
            raise RobotFileError(
                f"{field_name}: uses '{s}', the joint variable of link {joint_names[s]}"
            )
    holders = [k for k, f in enumerate(factors) if jsym in f.value.free_symbols]
    if not holders:
        raise RobotFileError(f"{field_name}: no factor holds the joint variable '{jn}'")
    if len(holders) > 1:
        raise RobotFileError(
            f"{field_name}: the joint variable '{jn}' appears in {len(holders)} factors; "
            "exactly one may hold it"
        )
    joint = _joint_from_factor(jn, holders[0], factors[holders[0]], field_name)

    mass = _expr(ld.get("mass", 0.0), params, f"{where}, field 'mass'")
    com = _vector(ld.get("com", [0.0, 0.0, 0.0]), 3, params, f"{where}, field 'com'")
    inertia = _vector(ld.get("inertia", [0.0] * 6), 6, params, f"{where}, field 'inertia'")
    limits = _parse_limits(ld.get("limits", {}), f"{where}, field 'limits'")
    return Link(name, joint, tuple(factors), mass, com, inertia, limits)


def _joint_from_factor(name: str, position: int, factor: Elementary, where: str) -> Joint:
    q = sp.Symbol(name, real=True)
    value = sp.expand(factor.value)
    sign = value.coeff(q, 1)
    offset = sp.simplify(value - sign * q)
    if q in offset.free_symbols or sign not in (1, -1):
        raise RobotFileError(
            f"{where}: the joint variable must enter as {name}, -{name} or {name} + offset; "
            f"got {factor}"
        )
    kind = "revolute" if factor.kind == "R" else "prismatic"
    return Joint(name, kind, factor.axis, position, int(sign), offset)


def _parse_limits(table: Any, where: str) -> Limits:
    if not isinstance(table, dict):
        raise RobotFileError(f"{where}: must be a table {{lower, upper, velocity, force}}")
    _check_keys(table, LIMIT_KEYS, where)
    vals: dict[str, float] = {}
    for k, v in table.items():
        if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
            raise RobotFileError(f"{where}.{k}: must be a finite number, got {v!r}")
        vals[k] = float(v)
    for k in ("velocity", "force"):
        if k in vals and vals[k] <= 0:
            raise RobotFileError(f"{where}.{k}: must be positive, got {vals[k]}")
    if "lower" in vals and "upper" in vals and vals["lower"] >= vals["upper"]:
        raise RobotFileError(
            f"{where}: lower ({vals['lower']}) must be below upper ({vals['upper']})"
        )
    return Limits(**vals)


def _as_float(expr: sp.Expr) -> float | None:
    if expr.free_symbols:
        return None
    value = complex(sp.N(expr))
    return value.real if abs(value.imag) < 1e-12 else float("nan")


def validate_values(robot: Robot) -> None:
    """Check the physical values that are numeric once parameters are resolved.

    Masses must be non-negative; inertia tensors positive semi-definite and obeying the
    triangle inequality of principal moments; every number finite. Symbolic values are
    checked once they are given numbers.

    Raises
    ------
    RobotFileError
    """
    try:
        r = robot.resolved()
    except DescriptionError as exc:
        raise RobotFileError(str(exc)) from None
    src = robot.source
    for i, link in enumerate(r.links, start=1):
        where = f"{src}: link {i} '{link.name}'"
        for f in link.transform:
            v = _as_float(f.value.subs(link.joint.symbol, 0))
            if v is not None and not math.isfinite(v):
                raise RobotFileError(f"{where}, field 'transform': {f} is not finite")
        m = _as_float(link.mass)
        if m is not None:
            if not math.isfinite(m):
                raise RobotFileError(f"{where}, field 'mass': not a finite number")
            if m < 0:
                raise RobotFileError(f"{where}, field 'mass': must not be negative (got {m:g} kg)")
        com = [_as_float(c) for c in link.com]
        if any(c is not None and not math.isfinite(c) for c in com):
            raise RobotFileError(f"{where}, field 'com': not finite")
        inertia = [_as_float(c) for c in link.inertia]
        if all(c is not None for c in inertia):
            _check_inertia(np.array(inertia, dtype=float), f"{where}, field 'inertia'")
    for label, vec in (("gravity", r.gravity), ("tool.point", r.tool)):
        vals = [_as_float(v) for v in vec]
        if any(v is not None and not math.isfinite(v) for v in vals):
            raise RobotFileError(f"{src}: {label}: not finite")


def _check_inertia(values: np.ndarray, where: str) -> None:
    if not np.all(np.isfinite(values)):
        raise RobotFileError(f"{where}: not finite")
    ixx, iyy, izz, ixy, ixz, iyz = values
    tensor = np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
    principal = np.linalg.eigvalsh(tensor)
    scale = max(1.0, float(np.max(np.abs(principal))))
    tol = 1e-9 * scale
    if principal[0] < -tol:
        raise RobotFileError(
            f"{where}: not positive semi-definite (principal moments "
            f"{', '.join(f'{p:.4g}' for p in principal)} kg·m²)"
        )
    p1, p2, p3 = principal
    if p3 > p1 + p2 + tol:
        raise RobotFileError(
            f"{where}: breaks the triangle inequality of principal moments "
            f"({p3:.4g} > {p1:.4g} + {p2:.4g} kg·m²): no real body has it"
        )
