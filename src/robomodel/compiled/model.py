"""The compiled numeric model: C kernels for M, C, g, h, forward and inverse dynamics, the
gripper point, Jacobian, J̇ q̇, frames and energy, for one state or a batch of states.

:func:`compile_model` derives the symbolic model, generates C
(:mod:`robomodel.compiled.codegen`), compiles it and caches the build on disk
(:mod:`robomodel.compiled.kernel_cache`), keyed by the robot's content, the source of every
module a model is built from and the package version, so a second run loads in
milliseconds without deriving anything. Where no C compiler is installed it falls back to
:class:`robomodel.numeric.lambdified_model.NumericModel` (sympy ``lambdify``) and says so once.

Every function takes arrays in SI units: one state as arrays of shape ``(n,)``, or a batch
of N states as ``(N, n)``; the result has the matching leading dimension.

Examples
--------
>>> import numpy as np
>>> from robomodel.description.robot_file import load_robot
>>> model = compile_model(load_robot("mp5"))
>>> model.forward_dynamics(np.zeros(5), np.zeros(5), np.zeros(5)).round(3)  # m/s², rad/s²
array([ 0.  ,  0.  , -9.81,  0.  ,  0.  ])
>>> model.forward_dynamics(np.zeros((1000, 5)), np.zeros((1000, 5)), np.zeros((1000, 5))).shape
(1000, 5)
"""

from __future__ import annotations

import dataclasses
import functools
import time
import warnings
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from types import ModuleType

import numpy as np
import sympy as sp

from robomodel.compiled import kernel_cache as build
from robomodel.compiled import runtime
from robomodel.compiled.build_progress import BuildProgress, rough_seconds
from robomodel.compiled.codegen import module_parts, module_source
from robomodel.compiled.fingerprint import NOT_IN_KERNELS, robot_fingerprint
from robomodel.compiled.python_kernels import PythonKernels
from robomodel.description.robot import DescriptionError, Robot
from robomodel.symbolic.lagrange import SymbolicModel, choose_simplify

__all__ = ["NOT_IN_KERNELS", "CompiledModel", "compile_model", "robot_fingerprint"]

# A compiled kernel of one, two or three arrays: one state (n,) or a batch (N, n) each.
Kernel1 = Callable[[np.ndarray], np.ndarray]
Kernel2 = Callable[[np.ndarray, np.ndarray], np.ndarray]
Kernel3 = Callable[[np.ndarray, np.ndarray, np.ndarray], np.ndarray]

_warned = False


@dataclass(frozen=True)
class BuildInfo:
    """How a compiled model came to be: ``backend`` is ``"c"`` or ``"python"``."""

    backend: str
    module: str | None
    from_cache: bool
    seconds: float
    simplify: str
    reason: str = ""


