"""Compile generated C into Python extension modules, and keep them in an on-disk cache.

The cache lives where the platform keeps caches (``~/.cache/robomodel`` on Linux, through
``platformdirs``), or in the folder named by the environment variable
``ROBOMODEL_CACHE_DIR``; where that folder cannot be used (it is a file, or not writable)
the builds go to a folder of the system's temporary directory, with one warning. An entry
is ``<module>.so`` plus ``<module>.c`` (the source, for the curious) and ``<module>.json``
(what was built, with which compiler, how long it took, and the SHA-256 of both files).
An alias ``<name>.alias`` holds the name of another entry (one line): a request that is
answered by an entry built under another key (``simplify="auto"`` by the entry of the form
it chose) finds it without deciding anything again. Aliases are not entries: they are not
listed by :func:`cache_entries`, and :func:`clear_cache` removes them with the entries.

A damaged entry heals itself: before a cached module is loaded its hash is checked against
the one recorded at build, and an entry that does not match (a flipped bit, a truncated
file, a lost ``.json``) is removed with one warning and built again, instead of being
handed to the dynamic loader (which may crash the process on a corrupt file).

Each file is written to a temporary name and renamed, and an entry's three files are put
in place under a lock of the cache folder, so an interrupted build never leaves a
half-written file and two processes building the same model do not mix their files.

Examples
--------
>>> cache_dir().is_dir()
True
"""

from __future__ import annotations

import hashlib
import importlib.machinery
import importlib.util
import json
import os
import re
import shlex
import shutil
import subprocess
import sys
import sysconfig
import tempfile
import time
import warnings
from collections.abc import Iterator
from contextlib import contextmanager, suppress
from pathlib import Path
from types import ModuleType

import numpy as np

from robomodel.core.errors import Error
from robomodel.core.files import atomic_write_bytes
from robomodel.core.formatting import to_json

try:  # POSIX: the lock that keeps concurrent builds and clears apart
    import fcntl
except ImportError:  # pragma: no cover - Windows: files are still renamed atomically
    fcntl = None  # type: ignore[assignment]

__all__ = [
    "KERNEL_PACKAGES",
    "source_files",
    "source_digest",
    "BuildError",
    "default_cache_dir",
    "cache_dir",
    "compiler",
    "content_key",
    "cached_module",
    "cached_metadata",
    "build_module",
    "alias_target",
    "write_alias",
    "cache_entries",
    "clear_cache",
    "FLAGS",
]

CACHE_ENV = "ROBOMODEL_CACHE_DIR"
# -fno-math-errno lets the compiler inline sqrt and fuse sin/cos of one angle into sincos;
# no -ffast-math: results must stay IEEE-exact and reproducible.
FLAGS = ["-O2", "-fPIC", "-shared", "-fno-math-errno"]
PREFIX = "_robomodel_"  # every module name starts with it; other files are left alone
LABEL_WIDTH = 60  # characters of an entry's label (a force kernel's expressions are long)
# The cache folder's lock file (empty, kept: removing a lock file others may hold breaks it),
# and each build folder's, held while that build runs.
_LOCK = "cache.lock"
_BUILD_LOCK = "build.lock"
_BUILD_PREFIX = ".build-"
# A build folder younger than this is never removed as stray: it may have been created an
# instant ago, before its builder took its lock.
_STALE_SECONDS = 60.0


# The subpackages whose source a compiled model is built from: everything that reads the
# description, derives the model and generates the C (layers at or below ``compiled``). The
# layers above import none of them into a build, so their edits cannot change a kernel.
KERNEL_PACKAGES = ("core", "description", "symbolic", "numeric", "compiled")
_PACKAGE_ROOT = Path(__file__).resolve().parents[1]
_digest: str | None = None


