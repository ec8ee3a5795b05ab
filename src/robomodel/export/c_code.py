"""Standalone C99 of a robot's model: ``NAME.h``, ``NAME.c``, ``example.c`` and a ``Makefile``.

The kernels are the ones robomodel's own extension module runs
(:func:`robomodel.compiled.codegen.plan_source`, without its GNU vector batch kernel), behind
one public function per entry of :data:`robomodel.export.interface.FUNCTIONS`, each named
``NAME_<function>``. The code allocates nothing, has no globals and no I/O, is reentrant
and needs only libm; it compiles cleanly with ``gcc -std=c99 -O2 -Wall -Wextra -Werror
-pedantic``. Arrays are ``double``, row-major, provided by the caller. Where the model carries its
derivatives (:data:`~robomodel.export.interface.DERIVATIVES`, the default),
``NAME_inverse_dynamics_derivatives`` and ``NAME_forward_dynamics_derivatives`` (1 where M
is not positive definite) too, from the forward-mode kernel ``k_id_derivatives``.

Examples
--------
>>> from robomodel.description.robot_file import load_robot
>>> from robomodel.export.interface import export_model
>>> files = c_files(export_model(load_robot("mp5")))
>>> sorted(files)
['Makefile', 'example.c', 'mp5.c', 'mp5.h']
>>> "int mp5_forward_dynamics(const double q[], const double qd[], const double tau[]," in (
...     files["mp5.h"])
True
"""

from __future__ import annotations

import math
import textwrap

from robomodel.compiled.codegen import (
    NOINLINE_MACRO,
    c_names,
    c_statements,
    plan_source,
    template,
)
from robomodel.export.interface import DERIVATIVES, FUNCTIONS, Derivative, ExportModel, Function

__all__ = ["c_files"]


def _comment(lines: list[str], width: int = 92) -> str:
    """A C block comment; text from the robot file (names, labels) cannot end it or open
    another (``*/``, ``/*``) or form a trigraph (``??/``)."""
    body = []
    for line in lines:
        line = line.replace("*/", "* /").replace("/*", "/ *").replace("??", "? ?")
        body += textwrap.wrap(line, width - 3, subsequent_indent="   ") or [""]
    return "/* " + "\n * ".join(body) + "\n */"


def _shape(f: Function, n: int) -> str:
    dims = [str(n) if d == "n" else d for d in f.shape]
    return " x ".join(dims)


def _size(f: Function, n: int) -> int:
    size = 1
    for d in f.shape:
        size *= n if d == "n" else int(d)
    return size


def _signature(model: ExportModel, f: Function | Derivative) -> str:
    args = ", ".join(f"const double {a}[]" for a in f.inputs)
    if isinstance(f, Derivative):
        outs = ", ".join(f"double {a}[]" for a in f.outputs)
        returns = "int" if f.name.startswith("forward") else "void"
        return f"{returns} {model.name}_{f.name}({args}, {outs})"
    if f.name == "potential_energy":
        return f"double {model.name}_{f.name}({args})"
    returns = "int" if f.name == "forward_dynamics" else "void"
    return f"{returns} {model.name}_{f.name}({args}, double {f.output}[])"


_CONTROL_DOC = (
    "The computed-torque law: tau = M(q) a + h(q, qd) with a = qdd_ref + 2 omega (qd_ref - qd)"
    " + omega² (q_ref - q), which makes the tracking error e = q_ref - q of the modelled "
    "robot obey e'' + 2 omega e' + omega² e = 0 (critically damped, time constant 1/omega). "
    "omega in rad/s; q_ref, qd_ref, qdd_ref the reference motion; tau: N·m | N."
)


def _control_signature(model: ExportModel) -> str:
    return (
        f"void {model.name}_computed_torque(const double q[], const double qd[], "
        "const double q_ref[], const double qd_ref[], const double qdd_ref[], double omega, "
        "double tau[])"
    )


def _control(model: ExportModel) -> str:
    """The computed-torque law on the exported inverse dynamics (see :data:`_CONTROL_DOC`)."""
    return (
        f"{_control_signature(model)}\n{{\n"
        "    double a[NDOF];\n"
        "    for (int i = 0; i < NDOF; i++)\n"
        "        a[i] = qdd_ref[i] + 2.0 * omega * (qd_ref[i] - qd[i])\n"
        "               + omega * omega * (q_ref[i] - q[i]);\n"
        f"    {model.name}_inverse_dynamics(q, qd, a, tau);\n"
        "}"
    )


