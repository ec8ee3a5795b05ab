"""The method of polynomial transformations: Poincaré–Dulac normal forms of ẋ = f(x).

This is the method the seed paper cites for its q1, q2, q4 (refs. [11], [12]: Melnikov et
al., the modified Poincaré–Dulac method), implemented as a general solver:

1. find an equilibrium ``x*`` of ``f`` near the expansion point;
2. Taylor-expand ``f`` about it to degree N — by power-series arithmetic
   (:mod:`robomodel.analytic.power_series`), so trigonometric terms and ``M(q)⁻¹`` are expanded
   exactly;
3. bring the linear part to Jordan form, ``A V = V J`` (complex eigen-coordinates ``z``);
4. for k = 2..N find the degree-k terms of the near-identity change ``x = x* + V ψ(z)`` and
   of the normal form ``ż = F(z)`` from the conjugacy ``f(x* + Vψ(z)) = V Dψ(z) F(z)``:
   the degree-k remainder ``r_k`` splits by the divisors ``⟨m, λ⟩ − λ_j`` into a resonant
   part (kept in ``F``) and a non-resonant part (removed by the homological equation
   ``Dψ_k J z − J ψ_k = r_k − F_k``; Jordan blocks by a terminating Neumann series);
5. solve the normal form where it is integrable — every resonant term of ``ż_j`` is
   ``z_j`` times a product of invariants ``z_l z̄_l`` and constant coordinates — which gives
   ``x(t)`` as a finite sum of harmonics ``t^p e^{σt}(a cos νt + b sin νt)`` with
   amplitude-dependent frequencies ``ν``.

Small parameters (damping, detuning) are unfolded as extra states with zero rate, and
periodic forcing becomes extra oscillator states (the autonomous form), see
:meth:`System.from_sympy`.

Applicability is decided, not assumed: with no equilibrium, a nilpotent linear part, or
resonances that leave a non-integrable normal form, :class:`NotApplicable` is raised (or the
solution is refused) with the reason; divisors below ``near_resonance`` are reported and
kept in the normal form rather than divided by.

Examples
--------
Duffing's oscillator ``x'' + x + 0.1 x³ = 0`` from ``x(0) = 0.5``:

>>> import sympy as sp
>>> x, v = sp.symbols("x v")
>>> system = System.from_sympy([x, v], [v, -x - sp.Rational(1, 10) * x**3])
>>> nf = normal_form(system, order=5)
>>> solution = nf.solve([0.5, 0.0])
>>> round(solution.frequencies[0], 6)  # rad/s; exact (elliptic integrals): 1.0093243
1.009322
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import scipy.linalg
import scipy.optimize
import sympy as sp

from robomodel.analytic.power_series import NAMESPACE, Algebra, Series

__all__ = [
    "System",
    "NotApplicable",
    "NormalForm",
    "AnalyticSolution",
    "HarmonicTerm",
    "normal_form",
    "find_equilibrium",
    "jordan_basis",
]


class NotApplicable(Exception):
    """The method does not apply here; ``reason`` says why, ``details`` gives the numbers."""

    def __init__(self, reason: str, details: Mapping[str, Any] | None = None) -> None:
        super().__init__(reason)
        self.reason = reason
        self.details = dict(details or {})


# -- the system -------------------------------------------------------------------------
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
        numbers
        and :class:`~robomodel.analytic.power_series.Series` alike.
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
        return _as_series(self.rhs(alg.variables(list(x0))), alg, order)


def _as_series(values: Sequence[Any], alg: Algebra, order: int) -> list[Series]:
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

        sol = scipy.optimize.least_squares(residual, x[free], jac=jacobian, xtol=1e-15,
                                           ftol=1e-15, gtol=1e-15, method="lm")  # fmt: skip
        x[free] = sol.x
    return x, float(np.max(np.abs(np.real(system(x))))) if n else 0.0


def linear_part(system: System, x0: Sequence[float]) -> np.ndarray:
    """The Jacobian ``Df(x0)``, exactly (order-1 series), shape (n, n)."""
    series = system.taylor(x0, 1)
    return np.array([s.coeffs[1 : 1 + system.n] for s in series])


# -- Jordan basis -----------------------------------------------------------------------
def _null(B: np.ndarray, tol: float) -> np.ndarray:
    _, s, vh = np.linalg.svd(B)
    rank = int(np.sum(s > tol))
    return vh[rank:].conj().T


def jordan_basis(A: np.ndarray, tol: float = 1e-7) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``A V = V J`` with ``J = diag(λ) + N``, ``N`` ones on the superdiagonal in chains.

    Eigenvalues closer than ``tol·max(1, |λ|max)`` are one cluster; a cluster whose
    eigenvectors do not span it gets Jordan chains from the kernels of ``(A − λI)^k``.
    Conjugate eigenvalues get conjugate columns, so real states map to conjugate pairs.

    Returns
    -------
    V : (n, n) complex
    lam : (n,) complex
    N : (n, n) float, nilpotent
    """
    A = np.asarray(A, dtype=float)
    n = A.shape[0]
    if n == 0:
        return np.zeros((0, 0), complex), np.zeros(0, complex), np.zeros((0, 0))
    ev, W = np.linalg.eig(A)
    scale = max(1.0, float(np.max(np.abs(ev))))
    ctol = tol * scale
    # Loose clusters: a Jordan block of size k splits numerically by about eps^(1/k).
    clusters: list[list[int]] = []
    for i, e in enumerate(ev):
        for c in clusters:
            if abs(ev[c[0]] - e) <= max(ctol, 1e-4 * scale) and abs(ev[c].mean() - e) < 1e-3 * (
                scale
            ):
                c.append(i)
                break
        else:
            clusters.append([i])
    cols: list[np.ndarray] = []
    lams: list[complex] = []
    sup: list[bool] = []  # True where column k is the next vector of the chain of k-1
    done: dict[int, tuple[list[np.ndarray], list[complex], list[bool]]] = {}
    for ci, c in enumerate(clusters):
        lam = complex(ev[c].mean())
        if abs(lam.imag) <= ctol:
            lam = complex(lam.real, 0.0)
        partner = next(
            (cj for cj in done if abs(complex(ev[clusters[cj]].mean()).conjugate() - lam) <= ctol),
            None,
        ) if lam.imag < 0 else None  # fmt: skip
        if partner is not None:
            pc, plams, psup = done.pop(partner)
            vecs, vlams, flags = [v.conj() for v in pc], [x.conjugate() for x in plams], psup
        elif np.abs(ev[c] - ev[c[0]]).max() > ctol and _independent(W[:, c]):
            # Close but distinct eigenvalues with independent eigenvectors: no Jordan block.
            vecs = [W[:, i] / np.linalg.norm(W[:, i]) for i in c]
            vlams, flags = [complex(ev[i]) for i in c], [False] * len(c)
        else:
            vecs, flags = _cluster_chains(A, lam, len(c), tol * scale)
            vlams = [lam] * len(vecs)
        if lam.imag > 0:
            done[ci] = (vecs, vlams, flags)
        cols += vecs
        lams += vlams
        sup += flags
    V = np.array(cols).T
    lam_arr = np.array(lams)
    N = np.zeros((n, n))
    for k in range(1, n):
        if sup[k]:
            N[k - 1, k] = 1.0
    if V.shape != (n, n) or np.linalg.matrix_rank(V) < n:
        raise NotApplicable(
            "could not find a Jordan basis of the linear part (eigenvalues too close to call)",
            {"eigenvalues": ev.tolist()},
        )
    return V, lam_arr, N


