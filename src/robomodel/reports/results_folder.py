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

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from robomodel.core.files import atomic_write_bytes, atomic_write_text
from robomodel.core.formatting import to_json

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = ["ResultsFolder"]


class ResultsFolder:
    """A folder of results, created on construction.

    Parameters
    ----------
    path
        The folder; created with its parents. Existing files of the same names are replaced,
        other files are left alone.

    Raises
    ------
    ValueError
        ``path`` exists and is not a folder.
    """

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        if self.path.exists() and not self.path.is_dir():
            raise ValueError(f"{self.path} exists and is not a folder")
        self.path.mkdir(parents=True, exist_ok=True)
        self.files: list[Path] = []

    def __repr__(self) -> str:
        return f"<ResultsFolder {self.path}: {len(self.files)} files>"

    def _keep(self, path: Path) -> Path:
        self.files.append(path)
        return path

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
        formats: Sequence[str] = ("png", "svg"),
    ) -> list[Path]:
        """Write every figure as ``subfolder/{key}.{fmt}`` (120 dpi); returns the paths."""
        from robomodel.reports.figures import save_figures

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