class CompiledModel:
    """Fast numbers for one robot; make one with :func:`compile_model`.

    Methods (each for one state ``(n,)`` or a batch ``(N, n)``):

    ``mass_matrix(q)`` → ``(n, n)``; ``coriolis_matrix(q, qd)`` → ``(n, n)``;
    ``gravity(q)`` → ``(n,)``; ``bias(q, qd)`` → ``h = C q̇ + g + F``, ``(n,)``;
    ``friction(qd)`` → ``F(q̇)``, ``(n,)``;
    ``forward_dynamics(q, qd, tau)`` → ``q̈``, ``(n,)``;
    ``inverse_dynamics(q, qd, qdd)`` → ``Q``, ``(n,)``;
    ``tool(q)`` → gripper point in ``O_0``, ``(3,)``, m; ``jacobian(q)`` → ``(6, n)``;
    ``jacobian_dot_qd(q, qd)`` → ``J̇ q̇``, ``(6,)``, m/s² and rad/s²;
    ``frames(q)`` → ``A_0i``, ``(n, 4, 4)``; ``energy(q, qd)`` → ``(T, P)``, ``(2,)``, J.

    The joints' drives are in the equations ``M q̈ + C q̇ + g + F = Q``: each rotor's
    inertia ``armature·gear_ratio²`` on M's diagonal (so in T too), the friction
    ``F_i = viscous_i q̇_i + coulomb_i sign(q̇_i)`` in h and the inverse and forward dynamics;
    C and g are the rigid body's.

    Forward dynamics raises ``ValueError`` where M is not positive definite. Each of these
    is defined here and is, once looked up, the compiled function itself (the robot's kernel
    bound by the runtime, :mod:`robomodel.compiled.runtime`): a call goes straight to C with
    no Python frame between, which is what makes a single call cheap (a Python method
    around it measured 6.5 % slower on mp5's forward dynamics, this 3 %).

    A model compiled with run-time ``parameters`` (:func:`compile_model`) computes at the
    values in ``parameter_values``; :meth:`at` gives the same build at other values, without
    compiling anything.

    Attributes
    ----------
    parameter_names : tuple of str
        The robot file's parameters that the kernels read at run time (empty: every number
        folded in).
    parameter_values : numpy.ndarray, shape (len(parameter_names),)
        The values this model computes at, in the robot file's units.
    """

    def __init__(
        self,
        robot: Robot,
        module: ModuleType | None,
        info: BuildInfo,
        symbolic: SymbolicModel | None = None,
        *,
        parameter_names: tuple[str, ...] = (),
        parameter_values: np.ndarray | None = None,
    ) -> None:
        self.parameter_names = tuple(parameter_names)
        self.parameter_values = np.asarray(
            [] if parameter_values is None else parameter_values, dtype=float
        ).reshape(len(self.parameter_names))
        # The robot as computed (with run-time parameters, at this model's values) is made
        # on first use: binding other values (`at`) must cost microseconds, not sympy's ms.
        self._robot: Robot | None = None if self.parameter_names else robot.resolved()
        self.n = robot.dof
        self.info = info
        self._module = module
        self._symbolic = symbolic
        self._coefficients: tuple[np.ndarray, np.ndarray] | None = None
        self._template = robot
        # The kernels: the compiled module bound to the runtime at this model's values, or
        # the Python fallback with the same methods.
        if module is not None:
            values = self.parameter_values if self.parameter_names else None
            self._kernels = runtime.bind(module, values)
        else:
            self._kernels = PythonKernels(
                symbolic or SymbolicModel(self.robot, simplify=info.simplify)
            )

    @functools.cached_property
    def mass_matrix(self) -> Kernel1:
        """``mass_matrix(q)``: M(q), kg·m² | kg: (n,) → (n, n), (N, n) → (N, n, n)."""
        return self._kernels.mass_matrix

    @functools.cached_property
    def coriolis_matrix(self) -> Kernel2:
        """``coriolis_matrix(q, qd)``: C(q, q̇) (Christoffel: C q̇ is the velocity terms of
        h), N·m·s | N·s: → (n, n) or (N, n, n)."""
        return self._kernels.coriolis_matrix

    @functools.cached_property
    def gravity(self) -> Kernel1:
        """``gravity(q)``: g(q), N·m | N: → (n,) or (N, n)."""
        return self._kernels.gravity

    @functools.cached_property
    def bias(self) -> Kernel2:
        """``bias(q, qd)``: h = C(q, q̇) q̇ + g(q) + F(q̇), N·m | N: → (n,) or (N, n)."""
        return self._kernels.bias

    @functools.cached_property
    def forward_dynamics(self) -> Kernel3:
        """``forward_dynamics(q, qd, tau)``: q̈ = M⁻¹ (τ − h), rad/s² | m/s²: → (n,) or
        (N, n); ``ValueError`` where M is not positive definite (naming the state of a
        batch)."""
        return self._kernels.forward_dynamics

    @functools.cached_property
    def inverse_dynamics(self) -> Kernel3:
        """``inverse_dynamics(q, qd, qdd)``: τ = M q̈ + h, the generalized forces Q, N·m | N:
        → (n,) or (N, n)."""
        return self._kernels.inverse_dynamics

    @functools.cached_property
    def tool(self) -> Kernel1:
        """``tool(q)``: The gripper point in O_0, m: → (3,) or (N, 3)."""
        return self._kernels.tool

    @functools.cached_property
    def jacobian(self) -> Kernel1:
        """``jacobian(q)``: The geometric Jacobian of the gripper point (rows: linear, then angular
        velocity, in O_0): → (6, n) or (N, 6, n)."""
        return self._kernels.jacobian

    @functools.cached_property
    def jacobian_dot_qd(self) -> Kernel2:
        """``jacobian_dot_qd(q, qd)``: J̇(q, q̇) q̇, the acceleration at q̈ = 0 without gravity
        in the Jacobian's rows (the tool point's, m/s², then the last link's angular one,
        rad/s², in O_0), so that ẍ = J q̈ + J̇ q̇: → (6,) or (N, 6)."""
        return self._kernels.jacobian_dot_qd

    @functools.cached_property
    def frames(self) -> Kernel1:
        """``frames(q)``: The link frames A_0i (homogeneous, m): → (n, 4, 4) or (N, n, 4, 4)."""
        return self._kernels.frames

    @functools.cached_property
    def energy(self) -> Kernel2:
        """``energy(q, qd)``: (T, P), the kinetic and potential energy, J: → (2,) or (N, 2)."""
        return self._kernels.energy

    @property
    def integrator(self) -> Callable[..., dict] | None:
        """The DOP853/RK4 integrator in C (what :func:`robomodel.studies.simulation.simulate`
        drives), or ``None`` for the Python backend."""
        return None if self._module is None else self._kernels.integrate

    @property
    def batch_integrator(self) -> Callable[..., dict] | None:
        """The integrator of many runs in one call (what
        :func:`robomodel.studies.batch.simulate_batch` drives), or ``None``."""
        return None if self._module is None else self._kernels.integrate_batch

    @property
    def module(self) -> ModuleType | None:
        """The robot's compiled module (its kernels' table), or ``None`` for Python."""
        return self._module

    @property
    def carries_friction_work(self) -> bool:
        """Whether the integrator's state carries the work of friction ``W_f`` after q, q̇
        and the drives' work ``W`` (2n + 2 entries, else 2n + 1): where the kernels were
        built with friction, also at values of run-time parameters that make it zero."""
        if self._module is not None:
            return bool(self._kernels.has_friction)
        return self.robot.has_friction

    @functools.cached_property
    def parametric_robot(self) -> Robot:
        """The robot with the run-time parameters left as symbols (resolved): what the
        kernels were built from."""
        names = self.parameter_names
        return (
            self._template.with_parameters(symbolic=names) if names else self._template
        ).resolved()

    @property
    def robot(self) -> Robot:
        """The robot this model computes (resolved; at ``parameter_values``)."""
        if self._robot is None:
            self._robot = _at_values(self._template, self.parameter_names, self.parameter_values)
        return self._robot

    def at(self, values: Mapping[str, float] | Sequence[float] | np.ndarray) -> CompiledModel:
        """The same build at other values of its run-time parameters.

        Parameters
        ----------
        values
            ``{name: value}`` (names not given keep this model's values) or one value per
            name of ``parameter_names``, in the robot file's units (m, kg, ...).

        Returns
        -------
        CompiledModel
            Sharing this model's compiled module (nothing is derived or compiled; the
            Python backend derives the numeric model at the values).

        Raises
        ------
        DescriptionError
            An unknown name, a wrong number of values or a value that is not finite (a
            ``ValueError`` too).

        Examples
        --------
        >>> import numpy as np
        >>> from robomodel.description.robot_file import load_robot
        >>> model = compile_model(load_robot("mp5"), parameters=["m5"])
        >>> heavy = model.at({"m5": 30.0})  # kg
        >>> round(float(heavy.gravity(np.zeros(5))[2] - model.gravity(np.zeros(5))[2]), 9)  # N
        98.1
        """
        names = self.parameter_names
        new = parameters_at(names, self.parameter_values, values)
        if self._module is None:  # the Python kernels derive the model at the values
            return CompiledModel(
                self._template, None, self.info, parameter_names=names, parameter_values=new
            )
        return CompiledModel(
            self._template,
            self._module,
            self.info,
            parameter_names=names,
            parameter_values=new,
        )

    def friction(self, qd: np.ndarray) -> np.ndarray:
        """The joints' friction ``F(q̇) = viscous q̇ + coulomb sign(q̇)``, N·m | N.

        Parameters
        ----------
        qd : array_like, shape (n,) or (N, n)
            Joint velocities, rad/s | m/s.

        Returns
        -------
        numpy.ndarray
            The shape of ``qd``; zeros for a robot without friction.
        """
        qd = np.asarray(qd, dtype=float)
        if qd.ndim not in (1, 2) or qd.shape[-1] != self.n:
            raise ValueError(
                f"friction: qd must have {self.n} entries per state, got shape {qd.shape}"
            )
        if self._coefficients is None:
            joints = self.robot.joints
            self._coefficients = tuple(
                np.array([float(sp.sympify(getattr(j, k))) for j in joints])
                for k in ("viscous", "coulomb")
            )
        viscous, coulomb = self._coefficients
        return viscous * qd + coulomb * np.sign(qd)

    @property
    def backend(self) -> str:
        """``"c"`` (compiled) or ``"python"`` (the lambdify fallback)."""
        return self.info.backend

    @property
    def symbolic(self) -> SymbolicModel:
        """The symbolic model (derived on demand when the build came from the cache)."""
        if self._symbolic is None:
            self._symbolic = SymbolicModel(self.robot, simplify=self.info.simplify)
        return self._symbolic

    def __repr__(self) -> str:
        src = "cache" if self.info.from_cache else f"built in {self.info.seconds:.1f} s"
        return f"<CompiledModel {self.robot.name}: {self.n} joints, {self.backend} ({src})>"