def _independent(vectors: np.ndarray) -> bool:
    """Unit-normalised columns far from linear dependence (smallest singular value)."""
    unit = vectors / np.linalg.norm(vectors, axis=0)
    return bool(np.linalg.svd(unit, compute_uv=False).min() > 1e-6)


def _cluster_chains(A: np.ndarray, lam: complex, mult: int, tol: float):
    n = A.shape[0]
    B = A - lam * np.eye(n)
    if mult == 1:
        v = _null(B, max(tol, 1e-12))
        if v.shape[1] == 0:
            w, vv = np.linalg.eig(A)
            v = vv[:, [int(np.argmin(np.abs(w - lam)))]]
        v = v[:, 0]
        if abs(lam.imag) == 0:
            v = v.real.astype(complex) if np.allclose(v.imag, 0) else v
        return [v / np.linalg.norm(v)], [False]
    rtol = max(tol, 1e-9) * max(1.0, np.linalg.norm(A))
    kernels = [np.zeros((n, 0), complex)]
    P = np.eye(n, dtype=complex)
    while kernels[-1].shape[1] < mult and len(kernels) <= mult:
        P = P @ B
        kernels.append(_null(P, rtol * len(kernels)))
    top = len(kernels) - 1
    if kernels[-1].shape[1] != mult:
        raise NotApplicable(
            f"the eigenvalue {lam:.6g} is repeated {mult} times but its generalized eigenspace "
            "could not be resolved numerically",
            {"eigenvalue": [lam.real, lam.imag]},
        )
    chains: list[list[np.ndarray]] = []
    for s in range(top, 0, -1):
        existing = [kernels[s - 1]]
        for ch in chains:
            if len(ch) >= s:
                existing.append(ch[s - 1][:, None])
        S = np.concatenate(existing, axis=1)
        if S.shape[1]:
            q, _ = np.linalg.qr(S)
            rq = np.linalg.matrix_rank(S, rtol)
            q = q[:, :rq]
            rest = kernels[s] - q @ (q.conj().T @ kernels[s])
        else:
            rest = kernels[s]
        u, sv, _ = np.linalg.svd(rest)
        count = int(np.sum(sv > rtol * 10))
        for t in range(count):
            v = u[:, t]
            chain = [v]
            for _ in range(s - 1):
                chain.insert(0, B @ chain[0])
            chains.append(chain)  # chain[0] eigenvector ... chain[-1] top
    vecs, flags = [], []
    for ch in chains:
        for k, v in enumerate(ch):
            vecs.append(v)
            flags.append(k > 0)
    return vecs, flags


