"""Writing result files so that an interrupted run never leaves a half-written one.

A file is written to a temporary name beside its target and renamed into place, so a
reader sees the old file or the new one, never a part. The file gets the permissions a
plain ``open(path, "w")`` gives a new file: ``0o666`` less the process's umask (usually
``rw-r--r--``), not the private ``0o600`` of :func:`tempfile.mkstemp`.

Examples
--------
>>> import tempfile
>>> with tempfile.TemporaryDirectory() as folder:
...     atomic_write_text(Path(folder) / "result.txt", "M11 = 1.5\\n").read_text()
'M11 = 1.5\\n'
"""

from __future__ import annotations

import errno
import os
import secrets
from pathlib import Path

__all__ = ["atomic_write_bytes", "atomic_write_text"]

# O_EXCL: never open a file (or follow a link) that someone else put under the name.
_FLAGS = os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_BINARY", 0)


def _create_beside(path: Path) -> tuple[int, Path]:
    """A new, empty temporary file in ``path``'s folder: its descriptor and name.

    Created with mode ``0o666`` so that the kernel applies the umask, exactly as for a plain
    ``open()``; reading the umask instead would mean setting it, which races other threads.
    """
    for _ in range(100):
        tmp = path.parent / f".{path.name}.{secrets.token_hex(4)}.tmp"
        try:
            return os.open(tmp, _FLAGS, 0o666), tmp
        except FileExistsError:
            continue
        except OSError as exc:  # say the file asked for, not the temporary name beside it
            raise type(exc)(exc.errno, f"cannot write here: {exc.strerror}", str(path)) from None
    raise FileExistsError(errno.EEXIST, "no free temporary name beside the file", str(path))


def atomic_write_bytes(path: str | os.PathLike, data: bytes) -> Path:
    """Write ``data`` to a temporary file beside ``path``, then rename it into place.

    Parameters
    ----------
    path
        The file to write (its folder must exist); an existing file is replaced.
    data
        The whole content.

    Returns
    -------
    pathlib.Path
        ``path``, with permissions ``0o666 & ~umask``.

    Raises
    ------
    OSError
        The folder is missing or not writable; no temporary file is left behind.
    """
    path = Path(path)
    fd, tmp = _create_beside(path)
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
        os.replace(tmp, path)
    except OSError as exc:  # a full disk, a target that is a folder: named as the target
        tmp.unlink(missing_ok=True)
        raise type(exc)(exc.errno, exc.strerror, str(path)) from None
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return path


def atomic_write_text(path: str | os.PathLike, text: str) -> Path:
    """:func:`atomic_write_bytes` for UTF-8 text."""
    return atomic_write_bytes(path, text.encode("utf-8"))
