"""Standalone Octave/MATLAB of a robot's model: one function file ``NAME_<function>.m`` each.

One file per entry of :data:`robomodel.export.interface.FUNCTIONS`, each standing alone: the
kernels it needs are local functions in the same file, straight-line code of the same kernel
plan robomodel's own extension module and the C export run, with the same assembly where a
kernel is built from others (M column by column from Newton–Euler, its lower triangle
mirrored; C(q, q̇) polarized from the velocity terms; h from its parts; τ = M q̈ + h). Floats
are written with every digit a double needs (``repr``: the shortest text that reads back as
the same double), integer powers up to 8 as products, as in the C; so the numbers agree with
the compiled model to a few ulps.

Inputs are column vectors of n entries (a row vector is accepted too); matrices are n x n,
vectors n x 1, the Jacobian 6 x n, the tool frame 4 x 4, the link frames 4 x 4 x n
(``A(:, :, i)`` is ``A_0i``, MATLAB's habit for a stack of matrices), the potential energy a
scalar. A wrong-size argument raises a one-line ``error``. Forward dynamics returns
``NaN(n, 1)`` where M(q) is not positive definite. Where the model carries its
derivatives (:data:`~robomodel.export.interface.DERIVATIVES`, the default) two more files
return them, ``[dtau_dq, dtau_dqd]`` and ``[dqdd_dq, dqdd_dqd, Minv]``, NaN where M is
singular. The code uses only syntax that MATLAB and
Octave share (``%`` comments, ``end``, ``~=``) and plain ASCII.

Examples
--------
>>> from robomodel.description.robot_file import load_robot
>>> from robomodel.export.interface import export_model
>>> files = octave_files(export_model(load_robot("mp5")))
>>> len(files), sorted(files)[:2]      # a file per function and derivative, mp5_example.m
(16, ['mp5_bias.m', 'mp5_coriolis.m'])
>>> print(files["mp5_mass_matrix.m"].splitlines()[0])
function M = mp5_mass_matrix(q)
>>> "error('mp5_mass_matrix: q must have 5 entries')" in files["mp5_mass_matrix.m"]
True
"""

from __future__ import annotations

import math
import re
import textwrap
import unicodedata
from collections.abc import Callable

import sympy as sp
from sympy.printing.octave import OctaveCodePrinter

from robomodel.compiled.kernel_plan import Kernel, KernelPlan
from robomodel.core.precision import exact_to_double
from robomodel.export import ExportError
from robomodel.export.interface import DERIVATIVES, FUNCTIONS, Derivative, ExportModel, Function

__all__ = ["octave_expression", "octave_files"]

# Where a kernel writes one output, from its (array, 0-based index) target.
Place = Callable[[str, int], str]

# Names the printed code uses besides its locals: a local of the same name would shadow them.
_USED_WORDS = """
    q qd qdd tau out pivot M C g F h T p J A P R n e s v j cp cm col pi sin cos tan sign abs
    sqrt exp log atan2 zeros NaN all max chol numel error dq dqd eye Minv
"""
_USED_NAMES = frozenset(_USED_WORDS.split())


def _double(value: float) -> str:
    """An Octave double literal that reads back exactly (a constant beyond the double range
    is refused, as in the C export)."""
    if not math.isfinite(value):
        raise ExportError(f"a constant of the model ({value}) is beyond double precision")
    return repr(value)


