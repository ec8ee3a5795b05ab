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
from collections.abc import Mapping, Sequence
from dataclasses import replace
from importlib import resources
from pathlib import Path
from typing import Any

import sympy as sp

from robomodel.description.expressions import (
    CONSTANTS,
    FUNCTIONS,
    ExpressionError,
    did_you_mean,
    plain_name,
)
from robomodel.description.expressions import parse_expression as _parse
from robomodel.description.robot import (
    DescriptionError,
    Elementary,
    Frame,
    Joint,
    Limits,
    Link,
    Robot,
    axis_factors,
    dh_transform,
    mdh_transform,
    parse_transform,
    transform_matrix,
)
from robomodel.description.validation import (
    Mistakes,
    RobotFileError,
    RobotFileWarning,
    validate_values,
)

__all__ = [
    "RobotFileError",
    "RobotFileWarning",
    "load_robot",
    "parse_robot",
    "validate_values",
    "catalog_names",
    "catalog_path",
]

TOP_KEYS = {"name", "description", "gravity", "parameters", "links", "tool", "frames"}
_LINK_WORDS = """
    name joint joint_name transform dh mdh axis mass com inertia
    inertia_frame limits friction armature gear_ratio
"""
LINK_KEYS = set(_LINK_WORDS.split())
DH_KEYS = {"theta", "d", "a", "alpha"}
TOOL_KEYS = {"point", "transform"}
FRAME_KEYS = {"name", "link", "transform"}
FRICTION_KEYS = {"viscous", "coulomb"}
LIMIT_KEYS = {"lower", "upper", "velocity", "force"}
RESERVED = {"t", "I", "E", "S", "N", "O", "Q", *CONSTANTS, *FUNCTIONS}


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
    base: str | None = None,
    tip: str | None = None,
) -> Robot:
    """Load a robot by catalog name or file path: a TOML robot file, a URDF or an MJCF file.

    Parameters
    ----------
    robot
        A catalog name (``"mp5"``), a path to a TOML robot file, a ``.urdf`` or an MJCF
        (MuJoCo) ``.xml`` file.
    symbolic
        Parameters to leave symbolic (``["all"]`` for every one).
    values
        Parameter values that replace those in the file.
    base, tip
        For a URDF or MJCF file: the links (bodies) where the chain starts (default its
        root) and ends (default the tip of the only chain), see
        :mod:`robomodel.description.urdf` and :mod:`robomodel.description.mjcf`.

    Raises
    ------
    RobotFileError
        If the file does not exist, cannot be read, or is not a valid robot; the error holds
        one message for each mistake found.
    """
    text_name = str(robot)
    path = Path(text_name)
    if not path.suffix and text_name in catalog_names():
        path = catalog_path(text_name)
    if not path.is_file():
        known = ", ".join(catalog_names())
        hint = did_you_mean(text_name, catalog_names())
        what = "is a folder, not a robot file" if path.is_dir() else "no such robot file"
        raise RobotFileError(f"{text_name[:200]}: {what} or catalog robot{hint} (catalog: {known})")
    from robomodel.description.mjcf import is_mjcf

    robot_obj = None
    if is_mjcf(path):
        from robomodel.description.mjcf import read_mjcf

        robot_obj = read_mjcf(path, base=base, tip=tip)
    elif path.suffix.lower() in (".urdf", ".xacro", ".xml"):
        from robomodel.description.urdf import read_urdf

        robot_obj = read_urdf(path, base=base, tip=tip)
    if robot_obj is not None:  # a URDF or MJCF: where its meshes are (description.visuals)
        from robomodel.description.visuals import remember_file

        remember_file(robot_obj.source, path)
    else:
        if base is not None or tip is not None:
            raise RobotFileError(
                f"{path.name} is a robot file: only a URDF or MJCF file has a chain to choose",
                argument="base" if base is not None else "tip",
            )
        try:
            data = tomllib.loads(path.read_text(encoding="utf-8-sig"))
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
    unknown = [key for key in table if key not in allowed]
    if unknown:
        raise RobotFileError(
            [f"{where}: unknown key '{k[:60]}'{did_you_mean(k, allowed)}" for k in unknown]
        )


def _vector(value: Any, length: int, names: Mapping[str, sp.Expr], where: str) -> tuple:
    if not isinstance(value, list) or len(value) != length:
        raise RobotFileError(f"{where}: expected a list of {length} values, got {value!r:.80}")
    return tuple(_expr(v, names, where) for v in value)


def _expr(value: Any, names: Mapping[str, sp.Expr], where: str) -> sp.Expr:
    try:
        return _parse(value, names)
    except ExpressionError as exc:
        raise RobotFileError(f"{where}: {exc}") from None


