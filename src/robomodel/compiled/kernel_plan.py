"""Which formulation computes each kernel of a numeric model, as expressions ready to print.

The model's outputs (M, h, τ, q̈, g, the kinematics, P) can each be computed more than one
way: from the Lagrange expressions of the symbolic model, or from a symbolic recursive
Newton–Euler pass (:mod:`robomodel.symbolic.newton_euler`), or, for M, the
composite-rigid-body algorithm (:mod:`robomodel.symbolic.composite_bodies`), or, for q̈, the
articulated-body algorithm (:mod:`robomodel.symbolic.articulated_body`). :func:`plan_kernels`
takes each from whichever is fewer operations after ``sympy.cse`` and returns a
:class:`KernelPlan`: one :class:`Kernel` (assignments in evaluation order, then outputs)
per straight-line function, and ``None`` where a kernel is assembled from others by a loop
(M column by column, h from its parts, τ = M q̈ + h, q̈ by a Cholesky solve). Every code
generator prints the same plan: the C of the Python extension
(:mod:`robomodel.compiled.codegen`) and the standalone C, Python and Octave of
:mod:`robomodel.export`, so all of them compute the same numbers by the same formulas.

Examples
--------
>>> from robomodel.description.robot_file import load_robot
>>> from robomodel.symbolic.lagrange import SymbolicModel
>>> plan = plan_kernels(SymbolicModel(load_robot("mp5")))
>>> plan.n, plan.mass is not None, plan.mass_columns is None
(5, True, True)
>>> plan.mass.targets[:2]
[('out', 0), ('out', 1)]
"""

from __future__ import annotations

import graphlib
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property

import sympy as sp
from sympy.simplify.cse_main import tree_cse

from robomodel.symbolic import (
    articulated_body,
    composite_bodies,
    newton_euler,
    spatial_derivatives,
)
from robomodel.symbolic.expression_set import ExpressionSet
from robomodel.symbolic.lagrange import SymbolicModel
from robomodel.symbolic.tool_bias import tool_bias_acceleration

__all__ = [
    "Kernel",
    "KernelPlan",
    "Target",
    "composite_mass_kernel",
    "jacobian_dot_qd_kernel",
    "operation_count",
    "plan_kernels",
    "variables",
]

Target = tuple[str, int]


def operations(expr: sp.Expr) -> int:
    """The operations of ``expr`` as C evaluates it: one per addition, subtraction,
    multiplication, division and function call; ``x**k`` is ``|k| - 1`` products.

    Like ``sympy.count_ops`` on the result of ``sympy.cse`` (the trees hold no repeated
    subtrees, so a plain walk is linear), but about a hundred times faster: counting a
    7-link arm's Lagrange bias with ``count_ops`` takes 0.4 s of the build.
    """
    if expr.is_Atom:
        return 0
    args = expr.args
    if expr.is_Pow and args[1].is_Integer:
        k = int(args[1])
        return abs(k) - 1 + (k < 0) + operations(args[0])
    if expr.is_Add:
        # a - b is one operation: a negated term costs nothing extra.
        terms = [-t if t.could_extract_minus_sign() else t for t in args]
        return len(args) - 1 + sum(operations(t) for t in terms)
    own = len(args) - 1 if expr.is_Mul else 1
    return own + sum(operations(a) for a in args)