class _Printer(OctaveCodePrinter):
    """Octave with joint variables as 1-based vector entries and integer powers as products.

    sympy's own printer writes a Float with the digits of its sympy precision (15 for a
    double: 1/3 + 1e-16 came out ``0.333333333333333``, off by 1e-16); here every Float is
    printed by ``repr``. A Rational stays ``p/q``, which Octave divides in double just as the
    C's ``p.0/q.0``.
    """

    def __init__(self, names: dict[sp.Symbol, str]) -> None:
        super().__init__({"strict": True})
        self._names = names

    def _print_Symbol(self, expr: sp.Symbol) -> str:
        name = self._names.get(expr)
        if name is None:
            raise ValueError(f"no value for the symbol {expr} in the exported code")
        return name

    def _print_Integer(self, expr: sp.Integer) -> str:
        value = int(expr)
        return str(value) if abs(value) < 2**53 else _double(exact_to_double(value))

    def _print_Rational(self, expr: sp.Rational) -> str:
        # p/q beyond 2^53 is what the C code folds: the correctly rounded quotient (a
        # numerator of 10^361 would be Inf in Octave, where 10^361 / 10^180 is not)
        p, q = int(expr.p), int(expr.q)
        if max(abs(p), q) < 2**53:
            return super()._print_Rational(expr)
        return _double(exact_to_double(p, q))

    def _print_Float(self, expr: sp.Float) -> str:
        return _double(float(expr))

    def _print_Pow(self, expr: sp.Pow) -> str:
        base, exp = expr.args
        if exp.is_Integer and 2 <= abs(int(exp)) <= 8:
            # x*x*x as the C writes it (the same roundings), not pow(x, 3)
            b = self.parenthesize(base, 1000, strict=True)  # any non-atom gets brackets
            prod = ".*".join([b] * abs(int(exp)))
            return f"({prod})" if exp > 0 else f"(1./({prod}))"
        return super()._print_Pow(expr)


def octave_expression(expr: sp.Expr, names: dict[sp.Symbol, str]) -> str:
    """One sympy expression as Octave/MATLAB text, every symbol renamed by ``names`` (a symbol
    not in it is an error).

    >>> q1, q2 = sp.symbols("q1 q2")
    >>> octave_expression(sp.Rational(1, 2) * q1**2 + 0.1 * sp.sign(q2), {q1: "q(1)", q2: "q(2)"})
    '(q(1).*q(1))/2 + 0.1*sign(q(2))'
    """
    return _Printer(names).doprint(sp.sympify(expr))


def _statements(kernel: Kernel, names: dict[sp.Symbol, str], place: Place) -> list[str]:
    """Octave statements computing every output of ``kernel``: its locals, then each output
    at ``place(array, index)``."""
    local_names = dict(names)
    printer = _Printer(local_names)
    lines = []
    for s, value in kernel.assignments:
        local = Kernel.local_name(s)
        if local in _USED_NAMES or local.startswith("k_"):
            raise ValueError(f"a local of the model is called {local!r}, a name the code uses")
        lines.append(f"{local} = {printer.doprint(value)};")
        local_names[s] = local
    for (array, index), e in zip(kernel.targets, kernel.outputs, strict=True):
        lines.append(f"{place(array, index)} = {printer.doprint(e)};")
    return lines


def _vector(array: str, index: int) -> str:
    return f"{array}({index + 1})"


def _row_major(rows: int, cols: int) -> Place:
    """``out[i*cols + j]`` of the plan as ``out(i+1, j+1)``."""

    def place(array: str, index: int) -> str:
        i, j = divmod(index, cols)
        assert i < rows, (array, index)
        return f"{array}({i + 1}, {j + 1})"

    return place


def _frames(array: str, index: int) -> str:
    """``out[(i*4 + r)*4 + c]`` of the plan (link i's frame, row-major) as
    ``out(r+1, c+1, i+1)``."""
    i, rest = divmod(index, 16)
    r, c = divmod(rest, 4)
    return f"{array}({r + 1}, {c + 1}, {i + 1})"


def _local(signature: str, body: list[str], comment: str) -> str:
    """A local function: ``function out = k_x(q)``, a comment line, an indented body."""
    text = "\n".join(f"  {line}" if line else "" for line in body)
    return f"function {signature}\n% {comment}\n{text}\nend\n"


