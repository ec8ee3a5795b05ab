"""C source for the numeric kernels of a symbolic model.

Each kernel is straight-line C: the model's expressions (M, C, g, the gripper point, the
Jacobian, the frames, P) with common subexpressions eliminated by ``sympy.cse``. Where the
model names its intermediate results (``simplify="none"``) those names become C locals, so
nothing is expanded. The joints' drives are in every route: the rotors' inertias in M
(Lagrange's diagonal, Newton–Euler's ``I_r q̈``, the articulated-body pivots), the friction
``F(q̇)`` in h, τ and q̈ (never in C or g), and, for a robot with friction, in ``k_friction``
with ``#define ROBOMODEL_FRICTION 1``, from which the integrator carries the work of friction;
a robot without them gets exactly the kernels it got before they existed. The bias
``h = C q̇ + g + F`` and the inverse dynamics come either from the
same Lagrange expressions or from a symbolic recursive Newton–Euler pass
(:mod:`robomodel.symbolic.newton_euler`), whichever is fewer operations: for a general arm with
skew axes Newton–Euler is O(n) against the O(n³) of Christoffel symbols (about 750 against
6 000 operations for the bias of a 7-link one), while a robot whose canonical form folds to
a few terms (mp5) keeps the Lagrange ones.

Forward dynamics ``q̈ = M⁻¹ (τ - h)`` (the integrator's right-hand side and the binding) takes
the same rule: either ``k_mass`` and ``k_bias`` with a Cholesky solve in the template, or
``k_forward``, the articulated-body algorithm of :mod:`robomodel.symbolic.articulated_body`
(O(n): no n² entries of M, no factorization, one division per joint), whichever is fewer
operations, counting ~n³/3 + 2 n² for the solve and, for a general arm, each of its
divisions and square roots as ten (:data:`~robomodel.compiled.kernel_plan.DIVISION_WEIGHT`:
the solve is a chain of them, 93 ns alone for n = 5). For the skew 7-link test arm that is
1 270 against 2 550 operations, and 0.23 against 0.43 µs per state measured in a batch. mp5
(canonical form, plain count) keeps the Cholesky route (112 against 202), although there the
articulated-body kernel measures 71 against 86 ns. A zero or negative pivot ``D_i`` (M not
positive definite) is reported like a failed Cholesky factorization. With the
articulated-body kernel comes ``k_forward_lanes``, the same code on four states at once for
batches (``lanes_t``: four doubles, lane by lane, so results are identical): the scalar
kernel is limited by the number of arithmetic instructions, and lanes divide it. On x86-64
it is compiled for AVX2 alone, and ``forward_batch`` in the template takes it where the CPU
runs AVX2 (``__builtin_cpu_supports``) and the scalar kernel state by state where not: no
build fails on an older CPU, and none runs an instruction its CPU lacks.

The kernels are pasted into the template ``csrc/kernels.c``, which adds the Cholesky solve
where forward dynamics needs it and publishes them as one table (``csrc/kernel_table.h``).
The bindings, batch loops and the DOP853 integrator are the runtime's, a module of their own
compiled once per robomodel version (:func:`runtime_source`).

Examples
--------
>>> from robomodel.description.robot_file import load_robot
>>> from robomodel.symbolic.lagrange import SymbolicModel
>>> code = kernel_source(SymbolicModel(load_robot("mp5")))
>>> "static ROBOMODEL_NOINLINE void k_mass(const double *q, double *out)" in code
True
"""

from __future__ import annotations

import math
import re
from collections.abc import Collection, Mapping, Sequence
from importlib import resources

import sympy as sp
from sympy.printing.c import C99CodePrinter

from robomodel.compiled.integrator import c_enums
from robomodel.compiled.kernel_plan import (
    Kernel,
    KernelPlan,
    operation_count,
    plan_kernels,
    variables,
)
from robomodel.core.precision import TOO_LARGE, PrecisionError, exact_to_double
from robomodel.symbolic.lagrange import SymbolicModel

__all__ = [
    "NOINLINE_MACRO",
    "c_expression",
    "c_names",
    "c_statements",
    "force_source",
    "kernel_source",
    "SPLIT_CHARS",
    "module_parts",
    "module_source",
    "operation_count",
    "plan_functions",
    "plan_source",
    "runtime_source",
    "template",
]