class Kernel:
    """The outputs of one straight-line function after ``sympy.cse``.

    Parameters
    ----------
    outputs
        ``((array, index), expression)`` pairs: ``out[3] = expression``.
    definitions
        Named intermediate results the expressions may use (only those needed are kept).
    regroup
        Let ``sympy.cse`` also look for common parts of sums and products (its ``opt_cse``
        pass). The recursive passes name every intermediate already, and there the pass
        finds next to nothing (a 6-axis arm's Newton–Euler and articulated-body kernels:
        the same operations, or 4 more of 1 273) while it is half of their code
        generation: they are generated with ``regroup=False``, repeated subtrees alone.

    Attributes
    ----------
    targets : list of (str, int)
        Where each output goes, 0-based.
    assignments : list of (sympy.Symbol, sympy.Expr)
        Locals in evaluation order: the needed definitions and cse's own ``t_k``.
    outputs : list of sympy.Expr
        The outputs over those locals, one per target.
    """

    def __init__(
        self,
        outputs: Sequence[tuple[Target, sp.Expr]],
        definitions: Sequence[tuple[sp.Symbol, sp.Expr]] = (),
        *,
        regroup: bool = True,
    ) -> None:
        exprs = [sp.sympify(e) for _, e in outputs]
        table = dict(definitions)
        needed: set[sp.Symbol] = set()
        stack = [s for e in exprs for s in e.free_symbols if s in table]
        while stack:
            s = stack.pop()
            if s not in needed:
                needed.add(s)
                stack.extend(x for x in table[s].free_symbols if x in table)
        used = [(s, v) for s, v in definitions if s in needed]
        todo = [v for _, v in used] + exprs
        names = sp.numbered_symbols("t_")
        if regroup:
            replacements, reduced = sp.cse(todo, symbols=names, order="none")
        else:  # sympy.cse less its opt_cse pass: repeated subtrees only
            replacements, reduced = tree_cse(todo, names, {}, "none", ())
        assigned = dict(replacements)
        assigned.update({s: reduced[k] for k, (s, _) in enumerate(used)})
        graph = {s: {x for x in v.free_symbols if x in assigned} for s, v in assigned.items()}
        order = graphlib.TopologicalSorter(graph).static_order()
        self.targets: list[Target] = [target for target, _ in outputs]
        self.assignments = [(s, assigned[s]) for s in order]
        self.outputs = list(reduced[len(used) :])

    @staticmethod
    def local_name(symbol: sp.Symbol) -> str:
        """The name of an assignment's local in generated code (no leading underscore, which
        C reserves and Octave refuses)."""
        return str(symbol).lstrip("_")

    @cached_property
    def operations(self) -> int:
        """Arithmetic operations and function calls of the code (see :func:`operations`)."""
        return sum(operations(v) for v in [*(v for _, v in self.assignments), *self.outputs])


def operation_count(
    outputs: Sequence[sp.Expr], definitions: Sequence[tuple[sp.Symbol, sp.Expr]] = ()
) -> int:
    """Arithmetic operations and function calls of a kernel computing ``outputs`` after
    ``sympy.cse`` (additions, multiplications, divisions and calls, as ``sympy.count_ops``
    counts them): the measure by which :func:`plan_kernels` picks the formulation of the
    bias and the inverse dynamics."""
    return Kernel([(("out", k), e) for k, e in enumerate(outputs)], definitions).operations


def variables(
    model: SymbolicModel,
    t: sp.Symbol | None = None,
    parameters: Sequence[sp.Symbol] = (),
) -> dict[sp.Symbol, Target]:
    """Where each input symbol is read from: ``q_i → ("q", i-1)``, likewise ``qd``, ``qdd``,
    ``tau`` (the generalized forces), given, the time ``t → ("t", -1)`` (a scalar), and the
    run-time parameters, ``parameters[k] → ("param", k)``."""
    out: dict[sp.Symbol, Target] = {s: ("param", k) for k, s in enumerate(parameters)}
    out.update({s: ("q", i) for i, s in enumerate(model.q)})
    out.update({s: ("qd", i) for i, s in enumerate(model.qd)})
    out.update({s: ("qdd", i) for i, s in enumerate(model.qdd)})
    out.update({s: ("tau", i) for i, s in enumerate(model.robot.forces)})
    if t is not None:
        out[t] = ("t", -1)
    return out


# What a division or square root of the Cholesky solve weighs against an addition, for a
# general arm: the solve is a chain of them, each waiting on the last (13-20 cycles of
# latency against 3-4), and it has no four-state batch version where the articulated-body
# kernel has one. Counted as one, a 7-link arm's M by composite bodies, h and the solve came
# to 2 308 operations against the articulated-body kernel's 2 368, and its batches lost the
# four lanes. The canonical form keeps the plain count: its few-term M and h are what it is
# built for, and mp5's numbers (its tests' step counts) stay as they were.
DIVISION_WEIGHT = 10