def _kernels(model: ExportModel) -> dict[str, tuple[str, set[str]]]:
    """Every local function the files may need: name → (text, the locals it calls)."""
    plan: KernelPlan = model.plan
    n = model.n
    names = {s: _vector(array, index) for s, (array, index) in model.variables.items()}
    out = _mass_kernels(plan, n, names)
    out |= _force_kernels(plan, n, names)
    out |= _velocity_product_kernels(plan, n, names)
    out |= _kinematic_kernels(plan, n, names)
    if model.derivatives is not None:
        prelude = [f"dq = zeros({n}, {n});", f"dqd = zeros({n}, {n});"]
        comment = "dtau/dq and dtau/dqd: forward mode through Newton-Euler"
        signature = "[dq, dqd] = k_id_derivatives(q, qd, qdd)"
        text = _straight(names, signature, model.derivatives, prelude, _row_major(n, n), comment)
        out["k_id_derivatives"] = (text, set())
    return out


def _straight(
    names: dict, signature: str, kernel: Kernel, prelude: list[str], place: Place, comment: str
) -> str:
    """A local function that is the kernel's statements, after ``prelude``."""
    return _local(signature, [*prelude, *_statements(kernel, names, place)], comment)


def _mass_kernels(plan: KernelPlan, n: int, names: dict) -> dict[str, tuple[str, set[str]]]:
    """``k_mass`` (and ``k_mass_columns`` where M is built column by column)."""
    column = [f"out = zeros({n}, 1);"]
    out: dict[str, tuple[str, set[str]]] = {}
    if plan.mass is not None:
        mirror = [
            f"out({k + 1}, {j + 1}) = out({j + 1}, {k + 1});"
            for j in range(n)
            for k in range(j + 1, n)
        ]
        body = [
            f"out = zeros({n}, {n});",
            *_statements(plan.mass, names, _row_major(n, n)),
            "% the lower triangle, mirrored: M is exactly symmetric",
            *mirror,
        ]
        out["k_mass"] = (_local("out = k_mass(q)", body, "M(q), upper triangle mirrored"), set())
    else:
        text = _straight(
            names,
            "out = k_mass_columns(q, qdd)",
            plan.mass_columns,
            column,
            _vector,
            "M(q) qdd: Newton-Euler without velocities and gravity",
        )
        out["k_mass_columns"] = (text, set())
        # n passes of O(n), each entry taken once from the lower triangle and mirrored.
        body = [
            f"out = zeros({n}, {n});",
            f"e = zeros({n}, 1);",
            f"for j = 1:{n}",
            "  e(j) = 1;",
            "  col = k_mass_columns(q, e);",
            "  e(j) = 0;",
            f"  out(j:{n}, j) = col(j:{n});",
            f"  out(j, j:{n}) = col(j:{n}).';",
            "end",
        ]
        comment = "M(q) column by column, the lower triangle mirrored"
        out["k_mass"] = (_local("out = k_mass(q)", body, comment), {"k_mass_columns"})
    return out


def _force_kernels(plan: KernelPlan, n: int, names: dict) -> dict[str, tuple[str, set[str]]]:
    """``k_gravity``, ``k_friction``, ``k_velocity`` (where planned) and ``k_bias``."""
    column = [f"out = zeros({n}, 1);"]
    out: dict[str, tuple[str, set[str]]] = {}
    out["k_gravity"] = (
        _straight(names, "out = k_gravity(q)", plan.gravity, column, _vector, "g(q)"),
        set(),
    )
    if plan.friction is not None:
        text = _straight(names, "out = k_friction(qd)", plan.friction, column, _vector, "F(qd)")
    else:
        text = _local("out = k_friction(qd)", [f"out = zeros({n}, 1);"], "F(qd): no friction")
    out["k_friction"] = (text, set())
    if plan.velocity is not None:
        comment = "the velocity terms C(q, qd) qd alone, a quadratic form in qd"
        text = _straight(names, "out = k_velocity(q, qd)", plan.velocity, column, _vector, comment)
        out["k_velocity"] = (text, set())
    if plan.bias is not None:
        text = _straight(names, "out = k_bias(q, qd)", plan.bias, column, _vector, "h(q, qd)")
        out["k_bias"] = (text, set())
    else:
        # k_velocity stays a quadratic form in qd (C is polarized from it): g and F apart.
        body = ["out = k_velocity(q, qd) + (k_gravity(q) + k_friction(qd));"]
        text = _local("out = k_bias(q, qd)", body, "h(q, qd) = C qd + g + F from its parts")
        out["k_bias"] = (text, {"k_velocity", "k_gravity", "k_friction"})
    return out