def _double(value: float) -> str:
    """A C double literal; a constant beyond the double range is refused."""
    if not math.isfinite(value):
        raise PrecisionError(
            f"a constant of the model ({value}) is beyond double precision: the robot's "
            f"numbers are too large; {TOO_LARGE}"
        )
    text = repr(value)
    return text if ("." in text or "e" in text) else text + ".0"


def _exact(p: int, q: int = 1) -> str:
    """The exact ``p / q`` as the nearest double's literal (refused beyond the range)."""
    return _double(exact_to_double(p, q))


class _Printer(C99CodePrinter):
    """C99 with named arrays for the joint variables and integer powers as products."""

    def __init__(self, names: dict[sp.Symbol, str]) -> None:
        # order="none": a sum's terms in sympy's own argument order (canonical, by
        # Basic.compare: the same text in every process) rather than sorted for display,
        # which was half of the printing time of a 6-axis arm's kernels (2.5x faster).
        super().__init__({"strict": False, "order": "none"})
        self._names = names

    def _print_Symbol(self, expr: sp.Symbol) -> str:
        return self._names.get(expr) or super()._print_Symbol(expr)

    def _print_Integer(self, expr: sp.Integer) -> str:
        # beyond 2^53 a C integer literal overflows or loses digits: write the double
        value = int(expr)
        return super()._print_Integer(expr) if abs(value) < 2**53 else _exact(value)

    def _print_Float(self, expr: sp.Float) -> str:
        return _double(float(expr))  # shortest digits that read back as this double

    def _print_Rational(self, expr: sp.Rational) -> str:
        # p.0/q.0 with a numerator or denominator beyond 2^53 loses digits, and beyond
        # 1.8e308 is inf in C (a robot of 1e60 numbers folds 10^361 / 10^180 = 1e181):
        # write the quotient, correctly rounded (Python's int / int)
        p, q = int(expr.p), int(expr.q)
        return super()._print_Rational(expr) if max(abs(p), q) < 2**53 else _exact(p, q)

    def _print_Pow(self, expr: sp.Pow) -> str:
        base, exp = expr.args
        if exp.is_Integer and 2 <= abs(int(exp)) <= 8:
            b = self.parenthesize(base, 1000)  # any non-atom gets brackets
            prod = "*".join([b] * abs(int(exp)))
            return f"({prod})" if exp > 0 else f"(1.0/({prod}))"
        return super()._print_Pow(expr)


class _LanesPrinter(_Printer):
    """C for ``lanes_t``, four doubles that the compiler keeps in one AVX2 register (two
    SSE2 or NEON ones on a CPU without it): each operation then does four states at once,
    lane by lane with IEEE results identical to the scalar code. Numbers are printed as
    doubles (a scalar operand is applied to every lane); ``cos``, ``sin`` and ``sign`` go
    lane by lane (``lanes_cos`` ... in ``csrc/lanes.h``), a sine and cosine of one input
    from the kernel's ``lanes_sincos`` locals (``trig``), and a function of the symbols in
    ``uniform`` (the same in every lane: run-time parameters) on its double."""

    def __init__(self, names: dict[sp.Symbol, str], uniform: set[sp.Symbol]) -> None:
        super().__init__(names)
        self.uniform = uniform
        self.trig: dict[sp.Expr, str] = {}

    def _print_Integer(self, expr: sp.Integer) -> str:
        value = int(expr)
        return f"{value}.0" if abs(value) < 2**53 else _exact(value)

    def _print_lanewise(self, expr: sp.Expr) -> str:
        if expr in self.trig:
            return self.trig[expr]
        if expr.free_symbols <= self.uniform:
            return super()._print_Function(expr)
        return f"lanes_{type(expr).__name__}({self._print(expr.args[0])})"

    _print_cos = _print_sin = _print_sign = _print_lanewise

    def _print_Function(self, expr: sp.Expr) -> str:
        if isinstance(expr, sp.Function):  # (powers come here too, and print as usual)
            raise NotImplementedError(f"no lanes version of {type(expr).__name__}()")
        return super()._print_Function(expr)


def c_names(
    model: SymbolicModel, t: sp.Symbol | None = None, parameters: Sequence[sp.Symbol] = ()
) -> dict[sp.Symbol, str]:
    """The C text of every input symbol: ``q[0]``, ``qd[1]``, ``t``, the run-time
    parameters ``param[0]``, ..."""
    return {
        s: (name if index < 0 else f"{name}[{index}]")
        for s, (name, index) in variables(model, t, parameters).items()
    }


