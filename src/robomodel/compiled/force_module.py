"""Generalized forces ``Q(t, q, q̇)`` given as expressions, compiled to C for the integrator.

:func:`compile_forces` prints the expressions as a C function
(:func:`robomodel.compiled.codegen.force_source`), builds it into a small extension module
through the kernel cache (:mod:`robomodel.compiled.kernel_cache`, keyed by the expressions
and the number of joints) and returns the capsule that a compiled model's integrator calls
with ``force_kind=ForceKind.C`` (:class:`robomodel.compiled.integrator.ForceKind`). Each
module is built once and kept for the rest of the process.

Examples
--------
>>> import sympy as sp
>>> from robomodel.compiled.model import compile_model
>>> from robomodel.description.robot_file import load_robot
>>> model = compile_model(load_robot("pendulum2"))
>>> capsule = compile_forces(model, [sp.sin(TIME), -model.robot.qd[1]])
>>> type(capsule).__name__
'PyCapsule'
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import sympy as sp

from robomodel.compiled import kernel_cache
from robomodel.compiled.codegen import force_source
from robomodel.compiled.model import CompiledModel
from robomodel.symbolic.reductions import TIME

__all__ = ["TIME", "compile_forces"]

_modules: dict[str, Any] = {}


def compile_forces(model: CompiledModel, exprs: Sequence[sp.Expr]) -> Any:
    """A capsule with the C function ``Q(t, q, q̇)`` for ``model``'s integrator.

    Parameters
    ----------
    model
        The compiled model whose joint variables and velocities the expressions use.
    exprs
        One sympy expression per joint (N·m | N) of the time :data:`TIME` (s),
        ``model.robot.q`` and ``model.robot.qd``.

    Returns
    -------
    PyCapsule
        Named ``"robomodel.force"``; built once per process and kept in the kernel cache.

    Raises
    ------
    robomodel.compiled.kernel_cache.BuildError
        No C compiler, or it failed.
    """
    text = "\n".join(sp.srepr(e) for e in exprs)
    key = kernel_cache.content_key("force", str(model.n), text)
    name = f"_robomodel_force_{key}"
    if name not in _modules:
        module = kernel_cache.cached_module(name)
        if module is None:
            source = force_source(exprs, model.symbolic, TIME, name)
            info = {"forces": [str(e) for e in exprs]}
            module = kernel_cache.build_module(name, source, info=info)
        _modules[name] = module
    return _modules[name].force
