"""One writer per results folder: an advisory lock beside the folder, held while a run writes.

Two runs into one ``--out`` both exited 0, and the first one's results were silently replaced
(issue 25). :func:`folder_lock` takes an exclusive ``flock`` on ``.NAME.lock`` beside the
folder ``NAME`` and records the holder's process id in it; a second run is refused at once,
naming that process. The kernel drops the lock when its process ends, however it ends
(SIGKILL included), so a lock is never stale: a lock file left by a dead process is taken
over. The holder removes the file when it is done; a process that locked a file just as it
was removed sees that the name no longer leads to the file it holds, and opens it anew, so
two holders can never hold two files of one name.

Examples
--------
>>> import tempfile
>>> with tempfile.TemporaryDirectory() as folder:
...     target = Path(folder) / "results"
...     with folder_lock(target):
...         try:
...             with folder_lock(target):
...                 pass
...         except FolderBusyError as exc:
...             print("refused:", "is writing into" in str(exc))
refused: True
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from robomodel.core.errors import Error

try:  # POSIX; elsewhere the lock is not taken (a documented limit, not a silent one)
    import fcntl
except ImportError:  # pragma: no cover - Windows
    fcntl = None

__all__ = ["FolderBusyError", "folder_lock", "lock_path"]


class FolderBusyError(Error):
    """Another live process is writing the same results folder."""


def lock_path(target: str | os.PathLike) -> Path:
    """The lock file of the folder ``target``: ``.NAME.lock`` beside it."""
    target = Path(target)
    return target.parent / f".{target.name}.lock"


@contextmanager
def folder_lock(target: str | os.PathLike) -> Iterator[Path]:
    """Hold the results folder ``target`` for this process while the block runs.

    Parameters
    ----------
    target
        The folder (it need not exist; its parent must, or is made).

    Yields
    ------
    Path
        The lock file.

    Raises
    ------
    FolderBusyError
        Another process holds it; the message names the process.
    """
    path = lock_path(target)
    path.parent.mkdir(parents=True, exist_ok=True)
    if fcntl is None:
        yield path
        return
    fd = _locked(path, target)
    try:
        os.ftruncate(fd, 0)
        os.pwrite(fd, f"{os.getpid()}\n".encode("ascii"), 0)
        yield path
    finally:
        path.unlink(missing_ok=True)  # still held: no one can have locked this name anew
        os.close(fd)  # releases the lock


def _locked(path: Path, target) -> int:
    """A descriptor of ``path`` holding its exclusive lock (a file that the name still
    leads to: one removed by its last holder meanwhile is opened anew)."""
    for _ in range(100):
        # flock is per open file: a second lock in this same process is refused like another's
        fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o666)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = os.pread(fd, 32, 0).decode("ascii", "replace").strip() or "?"
            os.close(fd)
            raise FolderBusyError(
                f"{Path(target)}: another robomodel run (process {holder}) is writing into "
                "it; wait for it to end, or choose another folder",
                argument="folder",
            ) from None
        try:
            same = os.fstat(fd).st_ino == os.stat(path).st_ino
        except FileNotFoundError:
            same = False
        if same:
            return fd
        os.close(fd)  # the holder before removed it as this process locked it: again
    raise FolderBusyError(f"{Path(target)}: its lock keeps changing hands", argument="folder")
