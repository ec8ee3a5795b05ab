"""Compile generated C into Python extension modules, and keep them in an on-disk cache.

The cache lives where the platform keeps caches (``~/.cache/robomodel`` on Linux, through
``platformdirs``), or in the folder named by the environment variable
``ROBOMODEL_CACHE_DIR``. An entry is ``<module>.so`` plus ``<module>.c`` (the source, for
the curious) and ``<module>.json`` (what was built, with which compiler, how long it took).
Each file is written to a temporary name and renamed, so an interrupted build never leaves
a half-written entry, and two processes building the same model do not collide.
"""

from __future__ import annotations

import hashlib
import importlib.machinery
import importlib.util
import json
import os
import shlex
import shutil
import subprocess
import sys
import sysconfig
import tempfile
import time
from pathlib import Path
from types import ModuleType

import numpy as np

from robomodel.core.files import atomic_write_bytes
from robomodel.core.formatting import to_json

__all__ = [
    "KERNEL_PACKAGES",
    "source_files",
    "source_digest",
    "BuildError",
    "cache_dir",
    "compiler",
    "content_key",
    "cached_module",
    "cached_metadata",
    "build_module",
    "cache_entries",
    "clear_cache",
    "FLAGS",
]

CACHE_ENV = "ROBOMODEL_CACHE_DIR"
# -fno-math-errno lets the compiler inline sqrt and fuse sin/cos of one angle into sincos;
# no -ffast-math: results must stay IEEE-exact and reproducible.
FLAGS = ["-O2", "-fPIC", "-shared", "-fno-math-errno"]


# The subpackages whose source a compiled model is built from: everything that reads the
# description, derives the model and generates the C (layers at or below ``compiled``). The
# layers above import none of them into a build, so their edits cannot change a kernel.
KERNEL_PACKAGES = ("core", "description", "symbolic", "compiled")
_PACKAGE_ROOT = Path(__file__).resolve().parents[1]
_digest: str | None = None


def source_files(root: Path | None = None) -> list[Path]:
    """Every source file (``.py``, ``.c``) of :data:`KERNEL_PACKAGES` below ``root`` (default
    the installed ``robomodel`` package), sorted."""
    root = _PACKAGE_ROOT if root is None else Path(root)
    return sorted(
        p
        for package in KERNEL_PACKAGES
        for p in (root / package).rglob("*")
        if p.suffix in (".py", ".c") and "__pycache__" not in p.parts and p.is_file()
    )


def source_digest(root: Path | None = None) -> str:
    """A hash of the text of :func:`source_files`, part of every cache key.

    Editing any module that a compiled model is built from (the description's reader, the
    derivation, the generator, the C templates) changes it, so a cache never hands back
    kernels that the current code would not generate. Computed once per process for the
    installed package (about 1 ms).
    """
    global _digest
    if root is None and _digest is not None:
        return _digest
    base = _PACKAGE_ROOT if root is None else Path(root)
    h = hashlib.sha256()
    for path in source_files(base):
        h.update(path.relative_to(base).as_posix().encode())
        h.update(b"\0")
        h.update(path.read_bytes())
        h.update(b"\0")
    digest = h.hexdigest()[:20]
    if root is None:
        _digest = digest
    return digest


class BuildError(RuntimeError):
    """The C compiler is missing or failed."""


def cache_dir() -> Path:
    """The kernel cache folder (created on first use)."""
    override = os.environ.get(CACHE_ENV)
    if override:
        return Path(override).expanduser()
    import platformdirs

    return Path(platformdirs.user_cache_dir("robomodel", appauthor=False)) / "kernels"


def compiler() -> list[str] | None:
    """The C compiler command (``$CC``, else the one Python was built with, else ``cc``), or
    ``None`` when none is installed."""
    candidates = [os.environ.get("CC"), sysconfig.get_config_var("CC"), "cc", "gcc", "clang"]
    for c in candidates:
        if not c:
            continue
        words = shlex.split(c)
        if words and shutil.which(words[0]):
            return words
    return None


