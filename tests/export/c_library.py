"""Build an exported C model as a shared library and call its functions from the tests.

The library is compiled with the flags the issue asks the code to pass (``-std=c99 -O2
-Wall -Wextra -Werror -pedantic``), so a warning fails the test that builds it.
"""

from __future__ import annotations

import ctypes
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from robomodel.export.interface import DERIVATIVES, FUNCTIONS, ExportModel

__all__ = ["STRICT", "CLibrary", "compiler", "write_files"]

STRICT = ["-std=c99", "-O2", "-Wall", "-Wextra", "-Werror", "-pedantic"]


def compiler() -> str:
    """The C compiler (``cc``, else ``gcc``); the tests fail without one: robomodel itself
    needs it for its kernels."""
    for name in ("cc", "gcc"):
        if shutil.which(name):
            return name
    pytest.fail("no C compiler (cc or gcc) on PATH")


def write_files(files: dict[str, str], folder: Path) -> Path:
    """Write an export's files into ``folder``."""
    folder.mkdir(parents=True, exist_ok=True)
    for name, text in files.items():
        (folder / name).write_text(text, encoding="utf-8")
    return folder


class CLibrary:
    """The exported functions of ``NAME.c``, built into ``folder/libNAME.so``."""

    def __init__(self, model: ExportModel, folder: Path, extra: list[str] = ()) -> None:
        self.n = model.n
        self.name = model.name
        library = folder / f"lib{model.name}.so"
        command = [compiler(), *STRICT, "-shared", "-fPIC", "-o", str(library)]
        command += [str(folder / f"{model.name}.c"), *map(str, extra), "-lm"]
        run = subprocess.run(command, capture_output=True, text=True)
        assert run.returncode == 0, f"{' '.join(command)}:\n{run.stderr}"
        self.lib = ctypes.CDLL(str(library))
        self.shapes = {f.name: f.shape for f in FUNCTIONS}
        self.inputs = {f.name: f.inputs for f in FUNCTIONS}

    def _shape(self, name: str) -> tuple[int, ...]:
        return tuple(self.n if d == "n" else int(d) for d in self.shapes[name])

    def __call__(self, name: str, *args: np.ndarray):
        """Call ``NAME_<name>`` on vectors of n doubles; returns its output (and, for
        forward dynamics, ``(qdd, status)``)."""
        fn = getattr(self.lib, f"{self.name}_{name}")
        arrays = [np.ascontiguousarray(a, dtype=np.float64) for a in args]
        assert len(arrays) == len(self.inputs[name])
        pointers = [a.ctypes.data_as(ctypes.POINTER(ctypes.c_double)) for a in arrays]
        if name == "potential_energy":
            fn.restype = ctypes.c_double
            return float(fn(*pointers))
        out = np.full(self._shape(name), np.nan)
        status = fn(*pointers, out.ctypes.data_as(ctypes.POINTER(ctypes.c_double)))
        return (out, status) if name == "forward_dynamics" else out

    def derivatives(self, name: str, *args: np.ndarray) -> tuple[tuple[np.ndarray, ...], int]:
        """Call ``NAME_<name>`` of :data:`DERIVATIVES` on vectors of n doubles: its n × n
        outputs, and its status (0 for the inverse dynamics' derivatives, which return
        nothing)."""
        d = next(d for d in DERIVATIVES if d.name == name)
        fn = getattr(self.lib, f"{self.name}_{name}")
        arrays = [np.ascontiguousarray(a, dtype=np.float64) for a in args]
        assert len(arrays) == len(d.inputs)
        outs = [np.full((self.n, self.n), np.nan) for _ in d.outputs]
        pointer = ctypes.POINTER(ctypes.c_double)
        fn.restype = ctypes.c_int if name.startswith("forward") else None
        status = fn(*(a.ctypes.data_as(pointer) for a in (*arrays, *outs)))
        return tuple(outs), status or 0
