"""Closed-form solutions ``x(t)`` of an integrable normal form: finite sums of harmonics."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import sympy as sp

from robomodel.analytic.result import HarmonicTerm, NormalForm

__all__ = ["AnalyticSolution"]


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
        self, state: int, digits: int = 6, t: sp.Symbol | None = None, cutoff: float = 1e-10
    ) -> sp.Expr:
        """``x_state(t)`` as a closed-form sympy expression, like the paper's q1(t).

        Terms smaller than ``cutoff`` times the largest are left out."""
        t = sp.Symbol("t", real=True) if t is None else t
        expr = sp.Float(self.normal_form.equilibrium[state], digits)
        big = max((max(abs(h.cos), abs(h.sin)) for h in self.terms if h.state == state),
                  default=0.0)  # fmt: skip
        for h in self.terms:
            if h.state != state or max(abs(h.cos), abs(h.sin)) < cutoff * big:
                continue
            env = t**h.power * (sp.exp(sp.Float(h.sigma, digits) * t) if h.sigma else 1)
            if h.nu == 0:
                expr += sp.Float(h.cos, digits) * env
            else:
                w = sp.Float(h.nu, digits) * t
                expr += env * (sp.Float(h.cos, digits) * sp.cos(w)
                               + sp.Float(h.sin, digits) * sp.sin(w))  # fmt: skip
        return expr

    def harmonics(self, state: int) -> list[dict[str, float]]:
        """The terms of one state, largest first: σ (1/s), ν (rad/s), p, a, b."""
        rows = [
            {"sigma": h.sigma, "nu": h.nu, "power": h.power, "cos": h.cos, "sin": h.sin}
            for h in self.terms if h.state == state
        ]  # fmt: skip
        return sorted(rows, key=lambda r: -math.hypot(r["cos"], r["sin"]))
