"""The runtime: what every compiled robot shares, built once per robomodel version.

A robot's extension module holds only its generated kernels and one table of them
(``csrc/kernel_table.h``: the joints, the run-time parameters, flags such as friction, and a
pointer per kernel), published as the capsule ``kernels``. Everything that does not depend on
the robot — the bindings that call a kernel on one state or a batch, the DOP853 / RK4
integrator with its guardrails, friction modes and dense output, the batch driver — is this
one module, compiled from ``csrc/runtime*.c`` the first time it is needed and kept in the
kernel cache beside the robots' entries (:mod:`robomodel.compiled.kernel_cache`). Its cache
key is its own source, the package version, Python's ABI, numpy and the compiler flags: an
edit of the derivation or of a robot leaves it alone.

:func:`bind` joins the two: a ``Kernels`` object whose methods are the compiled functions
(``mass_matrix``, ..., ``energy``, ``integrate``, ``integrate_batch``), computing at the
run-time parameters it was bound with.

Examples
--------
>>> import numpy as np
>>> from robomodel.compiled.model import compile_model
>>> from robomodel.description.robot_file import load_robot
>>> model = compile_model(load_robot("mp5"))
>>> kernels = bind(model.module)
>>> kernels.ndof, kernels.ny  # joints; the integrator's state q, q', W
(5, 11)
>>> kernels.gravity(np.zeros(5)).round(2)  # N·m | N
array([  0. ,   0. , 686.7,   0. ,   0. ])
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from types import ModuleType
from typing import Any

import numpy as np

from robomodel.compiled import kernel_cache as build
from robomodel.compiled.codegen import runtime_source

__all__ = [
    "RUNTIME_FLAGS",
    "RUNTIME_PREFIX",
    "bind",
    "reachability",
    "runtime_module",
    "start_build",
]

RUNTIME_PREFIX = "_robomodel_runtime_"
# -O3, where the kernels take -O2: the runtime's loops run over sizes known only at run time
# (the state's width), which -O3 unrolls and vectorizes across entries, each entry's sum in
# its order (bitwise the -O2 results); and its few-entry copies stay loops instead of calls
# of the library's memcpy (-fno-tree-loop-distribute-patterns). With both, mp5's constant-force
# 10 s simulation takes 3-6 % more than the per-robot integrator it replaces (11 % at -O2,
# with memcpy), for 0.3 s more of a build done once per version. No -ffast-math.
RUNTIME_FLAGS = [
    "-O3",
    "-fno-tree-loop-distribute-patterns",
    *(f for f in build.FLAGS if f != "-O2"),
]
_MARKER = "@RUNTIME_MODULE@"  # the module's name in the text that makes its key


_loaded: ModuleType | None = None  # one runtime per process, whichever folder it came from
_building: threading.Thread | None = None  # its build, where one runs in the background
_failure: BaseException | None = None  # how that build failed
_lock = threading.Lock()


def _name() -> str:
    """The runtime's module name: its key is the source itself (with a placeholder for its
    own name) and its flags, so only an edit of the runtime's C or of the integrator's enums
    builds it again."""
    key = build.content_key("runtime", runtime_source(_MARKER), *RUNTIME_FLAGS, sources=False)
    return f"{RUNTIME_PREFIX}{key}"


def start_build(progress: Callable[[str], None] | None = None) -> bool:
    """Load the runtime from the cache, or start building it in a background thread, and
    return at once: a robot's first build derives its model (Python, one core) while the
    runtime compiles (the compiler, another), and :func:`runtime_module` waits for it.

    Parameters
    ----------
    progress
        Told, in one line, when the build starts.

    Returns
    -------
    bool
        Whether this call started a build (``False``: loaded, or already building).
    """
    global _loaded, _building, _failure
    with _lock:
        if _loaded is not None or _building is not None:
            return False
        name = _name()
        _loaded = build.cached_module(name)
        if _loaded is not None:
            return False
        if progress is not None:
            progress("building robomodel's runtime (integrator, bindings; once per version)")
        _failure = None

        def run() -> None:
            global _loaded, _failure
            try:
                _loaded = build.build_module(
                    name, runtime_source(name), info={"runtime": True}, flags=RUNTIME_FLAGS
                )
            except BaseException as exc:  # handed to the caller of runtime_module
                _failure = exc

        # A daemon: a process that ends meanwhile leaves no half-written cache entry (each
        # file is written aside and renamed into place).
        _building = threading.Thread(target=run, name="robomodel-runtime-build", daemon=True)
        _building.start()
        return True


def runtime_module(progress: Callable[[str], None] | None = None) -> ModuleType:
    """The runtime extension, built on first use (or waited for, where :func:`start_build`
    started it) and loaded from the kernel cache after.

    Parameters
    ----------
    progress
        Told, in one line, when the runtime is being built (seconds, once per version).

    Raises
    ------
    robomodel.compiled.kernel_cache.BuildError
        No C compiler works, or the cache cannot be written (a later call tries again).
    """
    started = start_build(progress)
    _wait()
    if _loaded is None and not started:
        # A build another call started (with its compiler and its cache folder) failed:
        # this call's own try decides, not that one's stale failure.
        start_build(progress)
        _wait()
    if _loaded is None:
        failure = _failure
        if isinstance(failure, Exception):
            raise failure
        raise build.BuildError(f"the runtime was not built: {failure!r}")
    return _loaded


def _wait() -> None:
    """Wait for a build in progress, if any."""
    global _building
    building = _building
    if building is not None:
        building.join()
        with _lock:
            _building = None


def reachability(
    alpha: np.ndarray,
    beta: np.ndarray,
    gamma: np.ndarray,
    steps: np.ndarray,
    cap: np.ndarray,
    slack: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, int] | None:
    """The two passes of a time-optimal path parameterisation in C (``csrc/
    runtime_reachability.c``), or ``None`` where no compiler works (the caller's numpy passes
    answer then).

    Parameters
    ----------
    alpha, beta, gamma : numpy.ndarray, shape (N, rows)
        Each interval's rows ``alpha u + beta x <= gamma`` in its ``(u_i, x_i)``.
    steps : numpy.ndarray, shape (N,)
        The grid's intervals ``Δs_i``.
    cap : numpy.ndarray, shape (N + 1,)
        Upper bounds of ``x`` at the points (``inf``: none).
    slack
        Relative tolerance of an empty controllable set.

    Returns
    -------
    x (N+1,), u (N,), controllable sets (N+1, 2), and the first interval (from the end)
    whose set is empty, or -1.
    """
    try:
        module = runtime_module()
    except build.BuildError:
        return None
    x, u, sets, failed = module.reachability(alpha, beta, gamma, steps, cap, float(slack))
    return x, u, sets, int(failed)


def bind(module: ModuleType, values: np.ndarray | None = None) -> Any:
    """A robot's compiled ``module`` bound to the runtime, at the run-time parameters
    ``values`` (shape ``(nparam,)``; ``None``: those set last in this thread).

    Returns
    -------
    Kernels
        The runtime's object with the methods ``mass_matrix(q)``, ``coriolis_matrix(q,
        qd)``, ``gravity(q)``, ``bias(q, qd)``, ``forward_dynamics(q, qd, tau)``,
        ``inverse_dynamics(q, qd, qdd)``, ``tool(q)``, ``jacobian(q)``, ``frames(q)``,
        ``energy(q, qd)`` (one state ``(n,)`` or a batch ``(N, n)``), ``integrate(**options)``,
        ``integrate_batch(**options)``, ``set_parameters(p)``, ``parameters()``, and the
        attributes ``ndof``, ``nparam``, ``ny`` and ``has_friction``.
    """
    values = None if values is None else np.ascontiguousarray(values, dtype=float)
    return runtime_module().Kernels(module.kernels, values)