def _constant_factors(
    text: Any, names: Mapping[str, sp.Expr], where: str, *, rotations_only: bool = False
) -> tuple[Elementary, ...]:
    """A constant product of elementary transforms (a frame, a tool, an inertia's axes)."""
    if not isinstance(text, str):
        raise RobotFileError(f'{where}: must be a string such as "Tz(0.1) Rx(pi)"')
    try:
        factors = parse_transform(text, names)
    except DescriptionError as exc:
        raise RobotFileError(f"{where}: {exc}") from None
    if rotations_only and any(f.kind == "T" for f in factors):
        raise RobotFileError(f"{where}: holds only rotations Rx Ry Rz (the centre is 'com')")
    return tuple(factors)


def parse_robot(data: Mapping[str, Any], *, source: str = "<robot>") -> Robot:
    """Build a validated :class:`Robot` from the parsed TOML tables of a robot file.

    Raises
    ------
    RobotFileError
        With one message for each mistake in the file.
    """
    mistakes = Mistakes()
    with mistakes.check():
        _check_keys(data, TOP_KEYS, source)
    name = data.get("name", Path(source).stem)
    if not isinstance(name, str) or not name:
        raise RobotFileError(f"{source}: field 'name': must be a non-empty string")

    raw_params = data.get("parameters", {})
    if not isinstance(raw_params, dict):
        raise RobotFileError(f"{source}: [parameters] must be a table of name = value")
    param_symbols = {p: sp.Symbol(p, real=True) for p in raw_params}
    parameters: dict[str, sp.Expr | None] = {}
    for p, value in raw_params.items():
        with mistakes.check():
            if p in RESERVED or not plain_name(p):
                raise RobotFileError(
                    f"{source}: parameter '{p[:60]}': this name is reserved or invalid"
                )
            if isinstance(value, str) and value.strip() == "symbolic":
                parameters[p] = None
            else:
                where = f"{source}: parameter '{p}'"
                others = {k: s for k, s in param_symbols.items() if k != p}
                parameters[p] = _expr(value, others, where)
    mistakes.raise_any()  # every later value refers to the parameters

    links_data = data.get("links")
    if not isinstance(links_data, list) or not links_data:
        raise RobotFileError(f"{source}: needs at least one [[links]] table")
    joint_names = _joint_names(links_data, param_symbols, source)

    links: list[Link] = []
    numbers: list[int] = []
    for i, ld in enumerate(links_data, start=1):
        with mistakes.check():
            before = [d.get("name", f"link{k}") for k, d in enumerate(links_data[: i - 1], 1)]
            links.append(_parse_link(i, ld, param_symbols, joint_names, source, before))
            numbers.append(i)
    if mistakes and links:  # the values of the links that did parse are checked now too
        with mistakes.check():
            partial = Robot(name, tuple(links), parameters=parameters, source=source)
            validate_values(partial, numbers=numbers)

    gravity = tool = None
    with mistakes.check():
        gravity = _vector(
            data.get("gravity", [0.0, 0.0, -9.81]), 3, param_symbols, f"{source}: gravity"
        )
    tool_transform: tuple[Elementary, ...] = ()
    with mistakes.check():
        tool, tool_transform = _parse_tool(data.get("tool", {}), param_symbols, source)
    frames: tuple[Frame, ...] = ()
    with mistakes.check():
        link_names = [ld.get("name", f"link{i}") for i, ld in enumerate(links_data, start=1)]
        frames = _parse_frames(data.get("frames", []), link_names, param_symbols, source)
    with mistakes.check():
        description = data.get("description", "")
        if not isinstance(description, str):
            raise RobotFileError(f"{source}: field 'description': must be a string")
    mistakes.raise_any()

    robot = Robot(
        name=name,
        links=tuple(links),
        gravity=gravity,
        tool=tool,
        parameters=parameters,
        description=description,
        source=source,
        tool_transform=tool_transform,
        frames=frames,
    )
    validate_values(robot)
    return robot


def _joint_names(
    links_data: list[Any], param_symbols: Mapping[str, sp.Symbol], source: str
) -> dict[str, int]:
    """Joint variable name -> link number, after checking each name is new and free."""
    mistakes = Mistakes()
    joint_names: dict[str, int] = {}
    for i, ld in enumerate(links_data, start=1):
        with mistakes.check():
            if not isinstance(ld, dict):
                raise RobotFileError(f"{source}: link {i} must be a table")
            jn = ld.get("joint")
            if not isinstance(jn, str) or not plain_name(jn):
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
    mistakes.raise_any()
    derived = {}
    for jn, index in joint_names.items():
        probe = Joint(jn, "revolute", "z", 0)
        for sym in (probe.velocity, probe.acceleration, probe.force):
            derived[str(sym)] = index
    for taken in [*joint_names, *param_symbols]:
        with mistakes.check():
            if taken in derived:
                raise RobotFileError(
                    f"{source}: name '{taken}' is taken by the velocity, acceleration or force "
                    f"symbol of joint {derived[taken]}; choose another name"
                )
    mistakes.raise_any()
    return joint_names