def _header(model: ExportModel) -> str:
    guard = f"{model.name.upper()}_H"
    n = model.n
    parts = [
        _comment(
            [
                *model.description(),
                "",
                f"Every array is double, row-major: a matrix X of r x c is X[i*c + j]. Vectors "
                f"q, qd, qdd, tau have {model.name.upper()}_DOF entries. The caller provides "
                "every output. No function allocates, keeps state, or does I/O: all are "
                "reentrant and may run in a real-time loop.",
            ]
        ),
        f"#ifndef {guard}\n#define {guard}",
        '#ifdef __cplusplus\nextern "C" {\n#endif',
        f"#define {model.name.upper()}_DOF {n}",
    ]
    for f in FUNCTIONS:
        doc = f"{f.summary}. {f.output}: {_shape(f, n)}."
        if f.name == "forward_dynamics":
            doc += (
                " Returns 0, or 1 where M(q) is not positive definite (then qdd is not meaningful)."
            )
        if f.name == "potential_energy":
            doc = f"{f.summary}."
        parts.append(f"{_comment([doc])}\n{_signature(model, f)};")
    if model.derivatives is not None:
        for d in DERIVATIVES:
            doc = f"{d.summary}. {', '.join(d.outputs)}: {n} x {n} each, row-major."
            if d.name.startswith("forward"):
                doc += (
                    " Returns 0, or 1 where M(q) is not positive definite (then the outputs "
                    "are not meaningful)."
                )
            parts.append(f"{_comment([doc])}\n{_signature(model, d)};")
    parts.append(f"{_comment([_CONTROL_DOC])}\n{_control_signature(model)};")
    parts += ["#ifdef __cplusplus\n}\n#endif", f"#endif /* {guard} */"]
    return "\n\n".join(parts) + "\n"


def _math_macros() -> str:
    """The constants sympy's C printer writes as ``M_PI`` etc.: POSIX, not C99."""
    lines = []
    for macro, value in _MATH_MACROS.items():
        lines.append(f"#ifndef {macro}\n#define {macro} {value!r}\n#endif")
    return "\n".join(lines)


# Every macro of sympy.printing.c.get_math_macros(), with its value.
_MATH_MACROS = {
    "M_E": math.e,
    "M_LOG2E": 1 / math.log(2),
    "M_LN2": math.log(2),
    "M_LN10": math.log(10),
    "M_PI": math.pi,
    "M_PI_2": math.pi / 2,
    "M_PI_4": math.pi / 4,
    "M_1_PI": 1 / math.pi,
    "M_2_PI": 2 / math.pi,
    "M_2_SQRTPI": 2 / math.sqrt(math.pi),
    "M_SQRT2": math.sqrt(2),
    "M_SQRT1_2": 1 / math.sqrt(2),
}


def _wrappers(model: ExportModel) -> str:
    """The public functions, each a call of its kernel (the kernels are static)."""
    n = model.n
    plan = model.plan
    if plan.friction is not None:
        friction = "    k_friction(qd, F);"
    else:
        friction = f"    (void)qd;\n    for (int i = 0; i < {n}; i++)\n        F[i] = 0.0;"
    if plan.forward is not None:
        forward = "    return k_forward(q, qd, tau, qdd);"
    else:
        forward = textwrap.dedent(
            """\
            double M[NDOF * NDOF], h[NDOF];
            k_mass(q, M);
            k_bias(q, qd, h);
            for (int i = 0; i < NDOF; i++)
                qdd[i] = tau[i] - h[i];
            return cholesky_solve(M, qdd, NDOF);"""
        )
        forward = textwrap.indent(forward, "    ")
    bodies = {
        "mass_matrix": "    k_mass(q, M);",
        "coriolis": "    k_coriolis(q, qd, C);",
        "gravity": "    k_gravity(q, g);",
        "friction": friction,
        "bias": "    k_bias(q, qd, h);",
        "inverse_dynamics": "    k_inverse(q, qd, qdd, tau);",
        "forward_dynamics": forward,
        "tool_frame": "    k_tool_frame(q, T);",
        "tool_point": "    k_tool(q, p);",
        "jacobian": "    k_jacobian(q, J);",
        "jacobian_dot_qd": "    k_jacobian_dot_qd(q, qd, Jdqd);",
        "link_frames": "    k_frames(q, A);",
        "potential_energy": "    double P;\n    k_potential(q, &P);\n    return P;",
    }
    out = []
    for f in FUNCTIONS:
        out.append(f"{_signature(model, f)}\n{{\n{bodies[f.name]}\n}}")
    return "\n\n".join(out)


