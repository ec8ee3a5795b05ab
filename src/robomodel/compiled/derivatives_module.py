"""Exact derivatives of the dynamics compiled to C: one state or a batch per call.

:func:`compile_derivatives` prints the symbolic derivatives of the recursive Newton–Euler
pass (:mod:`robomodel.symbolic.spatial_derivatives`: composite bodies and one spatial force
per pair of joints, common subexpressions eliminated) as four C kernels — ``∂τ/∂q`` with
``∂τ/∂q̇``, ``∂g/∂q``, M's lower triangle (the composite-rigid-body algorithm) and the bias
own through the kernel cache (keyed like the models: the robot, the package's source, the
compiler; never part of a model's ordinary build) and returns a
:class:`CompiledDerivatives`. Forward dynamics' derivatives follow from the identity
``∂q̈/∂x = −M⁻¹ ∂τ/∂x`` at ``q̈ = M⁻¹ (τ − h)``: one Cholesky factor of M gives ``q̈``,
``M⁻¹`` and both products, in the same C call, with no second pass.

Conventions: row i is output i, column j input j; units are those of the quotient (N·m/rad,
N·m·s/rad, 1/s² ... by the joints' kinds). Viscous friction is on ``∂τ/∂q̇``'s diagonal;
Coulomb friction ``c·sign(q̇)`` contributes 0 (its derivative away from ``q̇ = 0``; at 0 it
has none, and 0 is taken). Where no C compiler works the same kernels are evaluated in
Python (the same numbers, slower).

Examples
--------
>>> import numpy as np
>>> from robomodel.description.robot_file import load_robot
>>> d = compile_derivatives(load_robot("pendulum2"))
>>> dtau_dq, dtau_dqd = d.inverse_dynamics_derivatives(np.zeros(2), np.zeros(2), np.zeros(2))
>>> dtau_dq.shape, bool(np.allclose(dtau_dqd, 0))
((2, 2), True)
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np
import sympy as sp
from sympy.printing.pycode import PythonCodePrinter

from robomodel.compiled import kernel_cache
from robomodel.compiled.build_progress import BuildProgress
from robomodel.compiled.codegen import c_statements, template
from robomodel.compiled.kernel_plan import Kernel
from robomodel.compiled.model import parameters_at, robot_fingerprint
from robomodel.core.errors import Error
from robomodel.description.robot import Robot
from robomodel.symbolic import composite_bodies, newton_euler, spatial_derivatives

__all__ = ["CompiledDerivatives", "SingularMassMatrix", "compile_derivatives", "derivatives_of"]

_modules: dict[str, Any] = {}

# The C kernels: name, arguments (inputs, then output arrays).
_SIGNATURES = {
    "k_id_derivatives": (("q", "qd", "qdd"), ("dq", "dqd")),
    "k_gravity_derivative": (("q",), ("dq",)),
    "k_mass": (("q",), ("out",)),
    "k_bias": (("q", "qd"), ("out",)),
}
# Each array's length per state (C macros of the template): a matrix, or a vector.
_SIZES = {"dq": "NN", "dqd": "NN"}
_SIZES_OF = {"k_mass": {"out": "NN"}}


class SingularMassMatrix(Error, ValueError):
    """The mass matrix is not positive definite at a state: no accelerations, no
    derivatives of them (a massless link at the tip, or numbers beyond a physical robot)."""


def kernels(robot: Robot) -> dict[str, Kernel]:
    """The four kernels of :data:`_SIGNATURES` for ``robot`` (resolved, numeric), as
    :class:`~robomodel.compiled.kernel_plan.Kernel` objects any code generator can print.

    ``∂τ/∂q``, ``∂τ/∂q̇`` and ``∂g/∂q`` come from the composite formulas of
    :mod:`robomodel.symbolic.spatial_derivatives`, M from the composite-rigid-body algorithm
    and h from a Newton–Euler pass. Forward mode through the pass
    (:mod:`robomodel.symbolic.derivatives`) is the tests' second algorithm, not a candidate:
    it is about twice the operations on every robot measured (mp5 913 against 511, PUMA 560
    5 496 against 2 867, the Panda 9 517 against 4 077, a random 7-link arm 10 106 against
    5 049), and deriving both to count them would double the build.
    """
    n = robot.dof
    ident = spatial_derivatives.inverse_dynamics_derivatives(robot, prefix="_d")
    zero = [0] * n
    gravity = spatial_derivatives.inverse_dynamics_derivatives(
        robot, qd=zero, qdd=zero, friction=False, prefix="_dg"
    )
    mass = composite_bodies.mass_matrix(robot, prefix="_dm")
    # M's lower triangle, which is all cholesky_solve reads: M_kj = M_jk of the upper one.
    lower = [(("out", k * n + j), e) for (j, k), e in mass.upper if e != 0]
    bias = newton_euler.inverse_dynamics(robot, qdd=zero, prefix="_h")
    return {
        "k_id_derivatives": Kernel(
            ident.outputs("q", "dq") + ident.outputs("qd", "dqd"), ident.definitions, regroup=False
        ),
        "k_gravity_derivative": Kernel(
            gravity.outputs("q", "dq"), gravity.definitions, regroup=False
        ),
        "k_mass": Kernel(lower, mass.definitions, regroup=False),
        "k_bias": Kernel(
            [(("out", i), e) for i, e in enumerate(bias.tau) if e != 0],
            bias.definitions,
            regroup=False,
        ),
    }


def _names(robot: Robot, parameters: Sequence[str] = ()) -> dict[sp.Symbol, str]:
    names = {sp.Symbol(p, real=True): f"param[{k}]" for k, p in enumerate(parameters)}
    names.update({s: f"q[{i}]" for i, s in enumerate(robot.q)})
    names.update({s: f"qd[{i}]" for i, s in enumerate(robot.qd)})
    names.update({s: f"qdd[{i}]" for i, s in enumerate(robot.qdd)})
    return names


def _c_function(name: str, kernel: Kernel, names: dict[sp.Symbol, str]) -> str:
    ins, outs = _SIGNATURES[name]
    params = [f"const double *{a}" for a in ins] + [f"double *{a}" for a in outs]
    lines = [f"(void){a};" for a in (*ins, *outs)] + c_statements(kernel, names)
    body = "\n".join(f"    {line}" for line in lines)
    return f"static ROBOMODEL_NOINLINE void {name}({', '.join(params)})\n{{\n{body}\n}}"


def _lanes_function(
    name: str,
    kernel: Kernel,
    names: dict[sp.Symbol, str],
    parameters: Sequence[str],
    q: Sequence[sp.Symbol],
) -> str:
    """``{name}_lanes``: the kernel on LANES states at once, every array one ``lanes_t`` per
    entry (one AVX2 register where the CPU has it: see ``ROBOMODEL_LANES_TARGETS`` in
    ``csrc/derivatives.c``), lane by lane, so that each state's results are the scalar
    kernel's bit for bit. The sines and cosines of the joint positions come from the
    caller (``sq``, ``cq``): forward dynamics' derivatives call three kernels at one q."""
    ins, outs = _SIGNATURES[name]
    size = {**_SIZES, **_SIZES_OF.get(name, {})}
    params = [f"const lanes_t *{a}" for a in ins] + ["const lanes_t *sq", "const lanes_t *cq"]
    params += [f"lanes_t *{a}" for a in outs]
    lines = [f"(void){a};" for a in (*ins, "sq", "cq")]
    lines += [f"memset({a}, 0, sizeof(lanes_t) * {size.get(a, 'NDOF')});" for a in outs]
    scalars = [sp.Symbol(p, real=True) for p in parameters]  # one value for every lane
    trig = {sp.sin(x): f"sq[{i}]" for i, x in enumerate(q)}
    trig.update({sp.cos(x): f"cq[{i}]" for i, x in enumerate(q)})
    lines += c_statements(kernel, names, lanes=True, scalars=scalars, trig=trig)
    body = "\n".join(f"    {line}" for line in lines)
    return (
        f"static ROBOMODEL_NOINLINE ROBOMODEL_LANES_TARGETS void {name}_lanes"
        f"({', '.join(params)})\n{{\n{body}\n}}"
    )