def _parse_tool(
    tool_data: Any, params: Mapping[str, sp.Symbol], source: str
) -> tuple[tuple, tuple[Elementary, ...]]:
    if not isinstance(tool_data, dict):
        raise RobotFileError(f"{source}: [tool] must be a table")
    _check_keys(tool_data, TOOL_KEYS, f"{source}: [tool]")
    if "transform" in tool_data:
        if "point" in tool_data:
            raise RobotFileError(
                f"{source}: [tool]: give 'point' or 'transform', not both "
                "(the point is the transform's origin)"
            )
        factors = _constant_factors(tool_data["transform"], params, f"{source}: tool.transform")
        return tuple(transform_matrix(factors)[:3, 3]), factors
    point = _vector(tool_data.get("point", [0.0, 0.0, 0.0]), 3, params, f"{source}: tool.point")
    return point, ()


def _parse_frames(
    frames_data: Any, link_names: list[Any], params: Mapping[str, sp.Symbol], source: str
) -> tuple[Frame, ...]:
    if not isinstance(frames_data, list):
        raise RobotFileError(f"{source}: [[frames]] must be an array of tables")
    mistakes = Mistakes()
    frames: list[Frame] = []
    seen: set[str] = set()
    for k, fd in enumerate(frames_data, start=1):
        with mistakes.check():
            if not isinstance(fd, dict):
                raise RobotFileError(f"{source}: frame {k} must be a table")
            name = fd.get("name")
            where = f"{source}: frame {k}" + (f" '{name}'" if isinstance(name, str) else "")
            _check_keys(fd, FRAME_KEYS, where)
            if not isinstance(name, str) or not name:
                raise RobotFileError(f"{where}, field 'name': must be a non-empty string")
            if name in seen:
                raise RobotFileError(f"{where}, field 'name': '{name}' is already a frame")
            seen.add(name)
            parent = fd.get("link")
            if parent == "base" and "base" in link_names:
                raise RobotFileError(
                    f"{where}, field 'link': 'base' is both the base frame O0 and the name of "
                    f"link {link_names.index('base') + 1}; rename that link"
                )
            if parent == "base":
                index = 0
            elif parent in link_names:
                index = link_names.index(parent) + 1
            else:
                hint = did_you_mean(str(parent), [str(n) for n in link_names])
                raise RobotFileError(
                    f"{where}, field 'link': '{str(parent)[:60]}' is not a link{hint}; "
                    'give a link\'s name or "base"'
                )
            text = fd.get("transform", "")
            factors = (
                () if text == "" else _constant_factors(text, params, f"{where}, field 'transform'")
            )
            frames.append(Frame(name, index, factors))
    mistakes.raise_any()
    return tuple(frames)


def _parse_link(
    i: int,
    ld: Mapping[str, Any],
    params: Mapping[str, sp.Symbol],
    joint_names: Mapping[str, int],
    source: str,
    names_before: Sequence[Any] = (),
) -> Link:
    name = ld.get("name", f"link{i}")
    if not isinstance(name, str) or not name:
        raise RobotFileError(f"{source}: link {i}, field 'name': must be a non-empty string")
    if name in names_before:
        raise RobotFileError(
            f"{source}: link {i}, field 'name': '{name[:60]}' is already a link's name"
        )
    where = f"{source}: link {i} '{name}'"
    mistakes = Mistakes()
    with mistakes.check():
        _check_keys(ld, LINK_KEYS, where)
    jn = ld["joint"]
    names = {**params, **{n: sp.Symbol(n, real=True) for n in joint_names}}

    joint = factors = None
    with mistakes.check():
        factors, joint = _parse_joint_transform(ld, jn, names, joint_names, where)
    mass = com = inertia = None
    with mistakes.check():
        mass = _expr(ld.get("mass", 0.0), params, f"{where}, field 'mass'")
    with mistakes.check():
        com = _vector(ld.get("com", [0.0, 0.0, 0.0]), 3, params, f"{where}, field 'com'")
    with mistakes.check():
        inertia = _vector(ld.get("inertia", [0.0] * 6), 6, params, f"{where}, field 'inertia'")
    inertia_frame: tuple[Elementary, ...] = ()
    with mistakes.check():
        if "inertia_frame" in ld:
            inertia_frame = _constant_factors(
                ld["inertia_frame"], params, f"{where}, field 'inertia_frame'", rotations_only=True
            )
    limits = Limits()
    with mistakes.check():
        limits = _parse_limits(ld.get("limits", {}), f"{where}, field 'limits'")
    drive: dict[str, Any] = {}
    with mistakes.check():
        drive = _parse_drive(ld, params, where)
    with mistakes.check():
        label = ld.get("joint_name", "")
        if not isinstance(label, str):
            raise RobotFileError(f"{where}, field 'joint_name': must be a string")
        drive["label"] = label
    mistakes.raise_any()
    joint = replace(joint, **drive)
    return Link(name, joint, tuple(factors), mass, com, inertia, limits, inertia_frame)