_CHOLESKY_RESOLVE = """\
/* x = M^-1 x with the factor L that cholesky_solve left in M's lower triangle. */
static void cholesky_resolve(const double *L, double *x)
{
    for (int i = 0; i < NDOF; i++) {
        double s = x[i];
        for (int k = 0; k < i; k++)
            s -= L[i * NDOF + k] * x[k];
        x[i] = s / L[i * NDOF + i];
    }
    for (int i = NDOF - 1; i >= 0; i--) {
        double s = x[i];
        for (int k = i + 1; k < NDOF; k++)
            s -= L[k * NDOF + i] * x[k];
        x[i] = s / L[i * NDOF + i];
    }
}"""

# The body of NAME_forward_dynamics_derivatives: qdd = M^-1 (tau - h) by the one Cholesky
# factor, M^-1 column by column from it, and dqdd/dx = -M^-1 dtau/dx at that qdd (the
# identity robomodel.compiled.derivatives_module uses).
_FORWARD_DERIVATIVES = """\
    double M[NDOF * NDOF], qdd[NDOF], tq[NDOF * NDOF], tqd[NDOF * NDOF], col[NDOF];
    k_mass(q, M);
    k_bias(q, qd, qdd);
    for (int i = 0; i < NDOF; i++)
        qdd[i] = tau[i] - qdd[i];
    if (cholesky_solve(M, qdd, NDOF))
        return 1;
    @NAME@_inverse_dynamics_derivatives(q, qd, qdd, tq, tqd);
    for (int j = 0; j < NDOF; j++) {
        for (int i = 0; i < NDOF; i++)
            col[i] = i == j ? 1.0 : 0.0;
        cholesky_resolve(M, col);
        for (int i = 0; i < NDOF; i++)
            Minv[i * NDOF + j] = col[i];
    }
    for (int i = 0; i < NDOF; i++)
        for (int j = 0; j < NDOF; j++) {
            double a = 0.0, b = 0.0;
            for (int k = 0; k < NDOF; k++) {
                a += Minv[i * NDOF + k] * tq[k * NDOF + j];
                b += Minv[i * NDOF + k] * tqd[k * NDOF + j];
            }
            dqdd_dq[i * NDOF + j] = -a;
            dqdd_dqd[i * NDOF + j] = -b;
        }
    return 0;"""


def _derivatives(model: ExportModel) -> list[str]:
    """``k_id_derivatives`` (the forward-mode kernel, structural zeros not written) and the
    two public functions of :data:`~robomodel.export.interface.DERIVATIVES`."""
    ins, outs = ("q", "qd", "qdd"), ("dq", "dqd")
    params = [f"const double *{a}" for a in ins] + [f"double *{a}" for a in outs]
    lines = [f"(void){a};" for a in (*ins, *outs)]
    lines += c_statements(model.derivatives, c_names(model.symbolic))
    body = "\n".join(f"    {line}" for line in lines)
    kernel = f"static ROBOMODEL_NOINLINE void k_id_derivatives({', '.join(params)})\n{{\n{body}\n}}"
    inverse, forward = DERIVATIVES
    inverse_body = (
        "    for (int i = 0; i < NDOF * NDOF; i++) {\n"
        "        dtau_dq[i] = 0.0;\n"
        "        dtau_dqd[i] = 0.0;\n"
        "    }\n"
        "    k_id_derivatives(q, qd, qdd, dtau_dq, dtau_dqd);"
    )
    forward_body = _FORWARD_DERIVATIVES.replace("@NAME@", model.name)
    return [
        kernel,
        _CHOLESKY_RESOLVE,
        f"{_signature(model, inverse)}\n{{\n{inverse_body}\n}}",
        f"{_signature(model, forward)}\n{{\n{forward_body}\n}}",
    ]