def _typed(text: str, kind: str, suffix: str, targets: str) -> str:
    """``csrc/derivatives_solve.c`` for one number type (see its head)."""
    return text.replace("@T@", kind).replace("@S@", suffix).replace("@TARGETS@", targets)


def _source(robot: Robot, name: str, plan: dict[str, Kernel], parameters: Sequence[str]) -> str:
    names = _names(robot, parameters)
    functions = [_c_function(k, plan[k], names) for k in _SIGNATURES]
    functions += [_lanes_function(k, plan[k], names, parameters, robot.q) for k in _SIGNATURES]
    solve = template("derivatives_solve.c")
    return (
        template("derivatives.c")
        .replace("@LANES@", template("lanes.h"))
        .replace("@NDOF@", str(robot.dof))
        .replace("@NPARAM@", str(len(parameters)))
        .replace("@KERNELS@", "\n\n".join(functions))
        .replace("@SOLVE@", _typed(solve, "double", "", ""))
        .replace("@SOLVE_LANES@", _typed(solve, "lanes_t", "_lanes", "ROBOMODEL_LANES_TARGETS"))
        .replace("@MODULE@", name)
    )


class _PythonPrinter(PythonCodePrinter):
    def __init__(self, names: dict[sp.Symbol, str]) -> None:
        super().__init__({"fully_qualified_modules": False, "strict": False})
        self._names = names

    def _print_Symbol(self, expr: sp.Symbol) -> str:
        return self._names.get(expr) or Kernel.local_name(expr)

    def _print_sign(self, expr: sp.Expr) -> str:
        x = self._print(expr.args[0])
        return f"(0.0 if {x} == 0 else copysign(1.0, {x}))"