def c_expression(expr: sp.Expr, names: dict[sp.Symbol, str] | None = None) -> str:
    """One sympy expression as C99 text (symbols renamed by ``names``)."""
    return _Printer(names or {}).doprint(sp.sympify(expr))


def c_statements(
    kernel: Kernel,
    names: dict[sp.Symbol, str],
    *,
    lanes: bool = False,
    scalars: Collection[sp.Symbol] = (),
    trig: Mapping[sp.Expr, str] | None = None,
) -> list[str]:
    """C statements computing every output of ``kernel`` (``const double t_0 = ...;``, then
    ``out[3] = ...;``); with ``lanes``, on ``lanes_t`` values (four states at once, see
    :class:`_LanesPrinter`). ``scalars`` are inputs that are one number for every state
    (the run-time parameters): in lanes, a local computed from them alone stays a
    ``double``, and an output of them alone is spread over the lanes. ``trig`` names C
    values the caller computed for some sines and cosines (``{sin(q_1): "sq[0]"}``): in
    lanes, those are read, not computed again."""
    local_names = dict(names)
    uniform = set(scalars)  # the symbols whose value is the same in every lane
    printer = _LanesPrinter(local_names, uniform) if lanes else _Printer(local_names)
    lines = []
    if lanes:  # sin and cos of an input in one call per lane (as the scalar code compiles)
        printer.trig.update(trig or {})
        lines += _lanes_trig(kernel, printer, set(names) - uniform)
    for s, value in kernel.assignments:
        local = Kernel.local_name(s)
        same = lanes and value.free_symbols <= uniform
        if same:
            uniform.add(s)
        kind = "lanes_t" if lanes and not same else "double"
        lines.append(f"const {kind} {local} = {printer.doprint(value)};")
        local_names[s] = local
    for (array, index), e in zip(kernel.targets, kernel.outputs, strict=True):
        text = printer.doprint(e)
        if lanes and sp.sympify(e).free_symbols <= uniform:
            # a vector is not made from a scalar; x - 0 is x for every x, -0.0 too
            text = f"({text} - (lanes_t){{0}})"
        lines.append(f"{array}[{index}] = {text};")
    return lines


def _lanes_trig(kernel: Kernel, printer: _LanesPrinter, inputs: set[sp.Symbol]) -> list[str]:
    """The ``lanes_sincos`` locals of a lanes kernel: one per argument of a sine or cosine
    that is an expression of the lane inputs alone (the joint positions), named in
    ``printer.trig``."""
    found: set[sp.Expr] = set()
    for e in [*(v for _, v in kernel.assignments), *kernel.outputs]:
        found |= {f.args[0] for f in sp.sympify(e).atoms(sp.sin, sp.cos)}
    lines = []
    given = {f.args[0] for f in printer.trig}
    ours = (x for x in found if x.free_symbols <= inputs and x not in given)
    for k, x in enumerate(sorted(ours, key=str)):
        lines.append(f"lanes_t sin_{k}, cos_{k};")
        lines.append(f"lanes_sincos({printer.doprint(x)}, &sin_{k}, &cos_{k});")
        printer.trig[sp.sin(x)], printer.trig[sp.cos(x)] = f"sin_{k}", f"cos_{k}"
    return lines


def _function(
    signature: str, lines: Sequence[str], epilogue: Sequence[str] = (), returns: str = "void"
) -> str:
    lines = [*lines, *epilogue]
    # A parameter the formulas never read (q of g where gravity is off) would fail -Wextra.
    text = "\n".join(lines)
    unused = [
        p for p in re.findall(r"(\w+)(?=[,)])", signature) if not re.search(rf"\b{p}\b", text)
    ]
    lines = [*(f"(void){p};" for p in unused), *lines]
    body = "\n".join(f"    {line}" for line in lines)
    # noinline: inlined into one huge caller, these compile to code twice as slow.
    return f"static ROBOMODEL_NOINLINE {returns} {signature}\n{{\n{body}\n}}\n"


# Where a compiler has no noinline attribute (MSVC), the kernels are plain functions.
NOINLINE_MACRO = """#if defined(__GNUC__) || defined(__clang__)
#define ROBOMODEL_NOINLINE __attribute__((noinline))
#else
#define ROBOMODEL_NOINLINE
#endif"""