def compile_model(
    robot: Robot,
    *,
    simplify: str = "auto",
    cache: bool = True,
    backend: str = "auto",
    progress: bool | None = None,
    parameters: Sequence[str] = (),
    symbolic: SymbolicModel | None = None,
) -> CompiledModel:
    """Compile ``robot``'s model (or load it from the cache).

    Parameters
    ----------
    robot
        A description with every parameter numeric.
    simplify : {"auto", "fourier", "none"}
        The symbolic form the kernels start from (see :class:`SymbolicModel`); ``"auto"``
        picks by :func:`robomodel.symbolic.lagrange.choose_simplify`.
    cache
        Reuse and store builds in :func:`robomodel.compiled.kernel_cache.cache_dir`; ``False``
        always builds afresh (into the cache folder, under the same name).
    backend : {"auto", "c", "python"}
        ``"c"`` fails if there is no working compiler; ``"auto"`` falls back to Python.
    progress
        Say on stderr what a build is doing (deriving and generating, compiling; a 6-7 axis
        arm takes seconds); ``None`` (default) says it when stderr is a terminal. A model
        loaded from the cache says nothing.
    parameters
        Names of the robot file's parameters to leave as run-time inputs of the kernels:
        one build then serves every value of them (:meth:`CompiledModel.at`), the other
        numbers still folded in. The model computes at the file's values until told
        others. Forward dynamics then goes by M, h and a Cholesky solve (the
        articulated-body algorithm folds its constants as numbers).
    symbolic
        The symbolic model of ``robot`` that the caller has derived already (a study that
        prints it, then simulates): a build starts from it instead of deriving again, and
        the entry is the one of its form (``simplify`` is not used). Not with
        ``parameters``.

    Raises
    ------
    ValueError
        The robot still has symbolic parameters (other than ``parameters``), an unknown
        option, or an unknown or repeated parameter name.
    robomodel.compiled.kernel_cache.BuildError
        ``backend="c"`` and no compiler works.
    """
    if backend not in ("auto", "c", "python"):
        raise ValueError(f"backend must be 'auto', 'c' or 'python', not {backend!r}")
    if simplify not in ("auto", "fourier", "none"):
        raise ValueError(f"simplify must be 'auto', 'fourier' or 'none', not {simplify!r}")
    names = tuple(parameters)
    template, values = _runtime_template(robot, names)
    resolved = template.resolved()
    symbols = tuple(sp.Symbol(k, real=True) for k in names)
    resolved.require_numeric(names)
    bound = {"parameter_names": names, "parameter_values": values}
    fingerprint = robot_fingerprint(resolved) + f"\nrun-time parameters {list(names)}"
    if symbolic is not None:
        if names:
            raise ValueError("symbolic: a model derived with run-time parameters is not taken")
        if robot_fingerprint(symbolic.robot) != robot_fingerprint(resolved):
            raise ValueError(f"symbolic: that is the model of another robot than {robot.name}")
        simplify = symbolic.simplify
    if backend == "python":
        mode = choose_simplify(resolved) if simplify == "auto" else simplify
        info = BuildInfo("python", None, False, 0.0, mode, "asked for")
        if symbolic is None and not names:
            symbolic = SymbolicModel(resolved, simplify=simplify)
        return CompiledModel(template, None, info, symbolic, **bound)
    # One robot, one build: an entry is keyed by the form it was built in, whoever asked.
    # "auto" finds its entry through an alias written when it was decided, so a cached load
    # decides nothing; a caller that names the form "auto" chose finds the same entry.
    say = BuildProgress(progress)
    # Built once per version: where it is not in the cache yet, it compiles in the
    # background while the kernels are derived (the model is waited for before binding).
    runtime_building = runtime.start_build()  # said in the build's first line
    request = _Request(template, fingerprint, simplify, symbols, backend, bound, say, symbolic)
    if cache:
        found = request.cached()
        if found is not None:
            return request.loaded(*found, runtime_building)
    return request.build(cache, runtime_building)


