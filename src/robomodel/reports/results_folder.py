"""The one writer of results folders: every command's files go through :class:`ResultsFolder`.

Each file is written atomically (:mod:`robomodel.core.files`), so an interrupted run never
leaves a half-written file; JSON goes through the one encoder of
:mod:`robomodel.core.formatting`; figures are rendered in memory first; a Markdown report is
written with its self-contained HTML page beside it. The folder keeps the list of what it
wrote, in order, for the command's summary line.

Examples
--------
>>> import tempfile
>>> from pathlib import Path
>>> with tempfile.TemporaryDirectory() as tmp:
...     folder = ResultsFolder(Path(tmp) / "run")
...     _ = folder.json("summary.json", {"t_end": 2.0})
...     _ = folder.report("# Run\\n\\nDone.\\n", title="run")
...     [p.name for p in folder.files]
['summary.json', 'report.md', 'report.html']
"""

from __future__ import annotations

import os
import shutil
from collections.abc import Mapping, Sequence
from contextlib import ExitStack
from pathlib import Path
from typing import TYPE_CHECKING, Any

from robomodel.core.files import atomic_write_bytes, atomic_write_text
from robomodel.core.formatting import to_json
from robomodel.core.locks import folder_lock

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = ["ResultsFolder", "leftovers"]


MARKER = ".robomodel"
"""The file that marks a folder as robomodel's results (so that it may be replaced)."""

INCOMPLETE = "INCOMPLETE.txt"
"""Written into a folder whose run was stopped before its last file."""


def leftovers(target: Path) -> list[Path]:
    """What runs that were killed left beside the folder ``target``: ``.NAME.partial-PID``
    (a folder being written) and ``.NAME.old-PID`` (one being replaced). Stale only while
    the caller holds the folder's lock (:func:`robomodel.core.locks.folder_lock`)."""
    prefix = f".{target.name}."
    return sorted(
        p
        for p in target.parent.glob(f"{prefix}*-*")
        if p.is_dir() and p.name[len(prefix) :].startswith(("partial-", "old-"))
    )