def _forward_functions(
    kernel: Kernel | None, names: dict[sp.Symbol, str], *, lanes: bool = True
) -> list[str]:
    """``k_forward`` (q̈ by the articulated-body algorithm; 1 where a pivot is not positive),
    with ``lanes`` ``k_forward_lanes`` (the same for four states at once, for batches, compiled
    for AVX2 on x86-64: bit k set where lane k fails) and the macro that makes the
    template use them; or nothing, where forward dynamics stays with M, h and a Cholesky
    solve."""
    if kernel is None:
        return []
    lines = ["double pivot[NDOF];", *c_statements(kernel, names)]
    epilogue = [
        "/* The pivots are those of M = Lᵀ D L: all positive exactly when M is positive",
        "   definite, the condition the Cholesky route reports. */",
        "for (int i = 0; i < NDOF; i++)",
        "    if (!(pivot[i] > 0.0))",
        "        return 1;",
        "return 0;",
    ]
    signature = "k_forward(const double *q, const double *qd, const double *tau, double *qdd)"
    parts = ["#define ROBOMODEL_ABA 1", _function(signature, lines, epilogue, returns="int")]
    if not lanes:
        return parts
    # The kernel is bound by the number of arithmetic instructions, not by their latency:
    # four states per instruction make a batch faster, with identical results.
    lane_lines = ["lanes_t pivot[NDOF];", *c_statements(kernel, names, lanes=True)]
    lane_epilogue = [
        "int bad = 0;",
        "for (int i = 0; i < NDOF; i++)",
        "    for (int k = 0; k < LANES; k++)",
        "        if (!(pivot[i][k] > 0.0))",
        "            bad |= 1 << k;",
        "return bad;",
    ]
    arguments = "(const lanes_t *q, const lanes_t *qd, const lanes_t *tau, lanes_t *qdd)"
    lanes_kernel = _function(f"k_forward_lanes{arguments}", lane_lines, lane_epilogue, "int")
    parts.append(lanes_kernel.replace(_STATIC + "int", _STATIC + "ROBOMODEL_LANES_TARGET int"))
    return parts


# M(q) of a general arm, column by column from Newton–Euler without velocities and gravity
# (k_mass_columns: τ = M q̈): n passes of O(n), each entry taken once from the lower triangle
# and mirrored, so M is exactly symmetric.
_MASS_FROM_COLUMNS = [
    "double e[NDOF], col[NDOF];",
    "for (int i = 0; i < NDOF; i++)",
    "    e[i] = 0.0;",
    "for (int j = 0; j < NDOF; j++) {",
    "    e[j] = 1.0;",
    "    k_mass_columns(q, e, col);",
    "    e[j] = 0.0;",
    "    for (int i = j; i < NDOF; i++) {",
    "        out[i * NDOF + j] = col[i];",
    "        out[j * NDOF + i] = col[i];  /* two statements: the same entry where i == j */",
    "    }",
    "}",
]

# C(q, q̇) of a general arm, from its velocity terms alone. k_velocity(q, v) = Γ(v, v), the
# bias without gravity (Newton–Euler with g = 0 and q̈ = 0), with Γ the Christoffel symbols
# of the first kind: a symmetric bilinear form in v. The Christoffel C is C e_j = Γ(e_j, q̇),
# and a central difference of a quadratic is exact: Γ(q̇ + s e_j) − Γ(q̇ − s e_j) = 4 s Γ(e_j, q̇).
# With s = max |q̇_i| every term is of the size of the result, so the error is a few ulps
# relative at any speed; at q̇ = 0 both terms are bitwise equal and C is exactly 0. 2n
# Newton–Euler passes, O(n²), in place of the O(n³) entries of the Christoffel symbols.
_CORIOLIS_FROM_VELOCITY_TERMS = [
    "double v[NDOF], cp[NDOF], cm[NDOF], s = 0.0;",
    "for (int i = 0; i < NDOF; i++) {",
    "    v[i] = qd[i];",
    "    if (fabs(qd[i]) > s) s = fabs(qd[i]);",
    "}",
    "if (s == 0.0) s = 1.0;",
    "for (int j = 0; j < NDOF; j++) {",
    "    v[j] = qd[j] + s;",
    "    k_velocity(q, v, cp);",
    "    v[j] = qd[j] - s;",
    "    k_velocity(q, v, cm);",
    "    v[j] = qd[j];",
    "    for (int k = 0; k < NDOF; k++)",
    "        out[k * NDOF + j] = (cp[k] - cm[k]) / (4.0 * s);",
    "}",
]

