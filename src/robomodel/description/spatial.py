"""The constant numeric data of a serial chain, for the recursive (Newton–Euler,
articulated-body) algorithms: per body the constant transforms around its joint, the joint's
motion subspace and the spatial inertia, plus the gravity vector.

It is computed from a :class:`~robomodel.description.robot.Robot` alone, with every parameter
numeric, and shared by the numeric oracle :mod:`robomodel.numeric.newton_euler_numeric` and the
symbolic passes :mod:`robomodel.symbolic.newton_euler` and
:mod:`robomodel.symbolic.articulated_body`.

Conventions: ``A_{i-1,i}`` maps coordinates in ``O_i`` to ``O_{i-1}`` (as in
:mod:`robomodel.symbolic.kinematics`); spatial vectors are ``(ω, v)``, angular first, as in
Featherstone's *Rigid Body Dynamics Algorithms* (2008). Lengths in m, angles in rad.

Examples
--------
>>> from robomodel.description.robot_file import load_robot
>>> robot = load_robot("mp5")
>>> chain = bodies(robot)
>>> len(chain), chain[2].kind, "xyz"[chain[2].axis]  # the lift: Tx(q3), along its own x
(5, 'T', 'x')
>>> chain[2].motion.tolist()  # S = (0, v): a unit velocity along the joint axis, in O_3
[0.0, 0.0, 0.0, 1.0, 0.0, 0.0]
>>> gravity(robot).tolist()  # m/s², in O_0
[0.0, 0.0, -9.81]
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import sympy as sp

from robomodel.description.robot import Elementary, Robot

__all__ = [
    "Body",
    "bodies",
    "combined_inertia",
    "elementary",
    "fixed_placements",
    "gravity",
    "motion_transform",
    "skew",
]

_AXES = {"x": 0, "y": 1, "z": 2}


def elementary(kind: str, axis: str, value: float) -> np.ndarray:
    """The numeric 4x4 homogeneous matrix of one elementary transform.

    Parameters
    ----------
    kind : {"R", "T"}
        A rotation or a translation (shift).
    axis : {"x", "y", "z"}
        The coordinate axis it is about or along.
    value
        The angle (rad) for ``"R"``, the distance (m) for ``"T"``.

    Returns
    -------
    numpy.ndarray, shape (4, 4)

    Examples
    --------
    >>> elementary("T", "y", 0.5)[:3, 3].tolist()
    [0.0, 0.5, 0.0]
    >>> elementary("R", "z", np.pi / 2)[:3, :3].round(12).tolist()  # x -> y, y -> -x
    [[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]
    """
    m = np.eye(4)
    k = _AXES[axis]
    if kind == "T":
        m[k, 3] = value
        return m
    c, s = np.cos(value), np.sin(value)
    i, j = [(1, 2), (2, 0), (0, 1)][k]
    m[i, i] = m[j, j] = c
    m[i, j], m[j, i] = -s, s
    return m


def combined_inertia(
    parts: list[tuple[float, np.ndarray, np.ndarray]],
) -> tuple[float, np.ndarray, np.ndarray]:
    """Rigid bodies joined into one: total mass, centre of mass, inertia about it.

    Parameters
    ----------
    parts
        Each body's mass (kg), centre of mass (3,) (m) and inertia tensor (3, 3) about its
        centre of mass (kg·m²), all in the axes of one frame.

    Returns
    -------
    mass, centre (3,), inertia (3, 3)
        The inertia by the parallel-axis theorem; the centre is the origin when the mass is 0.

    Examples
    --------
    >>> rod = [(1.0, np.array([x, 0.0, 0.0]), np.zeros((3, 3))) for x in (-1.0, 1.0)]
    >>> m, c, i = combined_inertia(rod)
    >>> m, c.tolist(), np.diag(i).tolist()
    (2.0, [0.0, 0.0, 0.0], [0.0, 2.0, 2.0])
    """
    total = sum(m for m, _, _ in parts)
    first = sum((m * np.asarray(c, dtype=float) for m, c, _ in parts), np.zeros(3))
    com = first / total if total > 0 else np.zeros(3)
    inertia = np.zeros((3, 3))
    for m, c, tensor in parts:
        d = np.asarray(c, dtype=float) - com
        inertia += tensor + m * (d @ d * np.eye(3) - np.outer(d, d))
    return float(total), com, inertia


def skew(v: np.ndarray) -> np.ndarray:
    """The cross-product matrix ``[v]×`` (3, 3) of a vector ``v`` (3,): ``[v]× w = v × w``."""
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def motion_transform(transform: np.ndarray) -> np.ndarray:
    """The 6x6 ``X`` that takes a spatial velocity from ``O_{i-1}`` to ``O_i`` coordinates.

    Parameters
    ----------
    transform : numpy.ndarray, shape (4, 4)
        ``A_{i-1,i} = [R p; 0 1]`` (p in m), mapping ``O_i`` coordinates to ``O_{i-1}``.

    Returns
    -------
    numpy.ndarray, shape (6, 6)
        ``X`` with ``ω_i = Rᵀ ω``, ``v_i = Rᵀ (v + ω × p)``: ``[[Rᵀ, 0], [-Rᵀ [p]×, Rᵀ]]``.
        Its transpose takes a spatial force (n, f) from ``O_i`` back to ``O_{i-1}``.
    """
    rot, pos = transform[:3, :3], transform[:3, 3]
    x = np.zeros((6, 6))
    x[:3, :3] = x[3:, 3:] = rot.T
    x[3:, :3] = -rot.T @ skew(pos)
    return x


def _number(expr: sp.Expr, what: str) -> float:
    value = sp.sympify(expr)
    if value.free_symbols:
        names = ", ".join(sorted(map(str, value.free_symbols)))
        raise ValueError(f"{what} is symbolic ({names}); give the parameters values")
    return float(value)


@dataclass(frozen=True)
class Body:
    """The constant data of one link ``i`` and its joint.

    The link's transition matrix is ``A_{i-1,i}(q_i) = before · E(sign · q_i) · after``, with
    ``E`` the joint's own elementary motion (:func:`elementary` of ``kind`` about or along
    ``axis``).

    Attributes
    ----------
    before : numpy.ndarray, shape (4, 4)
        The constant factors left of the joint, times the joint's constant offset motion
        (a motion about the joint's own axis, so it commutes with the joint); m.
    after : numpy.ndarray, shape (4, 4)
        The constant factors right of the joint: from the joint frame to ``O_i``; m.
    kind : {"R", "T"}
        Revolute or prismatic.
    axis : int
        The joint's coordinate axis: 0, 1, 2 for x, y, z.
    sign : float
        ±1, the sign of ``q_i`` in the joint's factor.
    motion : numpy.ndarray, shape (6,)
        The motion subspace ``S_i`` in ``O_i``: the spatial velocity (``(ω, v)``, rad/s and
        m/s) of link i relative to link i-1 at ``q̇_i = 1``.
    inertia : numpy.ndarray, shape (6, 6)
        The spatial inertia ``[[Ī, m [c]×], [m [c]×ᵀ, m 1]]`` about ``O_i``'s origin in
        ``O_i`` coordinates: kg·m², kg·m and kg, with ``Ī = I_c + m [c]× [c]×ᵀ`` the
        rotational inertia about the origin (the parallel-axis theorem), ``c`` the centre of
        mass (m) and ``I_c`` the inertia about it.
    """

    before: np.ndarray
    after: np.ndarray
    kind: str
    axis: int
    sign: float
    motion: np.ndarray
    inertia: np.ndarray


def bodies(robot: Robot) -> tuple[Body, ...]:
    """The constant data of every link of ``robot``, base to tip.

    Parameters
    ----------
    robot
        A description with every parameter numeric.

    Returns
    -------
    tuple of Body
        One per link (n entries).

    Raises
    ------
    ValueError
        A parameter is still symbolic (the message names the link, the quantity and the
        symbols).
    """
    r = robot.resolved()
    out = []
    for link in r.links:
        j = link.joint

        def product(factors: tuple[Elementary, ...], what: str, link=link) -> np.ndarray:
            m = np.eye(4)
            for f in factors:
                m = m @ elementary(f.kind, f.axis, _number(f.value, f"{link.name}: {what}"))
            return m

        kind = "R" if j.kind == "revolute" else "T"
        offset = elementary(kind, j.axis, _number(j.offset, f"{link.name}: joint offset"))
        before = product(link.transform[: j.position], "transform") @ offset
        after = product(link.transform[j.position + 1 :], "transform")
        rot, trans = after[:3, :3], after[:3, 3]
        direction = rot.T @ (j.sign * np.eye(3)[_AXES[j.axis]])
        motion = np.zeros(6)
        if kind == "R":
            on_axis = -rot.T @ trans
            motion[:3] = direction
            motion[3:] = np.cross(on_axis, direction)
        else:
            motion[3:] = direction
        m = _number(link.mass, f"{link.name}: mass")
        c = np.array([_number(v, f"{link.name}: com") for v in link.com])
        ic = np.array(
            [
                [_number(v, f"{link.name}: inertia") for v in row]
                for row in link.inertia_matrix.tolist()
            ]
        )
        cx = skew(c)
        inertia = np.zeros((6, 6))
        inertia[:3, :3] = ic + m * cx @ cx.T
        inertia[:3, 3:] = m * cx
        inertia[3:, :3] = m * cx.T
        inertia[3:, 3:] = m * np.eye(3)
        out.append(Body(before, after, kind, _AXES[j.axis], float(j.sign), motion, inertia))
    return tuple(out)


def gravity(robot: Robot) -> np.ndarray:
    """The gravitational acceleration ``g`` (3,) in ``O_0``, m/s².

    Raises
    ------
    ValueError
        A component is still symbolic.
    """
    return np.array([_number(g, "gravity") for g in robot.resolved().gravity])


def fixed_placements(robot: Robot) -> dict[str, tuple[int, np.ndarray]]:
    """The named frames and the tool frame, each fixed to a link: name -> (link, 4x4).

    The link is ``1..n`` (``0`` is the base ``O_0``); the matrix maps coordinates in the named
    frame to the link's frame (m). The tool frame is listed as ``"tool"`` unless a named
    frame has that name.

    Raises
    ------
    ValueError
        A parameter is still symbolic.
    """
    r = robot.resolved()

    def product(factors, what: str) -> np.ndarray:
        m = np.eye(4)
        for f in factors:
            m = m @ elementary(f.kind, f.axis, _number(f.value, what))
        return m

    out = {f.name: (f.parent, product(f.transform, f"frame {f.name}")) for f in r.frames}
    if r.tool_transform:
        tool = product(r.tool_transform, "tool")
    else:
        tool = np.eye(4)
        tool[:3, 3] = [_number(v, "tool") for v in r.tool]
    out.setdefault("tool", (r.dof, tool))
    return out
