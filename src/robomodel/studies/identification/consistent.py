"""The physically consistent fit of :func:`~robomodel.studies.identification.estimation.identify`.

Each link's ten inertial parameters are held by its pseudo-inertia ``J = [[Σ, h], [hᵀ, m]]``
(``Σ = ½ tr(Ī) E − Ī``, the second moment of the mass about ``O_i``): they are those of a
body — a positive mass, a positive definite inertia about the centre of mass that satisfies
the triangle inequalities — exactly where ``J`` is positive (semi)definite (Wensing, Kim and
Slotine 2017). The fit

    minimize  f(π) = ½ ‖(R C π − z)/‖z‖‖² + ½ λ ‖(σ(π) − σ(π_file))/s‖²
    subject to  J_i(π) ⪰ 0 for every link, friction and armature ≥ 0

(``R``, ``z`` the QR-reduced least-squares system of the base parameters, ``C`` their
combination, ``σ`` second-moment coordinates, ``s`` the parameters' typical sizes; the tiny
``λ`` keeps what the data cannot see at the file's values) is convex: a least-squares
objective over positive semidefinite cones. Two solvers:

- ``"barrier"`` (the default): a primal log-barrier interior-point method,
  ``f − μ (Σ log det J_i + Σ log d_j)`` minimized by Newton's method (exact gradient and
  Hessian: ``∇ log det J = J⁻¹``, ``∇² = −J⁻¹ ⊗ J⁻¹``, each link's ``J`` normalized by its
  mass and size first) with a backtracking line search that stays inside the cones, ``μ``
  divided by 10 until the duality gap ``(4 n + n_drives) μ`` is below ``1e-9`` of the
  least-squares objective: a certificate that the result is within that of the optimum. It
  reaches optima on the cones' boundary (a link the data see as a point or a rod) in tens of
  Newton steps.
- ``"log-cholesky"``: ``J = U Uᵀ`` with ``U`` upper triangular, its diagonal ``exp θ_d``
  (Rucker and Wensing 2022), unconstrained in ``θ``, solved by
  ``scipy.optimize.least_squares`` (trust-region reflective, analytic Jacobian). It cannot
  reach a singular ``J`` (``θ_d → −∞``) and crawls towards one: kept as the cross-check.

Both start from the least-squares estimate made consistent (each ``J``'s eigenvalues raised
to a floor, negative friction and armature raised to zero or a floor). :class:`ConsistentFit`
says whether it converged and its residual beside the least-squares one.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["SOLVERS", "ConsistentFit", "consistent_fit", "link_parameters", "pseudo_inertia"]

SOLVERS = ("barrier", "log-cholesky")
"""The consistent fit's solvers (see the module notes)."""

_UPPER = [(a, b) for a in range(4) for b in range(a, 4)]  # the 10 entries of U
_ROWS = np.array([a for a, _ in _UPPER])
_COLS = np.array([b for _, b in _UPPER])
_DIAGONAL = _ROWS == _COLS
_MAX_EVALUATIONS = 1000  # log-cholesky: residual evaluations
_MAX_NEWTON = 400  # barrier: Newton steps in all (tens in practice)
_GAP = 1e-9  # barrier: the duality gap asked, relative to the least-squares objective,
_FLOOR = 1e-16  # and at least this (the torques' ½‖z‖² is ½): what doubles resolve
_SQRT2 = np.where(_DIAGONAL, 1.0, np.sqrt(2.0))  # vec(J) with ‖vec J‖ = ‖J‖_F


@dataclass(frozen=True)
class ConsistentFit:
    """How the consistent fit went.

    Attributes
    ----------
    parameters : numpy.ndarray, shape (p,)
        The consistent ``π``.
    converged : bool
        Whether it reached its tolerance (the barrier: the duality gap; log-cholesky: one
        of scipy's tests), not its limit on the work.
    message : str
        Why it stopped.
    evaluations : int
        Newton steps (barrier) or residual evaluations (log-cholesky).
    solver : str
        One of :data:`SOLVERS`.
    objective : float
        ``f`` at the result (the module notes).
    residual, least_squares_residual : float
        ``‖W_b β − τ‖`` of the consistent and of the unconstrained least-squares estimate
        over the (weighted) rows of the fit: their ratio ≥ 1 is the price of consistency.
    """

    parameters: np.ndarray
    converged: bool
    message: str
    evaluations: int
    residual: float
    least_squares_residual: float
    solver: str = "barrier"
    objective: float = float("nan")

    @property
    def ratio(self) -> float:
        """``residual / least_squares_residual`` (1 where the least squares were consistent)."""
        return self.residual / max(self.least_squares_residual, 1e-300)

    def summary(self) -> str:
        """One line: converged or not, the evaluations, the residual against least squares."""
        head = "converged" if self.converged else "did NOT converge"
        steps = "Newton steps" if self.solver == "barrier" else "evaluations"
        return (
            f"consistent fit ({self.solver}) {head} in {self.evaluations} {steps} "
            f"({self.message}); residual {self.residual:.6g}, {self.ratio:.6g} × the "
            "least-squares one"
        )