# The bias of a general arm: its velocity terms plus gravity, the kernels C and g use too.
_BIAS_FROM_PARTS = [
    "double g[NDOF];",
    "k_velocity(q, qd, out);",
    "k_gravity(q, g);",
    "for (int k = 0; k < NDOF; k++)",
    "    out[k] += g[k];",
]

# ... and its friction, where the joints have some: k_velocity stays a quadratic form in q̇
# (C is polarized from it), so F(q̇) comes from its own kernel.
_BIAS_FROM_PARTS_WITH_FRICTION = [
    "double g[NDOF], f[NDOF];",
    "k_velocity(q, qd, out);",
    "k_gravity(q, g);",
    "k_friction(qd, f);",
    "for (int k = 0; k < NDOF; k++)",
    "    out[k] += g[k] + f[k];",
]

# τ = M q̈ + h where no Newton–Euler pass is shorter.
_INVERSE_FROM_PARTS = [
    "double M[NDOF * NDOF];",
    "k_mass(q, M);",
    "k_bias(q, qd, out);",
    "for (int i = 0; i < NDOF; i++)",
    "    for (int j = 0; j < NDOF; j++)",
    "        out[i] += M[i * NDOF + j] * qdd[j];",
]


def plan_source(plan: KernelPlan, names: dict[sp.Symbol, str], *, lanes: bool = True) -> str:
    """The C functions of a kernel plan (see :func:`kernel_source`); ``lanes=False`` leaves
    out ``k_forward_lanes`` and its GNU vector type, for portable C99."""
    return "\n".join(plan_functions(plan, names, lanes=lanes))


def plan_functions(
    plan: KernelPlan, names: dict[sp.Symbol, str], *, lanes: bool = True
) -> list[str]:
    """:func:`plan_source`'s parts: each C function, and the ``#define`` lines that say
    which the plan has (``ROBOMODEL_FRICTION``, ``ROBOMODEL_ABA``), in the order they are
    defined (a kernel after those it calls)."""
    n = plan.n

    def kernel(signature: str, k: Kernel) -> str:
        return _function(signature, c_statements(k, names))

    if plan.mass is not None:
        mirror = [
            f"out[{k * n + j}] = out[{j * n + k}];" for j in range(n) for k in range(j + 1, n)
        ]
        mass_body = [*c_statements(plan.mass, names), *mirror]
    else:
        mass_body = _MASS_FROM_COLUMNS
    bias_signature = "k_bias(const double *q, const double *qd, double *out)"
    if plan.bias is None:
        parts_body = _BIAS_FROM_PARTS_WITH_FRICTION if plan.friction else _BIAS_FROM_PARTS
        bias_function = _function(bias_signature, parts_body)
    else:
        bias_function = kernel(bias_signature, plan.bias)
    coriolis_signature = "k_coriolis(const double *q, const double *qd, double *out)"
    if plan.coriolis is not None:
        coriolis = kernel(coriolis_signature, plan.coriolis)
    else:
        coriolis = _function(coriolis_signature, _CORIOLIS_FROM_VELOCITY_TERMS)
    inverse_signature = (
        "k_inverse(const double *q, const double *qd, const double *qdd, double *out)"
    )
    if plan.inverse is None:
        inverse = _function(inverse_signature, _INVERSE_FROM_PARTS)
    else:
        inverse = kernel(inverse_signature, plan.inverse)
    parts = []
    if plan.friction is not None:
        # ROBOMODEL_FRICTION: the integrator carries the work of friction as a state too.
        parts.append("#define ROBOMODEL_FRICTION 1")
        parts.append(kernel("k_friction(const double *qd, double *out)", plan.friction))
    if plan.mass_columns is not None:
        signature = "k_mass_columns(const double *q, const double *qdd, double *out)"
        parts.append(kernel(signature, plan.mass_columns))
    if plan.velocity is not None:
        signature = "k_velocity(const double *q, const double *qd, double *out)"
        parts.append(kernel(signature, plan.velocity))
    parts += [
        _function("k_mass(const double *q, double *out)", mass_body),
        kernel("k_gravity(const double *q, double *out)", plan.gravity),
        bias_function,
        coriolis,
        inverse,
        *_forward_functions(plan.forward, names, lanes=lanes),
        kernel("k_tool(const double *q, double *out)", plan.tool),
        kernel("k_jacobian(const double *q, double *out)", plan.jacobian),
        kernel(
            "k_jacobian_dot_qd(const double *q, const double *qd, double *out)",
            plan.jacobian_dot_qd,
        ),
        kernel("k_frames(const double *q, double *out)", plan.frames),
        kernel("k_potential(const double *q, double *out)", plan.potential),
    ]
    if plan.tool_frame is not None:
        parts.append(kernel("k_tool_frame(const double *q, double *out)", plan.tool_frame))
    return parts