def _velocity_product_kernels(
    plan: KernelPlan, n: int, names: dict
) -> dict[str, tuple[str, set[str]]]:
    """``k_coriolis``, ``k_inverse`` and ``k_forward`` (where planned)."""
    column = [f"out = zeros({n}, 1);"]
    out: dict[str, tuple[str, set[str]]] = {}
    if plan.coriolis is not None:
        place = _row_major(n, n)
        prelude = [f"out = zeros({n}, {n});"]
        text = _straight(
            names, "out = k_coriolis(q, qd)", plan.coriolis, prelude, place, "C(q, qd)"
        )
        out["k_coriolis"] = (text, set())
    else:
        # k_velocity(q, v) = G(v, v), a symmetric bilinear form, and C e_j = G(e_j, qd): a
        # central difference of a quadratic is exact, G(qd + s e_j) - G(qd - s e_j) =
        # 4 s G(e_j, qd). With s = max |qd_i| every term is of the size of the result; at
        # qd = 0 both terms are equal and C is exactly 0.
        body = [
            f"out = zeros({n}, {n});",
            "v = qd;",
            "s = max(abs(qd));",
            "if s == 0",
            "  s = 1;",
            "end",
            f"for j = 1:{n}",
            "  v(j) = qd(j) + s;",
            "  cp = k_velocity(q, v);",
            "  v(j) = qd(j) - s;",
            "  cm = k_velocity(q, v);",
            "  v(j) = qd(j);",
            "  out(:, j) = (cp - cm) / (4 * s);",
            "end",
        ]
        comment = "C(q, qd), polarized from the velocity terms"
        out["k_coriolis"] = (_local("out = k_coriolis(q, qd)", body, comment), {"k_velocity"})
    if plan.inverse is not None:
        comment = "tau = M qdd + h: Newton-Euler"
        text = _straight(
            names, "out = k_inverse(q, qd, qdd)", plan.inverse, column, _vector, comment
        )
        out["k_inverse"] = (text, set())
    else:
        body = ["out = k_mass(q) * qdd + k_bias(q, qd);"]
        text = _local("out = k_inverse(q, qd, qdd)", body, "tau = M qdd + h")
        out["k_inverse"] = (text, {"k_mass", "k_bias"})
    if plan.forward is not None:
        prelude = [f"qdd = zeros({n}, 1);", f"pivot = zeros({n}, 1);"]
        comment = "qdd by the articulated-body algorithm, and its pivots"
        text = _straight(
            names, "[qdd, pivot] = k_forward(q, qd, tau)", plan.forward, prelude, _vector, comment
        )
        out["k_forward"] = (text, set())
    return out


def _kinematic_kernels(plan: KernelPlan, n: int, names: dict) -> dict[str, tuple[str, set[str]]]:
    """``k_tool_frame``, ``k_tool``, ``k_jacobian``, ``k_jacobian_dot_qd``, ``k_frames`` and
    ``k_potential``."""
    out: dict[str, tuple[str, set[str]]] = {}
    if plan.tool_frame is None:
        raise ValueError("the plan has no tool frame kernel (plan_kernels(..., tool_frame=True))")
    prelude = ["out = zeros(4, 4);"]
    text = _straight(
        names, "out = k_tool_frame(q)", plan.tool_frame, prelude, _row_major(4, 4), "A_0n T"
    )
    out["k_tool_frame"] = (text, set())
    text = _straight(
        names, "out = k_tool(q)", plan.tool, ["out = zeros(3, 1);"], _vector, "tool point"
    )
    out["k_tool"] = (text, set())
    prelude = [f"out = zeros(6, {n});"]
    text = _straight(names, "out = k_jacobian(q)", plan.jacobian, prelude, _row_major(6, n), "J(q)")
    out["k_jacobian"] = (text, set())
    kernel = plan.jacobian_dot_qd
    text = _straight(
        names, "out = k_jacobian_dot_qd(q, qd)", kernel, ["out = zeros(6, 1);"], _vector, "Jdot qd"
    )
    out["k_jacobian_dot_qd"] = (text, set())
    prelude = [f"out = zeros(4, 4, {n});"]
    text = _straight(names, "out = k_frames(q)", plan.frames, prelude, _frames, "A_01 ... A_0n")
    out["k_frames"] = (text, set())
    text = _straight(names, "out = k_potential(q)", plan.potential, [], lambda a, i: "out", "P(q)")
    out["k_potential"] = (text, set())
    return out


