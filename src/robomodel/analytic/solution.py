"""Closed-form solutions ``x(t)`` of an integrable normal form: finite sums of harmonics."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import sympy as sp

from robomodel.analytic.result import HarmonicTerm, NormalForm

__all__ = ["FORMULA_THRESHOLD", "AnalyticSolution", "Formula"]

FORMULA_THRESHOLD = 1e-6
"""A printed ``x(t)`` leaves out the terms whose amplitude is below this fraction of the
state's largest term (the evaluated sum keeps them)."""


def _envelope_peak(sigma: float, power: int) -> float:
    """``max over t >= 0 of t^power e^{σt}``: 1 for a steady or decaying harmonic,
    ``(p / (e |σ|))^p`` for a decaying secular one, infinite for a growing one."""
    if sigma > 0 or (sigma == 0 and power > 0):
        return math.inf
    if power == 0:
        return 1.0
    return (power / (-sigma * math.e)) ** power


@dataclass(frozen=True)
class Formula:
    """One state's ``x(t)`` as printed: ``x*`` and the terms at or above a threshold.

    Attributes
    ----------
    state : int
    expr : sympy Expr
        The printed formula, numbers rounded to ``digits`` significant digits.
    variable : sympy Symbol
        The time variable of ``expr`` (s).
    digits : int
    relative : float
        The threshold as a fraction of the state's largest term.
    threshold : float
        The threshold itself, state units (rad | m | rad/s | m/s).
    printed, dropped : int
        Terms printed and left out (a harmonic's cosine and sine parts count as two).
    largest_dropped : float
        Amplitude of the largest term left out, state units; 0 where none was.
    dropped_sum : float
        Sum of the amplitudes left out, state units: a bound on what leaving them out
        changes ``x(t)`` by at any ``t >= 0``.
    """

    state: int
    expr: sp.Expr
    variable: sp.Symbol
    digits: int
    relative: float
    threshold: float
    printed: int
    dropped: int
    largest_dropped: float
    dropped_sum: float

    @property
    def text(self) -> str:
        """The formula as plain text (``sympy.sstr``)."""
        return sp.sstr(self.expr)

    def __call__(self, t: np.ndarray) -> np.ndarray:
        """The formula as printed — parsed back from :attr:`text`, so with its rounded
        numbers and without the terms left out — at times ``t`` (s): shape (len(t),)."""
        t = np.asarray(t, dtype=float).reshape(-1)
        name = self.variable.name
        parsed = sp.sympify(self.text, locals={name: self.variable})
        value = sp.lambdify(self.variable, parsed, modules=[np])(t)
        return np.broadcast_to(np.asarray(value, dtype=float), t.shape).copy()

    def summary(self) -> dict[str, Any]:
        """Plain data: the text, its digits, the threshold and what it left out."""
        return {
            "formula": self.text,
            "significant_digits": self.digits,
            "relative_threshold": self.relative,
            "threshold": self.threshold,
            "terms_printed": self.printed,
            "terms_dropped": self.dropped,
            "largest_dropped": self.largest_dropped,
            "dropped_sum": self.dropped_sum,
        }


