"""The Jordan basis of the linear part: ``A V = V J`` on its own, and Jordan blocks through the
whole method (a critically damped oscillator; close but distinct frequencies, which are not a
block)."""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp
from oscillators import critically_damped, integrate

from robomodel.analytic.jordan import jordan_basis
from robomodel.analytic.normal_form import normal_form
from robomodel.analytic.system import System


def check_basis(A, V, lam, N):
    np.testing.assert_allclose(A @ V, V @ (np.diag(lam) + N), atol=1e-9)
    assert np.linalg.matrix_rank(V) == A.shape[0]
    assert set(np.unique(N)) <= {0.0, 1.0}
    assert not np.any(np.tril(N)) and not np.any(np.triu(N, 2))  # superdiagonal only


def test_oscillators_get_conjugate_columns():
    A = np.array([[0.0, 1.0, 0.0, 0.0], [-1.0, 0.0, 0.0, 0.0],
                  [0.0, 0.0, 0.0, 1.0], [0.0, 0.0, -4.0, -0.1]])  # fmt: skip
    V, lam, N = jordan_basis(A)
    check_basis(A, V, lam, N)
    assert not np.any(N)
    for i in range(4):
        if abs(lam[i].imag) > 0:
            j = int(np.argmin(np.abs(lam - lam[i].conjugate())))
            np.testing.assert_allclose(V[:, j], V[:, i].conj(), atol=1e-12)


@pytest.mark.parametrize("size", [2, 3])
def test_defective_eigenvalue_gets_one_chain(size):
    J = -2.0 * np.eye(size) + np.diag(np.ones(size - 1), 1)  # one block at λ = −2
    S = np.eye(size) + 0.3 * np.tri(size, k=-1)  # seen in a skewed basis
    A = S @ J @ np.linalg.inv(S)
    V, lam, N = jordan_basis(A)
    check_basis(A, V, lam, N)
    np.testing.assert_allclose(lam, -2.0, atol=1e-6)
    assert np.count_nonzero(N) == size - 1


def test_repeated_eigenvalue_with_independent_eigenvectors_is_no_block():
    A = np.diag([3.0, 3.0, -1.0])
    V, lam, N = jordan_basis(A)
    check_basis(A, V, lam, N)
    assert not np.any(N)


def test_empty_matrix():
    V, lam, N = jordan_basis(np.zeros((0, 0)))
    assert V.shape == (0, 0) and lam.shape == (0,) and N.shape == (0, 0)


def test_critically_damped_oscillator_with_jordan_block():
    nf2 = normal_form(critically_damped(), 2)
    np.testing.assert_allclose(nf2.eigenvalues, [-1, -1], atol=1e-12)
    assert np.count_nonzero(nf2.N) == 1
    st = nf2.structure()
    # Poincaré domain (Re λ < 0 for all): ⟨m, λ⟩ − λ_j = 1 − |m| ≠ 0, no resonance at all.
    assert st["linear"] and st["jordan_blocks"] and st["integrable"]
    assert not nf2.near_resonances
    assert min(d["divisor"] for d in nf2.small_divisors) == pytest.approx(1.0)
    x0 = [0.5, 0.0]
    t = np.linspace(0.0, 10.0, 1001)
    ref = integrate(lambda _, s: [s[1], -2 * s[1] - s[0] - 0.1 * s[0] ** 2], x0, 10.0, t_eval=t).y.T
    errors = []
    for order in (2, 3, 4, 5, 7):
        # At degree 2 the only nonlinear terms are the top ones (half the linear ones at
        # x = 0.5), so the default truncation guard (0.1) would refuse; allow it here.
        sol = normal_form(critically_damped(), order).solve(x0, max_truncation_ratio=1.0)
        assert sol.frequencies == []
        assert any(h.sigma == -1 and h.power == 1 for h in sol.terms)  # t e^{-t}
        assert max(h.power for h in sol.terms) == order  # (t e^{-t})^N at degree N
        errors.append(float(np.max(np.abs(sol(t) - ref))))
    # Measured: 5.3e-3, 1.3e-3, 1.7e-4, 2.0e-5, 1.9e-7.
    assert np.all(np.diff(errors) < 0), errors
    assert errors[-1] < 1e-6


def test_close_but_distinct_frequencies_are_not_a_jordan_block():
    """Two uncoupled Duffing oscillators with ω₂ = 1 + 1e-5: the eigenvalues fall into one
    loose cluster but have independent eigenvectors; each frequency must be that of its own
    oscillator alone (this used to be refused as 'eigenvalues too close to call')."""
    x, v, y, w = sp.symbols("x v y w")
    omega = 1 + 1e-5
    pair = System.from_sympy([x, v, y, w], [v, -x - 0.1 * x**3, w, -(omega**2) * y - 0.1 * y**3])
    nf = normal_form(pair, 5)
    assert not np.any(nf.N)
    freqs = nf.solve([0.1, 0.0, 0.2, 0.0]).frequencies
    single = [
        normal_form(System.from_sympy([x, v], [v, -(om**2) * x - 0.1 * x**3]), 5)
        .solve([a, 0.0]).frequencies[0]
        for om, a in ((1.0, 0.1), (omega, 0.2))
    ]  # fmt: skip
    np.testing.assert_allclose(sorted(freqs), sorted(single), rtol=1e-12)
