"""Variants of a robot description: the same scheme with other parameters.

:func:`perturbed_robot` gives the robot a controller's model does not describe exactly (link
masses off by some percent, an unknown payload in the gripper), to show how robust a control
law is. Everything stays exact: a float factor is the decimal it prints as (``1.1`` is 11/10).

Examples
--------
>>> from robomodel.description.robot_file import load_robot
>>> robot = load_robot("mp5")
>>> heavier = perturbed_robot(robot, 1.1, payload=2.0)  # masses +10 %, 2 kg in the gripper
>>> heavier.resolved().links[2].mass, heavier.resolved().links[-1].mass  # kg
(33, 24)
>>> heavier.description.endswith("(perturbed: masses x11/10, payload 2 kg)")
True
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace
from typing import Any

import numpy as np
import sympy as sp

from robomodel.description.expressions import ExpressionError, exact
from robomodel.description.robot import Link, Robot

__all__ = ["PAYLOAD", "perturbed_robot", "with_payload"]

PAYLOAD = "payload"
"""The parameter :func:`with_payload` adds: a point mass at the tool point, kg."""


def _exact(x: Any, what: str) -> sp.Expr:
    """``x`` by :func:`~robomodel.description.expressions.exact`, or a ValueError naming it."""
    try:
        if isinstance(x, str | np.number):
            x = float(x)  # a decimal as written: "1.1" is 11/10, as in robot files
        return exact(x)
    except (TypeError, ValueError, ExpressionError) as exc:
        raise ValueError(f"{what}: expected a finite number, got {x!r} ({exc})") from None


def _with_point_mass(link: Link, mass: sp.Expr, at: sp.Matrix, tidy) -> Link:
    """``link`` carrying a point ``mass`` at ``at`` (in its frame ``O_i``, m): the mass adds,
    the centre of mass moves to ``(m c + m_p p) / (m + m_p)`` and the inertia about it
    follows from the parallel-axis theorem; ``tidy`` simplifies each entry."""
    m = sp.sympify(link.mass)
    c = sp.Matrix([sp.sympify(x) for x in link.com])
    total = m + mass
    # a massless link (a URDF's flange): the point mass alone sets the centre of mass, also
    # where it is a parameter that may be 0 (no 0/0 in the kernels)
    c_new = at if m == 0 else ((m * c + mass * at) / total).applyfunc(tidy)

    def shift(mass: sp.Expr, d: sp.Matrix) -> sp.Matrix:
        return mass * ((d.T * d)[0, 0] * sp.eye(3) - d * d.T)

    tensor = link.inertia_matrix + shift(m, c - c_new) + shift(mass, at - c_new)
    tensor = tensor.applyfunc(tidy)
    return replace(
        link,
        mass=total,
        com=tuple(c_new),
        inertia=(
            tensor[0, 0],
            tensor[1, 1],
            tensor[2, 2],
            tensor[0, 1],
            tensor[0, 2],
            tensor[1, 2],
        ),
        inertia_frame=(),  # the tensor is in O_i's axes now
    )


def perturbed_robot(
    robot: Robot,
    mass_scale: float | Sequence[float] = 1.0,
    payload: float = 0.0,
    *,
    payload_at: Sequence[float] | None = None,
) -> Robot:
    """A copy of ``robot`` with wrong masses: for simulating a robot the controller's model
    does not describe exactly.

    Each link's mass and its inertia about its centre of mass are multiplied by the link's
    factor (a uniformly denser link: the centre of mass stays). Then a point ``payload``
    (kg) is added to the last link at the origin of its frame ``O_n`` (or at
    ``payload_at``): the last link's mass becomes ``m + m_p``, its centre of mass
    ``(m c + m_p p) / (m + m_p)`` and its inertia about the new centre of mass follows from
    the parallel-axis theorem, ``I' = I + m (|d|² E - d dᵀ) + m_p (|d_p|² E - d_p d_pᵀ)`` with
    ``d = c - c'``, ``d_p = p - c'``. Everything stays exact (sympy); a float factor is read
    as the decimal it prints as (``1.1`` is 11/10).

    Parameters
    ----------
    robot : Robot
    mass_scale : float or sequence of n floats
        Factor(s) for the link masses and inertias, positive (1.1 is 10 % heavier).
    payload : float
        Added point mass, kg, not negative.
    payload_at : sequence of 3 floats, optional
        Where the payload sits in ``O_n``, m; default the origin.

    Returns
    -------
    Robot

    Raises
    ------
    ValueError
        A factor that is not positive, a wrong number of factors, a negative payload.
    """
    n = robot.dof
    scales = (
        [mass_scale] * n
        if isinstance(mass_scale, int | float | np.number | sp.Basic)
        else list(mass_scale)
    )
    if len(scales) != n:
        raise ValueError(
            f"mass_scale: expected one factor or {n} (one per link), got {len(scales)}"
        )
    factors = [_exact(s, "mass_scale") for s in scales]
    for f in factors:
        if f.is_number and not f.is_positive:
            raise ValueError(f"mass_scale: factors must be positive, got {f}")
    mp = _exact(payload, "payload")
    if mp.is_number and mp.is_negative:
        raise ValueError(f"payload: must not be negative, got {mp}")
    where = [sp.Integer(0)] * 3 if payload_at is None else list(payload_at)
    if len(where) != 3:
        raise ValueError("payload_at: expected 3 coordinates (m)")
    p = sp.Matrix([_exact(x, "payload_at") for x in where])

    links = []
    for link, f in zip(robot.links, factors, strict=True):
        if f == 1:
            links.append(link)
            continue
        links.append(
            replace(
                link,
                mass=sp.sympify(link.mass) * f,
                inertia=tuple(sp.sympify(i) * f for i in link.inertia),
            )
        )
    if mp != 0:
        links[-1] = _with_point_mass(links[-1], mp, p, sp.simplify)
    notes = []
    if any(f != 1 for f in factors):
        same = all(f == factors[0] for f in factors)
        notes.append(f"masses x{factors[0]}" if same else f"masses x{[str(f) for f in factors]}")
    if mp != 0:
        notes.append(f"payload {mp} kg")
    description = robot.description
    if notes:
        description = f"{description} (perturbed: {', '.join(notes)})".strip()
    return replace(robot, links=tuple(links), description=description)


def with_payload(robot: Robot, mass: float = 0.0, at: Sequence[float] | None = None) -> Robot:
    """``robot`` carrying a point mass at its tool point (or at ``at``), as a parameter
    ``payload`` (kg).

    The last link's mass, centre of mass and inertia become expressions of the parameter
    (:func:`perturbed_robot` with the payload at the tool point), so that a sweep can vary
    the payload like any parameter of the robot file, or a compiled model leave it as a
    run-time input.

    Parameters
    ----------
    robot
        The robot; it must not have a parameter called ``payload`` already.
    mass
        The parameter's value, kg, not negative.
    at
        Where the mass sits in the last link's frame ``O_n``, m (3,); default the tool point.

    Returns
    -------
    Robot

    Examples
    --------
    >>> from robomodel.description.robot_file import load_robot
    >>> carrying = with_payload(load_robot("mp5"), 2.0)
    >>> carrying.resolved().links[-1].mass  # the gripper's 20 kg and the payload, kg
    22
    """
    if PAYLOAD in robot.parameters:
        raise ValueError(f"{robot.source}: the robot has a parameter '{PAYLOAD}' of its own")
    value = _exact(mass, PAYLOAD)
    if value.is_negative:
        raise ValueError(f"{PAYLOAD}: must not be negative, got {value}")
    symbol = sp.Symbol(PAYLOAD, real=True)
    if at is None:
        where = robot.tool_matrix()[:3, 3]  # the tool point in O_n, m
    elif len(at) != 3:
        raise ValueError(f"{PAYLOAD}: its place needs 3 coordinates (m), got {len(at)}")
    else:
        where = sp.Matrix([_exact(x, f"{PAYLOAD} place") for x in at])
    links = [*robot.links[:-1], _with_point_mass(robot.links[-1], symbol, where, sp.cancel)]
    parameters = {**robot.parameters, PAYLOAD: value}
    return replace(robot, links=tuple(links), parameters=parameters)
