"""Standalone Python of a robot's model: one module ``NAME.py`` that needs only numpy.

The module prints the same kernel plan as robomodel's own extension module and the C export
(:mod:`robomodel.compiled.kernel_plan`): each straight-line kernel becomes a private
function of plain numpy arithmetic, and the kernels that C assembles by loops (M column by
column, C(q, q̇) polarized from the velocity terms, h from its parts, τ = M q̈ + h, the
Cholesky solve) are the same loops over joints here, with the same formulas, so the numbers
agree with the compiled model to rounding. One public function per entry of
:data:`robomodel.export.interface.FUNCTIONS` takes one state (vectors of shape ``(n,)``) or
a batch of N states (``(N, n)``): a kernel reads ``q[i]``, a number or a row of N values, so
the same code runs both ways, elementwise. A wrong shape raises ``ValueError``; forward
dynamics gives NaN for a state whose M(q) is not positive definite. Where the model carries its
derivatives (:data:`~robomodel.export.interface.DERIVATIVES`, the default),
``inverse_dynamics_derivatives`` and ``forward_dynamics_derivatives`` return their n × n
matrices the same way.

Examples
--------
>>> import numpy as np
>>> from robomodel.description.robot_file import load_robot
>>> from robomodel.export.interface import export_model
>>> files = python_files(export_model(load_robot("mp5")))
>>> sorted(files)
['mp5.py']
>>> "def forward_dynamics(q, qd, tau):" in files["mp5.py"]
True
>>> namespace = {}
>>> exec(files["mp5.py"], namespace)
>>> namespace["mass_matrix"](np.zeros(5)).shape, namespace["gravity"](np.zeros((3, 5))).shape
((5, 5), (3, 5))
"""

from __future__ import annotations

import builtins
import keyword
import math
import textwrap

import sympy as sp
from sympy.printing.numpy import NumPyPrinter
from sympy.printing.precedence import PRECEDENCE

from robomodel.compiled.kernel_plan import Kernel, Target
from robomodel.core.precision import exact_to_double
from robomodel.export import ExportError
from robomodel.export.interface import DERIVATIVES, FUNCTIONS, ExportModel, Function

__all__ = ["dynamics_functions", "python_files", "python_source"]


def _float(value: float) -> str:
    """A Python float literal; a constant beyond the double range is refused."""
    if not math.isfinite(value):
        raise ExportError(f"a constant of the model ({value}) is beyond double precision")
    return repr(value)


class _Printer(NumPyPrinter):
    """numpy text with named inputs and locals; every number a float (a Python int of more
    than 64 bits would make numpy refuse or build object arrays), integer powers as products
    like the C printer."""

    def __init__(self, names: dict[sp.Symbol, str]) -> None:
        super().__init__({"fully_qualified_modules": True})
        self._names = names

    def _print_Symbol(self, expr: sp.Symbol) -> str:
        if expr not in self._names:
            raise ValueError(f"the kernel reads {expr}, which is none of its arguments")
        return self._names[expr]

    def _print_Integer(self, expr: sp.Integer) -> str:
        return _float(exact_to_double(int(expr)))  # float(10**400) would raise

    def _print_Rational(self, expr: sp.Rational) -> str:
        # p / q rounds correctly, as the C code's division 1.0/2.0 (or its folded double)
        return _float(exact_to_double(int(expr.p), int(expr.q)))

    def _print_Float(self, expr: sp.Float) -> str:
        return _float(float(expr))  # shortest digits that read back as this double

    # sympy's singletons have printers of their own (PythonCodePrinter's Half is 1/2)
    _print_Zero = _print_Integer
    _print_Half = _print_Rational

    def _print_Pow(self, expr: sp.Pow, rational: bool = False) -> str:
        base, exp = expr.args
        if exp.is_Integer and 1 <= abs(int(exp)) <= 8:
            k = abs(int(exp))
            prod = "*".join([self.parenthesize(base, PRECEDENCE["Pow"])] * k)
            if k > 1:
                prod = f"({prod})"
            return prod if exp > 0 else f"(1.0/{prod})"
        if exp == sp.S.Half:
            return f"numpy.sqrt({self._print(base)})"
        if exp == -sp.S.Half:
            return f"(1.0/numpy.sqrt({self._print(base)}))"
        return f"numpy.power({self._print(base)}, {self._print(exp)})"


