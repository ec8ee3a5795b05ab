"""Numeric evaluation of a symbolic model (sympy ``lambdify`` with common subexpressions).

This is the simple, always-available evaluator: every function takes plain arrays in SI
units and returns arrays. It is correct but not fast; a compiled model replaces it where
speed matters.

Examples
--------
>>> import numpy as np
>>> from robomodel.description.robot_file import load_robot
>>> from robomodel.symbolic.lagrange import SymbolicModel
>>> num = NumericModel(SymbolicModel(load_robot("mp5")))
>>> float(num.mass_matrix(np.zeros(5))[2, 2])  # m3 + m4 + m5, kg
70.0
"""

from __future__ import annotations

from functools import cached_property

import numpy as np
import sympy as sp

from robomodel.symbolic.lagrange import SymbolicModel

__all__ = ["NumericModel"]


class NumericModel:
    """Array functions of q (rad or m), q̇ and Q for a model with every parameter numeric.

    Raises
    ------
    ValueError
        If the model still has symbolic parameters.
    """

    def __init__(self, model: SymbolicModel) -> None:
        model.robot.require_numeric()
        self.model = model
        self.n = model.n
        self._args = (model.q, model.qd)

    @cached_property
    def _exprs(self):
        return self.model.expression_set()

    @cached_property
    def _kinematics(self):
        # Frames, the gripper point, the Jacobian and P need no dynamics derived.
        return self.model.expression_set(coriolis=False, lagrange=False)

    def _lambdify(self, expr, exprs=None):
        definitions = (exprs or self._exprs).definitions
        if not definitions:
            return sp.lambdify(self._args, expr, modules=[np], cse=True)

        def with_definitions(exprs):
            # Evaluate the model's own named intermediates (only those the outputs need)
            # instead of re-discovering common subexpressions in expanded trees.
            needed = set().union(*(sp.sympify(e).free_symbols for e in exprs))
            chosen = []
            for name, value in reversed(definitions):
                if name in needed:
                    chosen.append((name, value))
                    needed |= value.free_symbols
            return chosen[::-1], exprs

        return sp.lambdify(self._args, expr, modules=[np], cse=with_definitions)

    @cached_property
    def _mass(self):
        return self._lambdify(self._exprs.mass)

    @cached_property
    def _coriolis(self):
        return self._lambdify(self._exprs.coriolis)

    @cached_property
    def _gravity(self):
        return self._lambdify(self._exprs.gravity)

    @cached_property
    def _friction(self):
        return self._lambdify(self._exprs.friction)

    @cached_property
    def _frames(self):
        return self._lambdify(list(self._kinematics.frames), self._kinematics)

    @cached_property
    def _tool(self):
        return self._lambdify(self._kinematics.tool, self._kinematics)

    @cached_property
    def _jacobian(self):
        return self._lambdify(self._kinematics.jacobian, self._kinematics)

    @cached_property
    def _energy(self):
        return self._lambdify([self._exprs.kinetic, self._exprs.potential])

    def _state(self, q, qd=None):
        q = np.asarray(q, dtype=float).reshape(self.n)
        qd = np.zeros(self.n) if qd is None else np.asarray(qd, dtype=float).reshape(self.n)
        return q, qd

    def mass_matrix(self, q) -> np.ndarray:
        """M(q), shape (n, n), the rotors' inertias on its diagonal."""
        q, qd = self._state(q)
        return np.asarray(self._mass(q, qd), dtype=float)

    def coriolis_matrix(self, q, qd) -> np.ndarray:
        """C(q, q̇), shape (n, n)."""
        return np.asarray(self._coriolis(*self._state(q, qd)), dtype=float)

    def gravity(self, q) -> np.ndarray:
        """g(q), shape (n,)."""
        return np.asarray(self._gravity(*self._state(q)), dtype=float).reshape(self.n)

    def friction(self, qd) -> np.ndarray:
        """F(q̇) = viscous q̇ + coulomb sign(q̇), shape (n,)."""
        q, qd = self._state(np.zeros(self.n), qd)
        return np.asarray(self._friction(q, qd), dtype=float).reshape(self.n)

    def bias(self, q, qd) -> np.ndarray:
        """h = C(q, q̇) q̇ + g(q) + F(q̇), shape (n,)."""
        q, qd = self._state(q, qd)
        h = self.coriolis_matrix(q, qd) @ qd + self.gravity(q)
        return h + self.friction(qd) if self.model.robot.has_friction else h

    def forward_dynamics(self, q, qd, tau) -> np.ndarray:
        """q̈ = M⁻¹ (Q - h), shape (n,)."""
        q, qd = self._state(q, qd)
        tau = np.asarray(tau, dtype=float).reshape(self.n)
        return np.linalg.solve(self.mass_matrix(q), tau - self.bias(q, qd))

    def inverse_dynamics(self, q, qd, qdd) -> np.ndarray:
        """Q = M q̈ + h, shape (n,)."""
        q, qd = self._state(q, qd)
        qdd = np.asarray(qdd, dtype=float).reshape(self.n)
        return self.mass_matrix(q) @ qdd + self.bias(q, qd)

    def frames(self, q) -> list[np.ndarray]:
        """``[A_01, ..., A_0n]`` as 4x4 arrays."""
        return [np.asarray(a, dtype=float) for a in self._frames(*self._state(q))]

    def tool(self, q) -> np.ndarray:
        """The gripper point in O_0, shape (3,), m."""
        return np.asarray(self._tool(*self._state(q)), dtype=float).reshape(3)

    def jacobian(self, q) -> np.ndarray:
        """Geometric Jacobian of the gripper point, shape (6, n)."""
        return np.asarray(self._jacobian(*self._state(q)), dtype=float)

    def energy(self, q, qd) -> tuple[float, float]:
        """(T, P) in J."""
        t, p = self._energy(*self._state(q, qd))
        return float(t), float(p)