def source_files(root: Path | None = None) -> list[Path]:
    """Every source file (``.py``, ``.c``, ``.h``) of :data:`KERNEL_PACKAGES` below ``root``
    (default the installed ``robomodel`` package), sorted."""
    root = _PACKAGE_ROOT if root is None else Path(root)
    return sorted(
        p
        for package in KERNEL_PACKAGES
        for p in (root / package).rglob("*")
        if p.suffix in (".py", ".c", ".h") and "__pycache__" not in p.parts and p.is_file()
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


class BuildError(Error, RuntimeError):
    """The C compiler is missing or failed, or the build cannot be written to the cache."""


def default_cache_dir() -> Path:
    """The folder the cache is asked to live in: ``$ROBOMODEL_CACHE_DIR``, else the
    platform's cache folder. Neither checked nor created (see :func:`cache_dir`)."""
    override = os.environ.get(CACHE_ENV)
    if override:
        return Path(override).expanduser()
    import platformdirs

    return Path(platformdirs.user_cache_dir("robomodel", appauthor=False)) / "kernels"


# What cache_dir() decided for each asked-for folder, so that it checks and warns once.
_decided: dict[Path, Path] = {}


def cache_dir() -> Path:
    """The kernel cache folder: :func:`default_cache_dir`, created on first use.

    Where that folder cannot be used (a file is in its place, it cannot be created, it is
    not writable) a folder in the system's temporary directory is used instead, with one
    ``RuntimeWarning`` per process naming the folder and the reason; builds still work,
    they are just not kept where asked.
    """
    wanted = default_cache_dir()
    if wanted not in _decided:
        reason = _unusable(wanted)
        if reason is None:
            _decided[wanted] = wanted
        else:
            try:
                fallback = _temporary_cache()
                instead = f"keeping compiled kernels in {fallback} instead"
            except OSError as exc:  # then builds fail with a BuildError, and say why
                fallback, instead = wanted, f"no temporary folder either ({exc.strerror})"
            warnings.warn(
                f"cannot use the kernel cache folder {wanted} ({reason}); {instead}",
                RuntimeWarning,
                stacklevel=2,
            )
            _decided[wanted] = fallback
    return _decided[wanted]


def _unusable(folder: Path) -> str | None:
    """Why ``folder`` cannot hold the cache (after trying to create it), or ``None``."""
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except FileExistsError:
        return "a file is in its place"
    except OSError as exc:
        return (exc.strerror or str(exc)).lower()
    if not folder.is_dir():
        return "it is not a folder"
    if not os.access(folder, os.W_OK | os.X_OK):
        return "it is not writable"
    return None


def _temporary_cache() -> Path:
    """A cache folder in the system's temporary directory, private to this user.

    One fixed folder per user, so that later runs find its builds; a folder there that this
    user does not own, or that others may write to, is never used (anyone could have put a
    module in it), and a fresh private folder of this process is made instead.
    """
    user = os.getuid() if hasattr(os, "getuid") else os.environ.get("USERNAME", "user")
    folder = Path(tempfile.gettempdir()) / f"robomodel-kernels-{user}"
    with suppress(OSError):  # there already, or checked below
        folder.mkdir(mode=0o700)
    try:
        st = folder.lstat()
    except OSError:
        st = None
    if (
        st is not None
        and folder.is_dir()
        and not folder.is_symlink()
        and (not hasattr(os, "getuid") or st.st_uid == os.getuid())
        and not st.st_mode & 0o022
        and os.access(folder, os.W_OK | os.X_OK)
    ):
        return folder
    return Path(tempfile.mkdtemp(prefix="robomodel-kernels-"))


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


def content_key(*parts: str, sources: bool = True) -> str:
    """A hash of everything a build depends on: ``parts`` (what is being built), the package
    version, :func:`source_digest` (``sources=False``: not it, for a build whose ``parts``
    hold its whole source, such as the runtime), this Python's ABI, numpy and the compiler
    flags."""
    from robomodel.core.version import __version__

    h = hashlib.sha256()
    for p in (
        __version__,
        source_digest() if sources else "",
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


def _sha256(path: Path) -> str:
    """The SHA-256 of a file (about 1 ms per MB)."""
    with path.open("rb") as fh:
        return hashlib.file_digest(fh, "sha256").hexdigest()


@contextmanager
def _locked(lock: Path, *, blocking: bool = True) -> Iterator[bool]:
    """Hold an exclusive lock on the file ``lock`` (created if needed) for the block.

    Yields ``False`` where ``blocking`` is false and another process holds it. Where no lock
    can be taken (no ``fcntl``, a folder this process cannot write) the block runs unlocked
    and ``True`` is yielded: every file is still renamed into place atomically.
    """
    if fcntl is None:
        yield True
        return
    try:
        fd = os.open(lock, os.O_RDWR | os.O_CREAT, 0o666)
    except OSError:
        yield True
        return
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | (0 if blocking else fcntl.LOCK_NB))
            held = True
        except BlockingIOError:
            held = False
        yield held
    finally:
        os.close(fd)  # releases the lock


def _load(module: str, path: Path) -> ModuleType:
    spec = importlib.util.spec_from_file_location(module, path)
    if spec is None or spec.loader is None:
        raise BuildError(f"cannot load the compiled module {path}")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _problem(module: str, directory: Path) -> str | None:
    """What is wrong with the cache entry of ``module`` (its ``.so`` exists), or ``None``
    when its ``.so`` has the SHA-256 that its ``.json`` recorded at build."""
    so = directory / f"{module}{_suffix()}"
    try:
        meta = json.loads((directory / f"{module}.json").read_text(encoding="utf-8"))
    except FileNotFoundError:
        return "its metadata (.json) is missing"
    except (OSError, ValueError) as exc:
        return f"its metadata (.json) cannot be read: {' '.join(str(exc).split())[:80]}"
    hashes = meta.get("sha256") if isinstance(meta, dict) else None
    recorded = hashes.get(so.name) if isinstance(hashes, dict) else None
    if not isinstance(recorded, str):
        return "its metadata (.json) records no SHA-256 of the module"
    try:
        actual = _sha256(so)
    except OSError as exc:
        return f"the module cannot be read: {exc.strerror or exc}"
    if actual != recorded:
        return "the module's SHA-256 is not the one recorded at build (damaged or truncated)"
    return None


def cached_module(module: str, directory: Path | None = None) -> ModuleType | None:
    """The cached build of ``module``, or ``None`` if there is none (or it cannot load).

    The module's file is loaded only after its SHA-256 matches the one recorded when it
    was built. An entry that fails the check (damaged, truncated, its ``.json`` missing or
    unreadable) is removed with one ``RuntimeWarning`` naming it, and ``None`` is returned
    so that the caller builds it again; a corrupt file is never handed to the loader.
    """
    directory = directory or cache_dir()
    path = directory / f"{module}{_suffix()}"
    if not path.exists():
        return None
    if _problem(module, directory) is not None:
        # Check again under the folder's lock: a build of this entry in another process
        # holds it while it puts the three files in place, between which they disagree.
        with _locked(directory / _LOCK):
            if not path.exists():
                return None
            problem = _problem(module, directory)
            if problem is not None:
                _remove(_entry_files(directory, module))
        if problem is not None:
            warnings.warn(
                f"the cached kernels {module} in {directory} are not used: "
                f"{problem}; removed, building them again",
                RuntimeWarning,
                stacklevel=2,
            )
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
    module: str,
    source: str,
    directory: Path | None = None,
    info: dict | None = None,
    flags: list[str] | None = None,
    parts: int = 1,
) -> ModuleType:
    """Compile ``source`` into the extension ``module`` in the cache, and load it, with the
    compiler ``flags`` (default :data:`FLAGS`; a build with others keys them in its name).

    With ``parts`` > 1 the source is compiled that many times at once, with
    ``-DROBOMODEL_PART=1``, ``2``, ..., and the objects linked into the module: a source
    laid out in parts (a robot's long kernels, see
    :func:`robomodel.compiled.codegen.module_source`) builds in about the time of its
    largest part where cores are free.

    The entry's ``.json`` records ``info`` and the SHA-256 of the ``.so`` and the ``.c``
    (under ``"sha256"``, by file name), which :func:`cached_module` checks before a load.

    Raises
    ------
    BuildError
        No C compiler, or it failed (its message is included), or the cache folder cannot
        be written.
    """
    cc = compiler()
    if cc is None:
        raise BuildError("no C compiler found (set CC, or install gcc or clang)")
    directory = directory or cache_dir()
    includes = [sysconfig.get_paths()["include"], np.get_include()]
    start = time.perf_counter()
    code = source.encode()
    try:
        directory.mkdir(parents=True, exist_ok=True)
        # The build folder's own lock tells clear_cache() that this build is still running.
        with (
            tempfile.TemporaryDirectory(
                dir=directory, prefix=_BUILD_PREFIX, ignore_cleanup_errors=True
            ) as work,
            _locked(Path(work) / _BUILD_LOCK),
        ):
            src = Path(work) / f"{module}.c"
            src.write_bytes(code)
            out = Path(work) / f"{module}{_suffix()}"
            flags = FLAGS if flags is None else flags
            _compile(cc, flags, [f"-I{i}" for i in includes], src, out, parts)
            seconds = time.perf_counter() - start
            final = directory / out.name
            meta = {"module": module, "compiler": " ".join(cc), "flags": flags, "seconds": seconds}
            meta.update(info or {})
            meta["sha256"] = {out.name: _sha256(out), src.name: hashlib.sha256(code).hexdigest()}
            # The .json last: an entry is only taken once its record of the .so is in place.
            with _locked(directory / _LOCK):
                os.replace(out, final)
                atomic_write_bytes(directory / src.name, code)
                atomic_write_bytes(directory / f"{module}.json", to_json(meta).encode())
    except OSError as exc:
        raise BuildError(f"cannot write {module} to the kernel cache {directory}: {exc}") from exc
    return _load(module, final)