def _unique(name: str, taken: set[str]) -> str:
    """``name`` as a Python identifier that shadows nothing the kernel uses."""
    if not name.isidentifier():
        name = f"v_{name}"
    while name in taken:
        name += "_"
    taken.add(name)
    return name


# Names a kernel's locals must not take: the module's own, numpy, and Python's.
_TAKEN = {"numpy", "DOF", "JOINTS", *keyword.kwlist, *dir(builtins)}


def _kernel_function(
    name: str,
    arguments: tuple[str, ...],
    kernel: Kernel,
    variables: dict[sp.Symbol, Target],
    epilogue: tuple[str, ...] = (),
    doc: str = "",
    zeros: dict[str, int] | None = None,
) -> str:
    """A kernel as ``def name(arguments):``: its outputs in fresh arrays (one per target
    array, rows of the batch or numbers), its locals in evaluation order, then ``epilogue``;
    returns the arrays in order of their first target. ``zeros``: arrays of those sizes,
    zeroed first, for a kernel that leaves its structural zeros out."""
    names = {s: f"{a}[{i}]" for s, (a, i) in variables.items() if a in arguments}
    sizes: dict[str, int] = dict(zeros or {})
    for array, index in kernel.targets:
        sizes[array] = max(sizes.get(array, 0), index + 1)
    taken = {*_TAKEN, *arguments, *sizes}
    printer = _Printer(names)
    lines = [f'"""{doc}"""'] if doc else []
    # the outputs are numbers for one state and rows of N for a batch: q[0] says which
    fill = "zeros" if zeros else "empty"
    lines += [
        f"{a} = numpy.{fill}(({size},) + {arguments[0]}.shape[1:])" for a, size in sizes.items()
    ]
    for s, value in kernel.assignments:
        text = printer.doprint(value)
        local = _unique(Kernel.local_name(s), taken)
        names[s] = local
        lines.append(f"{local} = {text}")
    for (array, index), e in zip(kernel.targets, kernel.outputs, strict=True):
        # a constant fills the whole row of a batch (numpy broadcasts the assignment)
        lines.append(f"{array}[{index}] = {printer.doprint(e)}")
    extra = printer.module_imports.keys() - {"numpy"}
    if extra:
        raise NotImplementedError(f"the kernel {name} needs {', '.join(sorted(extra))}")
    lines += [*epilogue, f"return {', '.join(sizes)}"]
    body = textwrap.indent("\n".join(lines), "    ")
    return f"def {name}({', '.join(arguments)}):\n{body}\n"


def _assembled(name: str, arguments: str, doc: str, body: str) -> str:
    """A kernel assembled from others by the loops of ``body``."""
    return f'def {name}({arguments}):\n    """{doc}"""\n' + textwrap.indent(body, "    ")


# The loops below are those of robomodel.compiled.codegen's C (_MASS_FROM_COLUMNS etc.) and
# csrc/cholesky_solve.c, on numbers or rows of a batch: the same operations in the same order.
_MASS_FROM_COLUMNS = """\
out = numpy.empty((DOF * DOF,) + q.shape[1:])
e = numpy.zeros((DOF,) + q.shape[1:])
for j in range(DOF):
    e[j] = 1.0
    column = _k_mass_columns(q, e)
    e[j] = 0.0
    # each entry once, from the lower triangle, mirrored: M is exactly symmetric
    for i in range(j, DOF):
        out[i * DOF + j] = out[j * DOF + i] = column[i]
return out
"""

_CORIOLIS_FROM_VELOCITY_TERMS = """\
# _k_velocity(q, v) is a symmetric quadratic form G(v, v); C e_j = G(e_j, qd) is exactly
# (G(qd + s e_j) - G(qd - s e_j)) / (4 s), with s = max |qd| so every term is of the size
# of the result (at qd = 0 both are equal and C is exactly 0).
s = numpy.max(numpy.abs(qd), axis=0)
s = numpy.where(s == 0.0, 1.0, s)
out = numpy.empty((DOF * DOF,) + q.shape[1:])
v = qd.copy()
for j in range(DOF):
    v[j] = qd[j] + s
    plus = _k_velocity(q, v)
    v[j] = qd[j] - s
    minus = _k_velocity(q, v)
    v[j] = qd[j]
    out[j::DOF] = (plus - minus) / (4.0 * s)
return out
"""

_BIAS_FROM_PARTS = """\
out = _k_velocity(q, qd)
out += _k_gravity(q)
return out
"""