def cholesky_operations(n: int, *, weighted: bool = False) -> int:
    """Operations of a Cholesky solve for n joints: the factorization (n³/6 multiply-adds,
    n square roots, n (n − 1)/2 divisions) and two triangular solves (n² multiply-adds and n
    divisions each), about ``n³/3 + 2 n²``; with ``weighted``, each division and square
    root weighs :data:`DIVISION_WEIGHT` operations."""
    slow = n + n * (n - 1) // 2 + 2 * n
    return n**3 // 3 + 2 * n * n + ((DIVISION_WEIGHT - 1) * slow if weighted else 0)


@dataclass(frozen=True)
class KernelPlan:
    """The kernels of one numeric model, each a :class:`Kernel` or ``None`` where it is
    assembled from others.

    Attributes
    ----------
    n : int
        Joints.
    mass : Kernel or None
        M's upper triangle ``out[j*n + k]``, ``k ≥ j`` (mirror it); ``None``: column by
        column from ``mass_columns``.
    mass_columns : Kernel or None
        ``out = M(q) qdd`` (Newton–Euler without velocities and gravity).
    gravity : Kernel
        g(q).
    bias : Kernel or None
        h = C q̇ + g + F; ``None``: ``velocity`` + ``gravity`` (+ ``friction``).
    velocity : Kernel or None
        The velocity terms ``C(q, q̇) q̇`` alone, a quadratic form in q̇ (``C`` is polarized
        from it where ``coriolis`` is ``None``).
    coriolis : Kernel or None
        C(q, q̇) row-major: from the Christoffel symbols of the Lagrange model, or
        ``½ ∂h/∂q̇`` by composite bodies (the same matrix, see
        :func:`~robomodel.symbolic.spatial_derivatives.coriolis_matrix`).
    friction : Kernel or None
        F(q̇), where a joint has friction.
    inverse : Kernel or None
        τ = M q̈ + h; ``None``: from ``mass`` and ``bias``.
    forward : Kernel or None
        The articulated-body algorithm: ``qdd[k]`` and ``pivot[k]`` (all positive exactly
        when M is positive definite); ``None``: M and h with a Cholesky solve.
    tool, jacobian, frames, potential : Kernel
        The tool point (3), the Jacobian (6 × n, row-major), the link frames ``A_0i``
        (n × 4 × 4) and P.
    tool_frame : Kernel or None
        ``A_0n`` times the tool's transform (4 × 4, row-major), where asked for.
    jacobian_dot_qd : Kernel
        ``J̇(q, q̇) q̇`` (6, the Jacobian's rows: the tool point's acceleration, m/s², then
        the last link's angular acceleration, rad/s², in ``O_0``, at ``q̈ = 0`` without
        gravity): the recursive forward pass
        (:func:`~robomodel.symbolic.tool_bias.tool_bias_acceleration`, O(n), about
        70 operations per joint) or, in the canonical form where that is fewer, the
        Jacobian's expressions differentiated (:func:`jacobian_dot_qd_kernel`).
    parameters : tuple of sympy.Symbol
        The run-time parameters the kernels read (``("param", k)``); empty where every
        number is folded in.
    """

    n: int
    mass: Kernel | None
    mass_columns: Kernel | None
    gravity: Kernel
    bias: Kernel | None
    velocity: Kernel | None
    coriolis: Kernel | None
    friction: Kernel | None
    inverse: Kernel | None
    forward: Kernel | None
    tool: Kernel
    jacobian: Kernel
    frames: Kernel
    potential: Kernel
    tool_frame: Kernel | None
    jacobian_dot_qd: Kernel
    parameters: tuple[sp.Symbol, ...] = ()


