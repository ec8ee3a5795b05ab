"""The mass matrix with symbols: ``M(q)`` by the composite-rigid-body algorithm
(:func:`mass_matrix`), as sympy expressions over named intermediates.

The algorithm is Featherstone's (*Rigid Body Dynamics Algorithms*, 2008, ch. 6), evaluated
on sympy symbols for the joint variables, with every constant of the chain folded in as a
number. A backward pass gathers each subtree into one composite body,
``I^c_i = I_i + X_{i+1}ᵀ I^c_{i+1} X_{i+1}``; then for each joint ``F = I^c_i S_i``,
``M_ii = S_iᵀ F``, and walking towards the base ``F ← X_{j+1}ᵀ F``, ``M_ij = S_jᵀ F``. That
is O(n²) where n Newton–Euler passes (one per column of M) are O(n²) with a larger
constant: for a general 7-axis arm about a quarter of their operations, which is why
:mod:`robomodel.compiled.kernel_plan` takes M from here when that is shorter.

The bodies and the chain between the joints are those of
:mod:`robomodel.symbolic.body_chain` (ten inertial parameters per body, the constant transforms
factor by factor). The motion subspace ``S_i`` is a signed unit axis in ``F_i``:
``F = I^c_i S_i`` is a column of the composite inertia and ``M_ij`` one component of ``F``;
only the components that a later entry reads are kept (the kernel drops the rest).

Examples
--------
>>> from robomodel.description.robot_file import load_robot
>>> robot = load_robot("mp5")
>>> code = mass_matrix(robot)
>>> len(code.upper)  # the upper triangle, row by row
15
>>> m = code.matrix({s: 0 for s in robot.q})
>>> round(float(m[2][2]), 6)  # the lift moves links 3 to 5: their masses, kg
70.0
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import sympy as sp

from robomodel.description.robot import Robot
from robomodel.symbolic.body_chain import Body, Chain, add_bodies
from robomodel.symbolic.recursive_code import (
    SNAP,
    Builder,
    cross,
    drives,
    expand,
    joint_steps,
)

__all__ = ["CrbaCode", "folds_exactly", "mass_matrix"]


@dataclass(frozen=True)
class CrbaCode:
    """M(q)'s upper triangle as a code object: named intermediates and the outputs.

    Attributes
    ----------
    n : int
        Joints.
    definitions : tuple of (sympy.Symbol, sympy.Expr)
        Intermediate results in evaluation order; each refers only to the joint positions
        (and run-time parameters) and to names defined before it.
    upper : tuple of ((int, int), sympy.Expr)
        ``((j, k), M_jk)`` for ``k ≥ j``, row by row (kg·m² between revolute joints, kg
        between prismatic ones, kg·m between one of each).
    """

    n: int
    definitions: tuple[tuple[sp.Symbol, sp.Expr], ...]
    upper: tuple[tuple[tuple[int, int], sp.Expr], ...]

    def expressions(self) -> list[sp.Expr]:
        """The upper triangle's entries with every name replaced by its definition (for
        checks on small robots)."""
        return expand(self.definitions, [e for _, e in self.upper])

    def matrix(self, values: Mapping[sp.Symbol, sp.Expr]) -> list[list[sp.Expr]]:
        """M (n x n, symmetric) at ``values`` of the joint positions (and parameters),
        evaluating the names in order."""
        known = {s: sp.sympify(v) for s, v in values.items()}
        for name, value in self.definitions:
            known[name] = value.xreplace(known)
        out = [[sp.Integer(0)] * self.n for _ in range(self.n)]
        for (j, k), e in self.upper:
            out[j][k] = out[k][j] = sp.sympify(e).xreplace(known)
        return out


def folds_exactly(robot: Robot) -> bool:
    """Whether every number of ``robot`` survives as itself in the recursive passes: none is
    non-zero and below :data:`~robomodel.symbolic.recursive_code.SNAP` in magnitude (which
    the snapping of float residues would take as 0, a 1e-60 m offset say).

    Examples
    --------
    >>> from robomodel.description.robot_file import load_robot
    >>> folds_exactly(load_robot("mp5"))
    True
    """
    r = robot.resolved()
    values: list = []
    for link in r.links:
        values += [link.mass, *link.com, *link.inertia, link.joint.offset]
        values += [f.value for f in link.transform]
        values.append(link.joint.reflected_inertia)
    for value in values:
        v = sp.sympify(value)
        if v.free_symbols:
            continue
        x = abs(float(v))
        if 0 < x < SNAP:
            return False
    return True


def mass_matrix(
    robot: Robot, q: Sequence[sp.Expr] | None = None, *, prefix: str = "_c"
) -> CrbaCode:
    """The joint-space inertia matrix ``M(q)`` by the composite-rigid-body algorithm.

    M holds each joint's rotor inertia ``armature·gear_ratio²`` on its diagonal (see
    :class:`~robomodel.symbolic.recursive_code.Drive`), as the Newton–Euler pass does.

    Parameters
    ----------
    robot
        A description with every parameter numeric, or with the parameters left symbolic
        that a compiled model reads at run time.
    q : sequence of sympy.Expr, length n, optional
        Joint positions (rad | m); default the robot's own symbols ``robot.q``.
    prefix
        The intermediates are named ``{prefix}0, {prefix}1, ...``.

    Returns
    -------
    CrbaCode
        M's upper triangle (``n (n + 1) / 2`` entries) and the definitions of the names it
        uses.

    Raises
    ------
    ValueError
        ``q`` does not have n entries.
    """
    r = robot.resolved()
    n = r.dof
    q = [sp.sympify(x) for x in (r.q if q is None else q)]
    if len(q) != n:
        raise ValueError(f"q must have {n} entries")
    steps = joint_steps(r)
    b = Builder(prefix)
    chain = Chain(r, steps, q, b)
    # The composite bodies, tip to base: each in its own joint frame F_i.
    composite: list[Body | None] = [None] * n
    for i in range(n - 1, -1, -1):
        st = steps[i]
        own = Body(st.mass, list(st.first_moment), [list(row) for row in st.inertia])
        if i == n - 1:
            composite[i] = own
        else:
            composite[i] = add_bodies(b, own, chain.to_parent(i + 1, b, composite[i + 1], "body"))
    upper: dict[tuple[int, int], sp.Expr] = {}
    rotors = drives(r)
    for i in range(n - 1, -1, -1):
        st, body = steps[i], composite[i]
        axis = [sp.Integer(1 if k == st.axis else 0) for k in range(3)]
        if st.revolute:  # F = I^c S for S = (e_k, 0): a column of Ī and e_k × h
            force = ([body.inertia[k][st.axis] for k in range(3)], cross(axis, body.first))
            upper[i, i] = force[0][st.axis] + rotors[i].inertia
        else:  # S = (0, e_k): h × e_k and m e_k
            force = (cross(body.first, axis), [body.mass * x for x in axis])
            upper[i, i] = body.mass + rotors[i].inertia
        for j in range(i - 1, -1, -1):
            force = chain.to_parent(j + 1, b, force, "force")
            sj = steps[j]
            component = (force[0] if sj.revolute else force[1])[sj.axis]
            upper[j, i] = st.sign * sj.sign * component
    rows = tuple(((j, k), upper[j, k]) for j in range(n) for k in range(j, n))
    return CrbaCode(n, tuple(b.definitions), rows)