_BIAS_FROM_PARTS_WITH_FRICTION = """\
out = _k_velocity(q, qd)
out += _k_gravity(q) + _k_friction(qd)
return out
"""

_INVERSE_FROM_PARTS = """\
M = _k_mass(q)
out = _k_bias(q, qd)
for j in range(DOF):
    out += M[j::DOF] * qdd[j]
return out
"""

_BODIES = {
    "mass": _MASS_FROM_COLUMNS,
    "bias": _BIAS_FROM_PARTS,
    "bias_with_friction": _BIAS_FROM_PARTS_WITH_FRICTION,
    "coriolis": _CORIOLIS_FROM_VELOCITY_TERMS,
    "inverse": _INVERSE_FROM_PARTS,
}
"""The functions this language assembles from the others, by :func:`dynamics_functions`."""


def dynamics_functions(plan, kernel, assembled, bodies: dict[str, str]) -> list[str]:
    """The dynamics' functions of a Python-like module, in the plan's order: each a kernel
    of the plan where it has one, else assembled from the others by a language's ``bodies``
    (``mass``, ``bias``, ``bias_with_friction``, ``coriolis``, ``inverse``). The numpy and the
    CasADi writers print the same plan this way, each with its own ``kernel``/``assembled``.
    """
    n, parts = plan.n, []
    if plan.mass_columns is not None:
        doc = "M(q) qdd (Newton-Euler without velocities and gravity)."
        parts.append(kernel("_k_mass_columns", ("q", "qdd"), plan.mass_columns, doc))
    if plan.velocity is not None:
        doc = "The velocity terms C(q, qd) qd alone, a quadratic form in qd."
        parts.append(kernel("_k_velocity", ("q", "qd"), plan.velocity, doc))
    doc = "M(q), row-major."
    if plan.mass is not None:
        mirror = [f"out[{k * n + j}] = out[{j * n + k}]" for j in range(n) for k in range(j + 1, n)]
        parts.append(kernel("_k_mass", ("q",), plan.mass, doc, *mirror))
    else:
        parts.append(assembled("_k_mass", "q", doc, bodies["mass"]))
    parts.append(kernel("_k_gravity", ("q",), plan.gravity, "g(q)."))
    doc = "h(q, qd) = C qd + g + F."
    if plan.bias is not None:
        parts.append(kernel("_k_bias", ("q", "qd"), plan.bias, doc))
    else:
        body = bodies["bias_with_friction" if plan.friction else "bias"]
        parts.append(assembled("_k_bias", "q, qd", doc, body))
    doc = "C(q, qd), row-major."
    if plan.coriolis is not None:
        parts.append(kernel("_k_coriolis", ("q", "qd"), plan.coriolis, doc))
    else:
        parts.append(assembled("_k_coriolis", "q, qd", doc, bodies["coriolis"]))
    doc = "tau = M qdd + h."
    if plan.inverse is not None:
        parts.append(kernel("_k_inverse", ("q", "qd", "qdd"), plan.inverse, doc))
    else:
        parts.append(assembled("_k_inverse", "q, qd, qdd", doc, bodies["inverse"]))
    return parts


_CHOLESKY_SOLVE = """\
L = M.copy()
x = b.copy()
ok = numpy.ones(b.shape[1:], dtype=bool)
for j in range(DOF):
    d = L[j * DOF + j]
    for k in range(j):
        d = d - L[j * DOF + k] * L[j * DOF + k]
    ok &= d > 0.0
    # a state that failed goes on with d = 1 (no warning) and gets NaN at the end
    d = numpy.sqrt(numpy.where(ok, d, 1.0))
    L[j * DOF + j] = d
    for i in range(j + 1, DOF):
        s = L[i * DOF + j]
        for k in range(j):
            s = s - L[i * DOF + k] * L[j * DOF + k]
        L[i * DOF + j] = s / d
for i in range(DOF):
    s = x[i]
    for k in range(i):
        s = s - L[i * DOF + k] * x[k]
    x[i] = s / L[i * DOF + i]
for i in reversed(range(DOF)):
    s = x[i]
    for k in range(i + 1, DOF):
        s = s - L[k * DOF + i] * x[k]
    x[i] = s / L[i * DOF + i]
return numpy.where(ok, x, numpy.nan)
"""