def kernel_source(
    model: SymbolicModel,
    *,
    recursive: bool | None = None,
    parameters: Sequence[sp.Symbol] = (),
) -> str:
    """The C kernels ``k_mass``, ``k_coriolis``, ``k_gravity``, ``k_bias``, ``k_inverse``,
    ``k_tool``, ``k_jacobian``, ``k_jacobian_dot_qd`` (``J̇ q̇``, 6), ``k_frames`` and
    ``k_potential`` of a numeric model,
    ``k_forward`` and ``k_forward_lanes`` where forward dynamics goes by the articulated-body
    algorithm (with ``#define ROBOMODEL_ABA 1`` for the template), and ``k_friction``
    (``F(q̇)``, with ``#define ROBOMODEL_FRICTION 1``) where a joint has friction.

    Each kernel is the formulation :func:`~robomodel.compiled.kernel_plan.plan_kernels`
    chooses (fewest operations). Where it is assembled from others, the loops are here: M
    column by column (see ``_MASS_FROM_COLUMNS``), h from its parts (``_BIAS_FROM_PARTS``),
    C(q, q̇) polarized from the velocity terms (``_CORIOLIS_FROM_VELOCITY_TERMS``) and
    τ = M q̈ + h.

    Parameters
    ----------
    model
        A symbolic model with every parameter numeric.
    recursive, parameters
        As in :func:`~robomodel.compiled.kernel_plan.plan_kernels`: the run-time parameters
        are read from the module's ``param`` array.

    Returns
    -------
    str
        C99 function definitions. Arrays are row-major: ``M[i*n + j]``, ``J[r*n + j]``,
        ``frames[(i*4 + r)*4 + c]``; vectors such as ``q``, ``qd``, ``qdd``, ``tau``,
        ``out`` of h and τ have n entries (SI units: rad | m, N·m | N).
    """
    plan = plan_kernels(model, recursive=recursive, parameters=parameters)
    return plan_source(plan, c_names(model, parameters=parameters))


def template(name: str) -> str:
    """The text of the C template ``csrc/<name>``."""
    return resources.files("robomodel.compiled").joinpath("csrc", name).read_text(encoding="utf-8")


# A robot's kernels longer than this (characters of C) are compiled in two parts at once and
# linked (kernel_cache.build_module's ``parts``): a 7-axis arm's 140 KiB take 0.65 s instead
# of 1.24 s on two cores. Below it a second compiler process and the link cost more than
# they save (mp5's kernels are 6 KiB).
SPLIT_CHARS = 40_000
_STATIC = "static ROBOMODEL_NOINLINE "


def module_source(
    model: SymbolicModel,
    module: str,
    *,
    recursive: bool | None = None,
    parameters: Sequence[sp.Symbol] = (),
) -> str:
    """The complete C source of the extension module ``module`` of ``model``: its kernels
    (``recursive`` and the run-time ``parameters`` as in :func:`kernel_source`) and their
    table (``csrc/kernel_table.h``), published as the capsule ``kernels``. The bindings and
    the integrator are the runtime's (:func:`runtime_source`), compiled once for every
    robot; :func:`robomodel.compiled.runtime.bind` joins the two.

    Kernels longer than :data:`SPLIT_CHARS` are laid out as two parts of about equal size
    (``ROBOMODEL_PART`` 1 and 2, see :func:`module_parts`), with external, hidden linkage so
    that each part calls the other's; a compile without ``ROBOMODEL_PART`` builds the whole.
    """
    plan = plan_kernels(model, recursive=recursive, parameters=parameters)
    functions = plan_functions(plan, c_names(model, parameters=parameters))
    defines = [f for f in functions if f.startswith("#define")]
    kernels = [f for f in functions if not f.startswith("#define")]
    split = sum(map(len, kernels)) > SPLIT_CHARS
    prototypes = []
    if split:
        # kernels of two compiles call each other: hidden (no PLT), not static
        kernels = ["ROBOMODEL_KERNEL " + f.removeprefix(_STATIC) for f in kernels]
        prototypes = [f.split("\n", 1)[0] + ";" for f in kernels]
    first, second = _halves(kernels) if split else (kernels, [])
    return (
        template("kernels.c")
        .replace("@KERNEL_TABLE@", template("kernel_table.h"))
        .replace("@LANES@", template("lanes.h"))
        .replace("@PARTS@", "2" if split else "1")
        .replace("@NDOF@", str(model.n))
        .replace("@NPARAM@", str(len(parameters)))
        .replace("@KERNEL_DEFINES@", "\n".join(defines))
        .replace("@PROTOTYPES@", "\n".join(prototypes))
        .replace("@KERNELS_1@", "\n".join(first))
        .replace("@KERNELS_2@", "\n".join(second))
        .replace("@CHOLESKY@", template("cholesky_solve.c"))
        .replace("@MODULE@", module)
    )