def plan_kernels(
    model: SymbolicModel,
    *,
    recursive: bool | None = None,
    tool_frame: bool = False,
    parameters: Sequence[sp.Symbol] = (),
) -> KernelPlan:
    """Every kernel of a numeric model, each by its fewest-operations formulation.

    A general arm (``simplify="none"``) takes g, h and C(q, q̇) from Newton–Euler kernels
    and only its kinematics and P from the symbolic model. In the canonical form, M, C, g
    and the kinematics come from the symbolic model, and ``recursive=False`` takes them from
    it for any robot. M is taken from the composite-rigid-body algorithm where that is fewer
    operations than the Lagrange M or, for a general arm, n Newton–Euler passes (one per
    column, the fallback): about a sixth of them for a general 6-7 axis arm. The bias
    ``h = C q̇ + g + F`` and the inverse dynamics ``τ = M q̈ + h`` are each taken from
    whichever is fewer operations:
    the Lagrange expressions, or the symbolic recursive Newton–Euler pass (O(n) where
    Christoffel symbols are O(n³): several times shorter for a general 6-7 axis arm, longer
    for a robot whose canonical form folds to a handful of terms, such as mp5). Forward
    dynamics likewise: the articulated-body algorithm where it is fewer operations than M, h
    and a Cholesky solve together (about n³/3 + 2 n²); not where a pivot is a constant that
    is not positive (a massless tip: M singular everywhere).

    Parameters
    ----------
    model
        A symbolic model with every parameter numeric.
    recursive
        ``True`` or ``False`` forces the recursive algorithms (Newton–Euler, the
        composite-rigid-body one for M, and the articulated-body one where it exists) or
        Lagrange with Cholesky for all of them; ``None`` (default) chooses each by its
        operation count.
    tool_frame
        Also the tool's 4x4 frame (the extension module takes it from the link frames).
    parameters
        Symbols of the robot left for the kernels to read at run time (``("param", k)``,
        see :func:`variables`), so that one build serves every value of them. The
        articulated-body algorithm folds its constants as numbers, so forward dynamics
        then goes by M, h and a Cholesky solve.

    Raises
    ------
    ValueError
        If a parameter of the robot other than ``parameters`` is still symbolic.
    """
    parameters = tuple(parameters)
    model.robot.require_numeric(parameters)
    n = model.n
    # A general arm (unexpanded trees) takes everything dynamic from Newton–Euler: its
    # Lagrange M, g and above all the O(n³) Christoffel symbols were most of the derivation
    # time, of the C source and of the compiler's time.
    lagrange = model.simplify == "fourier" or recursive is False
    exprs = model.expression_set(coriolis=lagrange, lagrange=lagrange)
    defs = list(exprs.definitions)
    # The joints' friction F(q̇) (the rotors' inertia is in M already): part of h and τ.
    friction = Kernel(_vector(exprs.friction)) if model.robot.has_friction else None
    zero = [0] * n
    # The dynamics' kernels, None where the plan has none (from Lagrange or Newton–Euler).
    dynamics = dict.fromkeys(("mass", "columns", "gravity", "bias", "velocity", "inverse"))
    if lagrange:
        dynamics |= _lagrange_kernels(model, exprs, defs, friction)
    else:
        # Newton–Euler without velocities and gravity is τ = M(q) q̈: one pass per column.
        dynamics["columns"] = _newton_euler_kernel(model, "_m", qd=zero, gravity=False)
    if recursive is not False:
        _choose_mass(model, dynamics, recursive)
    if dynamics["mass"] is not None:
        mass_operations = dynamics["mass"].operations
    else:
        mass_operations = n * dynamics["columns"].operations
    if recursive is not False:
        bias_operations = _choose_recursive(
            model, dynamics, recursive, lagrange, friction, mass_operations
        )
    else:
        bias_operations = dynamics["bias"].operations
    forward = None
    if recursive is not False and not parameters:
        solve = cholesky_operations(n, weighted=not lagrange)
        composite = mass_operations + bias_operations + solve
        forward = _articulated_body_kernel(model, recursive, composite)
    coriolis = None
    if exprs.coriolis is not None:
        coriolis = Kernel(_vector(exprs.coriolis), defs)
    if recursive is not False:
        coriolis = _choose_coriolis(model, coriolis, dynamics, recursive)
    tool = None
    if tool_frame:
        tool = Kernel(_vector(exprs.frames[-1] * model.robot.tool_matrix()), defs)
    return KernelPlan(
        n=n,
        mass=dynamics["mass"],
        mass_columns=dynamics["columns"],
        gravity=dynamics["gravity"],
        bias=dynamics["bias"],
        velocity=dynamics["velocity"],
        coriolis=coriolis,
        friction=friction,
        inverse=dynamics["inverse"],
        forward=forward,
        tool=Kernel(_vector(exprs.tool), defs),
        jacobian=Kernel(_vector(exprs.jacobian), defs),
        frames=Kernel(
            [(("out", 16 * i + k), e) for i, a in enumerate(exprs.frames) for k, e in enumerate(a)],
            defs,
        ),
        potential=Kernel([(("out", 0), exprs.potential)], defs),
        tool_frame=tool,
        jacobian_dot_qd=jacobian_dot_qd_kernel(model, exprs),
        parameters=parameters,
    )


