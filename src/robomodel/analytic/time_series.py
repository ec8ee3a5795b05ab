"""Taylor series in time of the solution of ``ẋ = f(x)``: the honest polynomial alternative.

Where no equilibrium exists (a robot driven by constant forces, the paper's case), the
method of polynomial transformations has nothing to expand about. The solution itself is
still analytic in t, and its Taylor coefficients follow recursively from the equations:
with ``x(t) = Σ c_k t^k``, ``c_{k+1} = [f(x)]_k / (k + 1)``, where ``[f(x)]_k`` is the t^k
coefficient of f evaluated on the series truncated at degree k. Power-series arithmetic
(:mod:`robomodel.analytic.power_series`) gives every ``[f(x)]_k`` exactly, ``M(q)⁻¹`` and the
trigonometric terms included.

A Taylor series is only worth its radius of convergence: :meth:`TimeSeries.radius`
estimates it from the coefficients (root test on the tail), and :meth:`TimeSeries.valid_until`
measures, against an integrated reference, how long the truncated series stays within a
tolerance.

Examples
--------
The pendulum ``x'' = -sin x`` from rest at 1 rad:

>>> import numpy as np
>>> from robomodel.analytic.power_series import sin
>>> ts = taylor_in_time(lambda x: [x[1], -sin(x[0])], [1.0, 0.0], degree=20)
>>> round(float(ts(np.array([0.5]))[0, 0]), 9)  # rad; DOP853 at rtol 1e-13: 0.8960325449
0.896032545
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from robomodel.analytic.power_series import Algebra, Series

__all__ = ["TimeSeries", "taylor_in_time"]


@dataclass
class TimeSeries:
    """``x(t) = Σ_k coeffs[:, k] (t − t0)^k``.

    Attributes
    ----------
    coeffs : ndarray, shape (n, degree + 1)
        Taylor coefficients of each state (state units / s^k).
    t0 : float
        Expansion time, s.
    names : tuple of str
    """

    coeffs: np.ndarray
    t0: float = 0.0
    names: tuple[str, ...] = ()

    @property
    def degree(self) -> int:
        return self.coeffs.shape[1] - 1

    def __call__(self, t: np.ndarray, derivative: int = 0) -> np.ndarray:
        """The truncated series (or its ``derivative``-th derivative) at ``t``: (len(t), n)."""
        t = np.asarray(t, dtype=float).reshape(-1) - self.t0
        c = self.coeffs
        for _ in range(derivative):
            c = c[:, 1:] * np.arange(1, c.shape[1])
        out = np.zeros((t.size, c.shape[0]))
        for k in range(c.shape[1] - 1, -1, -1):  # Horner
            out = out * t[:, None] + c[:, k]
        return out

    def radius(self, tail: float = 0.5) -> dict[str, Any]:
        """Estimated radius of convergence (s), per state and overall.

        The root test ``1 / max_k |c_k|^{1/k}`` over the last ``tail`` fraction of the
        coefficients; a state whose tail coefficients all vanish (a polynomial) has an
        infinite radius.
        """
        k0 = max(1, int(self.degree * (1 - tail)))
        per = []
        for row in self.coeffs:
            ks = np.arange(k0, row.size)
            mag = np.abs(row[k0:])
            big = np.abs(row).max()
            keep = mag > 1e-14 * max(big, 1e-300)
            if not np.any(keep):
                per.append(float("inf"))
                continue
            root = np.exp(np.log(mag[keep]) / ks[keep])
            per.append(float(1.0 / root.max()))
        finite = [r for r in per if np.isfinite(r)]
        return {"states": per, "overall": min(finite) if finite else float("inf")}

    def valid_until(
        self, t: np.ndarray, reference: np.ndarray, tol: float = 1e-6
    ) -> dict[str, Any]:
        """How long the series stays within ``tol`` of a reference solution.

        Parameters
        ----------
        t : (m,) increasing times, s
        reference : (m, n) reference states at ``t`` (e.g. from integration)
        tol : float
            Allowed error, relative to ``max(1, |reference|)`` per state.

        Returns
        -------
        dict with ``t_valid`` (s; the last time before the first exceedance, or the end)
        and ``max_error_within`` (the largest error before it).
        """
        t = np.asarray(t, dtype=float)
        ref = np.asarray(reference, dtype=float)
        with np.errstate(over="ignore", invalid="ignore"):
            err = np.abs(self(t) - ref) / np.maximum(1.0, np.abs(ref))
        bad = np.flatnonzero(~(err.max(axis=1) <= tol))
        if bad.size == 0:
            return {
                "t_valid": float(t[-1]),
                "max_error_within": float(err.max()),
                "whole_span": True,
            }
        last = int(bad[0])
        within = err[:last].max() if last else 0.0
        return {
            "t_valid": float(t[last - 1]) if last else float(t[0]),
            "max_error_within": float(within),
            "whole_span": False,
        }


def taylor_in_time(
    rhs: Callable[[Sequence[Any]], Sequence[Any]],
    x0: Sequence[float],
    degree: int = 30,
    *,
    t0: float = 0.0,
    names: Sequence[str] = (),
) -> TimeSeries:
    """Taylor coefficients of the solution of ``ẋ = rhs(x)`` from ``x(t0) = x0``.

    Parameters
    ----------
    rhs : callable
        Written with ordinary arithmetic and :mod:`robomodel.analytic.power_series` functions (as a
        :class:`robomodel.analytic.system.System`'s ``rhs``).
    x0 : n floats
        Initial state.
    degree : int
        Highest power of t.

    Returns
    -------
    TimeSeries
    """
    x0 = np.asarray(x0, dtype=float)
    n = x0.size
    alg = Algebra(1, degree)
    c = np.zeros((n, degree + 1))
    c[:, 0] = x0
    for k in range(degree):
        xs = [Series(alg, c[i, : k + 1].copy(), k) for i in range(n)]
        f = rhs(xs)
        for i, fi in enumerate(f):
            value = fi.coeffs[k] if isinstance(fi, Series) else (fi if k == 0 else 0.0)
            c[i, k + 1] = np.real(value) / (k + 1)
    return TimeSeries(c, t0, tuple(names))