def _halves(functions: list[str]) -> tuple[list[str], list[str]]:
    """``functions`` in two lists of about equal length in characters, each in the order
    given. Functions that call each other stay in one list (the compiler then sees callee
    and caller together, as in one compile: h and M of a 7-axis arm measured 6-7 % slower
    in batches with their parts split); whole groups go, the largest first, to the shorter
    list."""
    names = [re.search(r"\b(k_\w+)\(", f.split("\n", 1)[0]).group(1) for f in functions]
    group = list(range(len(functions)))  # union-find over "calls"

    def root(k: int) -> int:
        while group[k] != k:
            k = group[k]
        return k

    for k, f in enumerate(functions):
        body = f.split("\n", 1)[1]
        for other, name in enumerate(names):
            if other != k and re.search(rf"\b{name}\(", body):
                group[root(k)] = root(other)
    members: dict[int, list[int]] = {}
    for k in range(len(functions)):
        members.setdefault(root(k), []).append(k)
    sizes, part = [0, 0], {}
    for ks in sorted(members.values(), key=lambda ks: -sum(len(functions[k]) for k in ks)):
        p = 0 if sizes[0] <= sizes[1] else 1
        for k in ks:
            part[k] = p
            sizes[p] += len(functions[k])
    return tuple([f for k, f in enumerate(functions) if part[k] == p] for p in (0, 1))


def module_parts(source: str) -> int:
    """How many compiles a module's source is made for (:func:`module_source`): 1 or 2.

    >>> module_parts("#define ROBOMODEL_PARTS 2")
    2
    """
    found = re.search(r"^#define ROBOMODEL_PARTS (\d+)$", source, flags=re.MULTILINE)
    return int(found.group(1)) if found else 1


def runtime_source(module: str) -> str:
    """The complete C source of the runtime extension ``module``: what every robot's
    kernels share (the bindings of one state or a batch, the DOP853 / RK4 integrator, many
    runs in one call), from ``csrc/runtime*.c``, the table's header, the one Cholesky
    solve, the DOP853 coefficients (``csrc/dop853_coefficients.h``) and the integrator's
    statuses and force kinds (the enums of :mod:`robomodel.compiled.integrator`).

    >>> "PyInit__robomodel_runtime_probe" in runtime_source("_robomodel_runtime_probe")
    True
    """
    return (
        template("runtime.c")
        .replace("@BINDINGS@", template("runtime_bindings.c"))
        .replace("@INTEGRATOR@", template("runtime_integrator.c"))
        .replace("@BATCH@", template("runtime_batch.c"))
        .replace("@REACHABILITY@", template("runtime_reachability.c"))
        .replace("@KERNEL_TABLE@", template("kernel_table.h"))
        .replace("@CHOLESKY@", template("cholesky_solve.c"))
        .replace("@COEFFICIENTS@", template("dop853_coefficients.h"))
        .replace("@INTEGRATOR_ENUMS@", c_enums())
        .replace("@MODULE@", module)
    )


def force_source(
    exprs: Sequence[sp.Expr],
    model: SymbolicModel,
    t: sp.Symbol,
    module: str,
) -> str:
    """C source of a small module exposing ``Q(t, q, q̇)`` as a capsule for the integrator."""
    names = c_names(model, t)
    lines = c_statements(Kernel([(("Q", k), e) for k, e in enumerate(exprs)]), names)
    body = "\n".join(f"    {line}" for line in lines)
    return template("force.c").replace("@FORCE@", body).replace("@MODULE@", module)
