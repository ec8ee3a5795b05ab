"""A robot's model as CasADi graphs: one module ``NAME.py`` of ``casadi.Function`` objects.

The module prints the same kernel plan as robomodel's own extension module and the C,
Python and Octave exports (:mod:`robomodel.compiled.kernel_plan`): each straight-line kernel
becomes a private function that builds CasADi ``SX`` expressions, and the kernels C
assembles by loops are built the same way here (M column by column, its lower triangle
mirrored; h from its parts; τ = M q̈ + h), so the numbers agree with the compiled model to
rounding and CasADi users (acados, IPOPT through ``nlpsol``) get exact graphs:
``casadi.jacobian``, ``Function.jacobian()`` and ``Function.generate()`` work on them.
Where the plan computes q̈ by the articulated-body algorithm so does the graph; else q̈ is
``casadi.solve(M, tau - h)``. C(q, q̇) is half the Jacobian of the velocity terms (a
quadratic form in q̇) where the plan has no Christoffel kernel.

Friction is in h, τ and q̈ as in every export: viscous ``b q̇``, and Coulomb's
``c sign(q̇)`` as ``casadi.sign``, whose derivative CasADi takes as 0 (the step at q̇ = 0
has none; robomodel's own derivatives take 0 there too, docs/derivatives.md).

Writing the module needs nothing but robomodel; importing it needs ``casadi`` (the
optional extra ``robomodel[casadi]``), as does :func:`casadi_functions`, which builds the
same functions in-process from the same text.

Examples
--------
>>> from robomodel.description.robot_file import load_robot
>>> from robomodel.export.interface import export_model
>>> files = casadi_files(export_model(load_robot("mp5"), derivatives=False))
>>> sorted(files)
['mp5.py']
>>> "forward_dynamics = functions['forward_dynamics']" in files["mp5.py"]
True
"""

from __future__ import annotations

import builtins
import keyword
import math
import textwrap
from typing import Any

import sympy as sp
from sympy.printing.precedence import PRECEDENCE
from sympy.printing.str import StrPrinter

from robomodel.compiled.kernel_plan import Kernel, Target
from robomodel.core.precision import exact_to_double
from robomodel.description.robot import Robot
from robomodel.export import ExportError
from robomodel.export.interface import FUNCTIONS, ExportModel, Function, export_model
from robomodel.export.python_code import dynamics_functions

__all__ = ["CASADI_FUNCTIONS", "casadi_files", "casadi_functions", "casadi_source"]

CASADI_FUNCTIONS: tuple[str, ...] = tuple(f.name for f in FUNCTIONS)
"""The ``casadi.Function`` objects of the module, by name: those of
:data:`~robomodel.export.interface.FUNCTIONS` (the link frames stacked as a 4n × 4
matrix, the potential energy a 1 × 1)."""

# sympy's functions in the kernels and their CasADi names.
_CASADI_NAMES = {
    "cos": "cos",
    "sin": "sin",
    "tan": "tan",
    "sign": "sign",
    "Abs": "fabs",
    "exp": "exp",
    "log": "log",
    "atan2": "atan2",
    "asin": "asin",
    "acos": "acos",
    "atan": "atan",
}


def _float(value: float) -> str:
    """A Python float literal; a constant beyond the double range is refused."""
    if not math.isfinite(value):
        raise ExportError(f"a constant of the model ({value}) is beyond double precision")
    return repr(value)


