"""Symbolic dynamics by the seed paper's matrix method: pseudo-inertias, T, P and Lagrange.

For link i with transition ``A_0i(q)`` and 4x4 pseudo-inertia ``H_i``:

* kinetic energy ``T_i = ½ tr(Ȧ_0i H_i Ȧ_0iᵀ)``;
* potential energy ``P_i = -m_i Gᵀ A_0i R_i`` with ``G = [g_x g_y g_z 0]ᵀ`` and ``R_i`` the
  centre of gravity in ``O_i``;
* Lagrange's equations ``M(q) q̈ + C(q, q̇) q̇ + g(q) + F(q̇) = Q``, where the inertia
  matrix comes from the trace formula ``M_jk = Σ_i tr(U_ij H_i U_ikᵀ)``,
  ``U_ij = ∂A_0i/∂q_j`` (no huge T is ever differentiated), ``C`` from the Christoffel
  symbols of M, and ``g = ∂P/∂q``.
* The joints' drives: each rotor's inertia ``armature·gear_ratio²`` as seen by its joint
  adds to M's diagonal (and ``½ Σ I_ri q̇_i²`` to T; constant, so C and g do not change and
  ``Ṁ - 2C`` stays skew), and ``F_i = viscous_i q̇_i + coulomb_i sign(q̇_i)`` is the friction
  the drive overcomes. A robot without them has exactly the rigid-body expressions.

Every entry is kept in the canonical angle-sum form of :mod:`robomodel.symbolic.trigonometric`.

Examples
--------
>>> from robomodel.description.robot_file import load_robot
>>> model = SymbolicModel(load_robot("mp5", symbolic=["a2", "a5", "m5"]))
>>> model.M[2, 2]  # the lift carries links 3-5: (m3 + m4 + m5), with m5 symbolic
m5 + 50
>>> model.g[2]  # the lift's weight, N
981*(m5 + 50)/100
"""

from __future__ import annotations

from functools import cached_property

import sympy as sp

from robomodel.core.errors import Error
from robomodel.description.robot import Link, Robot
from robomodel.symbolic.expression_set import ExpressionSet
from robomodel.symbolic.form_choice import EXPANSION_BUDGET, FRAME_TERMS, choose_form
from robomodel.symbolic.kinematics import (
    accumulate,
    jacobian,
    revolute_angles,
    transition_matrices,
)
from robomodel.symbolic.trigonometric import (
    compact,
    derivative_terms,
    expansion_size,
    fourier_terms,
    from_terms,
    readable,
)

__all__ = [
    "CANONICAL_BUDGET",
    "EXPANSION_BUDGET",
    "MAX_JOINTS",
    "CanonicalFormTooLarge",
    "TooManyJoints",
    "choose_simplify",
    "pseudo_inertia",
    "SymbolicModel",
]


def _evaluate_constant_trig(expr: sp.Expr) -> sp.Expr:
    consts = {x: x.evalf(15) for x in expr.atoms(sp.sin, sp.cos) if not x.free_symbols}
    return expr.xreplace(consts) if consts else expr


def pseudo_inertia(link: Link) -> sp.Matrix:
    """The 4x4 pseudo-inertia matrix ``H = ∫ R Rᵀ dm`` of a link, in its frame ``O_i``.

    ``H = [[J, m c], [m cᵀ, m]]`` with ``J = ∫ r rᵀ dm`` the second moments about the frame
    origin. They relate to the moments of inertia as in the paper: ``J_yy + J_zz = J_x`` and
    so on, i.e. ``J = ½ tr(I_O) E - I_O`` with ``I_O = I_c + m(|c|² E - c cᵀ)`` (parallel
    axes). Units: kg·m² (J), kg·m (m c), kg (m).
    """
    m = sp.sympify(link.mass)
    c = sp.Matrix(link.com)
    i_origin = link.inertia_matrix + m * ((c.T * c)[0, 0] * sp.eye(3) - c * c.T)
    j = i_origin.trace() / 2 * sp.eye(3) - i_origin
    h = sp.zeros(4, 4)
    h[:3, :3] = j
    h[:3, 3] = m * c
    h[3, :3] = m * c.T
    h[3, 3] = m
    return h