@dataclass
class _Request:
    """One call of :func:`compile_model` past its checks: where its entry is, and how it is
    loaded or built."""

    template: Robot
    fingerprint: str
    simplify: str
    symbols: tuple[sp.Symbol, ...]
    backend: str
    bound: dict
    say: BuildProgress
    derived: SymbolicModel | None = None  # the caller's, where it derived the model already

    def module_name(self, form: str) -> str:
        """The cache entry (``form`` "fourier" or "none") or alias (``"auto"``)."""
        return f"_robomodel_{build.content_key('kernels', form, self.fingerprint)}"

    def cached(self) -> tuple[str, ModuleType] | None:
        """The entry's name and module where the cache has it, else ``None``."""
        name = self.module_name(self.simplify)
        if self.simplify == "auto":
            target = build.alias_target(name)
            if target is None:
                return None
            name = target
        module = build.cached_module(name)
        return None if module is None else (name, module)

    def loaded(self, name: str, module: ModuleType, runtime_building: bool) -> CompiledModel:
        """The model of a cached entry (waiting for the runtime, said where it is built)."""
        mode = build.cached_metadata(name).get("simplify", self.simplify)
        if mode not in ("fourier", "none"):  # an entry without its metadata: decide again
            mode = choose_simplify(self.template.resolved())
        info = BuildInfo("c", name, True, 0.0, mode)
        if not runtime_building:
            return _bound(self.template, module, info, None, self.bound, self.backend)
        start = time.perf_counter()
        self.say.start("building robomodel's runtime (integrator, bindings; once per version)")
        model = _bound(self.template, module, info, None, self.bound, self.backend)
        self.say.end(f"runtime built in {time.perf_counter() - start:.1f} s")
        return model

    def build(self, cache: bool, runtime_building: bool) -> CompiledModel:
        """Derive the model, then load the entry of the form it took where the cache has it
        (asked for "auto" after another caller named that form), else generate and compile;
        ``simplify="auto"`` keeps an alias to the entry for the next call."""
        resolved, names = self.template.resolved(), self.bound["parameter_names"]
        start = time.perf_counter()
        runtime_text = f", run-time parameters {', '.join(names)}" if names else ""
        estimate = rough_seconds(resolved.dof, build.cache_entries())
        also = " and robomodel's runtime (once per version)" if runtime_building else ""
        self.say.start(
            f"building the kernels of {resolved.name} ({resolved.dof} joints{runtime_text})"
            f"{also}: a first build takes about {estimate:.0f} s; deriving the model"
        )
        symbolic = self.derived or SymbolicModel(resolved, simplify=self.simplify)
        mode = symbolic.simplify
        form = "canonical" if mode == "fourier" else "general"
        self.say.stage(f"{form} form: {symbolic.form_reason}")
        name = self.module_name(mode)
        keep = None if names else symbolic
        module = build.cached_module(name) if cache else None
        if module is not None:  # built before under the name of its form
            info = BuildInfo("c", name, True, time.perf_counter() - start, mode)
        else:
            try:
                module = self.compile(symbolic, name, start)
            except build.BuildError as exc:
                if self.backend == "c":
                    raise
                info = BuildInfo("python", None, False, time.perf_counter() - start, mode)
                return _python_fallback(exc, self.template, info, keep, self.bound)
            info = BuildInfo("c", name, False, time.perf_counter() - start, mode)
        if self.simplify == "auto" and cache:
            build.write_alias(self.module_name("auto"), name)
        model = _bound(self.template, module, info, keep, self.bound, self.backend)
        took = time.perf_counter() - start
        self.say.end(
            f"the kernels of {resolved.name} were built before in this form (decided in "
            f"{took:.1f} s; the next run decides nothing)"
            if info.from_cache
            else f"built the kernels of {resolved.name} in {took:.1f} s; kept in the cache"
        )
        return model

    def compile(self, symbolic: SymbolicModel, name: str, start: float) -> ModuleType:
        """Generate and compile the kernels of ``symbolic`` into the entry ``name``."""
        resolved, names = symbolic.robot, self.bound["parameter_names"]
        source = module_source(symbolic, name, parameters=self.symbols)
        self.say.stage(
            f"compiling {len(source) / 1024:.0f} KiB of C "
            f"({time.perf_counter() - start:.1f} s so far)"
        )
        return build.build_module(
            name,
            source,
            parts=module_parts(source),
            info={
                "robot": resolved.name,
                "dof": resolved.dof,
                "simplify": symbolic.simplify,
                "parameters": list(names),
                # with "seconds" (the compiler's): what the next first build of a robot
                # this size is estimated from
                "derive_seconds": time.perf_counter() - start,
                "built_at": time.time(),
            },
        )