_HELPERS = '''\
def _inputs(names, *values):
    """The arguments as float arrays of shape (DOF,), or (DOF, N) for a batch of N states
    (transposed: q[i] is joint i of every state); ValueError for any other shape."""
    arrays = []
    first = None
    for name, value in zip(names, values, strict=True):
        a = numpy.asarray(value, dtype=float)
        if a.ndim not in (1, 2) or a.shape[-1] != DOF:
            raise ValueError(f"{name}: expected shape ({DOF},) or (N, {DOF}), got {a.shape}")
        if first is None:
            first = a.shape
        elif a.shape != first:
            raise ValueError(f"{name}: expected shape {first}, like {names[0]}, got {a.shape}")
        arrays.append(a if a.ndim == 1 else numpy.ascontiguousarray(a.T))
    return arrays


def _result(out, shape):
    """A kernel's output (entries first, then the batch) as shape, or (N, *shape)."""
    if out.ndim == 1:
        return out.reshape(shape)
    return out.T.reshape((out.shape[1], *shape))
'''


def _kernels(model: ExportModel) -> list[str]:
    """The private functions ``_k_*`` of the plan, in the order they are defined."""
    plan, variables, n = model.plan, model.variables, model.n

    def kernel(name: str, arguments: tuple[str, ...], k: Kernel, doc: str, *epilogue) -> str:
        return _kernel_function(name, arguments, k, variables, tuple(epilogue), doc)

    parts = []
    if plan.friction is not None:
        parts.append(kernel("_k_friction", ("qd",), plan.friction, "F(qd)."))
    parts += dynamics_functions(plan, kernel, _assembled, _BODIES)
    if plan.forward is not None:
        doc = "qdd by the articulated-body algorithm, and pivots all > 0 iff M is definite."
        parts.append(kernel("_k_forward", ("q", "qd", "tau"), plan.forward, doc))
    if plan.forward is None or model.derivatives is not None:
        doc = "x with M x = b, M = L L^T (row-major); NaN where M is not positive definite."
        parts.append(_assembled("_cholesky_solve", "M, b", doc, _CHOLESKY_SOLVE))
    if model.derivatives is not None:
        doc = "dtau/dq and dtau/dqd, row-major (forward mode through Newton-Euler)."
        arguments = ("q", "qd", "qdd")
        parts.append(
            _kernel_function(
                "_k_id_derivatives",
                arguments,
                model.derivatives,
                variables,
                doc=doc,
                zeros={"dq": n * n, "dqd": n * n},
            )
        )
    if plan.tool_frame is None:
        raise ValueError("the plan has no tool frame: build the model with export_model()")
    parts += [
        kernel("_k_tool", ("q",), plan.tool, "The tool point."),
        kernel("_k_jacobian", ("q",), plan.jacobian, "J(q), row-major."),
        kernel("_k_jacobian_dot_qd", ("q", "qd"), plan.jacobian_dot_qd, "Jdot(q, qd) qd."),
        kernel("_k_frames", ("q",), plan.frames, "A_01 ... A_0n, row-major."),
        kernel("_k_potential", ("q",), plan.potential, "P(q)."),
        kernel("_k_tool_frame", ("q",), plan.tool_frame, "The tool frame, row-major."),
    ]
    return parts


def _shape(f: Function, n: int) -> tuple[int, ...]:
    if f.name == "potential_energy":
        return ()
    return tuple(n if d == "n" else int(d) for d in f.shape)


def _shape_text(f: Function, n: int) -> str:
    shape = _shape(f, n)
    if not shape:
        return "float, (N,) for a batch"
    return f"{shape}, (N, {', '.join(map(str, shape))}) for a batch"


_NOT_POSITIVE = (
    "NaN for a state whose M(q) is not positive definite (a massless link at the tip of a "
    "chain, or a point mass on an axis it turns about)."
)


