"""The meshes a view draws: the files a URDF or MJCF names, read and made small enough.

:func:`link_meshes` reads what :func:`robomodel.description.visuals.visuals` found: URDF
mesh files with trimesh (STL, OBJ, PLY, OFF, glTF; DAE where pycollada is installed), MJCF
meshes as MuJoCo compiled them. A part whose visual file cannot be read (a DAE without
pycollada) is drawn from its URDF ``<collision>`` mesh where it has one, and the note says
so. Meshes over :data:`MAX_TRIANGLES` in all are thinned by **vertex clustering**
(:func:`decimate`: vertices snapped to a grid, each cell's vertices merged at their mean,
triangles that collapse dropped; numpy alone, deterministic): trimesh's own
``simplify_quadric_decimation`` needs another package (fast-simplification) and keeps shape
better, but a view needs a recognisable arm within a page of ~10 MB, not a measurement.

Examples
--------
>>> import numpy as np
>>> v = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1e-4, 0, 0]], dtype=float)
>>> f = np.array([[0, 1, 2], [0, 3, 2]])
>>> vv, ff = decimate(v, f, 1)
>>> len(ff), len(vv)
(1, 3)
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from robomodel.description.robot import Robot
from robomodel.description.visuals import Visual, robot_file, visuals

__all__ = ["MAX_TRIANGLES", "SceneMesh", "decimate", "link_meshes"]

MAX_TRIANGLES = 150_000
"""Most triangles of all a robot's meshes on one page: ~24 bytes each in the page (float32
vertices and uint32 faces as base64), ~3.6 MB; with three.js (0.75 MB) and a 7-joint arm's
2 000 samples (~5 MB) a page stays under ~10 MB. Each mesh gets a share in proportion to
its own count."""


@dataclass(frozen=True)
class SceneMesh:
    """One mesh, in its link's frame.

    Attributes
    ----------
    link : int
        The link carrying it, ``1..n``; ``0``: the base frame.
    part : str
        The URDF link or MJCF body.
    placement : ndarray, shape (4, 4)
        The mesh's frame in the link's frame; a vertex ``v`` is at
        ``A_0i @ placement @ [v, 1]`` in ``O_0`` (m).
    vertices : ndarray, shape (V, 3), float32
        m, scale applied.
    faces : ndarray, shape (F, 3), uint32
    source_triangles : int
        Its triangle count before :func:`decimate`.
    """

    link: int
    part: str
    placement: np.ndarray
    vertices: np.ndarray
    faces: np.ndarray
    source_triangles: int


def decimate(vertices: np.ndarray, faces: np.ndarray, most: int) -> tuple[np.ndarray, np.ndarray]:
    """At most ``most`` triangles of a mesh, by vertex clustering on ever coarser grids.

    Parameters
    ----------
    vertices : ndarray, shape (V, 3)
    faces : ndarray, shape (F, 3)
        Indices into ``vertices``.
    most
        The triangle budget (≥ 1).

    Returns
    -------
    vertices, faces
        Unchanged when within ``most``; otherwise the clustered mesh, its triangles in
        their original orientation, collapsed and repeated ones dropped.
    """
    vertices = np.asarray(vertices, dtype=float)
    faces = np.asarray(faces, dtype=np.int64)
    if len(faces) <= most or len(vertices) == 0:
        return vertices, faces
    lo = vertices.min(axis=0)
    span = float(np.ptp(vertices, axis=0).max()) or 1.0
    cells = 1024
    while True:
        keys = np.floor((vertices - lo) / (span / cells)).astype(np.int64)
        _, cluster = np.unique(keys, axis=0, return_inverse=True)
        cluster = cluster.ravel()
        count = np.bincount(cluster)
        merged = np.stack(
            [np.bincount(cluster, weights=vertices[:, c]) / count for c in range(3)], axis=1
        )
        f = cluster[faces]
        f = f[(f[:, 0] != f[:, 1]) & (f[:, 1] != f[:, 2]) & (f[:, 0] != f[:, 2])]
        _, first = np.unique(np.sort(f, axis=1), axis=0, return_index=True)
        f = f[np.sort(first)]
        if len(f) <= most or cells <= 2:
            used, index = np.unique(f, return_inverse=True)
            return merged[used], index.reshape(-1, 3)
        cells = max(2, int(cells / 1.4))


def _read(part: Visual) -> tuple[np.ndarray, np.ndarray]:
    """A visual's vertices (scaled) and faces: given (MJCF), or read by trimesh."""
    if part.vertices is not None and part.faces is not None:
        return part.vertices, part.faces
    import trimesh  # an optional extra: robomodel.core.extras names its pip install

    mesh = trimesh.load(str(part.file), force="mesh", process=False)
    vertices = np.asarray(mesh.vertices, dtype=float) * np.asarray(part.scale)
    return vertices, np.asarray(mesh.faces, dtype=np.int64)


def link_meshes(robot: Robot) -> tuple[tuple[SceneMesh, ...], str]:
    """The meshes of ``robot``'s file, placed on its links, and a note on what is drawn.

    Returns
    -------
    meshes : tuple of SceneMesh
        Empty where the file names none, none is found, or trimesh is missing.
    note : str
        For the page: what is drawn and why (``"links drawn as shapes: ..."`` without meshes).
    """
    from robomodel.core.extras import MissingExtra

    path = robot_file(robot)
    if path is None:
        toml = not str(robot.source or "").lower().endswith((".urdf", ".xml"))
        why = "a robot file (TOML) names no meshes" if toml else "its file was not loaded here"
        return (), f"links drawn as shapes ({why})"
    found = visuals(path, robot)
    if not found.parts:
        return (), f"links drawn as shapes ({found.note})"
    read: list[tuple[Visual, np.ndarray, np.ndarray]] = []
    failed: dict[str, str] = {}
    try:
        for part in found.parts:
            if part.role == "visual":
                try:
                    read.append((part, *_read(part)))
                except MissingExtra:
                    raise
                except Exception as exc:  # a third-party reader: any failure is "not drawn"
                    failed[part.part] = f"{part.file.name if part.file else part.part}: {exc}"
        done = {p.part for p, _, _ in read}
        fallback = [p for p in found.parts if p.role == "collision" and p.part not in done]
        for part in fallback:
            try:
                read.append((part, *_read(part)))
            except MissingExtra:
                raise
            except Exception as exc:
                failed.setdefault(part.part, str(exc))
    except MissingExtra as exc:
        return (), f"links drawn as shapes: {exc}"
    if not read:
        why = next(iter(failed.values()), "no mesh could be read")
        return (), f"links drawn as shapes (meshes not read: {why[:160]})"
    total = sum(len(f) for _, _, f in read)
    meshes = []
    for part, v, f in read:
        share = max(64, int(MAX_TRIANGLES * len(f) / max(total, 1)))
        vv, ff = decimate(v, f, min(share, MAX_TRIANGLES))
        meshes.append(
            SceneMesh(
                part.link,
                part.part,
                np.asarray(part.placement, dtype=float),
                vv.astype(np.float32),
                ff.astype(np.uint32),
                len(f),
            )
        )
    note = f"{len(meshes)} meshes drawn ({found.note})"
    collisions = sorted({p.part for p, _, _ in read if p.role == "collision"})
    if collisions:
        why = next(iter(failed.values()), "")[:120]
        note += f"; collision meshes for {len(collisions)} parts whose visual was not read ({why})"
    if total > MAX_TRIANGLES:
        kept = sum(len(m.faces) for m in meshes)
        note += f"; {total:,} triangles thinned to {kept:,} (vertex clustering)"
    return tuple(meshes), note