# The frames' and the expansion's limits live beside the decision (form_choice).
CANONICAL_BUDGET = FRAME_TERMS


MAX_JOINTS = 12
"""The most moving joints a model is derived for (dynamics, simulate, derive, export ...).
Measured, a first build of a random revolute chain (general form, one core): 8 joints 5 s,
12 joints 20 s, 16 and 20 joints past 4 and 5 minutes without an end; a cached model loads
in milliseconds. ``fk`` needs no model: it computes the frames of any chain (2 000 links in
10 s)."""


class TooManyJoints(Error, ValueError):
    """A robot with more moving joints than :data:`MAX_JOINTS`: its model is not derived."""


class CanonicalFormTooLarge(Error, RuntimeError):
    """A canonical derivation went past :data:`EXPANSION_BUDGET` (caught by ``"auto"``)."""


def choose_simplify(robot: Robot) -> str:
    """``"fourier"`` where the canonical form stays small, else ``"none"``, decided in
    milliseconds from the frames (see :func:`robomodel.symbolic.form_choice.choose_form`):
    every constant rotation an exact multiple of π/2 — a decimal such as ``1.57079632679``
    is the rational it denotes, not π/2 —, no entry of the frames ``A_0i`` over
    :data:`CANONICAL_BUDGET` terms in that form, and no entry of M over
    :data:`EXPANSION_BUDGET` monomials before cancelling.

    Examples
    --------
    >>> from robomodel.description.robot_file import load_robot
    >>> choose_simplify(load_robot("mp5"))
    'fourier'
    """
    return choose_form(robot).simplify