def _compile(
    cc: list[str], flags: list[str], includes: list[str], src: Path, out: Path, parts: int
) -> None:
    """``src`` compiled and linked into the shared object ``out`` (in ``parts`` compiles at
    once, see :func:`build_module`); a :class:`BuildError` with the compiler's last words
    where it fails."""
    if parts <= 1:
        commands = [[*cc, *flags, *includes, str(src), "-o", str(out), "-lm"]]
    else:
        objects = [out.with_name(f"{src.stem}.part{k}.o") for k in range(1, parts + 1)]
        compile_flags = [f for f in flags if f != "-shared"]
        commands = [
            [*cc, *compile_flags, f"-DROBOMODEL_PART={k}", *includes, "-c", str(src), "-o", str(o)]
            for k, o in enumerate(objects, start=1)
        ]
    try:
        running = [subprocess.Popen(c, stderr=subprocess.PIPE, text=True) for c in commands]
    except OSError as exc:
        raise BuildError(f"cannot run the C compiler {cc[0]}: {exc}") from exc
    errors = [p.communicate()[1] for p in running]
    failed = [(p.returncode, e) for p, e in zip(running, errors, strict=True) if p.returncode]
    if not failed and parts > 1:
        link = [*cc, "-shared", "-fPIC", *map(str, objects), "-o", str(out), "-lm"]
        done = subprocess.run(link, capture_output=True, text=True, check=False)
        failed = [(done.returncode, done.stderr)] if done.returncode != 0 else []
    if failed:
        raise BuildError(_compiler_failure(cc[0], src.name, *failed[0]))