class _Printer(StrPrinter):
    """Python text over CasADi ``SX``: named inputs and locals, every number a float, integer
    powers as products (as the C printer writes them), functions as ``casadi.<name>``."""

    def __init__(self, names: dict[sp.Symbol, str]) -> None:
        super().__init__({"order": "none"})
        self._names = names

    def _print_Symbol(self, expr: sp.Symbol) -> str:
        if expr not in self._names:
            raise ValueError(f"the kernel reads {expr}, which is none of its arguments")
        return self._names[expr]

    def _print_Integer(self, expr: sp.Integer) -> str:
        return _float(exact_to_double(int(expr)))

    def _print_Rational(self, expr: sp.Rational) -> str:
        return _float(exact_to_double(int(expr.p), int(expr.q)))

    def _print_Float(self, expr: sp.Float) -> str:
        return _float(float(expr))

    _print_Zero = _print_One = _print_NegativeOne = _print_Integer
    _print_Half = _print_Rational

    def _print_Pi(self, expr: sp.Expr) -> str:
        return _float(math.pi)

    def _print_Pow(self, expr: sp.Pow, rational: bool = False) -> str:
        base, exp = expr.args
        if exp.is_Integer and 1 <= abs(int(exp)) <= 8:
            k = abs(int(exp))
            prod = "*".join([self.parenthesize(base, PRECEDENCE["Pow"])] * k)
            if k > 1:
                prod = f"({prod})"
            return prod if exp > 0 else f"(1.0/{prod})"
        if exp == sp.S.Half:
            return f"casadi.sqrt({self._print(base)})"
        if exp == -sp.S.Half:
            return f"(1.0/casadi.sqrt({self._print(base)}))"
        return f"casadi.power({self._print(base)}, {self._print(exp)})"

    def _print_Function(self, expr: sp.Expr) -> str:
        name = _CASADI_NAMES.get(type(expr).__name__)
        if name is None:
            raise NotImplementedError(f"no CasADi function for {type(expr).__name__}()")
        return f"casadi.{name}({', '.join(self._print(a) for a in expr.args)})"


# Names a kernel's locals must not take: the module's own, CasADi, and Python's.
_TAKEN = {"casadi", "DOF", "JOINTS", "functions", *keyword.kwlist, *dir(builtins)}


def _unique(name: str, taken: set[str]) -> str:
    if not name.isidentifier():
        name = f"v_{name}"
    while name in taken:
        name += "_"
    taken.add(name)
    return name


def _kernel_function(
    name: str,
    arguments: tuple[str, ...],
    kernel: Kernel,
    variables: dict[sp.Symbol, Target],
    doc: str,
    epilogue: tuple[str, ...] = (),
) -> str:
    """A kernel as ``def name(arguments):`` building ``SX`` columns, one per target array
    (zeros where no output is written), its locals in evaluation order; returns the arrays
    in order of their first target."""
    names = {s: f"{a}[{i}]" for s, (a, i) in variables.items() if a in arguments}
    sizes: dict[str, int] = {}
    for array, index in kernel.targets:
        sizes[array] = max(sizes.get(array, 0), index + 1)
    taken = {*_TAKEN, *arguments, *sizes}
    printer = _Printer(names)
    lines = [f'"""{doc}"""']
    lines += [f"{a} = casadi.SX.zeros({size})" for a, size in sizes.items()]
    for s, value in kernel.assignments:
        text = printer.doprint(value)
        local = _unique(Kernel.local_name(s), taken)
        names[s] = local
        lines.append(f"{local} = {text}")
    for (array, index), e in zip(kernel.targets, kernel.outputs, strict=True):
        lines.append(f"{array}[{index}] = {printer.doprint(e)}")
    lines += [*epilogue, f"return {', '.join(sizes)}"]
    body = textwrap.indent("\n".join(lines), "    ")
    return f"def {name}({', '.join(arguments)}):\n{body}\n"


def _assembled(name: str, arguments: str, doc: str, body: str) -> str:
    return f'def {name}({arguments}):\n    """{doc}"""\n' + textwrap.indent(body, "    ")


# The loops of robomodel.compiled.codegen's C, on SX: the same kernels, the same order.
_MASS_FROM_COLUMNS = """\
out = casadi.SX.zeros(DOF * DOF)
for j in range(DOF):
    e = [0.0] * DOF
    e[j] = 1.0
    column = _k_mass_columns(q, e)
    # each entry once, from the lower triangle, mirrored: M is exactly symmetric
    for i in range(j, DOF):
        out[i * DOF + j] = column[i]
        out[j * DOF + i] = column[i]
return out
"""

