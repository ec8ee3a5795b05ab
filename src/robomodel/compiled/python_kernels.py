"""The Python kernels: where no C build works, :class:`NumericModel` (sympy ``lambdify``)
with the compiled kernels' conventions (one state ``(n,)`` or a batch ``(N, n)``, the same
error messages), behind :class:`robomodel.compiled.model.CompiledModel`.

Examples
--------
>>> import numpy as np
>>> from robomodel.description.robot_file import load_robot
>>> from robomodel.symbolic.lagrange import SymbolicModel
>>> kernels = PythonKernels(SymbolicModel(load_robot("pendulum2")))
>>> kernels.gravity(np.zeros((3, 2))).shape
(3, 2)
"""

from __future__ import annotations

from functools import cached_property

import numpy as np
import sympy as sp

from robomodel.compiled.kernel_plan import jacobian_dot_qd_kernel
from robomodel.description.robot import DescriptionError
from robomodel.numeric.lambdified_model import NumericModel
from robomodel.symbolic.lagrange import SymbolicModel

__all__ = ["PythonKernels"]


class PythonKernels:
    """The fallback: :class:`NumericModel` with the compiled kernels' batch conventions."""

    def __init__(self, model: SymbolicModel) -> None:
        self._num = NumericModel(model)
        self._model = model
        self.n = model.n

    @cached_property
    def _jacobian_dot_qd(self):
        """The compiled kernel's own code (:func:`jacobian_dot_qd_kernel`), lambdified."""
        model = self._model
        kernel = jacobian_dot_qd_kernel(model, model.expression_set(coriolis=False, lagrange=False))
        fn = sp.lambdify(
            (model.q, model.qd),
            kernel.outputs,
            modules=[np],
            cse=lambda exprs: (kernel.assignments, exprs),
        )
        return lambda q, qd: np.asarray(fn(q, qd), dtype=float).reshape(6)

    def _map(self, fn, *args, what: str):
        arrays = [np.asarray(a, dtype=float) for a in args]
        for name, a in zip(("q", "qd", "third"), arrays, strict=False):
            if a.ndim not in (1, 2) or a.shape[-1] != self.n:
                raise ValueError(
                    f"{what}: {name} must have {self.n} entries per state, got shape {a.shape}"
                )
        if arrays[0].ndim == 1:
            return np.asarray(fn(*arrays), dtype=float)
        return np.array([fn(*row) for row in zip(*arrays, strict=True)], dtype=float)

    def mass_matrix(self, q):
        return self._map(self._num.mass_matrix, q, what="mass_matrix")

    def coriolis_matrix(self, q, qd):
        return self._map(self._num.coriolis_matrix, q, qd, what="coriolis_matrix")

    def gravity(self, q):
        return self._map(self._num.gravity, q, what="gravity")

    def bias(self, q, qd):
        return self._map(self._num.bias, q, qd, what="bias")

    def forward_dynamics(self, q, qd, tau):
        def one(q, qd, tau):
            m = self._num.mass_matrix(q)
            try:
                c = np.linalg.cholesky(m)
            except np.linalg.LinAlgError:
                raise DescriptionError(
                    "forward_dynamics: the mass matrix is not positive definite"
                ) from None
            rhs = tau - self._num.bias(q, qd)
            return np.linalg.solve(c.T, np.linalg.solve(c, rhs))

        return self._map(one, q, qd, tau, what="forward_dynamics")

    def inverse_dynamics(self, q, qd, qdd):
        return self._map(self._num.inverse_dynamics, q, qd, qdd, what="inverse_dynamics")

    def tool(self, q):
        return self._map(self._num.tool, q, what="tool")

    def jacobian(self, q):
        return self._map(self._num.jacobian, q, what="jacobian")

    def jacobian_dot_qd(self, q, qd):
        return self._map(self._jacobian_dot_qd, q, qd, what="jacobian_dot_qd")

    def frames(self, q):
        return self._map(lambda q: np.array(self._num.frames(q)), q, what="frames")

    def energy(self, q, qd):
        return self._map(lambda q, qd: np.array(self._num.energy(q, qd)), q, qd, what="energy")
