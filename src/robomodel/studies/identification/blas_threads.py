"""One BLAS thread for the identification's small dense problems.

The matrices of an excitation or a consistent fit are small (57 columns, a few hundred to a
few thousand rows). OpenBLAS threads them all the same, and on a machine whose cores are
busy its threads wait for each other: an SVD of a 108 × 72 matrix took 240 ms with its
default threads under a load of 10 on 2 cores, 1 ms with one (measured in this project, see
docs/identification.md). :func:`single_blas_thread` sets the OpenBLAS libraries that numpy
and scipy loaded to one thread for the calling thread (``openblas_set_num_threads_local``
where the library has it, else the process-wide setting) and restores them after; where no
OpenBLAS is found (MKL, Accelerate) it does nothing. What ``threadpoolctl`` does, for the
one library this project's wheels carry, without another dependency.
"""

from __future__ import annotations

import ctypes
import glob
import os
from collections.abc import Iterator
from contextlib import contextmanager

__all__ = ["single_blas_thread"]

_SETTERS = (
    "openblas_set_num_threads_local",  # OpenBLAS ≥ 0.3.27: this thread only, returns the old
    "scipy_openblas_set_num_threads64_",
    "scipy_openblas_set_num_threads",
    "openblas_set_num_threads",
)
_GETTERS = (
    "scipy_openblas_get_num_threads64_",
    "scipy_openblas_get_num_threads",
    "openblas_get_num_threads",
)
_found: list[tuple[object, object | None]] | None = None


def _libraries() -> list[tuple[object, object | None]]:
    """``(set, get)`` of each OpenBLAS beside numpy and scipy (``get`` None for the local
    setter, which returns the previous count itself)."""
    global _found
    if _found is not None:
        return _found
    import numpy
    import scipy

    _found = []
    for package in (numpy, scipy):
        folder = os.path.dirname(os.path.dirname(package.__file__))
        libs = os.path.join(folder, f"{package.__name__}.libs", "*openblas*")
        for path in sorted(glob.glob(libs)):
            try:
                lib = ctypes.CDLL(path)
            except OSError:
                continue
            setter = next((getattr(lib, s) for s in _SETTERS if hasattr(lib, s)), None)
            if setter is None:
                continue
            local = setter.__name__ == "openblas_set_num_threads_local"
            getter = (
                None
                if local
                else next((getattr(lib, g) for g in _GETTERS if hasattr(lib, g)), None)
            )
            if not local and getter is None:
                continue
            setter.argtypes = [ctypes.c_int]
            setter.restype = ctypes.c_int if local else None
            _found.append((setter, getter))
    return _found


@contextmanager
def single_blas_thread() -> Iterator[None]:
    """Run the block with one OpenBLAS thread, then restore the previous counts."""
    restore = []
    try:
        for setter, getter in _libraries():
            before = setter(1) if getter is None else getter()
            if getter is not None:
                setter(1)
            restore.append((setter, before))
    except (OSError, AttributeError):  # an unusual build: run as it is
        pass
    try:
        yield
    finally:
        for setter, before in restore:
            if isinstance(before, int) and before > 0:
                setter(before)