_CORIOLIS_FROM_VELOCITY_TERMS = """\
# _k_velocity(q, v) = G(v, v), a symmetric quadratic form, and C(q, qd) e_j = G(e_j, qd):
# half the Jacobian of G(qd, qd) in qd, exactly. Row-major, as the other kernels.
C = 0.5 * casadi.jacobian(_k_velocity(q, qd), qd)
return casadi.reshape(C.T, DOF * DOF, 1)
"""

_BIAS_FROM_PARTS = """\
return _k_velocity(q, qd) + _k_gravity(q)
"""

_BIAS_FROM_PARTS_WITH_FRICTION = """\
return _k_velocity(q, qd) + (_k_gravity(q) + _k_friction(qd))
"""

_INVERSE_FROM_PARTS = """\
return casadi.mtimes(_matrix(_k_mass(q), DOF, DOF), qdd) + _k_bias(q, qd)
"""

_BODIES = {
    "mass": _MASS_FROM_COLUMNS,
    "bias": _BIAS_FROM_PARTS,
    "bias_with_friction": _BIAS_FROM_PARTS_WITH_FRICTION,
    "coriolis": _CORIOLIS_FROM_VELOCITY_TERMS,
    "inverse": _INVERSE_FROM_PARTS,
}
"""The functions this language assembles from the others, by :func:`dynamics_functions`."""


_FORWARD_BY_SOLVE = """\
return casadi.solve(_matrix(_k_mass(q), DOF, DOF), tau - _k_bias(q, qd))
"""

_FORWARD_BY_ARTICULATED_BODY = """\
# the pivots (all positive exactly where M is positive definite) are not checked in a
# graph: where M is singular the result is Inf or NaN
qdd, pivot = _k_forward(q, qd, tau)
return qdd
"""

_MATRIX = '''\
def _matrix(v, rows, cols):
    """A row-major column of rows * cols entries as a rows x cols matrix."""
    return casadi.reshape(v, cols, rows).T
'''


def _kernels(model: ExportModel) -> list[str]:
    """The private functions ``_k_*`` of the plan, in the order they are defined."""
    plan, variables = model.plan, model.variables

    def kernel(name: str, arguments: tuple[str, ...], k: Kernel, doc: str, *epilogue) -> str:
        return _kernel_function(name, arguments, k, variables, doc, tuple(epilogue))

    parts = [_MATRIX]
    if plan.friction is not None:
        parts.append(kernel("_k_friction", ("qd",), plan.friction, "F(qd)."))
    else:
        parts.append(_assembled("_k_friction", "qd", "F(qd): no friction.", "return 0 * qd\n"))
    parts += dynamics_functions(plan, kernel, _assembled, _BODIES)
    doc = "qdd = M^-1 (tau - h)."
    if plan.forward is not None:
        doc2 = "qdd by the articulated-body algorithm, and its pivots."
        parts.append(kernel("_k_forward", ("q", "qd", "tau"), plan.forward, doc2))
        parts.append(_assembled("_forward", "q, qd, tau", doc, _FORWARD_BY_ARTICULATED_BODY))
    else:
        parts.append(_assembled("_forward", "q, qd, tau", doc, _FORWARD_BY_SOLVE))
    if plan.tool_frame is None:
        raise ValueError("the plan has no tool frame: build the model with export_model()")
    parts += [
        kernel("_k_tool", ("q",), plan.tool, "The tool point."),
        kernel("_k_jacobian", ("q",), plan.jacobian, "J(q), row-major."),
        kernel("_k_jacobian_dot_qd", ("q", "qd"), plan.jacobian_dot_qd, "Jdot(q, qd) qd."),
        kernel("_k_frames", ("q",), plan.frames, "A_01 ... A_0n, each row-major."),
        kernel("_k_potential", ("q",), plan.potential, "P(q)."),
        kernel("_k_tool_frame", ("q",), plan.tool_frame, "The tool frame, row-major."),
    ]
    return parts