def pseudo_inertia(link: np.ndarray) -> np.ndarray:
    """The pseudo-inertia ``J`` (4, 4) of a link's ten parameters (m, h, Ī about O_i)."""
    m, hx, hy, hz, ixx, ixy, iyy, ixz, iyz, izz = link
    inertia = np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
    out = np.empty((4, 4))
    out[:3, :3] = 0.5 * np.trace(inertia) * np.eye(3) - inertia
    out[:3, 3] = out[3, :3] = (hx, hy, hz)
    out[3, 3] = m
    return out


def link_parameters(j: np.ndarray) -> np.ndarray:
    """The inverse of :func:`pseudo_inertia`, also for a batch (…, 4, 4) → (…, 10)."""
    sigma = j[..., :3, :3]
    inertia = np.trace(sigma, axis1=-2, axis2=-1)[..., None, None] * np.eye(3) - sigma
    entries = [(3, 3), (0, 3), (1, 3), (2, 3)]
    moments = [(0, 0), (0, 1), (1, 1), (0, 2), (1, 2), (2, 2)]
    return np.stack(
        [j[..., r, c] for r, c in entries] + [inertia[..., r, c] for r, c in moments], axis=-1
    )


def _factors(theta: np.ndarray) -> np.ndarray:
    """``U`` (n, 4, 4) of ``θ`` (n, 10)."""
    u = np.zeros((theta.shape[0], 4, 4))
    u[:, _ROWS, _COLS] = np.where(_DIAGONAL, np.exp(theta), theta)
    return u


def _log_cholesky(j: np.ndarray) -> np.ndarray:
    """``θ`` (10,) of a pseudo-inertia, made positive definite first where it is not."""
    values, vectors = np.linalg.eigh(j)
    floor = 1e-9 * max(float(values.max()), 1e-12)
    j = (vectors * np.maximum(values, floor)) @ vectors.T
    flip = np.linalg.cholesky(j[::-1, ::-1])  # P J P = L Lᵀ, so J = (P L P)(P L P)ᵀ
    u = flip[::-1, ::-1]
    return np.array([np.log(u[a, a]) if a == b else u[a, b] for a, b in _UPPER])