def jacobian_dot_qd_kernel(model: SymbolicModel, exprs: ExpressionSet) -> Kernel:
    """``J̇ q̇`` (``out[0..5]``) by the fewer operations of two exact formulations: the
    recursive forward pass rotated into ``O_0`` by the last frame of the expression set
    ``exprs`` (:func:`~robomodel.symbolic.tool_bias.tool_bias_acceleration`), or,
    in the canonical form, ``Σ_k (∂J/∂q_k q̇_k) q̇`` from the Jacobian's own expressions
    (mp5: 48 operations against 109; a general 7-axis arm takes the pass, about 530)."""
    code = tool_bias_acceleration(model.robot, exprs.frames[-1])
    definitions = [*exprs.definitions, *code.definitions]
    recursive = Kernel(_vector(code.outputs), definitions, regroup=False)
    if exprs.definitions:  # unexpanded trees: differentiating them would expand them
        return recursive
    jac = exprs.jacobian
    rate = sp.zeros(*jac.shape)
    for qk, vk in zip(model.q, model.qd, strict=True):
        rate += jac.diff(qk) * vk
    candidate = Kernel(_vector(rate * sp.Matrix(model.qd)))
    return candidate if candidate.operations < recursive.operations else recursive


def _vector(values) -> list[tuple[Target, sp.Expr]]:
    """The outputs ``out[k] = values[k]``."""
    return [(("out", k), e) for k, e in enumerate(values)]


def _newton_euler_kernel(model: SymbolicModel, prefix: str, **zeros) -> Kernel:
    """A Newton–Euler pass as a kernel of n outputs (``zeros``: q̇, q̈, gravity or friction
    off)."""
    code = newton_euler.inverse_dynamics(model.robot, prefix=prefix, **zeros)
    return Kernel(_vector(code.tau), code.definitions, regroup=False)


def _lagrange_kernels(model: SymbolicModel, exprs, defs, friction: Kernel | None) -> dict:
    """M (its upper triangle), g and ``h = C q̇ + g + F`` from the Lagrange expressions."""
    n = model.n
    upper = [(j, k) for j in range(n) for k in range(j, n)]
    mass = Kernel([(("out", j * n + k), exprs.mass[j, k]) for j, k in upper], defs)
    gravity = Kernel(_vector(exprs.gravity), defs)
    h = exprs.coriolis * sp.Matrix(model.qd) + exprs.gravity
    if friction is not None:
        h += exprs.friction
    return {"mass": mass, "gravity": gravity, "bias": Kernel(_vector(h), defs)}


def composite_mass_kernel(model: SymbolicModel) -> Kernel:
    """M's upper triangle (``out[j*n + k]``, ``k ≥ j``) by the composite-rigid-body
    algorithm (:mod:`robomodel.symbolic.composite_bodies`)."""
    n = model.n
    code = composite_bodies.mass_matrix(model.robot, prefix="_c")
    outputs = [(("out", j * n + k), e) for (j, k), e in code.upper]
    return Kernel(outputs, code.definitions, regroup=False)


def _choose_mass(model: SymbolicModel, dynamics: dict, recursive: bool | None) -> None:
    """Take M from the composite-rigid-body algorithm where forced or fewer operations than
    the Lagrange M or n Newton–Euler columns (into ``dynamics``). Not over the Lagrange M,
    exact, of a robot with numbers below the snapping threshold of the recursive passes
    (they would be 0 there: see :func:`~robomodel.symbolic.composite_bodies.folds_exactly`)."""
    lagrange = dynamics["mass"] is not None
    if lagrange and not recursive and not composite_bodies.folds_exactly(model.robot):
        return
    candidate = composite_mass_kernel(model)
    if dynamics["mass"] is not None:
        current = dynamics["mass"].operations
    else:
        current = model.n * dynamics["columns"].operations
    if recursive or candidate.operations < current:
        dynamics["mass"], dynamics["columns"] = candidate, None


