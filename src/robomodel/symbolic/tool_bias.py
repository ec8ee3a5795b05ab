"""The tool point's bias acceleration ``J̇(q, q̇) q̇`` with symbols, by the O(n) forward pass.

``J̇ q̇`` is the acceleration of the tool point and of the last link at ``q̈ = 0`` without
gravity, in the rows of the geometric Jacobian (linear, then angular, in ``O_0``): what a
Cartesian motion needs, ``q̈ = J⁺ (ẍ − J̇ q̇)``. It comes from the forward pass of the
recursive algorithms (:func:`robomodel.symbolic.recursive_code.forward_motions` with
``q̈ = 0`` and the base at rest): the last body's spatial velocity ``(ω, v)`` and
acceleration ``(ω̇, a)`` in its joint frame ``F_n``, carried through the constant transform
from ``F_n`` to the tool point (with ``O_n``'s axes), where the point's classical
acceleration is ``a + ω × v`` (Featherstone, *Rigid Body Dynamics Algorithms*, 2.11), then
turned into ``O_0`` by ``R_0n``, the rotation of the frame ``A_0n`` the caller passes from
the model's expression set (the frames are multiplied up in one place only,
:mod:`robomodel.symbolic.kinematics`). Every intermediate is named, as in the other passes:
about 40 operations per joint.

Examples
--------
>>> from robomodel.description.robot_file import load_robot
>>> from robomodel.symbolic.lagrange import SymbolicModel
>>> model = SymbolicModel(load_robot("mp5"))
>>> code = tool_bias_acceleration(model.robot, model.expression_set(lagrange=False).frames[-1])
>>> zero = {s: 0 for s in (*model.q, *model.qd)}
>>> state = zero | {model.qd[0]: 1}  # turning about the vertical first axis at 1 rad/s
>>> [float(x.subs(state)) for x in code.expressions()]  # -ω² r: 0.4 m from the axis, m/s²
[0.0, -0.4, 0.0, 0.0, 0.0, 0.0]
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import sympy as sp

from robomodel.description import spatial
from robomodel.description.robot import Robot
from robomodel.description.transforms import transform_matrix
from robomodel.symbolic.recursive_code import (
    Builder,
    add,
    constants,
    cross,
    expand,
    forward_motions,
    joint_steps,
    matvec,
    snapped,
    transpose,
)

__all__ = ["ToolAccelerationCode", "tool_bias_acceleration", "tool_offset"]


@dataclass(frozen=True)
class ToolAccelerationCode:
    """``J̇ q̇`` as a code object: named intermediates and the six outputs.

    Attributes
    ----------
    definitions : tuple of (sympy.Symbol, sympy.Expr)
        Intermediate results in evaluation order, over the joint symbols and the names of
        the rotation passed in (which the caller defines).
    outputs : tuple of sympy.Expr
        Six: the tool point's acceleration (m/s²), then the last link's angular
        acceleration (rad/s²), both in ``O_0``, at ``q̈ = 0`` without gravity.
    """

    definitions: tuple[tuple[sp.Symbol, sp.Expr], ...]
    outputs: tuple[sp.Expr, ...]

    def expressions(self) -> list[sp.Expr]:
        """The outputs with every name of :attr:`definitions` replaced (for checks)."""
        return expand(self.definitions, self.outputs)


def tool_offset(robot: Robot) -> tuple[list, list]:
    """The constant transform from the last joint frame ``F_n`` to the tool point with the
    axes of ``O_n``: ``(R, p)`` (3x3 and 3 sympy numbers, or expressions of the parameters
    left symbolic), ``O_n = F_n · [R p_n]`` and ``p = R tool + p_n`` (m)."""
    r = robot.resolved()
    link = r.links[-1]
    if r.symbolic_parameters:
        after = transform_matrix(link.transform[link.joint.position + 1 :])
        point = after * sp.Matrix([*r.tool, 1])
        rot = [[snapped(after[i, k]) for k in range(3)] for i in range(3)]
        return rot, [snapped(point[i]) for i in range(3)]
    after = spatial.bodies(r)[-1].after
    point = after @ np.array([*(float(sp.sympify(x)) for x in r.tool), 1.0])
    return constants(after[:3, :3]), constants(point[:3])


def tool_bias_acceleration(
    robot: Robot,
    frame: sp.Matrix,
    q: Sequence[sp.Expr] | None = None,
    qd: Sequence[sp.Expr] | None = None,
    *,
    prefix: str = "_j",
) -> ToolAccelerationCode:
    """``J̇(q, q̇) q̇`` of the tool point by the recursive forward pass (see the module).

    Parameters
    ----------
    robot
        The description; its parameters numeric or left as symbols.
    frame
        ``A_0n`` (4x4; only its rotation is read), over the joint symbols and names the
        caller defines: the model's ``expression_set().frames[-1]``.
    q, qd : sequence of sympy.Expr, length n, optional
        Joint positions (rad | m) and velocities (rad/s | m/s); default the robot's own.
    prefix
        The intermediates are named ``{prefix}0, {prefix}1, ...``.

    Returns
    -------
    ToolAccelerationCode
        Six outputs in ``O_0``: m/s² (rows 0-2, the point), rad/s² (rows 3-5, the last link).
    """
    r = robot.resolved()
    n = r.dof
    q = [sp.sympify(x) for x in (r.q if q is None else q)]
    qd = [sp.sympify(x) for x in (r.qd if qd is None else qd)]
    b = Builder(prefix)
    zero = [sp.Integer(0)] * 3
    last = forward_motions(joint_steps(r), q, qd, [sp.Integer(0)] * n, zero, b)[-1]
    rot, pos = tool_offset(r)
    # Through the constant [R p]: ω' = Rᵀ ω, v' = Rᵀ (v + ω × p), the same for (ω̇, a).
    rt = transpose(rot)
    w = b.vector(matvec(rt, last.w))
    v = b.vector(matvec(rt, add(last.v, cross(last.w, pos))))
    dw = b.vector(matvec(rt, last.dw))
    a = b.vector(matvec(rt, add(last.a, cross(last.dw, pos))))
    # The point's classical acceleration: the spatial one plus ω × v.
    linear = b.vector(add(a, cross(w, v)))
    r0n = [[frame[i, k] for k in range(3)] for i in range(3)]
    outputs = [*matvec(r0n, linear), *matvec(r0n, dw)]
    return ToolAccelerationCode(tuple(b.definitions), tuple(outputs))