def _public(model: ExportModel, f: Function) -> str:
    """One exported function: its arguments checked, its kernel called, its shape made."""
    n, plan = model.n, model.plan
    args = ", ".join(f.inputs)
    shape = _shape(f, n)
    names = ", ".join(f'"{a}"' for a in f.inputs)
    unpack = f"({args},)" if len(f.inputs) == 1 else args
    lines = [f"{unpack} = _inputs(({names}{',' if len(f.inputs) == 1 else ''}), {args})"]
    kernel = {
        "mass_matrix": "_k_mass(q)",
        "coriolis": "_k_coriolis(q, qd)",
        "gravity": "_k_gravity(q)",
        "friction": "_k_friction(qd)" if plan.friction is not None else "numpy.zeros_like(qd)",
        "bias": "_k_bias(q, qd)",
        "inverse_dynamics": "_k_inverse(q, qd, qdd)",
        "tool_frame": "_k_tool_frame(q)",
        "tool_point": "_k_tool(q)",
        "jacobian": "_k_jacobian(q)",
        "jacobian_dot_qd": "_k_jacobian_dot_qd(q, qd)",
        "link_frames": "_k_frames(q)",
    }
    if f.name == "potential_energy":
        lines += ["out = _k_potential(q)", "return float(out[0]) if out.ndim == 1 else out[0]"]
    elif f.name == "forward_dynamics":
        # a zero pivot divides by zero: the state gets NaN, as documented, without warnings
        lines.append('with numpy.errstate(divide="ignore", invalid="ignore", over="ignore"):')
        if plan.forward is not None:
            lines += [
                "    qdd, pivot = _k_forward(q, qd, tau)",
                "    qdd = numpy.where(numpy.all(pivot > 0.0, axis=0), qdd, numpy.nan)",
            ]
        else:
            lines.append("    qdd = _cholesky_solve(_k_mass(q), tau - _k_bias(q, qd))")
        lines.append(f"return _result(qdd, {shape})")
    else:
        lines.append(f"return _result({kernel[f.name]}, {shape})")
    inputs = "\n".join(f"{a} : array of shape ({n},), or (N, {n}) for N states" for a in f.inputs)
    doc = [
        *textwrap.wrap(f"{f.summary}.", 84),
        "",
        "Parameters",
        "----------",
        inputs,
        "",
        "Returns",
        "-------",
        f"{f.output} : {_shape_text(f, n)}",
    ]
    if f.name == "forward_dynamics":
        doc += textwrap.wrap(_NOT_POSITIVE, 84, initial_indent="    ", subsequent_indent="    ")
    doc += ["", "Raises", "------", "ValueError", "    If an argument has another shape."]
    docstring = '"""' + "\n".join(doc) + '\n"""'
    body = textwrap.indent("\n".join([docstring, *lines]), "    ")
    return f"def {f.name}({args}):\n{body}\n"


_INVERSE_DERIVATIVES = """\
q, qd, qdd = _inputs(("q", "qd", "qdd"), q, qd, qdd)
dq, dqd = _k_id_derivatives(q, qd, qdd)
return _result(dq, (DOF, DOF)), _result(dqd, (DOF, DOF))
"""

# qdd = M^-1 (tau - h) by Cholesky, M^-1 column by column, then dqdd/dx = -M^-1 dtau/dx at
# that qdd (the identity robomodel.compiled.derivatives_module uses); NaN where M is not
# positive definite (_cholesky_solve's NaN carries through).
_FORWARD_DERIVATIVES = """\
q, qd, tau = _inputs(("q", "qd", "tau"), q, qd, tau)
with numpy.errstate(divide="ignore", invalid="ignore", over="ignore"):
    M = _k_mass(q)
    qdd = _cholesky_solve(M, tau - _k_bias(q, qd))
    dq, dqd = _k_id_derivatives(q, qd, qdd)
    e = numpy.zeros_like(q)
    columns = []
    for j in range(DOF):
        e[j] = 1.0
        columns.append(_cholesky_solve(M, e))
        e[j] = 0.0
    shape = (DOF, DOF) + q.shape[1:]
    minv = numpy.stack(columns, axis=1)  # minv[i, j]: entry i of column j
    out = [
        -numpy.einsum("ik...,kj...->ij...", minv, dq.reshape(shape)),
        -numpy.einsum("ik...,kj...->ij...", minv, dqd.reshape(shape)),
        minv,
    ]
return tuple(_result(x.reshape((DOF * DOF,) + q.shape[1:]), (DOF, DOF)) for x in out)
"""


