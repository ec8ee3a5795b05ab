"""Figures into files: the formats a command writes, and :func:`save_figures`, the one writer.

PNG by default (:data:`FORMATS`, :data:`DPI`), SVG beside it when asked
(:func:`figure_formats`); each picture is drawn once, rendered into memory and written
atomically. Dense curves are rasterized in an SVG and very long ones thinned before drawing.
"""

from __future__ import annotations

import io
import warnings
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from robomodel.core.files import atomic_write_bytes

__all__ = [
    "DENSE_POINTS",
    "DPI",
    "FORMATS",
    "MAX_LINE_POINTS",
    "figure_formats",
    "save_figures",
]


FORMATS = ("png",)
"""The picture formats written unless SVG is asked for (``figure_formats(svg=True)``)."""

DPI = 100
"""Resolution of the PNGs (and of what an SVG rasterizes), dots per inch: a 6.4 in figure is
640 pixels wide, as wide as a report's column."""


def figure_formats(*, plots: bool = True, svg: bool = False) -> tuple[str, ...]:
    """The formats a command writes: none without ``plots``, PNG, and SVG beside it with ``svg``.

    >>> figure_formats(), figure_formats(svg=True), figure_formats(plots=False)
    (('png',), ('png', 'svg'), ())
    """
    if not plots:
        return ()
    return (*FORMATS, "svg") if svg else FORMATS


def save_figures(
    figures: Mapping[str, Figure],
    folder: str | Path,
    formats: Sequence[str] = FORMATS,
    prefix: str = "",
) -> list[Path]:
    """Write every figure as ``folder/{prefix}{key}.{fmt}``, atomically.

    Each picture is rendered into memory first and then written with
    :func:`robomodel.core.files.atomic_write_bytes`, so an interrupted run never leaves a
    half-written file. The folder is created if needed (not when there is nothing to
    write). The figures are laid out by their own constrained layout and drawn once per
    format (no second, "tight" pass); a curve of more than :data:`DENSE_POINTS` points and a
    scatter of as many is rasterized in an SVG (text and axes stay vectors). Nothing global
    is left open: the figures are not registered with pyplot, and are freed with their last
    reference.

    Parameters
    ----------
    figures
        Figures by key (the file name stem).
    folder
        Target folder.
    formats
        File formats matplotlib can write (``"png"``, ``"svg"``, ``"pdf"``...), :data:`DPI`;
        empty: nothing is drawn or written.
    prefix
        Prepended to every file name (e.g. ``"mp5-"``).

    Returns
    -------
    list of Path
        The files written, figure by figure and format by format in the order given.
    """
    import matplotlib

    if not formats or not figures:
        return []
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    written = []
    for key, fig in figures.items():
        _thin_lines(fig)
        _rasterize_dense(fig)
        for fmt in formats:
            buf = io.BytesIO()
            with matplotlib.rc_context({"agg.path.chunksize": 10_000}):
                try:
                    fig.savefig(buf, format=fmt, dpi=DPI)
                except (ValueError, OverflowError, RuntimeError) as exc:
                    # values near the double range defeat matplotlib's ticks: the file stays,
                    # saying why, so that a report that shows it is still whole
                    warnings.warn(f"figure {key}: cannot be drawn ({exc})", stacklevel=2)
                    buf = io.BytesIO()
                    _placeholder(key, exc).savefig(buf, format=fmt, dpi=DPI)
            written.append(atomic_write_bytes(folder / f"{prefix}{key}.{fmt}", buf.getvalue()))
    return written


DENSE_POINTS = 1000
"""A curve or scatter with more points than this is rasterized in an SVG: a 6.4 in figure is
640 pixels wide at :data:`DPI`, so more points add bytes to the file and nothing to the
picture."""


def _rasterize_dense(fig: Figure) -> None:
    """Mark the dense curves and scatters of ``fig`` to be drawn as pixels in vector formats."""
    for ax in fig.axes:
        if ax.name == "3d":  # mplot3d ignores rasterization, with a warning
            continue
        for line in ax.get_lines():
            if np.size(line.get_xdata()) > DENSE_POINTS:
                line.set_rasterized(True)
        for collection in ax.collections:
            if len(collection.get_offsets()) > DENSE_POINTS:
                collection.set_rasterized(True)


def _placeholder(key: str, exc: Exception) -> Figure:
    fig = Figure(figsize=(6.4, 1.2))
    FigureCanvasAgg(fig)
    fig.text(
        0.5,
        0.5,
        f"{key}: not drawn — its values are beyond what a plot can show",
        ha="center",
        va="center",
    )
    return fig


MAX_LINE_POINTS = 20_000
"""Points drawn per curve: a million samples of a fine --dt run would exceed Agg's limits and
make 20 MB SVGs, with nothing more to see at 100 dpi than 20 000 points show."""


def _thin_lines(fig: Figure) -> None:
    """Keep every k-th point of the long curves of ``fig`` (and the last), k as needed."""
    for ax in fig.axes:
        for line in ax.get_lines():
            x, y = (np.asarray(v) for v in line.get_data())
            if x.size > MAX_LINE_POINTS:
                k = -(-x.size // MAX_LINE_POINTS)
                keep = np.unique(np.append(np.arange(0, x.size, k), x.size - 1))
                line.set_data(x[keep], y[keep])