# -- the solver -------------------------------------------------------------------------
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
    def _pairs(self) -> dict[int, int]:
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
        pair = self._pairs()
        linear = all(not self._terms(i) for i in range(n))
        constants = [
            i for i in range(n) if abs(lam[i]) <= tol and not self._terms(i)
            and not np.any(self.N[i]) and not np.any(self.field[i, 1:1 + n])
        ]  # fmt: skip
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
                    offending.append({"component": i, "monomial": m.tolist(),
                                      "coefficient": [c.real, c.imag]})  # fmt: skip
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
            cycles.append({
                "invariant": inv,
                "frequency": float(freq),
                "stable": bool(slope < 0),
                "peak": hi.tolist(),
                "trough": lo.tolist(),
                "amplitude": ((hi - lo) / 2).tolist(),
                "truncation_ratio": self._truncation_ratio(z),
            })  # fmt: skip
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
                    bounds=(t0 - h, t0 + h), method="bounded",
                    options={"xatol": 1e-12})  # fmt: skip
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
        pair = self._pairs()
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
        return out  # fmt: skip

    # -- printing ----------------------------------------------------------------------
    def _z_symbols(self) -> list[sp.Symbol]:
        pair = self._pairs()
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
                cc = sp.Float(re, digits) + sp.I * sp.Float(im, digits) if im else sp.Float(
                    re, digits)  # fmt: skip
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
            growth, freq = sp.Float(self.eigenvalues[i].real, digits), sp.Float(
                self.eigenvalues[i].imag, digits)  # fmt: skip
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
            out.append({"mode": f"z{i + 1}", "amplitude": sp.sstr(r[i] * growth),
                        "phase": sp.sstr(freq), "amplitude_expr": r[i] * growth,
                        "phase_expr": freq})  # fmt: skip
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
            "normal_form": [f"d{z}/dt = {sp.sstr(f)}" for z, f in zip(ex["coordinates"],
                                                                    ex["field"], strict=True)],
            "polar_form": [{k: v for k, v in p.items() if not k.endswith("_expr")}
                           for p in self.polar_form()],
            "transformation": [f"{name} = {sp.sstr(e)}" for name, e in zip(
                self.system.names, ex["transformation"], strict=True)],
            "notes": list(self.notes),
        }  # fmt: skip