class SymbolicModel:
    """The symbolic model of a robot; every part is derived on first use and then kept.

    Parameters
    ----------
    robot
        The description; parameters with values are substituted, symbolic ones kept.
    simplify : {"auto", "fourier", "none"}
        ``"auto"`` (default) picks by :func:`choose_simplify`, exactly and before anything
        is derived: the canonical form where every constant rotation is a multiple of π/2
        and the frames, M and C stay small in it (bounded from the frames' Fourier
        support), else the general one; a canonical derivation that still expands past
        :data:`EXPANSION_BUDGET` (symbolic coefficients, which the bound counts as one)
        falls back to the general form. ``form_reason`` says which and why.
        ``"fourier"`` keeps every entry in the exact, canonical angle-sum form of
        :mod:`robomodel.symbolic.trigonometric` — the readable model. ``"none"`` skips all
        simplification and evaluates sines and cosines of constant angles to 15-digit floats: the
        expressions stay unexpanded trees, which is what a general 6- or 7-axis arm with
        skew axes needs (its canonical form has thousands of terms); use it for numbers.
    pretty
        With ``"fourier"``, also pass the final M, C, g, T, P and frames through
        :func:`robomodel.symbolic.trigonometric.readable` (``sin(q5)*sin(q1 + q2 + q4)`` rather
        than a half-sum of cosines).

    Attributes
    ----------
    robot : Robot
        The resolved description.
    q, qd, qdd, tau : tuple of sympy.Symbol
        Joint variables, velocities, accelerations and generalized forces (printed ``Q_i``,
        as in the paper: N·m for a revolute joint, N for a prismatic one).
    """

    def __init__(self, robot: Robot, *, simplify: str = "auto", pretty: bool = True) -> None:
        if simplify not in ("auto", "fourier", "none"):
            raise ValueError(f"simplify must be 'auto', 'fourier' or 'none', not {simplify!r}")
        if robot.dof > MAX_JOINTS:
            raise TooManyJoints(
                f"{robot.source}: {robot.dof} moving joints; robomodel derives the model of at "
                f"most {MAX_JOINTS} (a first build of 12 takes about 20 s, of 20 more than 5 "
                "minutes); fk computes the frames of any chain"
            )
        self.robot = robot.resolved()
        self.q = self.robot.q
        self.qd = self.robot.qd
        self.qdd = self.robot.qdd
        self.tau = self.robot.forces
        self.angles = revolute_angles(self.robot)
        self._budget: int | None = None
        if simplify != "auto":
            self._start(simplify, pretty)
            self.form_reason = f"asked for (simplify={simplify!r})"
            return
        chosen = choose_form(self.robot)
        self._start(chosen.simplify, pretty)
        self.form_reason = chosen.reason
        if chosen.simplify == "none":
            return
        # Derive the dynamics now, within the budget: a canonical form that runs away all
        # the same (symbolic parameters make coefficients the bound counts as one) falls
        # back to the general form instead of taking minutes.
        self._budget = EXPANSION_BUDGET
        try:
            _ = self._C_canonical, self._g_canonical  # M, its derivatives, C, and g
        except CanonicalFormTooLarge as exc:
            self._start("none", pretty)
            self.form_reason = f"the canonical form ran past its budget ({exc})"
        finally:
            self._budget = None

    def _start(self, simplify: str, pretty: bool) -> None:
        """(Re)start the derivation in ``simplify``'s form, forgetting anything derived."""
        for name, value in type(self).__dict__.items():
            if isinstance(value, cached_property):
                self.__dict__.pop(name, None)
        self.__dict__.pop("_full_cache", None)
        self.simplify = simplify
        self.pretty = pretty and simplify == "fourier"
        self._definitions: list[tuple[sp.Symbol, sp.Expr]] = []

    def __repr__(self) -> str:
        return f"<SymbolicModel {self.robot.name}: {self.n} joints, simplify={self.simplify!r}>"

    # -- helpers -----------------------------------------------------------------------
    def _compact(self, expr: sp.Expr, display: bool = False) -> sp.Expr:
        if self.simplify == "none":
            return self._expand(expr) if display else self._intern(expr)
        if self._budget is not None:
            size = expansion_size(expr)
            if size > self._budget:
                raise CanonicalFormTooLarge(f"an entry expands to {size} monomials")
        e = compact(expr, self.angles)
        return readable(e) if (display and self.pretty) else e

    def _plain(self, expr: sp.Expr) -> sp.Expr:
        """For display, without the Fu pass."""
        return self._expand(expr) if self.simplify == "none" else compact(expr, self.angles)

    def _matrix(self, m: sp.MatrixBase, display: bool = False) -> sp.Matrix:
        return sp.Matrix(m.rows, m.cols, [self._compact(e, display) for e in m])

    def _intern(self, expr: sp.Expr) -> sp.Expr:
        """Name a non-trivial intermediate result (``simplify="none"``): products of the chain
        then refer to it instead of copying its tree, which keeps derivation linear in size."""
        expr = sp.sympify(expr)
        if expr.is_Atom or (expr.is_Mul and len(expr.args) == 2 and expr.args[0] == -1):
            return expr
        name = sp.Symbol(f"_x{len(self._definitions)}", real=True)
        self._definitions.append((name, expr))
        return name

    @property
    def definitions(self) -> list[tuple[sp.Symbol, sp.Expr]]:
        """Intermediate results ``(name, expression)`` in evaluation order (only with
        ``simplify="none"``); the internal M, C, g refer to these names."""
        return list(self._definitions)

    def _expand(self, expr: sp.Expr) -> sp.Expr:
        """Replace intermediate names by their full expressions."""
        expr = sp.sympify(expr)
        if not self._definitions or not expr.free_symbols & self._names:
            return expr
        return expr.xreplace(self._full)

    @property
    def _names(self) -> set[sp.Symbol]:
        return {name for name, _ in self._definitions}

    @property
    def _full(self) -> dict[sp.Symbol, sp.Expr]:
        full: dict[sp.Symbol, sp.Expr] = getattr(self, "_full_cache", {})
        for name, value in self._definitions[len(full) :]:
            full[name] = value.xreplace(full)
        self._full_cache = full
        return full

    @cached_property
    def _A(self) -> list[sp.Matrix]:
        """The transition matrices as the derivation uses them."""
        a = transition_matrices(self.robot)
        if self.simplify == "none":
            a = [m.applyfunc(_evaluate_constant_trig) for m in a]
        return a

    @property
    def n(self) -> int:
        return self.robot.dof

    # -- kinematics --------------------------------------------------------------------
    @cached_property
    def transitions(self) -> list[sp.Matrix]:
        """``[A_01, ..., A_{n-1,n}]``."""
        return [self._matrix(a, True) for a in self._A]

    @cached_property
    def _frames_canonical(self) -> list[sp.Matrix]:
        return accumulate(self._A, self._matrix)

    @cached_property
    def frames(self) -> list[sp.Matrix]:
        """``[A_01, A_02, ..., A_0n]``."""
        return [self._matrix(a, True) for a in self._frames_canonical]

    @cached_property
    def tool(self) -> sp.Matrix:
        """The gripper point in ``O_0`` (3x1, m)."""
        return self._matrix(self._tool_internal, True)

    @cached_property
    def jacobian(self) -> sp.Matrix:
        """Geometric Jacobian of the gripper point (6 x n): linear rows, then angular."""
        return self._matrix(jacobian(self.robot, compact=self.simplify == "fourier"), True)

    # -- dynamics ----------------------------------------------------------------------
    @cached_property
    def pseudo_inertias(self) -> list[sp.Matrix]:
        """``[H_1, ..., H_n]`` (4x4 each)."""
        return [pseudo_inertia(link) for link in self.robot.links]

    @cached_property
    def U(self) -> list[list[sp.Matrix | None]]:
        """``U[i][j] = ∂A_0,i+1/∂q_j+1`` (zero-based; ``None`` where ``j > i``)."""
        if self.simplify == "fourier":
            return self._U_canonical()
        a = self._A
        n = self.n
        prefix = [sp.eye(4), *self._frames_canonical]
        out: list[list[sp.Matrix | None]] = []
        for i in range(n):
            row: list[sp.Matrix | None] = []
            for j in range(n):
                if j > i:
                    row.append(None)
                    continue
                # ∂A_0i/∂q_j = A_0,j-1 · ∂A_{j-1,j}/∂q_j · A_{j,i}
                tail = sp.eye(4)
                for k in range(i, j, -1):
                    tail = self._matrix(a[k] * tail)
                u = self._matrix(prefix[j] * a[j].diff(self.q[j])) * tail
                row.append(self._matrix(u))
            out.append(row)
        return out

    def _U_canonical(self) -> list[list[sp.Matrix | None]]:
        # The canonical form is unique and a derivative changes no frequency: U_ij is the
        # derivative of A_0i's Fourier terms, term by term — the frames are multiplied up
        # once, not once per (i, j), and nothing is expanded again.
        out: list[list[sp.Matrix | None]] = []
        for f in self._frames_canonical:
            terms = [fourier_terms(e, self.angles) for e in f]
            if any(t is None for t in terms):  # not a trigonometric polynomial: as it is
                out.append([self._matrix(f.diff(q)) for q in self.q])
                continue
            out.append([self._derivative(f, terms, q) for q in self.q])
        return [[u if j <= i else None for j, u in enumerate(row)] for i, row in enumerate(out)]

    def _derivative(self, f: sp.Matrix, terms: list, q: sp.Symbol) -> sp.Matrix:
        """``∂f/∂q`` of a canonical matrix from its entries' Fourier ``terms``, canonical."""
        entries = []
        for t in terms:
            d = derivative_terms(t, self.angles, q)
            entries.append(from_terms({k: sp.factor_terms(c) for k, c in d.items()}, self.angles))
        return sp.Matrix(f.rows, f.cols, entries)

    @cached_property
    def link_mass_matrices(self) -> list[sp.Matrix]:
        """Each link's share of M: ``M^(i)_jk = tr(U_ij H_i U_ikᵀ)``, so ``T_i = ½ q̇ᵀ M^(i) q̇``."""
        return [self._symmetric(self._link_traces(i)) for i in range(self.n)]

    def _symmetric(self, m: sp.Matrix) -> sp.Matrix:
        """Simplify the upper triangle of a symmetric matrix and mirror it."""
        out = sp.zeros(m.rows, m.cols)
        for j in range(m.rows):
            for k in range(j, m.cols):
                out[j, k] = out[k, j] = self._compact(m[j, k])
        return out

    def _link_traces(self, i: int) -> sp.Matrix:
        """Link i's raw share ``tr(U_ij H_i U_ikᵀ)`` (n x n, not yet simplified)."""
        n = self.n
        h = self.pseudo_inertias[i]
        uh = [u[:3, :] * h for u in self.U[i][: i + 1]]
        share = sp.zeros(n, n)
        for j in range(i + 1):
            for k in range(j, i + 1):
                uk = self.U[i][k]
                val = sum((uh[j][r, c] * uk[r, c] for r in range(3) for c in range(4)), 0)
                share[j, k] = share[k, j] = val
        return share

    @cached_property
    def _M_canonical(self) -> sp.Matrix:
        # Sum the raw traces over links and bring each entry to canonical form once: cheaper
        # than simplifying every link's share first (those are only needed for T_i).
        total = sp.zeros(self.n, self.n)
        for i in range(self.n):
            total += self._link_traces(i)
        for i, rotor in enumerate(self.rotor_inertias):
            if rotor != 0:  # (left alone at zero: the rigid-body entries stay as they were)
                total[i, i] += rotor
        return self._symmetric(total)

    @cached_property
    def rotor_inertias(self) -> list[sp.Expr]:
        """Each joint's rotor inertia as its joint sees it, ``armature·gear_ratio²``
        (kg·m² | kg): the drives' share of M, on its diagonal."""
        return [sp.sympify(j.reflected_inertia) for j in self.robot.joints]

    @cached_property
    def rotor_kinetic_energy(self) -> sp.Expr:
        """The rotors' kinetic energy ``½ Σ I_ri q̇_i²`` (J), part of :attr:`T`."""
        return sp.Add(*(r * v**2 for r, v in zip(self.rotor_inertias, self.qd, strict=True))) / 2

    @cached_property
    def friction(self) -> sp.Matrix:
        """Joint friction ``F(q̇)``, ``F_i = viscous_i q̇_i + coulomb_i sign(q̇_i)`` (n x 1,
        N·m | N); zero for a robot without friction."""
        return sp.Matrix([j.friction_force() for j in self.robot.joints])

    @cached_property
    def M(self) -> sp.Matrix:
        """The inertia matrix M(q) (n x n; kg, kg·m, kg·m² by joint types)."""
        return self._plain_matrix(self._M_canonical)

    def _plain_matrix(self, m: sp.MatrixBase) -> sp.Matrix:
        # M, C, g are shown in the canonical form: the Fu pass costs half the derivation time
        # on a symbolic robot and does not shorten these polynomial-like entries.
        if self.simplify == "fourier":
            return sp.Matrix(m)  # already canonical
        return sp.Matrix(m.rows, m.cols, [self._plain(e) for e in m])

    @cached_property
    def mass_derivatives(self) -> list[sp.Matrix]:
        """``[∂M/∂q_1, ..., ∂M/∂q_n]`` (n x n each), in the form the derivation keeps.

        In the canonical form a derivative is cheap and exact. For unexpanded trees it is
        taken structurally instead, from the second derivatives of the frames:
        ``∂M_jk/∂q_l = Σ_i tr(U_ijl H_i U_ikᵀ) + tr(U_ij H_i U_iklᵀ)`` with
        ``U_ijl = ∂²A_0i/∂q_j∂q_l`` — differentiating large trees with sympy costs minutes.
        """
        if self.simplify == "fourier":
            return [self._M_canonical.diff(qi) for qi in self.q]
        n, a, q = self.n, self._A, self.q
        d1 = [a[p].diff(q[p]) for p in range(n)]
        d2 = [a[p].diff(q[p], 2) for p in range(n)]

        def chain(i: int, j: int, l: int) -> sp.Matrix:
            m = sp.eye(4)
            for p in range(i + 1):
                order = (p == j) + (p == l)
                m = self._matrix(m * (a[p] if order == 0 else d1[p] if order == 1 else d2[p]))
            return m[:3, :]

        out = [sp.zeros(n, n) for _ in range(n)]
        for i in range(n):
            h = self.pseudo_inertias[i]
            u = [self.U[i][k][:3, :] for k in range(i + 1)]
            for l in range(i + 1):
                for j in range(i + 1):
                    ujl_h = chain(i, j, l) * h
                    for k in range(i + 1):
                        w = sum((ujl_h[r, c] * u[k][r, c] for r in range(3) for c in range(4)), 0)
                        out[l][j, k] += w
                        out[l][k, j] += w
        return [self._matrix(d) for d in out]

    @cached_property
    def christoffel(self) -> list[list[list[sp.Expr]]]:
        """``Γ[k][j][i] = ½(∂M_kj/∂q_i + ∂M_ki/∂q_j - ∂M_ji/∂q_k)``."""
        n, d = self.n, self.mass_derivatives
        return [
            [
                [self._compact((d[i][k, j] + d[j][k, i] - d[k][j, i]) / 2) for i in range(n)]
                for j in range(n)
            ]
            for k in range(n)
        ]

    @cached_property
    def _C_canonical(self) -> sp.Matrix:
        n, gam = self.n, self.christoffel
        c = sp.zeros(n, n)
        for k in range(n):
            for j in range(n):
                c[k, j] = self._compact(sum((gam[k][j][i] * self.qd[i] for i in range(n)), 0))
        return c

    @cached_property
    def C(self) -> sp.Matrix:
        """The Coriolis/centrifugal matrix C(q, q̇) from Christoffel symbols (Ṁ - 2C skew)."""
        return self._plain_matrix(self._C_canonical)

    @cached_property
    def link_potential_energies(self) -> list[sp.Expr]:
        """``[P_1, ..., P_n]``, ``P_i = -m_i Gᵀ A_0i R_i`` (J)."""
        g = sp.Matrix([*self.robot.gravity, 0])
        out = []
        for link, a in zip(self.robot.links, self._frames_canonical, strict=True):
            r = sp.Matrix([*link.com, 1])
            out.append(self._compact(-sp.sympify(link.mass) * (g.T * a * r)[0, 0]))
        return out

    @cached_property
    def _P_canonical(self) -> sp.Expr:
        return self._compact(sp.Add(*self.link_potential_energies))

    @cached_property
    def P(self) -> sp.Expr:
        """Total potential energy (J)."""
        return self._compact(self._P_canonical, True)

    @cached_property
    def _g_canonical(self) -> sp.Matrix:
        # g_k = ∂P/∂q_k = -Σ_{i≥k} m_i Gᵀ U_ik R_i, from the frame derivatives already at hand.
        grav = sp.Matrix([*self.robot.gravity, 0])
        out = []
        for k in range(self.n):
            total = 0
            for i in range(k, self.n):
                link = self.robot.links[i]
                r = sp.Matrix([*link.com, 1])
                total += -sp.sympify(link.mass) * (grav.T * self.U[i][k] * r)[0, 0]
            out.append(self._compact(total))
        return sp.Matrix(out)

    @cached_property
    def g(self) -> sp.Matrix:
        """Generalized gravity forces ``g = ∂P/∂q`` (n x 1)."""
        return self._plain_matrix(self._g_canonical)

    @cached_property
    def link_kinetic_energies(self) -> list[sp.Expr]:
        """``[T_1, ..., T_n]``, ``T_i = ½ tr(Ȧ_0i H_i Ȧ_0iᵀ)`` (J)."""
        qd = sp.Matrix(self.qd)
        # No Fu pass here: the canonical polynomial in q̇ reads better than Fu's factoring.
        return [self._plain((qd.T * mi * qd)[0, 0] / 2) for mi in self.link_mass_matrices]

    @cached_property
    def _T_internal(self) -> sp.Expr:
        qd = sp.Matrix(self.qd)
        return self._compact((qd.T * self._M_canonical * qd)[0, 0] / 2)

    @cached_property
    def _tool_internal(self) -> sp.Matrix:
        p = self._frames_canonical[-1] * sp.Matrix([*self.robot.tool, 1])
        return self._matrix(p[:3, 0])

    @cached_property
    def T(self) -> sp.Expr:
        """Total kinetic energy ``½ q̇ᵀ M q̇`` (J): the links' and the rotors'."""
        return self._plain(self._T_internal)

    @cached_property
    def bias(self) -> sp.Matrix:
        """Bias forces ``C(q, q̇) q̇ + g(q) + F(q̇)`` (n x 1)."""
        qd = sp.Matrix(self.qd)
        # F is added after simplification: sign(q̇) is no polynomial in sines and cosines.
        return self._matrix(self._C_canonical * qd + self._g_canonical, True) + self.friction

    @cached_property
    def _equations(self) -> list[sp.Eq]:
        """Lagrange's equations ``Σ_j M_ij q̈_j + (C q̇)_i + g_i + F_i = Q_i``, one per joint."""
        qdd = sp.Matrix(self.qdd)
        lhs = self._M_canonical * qdd + self._C_canonical * sp.Matrix(self.qd) + self._g_canonical
        f = self.friction
        return [sp.Eq(self._compact(lhs[i], True) + f[i], self.tau[i]) for i in range(self.n)]

    def expression_set(self, *, coriolis: bool = True, lagrange: bool = True) -> ExpressionSet:
        """Every output the compiled kernels are generated from, in the form the derivation
        keeps it (canonical, or unexpanded trees over the named :attr:`definitions`), with
        the definitions complete: see :class:`~robomodel.symbolic.expression_set.ExpressionSet`.
        Derives whatever is not derived yet.

        Parameters
        ----------
        coriolis
            Include C(q, q̇) (Christoffel symbols: O(n³) entries, the costliest part of a
            general arm's derivation); ``False`` leaves it underived and ``None``.
        lagrange
            Include M, g and T (the trace formula's O(n²) frame derivatives); ``False``
            leaves them, and C, underived: only the kinematics, P and the friction F.
        """
        mass = self._M_canonical if lagrange else None
        gravity = self._g_canonical if lagrange else None
        cor = self._C_canonical if (coriolis and lagrange) else None
        kinetic = self._T_internal if lagrange else None
        tool, jac, frames = self._tool_internal, self.jacobian, self._frames_canonical
        potential = self._P_canonical
        return ExpressionSet(
            definitions=tuple(self.definitions),  # complete only once every output exists
            mass=mass,
            coriolis=cor,
            gravity=gravity,
            friction=self.friction,
            kinetic=kinetic,
            potential=potential,
            tool=tool,
            jacobian=jac,
            frames=tuple(frames),
        )

    def equations(self) -> list[sp.Eq]:
        """Lagrange's equations ``Σ_j M_ij q̈_j + (C q̇)_i + g_i + F_i = Q_i``, one per joint
        (``F_i`` only where the joint has friction)."""
        return list(self._equations)