class ResultsFolder:
    """A folder of results, written beside its place and put there when finished.

    Use it as a context manager: leaving the block puts the folder in place (replacing an
    earlier results folder of the same name as a whole); a ``KeyboardInterrupt`` (Ctrl-C,
    SIGTERM in the CLI) puts what was written in place marked incomplete; any other error
    leaves the earlier folder untouched. :meth:`finish` does the same by hand.

    Parameters
    ----------
    path
        The folder. It must be new, empty, or an earlier results folder of robomodel.

    Raises
    ------
    ValueError
        ``path`` exists and is not a folder, or holds files robomodel did not write.
    robomodel.core.locks.FolderBusyError
        Another process is writing the same folder.
    """

    def __init__(self, path: str | Path) -> None:
        self.target = Path(path).resolve()  # "." too: a folder is renamed by its real name
        if self.target.exists() and not self.target.is_dir():
            raise ValueError(f"{self.target} exists and is not a folder")
        ours = (self.target / MARKER).exists()
        if self.target.is_dir() and not ours and any(self.target.iterdir()):
            raise ValueError(
                f"{self.target} holds files robomodel did not write; choose a new or an "
                "empty folder (a results folder is replaced as a whole)"
            )
        self.target.parent.mkdir(parents=True, exist_ok=True)
        # One writer at a time (two sweeps into one --out replaced each other's results):
        # a second process is refused here, naming the first (FolderBusyError).
        self._hold = ExitStack()
        self._hold.enter_context(folder_lock(self.target))
        # With the lock ours, what a killed run left beside the folder is stale: kept for a
        # sweep to resume from (stale_partials), removed once this folder is in place.
        self.stale_partials = leftovers(self.target)
        self.path = self.target.parent / f".{self.target.name}.partial-{os.getpid()}"
        if self.path.exists():
            shutil.rmtree(self.path)
        self.path.mkdir()
        (self.path / MARKER).write_text("robomodel results folder\n", encoding="utf-8")
        self.files: list[Path] = []
        self.finished = False

    def __enter__(self) -> ResultsFolder:
        return self

    def __exit__(self, kind, error, trace) -> None:
        if self.finished:
            return
        if kind is None:
            self.finish()
        elif issubclass(kind, KeyboardInterrupt):
            self.finish(incomplete=f"the run was stopped ({kind.__name__}) before it ended")
        else:
            self.abandon()

    def finish(self, *, incomplete: str | None = None) -> Path:
        """Put the folder in place; with ``incomplete``, first write why into INCOMPLETE.txt.

        Returns
        -------
        Path
            The folder, now at its place; :attr:`path` and :attr:`files` point into it.
        """
        if incomplete:
            note = "The files in it were written in full; the others are missing.\n"
            self.text(INCOMPLETE, f"This folder is incomplete: {incomplete}.\n{note}")
        old = self.target.parent / f".{self.target.name}.old-{os.getpid()}"
        if self.target.exists():
            os.replace(self.target, old)
        try:
            os.replace(self.path, self.target)
        except BaseException:  # a signal or an error between the renames: put it back
            if old.exists() and not self.target.exists():
                os.replace(old, self.target)
            raise
        if old.exists():
            shutil.rmtree(old, ignore_errors=True)
        for stale in self.stale_partials:  # read (a sweep's chunks) or not, they are done
            shutil.rmtree(stale, ignore_errors=True)
        self.files = [self.target / f.relative_to(self.path) for f in self.files]
        self.path, self.finished = self.target, True
        self._hold.close()
        return self.target

    def abandon(self) -> None:
        """Throw away what was written; the place keeps what it held before."""
        shutil.rmtree(self.path, ignore_errors=True)
        self.finished = True
        self._hold.close()

    def __repr__(self) -> str:
        return f"<ResultsFolder {self.target}: {len(self.files)} files>"

    def _keep(self, path: Path) -> Path:
        if path not in self.files:  # a file written again (a sweep's summary) is listed once
            self.files.append(path)
        return path

    def remove(self, name: str) -> None:
        """Take back a file written into the folder (a sweep's partial chunks once they are
        merged); a name it did not write is refused."""
        target = self.path / name
        if target not in self.files:
            raise ValueError(f"{name} was not written into this folder")
        target.unlink()
        self.files.remove(target)

    def bytes(self, name: str, data: bytes) -> Path:
        """Write ``name`` (relative to the folder) with ``data``."""
        target = self.path / name
        target.parent.mkdir(parents=True, exist_ok=True)
        return self._keep(atomic_write_bytes(target, data))

    def text(self, name: str, text: str) -> Path:
        """Write ``name`` as UTF-8 text."""
        target = self.path / name
        target.parent.mkdir(parents=True, exist_ok=True)
        return self._keep(atomic_write_text(target, text))

    def json(self, name: str, data: Any) -> Path:
        """Write ``data`` as strict JSON (:func:`robomodel.core.formatting.to_json`)."""
        return self.text(name, to_json(data))

    def figures(
        self,
        figures: Mapping[str, Figure],
        subfolder: str = "figures",
        formats: Sequence[str] = ("png",),
    ) -> list[Path]:
        """Write every figure as ``subfolder/{key}.{fmt}`` (100 dpi); returns the paths.

        ``formats=()`` (a command's ``--no-plots``) writes nothing and makes no subfolder.
        """
        if not formats or not figures:
            return []
        from robomodel.reports.figure_files import save_figures

        written = save_figures(figures, self.path / subfolder, formats=tuple(formats))
        self.files += written
        return written

    def report(self, markdown: str, *, title: str, name: str = "report") -> Path:
        """Write ``{name}.md`` and its self-contained page ``{name}.html``; returns the page.

        Images the Markdown refers to must already be in the folder (they are inlined).
        """
        from robomodel.reports.html import write_html

        md = self.text(f"{name}.md", markdown)
        return self._keep(write_html(md, self.path / f"{name}.html", title=title))