def normal_form(
    system: System,
    order: int = 5,
    *,
    point: Sequence[float] | None = None,
    resonance_tol: float = 1e-8,
    near_resonance: float = 1e-3,
    equilibrium_tol: float = 1e-8,
    progress: Callable[[int, int], None] | None = None,
) -> NormalForm:
    """The Poincaré–Dulac normal form of ``system`` about an equilibrium, to degree ``order``.

    Parameters
    ----------
    system : System
    order : int
        Truncation degree N (2 ≤ N).
    point : array_like, optional
        Where to look for the equilibrium (default ``system.point``).
    resonance_tol : float
        A divisor ``|⟨m, λ⟩ − λ_j|`` below ``resonance_tol · max(1, |λ|max)`` is a resonance.
    near_resonance : float
        Divisors below ``near_resonance · max(1, |λ|max)`` are kept in the normal form too
        (as detuned resonances) and reported, instead of being divided by.
    equilibrium_tol : float
        The largest ``max |f(x*)|`` accepted as an equilibrium (in the states' rate units).
    progress : callable(k, order), optional
        Called after each degree.

    Raises
    ------
    NotApplicable
        No equilibrium near ``point``; a nilpotent linear part (every eigenvalue of the
        physical states 0), or a Jordan block at eigenvalue 0 (secular drift).
    """
    if order < 2:
        raise ValueError(f"order must be at least 2, not {order}")
    n = system.n
    x0, res = find_equilibrium(system, point)
    if res > equilibrium_tol:
        raise NotApplicable(
            f"no equilibrium: the smallest |f(x)| found near the expansion point is {res:.3g} "
            "(rates never all vanish, so there is no point to expand about)",
            {"closest_state": x0.tolist(), "residual": res,
             "rates_there": np.real(system(x0)).tolist()},
        )  # fmt: skip
    A = linear_part(system, x0).real
    V, lam, N = jordan_basis(A)
    scale = max(1.0, float(np.max(np.abs(lam))))
    # Round-off real (or imaginary) parts of the spectrum are zero: a conservative system's
    # centre must stay a centre, or its divisors pick up spurious damping.
    snap = 1e-12 * scale
    lam = np.where(np.abs(lam.real) <= snap, 0.0, lam.real) + 1j * np.where(
        np.abs(lam.imag) <= snap, 0.0, lam.imag)  # fmt: skip
    special = set(system.parameters)
    physical = [i for i in range(n) if i not in special]
    sub = A[np.ix_(physical, physical)]
    sub_ev = np.linalg.eigvals(sub) if physical else np.zeros(0)
    if physical and np.all(np.abs(sub_ev) <= resonance_tol * scale):
        raise NotApplicable(
            "the linear part is nilpotent (every eigenvalue is 0): there is no linear "
            "oscillation or decay to normalise about, the motion drifts away polynomially "
            "in t",
            {"equilibrium": x0.tolist(), "eigenvalues": [[v.real, v.imag] for v in sub_ev]},
        )
    zero_jordan = [k for k in range(1, n) if N[k - 1, k] and abs(lam[k]) <= resonance_tol * scale]
    if zero_jordan:
        raise NotApplicable(
            "the linear part has a Jordan block at eigenvalue 0 (a free coordinate that drifts "
            "linearly in t): the near-identity transformations cannot remove the secular terms",
            {"equilibrium": x0.tolist(), "eigenvalues": [[v.real, v.imag] for v in lam]},
        )
    Vinv = np.linalg.inv(V)
    alg = Algebra(n, order)
    M = alg.size
    psi = np.zeros((n, M), dtype=complex)
    field_c = np.zeros((n, M), dtype=complex)
    J = np.diag(lam) + N
    for i in range(n):
        psi[i, 1 + i] = 1.0
        field_c[i, 1 : 1 + n] = J[i]
    small: list[tuple[float, int, tuple[int, ...], int]] = []
    near: list[dict] = []
    nz = [(k - 1, k) for k in range(1, n) if N[k - 1, k]]
    for k in range(2, order + 1):
        lo, hi = int(alg.sizes[k - 1]), int(alg.sizes[k])
        # psi and field have no degree-k terms yet: these are psi_{<k} and F_{<k}.
        ps = [Series(alg, psi[i, :hi].copy(), k) for i in range(n)]
        Y = [x0[i] + sum(V[i, j] * ps[j] for j in range(n) if V[i, j] != 0) for i in range(n)]
        Y = [y if isinstance(y, Series) else alg.constant(complex(y), k) for y in Y]
        fY = _as_series(system.rhs(Y), alg, k)
        fk = np.array([s.coeffs[lo:hi] for s in fY])
        G = Vinv @ fk
        P = np.zeros_like(G)
        Fs = [field_c[j, :hi] for j in range(n)]
        for i in range(n):
            for j in range(n):
                d = alg.derivative(psi[i], j, order)  # exact: psi is a polynomial
                if not np.any(d[1:hi]):
                    continue
                dser = np.zeros(hi, dtype=complex)
                dser[: min(hi, d.size)] = d[: min(hi, d.size)]
                dser[0] = 0  # the identity part pairs with F_k, which is still unknown
                P[i] += alg.multiply(dser, Fs[j], k)[lo:hi]
        r = G - P
        exps = alg.exponents[lo:hi]
        div = (exps @ lam)[None, :] - lam[:, None]
        mag = np.abs(div)
        resonant = mag <= resonance_tol * scale
        nearly = (~resonant) & (mag <= near_resonance * scale)
        for i, m in zip(*np.nonzero(nearly & (np.abs(r) > 0)), strict=True):
            near.append({"degree": k, "component": int(i), "monomial": exps[m].tolist(),
                         "divisor": [div[i, m].real, div[i, m].imag]})  # fmt: skip
        keep = resonant | nearly
        field_c[:, lo:hi] = np.where(keep, r, 0)
        rhs = np.where(keep, 0, r)
        with np.errstate(divide="ignore", invalid="ignore"):
            sol = np.where(keep, 0, rhs / np.where(keep, 1, div))
        if nz and np.any(rhs):
            sol = _neumann(alg, k, lo, hi, rhs, div, keep, nz)
        psi[:, lo:hi] = sol
        for i, m in zip(*np.nonzero(~keep & (np.abs(r) > 1e-14)), strict=True):
            small.append((float(mag[i, m]), int(i), tuple(exps[m].tolist()), k))
        if len(small) > 64:
            small = sorted(small)[:16]
        if progress:
            progress(k, order)
    small = sorted(small)[:10]
    notes = []
    if np.any(sub_ev.real > resonance_tol * scale):
        notes.append("the equilibrium is unstable (an eigenvalue has a positive real part): "
                     "the series describe the motion only while it stays small")  # fmt: skip
    return NormalForm(
        system=system,
        order=order,
        algebra=alg,
        equilibrium=x0,
        eigenvalues=lam,
        V=V,
        N=N,
        psi=psi,
        field=field_c,
        resonance_tol=resonance_tol * scale,
        small_divisors=[{"divisor": d, "component": i, "monomial": list(m), "degree": k}
                        for d, i, m, k in small],
        near_resonances=near,
        notes=notes,
    )  # fmt: skip


