"""The systems ``ẋ = f(x)`` the normal-form solver takes, their equilibria and linear parts.

A :class:`System` is a right-hand side written with ordinary arithmetic and the functions of
:data:`robomodel.analytic.power_series.NAMESPACE`, so the same function evaluates on numbers
and on truncated power series (its Taylor expansion, :meth:`System.taylor`). Small
parameters and periodic forcing become extra states (:meth:`System.from_sympy`).
:class:`NotApplicable` is how every step of the method says that it does not apply.

Examples
--------
>>> import numpy as np
>>> import sympy as sp
>>> x, v = sp.symbols("x v")
>>> pendulum = System.from_sympy([x, v], [v, -sp.sin(x)], point=[0.1, 0.0])
>>> x0, residual = find_equilibrium(pendulum)
>>> bool(np.abs(x0).max() < 1e-12 and residual < 1e-12)
True
>>> linear_part(pendulum, x0).real.round(12) + 0.0
array([[ 0.,  1.],
       [-1.,  0.]])
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import scipy.optimize
import sympy as sp

from robomodel.analytic.power_series import NAMESPACE, Algebra, Series
from robomodel.core.errors import Error

__all__ = [
    "AnalysisError",
    "NotApplicable",
    "System",
    "as_series",
    "find_equilibrium",
    "linear_part",
]


class AnalysisError(Error, ValueError):
    """An analysis that cannot be done as asked (an ``about`` that is no equilibrium, an
    ``order`` too high): the message names the argument and why."""


class NotApplicable(Error):
    """The method does not apply here; ``reason`` says why, ``details`` gives the numbers."""

    def __init__(self, reason: str, details: Mapping[str, Any] | None = None) -> None:
        super().__init__(reason)
        self.reason = reason
        self.details = dict(details or {})


@dataclass
class System:
    """An autonomous system ``ẋ = f(x)``.

    Parameters
    ----------
    names : tuple of str
        One name per state.
    rhs : callable
        ``rhs(x) -> sequence`` written with ordinary arithmetic and the functions of
        :data:`robomodel.analytic.power_series.NAMESPACE`, so that it accepts floats, complex
        numbers and :class:`~robomodel.analytic.power_series.Series` alike.
    parameters : tuple of int
        States that are unfolded parameters (their rate is 0).
    oscillators : tuple of (int, int, float)
        Forcing oscillators ``(cos state, sin state, Ω)``: ``ċ = −Ω s``, ``ṡ = Ω c``.
    point : array_like
        Default expansion point (the guess for the equilibrium).
    symbols : tuple of sympy.Symbol, optional
        The states as symbols (for printing).
    """

    names: tuple[str, ...]
    rhs: Callable[[Sequence[Any]], Sequence[Any]]
    parameters: tuple[int, ...] = ()
    oscillators: tuple[tuple[int, int, float], ...] = ()
    point: np.ndarray | None = None
    symbols: tuple[sp.Symbol, ...] = ()
    expressions: tuple[sp.Expr, ...] = field(default=(), repr=False)

    @property
    def n(self) -> int:
        return len(self.names)

    def __call__(self, x: Sequence[Any]) -> np.ndarray:
        """``f(x)`` at a numeric state (real or complex), shape (n,)."""
        return np.array([complex(v) if np.iscomplexobj(v) else v for v in self.rhs(x)])

    @classmethod
    def from_sympy(
        cls,
        states: Sequence[sp.Symbol],
        rhs: Sequence[sp.Expr],
        *,
        parameters: Mapping[sp.Symbol, float] | None = None,
        forcing: Mapping[sp.Symbol, float] | None = None,
        point: Sequence[float] | None = None,
    ) -> System:
        """A system from sympy expressions.

        Parameters
        ----------
        states : n symbols
        rhs : n expressions in ``states`` (and the parameter and forcing symbols)
        parameters : {symbol: base value}
            Small parameters to unfold: each becomes a state with zero rate, expanded about
            its base value; its actual value is given with the initial state.
        forcing : {symbol: Ω}
            Each symbol ``u`` stands for a harmonic ``A cos(Ω t + φ)``; it becomes the state
            pair ``(u, u_s)`` with ``u̇ = −Ω u_s``, ``u̇_s = Ω u`` (A and φ come from the
            initial values of the pair).
        point : n floats, optional
            Where to look for the equilibrium (default 0).
        """
        states = list(states)
        rhs = [sp.sympify(e) for e in rhs]
        if len(states) != len(rhs):
            raise ValueError(f"{len(states)} states but {len(rhs)} right-hand sides")
        params = dict(parameters or {})
        forcing = dict(forcing or {})
        all_states = list(states)
        exprs = list(rhs)
        param_idx = []
        for p in params:
            param_idx.append(len(all_states))
            all_states.append(p)
            exprs.append(sp.Integer(0))
        osc = []
        for u, omega in forcing.items():
            us = sp.Symbol(f"{u.name}_s", real=True)
            osc.append((len(all_states), len(all_states) + 1, float(omega)))
            all_states += [u, us]
            exprs += [-sp.Float(omega) * us, sp.Float(omega) * u]
        free = set().union(*(e.free_symbols for e in exprs)) - set(all_states)
        if free:
            names = ", ".join(sorted(str(s) for s in free))
            raise ValueError(f"the right-hand sides use symbols that are not states: {names}")
        fn = sp.lambdify(all_states, exprs, modules=[NAMESPACE], cse=True)

        def f(x: Sequence[Any]) -> list[Any]:
            return list(fn(*x))

        base = np.zeros(len(all_states))
        if point is not None:
            base[: len(states)] = point
        for i, p in zip(param_idx, params, strict=True):
            base[i] = params[p]
        return cls(
            names=tuple(str(s) for s in all_states),
            rhs=f,
            parameters=tuple(param_idx),
            oscillators=tuple(osc),
            point=base,
            symbols=tuple(all_states),
            expressions=tuple(exprs),
        )

    def taylor(self, x0: Sequence[complex], order: int) -> list[Series]:
        """Taylor expansion of ``f`` about ``x0`` to ``order``, as series in ``x − x0``."""
        alg = Algebra(self.n, order)
        return as_series(self.rhs(alg.variables(list(x0))), alg, order)


def as_series(values: Sequence[Any], alg: Algebra, order: int) -> list[Series]:
    """The values of a right-hand side evaluated on series arguments, as series truncated at
    degree ``order``; a value that came back as a plain number (it does not depend on the
    arguments) becomes a constant series."""
    return [
        v.truncate(order) if isinstance(v, Series) else alg.constant(complex(v), order)
        for v in values
    ]


def find_equilibrium(
    system: System, guess: Sequence[float] | None = None, tol: float = 1e-9
) -> tuple[np.ndarray, float]:
    """An equilibrium of ``system`` near ``guess``; parameters and oscillators stay fixed.

    Returns
    -------
    x0 : ndarray, shape (n,)
    residual : float
        ``max |f(x0)|``; the caller decides whether it is an equilibrium.
    """
    n = system.n
    x = np.array(system.point if guess is None else guess, dtype=float).reshape(n)
    fixed = set(system.parameters) | {i for o in system.oscillators for i in o[:2]}
    for c, s, _ in system.oscillators:
        x[c] = x[s] = 0.0
    free = [i for i in range(n) if i not in fixed]

    def residual(y: np.ndarray) -> np.ndarray:
        z = x.copy()
        z[free] = y
        return np.real(system(z))[free]

    if free:

        def jacobian(y: np.ndarray) -> np.ndarray:
            z = x.copy()
            z[free] = y
            return linear_part(system, z).real[np.ix_(free, free)]

        sol = scipy.optimize.least_squares(
            residual, x[free], jac=jacobian, xtol=1e-15, ftol=1e-15, gtol=1e-15, method="lm"
        )
        x[free] = sol.x
    return x, float(np.max(np.abs(np.real(system(x))))) if n else 0.0


def linear_part(system: System, x0: Sequence[float]) -> np.ndarray:
    """The Jacobian ``Df(x0)``, exactly (order-1 series), shape (n, n)."""
    series = system.taylor(x0, 1)
    return np.array([s.coeffs[1 : 1 + system.n] for s in series])