def _parse_joint_transform(
    ld: Mapping[str, Any],
    jn: str,
    names: Mapping[str, sp.Expr],
    joint_names: Mapping[str, int],
    where: str,
) -> tuple[list[Elementary], Joint]:
    jsym = sp.Symbol(jn, real=True)
    given = [k for k in ("transform", "dh", "mdh") if k in ld]
    if len(given) != 1:
        raise RobotFileError(f"{where}: give exactly one of 'transform', 'dh' or 'mdh'")
    kind = given[0]
    axis = None
    if "axis" in ld:
        if kind != "transform":
            raise RobotFileError(f"{where}, field 'axis': goes with a 'transform' holding Ru or Tu")
        axis = _vector(ld["axis"], 3, {}, f"{where}, field 'axis'")
    if kind == "transform":
        if not isinstance(ld["transform"], str):
            raise RobotFileError(f"{where}, field 'transform': must be a string")
        try:
            factors = parse_transform(ld["transform"], names, axis=axis)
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
    at, turn = holders[0], factors[holders[0]]
    spelled = [] if axis is None else axis_factors(turn.kind, axis, turn.value)
    if len(spelled) == 5 and factors[max(0, at - 2) : at + 3] == spelled:  # the joint's Ru/Tu
        joint = replace(joint, direction=tuple(axis))
    return factors, joint


def _parse_drive(ld: Mapping[str, Any], params: Mapping[str, sp.Symbol], where: str) -> dict:
    """Friction, rotor inertia and gear ratio of a link's joint, as Joint fields."""
    out: dict[str, sp.Expr] = {}
    friction = ld.get("friction", {})
    if not isinstance(friction, dict):
        raise RobotFileError(f"{where}, field 'friction': must be a table {{viscous, coulomb}}")
    _check_keys(friction, FRICTION_KEYS, f"{where}, field 'friction'")
    for key in FRICTION_KEYS & set(friction):
        out[key] = _expr(friction[key], params, f"{where}, field 'friction.{key}'")
    for key in ("armature", "gear_ratio"):
        if key in ld:
            out[key] = _expr(ld[key], params, f"{where}, field '{key}'")
    return out


def _joint_from_factor(name: str, position: int, factor: Elementary, where: str) -> Joint:
    q = sp.Symbol(name, real=True)
    value = sp.expand(factor.value)
    sign = value.coeff(q, 1)
    offset = sp.simplify(value - sign * q)
    if q in offset.free_symbols or sign not in (1, -1):
        raise RobotFileError(
            f"{where}: the joint variable must enter as {name}, -{name} or {name} + offset; "
            f"got {str(factor)[:80]}"
        )
    kind = "revolute" if factor.kind == "R" else "prismatic"
    return Joint(name, kind, factor.axis, position, int(sign), offset)


def _parse_limits(table: Any, where: str) -> Limits:
    if not isinstance(table, dict):
        raise RobotFileError(f"{where}: must be a table {{lower, upper, velocity, force}}")
    _check_keys(table, LIMIT_KEYS, where)
    vals: dict[str, float] = {}
    for k, v in table.items():
        if isinstance(v, bool) or not isinstance(v, int | float):
            raise RobotFileError(f"{where}.{k}: must be a finite number, got {v!r:.40}")
        try:
            number = float(v)
        except OverflowError:
            number = math.inf
        if not math.isfinite(number):
            raise RobotFileError(f"{where}.{k}: must be a finite number, got {v!r:.40}")
        vals[k] = number
    for k in ("velocity", "force"):
        if k in vals and vals[k] <= 0:
            raise RobotFileError(f"{where}.{k}: must be positive, got {vals[k]}")
    if "lower" in vals and "upper" in vals and vals["lower"] >= vals["upper"]:
        raise RobotFileError(
            f"{where}: lower ({vals['lower']}) must be below upper ({vals['upper']})"
        )
    return Limits(**vals)
