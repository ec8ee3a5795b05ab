"""The optimization problem of :func:`~robomodel.studies.identification.excitation.excitation`:
the criterion ``log cond W_b``, its exact gradient and the limits, in the free Fourier
coefficients of the joints' motions."""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["ExcitationProblem", "standstill_velocity"]

_REFINE = 8  # the check of the limits between samples: this many times the samples
_FEASIBLE = 1e-6  # a point counts as within the sampled limits to this fraction of them


def standstill_velocity(qd: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``qd`` with the values within rounding of zero made zero (the rest points)."""
    return np.where(np.abs(qd) <= 1e-12 * (np.abs(a) + np.abs(b)).sum(axis=1), 0.0, qd)


def _eliminate(harmonics: int, rest: bool) -> np.ndarray:
    """E (2L, m): a joint's ``[a_1..a_L, b_1..b_L] = E z``; with ``rest`` the first
    harmonic's pair is solved from ``Σ a_l = 0`` and ``Σ l b_l = 0``."""
    L = harmonics
    if not rest:
        return np.eye(2 * L)
    e = np.zeros((2 * L, 2 * L - 2))
    for k in range(L - 1):
        e[1 + k, k], e[0, k] = 1.0, -1.0
        e[L + 1 + k, L - 1 + k], e[L, L - 1 + k] = 1.0, -(k + 2.0)
    return e


def _bases(times: np.ndarray, w: np.ndarray) -> np.ndarray:
    """(3, k, 2L): ``q − q_start``, ``q̇``, ``q̈`` of each coefficient at ``times``, for the
    pulsations ``w`` (L,)."""
    s, c = np.sin(np.outer(times, w)), np.cos(np.outer(times, w))
    return np.stack(
        [np.hstack([s / w, (1 - c) / w]), np.hstack([c, s]), np.hstack([-s * w, c * w])]
    )


class ExcitationProblem:
    """The criterion, its gradient and the limits in the free coefficients ``z`` (n·m,):
    joint j's ``[a | b] = E z[j·m : (j+1)·m]``."""

    def __init__(self, regressor, columns, limits, start, period, harmonics, samples, rest, scaled):
        self.regressor, self.columns, self.limits = regressor, list(columns), limits
        # sign(q̇) columns (Coulomb friction) have zero derivative but at q̇ = 0, where a
        # difference across zero would be a spike: they are left out of dY/dq̇
        self.smooth = np.array([not regressor.names[k].startswith("fc") for k in self.columns])
        self.start, self.scaled = start, scaled
        revolute = [joint.kind == "revolute" for joint in regressor.robot.joints]
        self.derivatives = RegressorDerivatives(regressor, self.columns, np.array(revolute))
        self.w = 2 * np.pi / period * np.arange(1, harmonics + 1)
        self.e = _eliminate(harmonics, rest)
        self.n, self.m = start.size, self.e.shape[1]
        self.g = _bases(np.arange(samples) * period / samples, self.w) @ self.e  # (3, N, m)
        fine = _REFINE * samples
        self.fine = _bases(np.arange(fine + 1) * period / fine, self.w) @ self.e
        self.h = period / fine
        bounds = [
            (limits.upper - start, start - limits.lower),
            (limits.velocity, limits.velocity),
            (limits.acceleration, limits.acceleration),
        ]
        rows = []  # the sampled limits as A z ≤ 1, each row divided by its bound
        for k, pair in enumerate(bounds):
            for sign, bound in zip((1.0, -1.0), pair, strict=True):
                rows += [
                    np.kron(np.eye(self.n)[j], sign * self.g[k] / bound[j]) for j in range(self.n)
                ]
        self.a_ub = np.vstack(rows)
        self.evaluations, self.best, self.best_z = 0, np.inf, None
        self.cache: tuple[bytes, Any] | None = None

    def coefficients(self, z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``a, b`` (n, L) of ``z``."""
        coef = z.reshape(self.n, self.m) @ self.e.T
        return coef[:, : self.w.size], coef[:, self.w.size :]

    def fit(self, z: np.ndarray) -> float:
        """The largest ``s ≤ 1`` with the motion of ``s z`` within the limits at every
        instant: on the fine grid, each peak plus the most it can grow between two grid
        points, ``M h²/8`` with ``M`` the bound of its second derivative (the amplitudes
        times the pulsations' powers)."""
        zz, lim = z.reshape(self.n, self.m).T, self.limits
        d, v, acc = (self.fine[k] @ zz for k in range(3))  # (k, n) each
        amp = np.hypot(*self.coefficients(z))  # q̇'s amplitude per joint and harmonic
        grow = [self.h**2 / 8 * amp @ self.w ** (p + 1) for p in range(3)]
        up, down = np.max(d, axis=0) + grow[0], np.min(d, axis=0) - grow[0]
        with np.errstate(divide="ignore", invalid="ignore"):
            ratios = [
                lim.velocity / (np.max(np.abs(v), axis=0) + grow[1]),
                lim.acceleration / (np.max(np.abs(acc), axis=0) + grow[2]),
                np.where(up > 0, (lim.upper - self.start) / up, np.inf),
                np.where(down < 0, (lim.lower - self.start) / down, np.inf),
            ]
        return float(min(1.0, *(np.min(r) for r in ratios)))

    def motion(self, z: np.ndarray):
        zz = z.reshape(self.n, self.m).T
        qd = standstill_velocity(self.g[1] @ zz, *self.coefficients(z))
        return self.start + self.g[0] @ zz, qd, self.g[2] @ zz

    def stack(self, q, qd, qdd) -> np.ndarray:
        return self.regressor(q, qd, qdd)[..., self.columns]

    def condition(self, z: np.ndarray, scaled: bool) -> float:
        """``cond`` of the stacked base regressor of ``z``, with unit-norm columns or not."""
        w = self.stack(*self.motion(z)).reshape(-1, len(self.columns))
        if scaled:
            w = w / np.maximum(np.linalg.norm(w, axis=0), 1e-300)
        s = np.linalg.svd(w, compute_uv=False)
        return float(s[0] / s[-1]) if s[-1] > 0 else np.inf

    def evaluate(self, z: np.ndarray):
        """``(log cond, X, motion)`` with ``d log cond = Σ X ⊙ dY_b``; cached for ``z``."""
        key = z.tobytes()
        if self.cache is not None and self.cache[0] == key:
            return self.cache[1]
        self.evaluations += 1
        motion = self.motion(z)
        y = self.stack(*motion)
        w = y.reshape(-1, len(self.columns))
        norms = np.maximum(np.linalg.norm(w, axis=0), 1e-300) if self.scaled else 1.0
        pairs = _extreme_singular_pairs(w / norms)
        if pairs is None:  # rank-deficient: a large, flat value
            value, x = float(np.log(1e14)), None
        else:
            value, x = float(np.log(pairs[0][0] / pairs[1][0])), np.zeros_like(w)
            for (ss, uu, vv), sign in zip(pairs, (1.0, -1.0), strict=True):
                # dσ = uᵀ dW v; for W̃ = W D with D the inverse column norms, the columns'
                # own change adds −σ v_k² D_k w̃_k (uᵀ w̃_k = σ v_k)
                xi = np.outer(uu, vv)
                if self.scaled:
                    xi = (xi - ss * vv**2 * (w / norms)) / norms
                x += sign * xi / ss
            x = x.reshape(y.shape)
        if value < self.best and np.max(self.a_ub @ z) <= 1 + _FEASIBLE:
            self.best, self.best_z = value, z.copy()
        self.cache = (key, (value, x, motion))
        return self.cache[1]

    def value(self, z: np.ndarray) -> float:
        return self.evaluate(z)[0]

    def gradient(self, z: np.ndarray) -> np.ndarray:
        """``d log cond / dz`` (n·m,), exactly: the singular values' derivatives
        ``dσ = uᵀ dW v`` (:meth:`evaluate`), ``dY_b`` from :class:`RegressorDerivatives`
        and the chain rule through the Fourier bases."""
        _, x, (q, qd, qdd) = self.evaluate(z)
        if x is None:
            return np.zeros_like(z)
        d = self.derivatives.contracted(q, qd, qdd, x, x * self.smooth)
        return sum(dk.T @ gk for dk, gk in zip(d, self.g, strict=True)).ravel()


# The generalized parameter-shift rule (Wierichs, Izaac, Wang and Lin 2022) for a
# trigonometric polynomial of degree 2: f'(θ) = Σ_μ c_μ f(θ + x_μ), x_μ = (2μ − 1) π/4.
_SHIFTS = (2 * np.arange(1, 5) - 1) * np.pi / 4
_WEIGHTS = np.array([(-1.0) ** k / (8 * np.sin(x / 2) ** 2) for k, x in enumerate(_SHIFTS)])
_PRISMATIC_STEP = 0.1  # m: a central difference is exact on a quadratic at any step


class RegressorDerivatives:
    """Exact directional derivatives of ``φ = Σ X ⊙ Y_b(q, q̇, q̈)`` per state.

    ``Y`` is affine in ``q̈`` and, but for the sign of Coulomb friction, quadratic in ``q̇``;
    in each revolute ``q_j`` it is a trigonometric polynomial of degree 2 (the mass matrix is
    ``Σ Jᵀ I J`` with each body Jacobian column of degree 1 in every angle, its derivatives
    and gravity no more), in each prismatic ``q_j`` a polynomial of degree 2. So, exactly
    (to rounding): ``∂φ/∂q̈_j = φ(q̈ + e_j) − φ(q̈)``, ``∂φ/∂q̇_j = (φ(q̇ + e_j) − φ(q̇ −
    e_j))/2`` (the Coulomb columns left out: their derivative is zero but at ``q̇ = 0``),
    ``∂φ/∂q_j`` by the four-point parameter-shift rule (revolute) or a central difference
    of 0.1 m (prismatic): ``7 n + 1`` regressor batches per gradient. :attr:`exact` says per
    joint whether the degree was confirmed at a random state (a robot whose ``q`` enters
    otherwise gets central differences of 1e-5 there, accurate to about 1e-9).
    """

    def __init__(self, regressor, columns, revolute: np.ndarray) -> None:
        self.regressor, self.columns = regressor, list(columns)
        self.n = regressor.n
        self.revolute = np.asarray(revolute, dtype=bool)
        self.exact = self._degree_two()

    def _q_rule(self, j: int) -> tuple[np.ndarray, np.ndarray]:
        """``(shifts, weights)`` of ``∂/∂q_j``."""
        if not self.exact[j]:
            return np.array([1e-5, -1e-5]), np.array([0.5e5, -0.5e5])
        if self.revolute[j]:
            return _SHIFTS, _WEIGHTS
        h = _PRISMATIC_STEP
        return np.array([h, -h]), np.array([0.5 / h, -0.5 / h])

    def _degree_two(self) -> np.ndarray:
        """Per joint: does ``Y`` have degree ≤ 2 in ``q_j`` (trigonometric or not) at a
        random state? Five points determine it; a sixth is predicted to 1e-9."""
        rng = np.random.default_rng(12345)
        q, qd, qdd = rng.uniform(-1.0, 1.0, (3, self.n))
        exact = np.ones(self.n, dtype=bool)
        for j in range(self.n):
            if self.revolute[j]:
                angles = q[j] + 2 * np.pi * np.arange(5) / 5
                basis = lambda t: np.stack(  # noqa: E731
                    [np.ones_like(t), np.cos(t), np.sin(t), np.cos(2 * t), np.sin(2 * t)], -1
                )
            else:
                angles = q[j] + np.array([-0.2, 0.0, 0.2])
                basis = lambda t: np.stack([np.ones_like(t), t, t * t], -1)  # noqa: E731
            probe = np.append(angles, q[j] + 0.731)
            states = np.repeat(q[None], probe.size, axis=0)
            states[:, j] = probe
            y = self.regressor(
                states, np.repeat(qd[None], probe.size, 0), np.repeat(qdd[None], probe.size, 0)
            )
            y = y.reshape(probe.size, -1)
            coef = np.linalg.lstsq(basis(angles), y[:-1], rcond=None)[0]
            scale = max(float(np.max(np.abs(y))), 1e-300)
            exact[j] = float(np.max(np.abs(basis(probe[-1:]) @ coef - y[-1]))) <= 1e-9 * scale
        return exact

    def contracted(self, q, qd, qdd, x, x_smooth) -> list[np.ndarray]:
        """``[∂φ/∂q, ∂φ/∂q̇, ∂φ/∂q̈]``, each (N, n), with ``φ_t = Σ_ik X_tik Y_b,tik``
        (``x`` (N, n, b); ``x_smooth`` the same without the Coulomb columns, for ``q̇``)."""
        n, count = self.n, q.shape[0]
        eye = np.eye(n)
        out = []
        # ∂/∂q: every shift of every joint
        shifts, weights, joints = [], [], []
        for j in range(n):
            s, w = self._q_rule(j)
            shifts.append(s[:, None] * eye[j])
            weights.append(w)
            joints += [j] * s.size
        shift = np.concatenate(shifts)  # (K, n)
        phi = self._phi(q[None] + shift[:, None], qd[None], qdd[None], x)  # (K, N)
        dq = np.zeros((count, n))
        np.add.at(dq.T, np.array(joints), np.concatenate(weights)[:, None] * phi)
        out.append(dq)
        # ∂/∂q̇: central, unit steps (exact for a quadratic)
        phi = self._phi(
            q[None], qd[None] + np.concatenate([eye, -eye])[:, None], qdd[None], x_smooth
        )
        out.append(((phi[:n] - phi[n:]) / 2).T)
        # ∂/∂q̈: affine
        steps = np.concatenate([eye, np.zeros((1, n))])[:, None]
        phi = self._phi(q[None], qd[None], qdd[None] + steps, x)
        out.append((phi[:n] - phi[n:]).T)
        return out

    def _phi(self, q, qd, qdd, x) -> np.ndarray:
        """``Σ_ik x_tik Y_b(q_kt, …)_ik`` (K, N) for states broadcast to (K, N, n)."""
        q, qd, qdd = np.broadcast_arrays(q, qd, qdd)
        k, count, n = q.shape
        y = self.regressor(*(a.reshape(-1, n) for a in (q, qd, qdd)))[..., self.columns]
        return np.einsum("ktib,tib->kt", y.reshape(k, count, n, -1), x, optimize=True)


def _extreme_singular_pairs(w: np.ndarray):
    """``((σ_max, u, v), (σ_min, u, v))`` of ``w`` (rows ≫ columns), or None where it is
    rank-deficient. From the eigenvectors of ``wᵀw`` while ``cond < 1e5`` (where squaring
    loses at most 1e-6 of σ_min, and a tall SVD costs many times more with a threaded BLAS
    on a busy machine), else from the SVD."""
    lam, vecs = np.linalg.eigh(w.T @ w)
    if lam[0] > lam[-1] * 1e-10:
        s = np.sqrt(lam[[-1, 0]])
        v = vecs[:, [-1, 0]]
    else:
        _, s_all, vt = np.linalg.svd(w, full_matrices=False)
        if not s_all[-1] > s_all[0] * 1e-14:
            return None
        s, v = s_all[[0, -1]], vt[[0, -1]].T
    u = w @ v / s
    return (s[0], u[:, 0], v[:, 0]), (s[1], u[:, 1], v[:, 1])