def content_key(*parts: str) -> str:
    """A hash of everything a build depends on: ``parts`` (what is being built), the package
    version, :func:`source_digest`, this Python's ABI, numpy and the compiler flags."""
    from robomodel.core.version import __version__

    h = hashlib.sha256()
    for p in (
        __version__,
        source_digest(),
        sys.implementation.cache_tag or "",
        sysconfig.get_config_var("EXT_SUFFIX") or "",
        np.__version__,
        " ".join(FLAGS),
        *parts,
    ):
        h.update(p.encode())
        h.update(b"\0")
    return h.hexdigest()[:20]


def _suffix() -> str:
    return importlib.machinery.EXTENSION_SUFFIXES[0]


def _load(module: str, path: Path) -> ModuleType:
    spec = importlib.util.spec_from_file_location(module, path)
    if spec is None or spec.loader is None:
        raise BuildError(f"cannot load the compiled module {path}")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def cached_module(module: str, directory: Path | None = None) -> ModuleType | None:
    """The cached build of ``module``, or ``None`` if there is none (or it cannot load)."""
    path = (directory or cache_dir()) / f"{module}{_suffix()}"
    if not path.exists():
        return None
    try:
        return _load(module, path)
    except (ImportError, OSError, BuildError):
        return None


def cached_metadata(module: str, directory: Path | None = None) -> dict:
    """What the cache entry of ``module`` records of its build (``{}`` if nothing)."""
    path = (directory or cache_dir()) / f"{module}.json"
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return {}
    return data if isinstance(data, dict) else {}


def build_module(
    module: str, source: str, directory: Path | None = None, info: dict | None = None
) -> ModuleType:
    """Compile ``source`` into the extension ``module`` in the cache, and load it.

    Raises
    ------
    BuildError
        No C compiler, or it failed (its message is included).
    """
    cc = compiler()
    if cc is None:
        raise BuildError("no C compiler found (set CC, or install gcc or clang)")
    directory = directory or cache_dir()
    directory.mkdir(parents=True, exist_ok=True)
    includes = [sysconfig.get_paths()["include"], np.get_include()]
    start = time.perf_counter()
    with tempfile.TemporaryDirectory(dir=directory, prefix=".build-") as work:
        src = Path(work) / f"{module}.c"
        src.write_text(source, encoding="utf-8")
        out = Path(work) / f"{module}{_suffix()}"
        cmd = [*cc, *FLAGS, *(f"-I{i}" for i in includes), str(src), "-o", str(out), "-lm"]
        try:
            done = subprocess.run(cmd, capture_output=True, text=True, check=False)
        except OSError as exc:
            raise BuildError(f"cannot run the C compiler {cc[0]}: {exc}") from exc
        if done.returncode != 0:
            tail = "\n".join(done.stderr.strip().splitlines()[-15:])
            raise BuildError(f"the C compiler failed on {module}.c:\n{tail}")
        seconds = time.perf_counter() - start
        final = directory / out.name
        os.replace(out, final)
    atomic_write_bytes(directory / f"{module}.c", source.encode())
    meta = {"module": module, "compiler": " ".join(cc), "flags": FLAGS, "seconds": seconds}
    meta.update(info or {})
    atomic_write_bytes(directory / f"{module}.json", to_json(meta).encode())
    return _load(module, final)


def cache_entries(directory: Path | None = None) -> list[dict]:
    """What the cache holds: one dict per build (module, robot or forces, bytes, seconds)."""
    directory = directory or cache_dir()
    out = []
    for meta in sorted(directory.glob("_robomodel_*.json")):
        try:
            info = json.loads(meta.read_text(encoding="utf-8"))
        except (OSError, ValueError):
            info = {}
        files = [p for p in directory.glob(f"{meta.stem}*") if p.is_file()]
        info.update(module=meta.stem, bytes=sum(p.stat().st_size for p in files))
        out.append(info)
    return out


def clear_cache(directory: Path | None = None) -> int:
    """Delete every cached build; returns how many there were."""
    directory = directory or cache_dir()
    entries = cache_entries(directory)
    for entry in entries:
        for p in directory.glob(f"{entry['module']}*"):
            p.unlink(missing_ok=True)
    return len(entries)