def _links(theta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Each link's parameters (n, 10) of ``θ`` (n, 10) and their Jacobian (n, 10, 10),
    ``[i, parameter, θ entry]``."""
    u = _factors(theta)
    params = link_parameters(u @ np.swapaxes(u, 1, 2))
    n = theta.shape[0]
    dj = np.zeros((n, 10, 4, 4))
    for k, (a, b) in enumerate(_UPPER):
        s = u[:, a, a] if a == b else np.ones(n)
        # (E_ab Uᵀ)[r, c] = δ_ra U[c, b]; its transpose is U E_ba
        dj[:, k, a, :] += s[:, None] * u[:, :, b]
        dj[:, k, :, a] += s[:, None] * u[:, :, b]
    return params, np.swapaxes(link_parameters(dj), 1, 2)


def consistent_fit(
    r: np.ndarray,
    z: np.ndarray,
    combination: np.ndarray,
    to_sigma: np.ndarray,
    scales: np.ndarray,
    start: np.ndarray,
    initial: np.ndarray,
    links: int,
    regularization: float,
    rest: float = 0.0,
    solver: str = "barrier",
) -> ConsistentFit:
    """The consistent ``π`` (see the module notes).

    Parameters
    ----------
    r, z : numpy.ndarray, shapes (b, b), (b,)
        The least-squares system of the base parameters, reduced (``R β ≈ z``).
    combination : numpy.ndarray, shape (b, p)
        ``β = C π``.
    to_sigma : numpy.ndarray, shape (p, p)
        ``σ = to_sigma @ π`` (second-moment coordinates).
    scales : numpy.ndarray, shape (p,)
        The typical size of each ``σ``.
    start, initial : numpy.ndarray, shape (p,)
        The file's ``π`` (the anchor of the regularization) and the least-squares ``π``
        to start from.
    links : int
        n: the first ``10 n`` parameters are the links', the rest the drives'.
    regularization : float
        ``λ``.
    rest : float
        The part of the weighted torques no ``β`` reaches (``‖τ‖² = ‖z‖² + rest²``, the
        least-squares residual), added to the residuals reported.
    solver : {"barrier", "log-cholesky"}
    """
    if solver not in SOLVERS:
        raise ValueError(f"solver must be one of {', '.join(SOLVERS)}, not {solver!r}")
    a = r @ combination
    norm = max(float(np.linalg.norm(z)), 1e-300)
    problem = _Problem(
        a=a / norm,
        z=z / norm,
        to_sigma=to_sigma,
        scales=scales,
        anchor=to_sigma @ start,
        weight=float(np.sqrt(regularization)),
        links=links,
    )
    if _consistent_already(initial, links):
        residual = float(np.hypot(np.linalg.norm(a @ initial - z), rest))
        return ConsistentFit(
            parameters=initial,
            converged=True,
            message="the least-squares estimate is consistent already",
            evaluations=0,
            residual=residual,
            least_squares_residual=residual,
            solver=solver,
            objective=problem.objective(initial),
        )
    ls_total = 0.5 * (
        float(np.linalg.norm(r @ np.linalg.lstsq(r, z, rcond=None)[0] - z)) ** 2 + rest**2
    )
    solve = _barrier if solver == "barrier" else _log_cholesky_fit
    pi, converged, message, steps = solve(problem, initial, ls_total / norm**2)
    unconstrained = np.linalg.lstsq(r, z, rcond=None)[0]
    total = lambda e: float(np.hypot(np.linalg.norm(e), rest))  # noqa: E731
    return ConsistentFit(
        parameters=pi,
        converged=converged,
        message=message,
        evaluations=steps,
        residual=total(a @ pi - z),
        least_squares_residual=total(r @ unconstrained - z),
        solver=solver,
        objective=problem.objective(pi),
    )


@dataclass(frozen=True)
class _Problem:
    """``f(π) = ½ ‖a π − z‖² + ½ (weight ‖(to_sigma π − anchor)/scales‖)²`` (normalized)."""

    a: np.ndarray
    z: np.ndarray
    to_sigma: np.ndarray
    scales: np.ndarray
    anchor: np.ndarray
    weight: float
    links: int

    def objective(self, pi: np.ndarray) -> float:
        return 0.5 * float(np.sum(self.residual(pi) ** 2))

    def residual(self, pi: np.ndarray) -> np.ndarray:
        prior = self.weight * (self.to_sigma @ pi - self.anchor) / self.scales
        return np.concatenate([self.a @ pi - self.z, prior])

    def matrix(self) -> np.ndarray:
        """The residual's matrix in ``π``."""
        return np.vstack([self.a, self.weight * self.to_sigma / self.scales[:, None]])


def _consistent_already(pi: np.ndarray, links: int) -> bool:
    """Whether ``π`` is consistent as it is: every link's ``J`` positive definite (its
    smallest eigenvalue above 1e-9 of its largest), friction and armature not negative.
    Then it is the answer: the least squares are the best fit, and ``π`` the closest to the
    file among the parameters with those base parameters."""
    j = np.stack([pseudo_inertia(pi[10 * i : 10 * i + 10]) for i in range(links)])
    values = np.linalg.eigvalsh(j)
    inside = np.all(values[:, 0] > 1e-9 * np.abs(values).max(axis=1))
    return bool(inside and np.all(pi[10 * links :] >= 0))


def _log_cholesky_fit(problem: _Problem, initial: np.ndarray, _size: float):
    """The log-Cholesky solver: ``(π, converged, message, evaluations)``."""
    from scipy.optimize import least_squares

    links, p = problem.links, initial.size
    inertial = 10 * links
    theta0 = np.stack(
        [_log_cholesky(pseudo_inertia(initial[10 * i : 10 * i + 10])) for i in range(links)]
    )
    x0 = np.concatenate([theta0.ravel(), np.maximum(initial[inertial:], 0.0)])
    lower = np.concatenate([np.full(inertial, -np.inf), np.zeros(p - inertial)])
    blocks = np.zeros((p, p))
    blocks[inertial:, inertial:] = np.eye(p - inertial)
    index = np.arange(inertial).reshape(links, 10)
    matrix = problem.matrix()

    def parameters(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        params, d = _links(x[:inertial].reshape(links, 10))
        blocks[index[:, :, None], index[:, None, :]] = d
        return np.concatenate([params.ravel(), x[inertial:]]), blocks

    with np.errstate(over="ignore", invalid="ignore"):  # a trial step may overflow exp
        fit = least_squares(
            lambda x: problem.residual(parameters(x)[0]),
            x0,
            jac=lambda x: matrix @ parameters(x)[1],
            bounds=(lower, np.inf),
            method="trf",
            x_scale=1.0,
            ftol=1e-12,
            xtol=1e-12,
            gtol=1e-12,
            max_nfev=_MAX_EVALUATIONS,
        )
    message = str(fit.message).rstrip(".")
    return parameters(fit.x)[0], bool(fit.status > 0), message, int(fit.nfev)


def _moment_matrix(sigma: np.ndarray) -> np.ndarray:
    """``J`` (4, 4) of a link's second-moment coordinates ``m, h, Sxx, Sxy, Syy, Sxz, Syz,
    Szz`` (the order of :func:`~robomodel.studies.identification.estimation.moment_map`)."""
    m, hx, hy, hz, sxx, sxy, syy, sxz, syz, szz = sigma
    return np.array(
        [[sxx, sxy, sxz, hx], [sxy, syy, syz, hy], [sxz, syz, szz, hz], [hx, hy, hz, m]]
    )


def _normalization(problem: _Problem) -> np.ndarray:
    """``N`` (p, p): ``x = N σ`` holds per link ``vec(P J P)`` (``P = diag(1/(ℓ√m)`` three
    times, ``1/√m)`` with the prior's mass and radius of gyration: a congruence, so the cone
    is the same) with ``‖vec‖ = ‖·‖_F``, and each drive parameter over its scale."""
    p, links = problem.scales.size, problem.links
    out = np.zeros((p, p))
    for i in range(links):
        sigma = problem.anchor[10 * i : 10 * i + 10]
        m = max(float(problem.scales[10 * i]), 1e-12)
        trace = sigma[4] + sigma[6] + sigma[9]
        length = np.sqrt(trace / sigma[0]) if sigma[0] > 0 and trace > 0 else 0.1
        scale = np.array([1 / (length * np.sqrt(m))] * 3 + [1 / np.sqrt(m)])
        for k, unit in enumerate(np.eye(10)):
            j = scale[:, None] * _moment_matrix(unit) * scale[None, :]
            out[10 * i : 10 * i + 10, 10 * i + k] = j[_ROWS, _COLS] * _SQRT2
    drives = np.arange(10 * links, p)
    out[drives, drives] = 1.0 / problem.scales[drives]
    return out


def _matrices(x: np.ndarray, links: int) -> np.ndarray:
    """The links' normalized ``J`` (n, 4, 4) of ``x``."""
    entries = x[: 10 * links].reshape(links, 10) / _SQRT2
    j = np.zeros((links, 4, 4))
    j[:, _ROWS, _COLS] = entries
    j[:, _COLS, _ROWS] = entries
    return j


_BASIS = np.zeros((10, 4, 4))  # E_k: ⟨E_k, J⟩_F = x_k
_BASIS[np.arange(10), _ROWS, _COLS] = 1 / _SQRT2
_BASIS[np.arange(10), _COLS, _ROWS] = 1 / _SQRT2


def _log_barrier(x: np.ndarray, links: int):
    """``−Σ log det J_i − Σ log d_j``, its gradient and Hessian in ``x``; ``(inf, None,
    None)`` outside the cones."""
    j, d = _matrices(x, links), x[10 * links :]
    try:
        factor = np.linalg.cholesky(j)
    except np.linalg.LinAlgError:
        return np.inf, None, None
    if np.any(d <= 0):
        return np.inf, None, None
    value = -2 * np.sum(np.log(np.diagonal(factor, axis1=1, axis2=2))) - np.sum(np.log(d))
    inverse = np.linalg.inv(j)
    gradient = np.concatenate([-(inverse[:, _ROWS, _COLS] * _SQRT2).ravel(), -1 / d])
    # ∂²/∂x_k∂x_l (−log det J) = ⟨J⁻¹ E_k J⁻¹, E_l⟩
    g = np.einsum("iab,kbc,icd->ikad", inverse, _BASIS, inverse)
    blocks = g[:, :, _ROWS, _COLS] * _SQRT2
    p = x.size
    hessian = np.zeros((p, p))
    for i in range(links):
        hessian[10 * i : 10 * i + 10, 10 * i : 10 * i + 10] = blocks[i]
    drives = np.arange(10 * links, p)
    hessian[drives, drives] = 1 / d**2
    return value, gradient, hessian


def _newton_step(hessian: np.ndarray, gradient: np.ndarray) -> np.ndarray:
    """``−H⁻¹ g``, ``H`` scaled to a unit diagonal first (the prior keeps it positive
    definite; a least-squares solve where rounding does not)."""
    import scipy.linalg

    d = 1 / np.sqrt(np.maximum(np.diag(hessian), 1e-300))
    scaled = hessian * d[:, None] * d[None, :]
    try:
        return -d * scipy.linalg.cho_solve(scipy.linalg.cho_factor(scaled), d * gradient)
    except np.linalg.LinAlgError:
        return -d * np.linalg.lstsq(scaled, d * gradient, rcond=None)[0]


def _barrier(problem: _Problem, initial: np.ndarray, size: float):
    """The interior-point solver: ``(π, converged, message, Newton steps)``; ``size`` is
    the least-squares objective (normalized), the scale of the duality gap asked."""
    links = problem.links
    to_x = _normalization(problem) @ problem.to_sigma  # x = N σ(π)
    to_pi = np.linalg.inv(to_x)
    b = problem.matrix() @ to_pi
    c = np.concatenate([problem.z, problem.weight * problem.anchor / problem.scales])
    h, g = b.T @ b, b.T @ c

    def f(x: np.ndarray) -> float:
        return 0.5 * float(np.sum((b @ x - c) ** 2))

    x = _interior(to_x @ initial, links)
    count = 4 * links + (x.size - 10 * links)  # the barrier's degree: the gap is count · μ
    mu = max(f(x), 1e-300) / count
    target = _GAP * size + _FLOOR
    steps = 0
    while steps < _MAX_NEWTON:
        for _ in range(50):  # centring at this μ
            value, grad, hess = _log_barrier(x, links)
            gradient = h @ x - g + mu * grad
            step = _newton_step(h + mu * hess, gradient)
            decrement = float(-gradient @ step)
            steps += 1
            if decrement <= 1e-6 * count * mu or steps >= _MAX_NEWTON:
                break
            x = _line_search(f, x, step, mu, value, decrement, links)
        if count * mu <= target:
            gap = count * mu
            return (
                to_pi @ x,
                True,
                f"duality gap {gap:.2g}, {gap / max(size, 1e-300):.1g} of the objective",
                steps,
            )
        mu = max(mu / 10, target / count / 2)
    return to_pi @ x, False, f"{_MAX_NEWTON} Newton steps (duality gap {count * mu:.2g})", steps


def _line_search(f, x, step, mu, value, decrement, links) -> np.ndarray:
    """Backtracking (Armijo) on ``f + μ · barrier``, inside the cones."""
    before = f(x) + mu * value
    t = 1.0
    while t > 1e-14:
        trial = x + t * step
        barrier = _log_barrier(trial, links)[0]
        if np.isfinite(barrier) and f(trial) + mu * barrier <= before - 0.25 * t * decrement:
            return trial
        t *= 0.5
    return x


def _interior(x: np.ndarray, links: int) -> np.ndarray:
    """``x`` moved strictly inside the cones: each normalized ``J``'s eigenvalues at least
    1e-6 of its largest (and of 1), each drive parameter at least 1e-6 of its scale."""
    j = _matrices(x, links)
    values, vectors = np.linalg.eigh(j)
    floor = 1e-6 * np.maximum(values.max(axis=1, keepdims=True), 1.0)
    j = (vectors * np.maximum(values, floor)[:, None, :]) @ np.swapaxes(vectors, 1, 2)
    return np.concatenate(
        [(j[:, _ROWS, _COLS] * _SQRT2).ravel(), np.maximum(x[10 * links :], 1e-6)]
    )