def _compiler_failure(cc: str, source: str, status: int, said: str) -> str:
    """Why the compiler failed, never empty: its first error line and its last lines, or
    what its exit status tells where it printed nothing (killed: out of memory?)."""
    lines = [" ".join(line.split()) for line in said.strip().splitlines() if line.strip()]
    if not lines:
        why = f"killed by signal {-status}" if status < 0 else f"exit status {status}"
        return f"the C compiler {cc} failed on {source} and printed nothing ({why}; out of memory?)"
    first = next((m.group(0) for x in lines if (m := re.search(r"\berror:.*", x))), lines[-1])
    tail = "\n".join(lines[-15:])
    return f"the C compiler {cc} failed on {source}: {first[:300]}\n{tail}"


_ALIAS = ".alias"


def alias_target(alias: str, directory: Path | None = None) -> str | None:
    """The entry name that the alias ``alias`` points to, or ``None`` (no alias, or not
    readable, or not a module name of the cache)."""
    path = (directory or cache_dir()) / f"{alias}{_ALIAS}"
    try:
        target = path.read_text(encoding="utf-8").strip()
    except (OSError, ValueError):
        return None
    ok = target.startswith(PREFIX) and target.replace("_", "").isalnum()
    return target if ok else None


def write_alias(alias: str, target: str, directory: Path | None = None) -> None:
    """Make ``alias`` point to the entry ``target`` (written aside and renamed into place;
    a folder that cannot be written keeps no alias, silently: it only saves a decision)."""
    directory = directory or cache_dir()
    with suppress(OSError), _locked(directory / _LOCK):
        atomic_write_bytes(directory / f"{alias}{_ALIAS}", f"{target}\n".encode())


def _entry_files(directory: Path, module: str) -> list[Path]:
    """The files of ``module``'s entry: ``<module>.json``, ``.c`` and its extension files."""
    return sorted(p for p in directory.glob(f"{module}.*") if p.is_file())


def _remove(files: list[Path]) -> None:
    for p in files:
        with suppress(OSError):  # gone already (another process), or not ours to remove
            p.unlink(missing_ok=True)


def _entry_problem(names: set[str], module: str, info: dict | None) -> str | None:
    """Why the entry made of the files ``names`` is incomplete, or ``None``."""
    if f"{module}.json" not in names:
        return "no .json"
    if info is None:
        return "unreadable .json"
    if not any(not n.endswith((".c", ".json")) for n in names):
        return "no module"
    return None


