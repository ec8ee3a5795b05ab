"""The Jordan basis of the linear part: ``A V = V J``, ``J = diag(λ) + N``.

Examples
--------
A critically damped oscillator has one Jordan block at λ = −1:

>>> import numpy as np
>>> A = np.array([[0.0, 1.0], [-1.0, -2.0]])
>>> V, lam, N = jordan_basis(A)
>>> lam.real.round(9) + 0.0, N
(array([-1., -1.]), array([[0., 1.],
       [0., 0.]]))
>>> bool(np.allclose(A @ V, V @ (np.diag(lam) + N)))
True
"""

from __future__ import annotations

import numpy as np

from robomodel.analytic.system import NotApplicable

__all__ = ["jordan_basis"]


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
        partner = None
        if lam.imag < 0:  # the cluster of the conjugate eigenvalue, if done already
            conjugates = (
                cj for cj in done if abs(complex(ev[clusters[cj]].mean()).conjugate() - lam) <= ctol
            )
            partner = next(conjugates, None)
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