def _neumann(alg, k, lo, hi, rhs, div, keep, nz):
    """Solve ``(L_D + L_N) ψ = rhs`` on the non-resonant part by a terminating series."""
    exps = alg.exponents[lo:hi]
    index = {tuple(e): t for t, e in enumerate(exps.tolist())}
    n = rhs.shape[0]

    def L_N(psi: np.ndarray) -> np.ndarray:
        out = np.zeros_like(psi)
        # Dψ · N z: N z has component (j) = z_{j+1} for each chain link (j, j+1).
        for j, jn in nz:
            for t, e in enumerate(exps):
                if e[j] == 0:
                    continue
                e2 = e.copy()
                e2[j] -= 1
                e2[jn] += 1
                out[:, index[tuple(e2.tolist())]] += e[j] * psi[:, t]
            # − N ψ: row j gets ψ_{j+1}
            out[j] -= psi[jn]
        return out

    sol = np.where(keep, 0, rhs / np.where(keep, 1, div))
    for _ in range(n * (k + 1) + 2):
        new = np.where(keep, 0, (rhs - L_N(sol)) / np.where(keep, 1, div))
        if np.allclose(new, sol, rtol=0, atol=1e-15 * (1 + np.abs(sol).max())):
            return new
        sol = new
    return sol


# -- solutions --------------------------------------------------------------------------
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
        pair = nf._pairs()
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
