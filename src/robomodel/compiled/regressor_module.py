"""The regressor ``Y(q, q̇, q̈)`` compiled to C: one state or a batch per call.

:func:`compile_regressor` prints the symbolic regressor
(:func:`robomodel.symbolic.regressor.regressor_code`, a recursive Newton–Euler pass per
parameter column, with common subexpressions eliminated) as one C function, builds it into
a small extension module through the kernel cache (keyed like the models: the robot, the
package's source, the compiler) and returns a :class:`CompiledRegressor`, which has the
call and the attributes of :class:`robomodel.numeric.regressor_numeric.Regressor` (the numeric
recursion it is tested against). Where no compiler works, it is that numeric regressor.

Examples
--------
>>> import numpy as np
>>> from robomodel.description.robot_file import load_robot
>>> y = compile_regressor(load_robot("mp5"))
>>> q = qd = qdd = np.full(5, 0.1)
>>> bool(np.allclose(y(q, qd, qdd), Regressor(load_robot("mp5"))(q, qd, qdd), atol=1e-12))
True
"""

from __future__ import annotations

from typing import Any

import numpy as np

from robomodel.compiled import kernel_cache
from robomodel.compiled.codegen import c_statements, template
from robomodel.compiled.kernel_plan import Kernel
from robomodel.compiled.model import robot_fingerprint
from robomodel.description.robot import Robot
from robomodel.numeric.regressor_numeric import Regressor
from robomodel.symbolic.regressor import regressor_code

__all__ = ["CompiledRegressor", "compile_regressor"]

_modules: dict[str, Any] = {}


class CompiledRegressor(Regressor):
    """:class:`~robomodel.numeric.regressor_numeric.Regressor` evaluated by compiled C.

    Attributes
    ----------
    backend : {"c", "python"}
        ``"python"`` where no compiler worked (then the numeric recursion answers).
    """

    def __init__(self, robot: Robot, module: Any | None) -> None:
        super().__init__(robot)
        self._module = module
        self.backend = "python" if module is None else "c"

    def __call__(self, q, qd, qdd) -> np.ndarray:
        """``Y(q, q̇, q̈)``: (n, p) for one state (n,), (N, n, p) for a batch (N, n)."""
        if self._module is None:
            return super().__call__(q, qd, qdd)
        return self._module.regressor(q, qd, qdd)


def _source(robot: Robot, name: str, n: int, p: int) -> str:
    code = regressor_code(robot)
    outputs = [
        (("out", i * p + k), e) for i, row in enumerate(code.rows) for k, e in enumerate(row)
    ]
    kernel = Kernel([(t, e) for t, e in outputs if e != 0], code.definitions)
    names = {s: f"q[{i}]" for i, s in enumerate(robot.q)}
    names.update({s: f"qd[{i}]" for i, s in enumerate(robot.qd)})
    names.update({s: f"qdd[{i}]" for i, s in enumerate(robot.qdd)})
    lines = "\n".join(f"    {line}" for line in c_statements(kernel, names))
    function = (
        "static ROBOMODEL_NOINLINE void k_regressor(const double *q, const double *qd, "
        f"const double *qdd, double *out)\n{{\n    (void)q;\n    (void)qd;\n    (void)qdd;\n"
        f"{lines}\n}}"
    )
    return (
        template("regressor.c")
        .replace("@NDOF@", str(n))
        .replace("@NCOLUMNS@", str(p))
        .replace("@KERNEL@", function)
        .replace("@MODULE@", name)
    )


def compile_regressor(robot: Robot) -> CompiledRegressor:
    """The compiled regressor of ``robot`` (built once, then from the kernel cache).

    Raises
    ------
    ValueError
        A parameter of the robot is still symbolic.
    """
    resolved = robot.resolved()
    resolved.require_numeric()
    key = kernel_cache.content_key("regressor", robot_fingerprint(resolved))
    name = f"_robomodel_regressor_{key}"
    if name not in _modules:
        module = kernel_cache.cached_module(name)
        if module is None:
            numeric = Regressor(resolved)
            source = _source(resolved, name, numeric.n, numeric.p)
            try:
                module = kernel_cache.build_module(
                    name, source, info={"robot": resolved.name, "regressor": True}
                )
            except kernel_cache.BuildError:
                module = None  # the numeric recursion answers (same numbers, slower)
        _modules[name] = module
    return CompiledRegressor(resolved, _modules[name])
