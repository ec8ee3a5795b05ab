"""Generalized forces for a simulation: what :func:`robomodel.studies.simulation.simulate`
accepts as ``forces``, read into one :class:`Forces` value.

Forces may be constants, expressions of ``t`` and the state (``"6000*sin(t)"``, parsed
safely; compiled to C by :func:`robomodel.compiled.force_module.compile_forces`, or lambdified by
:func:`lambdified_force` where there is no compiler), a Python callable ``Q(t, q, qd)`` or a
:class:`Controller` object with a ``force(t, q, qd)`` method.

:class:`SimulationError` lives here, the lowest module that raises it: :func:`forces_from`
refuses bad forces with it, and :func:`~robomodel.studies.simulation.simulate` every other
bad input.

Examples
--------
>>> from robomodel.description.robot_file import load_robot
>>> spec = forces_from("6000*sin(t), 1000, 700, -10*qd4, 0.01", load_robot("mp5"))
>>> spec.kind, spec.text[0]
('expression', '6000*sin(t)')
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, Protocol, runtime_checkable

import numpy as np
import sympy as sp

from robomodel.core.errors import Error
from robomodel.description.expressions import ExpressionError, parse_expression
from robomodel.description.robot import Robot
from robomodel.symbolic.reductions import TIME

__all__ = [
    "Controller",
    "Forces",
    "SimulationError",
    "TIME",
    "forces_from",
    "lambdified_force",
]


class SimulationError(Error, ValueError):
    """Bad simulation input (a wrong vector length, an unparsable force, a bad option)."""


@runtime_checkable
class Controller(Protocol):
    """Anything with ``force(t, q, qd) -> Q`` (shape (n,), N·m or N)."""

    def force(self, t: float, q: np.ndarray, qd: np.ndarray) -> np.ndarray: ...


@dataclass(frozen=True)
class Forces:
    """Generalized forces in a form the integrator runs: ``kind`` is ``"constant"``
    (``value`` an array), ``"expression"`` (``value`` sympy expressions of t, q, q̇) or
    ``"callable"`` (``value(t, q, qd)``). ``text`` is how they read in reports."""

    kind: str
    value: Any
    text: tuple[str, ...]


def forces_from(spec: Any, robot: Robot) -> Forces:
    """Interpret ``spec`` as generalized forces for ``robot`` (see
    :func:`~robomodel.studies.simulation.simulate`).

    Raises
    ------
    SimulationError
        A wrong number of entries, or an entry that is neither a number nor a valid
        expression of ``t``, the joint variables and their velocities.
    """
    n = robot.dof
    if isinstance(spec, Forces):
        return spec
    if isinstance(spec, Controller):
        return Forces("callable", spec.force, (f"{type(spec).__name__} controller",))
    if callable(spec):
        return Forces("callable", spec, (getattr(spec, "__name__", "function"),))
    if isinstance(spec, str):
        spec = [p.strip() for p in spec.split(",")]
    try:
        items = list(spec)
    except TypeError:
        raise SimulationError(
            f"forces: expected {n} numbers or expressions, a function or a controller, "
            f"got {type(spec).__name__}"
        ) from None
    if len(items) != n:
        raise SimulationError(f"forces: expected {n} values (one per joint), got {len(items)}")
    names = {str(s): s for s in robot.q} | {str(s): s for s in robot.qd} | {"t": TIME}
    exprs = []
    for k, item in enumerate(items, start=1):
        try:
            if isinstance(item, np.generic):
                item = item.item()
            if isinstance(item, sp.Basic):
                e = sp.sympify(item)
                unknown = sorted(str(x) for x in e.free_symbols - set(names.values()))
                if unknown:
                    raise ExpressionError(f"unknown symbols {', '.join(unknown)} in {e}")
            else:
                e = parse_expression(item, names)
        except ExpressionError as exc:
            raise SimulationError(f"forces: Q{k}: {exc}") from None
        exprs.append(e)
    text = tuple(str(e) for e in exprs)
    if all(e.is_number for e in exprs):
        values = np.array([float(e) for e in exprs])
        if not np.all(np.isfinite(values)):
            raise SimulationError("forces: values must be finite")
        return Forces("constant", values, tuple(f"{v:g}" for v in values))
    return Forces("expression", tuple(exprs), text)


def lambdified_force(robot: Robot, exprs: Sequence[sp.Expr]) -> Callable:
    """Force expressions as a Python function ``Q(t, q, qd) -> ndarray`` (the fallback where
    they cannot be compiled, and the forces of the Python engine)."""
    f = sp.lambdify((TIME, robot.q, robot.qd), list(exprs), modules="math")
    return lambda t, q, qd: np.array(f(t, q, qd), dtype=float)
