"""Reading MJCF: the chain of a MuJoCo model file as a :class:`~robomodel.description.robot.Robot`.

The file is read by MuJoCo's own compiler (the ``mujoco`` package, ``MjSpec`` then
``compile``): default classes, ``childclass``, ``<include>``, ``<frame>``, every orientation
(``quat``, ``axisangle``, ``euler`` with ``eulerseq``, ``xyaxes``, ``zaxis``), degrees or
radians and ``fullinertia`` mean here exactly what they mean to MuJoCo. The chain is then
taken from the compiled model (:mod:`robomodel.description.mjcf_chain`): bodies are links,
``base`` (default the world) to ``tip`` (default the end of the only chain).

Meshes are not needed where every carried body has an explicit ``<inertial>``: geoms whose
mesh file is missing are dropped before compiling (they are pictures and contact shapes);
where a body's inertia would come from such a mesh, one line names the body and the file.

Numbers are checked as written before MuJoCo reads them, every mistake in one run: ASCII
decimals only (``float`` would take ``'١'``), finite, and within the magnitudes robomodel's
products keep (:func:`~robomodel.description.validation.magnitude_problem`).

Examples
--------
>>> from robomodel.description.mjcf import parse_mjcf
>>> robot = parse_mjcf('''<mujoco model="arm">
...   <compiler angle="degree"/>
...   <worldbody><body name="upper" pos="0 0 0.1">
...     <joint name="shoulder" axis="0 0 1" damping="0.5" armature="0.01" range="-90 90"/>
...     <inertial pos="0.25 0 0" mass="2" diaginertia="0.001 0.04 0.04"/>
...     <body name="hand" pos="0.5 0 0" euler="0 0 90"/>
...   </body></worldbody></mujoco>''', tip="hand")
>>> [str(f) for f in robot.links[0].transform], [str(f) for f in robot.tool_transform]
(['Tz(0.1)', 'Rz(q1)'], ['Tx(0.5)', 'Rz(pi/2)'])
>>> j = robot.joints[0]
>>> j.label, float(j.viscous), float(j.armature), robot.links[0].limits.upper
('shoulder', 0.5, 0.01, 1.5707963267948966)
"""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from pathlib import Path

from robomodel.description.mjcf_chain import MAX_BODIES, chain_from_model
from robomodel.description.robot import Robot
from robomodel.description.validation import Mistakes, RobotFileError, magnitude_problem

__all__ = ["read_mjcf", "parse_mjcf", "is_mjcf", "compiled_mjcf", "MAX_BODIES"]

_DECIMAL = re.compile(r"[+-]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?")
"""A number as MJCF writes one: ASCII digits, an optional point and exponent."""

_NUMERIC = {
    "pos", "quat", "axisangle", "euler", "xyaxes", "zaxis", "axis", "ref", "mass",
    "diaginertia", "fullinertia", "armature", "damping", "frictionloss", "stiffness",
    "springref", "gravity", "gear", "gravcomp",
}  # fmt: skip
"""Attributes that enter the model's products: decimals within the magnitude rule."""
_LIMITS = {"range", "ctrlrange", "forcerange", "actuatorfrcrange"}
"""Attributes that bound a value: decimals, any finite size (files write ±1e300 for none)."""
_CHECKED = (
    "body", "frame", "joint", "inertial", "geom", "site", "option",
    "motor", "general", "position", "velocity", "intvelocity", "damper", "cylinder", "muscle",
)  # fmt: skip

MAX_BYTES = 50_000_000
"""The largest MJCF file read (a 2 000-body arm file is about 1 MB)."""


def is_mjcf(path: str | Path) -> bool:
    """Whether ``path`` names an MJCF file: an ``.xml`` or ``.mjcf`` whose root is ``<mujoco>``."""
    path = Path(path)
    if path.suffix.lower() == ".mjcf":
        return True
    if path.suffix.lower() != ".xml":
        return False
    try:
        with path.open("rb") as handle:
            head = handle.read(4096)
    except OSError:
        return True  # read_mjcf says why it cannot be read
    return b"<mujoco" in head or b"<robot" not in head