def _python_function(
    name: str, kernel: Kernel, names: dict[sp.Symbol, str], param: list[float]
) -> Callable:
    """The kernel as a Python function of the same arguments (the fallback)."""
    ins, outs = _SIGNATURES[name]
    printer = _PythonPrinter(names)
    lines = [f"def {name}({', '.join((*ins, *outs))}):"]
    lines += [f"    {Kernel.local_name(s)} = {printer.doprint(v)}" for s, v in kernel.assignments]
    lines += [
        f"    {a}[{i}] = {printer.doprint(e)}"
        for (a, i), e in zip(kernel.targets, kernel.outputs, strict=True)
    ]
    scope = {k: getattr(math, k) for k in ("cos", "sin", "sqrt", "copysign")}
    scope["param"] = param
    exec(compile("\n".join(lines), f"<{name}>", "exec"), scope)  # noqa: S102 - our own text
    return scope[name]


class _PythonModule:
    """The C module's three calls in Python, from the same kernels (no compiler)."""

    def __init__(self, robot: Robot, plan: dict[str, Kernel], parameters: Sequence[str]) -> None:
        names = _names(robot, parameters)
        self.n = robot.dof
        self.param = [0.0] * len(parameters)  # what the kernels read as param[k]
        self.k = {k: _python_function(k, plan[k], names, self.param) for k in _SIGNATURES}

    def set_parameters(self, values) -> None:
        self.param[:] = [float(v) for v in values]

    def _batch(self, fn: Callable, what: str, labels: Sequence[str], *args) -> Any:
        arrays = [np.asarray(a, dtype=float) for a in args]
        for label, a in zip(labels, arrays, strict=True):
            if a.ndim not in (1, 2) or a.shape[-1] != self.n or a.shape != arrays[0].shape:
                raise ValueError(
                    f"{what}: {label} must have shape ({self.n},) or (N, {self.n}) like {labels[0]}"
                )
        if arrays[0].ndim == 1:
            return fn(*arrays)
        results = []
        for i, row in enumerate(zip(*arrays, strict=True)):
            try:
                results.append(fn(*row))
            except ValueError:
                raise ValueError(
                    f"{what}: the mass matrix is not positive definite at state {i}"
                ) from None
        if isinstance(results[0], tuple):
            return tuple(np.array(r) for r in zip(*results, strict=True))
        return np.array(results)

    def _id(self, q, qd, qdd):
        dq, dqd = np.zeros(self.n * self.n), np.zeros(self.n * self.n)
        self.k["k_id_derivatives"](q, qd, qdd, dq, dqd)
        return dq.reshape(self.n, self.n), dqd.reshape(self.n, self.n)

    def _fd(self, q, qd, tau):
        n = self.n
        m, h = np.zeros(n * n), np.zeros(n)
        self.k["k_mass"](q, m)
        self.k["k_bias"](q, qd, h)
        m = np.tril(m.reshape(n, n))
        m = m + np.tril(m, -1).T
        try:
            factor = np.linalg.cholesky(m)
        except np.linalg.LinAlgError:
            raise ValueError(
                "forward_dynamics_derivatives: the mass matrix is not positive definite at "
                "this state"
            ) from None
        inverse = np.linalg.inv(factor)
        minv = inverse.T @ inverse
        dq, dqd = self._id(q, qd, minv @ (tau - h))
        return -minv @ dq, -minv @ dqd, minv

    def _g(self, q):
        dq = np.zeros(self.n * self.n)
        self.k["k_gravity_derivative"](q, dq)
        return dq.reshape(self.n, self.n)

    def inverse_dynamics_derivatives(self, q, qd, qdd):
        what = "inverse_dynamics_derivatives"
        return self._batch(self._id, what, ("q", "qd", "qdd"), q, qd, qdd)

    def forward_dynamics_derivatives(self, q, qd, tau):
        what = "forward_dynamics_derivatives"
        return self._batch(self._fd, what, ("q", "qd", "tau"), q, qd, tau)

    def gravity_derivative(self, q):
        return self._batch(self._g, "gravity_derivative", ("q",), q)