def _derivative_functions(model: ExportModel) -> list[str]:
    """The public functions of :data:`~robomodel.export.interface.DERIVATIVES`."""
    n = model.n
    out = []
    for d, body in zip(DERIVATIVES, (_INVERSE_DERIVATIVES, _FORWARD_DERIVATIVES), strict=True):
        inputs = "\n".join(
            f"{a} : array of shape ({n},), or (N, {n}) for N states" for a in d.inputs
        )
        returns = [f"{o} : ({n}, {n}), (N, {n}, {n}) for a batch" for o in d.outputs]
        doc = [*textwrap.wrap(f"{d.summary}.", 84), "", "Parameters", "----------", inputs]
        doc += ["", "Returns", "-------", *returns]
        if d.name.startswith("forward"):
            doc += textwrap.wrap(_NOT_POSITIVE, 84, initial_indent="    ", subsequent_indent="    ")
        doc += ["", "Raises", "------", "ValueError", "    If an argument has another shape."]
        docstring = '"""' + "\n".join(doc) + '\n"""\n'
        head = f"def {d.name}({', '.join(d.inputs)}):\n"
        out.append(head + textwrap.indent(docstring + body, "    "))
    return out


def _docstring_text(lines: list[str], width: int = 88) -> list[str]:
    """Lines wrapped for a docstring; backslashes and quotes that would end it escaped."""
    out = []
    for line in lines:
        indent = " " * (len(line) - len(line.lstrip()))
        line = line.replace("\\", "\\\\").replace('"""', '\\"\\"\\"')
        out += textwrap.wrap(line, width, subsequent_indent=indent) or [""]
    return out


def _head(model: ExportModel) -> str:
    n, name = model.n, model.name
    lines = [
        *model.description(),
        "",
        f"Every function takes one state (each argument an array of shape ({n},)) or a "
        f"batch of N states (each argument of shape (N, {n}), one state per row) and returns "
        "the shape listed below, or (N, ...) for a batch; any other shape raises ValueError. "
        "Needs only numpy.",
        "",
        "Functions:",
    ]
    for f in FUNCTIONS:
        lines.append(f"  {f.name}({', '.join(f.inputs)}) -> {f.output}: {_shape_text(f, n)}.")
        lines.append(f"      {f.summary}.")
        if f.name == "forward_dynamics":
            lines.append(f"      {_NOT_POSITIVE}")
    if model.derivatives is not None:
        for d in DERIVATIVES:
            outs = ", ".join(d.outputs)
            lines.append(f"  {d.name}({', '.join(d.inputs)}) -> {outs}: ({n}, {n}) each.")
            lines.append(f"      {d.summary}. Row i: output i, column j: input j.")
    q = ", ".join(f"{0.1 * (k + 1):.1f}" for k in range(n))
    lines += [
        "",
        "Example:",
        "",
        "    import numpy",
        f"    import {name}",
        "",
        f"    q = numpy.array([{q}])",
        f"    qd = numpy.zeros({name}.DOF)",
        f"    tau = {name}.inverse_dynamics(q, qd, numpy.ones({name}.DOF))",
        f"    qdd = {name}.forward_dynamics(q, qd, tau)  # ones again",
        f"    states = numpy.random.default_rng(0).uniform(-1.0, 1.0, (100, {name}.DOF))",
        f"    M = {name}.mass_matrix(states)  # shape (100, {n}, {n})",
    ]
    return '"""' + "\n".join(_docstring_text(lines)) + '\n"""'


def python_source(model: ExportModel) -> str:
    """The text of the module ``NAME.py`` (see :func:`python_files`)."""
    labels = tuple(j.label for j in model.joints)
    public = [f.name for f in FUNCTIONS]
    if model.derivatives is not None:
        public += [d.name for d in DERIVATIVES]
    names = ", ".join(repr(s) for s in ["DOF", "JOINTS", *sorted(public)])
    parts = [
        _head(model),
        f"import numpy\n\n__all__ = [{names}]\n\nDOF = {model.n}\nJOINTS = {labels!r}",
        _HELPERS.strip() + "\n",
        *_kernels(model),
        *(_public(model, f) for f in FUNCTIONS),
        *(_derivative_functions(model) if model.derivatives is not None else []),
    ]
    return "\n\n\n".join(p.rstrip() for p in parts) + "\n"


def python_files(model: ExportModel) -> dict[str, str]:
    """The files of the Python export, name → text.

    Parameters
    ----------
    model
        The prepared robot (:func:`robomodel.export.interface.export_model`).

    Returns
    -------
    dict
        ``NAME.py``: a module that needs only numpy, with ``DOF`` (n), ``JOINTS`` (the
        joints' labels) and one function per :data:`~robomodel.export.interface.FUNCTIONS`
        of the same name, each on one state (shape ``(n,)``) or a batch ``(N, n)``, SI units.
    """
    return {f"{model.name}.py": python_source(model)}