def read_mjcf(path: str | Path, *, base: str | None = None, tip: str | None = None) -> Robot:
    """Read the chain ``base`` → ``tip`` of an MJCF file.

    Parameters
    ----------
    path
        The ``.xml`` file; ``<include>`` files and meshes are found relative to it, as MuJoCo
        finds them.
    base, tip
        Body names; default the world and the end of the only chain.

    Raises
    ------
    RobotFileError
        One message per mistake, each naming the file, the element and the attribute.
    """
    path = Path(path)
    try:
        size = path.stat().st_size
        if size > MAX_BYTES:
            raise RobotFileError(
                f"{path.name}: {size:,} bytes; robomodel reads MJCF files of at most "
                f"{MAX_BYTES:,} bytes"
            )
        text = path.read_bytes()
    except OSError as exc:
        raise RobotFileError(f"{path.name}: cannot read: {exc.strerror or exc}") from None
    check_numbers(text, path.name, folder=path.parent)
    mujoco = _mujoco()
    try:
        spec = mujoco.MjSpec.from_file(str(path))
    except ValueError as exc:
        raise RobotFileError(f"{path.name}: {_mujoco_message(exc)}") from None
    return _robot(spec, path.parent, path.name, base, tip)


def parse_mjcf(
    text: str | bytes, *, base: str | None = None, tip: str | None = None, source: str = "<mjcf>"
) -> Robot:
    """Read the chain ``base`` → ``tip`` of MJCF text; see :func:`read_mjcf`.

    ``<include>`` and mesh files are looked for in the working folder.
    """
    data = text.encode() if isinstance(text, str) else text
    check_numbers(data, source, folder=Path.cwd())
    mujoco = _mujoco()
    try:
        spec = mujoco.MjSpec.from_string(data.decode("utf-8-sig"))
    except (ValueError, UnicodeDecodeError) as exc:
        raise RobotFileError(f"{source}: {_mujoco_message(exc)}") from None
    return _robot(spec, Path.cwd(), source, base, tip)


def compiled_mjcf(path: str | Path):
    """``(model, missing)``: the file compiled by MuJoCo as :func:`read_mjcf` compiles it
    (files that are not there dropped first), and the mesh files it names that are missing.

    For what the model shows (its meshes, :mod:`robomodel.description.visuals`); the numbers
    are not checked here (:func:`read_mjcf` does). Raises :class:`RobotFileError`.
    """
    path = Path(path)
    mujoco = _mujoco()
    try:
        spec = mujoco.MjSpec.from_file(str(path))
    except ValueError as exc:
        raise RobotFileError(f"{path.name}: {_mujoco_message(exc)}") from None
    missing = [m.file for m in spec.meshes if _missing(path.parent, spec.meshdir, m.file)]
    _drop_missing_files(spec, path.parent)
    try:
        return spec.compile(), missing
    except ValueError as exc:
        raise RobotFileError(f"{path.name}: {_mujoco_message(exc)}") from None


def check_numbers(data: bytes, source: str, *, folder: Path, seen: set | None = None) -> None:
    """Every numeric attribute of the file (and of the files it includes) checked as written.

    Raises
    ------
    RobotFileError
        With one line per attribute that is not a list of ASCII decimals within the limits.
    """
    try:
        root = ET.fromstring(data)
    except ET.ParseError as exc:
        raise RobotFileError(f"{source}: not valid XML: {exc}") from None
    if root.tag != "mujoco":
        raise RobotFileError(f"{source}: the root element is <{root.tag[:40]}>, not <mujoco>")
    count = sum(1 for el in root.iter("body"))
    if count > MAX_BODIES:
        raise RobotFileError(
            f"{source}: {count:,} bodies; robomodel reads at most {MAX_BODIES:,} (a serial "
            "arm and what it carries has tens)"
        )
    mistakes = Mistakes()
    seen = set() if seen is None else seen
    for el, body in _walk(root, None):
        if el.tag == "include" and el.get("file"):
            with mistakes.check():
                _check_include(folder / el.get("file"), source, folder, seen)
            continue
        if el.tag not in _CHECKED:
            continue
        for key, value in el.attrib.items():
            if key in _NUMERIC or key in _LIMITS:
                with mistakes.check():
                    _check_attribute(el, key, value, source, body)
    mistakes.raise_any()


def _check_include(path: Path, source: str, folder: Path, seen: set) -> None:
    if path.resolve() in seen:  # MuJoCo refuses a repeated include itself, with its line
        return
    seen.add(path.resolve())
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise RobotFileError(
            f"{source}: <include file='{path.name}'>: cannot read: {exc.strerror or exc}"
        ) from None
    check_numbers(data, path.name, folder=folder, seen=seen)


