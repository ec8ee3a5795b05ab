"""The base parameters: the combinations of a robot's parameters that its motion can reveal.

Not every column of the regressor ``Y`` (:class:`~robomodel.numeric.regressor_numeric.Regressor`)
is independent of the others: a link's parameters that never move (the first link's mass)
have zero columns, and others act only together (the first link's ``Izz`` and the second's
mass times the squared length between their axes). Stacked over many random states, the
regressor's columns are taken in parameter order, each kept where it is independent of the
ones kept before it (a QR factorization of the column-normalized stack, without pivoting),
so a dependent column is written in terms of the ones before it — of the same or an earlier
link — and the base parameters read like the textbook's: ``Izz1 + 0.0625 m2 + ...``.

With ``Y_b`` the kept columns and ``Y_d = Y_b K`` the rest, ``Y π = Y_b β`` with
``β = π_b + K π_d``: :attr:`BaseParameters.combination` is that map, and a coefficient of
``K`` that is a fraction (the geometry of decimals such as 0.4318 m) is kept exact.

Examples
--------
>>> from robomodel.description.robot_file import load_robot
>>> from robomodel.numeric.regressor_numeric import Regressor
>>> base = base_parameters(Regressor(load_robot("mp5")))
>>> base.count, base.expressions[0]       # of 50 parameters; joint 1's axis is y of O_1
(15, 'Iyy1 + m2/25')
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
import scipy.linalg
import sympy as sp

from robomodel.description.expressions import nearest_exact
from robomodel.numeric.regressor_numeric import Regressor

__all__ = ["BaseParameters", "base_parameters", "sample_states"]


@dataclass(frozen=True)
class BaseParameters:
    """The base parameters of a regressor.

    Attributes
    ----------
    names : tuple of str
        The parameter each base parameter is named after (the kept column), e.g. ``Izz1``.
    independent : tuple of int
        The kept columns of the regressor, in order.
    combination : numpy.ndarray, shape (count, p)
        ``β = combination @ π``; ``Y π = Y[..., independent] @ β`` for every state.
    symbolic : tuple of sympy.Expr
        Each base parameter as a linear combination of the parameters' symbols, each
        coefficient the exact number it approximates
        (:func:`robomodel.description.expressions.nearest_exact`).
    """

    names: tuple[str, ...]
    independent: tuple[int, ...]
    combination: np.ndarray
    symbolic: tuple[sp.Expr, ...]

    @property
    def count(self) -> int:
        """The number of base parameters (the rank of the stacked regressor)."""
        return len(self.independent)

    @cached_property
    def expressions(self) -> tuple[str, ...]:
        """:attr:`symbolic` as text, e.g. ``'Izz1 + 0.25*m2'`` (printed once: sympy's
        printer took 3.3 s in all for PUMA 560, asked 53 times by one identify)."""
        return tuple(str(e) for e in self.symbolic)

    def regressor(self, y: np.ndarray) -> np.ndarray:
        """The base regressor ``Y_b`` (the kept columns) of a regressor ``y`` (…, n, p)."""
        return np.asarray(y)[..., list(self.independent)]

    def values(self, parameters: np.ndarray) -> np.ndarray:
        """``β`` of a parameter vector ``π`` (p,)."""
        return self.combination @ np.asarray(parameters, dtype=float)


def sample_states(
    n: int, count: int, seed: int = 0, *, revolute: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``count`` random states ``(q, q̇, q̈)``, each (count, n): joint values uniform in
    ±π rad (±1 m for a prismatic joint), rates and accelerations uniform in ±2."""
    rng = np.random.default_rng(seed)
    span = np.pi if revolute is None else np.where(revolute, np.pi, 1.0)
    q = rng.uniform(-1.0, 1.0, (count, n)) * span
    return q, rng.uniform(-2, 2, (count, n)), rng.uniform(-2, 2, (count, n))


def _scan_order(regressor: Regressor) -> list[int]:
    """The order in which columns are tried: link by link from the base, each link's
    inertia before its first moment before its mass, then friction, then rotors. A column
    is kept where it is independent of those tried before it, so what is eliminated is the
    mass and moments of outer links and the rotors, folded into the inertias of the links
    before them (the regrouping of Khalil and Gautier)."""
    order = []
    for i in range(regressor.n):
        block = 10 * i
        order += [block + k for k in (4, 5, 6, 7, 8, 9, 1, 2, 3, 0)]
    return order + list(range(10 * regressor.n, regressor.p))


def base_parameters(
    regressor: Regressor, *, samples: int = 200, seed: int = 0, tolerance: float = 1e-8
) -> BaseParameters:
    """Find the base parameters of ``regressor`` from its stack over random states.

    Parameters
    ----------
    regressor
        The robot's regressor.
    samples
        Random states to stack (``samples · n`` rows).
    seed
        Of the random states.
    tolerance
        A column is independent where its part orthogonal to the kept ones is at least
        this fraction of its own norm (all columns normalized first).

    Raises
    ------
    RuntimeError
        If the dependent columns are not reproduced by the kept ones (a numerically
        ambiguous rank: the message says by how much).
    """
    kinds = np.array([j.kind == "revolute" for j in regressor.robot.joints])
    q, qd, qdd = sample_states(regressor.n, samples, seed, revolute=kinds)
    w = regressor(q, qd, qdd).reshape(-1, regressor.p)
    norms = np.linalg.norm(w, axis=0)
    live = norms > 1e-12 * max(1.0, float(norms.max()))
    scaled = np.where(live, w / np.where(live, norms, 1.0), 0.0)
    order = _scan_order(regressor)
    r = scipy.linalg.qr(scaled[:, order], mode="economic")[1]
    diagonal = np.abs(np.diag(r))
    kept = {order[k] for k in range(len(order)) if live[order[k]] and diagonal[k] > tolerance}
    independent = sorted(kept)
    dependent = [k for k in range(regressor.p) if k not in kept]
    combination = np.zeros((len(independent), regressor.p))
    combination[np.arange(len(independent)), independent] = 1.0
    if dependent:
        # In the normalized columns the map is of order one: what is below 1e-8 there is
        # rounding, not a dependence.
        sb, sd = scaled[:, independent], scaled[:, dependent]
        k_scaled, *_ = np.linalg.lstsq(sb, sd, rcond=None)
        residual = float(np.max(np.linalg.norm(sb @ k_scaled - sd, axis=0), initial=0.0))
        if residual > 1e-7:
            raise RuntimeError(
                f"base parameters: a dependent column is off by {residual:.1e} (relative); "
                "the rank is numerically ambiguous at this tolerance"
            )
        k_scaled[np.abs(k_scaled) < 1e-8] = 0.0
        nb = np.where(live[independent], norms[independent], 1.0)
        combination[:, dependent] = k_scaled * norms[dependent][None, :] / nb[:, None]
    symbols = [sp.Symbol(name) for name in regressor.names]
    symbolic = []
    for row in combination:
        terms = [nearest_exact(float(c)) * s for c, s in zip(row, symbols, strict=True) if c != 0]
        symbolic.append(sp.Add(*terms))
    return BaseParameters(
        names=tuple(regressor.names[k] for k in independent),
        independent=tuple(independent),
        combination=combination,
        symbolic=tuple(symbolic),
    )
