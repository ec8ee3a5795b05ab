"""A study's symbolic model, kept on disk beside the compiled kernels for the next study.

With its kernels in the cache, a study of mp5 spent nearly half its time deriving the symbolic
model again and printing it (the canonical M and C, each link's energy, the Christoffel
symbols: about 4 of 9 s without figures, at load 3.5). :func:`derived_model` keeps the model, with
all that the study derived on it, in ``derivations/`` of the kernel cache's folder
(:func:`robomodel.compiled.kernel_cache.cache_dir`), keyed like a compiled model: the robot's
dynamics (:func:`robomodel.compiled.model.robot_fingerprint`), the source of every module a
derivation runs, the package version, and also the robot's name, the sympy version and this
module's source.

A model is kept only if it comes back exactly: sympy rebuilds an unpickled expression through
its constructor, which evaluates (``3*(x + y)/20`` comes back as ``3*x/20 + 3*y/20``), so
sums, products, powers, functions and relations are pickled to be rebuilt unevaluated, and
the copy is compared with the model, attribute by attribute, before it is written. The file
is the pickle behind its SHA-256; one that does not match, does not load or holds another
robot is derived again and replaced. The folder is the user's own cache, which already holds
the compiled modules the process loads: a pickle there trusts nothing more.
"""

from __future__ import annotations

import hashlib
import io
import pickle
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import sympy as sp
from sympy.core.function import Application
from sympy.core.relational import Relational

from robomodel.compiled.kernel_cache import cache_dir, content_key
from robomodel.compiled.model import robot_fingerprint
from robomodel.core.files import atomic_write_bytes
from robomodel.description.robot import Robot
from robomodel.symbolic.lagrange import SymbolicModel

__all__ = ["DERIVATIONS", "clear_derivations", "derived_model", "derivation_file"]

DERIVATIONS = "derivations"
"""The kernel cache's subfolder of kept symbolic models."""
LARGEST = 64 * 2**20
"""Bytes: a model whose pickle is larger is derived each time instead of kept."""

_UNEVALUATED = (sp.Add, sp.Mul, sp.Pow, Application, Relational)


def _unevaluated(cls: type, args: tuple) -> sp.Basic:
    """``cls(*args)`` exactly as it was: not evaluated again."""
    return cls(*args, evaluate=False)


class _Pickler(pickle.Pickler):
    def reducer_override(self, obj: Any) -> Any:
        if isinstance(obj, _UNEVALUATED):
            return _unevaluated, (type(obj), obj.args)
        return NotImplemented


def _same(a: Any, b: Any) -> bool:
    """Whether ``a`` and ``b`` are the same, structurally (sympy's ``==``), all the way down."""
    if type(a) is not type(b):
        return False
    if isinstance(a, dict):
        return a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
    if isinstance(a, list | tuple):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b, strict=True))
    if isinstance(a, sp.MatrixBase):
        return a.shape == b.shape and _same(list(a), list(b))
    if isinstance(a, np.ndarray):
        return a.shape == b.shape and bool(np.array_equal(a, b))
    return bool(a == b)


def clear_derivations() -> int:
    """Delete every kept symbolic model; returns how many there were."""
    folder = cache_dir() / DERIVATIONS
    kept = sorted(folder.glob("*.pickle")) if folder.is_dir() else []
    for path in kept:
        path.unlink(missing_ok=True)
    return len(kept)


def derivation_file(robot: Robot) -> Path:
    """Where :func:`derived_model` keeps ``robot``'s model."""
    resolved = robot.resolved()
    this = hashlib.sha256(Path(__file__).read_bytes()).hexdigest()  # how it is pickled
    key = content_key(
        "symbolic model", robot_fingerprint(resolved), resolved.name, sp.__version__, this
    )
    return cache_dir() / DERIVATIONS / f"{key}.pickle"


def _load(path: Path, robot: Robot) -> SymbolicModel | None:
    try:
        data = path.read_bytes()
    except OSError:
        return None
    digest, payload = data[:32], data[32:]
    if hashlib.sha256(payload).digest() != digest:
        return None
    try:
        model = pickle.loads(payload)
    except Exception:  # written by other code (sympy, robomodel) than this: derived again
        return None
    if isinstance(model, SymbolicModel) and model.robot == robot.resolved():
        return model
    return None


def _keep(model: SymbolicModel, path: Path) -> bool:
    """Write ``model`` to ``path`` if it comes back exactly; whether it was written."""
    buffer = io.BytesIO()
    try:
        _Pickler(buffer, protocol=pickle.HIGHEST_PROTOCOL).dump(model)
        payload = buffer.getvalue()
        if len(payload) > LARGEST or not _same(vars(pickle.loads(payload)), vars(model)):
            return False
    except (RecursionError, pickle.PicklingError, TypeError, AttributeError):
        return False  # a general form too deep, or something that does not pickle
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        atomic_write_bytes(path, hashlib.sha256(payload).digest() + payload)
    except OSError:  # a folder that cannot be written keeps nothing
        return False
    return True


def derived_model(
    robot: Robot, derive: Callable[[Robot], SymbolicModel] = SymbolicModel
) -> tuple[SymbolicModel, Callable[[], bool]]:
    """``robot``'s symbolic model in the automatic choice of form, and a function that keeps
    it for the next study.

    Parameters
    ----------
    robot
        A robot description.
    derive
        What makes the model where none is kept (default: the automatic choice of form).

    Returns
    -------
    model : SymbolicModel
        The model an earlier study kept, or a new one.
    keep : callable
        Call it when the study has derived and printed what it needs: it writes the model
        (only a new one), with all that was derived on it, and returns whether it did.
    """
    path = derivation_file(robot)
    model = _load(path, robot)
    if model is not None:
        return model, lambda: False
    model = derive(robot)
    return model, lambda: _keep(model, path)
