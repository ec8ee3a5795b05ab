"""Where a robot can rest: the equilibria ``g(q) = Q(q, 0)``, searched for from several
starts, and the one the method of polynomial transformations expands about.

With the generalized forces :func:`robomodel.analytic.robot_analysis.analyse` supports (constant
forces ``Q0``, PD position control ``Kp (q_ref − q) − Kd q̇ [+ g(q)]``) the forces at rest
are the gradient of a potential,

``V(q) = w P(q) − Q0·q + ½ (q − q_ref)ᵀ Kp (q − q_ref)``,

``P`` the gravitational potential energy and ``w = 0`` where the controller compensates
gravity (1 otherwise), so the balance ``r(q) = g(q) − Q(q, 0) = ∇V(q)`` vanishes exactly
at V's stationary points. :meth:`StaticBalance.search` minimizes V from several starts
(q = 0, the set point, spread starts within the joint limits), polishes every end point and
every start with a root finder on r (which also finds the saddles and maxima a minimizer
walks away from), and classifies each root by its stiffness ``K = ∂r/∂q``: positive
definite is a minimum of V, a stable equilibrium. A root finder alone fails where the
search matters most: at q = 0 an arm held out horizontally feels the largest gravity torque
but no change of it (K = 0), so ``|r|²`` is stationary there and a least-squares step does
not move. Friction does not enter: it vanishes at rest.

Examples
--------
>>> from robomodel.compiled.model import compile_model
>>> from robomodel.description.robot_file import load_robot
>>> found = StaticBalance(compile_model(load_robot("pendulum2"))).search()
>>> found.chosen.kind, bool(abs(found.chosen.q).max() < 1e-12)
('stable', True)
>>> sorted({e.kind for e in found.others})
['unstable']
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import scipy.optimize

from robomodel.analytic.system import AnalysisError
from robomodel.compiled.model import CompiledModel

__all__ = ["ABOUT_TOL", "SPREAD_STARTS", "Equilibrium", "EquilibriumSearch", "StaticBalance"]

SPREAD_STARTS = 6
"""Spread starts of the search, besides q = 0 and the set point."""
ABOUT_TOL = 1e-5
"""How far (rad | m, roughly) a given expansion point may be from an equilibrium: its
residual force may be at most ``ABOUT_TOL · max(1, ‖K‖₂)``."""
_STEP = 1e-5  # rad | m: central differences of g, error ~1e-11 of the force scale
_PRIMES = (2, 3, 5, 7, 11, 13, 17, 19, 23, 29, 31, 37, 41, 43, 47, 53)


@dataclass(frozen=True)
class Equilibrium:
    """One root of the balance, for the joints of one search.

    Attributes
    ----------
    q : ndarray, shape (k,)
        Joint positions, rad | m.
    forces : ndarray, shape (k,)
        The residual ``g − Q`` there, N·m | N.
    stiffness : ndarray, shape (k, k)
        ``K = ∂(g − Q)/∂q`` there, N·m/rad | N/m (mixed units for mixed joints).
    kind : str
        ``"stable"`` (K positive definite: a minimum of the potential), ``"unstable"``
        (K has a negative eigenvalue) or ``"neutral"`` (K singular, the rest positive).
    """

    q: np.ndarray
    forces: np.ndarray
    stiffness: np.ndarray
    kind: str

    @property
    def residual(self) -> float:
        """``max |g − Q|``, N·m | N."""
        return float(np.max(np.abs(self.forces))) if self.forces.size else 0.0


@dataclass
class EquilibriumSearch:
    """What :meth:`StaticBalance.search` (or :meth:`StaticBalance.given`) found.

    Attributes
    ----------
    joints : tuple of int
        Robot joint indices (0-based) searched over; the others stay fixed.
    names, units, force_units : tuple of str
        Per joint of ``joints``: its name, ``rad | m`` and ``N·m | N``.
    starts : int
        How many starts the search used (0 for a given point).
    chosen : Equilibrium or None
        The stable root closest to the anchor (the set point, 0 without PD), else the
        closest root; ``None`` where the forces balance nowhere.
    others : list of Equilibrium
        The other distinct roots, closest first (revolute joints without PD stiffness
        reduced to within π of the anchor: their balance is 2π-periodic).
    closest : Equilibrium
        The state of smallest ``max |g − Q|`` found (the chosen one where there is one).
    tolerance : float
        The largest ``max |g − Q|`` accepted as a balance, N·m | N.
    given : bool
        The point was given (``about=``), not searched for.
    """

    joints: tuple[int, ...]
    names: tuple[str, ...]
    units: tuple[str, ...]
    force_units: tuple[str, ...]
    starts: int
    chosen: Equilibrium | None
    others: list[Equilibrium] = field(default_factory=list)
    closest: Equilibrium | None = None
    tolerance: float = 0.0
    given: bool = False

    def point(self, q: np.ndarray) -> str:
        """``q`` (k values) as text with its units: ``(-1.570796327, 0, 0) rad``."""
        return _point(q, self.names, self.units)

    @property
    def message(self) -> str:
        """One sentence: where the equilibrium is, how it was found, what else was found."""
        unit = " | ".join(sorted(set(self.force_units), reverse=True))
        if self.chosen is None:
            worst = self.closest.residual if self.closest is not None else math.inf
            return (
                f"no equilibrium: minimizing the potential from {self.starts} starts, the "
                f"generalized forces never balance (the smallest max |g − Q| found is "
                f"{worst:.3g} {unit})"
            )
        eq = self.chosen
        if self.given:
            return (
                f"expanding about the given q* = {self.point(eq.q)}, an equilibrium "
                f"(|g − Q| ≤ {eq.residual:.2g} {unit} there), {eq.kind}"
            )
        text = (
            f"equilibrium found at q* = {self.point(eq.q)} by minimizing the potential "
            f"from {self.starts} starts"
        )
        if eq.kind == "neutral":
            text += (
                " (neutral: its stiffness is singular, the forces balance along a "
                "continuum through it; no stable equilibrium was found)"
            )
        elif eq.kind != "stable":
            text += f" ({eq.kind}: no stable equilibrium was found)"
        if self.others:
            shown = ", ".join(f"{self.point(e.q)} ({e.kind})" for e in self.others[:3])
            more = f" and {len(self.others) - 3} more" if len(self.others) > 3 else ""
            n = len(self.others)
            text += f"; {n} other{'s' if n > 1 else ''} found: {shown}{more}"
        return text

    def summary(self) -> dict[str, Any]:
        """A JSON-ready account of the search."""

        def one(e: Equilibrium) -> dict[str, Any]:
            eig = np.linalg.eigvalsh(0.5 * (e.stiffness + e.stiffness.T)) if e.q.size else []
            return {
                "q": e.q.tolist(),
                "kind": e.kind,
                "residual_force": e.residual,
                "stiffness_eigenvalues": list(map(float, eig)),
            }

        return {
            "joints": list(self.names),
            "method": "given" if self.given else "minimized the potential",
            "starts": self.starts,
            "tolerance_force": self.tolerance,
            "equilibrium": None if self.chosen is None else one(self.chosen),
            "others": [one(e) for e in self.others],
            "closest": None if self.closest is None else one(self.closest),
            "message": self.message,
        }


class StaticBalance:
    """The generalized forces at rest, ``r(q) = g(q) − Q(q, 0)``, and their potential.

    Parameters
    ----------
    compiled : CompiledModel
        Its ``gravity`` and ``energy`` kernels give ``g`` and ``P``.
    forces : n floats, optional
        Constant generalized forces ``Q0`` (N·m | N), default 0.
    kp : n floats, optional
        PD stiffness (N·m/rad | N/m); ``None`` is no controller.
    reference : n floats, optional
        PD set point ``q_ref`` (rad | m), default 0.
    gravity_compensation : bool
        With ``kp``: the controller adds ``g(q)``, so gravity drops out of the balance.
    """

    def __init__(
        self,
        compiled: CompiledModel,
        forces: Sequence[float] | None = None,
        *,
        kp: Any = None,
        reference: Sequence[float] | None = None,
        gravity_compensation: bool = True,
    ) -> None:
        self.compiled = compiled
        robot = compiled.robot
        n = self.n = robot.dof
        self.q_force = np.zeros(n) if forces is None else np.asarray(forces, float).reshape(n)
        self.kp = np.zeros(n) if kp is None else np.broadcast_to(np.asarray(kp, float), (n,))
        self.reference = (
            np.zeros(n) if reference is None else np.asarray(reference, float).reshape(n)
        )
        self.weight = 0.0 if kp is not None and gravity_compensation else 1.0
        self.anchor = self.reference.copy() if kp is not None else np.zeros(n)
        self.names = tuple(j.name for j in robot.joints)
        self.units = tuple(j.unit for j in robot.joints)
        self.force_units = tuple(j.force_unit for j in robot.joints)
        self.revolute = np.array([j.kind == "revolute" for j in robot.joints])
        half = np.where(self.revolute, math.pi, 1.0)
        lower = [np.nan if link.limits.lower is None else link.limits.lower for link in robot.links]
        upper = [np.nan if link.limits.upper is None else link.limits.upper for link in robot.links]
        self.lower = np.where(np.isnan(lower), -half, lower)
        self.upper = np.where(np.isnan(upper), half, upper)

    def forces(self, q: Sequence[float]) -> np.ndarray:
        """``r(q) = g(q) − Q(q, 0)``, shape (n,), N·m | N."""
        q = np.asarray(q, dtype=float)
        g = self.compiled.gravity(q) if self.weight else np.zeros(self.n)
        return self.weight * g - self.q_force + self.kp * (q - self.reference)

    def potential(self, q: Sequence[float]) -> float:
        """``V(q)``, J, with ``∇V = r`` (its zero is arbitrary)."""
        q = np.asarray(q, dtype=float)
        p = float(self.compiled.energy(q, np.zeros(self.n))[1]) if self.weight else 0.0
        return (
            self.weight * p
            - float(self.q_force @ q)
            + 0.5 * float(self.kp @ (q - self.reference) ** 2)
        )

    def stiffness(self, q: Sequence[float], joints: Sequence[int] | None = None) -> np.ndarray:
        """``∂r_J/∂q_J`` by central differences (step 1e-5 rad | m), shape (k, k)."""
        q = np.asarray(q, dtype=float)
        joints = list(range(self.n) if joints is None else joints)
        K = np.empty((len(joints), len(joints)))
        for b, j in enumerate(joints):
            up, down = q.copy(), q.copy()
            up[j] += _STEP
            down[j] -= _STEP
            K[:, b] = (self.forces(up)[joints] - self.forces(down)[joints]) / (2 * _STEP)
        return K

    def _root(self, q: np.ndarray, joints: list[int]) -> Equilibrium:
        forces = self.forces(q)[joints]
        K = self.stiffness(q, joints)
        eig = np.linalg.eigvalsh(0.5 * (K + K.T)) if joints else np.zeros(1)
        small = 1e-8 * max(1.0, float(np.max(np.abs(eig))))
        kind = "stable" if eig.min() > small else "unstable" if eig.min() < -small else "neutral"
        return Equilibrium(q[joints].copy(), forces, K, kind)

    def _polish(self, q: np.ndarray, joints: list[int]) -> np.ndarray:
        """A root of ``r_J`` from ``q`` (Levenberg–Marquardt), the other joints fixed."""
        x = q.copy()

        def full(y: np.ndarray) -> np.ndarray:
            z = x.copy()
            z[joints] = y
            return z

        sol = scipy.optimize.least_squares(
            lambda y: self.forces(full(y))[joints],
            x[joints],
            jac=lambda y: self.stiffness(full(y), joints),
            method="lm",
            xtol=1e-15,
            ftol=1e-15,
            gtol=1e-15,
        )
        return full(sol.x) if np.all(np.isfinite(sol.x)) else x

    def _slide(self, q: np.ndarray, eq: Equilibrium, joints: list[int], tol: float) -> Equilibrium:
        """Along a continuum of equilibria (K singular) to its point nearest the anchor: step
        in K's null space towards the anchor, polish, keep while it stays a closer root."""
        anchor = self.anchor[joints]
        for _ in range(4):
            w, U = np.linalg.eigh(0.5 * (eq.stiffness + eq.stiffness.T))
            null = U[:, np.abs(w) <= 1e-8 * max(1.0, float(np.max(np.abs(w))))]
            step = null @ (null.T @ (anchor - eq.q))
            if np.max(np.abs(step), initial=0.0) <= 1e-12:
                break
            trial = q.copy()
            trial[joints] = eq.q + step
            trial = self._reduce(self._polish(trial, joints), joints)
            new = self._root(trial, joints)
            near = np.linalg.norm(new.q - anchor) < np.linalg.norm(eq.q - anchor) - 1e-12
            if new.residual > tol or new.kind == "unstable" or not near:
                break
            q, eq = trial, new
        return eq

    def _reduce(self, q: np.ndarray, joints: list[int]) -> np.ndarray:
        """Revolute joints without PD stiffness into ``(a − π, a + π]`` about the anchor a
        (r is 2π-periodic in them), so that one configuration is not found twice."""
        out = q.copy()
        for j in self._periodic(joints):
            a = self.anchor[j]
            out[j] = a + math.pi - ((a + math.pi - q[j]) % (2 * math.pi))
            if out[j] - (a - math.pi) < 1e-9:  # round-off just past the half-turn
                out[j] += 2 * math.pi
        return out

    def _periodic(self, joints: Sequence[int]) -> list[int]:
        return [j for j in joints if self.revolute[j] and self.kp[j] == 0]

    @staticmethod
    def _apart(p: np.ndarray, q: np.ndarray, periodic: list[int]) -> np.ndarray:
        """``p − q``, the periodic entries by the shorter way round."""
        d = p - q
        d[periodic] = (d[periodic] + math.pi) % (2 * math.pi) - math.pi
        return d

    def _starts(self, joints: list[int]) -> list[np.ndarray]:
        """q = 0, the anchor, then Halton points (bases 2, 3, 5, ...) in the joint limits
        (±π rad, ±1 m where there are none): deterministic and spread."""
        lo, hi = self.lower[joints], self.upper[joints]
        starts = [np.zeros(len(joints)), self.anchor[joints]]
        for i in range(1, SPREAD_STARTS + 1):
            frac = np.array(
                [_radical_inverse(i, _PRIMES[d % len(_PRIMES)]) for d in range(len(joints))]
            )
            starts.append(lo + frac * (hi - lo))
        out: list[np.ndarray] = []
        for s in starts:
            if not any(np.array_equal(s, t) for t in out):
                out.append(s)
        return out

    def search(
        self,
        joints: Sequence[int] | None = None,
        *,
        fixed: Sequence[float] | None = None,
        starts: Sequence[Sequence[float]] | None = None,
    ) -> EquilibriumSearch:
        """The equilibria of the joints ``joints`` (default all), the others at ``fixed``.

        Parameters
        ----------
        joints : indices, optional
            A group whose balance does not involve the other joints (or all joints).
        fixed : n floats, optional
            Positions of the other joints (rad | m), default the anchor.
        starts : sequence of k-value positions, optional
            Where to start (rad | m); default q = 0, the anchor and
            :data:`SPREAD_STARTS` Halton points within the joint limits (±π rad, ±1 m where
            a joint has none).

        Returns
        -------
        EquilibriumSearch
            ``chosen`` is the stable root closest to the anchor (the set point, or 0), else
            the closest root, else ``None``.
        """
        joints = list(range(self.n) if joints is None else joints)
        base = self.anchor.copy() if fixed is None else np.asarray(fixed, float).reshape(self.n)
        starts = (
            self._starts(joints)
            if starts is None
            else [np.asarray(s, float).reshape(len(joints)) for s in starts]
        )
        full = []
        for s in starts:
            z = base.copy()
            z[joints] = s
            full.append(z)
        scale = max([1.0] + [float(np.max(np.abs(self.forces(z)[joints]))) for z in full])
        tol = 1e-9 * scale
        lo, hi = self.lower[joints], self.upper[joints]
        width = hi - lo
        box_lo = np.minimum(lo, np.min(starts, axis=0)) - width
        box_hi = np.maximum(hi, np.max(starts, axis=0)) + width

        def on(y: np.ndarray, z: np.ndarray) -> np.ndarray:
            w = z.copy()
            w[joints] = y
            return w

        candidates = []
        for z in full:
            best = scipy.optimize.minimize(
                lambda y, z=z: self.potential(on(y, z)),
                z[joints],
                jac=lambda y, z=z: self.forces(on(y, z))[joints],
                method="L-BFGS-B",
                bounds=list(zip(box_lo, box_hi, strict=True)),
                options={"maxiter": 2000, "ftol": 1e-15, "gtol": 1e-12},
            )
            candidates.append(self._polish(on(best.x, z), joints))
            candidates.append(self._polish(z, joints))
        periodic = [a for a, j in enumerate(joints) if j in self._periodic(joints)]
        roots: list[Equilibrium] = []
        closest: Equilibrium | None = None
        for c in candidates:
            c = self._reduce(c, joints)
            eq = self._root(c, joints)
            if eq.kind == "neutral" and eq.residual <= tol:
                eq = self._slide(c, eq, joints, tol)
            if closest is None or eq.residual < closest.residual:
                closest = eq
            if eq.residual <= tol and not any(
                np.max(np.abs(self._apart(eq.q, r.q, periodic)), initial=0.0) <= 1e-6 for r in roots
            ):
                roots.append(eq)
        anchor = self.anchor[joints]
        rank = {"stable": 0, "neutral": 1, "unstable": 2}  # neutral: a weak minimum of V
        roots.sort(key=lambda e: (rank[e.kind], float(np.linalg.norm(e.q - anchor))))
        chosen = roots[0] if roots else None
        others = sorted(roots[1:], key=lambda e: float(np.linalg.norm(e.q - anchor)))
        if chosen is not None and chosen.kind == "neutral":
            # Neutral roots next to a neutral one are points of its continuum, not others.
            others = [e for e in others if e.kind != "neutral"]
        return EquilibriumSearch(
            tuple(joints),
            *self._labels(joints),
            starts=len(starts),
            chosen=chosen,
            others=others,
            closest=chosen or closest,
            tolerance=tol,
        )

    def given(
        self, about: Sequence[float], joints: Sequence[int] | None = None
    ) -> EquilibriumSearch:
        """The given point ``about`` (n values, rad | m) as the equilibrium of ``joints``,
        polished to the exact root nearby.

        Raises
        ------
        ValueError
            ``about`` has the wrong length or is not an equilibrium: its residual force
            exceeds ``ABOUT_TOL · max(1, ‖K‖₂)`` (one line, naming the forces in N·m | N).
        """
        joints = list(range(self.n) if joints is None else joints)
        q = np.asarray(about, dtype=float).ravel()
        if q.size != self.n:
            raise AnalysisError(
                f"expected {self.n} positions (rad | m), got {q.size}", argument="about"
            )
        if not np.all(np.isfinite(q)):
            raise AnalysisError(
                f"positions must be finite numbers, got {q.tolist()}", argument="about"
            )
        r = self.forces(q)
        K = self.stiffness(q)
        tol = ABOUT_TOL * max(1.0, float(np.linalg.norm(K, 2)))
        if np.max(np.abs(r)) > tol:
            worst = int(np.argmax(np.abs(r)))
            text = ", ".join(f"{v:.4g} {u}" for v, u in zip(r, self.force_units, strict=True))
            found = self.search()
            hint = ""
            if found.chosen is not None:
                hint = f"; the search finds a {found.chosen.kind} one at "
                hint += found.point(found.chosen.q)
            raise AnalysisError(
                f"q* = {_point(q, self.names, self.units)} is not an equilibrium: the "
                f"generalized forces do not balance there, g − Q = ({text}), "
                f"{abs(r[worst]):.4g} {self.force_units[worst]} at {self.names[worst]} "
                f"(at most {tol:.2g} accepted){hint}",
                argument="about",
            )
        polished = self._polish(q, list(range(self.n)))
        if np.max(np.abs(self.forces(polished))) > np.max(np.abs(r)):
            polished = q  # the root finder made it worse (a singular K): keep what was given
        eq = self._root(polished, joints)
        return EquilibriumSearch(
            tuple(joints),
            *self._labels(joints),
            starts=0,
            chosen=eq,
            closest=eq,
            tolerance=tol,
            given=True,
        )

    def _labels(self, joints: Sequence[int]) -> tuple[tuple[str, ...], ...]:
        return tuple(
            tuple(seq[j] for j in joints) for seq in (self.names, self.units, self.force_units)
        )


def _point(q: Sequence[float], names: Sequence[str], units: Sequence[str]) -> str:
    vals = [f"{0.0 if abs(v) < 1e-12 else v:.10g}" for v in q]
    if len(vals) == 1:
        return f"{vals[0]} {units[0]}"
    if len(set(units)) <= 1:
        return f"({', '.join(vals)}) {units[0] if units else ''}".rstrip()
    return (
        "(" + ", ".join(f"{n} = {v} {u}" for n, v, u in zip(names, vals, units, strict=True)) + ")"
    )


def _radical_inverse(i: int, base: int) -> float:
    """The i-th point of van der Corput's sequence in ``base``: i's digits mirrored."""
    out, f = 0.0, 1.0 / base
    while i:
        i, digit = divmod(i, base)
        out += digit * f
        f /= base
    return out