def _ascii(text: str) -> str:
    """``text`` in plain ASCII (MATLAB reads a file in the platform's encoding, and older
    releases on Windows not as UTF-8): units spelled out, accents dropped."""
    for old, new in {"·": "*", "²": "^2", "³": "^3", "→": "->", "̈": "dd", "̇": "d"}.items():
        text = text.replace(old, new)
    text = unicodedata.normalize("NFKD", text)
    return text.encode("ascii", "replace").decode("ascii")


def _shape(f: Function, n: int) -> str:
    """The shape of ``f``'s result as this export returns it."""
    if f.name == "link_frames":
        return f"4 x 4 x {n}"
    if f.name == "potential_energy":
        return "scalar"
    dims = [str(n) if d == "n" else d for d in f.shape]
    return " x ".join(dims) if len(dims) > 1 else f"{dims[0]} x 1"


def _help(model: ExportModel, f: Function) -> list[str]:
    """The help text of ``f`` (without ``%``): the H1 line, usage, shapes, the model."""
    n = model.n
    name = f"{model.name}_{f.name}"
    args = ", ".join(f.inputs)
    # The H1 line (what lookfor searches): the summary up to its units.
    h1 = f"{name.upper()} {f.summary.split(': ')[0]}"
    body = [
        f"{f.output} = {name}({args})",
        f"{f.summary}.",
        f"{args}: {n} x 1{' each' if len(f.inputs) > 1 else ''} (a row vector is accepted too). "
        f"{f.output}: {_shape(f, n)}.",
    ]
    if f.name == "link_frames":
        body.append(f"A(:, :, i) is A_0i, the frame of link i in O_0 (i = 1 ... {n}).")
    if f.name == "forward_dynamics":
        body.append(f"Where M(q) is not positive definite qdd is NaN({n}, 1).")
    first = f.inputs[0]
    body.append(
        f"An argument of another size is an error ('{name}: {first} must have {n} entries')."
    )
    return _help_lines(model, h1, body)


def _help_lines(model: ExportModel, h1: str, body: list[str]) -> list[str]:
    """The H1 line, the paragraphs of ``body`` and the model's description, as help text."""
    lines = [h1]
    for line in body:
        lines += textwrap.wrap(line, 88, initial_indent="  ", subsequent_indent="  ")
    lines.append("")
    for line in model.description():
        indent = "  " + " " * (len(line) - len(line.lstrip()))
        text = line.strip()
        lines += textwrap.wrap(text, 88, initial_indent=indent, subsequent_indent=indent + "  ")
    return [_ascii(line) for line in lines]