# Each function's graph from the kernels: its output expression, over the inputs' symbols.
_OUTPUTS = {
    "mass_matrix": "_matrix(_k_mass(q), DOF, DOF)",
    "coriolis": "_matrix(_k_coriolis(q, qd), DOF, DOF)",
    "gravity": "_k_gravity(q)",
    "friction": "_k_friction(qd)",
    "bias": "_k_bias(q, qd)",
    "inverse_dynamics": "_k_inverse(q, qd, qdd)",
    "forward_dynamics": "_forward(q, qd, tau)",
    "tool_frame": "_matrix(_k_tool_frame(q), 4, 4)",
    "tool_point": "_k_tool(q)",
    "jacobian": "_matrix(_k_jacobian(q), 6, DOF)",
    "jacobian_dot_qd": "_k_jacobian_dot_qd(q, qd)",
    "link_frames": "_matrix(_k_frames(q), 4 * DOF, 4)",
    "potential_energy": "_k_potential(q)",
}


def _shape(f: Function, n: int) -> str:
    """The shape of ``f``'s output as CasADi returns it (rows x columns)."""
    if f.name == "link_frames":
        return f"{4 * n} x 4 (rows 4i ... 4i + 3: A_0,i+1)"
    if f.name == "potential_energy":
        return "1 x 1"
    dims = [str(n) if d == "n" else d for d in f.shape]
    return " x ".join(dims) if len(dims) == 2 else f"{dims[0]} x 1"


def _build(model: ExportModel) -> str:
    """``_build()``: every function of :data:`CASADI_FUNCTIONS` as a ``casadi.Function``."""
    lines = [
        "def _build():",
        '    """Every function as a casadi.Function named NAME_<function>, by name."""',
        *(f'    {a} = casadi.SX.sym("{a}", DOF)' for a in ("q", "qd", "qdd", "tau")),
        "    out = {}",
    ]
    for f in FUNCTIONS:
        inputs = ", ".join(f.inputs)
        names = ", ".join(f'"{a}"' for a in f.inputs)
        lines.append(
            f'    out["{f.name}"] = casadi.Function("{model.name}_{f.name}", [{inputs}], '
            f'[{_OUTPUTS[f.name]}], [{names}], ["{f.output}"])'
        )
    lines.append("    return out")
    return "\n".join(lines) + "\n"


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
        f"CasADi graphs (SX) of the model: each function below is a casadi.Function named "
        f"{name}_<function>, of column vectors of {n} entries. Call it on numbers (it returns "
        "a casadi.DM) or on symbols (SX or MX: it returns the expression, for an OCP, acados' "
        "f_expl_expr or nlpsol); differentiate it with casadi.jacobian or Function.jacobian(), "
        "generate C with Function.generate(). Needs casadi (pip install casadi).",
        "Coulomb friction c sign(qd) is casadi.sign: its derivative is 0 (the step at qd = 0 "
        "has none).",
        "",
        "Functions:",
    ]
    for f in FUNCTIONS:
        lines.append(f"  {f.name}({', '.join(f.inputs)}) -> {f.output}: {_shape(f, n)}.")
        lines.append(f"      {f.summary}.")
    q = ", ".join(f"{0.1 * (k + 1):.1f}" for k in range(n))
    lines += [
        "",
        "Example:",
        "",
        "    import casadi",
        f"    import {name}",
        "",
        f"    q = casadi.DM([{q}])",
        f"    tau = {name}.inverse_dynamics(q, casadi.DM.zeros({n}), casadi.DM.ones({n}))",
        f"    qdd = {name}.forward_dynamics(q, casadi.DM.zeros({n}), tau)  # ones again",
        "    # exact derivatives: d tau / d q as a function of (q, qd, qdd)",
        f'    x = casadi.SX.sym("q", {n}), casadi.SX.sym("qd", {n}), casadi.SX.sym("qdd", {n})',
        f"    tau_q = casadi.jacobian({name}.inverse_dynamics(*x), x[0])",
    ]
    return '"""' + "\n".join(_docstring_text(lines)) + '\n"""'


