"""What a robot file says a robot looks like: the mesh files of its links and where they sit.

A view draws them; nothing else reads them. They are kept apart from
:class:`~robomodel.description.robot.Robot` (:func:`visuals` returns a :class:`Visuals` of
its own), so no model, kernel or cache key depends on a picture.

- **URDF**: each ``<link>``'s ``<visual><geometry><mesh filename scale>`` and its
  ``<origin xyz rpy>`` (and, as a fallback the loader may take where a visual's format cannot
  be read, the ``<collision>`` meshes). ``package://PKG/rest`` is looked for below the URDF's
  folder and each folder above it (``rest``, or ``PKG/rest`` inside it), ``file://`` is a
  path, anything else is relative to the URDF's folder.
- **MJCF**: MuJoCo's compiler reads the meshes (STL, OBJ, MSH) as it reads the file
  (:func:`robomodel.description.mjcf.compiled_mjcf`): each geom of type ``mesh`` gives its
  vertices and faces as MuJoCo holds them (scaled, in the geom's frame) and the geom's
  ``pos``/``quat`` in its body. Geoms that collide with nothing (``contype = conaffinity =
  0``, the usual visual class) are taken where a body has any; else every mesh geom.

Each part is placed on the robot's link that carries it: link ``i`` (``1..n``) when the
URDF link (MJCF body) is the chain's link ``i``, the link a named frame is fixed to when it
is one of the robot's :class:`~robomodel.description.robot.Frame` (fixed links, locked
branches, welded bodies), ``0`` (the base frame ``O_0``) for the chain's base. Parts of the
file above the base are not drawn.

Examples
--------
>>> from robomodel.description.robot_file import load_robot
>>> v = visuals("mp5", load_robot("mp5"))
>>> v.parts, v.note
((), 'a robot file (TOML) names no meshes')
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from robomodel.description.robot import Robot
from robomodel.description.spatial import elementary

__all__ = [
    "MESH_FORMATS",
    "Visual",
    "Visuals",
    "link_placements",
    "remember_file",
    "resolve_mesh",
    "robot_file",
    "visuals",
]

MESH_FORMATS = (".stl", ".obj", ".dae", ".glb", ".gltf", ".ply", ".off")
"""Mesh file suffixes a view reads (through trimesh; DAE also needs pycollada)."""


_FILES: dict[str, Path] = {}
"""``Robot.source`` (a file's name) → the file it was read from, as last loaded here."""


def remember_file(source: str, path: str | Path) -> None:
    """Note that the robot named ``source`` was read from ``path`` (``load_robot`` does)."""
    _FILES[source] = Path(path).resolve()


def robot_file(robot: Robot) -> Path | None:
    """The URDF or MJCF file ``robot`` was read from in this process, if it was one."""
    path = _FILES.get(robot.source or "")
    return path if path is not None and path.is_file() else None


@dataclass(frozen=True)
class Visual:
    """One mesh of a link, placed in that link's frame.

    Attributes
    ----------
    link : int
        The robot's link that carries it: ``1..n``, or ``0`` for the base frame ``O_0``.
    part : str
        The URDF link or MJCF body it belongs to.
    file : pathlib.Path or None
        The mesh file; ``None`` where the vertices are given (MJCF).
    placement : ndarray, shape (4, 4)
        The mesh's frame in the link's frame (rigid; m).
    scale : tuple of float
        Per-axis scale of the file's coordinates (URDF ``scale``), applied before placing.
    role : str
        ``"visual"`` or ``"collision"`` (URDF; a fallback for a visual that cannot be read).
    vertices : ndarray, shape (V, 3), optional
        The mesh's vertices in its frame, m (MJCF: as MuJoCo compiled them).
    faces : ndarray, shape (F, 3), optional
        Triangles, indices into ``vertices``.
    """

    link: int
    part: str
    file: Path | None
    placement: np.ndarray
    scale: tuple[float, float, float] = (1.0, 1.0, 1.0)
    role: str = "visual"
    vertices: np.ndarray | None = None
    faces: np.ndarray | None = None


@dataclass(frozen=True)
class Visuals:
    """The meshes a robot file names for the robot's chain.

    Attributes
    ----------
    parts : tuple of Visual
        The meshes found (their files exist), base to tip.
    missing : tuple of str
        Mesh files named but not found, as written.
    note : str
        What was read, or why nothing was, for the page to say.
    """

    parts: tuple[Visual, ...] = ()
    missing: tuple[str, ...] = ()
    note: str = ""


def link_placements(robot: Robot, base: str | None = None) -> dict[str, tuple[int, np.ndarray]]:
    """Where each named part of the robot sits: ``name → (link 0..n, 4x4 in that link)``.

    The chain's links are themselves (the identity in link ``i``), each named frame (a
    URDF fixed link, an MJCF welded body) its parent link and its constant transform;
    ``base``, when given, is the base frame.
    """
    out: dict[str, tuple[int, np.ndarray]] = {}
    if base is not None:
        out[base] = (0, np.eye(4))
    for frame in robot.frames:
        m = np.eye(4)
        for f in frame.transform:
            m = m @ elementary(f.kind, f.axis, float(f.value))
        out[frame.name] = (frame.parent, m)
    for i, link in enumerate(robot.links, start=1):
        out[link.name] = (i, np.eye(4))
    return out


def resolve_mesh(filename: str, folder: Path) -> Path | None:
    """The file a URDF's mesh ``filename`` names, found from the URDF's ``folder``; or None."""
    if filename.startswith("file://"):
        path = Path(filename[len("file://") :])
        return path if path.is_file() else None
    if filename.startswith("package://"):
        package, _, rest = filename[len("package://") :].partition("/")
        for above in [folder, *folder.parents]:
            for candidate in (above / rest, above / package / rest):
                if rest and candidate.is_file():
                    return candidate
            if above.name == package:
                break
        return None
    path = Path(filename)
    path = path if path.is_absolute() else folder / path
    return path if path.is_file() else None


def _rpy_matrix(xyz: list[float], rpy: list[float]) -> np.ndarray:
    """URDF's ``<origin>``: ``T(xyz) Rz(yaw) Ry(pitch) Rx(roll)``."""
    r, p, y = rpy
    cr, sr, cp, sp_ = math.cos(r), math.sin(r), math.cos(p), math.sin(p)
    cy, sy = math.cos(y), math.sin(y)
    m = np.eye(4)
    m[:3, :3] = [
        [cy * cp, cy * sp_ * sr - sy * cr, cy * sp_ * cr + sy * sr],
        [sy * cp, sy * sp_ * sr + cy * cr, sy * sp_ * cr - cy * sr],
        [-sp_, cp * sr, cp * cr],
    ]
    m[:3, 3] = xyz
    return m


def _floats(text: str | None, count: int, default: float) -> list[float]:
    try:
        values = [float(v) for v in (text or "").split()]
    except ValueError:
        values = []
    return values if len(values) == count and all(map(math.isfinite, values)) else [default] * count


def _urdf_base(root: ET.Element, robot: Robot) -> str | None:
    """The chain's base link: above link 1 through the fixed links the robot holds as frames."""
    parent: dict[str, str] = {}
    for j in root.findall("joint"):
        child, up = j.find("child"), j.find("parent")
        if child is not None and up is not None:
            parent[child.get("link", "")] = up.get("link", "")
    frames = {f.name for f in robot.frames}
    link = parent.get(robot.links[0].name)
    while link is not None and link in frames:
        link = parent.get(link)
    return link


def _urdf_visuals(path: Path, robot: Robot) -> Visuals:
    try:
        root = ET.parse(path).getroot()
    except (OSError, ET.ParseError) as exc:
        return Visuals(note=f"meshes not read: {path.name}: {exc}")
    places = link_placements(robot, _urdf_base(root, robot))
    parts: list[Visual] = []
    missing: list[str] = []
    named = 0
    for link in root.findall("link"):
        name = link.get("name", "")
        if name not in places:
            continue
        owner, frame = places[name]
        for role in ("visual", "collision"):
            for el in link.findall(role):
                mesh = el.find("geometry/mesh")
                if mesh is None or not mesh.get("filename"):
                    continue
                named += role == "visual"
                filename = mesh.get("filename", "")
                file = resolve_mesh(filename, path.parent)
                if file is None:
                    if role == "visual":
                        missing.append(filename)
                    continue
                origin = el.find("origin")
                xyz = _floats(origin.get("xyz") if origin is not None else None, 3, 0.0)
                rpy = _floats(origin.get("rpy") if origin is not None else None, 3, 0.0)
                scale = _floats(mesh.get("scale"), 3, 1.0)
                parts.append(
                    Visual(owner, name, file, frame @ _rpy_matrix(xyz, rpy), tuple(scale), role)
                )
    found = sum(p.role == "visual" for p in parts)
    note = f"{found} of {named} visual meshes found" if named else "the URDF names no meshes"
    if missing:
        note += f" ({len(missing)} missing, e.g. {missing[0][:120]})"
    return Visuals(tuple(parts), tuple(missing), note)


def _quat_matrix(pos: np.ndarray, quat: np.ndarray) -> np.ndarray:
    w, x, y, z = quat / np.linalg.norm(quat)
    m = np.eye(4)
    m[:3, :3] = [
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ]
    m[:3, 3] = pos
    return m


def _mjcf_visuals(path: Path, robot: Robot) -> Visuals:
    from robomodel.core.errors import Error
    from robomodel.description.mjcf import compiled_mjcf

    try:
        model, missing = compiled_mjcf(path)
    except Error as exc:
        return Visuals(note=f"meshes not read: {exc}")
    import mujoco

    body = [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, b) or "" for b in range(model.nbody)]
    places = link_placements(robot, "world")
    # the base: the body above link 1, through the welded bodies the robot holds as frames
    frames = {f.name for f in robot.frames}
    ids = {name: b for b, name in enumerate(body)}
    b = int(model.body_parentid[ids[robot.links[0].name]]) if robot.links[0].name in ids else 0
    while b > 0 and body[b] in frames:
        b = int(model.body_parentid[b])
    places[body[b]] = (0, np.eye(4))
    meshes = [g for g in range(model.ngeom) if model.geom_type[g] == mujoco.mjtGeom.mjGEOM_MESH]
    quiet = {g for g in meshes if model.geom_contype[g] == 0 and model.geom_conaffinity[g] == 0}
    parts: list[Visual] = []
    for g in meshes:
        b = int(model.geom_bodyid[g])
        if body[b] not in places:
            continue
        if g not in quiet and any(int(model.geom_bodyid[h]) == b for h in quiet):
            continue  # the body has visual-only geoms: this one is its collision shape
        owner, frame = places[body[b]]
        m = int(model.geom_dataid[g])
        v0, nv = int(model.mesh_vertadr[m]), int(model.mesh_vertnum[m])
        f0, nf = int(model.mesh_faceadr[m]), int(model.mesh_facenum[m])
        placement = frame @ _quat_matrix(model.geom_pos[g], model.geom_quat[g])
        parts.append(
            Visual(
                owner,
                body[b],
                None,
                placement,
                vertices=np.array(model.mesh_vert[v0 : v0 + nv], dtype=float),
                faces=np.array(model.mesh_face[f0 : f0 + nf], dtype=np.int64),
            )
        )
    note = f"{len(parts)} meshes (read by MuJoCo's compiler)" if parts else "no meshes"
    if missing:
        note += f"; {len(missing)} mesh files missing, e.g. {missing[0][:120]}"
    return Visuals(tuple(parts), tuple(missing), note)


def visuals(path: str | Path | None, robot: Robot) -> Visuals:
    """The meshes the robot file at ``path`` names for ``robot``'s chain.

    Parameters
    ----------
    path
        The URDF or MJCF file ``robot`` was read from (a TOML file or a catalog name names
        no meshes; ``None``: unknown).
    robot
        The chain read from it (its link and frame names place the meshes).

    Returns
    -------
    Visuals
        Never raises for a file that cannot be read or a mesh that is missing: the note says.
    """
    if path is None:
        return Visuals(note="the robot file's folder is not known: no meshes looked for")
    path = Path(path)
    if not path.is_file():
        return Visuals(note="a robot file (TOML) names no meshes")
    from robomodel.description.mjcf import is_mjcf

    if is_mjcf(path):
        return _mjcf_visuals(path, robot)
    if path.suffix.lower() in (".urdf", ".xml"):
        return _urdf_visuals(path, robot)
    return Visuals(note="a robot file (TOML) names no meshes")
