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
:meth:`robomodel.analytic.system.System.from_sympy`.

Applicability is decided, not assumed: with no equilibrium, a nilpotent linear part, or
resonances that leave a non-integrable normal form,
:class:`~robomodel.analytic.system.NotApplicable` is raised (or the solution is refused) with
the reason; divisors below ``near_resonance`` are reported and kept in the normal form rather
than divided by.

This module is the solver (steps 1–4). The system, its equilibrium and its linear part are
in :mod:`robomodel.analytic.system`, the Jordan basis in :mod:`robomodel.analytic.jordan`, the
result (:class:`~robomodel.analytic.result.NormalForm`: evaluation, structure, limit cycles,
backbones, printing) in :mod:`robomodel.analytic.result`, and step 5's closed-form ``x(t)``
in :mod:`robomodel.analytic.solution`.

Examples
--------
Duffing's oscillator ``x'' + x + 0.1 x³ = 0`` from ``x(0) = 0.5``:

>>> import sympy as sp
>>> from robomodel.analytic.system import System
>>> x, v = sp.symbols("x v")
>>> system = System.from_sympy([x, v], [v, -x - sp.Rational(1, 10) * x**3])
>>> nf = normal_form(system, order=5)
>>> solution = nf.solve([0.5, 0.0])
>>> round(solution.frequencies[0], 6)  # rad/s; exact (elliptic integrals): 1.0093243
1.009322
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

from robomodel.analytic.jordan import jordan_basis
from robomodel.analytic.power_series import Algebra, Series
from robomodel.analytic.result import NormalForm
from robomodel.analytic.system import (
    NotApplicable,
    System,
    as_series,
    find_equilibrium,
    linear_part,
)

__all__ = ["normal_form"]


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
    x0 = _equilibrium(system, point, equilibrium_tol)
    V, lam, N, scale, sub_ev = _linear_spectrum(system, x0, resonance_tol)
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
    tolerances = (resonance_tol * scale, near_resonance * scale)
    for k in range(2, order + 1):
        r = _degree_remainder(system, alg, x0, V, Vinv, psi, field_c, k)
        small += _solve_degree(alg, k, r, lam, N, tolerances, psi, field_c, near)
        if len(small) > 64:
            small = sorted(small)[:16]
        if progress:
            progress(k, order)
    small = sorted(small)[:10]
    notes = []
    if np.any(sub_ev.real > resonance_tol * scale):
        notes.append(
            "the equilibrium is unstable (an eigenvalue has a positive real part): "
            "the series describe the motion only while it stays small"
        )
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
        small_divisors=[
            {"divisor": d, "component": i, "monomial": list(m), "degree": k} for d, i, m, k in small
        ],
        near_resonances=near,
        notes=notes,
    )


def _equilibrium(system: System, point, equilibrium_tol: float) -> np.ndarray:
    """The equilibrium near ``point`` to expand about; :class:`NotApplicable` where the
    rates never all vanish there."""
    x0, res = find_equilibrium(system, point)
    if res > equilibrium_tol:
        raise NotApplicable(
            f"no equilibrium: the smallest |f(x)| found near the expansion point is {res:.3g} "
            "(rates never all vanish, so there is no point to expand about)",
            {
                "closest_state": x0.tolist(),
                "residual": res,
                "rates_there": np.real(system(x0)).tolist(),
            },
        )
    return x0


def _linear_spectrum(system: System, x0: np.ndarray, resonance_tol: float):
    """``(V, λ, N, scale, eigenvalues of the physical states)`` of the linear part at
    ``x0`` (its Jordan basis, ``scale = max(1, |λ|max)``); :class:`NotApplicable` where it
    is nilpotent or has a Jordan block at eigenvalue 0."""
    n = system.n
    A = linear_part(system, x0).real
    V, lam, N = jordan_basis(A)
    scale = max(1.0, float(np.max(np.abs(lam))))
    # Round-off real (or imaginary) parts of the spectrum are zero: a conservative system's
    # centre must stay a centre, or its divisors pick up spurious damping.
    snap = 1e-12 * scale
    lam = np.where(np.abs(lam.real) <= snap, 0.0, lam.real) + 1j * np.where(
        np.abs(lam.imag) <= snap, 0.0, lam.imag
    )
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
    return V, lam, N, scale, sub_ev


def _degree_remainder(system, alg, x0, V, Vinv, psi, field_c, k: int) -> np.ndarray:
    """The degree-``k`` terms of the homological equation's right-hand side, ``G − P``:
    the field through the transformation so far, less ``Dψ · F`` of the lower degrees."""
    n = system.n
    lo, hi = int(alg.sizes[k - 1]), int(alg.sizes[k])
    # psi and field have no degree-k terms yet: these are psi_{<k} and F_{<k}.
    ps = [Series(alg, psi[i, :hi].copy(), k) for i in range(n)]
    Y = [x0[i] + sum(V[i, j] * ps[j] for j in range(n) if V[i, j] != 0) for i in range(n)]
    Y = [y if isinstance(y, Series) else alg.constant(complex(y), k) for y in Y]
    fY = as_series(system.rhs(Y), alg, k)
    fk = np.array([s.coeffs[lo:hi] for s in fY])
    G = Vinv @ fk
    P = np.zeros_like(G)
    Fs = [field_c[j, :hi] for j in range(n)]
    for i in range(n):
        for j in range(n):
            d = alg.derivative(psi[i], j, alg.order)  # exact: psi is a polynomial
            if not np.any(d[1:hi]):
                continue
            dser = np.zeros(hi, dtype=complex)
            dser[: min(hi, d.size)] = d[: min(hi, d.size)]
            dser[0] = 0  # the identity part pairs with F_k, which is still unknown
            P[i] += alg.multiply(dser, Fs[j], k)[lo:hi]
    return G - P


def _solve_degree(alg, k: int, r, lam, N, tolerances, psi, field_c, near: list[dict]) -> list:
    """Solve the homological equation at degree ``k``: the resonant and near-resonant terms
    of ``r`` go to the normal form (``field_c``; the near ones appended to ``near``), the
    others are divided out into ``psi``. Returns the divisors divided by, as
    ``(|divisor|, component, monomial, degree)``."""
    resonance, near_resonance = tolerances
    n = psi.shape[0]
    lo, hi = int(alg.sizes[k - 1]), int(alg.sizes[k])
    nz = [(j - 1, j) for j in range(1, n) if N[j - 1, j]]
    exps = alg.exponents[lo:hi]
    div = (exps @ lam)[None, :] - lam[:, None]
    mag = np.abs(div)
    resonant = mag <= resonance
    nearly = (~resonant) & (mag <= near_resonance)
    for i, m in zip(*np.nonzero(nearly & (np.abs(r) > 0)), strict=True):
        near.append(
            {
                "degree": k,
                "component": int(i),
                "monomial": exps[m].tolist(),
                "divisor": [div[i, m].real, div[i, m].imag],
            }
        )
    keep = resonant | nearly
    field_c[:, lo:hi] = np.where(keep, r, 0)
    rhs = np.where(keep, 0, r)
    with np.errstate(divide="ignore", invalid="ignore"):
        sol = np.where(keep, 0, rhs / np.where(keep, 1, div))
    if nz and np.any(rhs):
        sol = _neumann(alg, k, lo, hi, rhs, div, keep, nz)
    psi[:, lo:hi] = sol
    return [
        (float(mag[i, m]), int(i), tuple(exps[m].tolist()), k)
        for i, m in zip(*np.nonzero(~keep & (np.abs(r) > 1e-14)), strict=True)
    ]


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