def _walk(root: ET.Element, body: str | None):
    """Every element with the name of the body it is in (``None`` outside bodies), without
    recursion: a file may nest bodies thousands deep."""
    stack = [(root, body)]
    while stack:
        el, body = stack.pop()
        yield el, body
        inner = el.get("name", body) if el.tag == "body" else body
        stack.extend((child, inner) for child in reversed(el))


def _check_attribute(el: ET.Element, key: str, value: str, source: str, body: str | None) -> None:
    name = el.get("name") or el.get("joint") or ""
    inside = f" of body {body!r}" if body and el.tag != "body" else ""
    where = f"{source}: <{el.tag}{f' {name!r}' if name else ''}>{inside} {key}"
    for part in value.split():
        if not _DECIMAL.fullmatch(part):
            raise RobotFileError(f"{where}: {part[:40]!r} is not a decimal number")
        number = float(part)
        if key in _LIMITS:
            if abs(number) == float("inf"):
                raise RobotFileError(f"{where}: {part[:40]!r} is not finite")
            continue
        problem = magnitude_problem(number)
        if problem is not None:
            raise RobotFileError(f"{where}: {problem}")


def _mujoco():
    import mujoco  # an optional extra: robomodel.core.extras names its pip install

    return mujoco


def _mujoco_message(exc: Exception) -> str:
    """MuJoCo's compiler message on one line: 'XML Error: …  Element 'joint', line 12'."""
    text = " ".join(str(exc).split())
    text = re.sub(r"^Error:\s*", "", text)
    return f"MuJoCo's compiler: {text}"[:400]


def _robot(spec, folder: Path, source: str, base: str | None, tip: str | None) -> Robot:
    """Compile ``spec`` without its missing files, and take the chain from the model."""
    unknown = _drop_missing_files(spec, folder)
    try:
        model = spec.compile()
    except ValueError as exc:
        raise RobotFileError(f"{source}: {_mujoco_message(exc)}") from None
    name = spec.modelname or Path(source).stem
    return chain_from_model(model, base=base, tip=tip, name=name, source=source, unknown=unknown)


def _missing(folder: Path, subfolder: str, file: str) -> bool:
    """Whether ``file`` is named and not found where MuJoCo looks for it."""
    if not file:
        return False
    path = Path(file)
    return not (path if path.is_absolute() else folder / subfolder / path).is_file()


def _drop_missing_files(spec, folder: Path) -> dict[str, str]:
    """Remove what names a file that is not there; return ``body → why its inertia is unknown``.

    Geoms of a missing mesh are pictures and contact shapes where the body has an explicit
    ``<inertial>``; a body without one would take its inertia from them: it gets a
    placeholder here, and :func:`chain_from_model` refuses it if the chain carries it.
    """
    mujoco = _mujoco()
    missing = {
        m.name or Path(m.file).stem: m.file
        for m in spec.meshes
        if _missing(folder, spec.meshdir, m.file)
    }
    from_geoms = spec.compiler.inertiafromgeom == mujoco.mjtInertiaFromGeom.mjINERTIAFROMGEOM_TRUE
    unknown: dict[str, str] = {}
    for body in spec.bodies:
        # any geom sized from a missing mesh: a mesh, or a capsule or box fitted to one
        dropped = [g for g in body.geoms if g.meshname in missing]
        if not dropped:
            continue
        if from_geoms or not body.explicitinertial:
            mesh = dropped[0].meshname
            unknown[body.name] = (
                f"its inertia would come from mesh '{mesh}' (file '{missing[mesh]}'), which "
                "is missing: add the mesh file, or an <inertial> element to the body"
            )
            body.explicitinertial = True
            body.mass, body.inertia = 1.0, [1.0, 1.0, 1.0]  # a placeholder, never modelled
        for g in dropped:
            spec.delete(g)
    for mesh in [m for m in spec.meshes if (m.name or Path(m.file).stem) in missing]:
        spec.delete(mesh)
    gone = [t for t in spec.textures if _missing(folder, spec.texturedir, t.file)]
    names = {t.name for t in gone}
    for texture in gone:
        spec.delete(texture)
    for material in spec.materials:
        material.textures = ["" if t in names else t for t in material.textures]
    for hfield in [h for h in spec.hfields if _missing(folder, spec.meshdir, h.file)]:
        for body in spec.bodies:
            for g in [g for g in body.geoms if g.hfieldname == hfield.name]:
                spec.delete(g)
        spec.delete(hfield)
    for skin in [s for s in spec.skins if _missing(folder, spec.meshdir, s.file)]:
        spec.delete(skin)
    return unknown