def _main(model: ExportModel, f: Function) -> list[str]:
    """The body of the public function: size checks, then the kernels."""
    n = model.n
    name = f"{model.name}_{f.name}"
    lines = []
    for a in f.inputs:
        lines += [f"if numel({a}) ~= {n}", f"  error('{name}: {a} must have {n} entries');", "end"]
        lines.append(f"{a} = {a}(:);")
    calls = {
        "mass_matrix": "M = k_mass(q);",
        "coriolis": "C = k_coriolis(q, qd);",
        "gravity": "g = k_gravity(q);",
        "friction": "F = k_friction(qd);",
        "bias": "h = k_bias(q, qd);",
        "inverse_dynamics": "tau = k_inverse(q, qd, qdd);",
        "tool_frame": "T = k_tool_frame(q);",
        "tool_point": "p = k_tool(q);",
        "jacobian": "J = k_jacobian(q);",
        "jacobian_dot_qd": "Jdqd = k_jacobian_dot_qd(q, qd);",
        "link_frames": "A = k_frames(q);",
        "potential_energy": "P = k_potential(q);",
    }
    if f.name != "forward_dynamics":
        return [*lines, calls[f.name]]
    if model.plan.forward is not None:
        return [
            *lines,
            "[qdd, pivot] = k_forward(q, qd, tau);",
            "% the pivots of M = L' D L: all positive exactly when M is positive definite",
            "if ~all(pivot > 0)",
            f"  qdd = NaN({n}, 1);",
            "end",
        ]
    return [
        *lines,
        "M = k_mass(q);",
        "h = k_bias(q, qd);",
        "[R, p] = chol(M);",
        "if p ~= 0",
        f"  qdd = NaN({n}, 1);",
        "else",
        "  qdd = R \\ (R' \\ (tau - h));",
        "end",
    ]


def _needed(main: list[str], kernels: dict[str, tuple[str, set[str]]]) -> list[str]:
    """The local functions that the lines ``main`` call, and those they call, once each."""
    needed: list[str] = []
    stack = sorted(set(re.findall(r"\bk_\w+", "\n".join(main))), reverse=True)
    while stack:
        k = stack.pop()
        if k not in needed:
            needed.append(k)
            stack.extend(sorted(kernels[k][1], reverse=True))
    return needed


def _file(model: ExportModel, f: Function, kernels: dict[str, tuple[str, set[str]]]) -> str:
    """One function file: the public function, then every kernel it needs, once each."""
    name = f"{model.name}_{f.name}"
    main = _main(model, f)
    needed = _needed(main, kernels)
    head = f"function {f.output} = {name}({', '.join(f.inputs)})"
    help_text = "\n".join(f"%{line}".rstrip() for line in _help(model, f))
    body = "\n".join(f"  {line}" for line in main)
    parts = [f"{head}\n{help_text}\n\n{body}\nend\n"]
    parts += [kernels[k][0] for k in needed]
    return "\n".join(parts)


def _derivative_main(model: ExportModel, d: Derivative) -> list[str]:
    """The body of a function of :data:`~robomodel.export.interface.DERIVATIVES`."""
    n = model.n
    lines = []
    for a in d.inputs:
        lines += [
            f"if numel({a}) ~= {n}",
            f"  error('{model.name}_{d.name}: {a} must have {n} entries');",
            "end",
            f"{a} = {a}(:);",
        ]
    if d.name.startswith("inverse"):
        return [*lines, "[dtau_dq, dtau_dqd] = k_id_derivatives(q, qd, qdd);"]
    # qdd = M^-1 (tau - h) by the Cholesky factor, then dqdd/dx = -M^-1 dtau/dx there
    return [
        *lines,
        "M = k_mass(q);",
        "h = k_bias(q, qd);",
        "[R, p] = chol(M);",
        "if p ~= 0",
        f"  dqdd_dq = NaN({n}, {n});",
        f"  dqdd_dqd = NaN({n}, {n});",
        f"  Minv = NaN({n}, {n});",
        "else",
        "  qdd = R \\ (R' \\ (tau - h));",
        f"  Minv = R \\ (R' \\ eye({n}));",
        "  [dq, dqd] = k_id_derivatives(q, qd, qdd);",
        "  dqdd_dq = -Minv * dq;",
        "  dqdd_dqd = -Minv * dqd;",
        "end",
    ]