def _choose_recursive(
    model: SymbolicModel,
    dynamics: dict,
    recursive: bool | None,
    lagrange: bool,
    friction: Kernel | None,
    mass_operations: int,
) -> int:
    """Take g, h and τ from Newton–Euler where forced or fewer operations (into
    ``dynamics``; a general arm its velocity terms); returns the operations of h."""
    n = model.n
    zero = [0] * n
    # With q̇ = 0 and q̈ = 0, gravity: for a skew arm a fraction of the Lagrange g's size.
    candidate = _newton_euler_kernel(model, "_g", qd=zero, qdd=zero)
    gravity = dynamics["gravity"]
    if gravity is None or recursive or candidate.operations < gravity.operations:
        dynamics["gravity"] = candidate
    if lagrange:
        # Newton–Euler with q̈ = 0 is the bias, gravity included.
        candidate = _newton_euler_kernel(model, "_h", qdd=zero)
        if recursive or candidate.operations < dynamics["bias"].operations:
            dynamics["bias"] = candidate
        bias_operations = dynamics["bias"].operations
    else:
        # A general arm: the velocity terms alone (no gravity, no friction), for C and,
        # with g (and F), for h.
        velocity = _newton_euler_kernel(model, "_v", qdd=zero, gravity=False, friction=False)
        dynamics["velocity"] = velocity
        bias_operations = velocity.operations + dynamics["gravity"].operations + n
        if friction is not None:
            bias_operations += friction.operations + n
    candidate = _newton_euler_kernel(model, "_r")
    # The alternative is M q̈ + h from the other two kernels (2 n² more operations).
    if recursive or candidate.operations < mass_operations + bias_operations + 2 * n * n:
        dynamics["inverse"] = candidate
    return bias_operations


def _choose_coriolis(
    model: SymbolicModel, lagrange: Kernel | None, dynamics: dict, recursive: bool | None
) -> Kernel | None:
    """C(q, q̇) by composite bodies (``½ ∂h/∂q̇``,
    :func:`robomodel.symbolic.spatial_derivatives.coriolis_matrix`) where forced or fewer
    operations than the Lagrange C or, for a general arm, its polarization from the
    velocity terms (2n passes); ``lagrange`` otherwise. Not over the exact Lagrange C of a
    robot with numbers below the recursive passes' snapping threshold (see
    :func:`_choose_mass`)."""
    if lagrange is not None and not recursive and not composite_bodies.folds_exactly(model.robot):
        return lagrange
    n = model.n
    code = spatial_derivatives.coriolis_matrix(model.robot, prefix="_k")
    outputs = [
        (("out", i * n + j), e)
        for i, row in enumerate(code.jacobians["qd"])
        for j, e in enumerate(row)
    ]
    candidate = Kernel(outputs, code.definitions, regroup=False)
    if lagrange is not None:
        current = lagrange.operations
    else:
        current = 2 * n * dynamics["velocity"].operations + 3 * n * n
    if recursive or candidate.operations < current:
        return candidate
    return lagrange


def _articulated_body_kernel(
    model: SymbolicModel, recursive: bool | None, composite: int
) -> Kernel | None:
    """Forward dynamics by the articulated-body algorithm where forced or fewer operations
    than ``composite`` (M, h and a Cholesky solve); None where a pivot is a constant that
    is not positive."""
    try:
        aba = articulated_body.forward_dynamics(model.robot, prefix="_f")
    except articulated_body.SingularChainError:
        return None  # M is singular everywhere: Cholesky reports it at every state
    outputs = [(("qdd", k), e) for k, e in enumerate(aba.qdd)]
    outputs += [(("pivot", k), e) for k, e in enumerate(aba.pivots)]
    candidate = Kernel(outputs, aba.definitions, regroup=False)
    if recursive or candidate.operations < composite:
        return candidate
    return None