def casadi_source(model: ExportModel) -> str:
    """The text of the module ``NAME.py`` (see :func:`casadi_files`)."""
    labels = tuple(j.label for j in model.joints)
    names = ", ".join(repr(s) for s in ["DOF", "JOINTS", "functions", *sorted(CASADI_FUNCTIONS)])
    parts = [
        _head(model),
        f"import casadi\n\n__all__ = [{names}]\n\nDOF = {model.n}\nJOINTS = {labels!r}",
        *_kernels(model),
        _build(model),
        "functions = _build()\n" + "\n".join(f"{f} = functions['{f}']" for f in CASADI_FUNCTIONS),
    ]
    return "\n\n\n".join(p.rstrip() for p in parts) + "\n"


def casadi_files(model: ExportModel) -> dict[str, str]:
    """The files of the CasADi export, name → text.

    Parameters
    ----------
    model
        The prepared robot (:func:`robomodel.export.interface.export_model`; its
        derivatives are not used: CasADi differentiates the graphs itself).

    Returns
    -------
    dict
        ``NAME.py``: a module that imports ``casadi`` and holds ``DOF``, ``JOINTS``,
        ``functions`` (name → ``casadi.Function``) and each function of
        :data:`CASADI_FUNCTIONS` under its name, SI units.
    """
    return {f"{model.name}.py": casadi_source(model)}


def casadi_functions(robot: Robot | ExportModel, *, name: str | None = None) -> dict[str, Any]:
    """The CasADi functions of ``robot``'s model, built in this process (no files).

    The same graphs as the exported module's (:func:`casadi_source`, executed here).

    Parameters
    ----------
    robot
        The description (every parameter numeric), or a prepared
        :class:`~robomodel.export.interface.ExportModel`.
    name
        The prefix of the functions' names (default: the robot's name made an identifier).

    Returns
    -------
    dict of str to casadi.Function
        ``mass_matrix(q)`` (n × n, kg·m² | kg·m | kg), ``coriolis(q, qd)`` (n × n),
        ``gravity(q)``, ``friction(qd)``, ``bias(q, qd)``, ``inverse_dynamics(q, qd, qdd)``
        (n × 1, N·m | N), ``forward_dynamics(q, qd, tau)`` (n × 1, rad/s² | m/s²),
        ``tool_frame(q)`` (4 × 4), ``tool_point(q)`` (3 × 1, m), ``jacobian(q)`` (6 × n),
        ``jacobian_dot_qd(q, qd)`` (6 × 1, m/s² then rad/s²), ``link_frames(q)`` (4n × 4)
        and ``potential_energy(q)`` (1 × 1, J).

    Raises
    ------
    robomodel.core.extras.MissingExtra
        ``casadi`` is not installed (the message names ``pip install 'robomodel[casadi]'``).
    ExportError
        A parameter is still symbolic, or ``name`` is not an identifier.
    """
    import casadi  # noqa: F401 - a missing package: MissingExtra, one line with the install

    if isinstance(robot, ExportModel):
        model = robot
    else:
        model = export_model(robot, name=name, derivatives=False)
    namespace: dict[str, Any] = {"__name__": f"robomodel_casadi_{model.name}"}
    code = compile(casadi_source(model), f"<{model.name}.py>", "exec")
    exec(code, namespace)  # noqa: S102 - our own text, printed from the plan
    return dict(namespace["functions"])