def cache_entries(directory: Path | None = None) -> list[dict]:
    """What the cache holds: one dict per entry, complete or not.

    Each dict has what the entry's ``.json`` records (``robot`` or ``forces``, ``seconds``,
    ...) and ``module``, ``files`` (names), ``bytes`` (their total size), ``complete``
    (``False`` for a ``.so`` or ``.c`` left without its ``.json``, or the reverse), and a
    ``label`` of at most :data:`LABEL_WIDTH` characters saying what it is: the robot's name,
    the force expressions shortened (``"forces: 6000*sin(t), 1000, … (5)"``), or
    ``"incomplete entry (no .json)"``.
    """
    directory = directory or cache_dir()
    groups: dict[str, list[Path]] = {}
    with suppress(OSError):
        for p in directory.iterdir():
            if p.name.startswith(PREFIX) and p.suffix != _ALIAS and p.is_file():
                groups.setdefault(p.name.split(".", 1)[0], []).append(p)
    out = []
    for module in sorted(groups):
        files = sorted(groups[module])
        names = {p.name for p in files}
        info: dict | None = {}
        if f"{module}.json" in names:
            try:
                info = json.loads((directory / f"{module}.json").read_text(encoding="utf-8"))
            except (OSError, ValueError):
                info = None
            info = info if isinstance(info, dict) else None
        problem = _entry_problem(names, module, info)
        entry = dict(info or {})
        size = 0
        for p in files:
            with suppress(OSError):
                size += p.stat().st_size
        entry.update(
            module=module,
            files=[p.name for p in files],
            bytes=size,
            complete=problem is None,
            label=f"incomplete entry ({problem})" if problem else _label(entry),
        )
        out.append(entry)
    return out


def _label(info: dict) -> str:
    """What an entry was built for, in at most :data:`LABEL_WIDTH` characters."""
    if info.get("robot"):
        return _shorten(str(info["robot"]), LABEL_WIDTH)
    if info.get("runtime"):
        return "robomodel's runtime (integrator and bindings)"
    forces = info.get("forces")
    if isinstance(forces, list):
        return _list_label("forces: ", [" ".join(str(f).split()) for f in forces])
    return "unnamed build"


def _shorten(text: str, width: int) -> str:
    return text if len(text) <= width else text[: width - 1].rstrip() + "…"


def _list_label(prefix: str, items: list[str]) -> str:
    """``prefix`` and as many whole ``items`` as fit, then ``…`` and their count.

    >>> _list_label("forces: ", ["6000*sin(t)", "1000", "x" * 80, "0", "0"])
    'forces: 6000*sin(t), 1000, … (5)'
    """
    count = f" ({len(items)})"
    room = LABEL_WIDTH - len(prefix) - len(count)
    shown = ""
    for i, item in enumerate(items):
        longer = f"{shown}, {item}" if shown else item
        if len(longer) + (len(", …") if i < len(items) - 1 else 0) > room:
            break
        shown = longer
    else:
        return prefix + shown + count
    shown = f"{shown}, …" if shown else _shorten(items[0], room)
    return prefix + shown + count


def _strays(directory: Path) -> list[Path]:
    """What interrupted builds left: ``.build-*`` folders that no running build holds (and
    not just created), and the temporary ``.*.tmp`` files of an entry's writes.

    Called with the folder's lock held, so no entry is being written: every temporary
    file of an entry's write is left over from a process that was killed.
    """
    found = []
    now = time.time()
    try:
        items = list(directory.iterdir())
    except OSError:
        return []
    for p in items:
        try:
            if p.name.startswith(f".{PREFIX}") and p.name.endswith(".tmp") and p.is_file():
                found.append(p)
            elif p.name.startswith(_BUILD_PREFIX) and p.is_dir() and not p.is_symlink():
                age = now - p.stat().st_mtime  # before the lock file may be made in it
                with _locked(p / _BUILD_LOCK, blocking=False) as free:
                    if free and age > _STALE_SECONDS:
                        found.append(p)
        except OSError:  # gone meanwhile (another clear), or not readable: not ours to judge
            continue
    return sorted(found)


def clear_cache(directory: Path | None = None) -> int:
    """Delete every cached build, complete or not, and what interrupted builds left behind;
    returns how many entries there were. A build running in another process is kept."""
    directory = directory or cache_dir()
    with _locked(directory / _LOCK):
        entries = cache_entries(directory)
        for entry in entries:
            _remove([directory / name for name in entry["files"]])
        with suppress(OSError):
            _remove(sorted(directory.glob(f"{PREFIX}*{_ALIAS}")))
        for p in _strays(directory):
            if p.is_dir():
                shutil.rmtree(p, ignore_errors=True)
            else:
                _remove([p])
    return len(entries)
