"""The result of the normal-form solver: ``x = x* + V ψ(z)``, ``ż = F(z)``, and what it gives.

:class:`NormalForm` evaluates the transformation and the normal form, inverts the
transformation, decides how the normal form can be solved (:meth:`NormalForm.structure`),
solves it (:meth:`NormalForm.solve`, an :class:`~robomodel.analytic.solution.AnalyticSolution`),
finds limit cycles and backbone curves, and prints itself as sympy expressions and plain data.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
import scipy.optimize
import sympy as sp

from robomodel.analytic.power_series import Algebra
from robomodel.analytic.system import NotApplicable, System

if TYPE_CHECKING:
    from robomodel.analytic.solution import AnalyticSolution

__all__ = ["HarmonicTerm", "NormalForm"]


# -- the result -------------------------------------------------------------------------
@dataclass
class HarmonicTerm:
    """``coefficient · t^power · e^{σ t} · (cos νt | sin νt)`` of one state."""

    state: int
    sigma: float  # 1/s
    nu: float  # rad/s, >= 0
    power: int
    cos: float
    sin: float


@dataclass
class NormalForm:
    """The result of :func:`normal_form`: ``x = x* + V ψ(z)``, ``ż = F(z)``.

    Attributes
    ----------
    system : System
    order : int
    equilibrium : ndarray (n,)
    eigenvalues : ndarray (n,) complex
    V : ndarray (n, n) complex
    N : ndarray (n, n)
        Nilpotent part of the linear normal form (Jordan blocks).
    psi, field : ndarray (n, M) complex
        Coefficients of ψ and F in graded monomial order (``algebra.exponents``).
    small_divisors : list of dict
        The smallest non-resonant divisors that were divided by, and every near-resonance
        kept in ``F`` instead.
    """

    system: System
    order: int
    algebra: Algebra
    equilibrium: np.ndarray
    eigenvalues: np.ndarray
    V: np.ndarray
    N: np.ndarray
    psi: np.ndarray
    field: np.ndarray
    resonance_tol: float
    small_divisors: list[dict] = field(default_factory=list)
    near_resonances: list[dict] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)

    # -- evaluation --------------------------------------------------------------------
    @property
    def n(self) -> int:
        return self.system.n

    def transform(self, z: np.ndarray) -> np.ndarray:
        """``x = x* + V ψ(z)`` for ``z`` of shape (..., n) -> (..., n)."""
        mon = self.algebra.monomials(np.asarray(z, dtype=complex))
        return self.equilibrium + (mon @ self.psi.T) @ self.V.T

    def transform_jacobian(self, z: np.ndarray) -> np.ndarray:
        """``∂x/∂z = V Dψ(z)`` at one point ``z`` (n,) -> (n, n)."""
        z = np.asarray(z, dtype=complex)
        D = np.zeros((self.n, self.n), dtype=complex)
        for j in range(self.n):
            d = np.array([self.algebra.derivative(row, j, self.order) for row in self.psi])
            D[:, j] = self.algebra.monomials(z, self.order - 1) @ d.T
        return self.V @ D

    def vector_field(self, z: np.ndarray) -> np.ndarray:
        """The normal form ``F(z)``, shape (..., n)."""
        return self.algebra.monomials(np.asarray(z, dtype=complex)) @ self.field.T

    def to_normal(self, x: Sequence[float], tol: float = 1e-13) -> np.ndarray:
        """Invert the transformation: ``z`` with ``x* + V ψ(z) = x`` (Newton)."""
        x = np.asarray(x, dtype=float)
        z = np.linalg.solve(self.V, x - self.equilibrium).astype(complex)
        scale = 1.0 + np.max(np.abs(x - self.equilibrium))
        for _ in range(60):
            r = self.transform(z) - x
            if np.max(np.abs(r)) <= tol * scale:
                return z
            z = z - np.linalg.solve(self.transform_jacobian(z), r)
            if not np.all(np.isfinite(z)):
                break
        raise NotApplicable(
            "the initial state lies outside the region where the polynomial transformation "
            f"can be inverted (Newton did not converge; |x − x*| = {scale - 1:.3g})",
            {"initial_state": x.tolist()},
        )

    # -- structure ---------------------------------------------------------------------
    def pairs(self) -> dict[int, int]:
        """The conjugate pairs of eigen-coordinates: ``{i: j}`` where ``λ_j = conj(λ_i)``
        (within ``resonance_tol``), both ways round; real eigenvalues have no entry.

        A real state is a conjugate pair of coordinates ``(z_i, z_j = z̄_i)``; the oscillating
        modes are the ``i`` with ``Im λ_i > 0``.
        """
        lam = self.eigenvalues
        tol = self.resonance_tol
        pair: dict[int, int] = {}
        for i in range(self.n):
            if abs(lam[i].imag) <= tol:
                continue
            for j in range(self.n):
                if j != i and abs(lam[j] - lam[i].conjugate()) <= tol and j not in pair:
                    if i in pair:
                        break
                    pair[i], pair[j] = j, i
                    break
        return pair

    def _terms(self, i: int, degree_from: int = 2) -> list[tuple[np.ndarray, complex]]:
        scale = max(1.0, float(np.max(np.abs(self.eigenvalues))))
        out = []
        start = int(self.algebra.sizes[degree_from - 1])
        for m in np.flatnonzero(np.abs(self.field[i, start:]) > 1e-13 * scale) + start:
            out.append((self.algebra.exponents[m], complex(self.field[i, m])))
        return out

    def structure(self) -> dict[str, Any]:
        """How the normal form can be solved.

        Returns a dict with ``integrable`` (every resonant term of ``ż_j`` is ``z_j`` times
        invariants ``z_l z̄_l`` and constant coordinates), ``conservative`` (those
        invariants are constant: no amplitude-dependent growth or decay), ``linear`` (no
        nonlinear term is left), ``pairs``, ``constants`` and, where not integrable, the
        offending ``resonances``.
        """
        n, lam, tol = self.n, self.eigenvalues, self.resonance_tol
        pair = self.pairs()
        linear = all(not self._terms(i) for i in range(n))
        constants = [
            i
            for i in range(n)
            if abs(lam[i]) <= tol
            and not self._terms(i)
            and not np.any(self.N[i])
            and not np.any(self.field[i, 1 : 1 + n])
        ]
        offending = []
        for i in range(n):
            for m, c in self._terms(i):
                p = m.copy()
                p[i] -= 1
                ok = p.min() >= 0
                if ok:
                    for j in range(n):
                        if p[j] == 0 or j in constants:
                            continue
                        if j not in pair or p[pair[j]] != p[j]:
                            ok = False
                            break
                if not ok:
                    offending.append(
                        {"component": i, "monomial": m.tolist(), "coefficient": [c.real, c.imag]}
                    )
        jordan = bool(np.any(self.N))
        integrable = not offending and (not jordan or linear)
        conservative = False
        if integrable:
            conservative = all(
                abs(c.real) <= 1e-9 * max(1.0, abs(c)) for i in pair for _, c in self._terms(i)
            )
        return {
            "integrable": integrable,
            "linear": linear,
            "conservative": conservative,
            "jordan_blocks": jordan,
            "pairs": {int(k): int(v) for k, v in pair.items()},
            "constants": constants,
            "resonances": offending,
        }

    def rates(self, z0: np.ndarray) -> np.ndarray:
        """``P_j = F_j(z)/z_j`` evaluated at the invariants of ``z0`` (integrable case)."""
        out = np.array(self.eigenvalues, dtype=complex)
        for i in range(self.n):
            for m, c in self._terms(i):
                p = m.copy()
                p[i] -= 1
                out[i] += c * np.prod(z0**p)
        return out

    def amplitude_growth(self, z0: np.ndarray) -> np.ndarray:
        """``d ln|z_j|/dt = Re P_j`` at ``z0`` (0 for a conservative normal form)."""
        return self.rates(z0).real

    # -- solving -----------------------------------------------------------------------
    def solve(self, x0: Sequence[float], max_truncation_ratio: float = 0.1) -> AnalyticSolution:
        """``x(t)`` from the real initial state ``x0`` as a finite sum of harmonics.

        ``x0`` must lie where the truncated transformation can be trusted: where its
        top-degree terms at ``z(0)`` exceed ``max_truncation_ratio`` times its linear terms
        (outside the series' region of convergence, where Newton may even land on a
        spurious root), the solution is refused.

        Raises
        ------
        NotApplicable
            Where the normal form is not integrable in closed form (internal resonance,
            Jordan blocks with nonlinear terms, amplitudes that grow or decay with the
            amplitude itself — see :meth:`limit_cycles` for those), or ``x0`` is outside
            the transformation's range.
        """
        st = self.structure()
        if not st["integrable"]:
            raise NotApplicable(
                "the normal form keeps resonant terms that couple the modes (internal "
                "resonance or near-resonance), so it has no closed-form solution; "
                f"{len(st['resonances'])} such terms",
                {"resonances": st["resonances"][:20]},
            )
        if not st["linear"] and not st["conservative"]:
            raise NotApplicable(
                "the normal form's amplitudes change with the amplitude (damping or "
                "self-excitation at nonlinear order): x(t) is not a finite sum of harmonics "
                "with constant amplitudes; see NormalForm.limit_cycles()",
                {},
            )
        z0 = self.to_normal(x0)
        ratio = self._truncation_ratio(z0)
        if not ratio <= max_truncation_ratio:
            raise NotApplicable(
                f"the initial state is outside the region where the degree-{self.order} "
                f"series can be trusted: its top-degree terms are {ratio:.2g} of its linear "
                f"terms there (limit {max_truncation_ratio:g}); start closer to the "
                "equilibrium or raise the order",
                {"truncation_ratio": ratio, "initial_state": list(map(float, x0))},
            )
        from robomodel.analytic.solution import AnalyticSolution  # it imports this module

        rates = self.rates(z0)
        return AnalyticSolution.build(self, z0, rates)

    def limit_cycles(self, mode: int, parameters: Mapping[int, float] | None = None) -> list[dict]:
        """Periodic orbits of one oscillating mode: ``Re P_mode(I) = 0`` with ``I = |z|² > 0``.

        Parameters
        ----------
        mode : int
            Index of an eigen-coordinate with a conjugate partner.
        parameters : {state index: value}
            Values of the constant coordinates (unfolded parameters), in the state's units.

        Returns
        -------
        list of dict with ``invariant`` (I), ``frequency`` (rad/s), ``stable`` and
        ``amplitude`` (max |x_k − x*_k| over the orbit, per state).
        """
        st = self.structure()
        pair = st["pairs"]
        if mode not in pair:
            raise ValueError(f"eigen-coordinate {mode} is not an oscillating mode")
        if not st["integrable"]:
            raise NotApplicable("the normal form is not integrable (internal resonance)", {})
        zc = np.zeros(self.n, dtype=complex)
        for k, v in (parameters or {}).items():
            zc[k] = np.linalg.solve(self.V, np.eye(self.n)[k] * v)[k]  # constant coordinate
        # Re P_mode as a polynomial in I (other modes at rest).
        coeffs: dict[int, complex] = {0: complex(self.eigenvalues[mode])}
        for m, c in self._terms(mode):
            p = m.copy()
            p[mode] -= 1
            others = [j for j in range(self.n) if p[j] and j not in (mode, pair[mode])]
            if any(j not in st["constants"] for j in others):
                continue
            k = int(p[mode])
            coeffs[k] = coeffs.get(k, 0) + c * np.prod(zc[others] ** p[others])
        deg = max(coeffs)
        poly = np.array([coeffs.get(k, 0).real for k in range(deg, -1, -1)])
        cycles = []
        for root in np.roots(poly) if deg else []:
            if abs(root.imag) > 1e-9 * max(1, abs(root)) or root.real <= 0:
                continue
            inv = float(root.real)
            slope = sum(k * coeffs[k].real * inv ** (k - 1) for k in coeffs if k)
            freq = sum(coeffs[k].imag * inv**k for k in coeffs)
            z = zc.copy()
            z[mode] = z[pair[mode]] = math.sqrt(inv)
            lo, hi = self._orbit_extremes(z, mode, pair[mode])
            cycles.append(
                {
                    "invariant": inv,
                    "frequency": float(freq),
                    "stable": bool(slope < 0),
                    "peak": hi.tolist(),
                    "trough": lo.tolist(),
                    "amplitude": ((hi - lo) / 2).tolist(),
                    "truncation_ratio": self._truncation_ratio(z),
                }
            )
        return cycles

    def _orbit(self, z: np.ndarray, mode: int, partner: int, theta: np.ndarray) -> np.ndarray:
        zz = np.repeat(z[None], np.size(theta), axis=0)
        zz[:, mode] *= np.exp(1j * np.asarray(theta))
        zz[:, partner] *= np.exp(-1j * np.asarray(theta))
        return self.transform(zz).real

    def _orbit_extremes(self, z: np.ndarray, mode: int, partner: int):
        """Exact max and min of every state over the orbit ``z_mode = |z| e^{iθ}``."""
        theta = np.linspace(0, 2 * np.pi, 512, endpoint=False)
        x = self._orbit(z, mode, partner, theta)
        h = theta[1]
        lo, hi = np.empty(self.n), np.empty(self.n)
        for k in range(self.n):
            for sign, out in ((1.0, hi), (-1.0, lo)):
                t0 = theta[int(np.argmax(sign * x[:, k]))]
                r = scipy.optimize.minimize_scalar(
                    lambda th, k=k, sign=sign: -sign * self._orbit(z, mode, partner, [th])[0, k],
                    bounds=(t0 - h, t0 + h),
                    method="bounded",
                    options={"xatol": 1e-12},
                )
                out[k] = -sign * r.fun if r.success else sign * np.max(sign * x[:, k])
        return lo, hi

    def _truncation_ratio(self, z: np.ndarray) -> float:
        """Size of the top-degree terms of ``x − x*`` against the linear ones at ``z``:
        where it is not small, the truncated series cannot be trusted there."""
        X = self.V @ self.psi
        mon = np.abs(self.algebra.monomials(np.asarray(z, dtype=complex)))
        top = int(self.algebra.sizes[self.order - 1])
        lin = np.abs(X[:, 1 : 1 + self.n]) @ mon[1 : 1 + self.n]
        last = np.abs(X[:, top:]) @ mon[top:]
        return float(np.max(last) / max(np.max(lin), 1e-300))

    def backbone(self, mode: int, invariants: Sequence[float]) -> list[dict[str, Any]]:
        """Amplitude–frequency curve of one mode of a conservative normal form.

        For each ``I = |z_mode|²`` (the other modes at rest) gives the frequency (rad/s) and
        the amplitude ``max |x_k − x*_k|`` of every state over the orbit.
        """
        pair = self.pairs()
        if mode not in pair:
            raise ValueError(f"eigen-coordinate {mode} is not an oscillating mode")
        out = []
        for inv in invariants:
            z = np.zeros(self.n, dtype=complex)
            z[mode] = z[pair[mode]] = math.sqrt(inv)
            freq = float(self.rates(z)[mode].imag)
            lo, hi = self._orbit_extremes(z, mode, pair[mode])
            amp = np.maximum(hi - self.equilibrium, self.equilibrium - lo)
            out.append(
                {
                    "invariant": float(inv),
                    "frequency": freq,
                    "amplitude": amp.tolist(),
                    "truncation_ratio": self._truncation_ratio(z),
                }
            )
        return out

    # -- printing ----------------------------------------------------------------------
    def _z_symbols(self) -> list[sp.Symbol]:
        pair = self.pairs()
        names = []
        for i in range(self.n):
            j = pair.get(i)
            if j is not None and j < i:
                names.append(sp.Symbol(f"zb{j + 1}"))
            else:
                names.append(sp.Symbol(f"z{i + 1}"))
        return names

    def expressions(self, digits: int = 8) -> dict[str, list[sp.Expr]]:
        """The normal form ``F`` and the transformation ``x(z)`` as sympy expressions.

        Coordinates ``z_k`` of a conjugate pair print as ``zk`` and ``zbk`` (``z̄_k``).
        """
        z = self._z_symbols()

        def poly(coeffs: np.ndarray) -> sp.Expr:
            terms = []
            for idx in np.flatnonzero(np.abs(coeffs) > 1e-12 * max(1.0, np.abs(coeffs).max())):
                c = complex(coeffs[idx])
                # Parts below 1e-9 of the coefficient are round-off, not physics.
                re = c.real if abs(c.real) > 1e-9 * abs(c) else 0.0
                im = c.imag if abs(c.imag) > 1e-9 * abs(c) else 0.0
                cc = (
                    sp.Float(re, digits) + sp.I * sp.Float(im, digits)
                    if im
                    else sp.Float(re, digits)
                )
                mon = sp.Mul(*[z[v] ** int(e) for v, e in enumerate(self.algebra.exponents[idx])])
                terms.append(cc * mon)
            return sp.Add(*terms)

        field_exprs = [poly(row) for row in self.field]
        x_exprs = []
        xp = self.V @ self.psi
        for i in range(self.n):
            x_exprs.append(sp.Float(self.equilibrium[i], digits) + poly(xp[i]))
        return {"coordinates": z, "field": field_exprs, "transformation": x_exprs}

    def polar_form(self, digits: int = 8) -> list[dict[str, str]]:
        """Amplitude–phase equations ``ṙ_k = r_k Re P_k``, ``θ̇_k = Im P_k`` of each mode,
        in ``I_l = r_l²``; only for an integrable normal form."""
        st = self.structure()
        if not st["integrable"]:
            return []
        pair = st["pairs"]
        out = []
        r = {i: sp.Symbol(f"r{i + 1}", nonnegative=True) for i in pair if pair[i] > i}
        consts = {i: sp.Symbol(f"c{i + 1}") for i in st["constants"]}
        for i in sorted(r):
            growth, freq = (
                sp.Float(self.eigenvalues[i].real, digits),
                sp.Float(self.eigenvalues[i].imag, digits),
            )
            for m, c in self._terms(i):
                p = m.copy()
                p[i] -= 1
                mon = sp.Integer(1)
                for j in range(self.n):
                    if p[j] == 0:
                        continue
                    if j in r:
                        mon *= r[j] ** (2 * int(p[j]))
                    elif j in consts:
                        mon *= consts[j] ** int(p[j])
                if abs(c.real) > 1e-9 * abs(c):
                    growth += sp.Float(c.real, digits) * mon
                if abs(c.imag) > 1e-9 * abs(c):
                    freq += sp.Float(c.imag, digits) * mon
            out.append(
                {
                    "mode": f"z{i + 1}",
                    "amplitude": sp.sstr(r[i] * growth),
                    "phase": sp.sstr(freq),
                    "amplitude_expr": r[i] * growth,
                    "phase_expr": freq,
                }
            )
        return out

    def summary(self) -> dict[str, Any]:
        """Plain data: spectrum, divisors, structure and the normal form as text."""
        ex = self.expressions()
        return {
            "order": self.order,
            "states": list(self.system.names),
            "equilibrium": self.equilibrium.tolist(),
            "eigenvalues": [[complex(v).real, complex(v).imag] for v in self.eigenvalues],
            "jordan_blocks": bool(np.any(self.N)),
            "structure": self.structure(),
            "smallest_divisors": self.small_divisors,
            "near_resonances": self.near_resonances,
            "normal_form": [
                f"d{z}/dt = {sp.sstr(f)}"
                for z, f in zip(ex["coordinates"], ex["field"], strict=True)
            ],
            "polar_form": [
                {k: v for k, v in p.items() if not k.endswith("_expr")} for p in self.polar_form()
            ],
            "transformation": [
                f"{name} = {sp.sstr(e)}"
                for name, e in zip(self.system.names, ex["transformation"], strict=True)
            ],
            "notes": list(self.notes),
        }