def _derivative_file(
    model: ExportModel, d: Derivative, kernels: dict[str, tuple[str, set[str]]]
) -> str:
    """The function file of one of :data:`~robomodel.export.interface.DERIVATIVES`."""
    n, name = model.n, f"{model.name}_{d.name}"
    args, outs = ", ".join(d.inputs), ", ".join(d.outputs)
    body = [
        f"[{outs}] = {name}({args})",
        f"{d.summary}.",
        f"{args}: {n} x 1 each (a row vector is accepted too). {outs}: {n} x {n} each, "
        "row i: output i, column j: input j.",
    ]
    if d.name.startswith("forward"):
        body.append(f"Where M(q) is not positive definite every output is NaN({n}, {n}).")
    h1 = f"{name.upper()} {d.summary.split(' at ')[0]}"
    help_text = "\n".join(f"%{line}".rstrip() for line in map(_ascii, _help_lines(model, h1, body)))
    main = _derivative_main(model, d)
    body_text = "\n".join(f"  {line}" for line in main)
    parts = [f"function [{outs}] = {name}({args})\n{help_text}\n\n{body_text}\nend\n"]
    parts += [kernels[k][0] for k in _needed(main, kernels)]
    return "\n".join(parts)


def octave_files(model: ExportModel) -> dict[str, str]:
    """The files of the Octave/MATLAB export, name → text.

    Parameters
    ----------
    model
        The prepared robot (:func:`robomodel.export.interface.export_model`).

    Returns
    -------
    dict
        ``NAME_example.m`` (a script that calls the model and checks it on itself) and
        ``NAME_<function>.m`` for each of :data:`~robomodel.export.interface.FUNCTIONS`: a
        function file with its help text (units and shapes) and the kernels it needs as local
        functions. Arguments are vectors of n entries (SI units: rad | m, rad/s | m/s,
        N·m | N); results are n x n matrices, n x 1 columns, the 6 x n Jacobian, the 4 x 4
        tool frame, the link frames as 4 x 4 x n (``A(:, :, i)`` is ``A_0i``) and the
        potential energy as a scalar (J).

    Raises
    ------
    ValueError
        If a constant of the model is beyond double range, or a local's name would shadow a
        name the code uses.
    """
    kernels = _kernels(model)
    files = {f"{model.name}_{f.name}.m": _file(model, f, kernels) for f in FUNCTIONS}
    if model.derivatives is not None:
        for d in DERIVATIVES:
            files[f"{model.name}_{d.name}.m"] = _derivative_file(model, d, kernels)
    files[f"{model.name}_example.m"] = _example(model)
    return files


def _example(model: ExportModel) -> str:
    """A script that calls the model and checks it on itself, like the C export's example:
    forward dynamics of the inverse dynamics gives the acceleration back."""
    p, n = model.name, model.n
    q = "; ".join(f"{0.1 * (k + 1):.1f}" for k in range(n))
    qd = "; ".join(f"{0.2 - 0.1 * k:.1f}" for k in range(n))
    qdd = "; ".join(f"{0.3 * (-1) ** k:.1f}" for k in range(n))
    return "\n".join(
        [
            f"% {p.upper()}_EXAMPLE  Calls the exported model of {_ascii(model.robot.name)} and "
            "checks it on itself.",
            f"%   Run it where the {p}_*.m files are: octave-cli {p}_example.m (or {p}_example",
            "%   in MATLAB). It prints the forces, M(1,1) and the tool position, and ends with an",
            "%   error if forward dynamics of the inverse dynamics does not give qdd back.",
            f"q = [{q}];",
            f"qd = [{qd}];",
            f"qdd = [{qdd}];",
            f"tau = {p}_inverse_dynamics(q, qd, qdd);",
            f"back = {p}_forward_dynamics(q, qd, tau);",
            f"M = {p}_mass_matrix(q);",
            f"T = {p}_tool_frame(q);",
            "fprintf('tau = M qdd + h (N*m | N):%s\\n', sprintf(' %.6g', tau));",
            "fprintf('M(1,1) = %.6g\\ntool at (%.6g, %.6g, %.6g) m\\n', M(1, 1), T(1, 4), T(2, 4), "
            "T(3, 4));",
            "err = max(abs(back - qdd));",
            "fprintf('forward(inverse(qdd)) - qdd: %.3g\\n', err);",
            "if ~(err <= 1e-9 * max(1, max(abs(qdd))))",
            "  error('the model does not invert itself: %g', err);",
            "end",
            "",
        ]
    )