class CompiledDerivatives:
    """The exact derivatives of one robot's dynamics, compiled (see the module).

    Every method takes one state, arrays of shape (n,), or a batch, (N, n), and returns
    (n, n) matrices, or (N, n, n) for a batch; row i is output i, column j input j.

    Attributes
    ----------
    parametric_robot : Robot
        The resolved description the kernels were built from, its run-time parameters
        left as symbols.
    n : int
        Joints.
    backend : {"c", "python"}
        ``"python"`` where no compiler worked (the same kernels evaluated in Python).
    parameter_names : tuple of str
        The run-time parameters (empty where every number is folded in).
    parameter_values : numpy.ndarray
        Their values in this object, one per name (the robot file's units).
    viscous : numpy.ndarray, (n,)
        Each joint's viscous friction coefficient, the diagonal that friction adds to
        ``∂τ/∂q̇`` (N·m·s/rad | N·s/m): what a caller subtracts for the rigid bodies alone.
    """

    def __init__(
        self,
        robot: Robot,
        module: Any,
        parameter_names: Sequence[str] = (),
        parameter_values: Sequence[float] = (),
    ) -> None:
        self.parametric_robot = robot
        self.n = robot.dof
        self._module = module
        self.backend = "python" if isinstance(module, _PythonModule) else "c"
        self.parameter_names = tuple(parameter_names)
        self.parameter_values = np.array(parameter_values, dtype=float).reshape(-1)
        values = self._values()
        self.viscous = np.array(
            [float(sp.sympify(j.viscous).xreplace(values)) for j in robot.joints]
        )

    def _values(self) -> dict[sp.Symbol, sp.Float]:
        return {
            sp.Symbol(k, real=True): sp.Float(float(v))
            for k, v in zip(self.parameter_names, self.parameter_values, strict=True)
        }

    @property
    def robot(self) -> Robot:
        """The robot these derivatives are of (resolved; at ``parameter_values``)."""
        values = self._values()
        if not values:
            return self.parametric_robot
        return self.parametric_robot.with_parameters(
            values={str(k): v for k, v in values.items()}
        ).resolved()

    def at(self, values: Mapping[str, float] | Sequence[float] | np.ndarray) -> CompiledDerivatives:
        """The same build at other values of its run-time parameters: ``{name: value}``
        (names not given keep these values) or one value per name of ``parameter_names``,
        in the robot file's units. Nothing is derived or compiled.

        Raises
        ------
        DescriptionError
            A name that is no run-time parameter, the wrong number of values, or a value
            that is not a finite number.
        """
        out = parameters_at(self.parameter_names, self.parameter_values, values)
        return CompiledDerivatives(self.parametric_robot, self._module, self.parameter_names, out)

    def _ready(self) -> Any:
        """The module, its run-time parameters set to this object's values (they are per
        thread in C: one object's calls never see another's values)."""
        if self.parameter_names:
            self._module.set_parameters(self.parameter_values)
        return self._module

    def inverse_dynamics_derivatives(self, q, qd, qdd) -> tuple[np.ndarray, np.ndarray]:
        """``(∂τ/∂q, ∂τ/∂q̇)`` at ``(q, q̇, q̈)`` (rad | m, rad/s | m/s, rad/s² | m/s²);
        ``∂τ/∂q̈`` is M."""
        return self._ready().inverse_dynamics_derivatives(q, qd, qdd)

    def forward_dynamics_derivatives(self, q, qd, tau) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(∂q̈/∂q, ∂q̈/∂q̇, ∂q̈/∂τ = M⁻¹)`` at ``q̈ = FD(q, q̇, τ)`` (τ in N·m | N).

        Raises
        ------
        SingularMassMatrix
            M is not positive definite at the state (the message names a batch's state).
        """
        try:
            return self._ready().forward_dynamics_derivatives(q, qd, tau)
        except ValueError as exc:
            if "positive definite" not in str(exc):
                raise
            raise SingularMassMatrix(str(exc)) from None

    def gravity_derivative(self, q) -> np.ndarray:
        """``∂g/∂q`` at ``q`` (N·m/rad | N/m ...): symmetric, the Hessian of the potential."""
        return self._ready().gravity_derivative(q)


def compile_derivatives(
    robot: Robot, *, parameters: Sequence[str] = (), progress: bool | None = None
) -> CompiledDerivatives:
    """The compiled derivatives of ``robot`` (built once, then from the kernel cache).

    They are a build of their own, never part of :func:`~robomodel.compiled.model.compile_model`'s:
    a 7-axis arm's derivatives take seconds to derive and compile, which only a caller
    that asks for them pays.

    Parameters
    ----------
    robot
        A description with every parameter numeric, but ``parameters``.
    parameters
        Parameters of the robot (names) that the kernels read at run time, as
        ``compile_model(robot, parameters=...)``'s do: one build serves every value of them
        (:meth:`CompiledDerivatives.at`); the result starts at the file's values.
    progress
        What a build says on stderr (:class:`~robomodel.compiled.build_progress.BuildProgress`:
        ``None`` one line at its start and one at its end off a terminal, every stage on
        one; ``False`` nothing). A cached load says nothing.

    Raises
    ------
    DescriptionError
        A parameter of the robot other than ``parameters`` is still symbolic, or one of
        ``parameters`` is not a parameter with a numeric value (named twice, unknown).
    """
    names = tuple(parameters)
    template, values = robot.runtime_parameters(names) if names else (robot, [])
    return _compiled(template.resolved(), names, values, progress)


def derivatives_of(model: Any, *, progress: bool | None = None) -> CompiledDerivatives:
    """The compiled derivatives of a :class:`~robomodel.compiled.model.CompiledModel`'s
    robot, with the model's run-time parameters as theirs and at its values: one build
    serves every value a sweep gives them, as the model's does."""
    names = tuple(model.parameter_names)
    if not names:
        return compile_derivatives(model.robot, progress=progress)
    return _compiled(model.parametric_robot, names, model.parameter_values, progress)


def _compiled(
    resolved: Robot, names: tuple[str, ...], values: Sequence[float], progress: bool | None
) -> CompiledDerivatives:
    """The derivatives of ``resolved`` with ``names`` left symbolic, at ``values``."""
    resolved.require_numeric(names)
    key = kernel_cache.content_key("derivatives", robot_fingerprint(resolved), *names)
    name = f"_robomodel_derivatives_{key}"
    if name not in _modules:
        module = kernel_cache.cached_module(name)
        if module is None:
            module = _build(resolved, name, names, BuildProgress(progress))
        _modules[name] = module
    return CompiledDerivatives(resolved, _modules[name], names, values)


def _build(robot: Robot, name: str, parameters: tuple[str, ...], say: BuildProgress) -> Any:
    """Derive, print and compile the derivatives (the Python kernels where no compiler
    works)."""
    start = time.perf_counter()
    say.start(f"building the derivatives of {robot.name} ({robot.dof} joints)")
    say.stage("deriving ∂τ/∂q, ∂τ/∂q̇ and ∂g/∂q by composite bodies, M and h")
    plan = kernels(robot)
    derive = time.perf_counter() - start
    say.stage(f"compiling the C ({derive:.1f} s so far)")
    info = {"robot": robot.name, "derivatives": True, "derive_seconds": derive}
    try:
        source = _source(robot, name, plan, parameters)
        module = kernel_cache.build_module(name, source, info=info)
    except kernel_cache.BuildError as exc:
        say.stage(f"no C build ({exc}): the same kernels in Python")
        module = _PythonModule(robot, plan, parameters)
    say.end(f"built the derivatives of {robot.name} in {time.perf_counter() - start:.1f} s")
    return module
