"""How the command line shows what went wrong: a user's mistake, or a bug of robomodel.

A :class:`robomodel.Error` is a mistake of the user's: one line ``robomodel: error: ...``
(exit status 2), naming the option where the library names its own argument (the library
says ``workers``, the command line ``--workers``: :data:`FLAGS`). Any other exception is a
defect of robomodel: one line says so, names the exception, and points to the file its
traceback was written to, in the cache folder (exit status 3). This module imports nothing
heavy: it runs where anything may have failed, ``robomodel --version`` included.
"""

from __future__ import annotations

import os
import platform
import sys
import tempfile
import time
import traceback
from pathlib import Path

from robomodel.core.errors import Error
from robomodel.core.files import atomic_write_text
from robomodel.core.version import __version__

__all__ = [
    "BUG",
    "FLAGS",
    "VERB_FLAGS",
    "bug_report",
    "describe",
    "error_lines",
    "flag",
    "report_folder",
]

BUG = 3
"""The exit status of a defect of robomodel (2 is a mistake of the user's)."""

FLAGS = {
    "about": "--about",
    "acceleration": "--acceleration",
    "atol": "--atol",
    "base": "--base",
    "cycle": "--cycle",
    "duration": "--duration",
    "folder": "--out",
    "forces": "--forces",
    "harmonics": "--harmonics",
    "kd": "--kd",
    "kp": "--kp",
    "lang": "--lang",
    "max_iterations": "--max-iterations",
    "method": "--method",
    "metrics": "--metrics",
    "motion": "--motion",
    "name": "--name",
    "natural_frequency": "--omega",
    "order": "--order",
    "orientation": "--orientation",
    "path": "--path",
    "payload_at": "--payload-at",
    "periods": "--periods",
    "points": "--points",
    "q0": "--q0",
    "q_start": "--q-start",
    "qd0": "--qd0",
    "ranges": "--param",
    "rate": "--rate",
    "rtol": "--rtol",
    "sample": "--sample",
    "samples": "--samples",
    "scheduler": "--scheduler",
    "starts": "--starts",
    "t_end": "--t-end",
    "targets": "--reach/--targets",
    "tolerance": "--tolerance",
    "tip": "--tip",
    "values": "--set",
    "velocity": "--velocity",
    "workers": "--workers",
    "window": "--window",
    "workspace_targets": "--target-count",
}
"""The library's argument names (``Error.argument``) → the command line's options."""

VERB_FLAGS = {
    "sizing": {"t_end": "--duration", "ranges payload": "--payload"},
}
"""Where a verb spells an argument its own way (``"argument item"`` for one item of it: the
payload range of ``sizing`` is its ``--payload``, not a ``--param``)."""

CACHE_ENV = "ROBOMODEL_CACHE_DIR"
"""The kernel cache's variable (:data:`robomodel.compiled.kernel_cache.CACHE_ENV`), read
here without importing the compiled layer (numpy)."""


def flag(command: str, argument: str, item: str = "") -> str:
    """The option that ``command`` calls the library's ``argument`` (with its ``item``)."""
    own = VERB_FLAGS.get(command, {})
    if item and f"{argument} {item}" in own:
        return own[f"{argument} {item}"]
    name = own.get(argument) or FLAGS.get(argument, argument)
    return f"{name} {item}" if item else name


def describe(error: Error, command: str) -> str:
    """``error``'s message as ``command`` says it: its option in place of the argument."""
    if error.argument is None:
        return str(error)
    return f"{flag(command, error.argument, error.item)}: {error.detail}"


def error_lines(error: Error, command: str) -> list[str]:
    """The lines ``robomodel: error: ...`` that show ``error`` (one per mistake found)."""
    return [f"robomodel: error: {line}" for line in describe(error, command).splitlines() or [""]]


def report_folder() -> Path:
    """Where bug reports go: ``crash-reports`` in the kernel cache's folder
    (``$ROBOMODEL_CACHE_DIR``, else the platform's cache folder for robomodel)."""
    override = os.environ.get(CACHE_ENV)
    if override:
        return Path(override).expanduser() / "crash-reports"
    import platformdirs

    return Path(platformdirs.user_cache_dir("robomodel", appauthor=False)) / "crash-reports"


def _report_text(exc: BaseException, argv: list[str]) -> str:
    """The report: versions, the command, the time, the traceback."""
    loaded = [
        f"{name} {getattr(sys.modules[name], '__version__', '?')}"
        for name in ("numpy", "scipy", "sympy")
        if name in sys.modules  # only what was loaded: importing now could fail as well
    ]
    head = [
        f"robomodel {__version__}, Python {platform.python_version()}, {platform.platform()}",
        f"libraries: {', '.join(loaded) or 'none loaded'}",
        f"command: robomodel {' '.join(argv)}",
        f"time: {time.strftime('%Y-%m-%d %H:%M:%S %z')}",
        "",
    ]
    return "\n".join(head) + "".join(traceback.format_exception(exc))


def _write_report(text: str) -> Path:
    """The report written atomically into :func:`report_folder` (else the temporary
    folder); raises ``OSError`` where neither can be written."""
    name = f"{time.strftime('%Y%m%d-%H%M%S')}-{os.getpid()}.txt"
    fallback = Path(tempfile.gettempdir()) / "robomodel-crash-reports"
    for folder in (report_folder(), fallback):
        try:
            folder.mkdir(parents=True, exist_ok=True)
            return atomic_write_text(folder / name, text)
        except OSError:
            continue
    raise OSError("no folder to write the bug report to")


def bug_report(exc: BaseException, argv: list[str]) -> int:
    """Say in one line that ``exc`` is a bug of robomodel, write its traceback to a file;
    returns :data:`BUG`. Where no file can be written the traceback goes to stderr."""
    text = _report_text(exc, argv)
    what = " ".join(f"{type(exc).__name__}: {exc}".split())[:200]
    try:
        where = f"the traceback is in {_write_report(text)}"
    except OSError:
        sys.stderr.write(text)
        where = "the traceback is above"
    print(
        f"robomodel: bug: {what} (a defect of robomodel, not a mistake of yours); {where}; "
        "please report it",
        file=sys.stderr,
    )
    return BUG