def _bound(
    template: Robot,
    module: ModuleType,
    info: BuildInfo,
    symbolic: SymbolicModel | None,
    bound: dict,
    backend: str,
) -> CompiledModel:
    """The model of the kernels ``module`` once the runtime is there (waiting for its
    build); the Python kernels where it cannot be built and ``backend`` allows."""
    try:
        runtime.runtime_module()
    except build.BuildError as exc:
        if backend == "c":
            raise
        fallback = dataclasses.replace(info, backend="python", module=None, from_cache=False)
        return _python_fallback(exc, template, fallback, symbolic, bound)
    return CompiledModel(template, module, info, symbolic, **bound)


def _python_fallback(
    error: build.BuildError,
    template: Robot,
    info: BuildInfo,
    symbolic: SymbolicModel | None,
    bound: dict,
) -> CompiledModel:
    """The Python kernels where no C build works, said once per process."""
    global _warned
    if not _warned:
        warnings.warn(
            f"{str(error).splitlines()[0]}; using the slower Python kernels (sympy lambdify)",
            RuntimeWarning,
            stacklevel=3,
        )
        _warned = True
    info = dataclasses.replace(info, reason=str(error))
    return CompiledModel(template, None, info, symbolic, **bound)


def parameters_at(
    names: Sequence[str],
    current: np.ndarray,
    values: Mapping[str, float] | Sequence[float] | np.ndarray,
) -> np.ndarray:
    """The run-time parameters ``names`` at ``values``: ``{name: value}`` (names not given
    keep ``current``) or one value per name, each finite (the robot file's units).

    Raises
    ------
    DescriptionError
        An unknown name, a wrong number of values or a value that is not finite.
    """
    if isinstance(values, Mapping):
        unknown = [k for k in values if k not in names]
        if unknown:
            known = ", ".join(names) or "none"
            raise DescriptionError(
                f"no run-time parameter '{unknown[0]}' (this build has: {known})"
            )
        new = np.array([float(values.get(k, v)) for k, v in zip(names, current, strict=True)])
    else:
        new = np.asarray(values, dtype=float).reshape(-1)
        if new.size != len(names):
            raise DescriptionError(
                f"expected {len(names)} values ({', '.join(names)}), got {new.size}"
            )
    if not np.all(np.isfinite(new)):
        raise DescriptionError(f"run-time parameters must be finite, got {new.tolist()}")
    return new


def _runtime_template(robot: Robot, names: tuple[str, ...]) -> tuple[Robot, np.ndarray]:
    """``robot`` with the run-time parameters ``names`` made symbolic, and their values
    (:meth:`~robomodel.description.robot.Robot.runtime_parameters`)."""
    if not names:
        return robot, np.zeros(0)
    template, values = robot.runtime_parameters(names)
    return template, np.array(values)


def _at_values(robot: Robot, names: tuple[str, ...], values: np.ndarray) -> Robot:
    """``robot`` (resolved) with the parameters ``names`` set to ``values``."""
    if not names:
        return robot.resolved()
    exact = {k: sp.Float(float(v)) for k, v in zip(names, values, strict=True)}
    return robot.with_parameters(values=exact).resolved()