@dataclass
class AnalyticSolution:
    """``x(t) = x* + Σ t^p e^{σt}(a cos νt + b sin νt)`` from a normal form.

    Attributes
    ----------
    normal_form : NormalForm
    z0 : ndarray (n,) complex
        Initial normal coordinates.
    rates : ndarray (n,) complex
        ``ż_j = rates_j z_j`` (σ_j + i ν_j), 1/s.
    terms : list of HarmonicTerm
    frequencies : list of float
        The distinct positive ν of the oscillating modes (rad/s), one per mode.
    """

    normal_form: NormalForm
    z0: np.ndarray
    rates: np.ndarray
    terms: list[HarmonicTerm]
    frequencies: list[float]

    @classmethod
    def build(cls, nf: NormalForm, z0: np.ndarray, rates: np.ndarray) -> AnalyticSolution:
        alg = nf.algebra
        n = nf.n
        X = nf.V @ nf.psi  # (n, M) coefficients of x − x*
        # z_j(t) = e^{rate_j t} poly_j(t); Jordan chains add powers of t.
        polys: list[np.ndarray] = []
        for j in range(n):
            p = [complex(z0[j])]
            k = j + 1
            fact = 1.0
            while k < n and nf.N[k - 1, k]:
                fact *= k - j
                p.append(complex(z0[k]) / fact)
                k += 1
            polys.append(np.array(p))
        acc: dict[tuple[int, float, float, int], complex] = {}
        for m_idx in range(1, alg.size):
            col = X[:, m_idx]
            if not np.any(np.abs(col) > 0):
                continue
            e = alg.exponents[m_idx]
            rate = complex(e @ rates)
            poly = np.array([1.0 + 0j])
            for j in np.flatnonzero(e):
                for _ in range(int(e[j])):
                    poly = np.convolve(poly, polys[j])
            if not np.any(np.abs(poly) > 0):
                continue
            sigma = round(rate.real, 12)
            nu = round(rate.imag, 12)
            for i in np.flatnonzero(np.abs(col) > 0):
                for pw, c in enumerate(poly):
                    if c == 0:
                        continue
                    w = complex(col[i] * c)
                    # Re(w e^{iνt}) = Re w cos νt − Im w sin νt; fold ν < 0 onto |ν|.
                    a, b = w.real, -w.imag if nu >= 0 else w.imag
                    key = (int(i), sigma, abs(nu), pw)
                    acc[key] = acc.get(key, 0) + complex(a, b)
        scale = max(1e-300, max((abs(v) for v in acc.values()), default=0.0))
        terms = [
            HarmonicTerm(i, s, nu, pw, v.real, v.imag if nu else 0.0)
            for (i, s, nu, pw), v in sorted(acc.items())
            if abs(v) > 1e-15 * scale
        ]
        pair = nf.pairs()
        freqs = sorted({round(abs(rates[j].imag), 12) for j in pair if rates[j].imag > 0})
        return cls(nf, z0, rates, terms, [float(f) for f in freqs])

    def __call__(self, t: np.ndarray) -> np.ndarray:
        """The states at times ``t`` (s), shape (len(t), n)."""
        t = np.asarray(t, dtype=float).reshape(-1)
        x = np.repeat(self.normal_form.equilibrium[None].astype(float), t.size, axis=0)
        for h in self.terms:
            env = t**h.power * np.exp(h.sigma * t)
            x[:, h.state] += env * (h.cos * np.cos(h.nu * t) + h.sin * np.sin(h.nu * t))
        return x

    def expression(
        self,
        state: int,
        digits: int = 6,
        t: sp.Symbol | None = None,
        cutoff: float = FORMULA_THRESHOLD,
    ) -> sp.Expr:
        """``x_state(t)`` as a closed-form sympy expression, like the paper's q1(t).

        The printed terms of :meth:`formula`: those whose amplitude is below ``cutoff``
        times the state's largest are left out (``cutoff=0`` keeps every term)."""
        return self.formula(state, digits, t, cutoff).expr

    def formula(
        self,
        state: int,
        digits: int = 6,
        t: sp.Symbol | None = None,
        relative: float = FORMULA_THRESHOLD,
    ) -> Formula:
        """``x_state(t)`` as printed: ``x*`` plus every term at or above a threshold.

        A printed term is one summand ``c t^p e^{σt} cos νt`` or ``c t^p e^{σt} sin νt``
        (a harmonic's cosine and sine parts are two terms); its amplitude is the largest
        ``|c| t^p e^{σt}`` over ``t >= 0`` (state units; infinite for a growing term, which is
        never left out). Terms below ``relative`` times the largest finite amplitude of the
        state are left out; the evaluation (:meth:`__call__`) keeps them all.

        Parameters
        ----------
        state : int
        digits : int
            Significant digits of the printed numbers.
        t : sympy Symbol, optional
            The time variable (``t``, real).
        relative : float
            The threshold relative to the largest term; 0 keeps every term.

        Returns
        -------
        Formula

        Examples
        --------
        >>> import sympy as sp
        >>> from robomodel.analytic.normal_form import normal_form
        >>> from robomodel.analytic.system import System
        >>> x, v = sp.symbols("x v")
        >>> nf = normal_form(System.from_sympy([x, v], [v, -x - x**3 / 10]), order=7)
        >>> f = nf.solve([0.5, 0.0]).formula(0)
        >>> f.text
        '0.499616*cos(1.00932*t) + 0.000383452*cos(3.02797*t)'
        >>> f.printed, f.dropped, f"{f.threshold:.3g}", f"{f.largest_dropped:.3g}"
        (2, 2, '5e-07', '2.93e-07')
        """
        t = sp.Symbol("t", real=True) if t is None else t
        parts = []  # (amplitude, coefficient, harmonic, "cos" | "sin")
        for h in self.terms:
            if h.state != state:
                continue
            peak = _envelope_peak(h.sigma, h.power)
            for kind, c in (("cos", h.cos), ("sin", h.sin)):
                if c != 0:
                    parts.append((abs(c) * peak, c, h, kind))
        big = max((a for a, *_ in parts if math.isfinite(a)), default=0.0)
        threshold = relative * big
        expr = sp.Float(self.normal_form.equilibrium[state], digits)
        printed, dropped = 0, []
        for amp, c, h, kind in parts:
            if amp < threshold:
                dropped.append(amp)
                continue
            printed += 1
            env = t**h.power * (sp.exp(sp.Float(h.sigma, digits) * t) if h.sigma else 1)
            wave = 1 if h.nu == 0 else getattr(sp, kind)(sp.Float(h.nu, digits) * t)
            expr += sp.Float(c, digits) * env * wave
        return Formula(
            state,
            expr,
            t,
            digits,
            relative,
            threshold,
            printed,
            len(dropped),
            max(dropped, default=0.0),
            math.fsum(dropped),
        )

    def harmonics(self, state: int) -> list[dict[str, float]]:
        """The terms of one state, largest first: σ (1/s), ν (rad/s), p, a, b."""
        rows = [
            {"sigma": h.sigma, "nu": h.nu, "power": h.power, "cos": h.cos, "sin": h.sin}
            for h in self.terms
            if h.state == state
        ]
        return sorted(rows, key=lambda r: -math.hypot(r["cos"], r["sin"]))
