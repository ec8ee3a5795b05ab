"""Generalized forces for a simulation: what :func:`robomodel.studies.simulation.simulate`
accepts as ``forces``, read into one :class:`Forces` value.

Forces may be constants, expressions of ``t`` and the state (``"6000*sin(t)"``, parsed
safely; compiled to C by :func:`robomodel.compiled.force_module.compile_forces`, or lambdified by
:func:`lambdified_force` where there is no compiler), a Python callable ``Q(t, q, qd)`` or a
:class:`Controller` object with a ``force(t, q, qd)`` method.

Expressions may also use the model's own terms at the current state: ``g1..gn`` (gravity,
``g(q)``) and ``h1..hn`` (the whole bias ``C(q, q̇) q̇ + g(q) + F(q̇)``), so that "PD plus
gravity compensation" is written ``g2 + 200*(0.5 - q2) - 20*qd2``
(:func:`with_model_terms` evaluates them with the compiled model).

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
    "model_terms",
    "saturated",
    "with_model_terms",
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
    gravity, bias = model_terms(n)
    names |= {str(s): s for s in (*gravity, *bias)}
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


def saturated(forces: Forces, limits: np.ndarray) -> Forces:
    """``forces`` clipped at each drive's force limit: ``Q_i = clip(Q_i, -L_i, L_i)``.

    What a drive that cannot give more does, instead of a run that stops at the first
    instant a force law asks for more (``simulate(..., saturate=True)``). Expressions stay
    expressions (``Max(-L, Min(L, Q))``, compiled like any other), so the run keeps its
    compiled forces.

    Parameters
    ----------
    forces
        As :func:`forces_from` made them.
    limits : ndarray, shape (n,)
        N·m | N per joint, ``inf`` where a drive has no limit.

    Returns
    -------
    Forces
        The same kind; ``text`` says the clipping (``sat(±150) ...``).

    Examples
    --------
    >>> import numpy as np
    >>> f = Forces("constant", np.array([200.0, -5.0]), ("200", "-5"))
    >>> saturated(f, np.array([150.0, np.inf])).value.tolist()
    [150.0, -5.0]
    """
    limits = np.asarray(limits, dtype=float)
    finite = np.isfinite(limits)
    if not finite.any():
        return forces
    text = tuple(
        f"sat(±{lim:g}) {t}" if ok else t
        for t, lim, ok in zip(forces.text, limits, finite, strict=True)
    )
    if forces.kind == "constant":
        return Forces("constant", np.clip(forces.value, -limits, limits), text)
    if forces.kind == "expression":
        exprs = tuple(
            sp.Max(-sp.Float(lim), sp.Min(sp.Float(lim), e)) if ok else e
            for e, lim, ok in zip(forces.value, limits, finite, strict=True)
        )
        return Forces("expression", exprs, text)
    law = forces.value

    def clipped(t, q, qd):
        return np.clip(np.asarray(law(t, q, qd), dtype=float), -limits, limits)

    return Forces("callable", clipped, text)


def model_terms(n: int) -> tuple[tuple[sp.Symbol, ...], tuple[sp.Symbol, ...]]:
    """The symbols ``g1..gn`` and ``h1..hn`` a force expression may use for the model's
    gravity ``g(q)`` and bias ``h(q, q̇)`` (N·m | N)."""
    gravity = tuple(sp.Symbol(f"g{i}", real=True) for i in range(1, n + 1))
    bias = tuple(sp.Symbol(f"h{i}", real=True) for i in range(1, n + 1))
    return gravity, bias


def with_model_terms(forces: Forces, model: Any) -> Forces:
    """``forces`` with the model's terms ``g1..gn``, ``h1..hn`` evaluated by ``model`` (a
    :class:`~robomodel.compiled.model.CompiledModel`) at each state, as a callable; forces
    without them are returned as they are (and stay compiled).

    Examples
    --------
    >>> import numpy as np
    >>> from robomodel.compiled.model import compile_model
    >>> from robomodel.description.robot_file import load_robot
    >>> model = compile_model(load_robot("mp5"), progress=False)
    >>> spec = with_model_terms(forces_from("0, 0, g3, 0, 0", model.robot), model)
    >>> spec.kind, float(spec.value(0.0, np.zeros(5), np.zeros(5))[2])
    ('callable', 686.7)
    """
    if forces.kind != "expression":
        return forces
    n = model.n
    gravity, bias = model_terms(n)
    used = set().union(*(e.free_symbols for e in forces.value))
    needs_g, needs_h = bool(used & set(gravity)), bool(used & set(bias))
    if not (needs_g or needs_h):
        return forces
    robot = model.robot
    f = sp.lambdify((TIME, robot.q, robot.qd, gravity, bias), list(forces.value), modules="math")
    zeros = np.zeros(n)

    def law(t: float, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        g = model.gravity(q) if needs_g else zeros
        h = model.bias(q, qd) if needs_h else zeros
        return np.array(f(t, q, qd, g, h), dtype=float)

    return Forces("callable", law, forces.text)