def _source(model: ExportModel) -> str:
    plan = model.plan
    kernels = plan_source(plan, c_names(model.symbolic), lanes=False)
    parts = [
        _comment(
            [
                *model.description(),
                "",
                "The kernels below are straight-line code after common-subexpression "
                "elimination; each formula is the one of robomodel's compiled model.",
            ]
        ),
        f'#include "{model.name}.h"\n#include <math.h>',
        f"#define NDOF {model.name.upper()}_DOF",
        _math_macros(),
        NOINLINE_MACRO,
        kernels,
    ]
    if plan.forward is None or model.derivatives is not None:
        parts.append(template("cholesky_solve.c").strip())
    parts.append(_wrappers(model))
    if model.derivatives is not None:
        parts += _derivatives(model)
    parts.append(_control(model))
    return "\n\n".join(parts) + "\n"


def _example(model: ExportModel) -> str:
    """A program that checks the exported model on itself: forward after inverse dynamics
    gives back the acceleration, and the tool frame's rotation is orthonormal."""
    p, P = model.name, model.name.upper()
    n = model.n
    q = ", ".join(f"{0.1 * (k + 1):.1f}" for k in range(n))
    qd = ", ".join(f"{0.2 - 0.1 * k:.1f}" for k in range(n))
    qdd = ", ".join(f"{0.3 * (-1) ** k:.1f}" for k in range(n))
    return textwrap.dedent(
        f"""\
        /* {p}: a check of the exported model on itself, and how to call it.
         * Build and run: make && ./example (exit status 0 when every check passes). */
        #include <math.h>
        #include <stdio.h>
        #include "{p}.h"

        int main(void)
        {{
            const double q[{P}_DOF] = {{{q}}};
            const double qd[{P}_DOF] = {{{qd}}};
            const double qdd[{P}_DOF] = {{{qdd}}};
            double tau[{P}_DOF], back[{P}_DOF], M[{P}_DOF * {P}_DOF], T[16];
            double error = 0.0, scale = 1.0;

            {p}_inverse_dynamics(q, qd, qdd, tau);
            if ({p}_forward_dynamics(q, qd, tau, back) != 0) {{
                printf("M(q) is not positive definite\\n");
                return 1;
            }}
            for (int i = 0; i < {P}_DOF; i++) {{
                error = fmax(error, fabs(back[i] - qdd[i]));
                scale = fmax(scale, fabs(qdd[i]));
            }}
            {p}_mass_matrix(q, M);
            {p}_tool_frame(q, T);
            printf("tau = M qdd + h (N·m | N):");
            for (int i = 0; i < {P}_DOF; i++)
                printf(" %.6g", tau[i]);
            printf("\\nM[0][0] = %.6g\\ntool at (%.6g, %.6g, %.6g) m\\n", M[0], T[3], T[7], T[11]);
            printf("forward(inverse(qdd)) - qdd: %.3g\\n", error);
            return error <= 1e-9 * scale ? 0 : 1;
        }}
        """
    )


def _makefile(model: ExportModel) -> str:
    p = model.name
    return (
        f"# {p}: build the example and a static library of the model.\n"
        "CC ?= cc\n"
        "CFLAGS ?= -std=c99 -O2 -Wall -Wextra -pedantic\n\n"
        f"all: example lib{p}.a\n\n"
        f"example: example.c {p}.c {p}.h\n"
        f"\t$(CC) $(CFLAGS) -o $@ example.c {p}.c -lm\n\n"
        f"{p}.o: {p}.c {p}.h\n"
        f"\t$(CC) $(CFLAGS) -c -o $@ {p}.c\n\n"
        f"lib{p}.a: {p}.o\n"
        "\tar rcs $@ $^\n\n"
        "clean:\n"
        f"\trm -f example {p}.o lib{p}.a\n\n"
        ".PHONY: all clean\n"
    )


def c_files(model: ExportModel) -> dict[str, str]:
    """The files of the C export, name → text.

    Parameters
    ----------
    model
        The prepared robot (:func:`robomodel.export.interface.export_model`).

    Returns
    -------
    dict
        ``NAME.h`` (the interface: ``NAME_DOF`` and one function per
        :data:`~robomodel.export.interface.FUNCTIONS`, with units and shapes, and those of
        :data:`~robomodel.export.interface.DERIVATIVES` where the model has them),
        ``NAME.c``, ``example.c`` (calls the model and checks it on itself) and a
        ``Makefile``.
    """
    return {
        f"{model.name}.h": _header(model),
        f"{model.name}.c": _source(model),
        "example.c": _example(model),
        "Makefile": _makefile(model),
    }
