"""Figures of a simulated motion: joint curves, the gripper's path, energies and drive forces.

Every function returns :class:`matplotlib.figure.Figure` objects drawn on the non-interactive
Agg canvas. pyplot is never imported: nothing here needs a display, no figure is registered
in a global list, and a figure is freed like any other Python object once it is no longer
referenced. :func:`save_figures` is the only function that touches files; it writes each
picture atomically.

Units are SI, taken from the joint kinds: rad, rad/s, rad/s², N·m for a revolute joint,
m, m/s, m/s², N for a prismatic one; t in s, the gripper point in m, energies in J.

Examples
--------
>>> from robomodel.description.robot_file import load_robot
>>> from robomodel.studies.simulation import simulate
>>> traj = simulate(load_robot("mp5"), [10, 5, 700, 2, 0.01], 1.0, samples=11)
>>> sorted(joint_figures(traj))[:3]
['q1', 'q2', 'q3']
>>> sorted(tool_figures(traj))
['3d', 'xy', 'xz', 'yz']
"""

from __future__ import annotations

import io
import warnings
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path

import numpy as np
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from mpl_toolkits.mplot3d import Axes3D  # noqa: F401  (registers the "3d" projection)

from robomodel.core.files import atomic_write_bytes
from robomodel.studies.trajectory import Trajectory

__all__ = [
    "OFF_SCALE",
    "backbone_figure",
    "comparison_figure",
    "error_figure",
    "energy_figure",
    "forces_figure",
    "joint_figures",
    "new_figure",
    "save_figures",
    "tool_figures",
]

#: A curve counts as off scale when it leaves the range of the reference curve (the
#: simulation) by more than this many times the reference's own size.
OFF_SCALE = 10.0

_UNITS = {
    "revolute": ("rad", "rad/s", "rad/s²", "N·m"),
    "prismatic": ("m", "m/s", "m/s²", "N"),
}
_PLANES = {"xy": (0, 1), "xz": (0, 2), "yz": (1, 2)}

Overlay = tuple[str, np.ndarray, np.ndarray]


def new_figure(width: float = 6.4, height: float = 4.0) -> Figure:
    """A new figure on its own Agg canvas (not known to pyplot), inches."""
    fig = Figure(figsize=(width, height), layout="constrained")
    FigureCanvasAgg(fig)
    return fig


_figure = new_figure


def _units(kind: str) -> tuple[str, str, str, str]:
    try:
        return _UNITS[kind]
    except KeyError:
        raise ValueError(f"unknown joint kind {kind!r}") from None


def _finite(y: np.ndarray) -> np.ndarray:
    """``y`` as floats with every non-finite value replaced by NaN (a gap in the curve)."""
    y = np.asarray(y, dtype=float)
    return np.where(np.isfinite(y), y, np.nan)


def _reference_range(y: np.ndarray) -> tuple[float, float, float] | None:
    """``(low, high, size)`` of the finite values of ``y``, or None when there are none."""
    y = np.asarray(y, dtype=float)
    good = y[np.isfinite(y)]
    if good.size == 0:
        return None
    lo, hi = float(good.min()), float(good.max())
    size = max(hi - lo, abs(lo), abs(hi))
    return lo, hi, size


def _off_scale(y: np.ndarray, ref: tuple[float, float, float]) -> bool:
    """Whether ``y`` is infinite somewhere or runs far beyond the reference range."""
    y = np.asarray(y, dtype=float)
    if np.any(np.isinf(y)):
        return True
    good = y[np.isfinite(y)]
    if good.size == 0:
        return False
    lo, hi, size = ref
    margin = OFF_SCALE * (size if size > 0 else 1.0)
    return bool(good.min() < lo - margin or good.max() > hi + margin)


def _draw_curves(
    ax: Axes,
    t: np.ndarray,
    y: np.ndarray,
    label: str,
    others: Iterable[Overlay],
) -> None:
    """Draw the reference curve ``(t, y)`` and ``others``; keep the reference's y-limits when
    another curve is off scale (and say so in its label)."""
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    ref = _reference_range(y)
    ax.plot(t, y if np.all(np.isfinite(y)) else _finite(y), label=label)
    clip = False
    for name, tk, yk in others:
        tk, yk = np.asarray(tk, dtype=float), np.asarray(yk, dtype=float)
        if tk.shape != yk.shape or tk.ndim != 1:
            raise ValueError(
                f"curve {name!r}: t and values must be 1-d of equal length, "
                f"got shapes {tk.shape} and {yk.shape}"
            )
        if not np.any(np.isfinite(yk)):
            name = f"{name} (no finite values)"
        elif ref is not None and _off_scale(yk, ref):
            name = f"{name} (off scale)"
            clip = True
        ax.plot(tk, _finite(yk), "--", label=name)
    if clip:
        lo, hi, size = ref
        pad = 0.05 * (hi - lo) if hi > lo else (0.05 * size or 1.0)
        ax.set_ylim(lo - pad, hi + pad)


def joint_figures(
    traj: Trajectory,
    overlays: Mapping[str, Sequence[Overlay]] | None = None,
) -> dict[str, Figure]:
    """q_i(t), q̇_i(t) and q̈_i(t) of every joint, one figure each.

    Parameters
    ----------
    traj
        The simulated motion: ``traj.t`` shape (m,) in s, ``traj.q``, ``traj.qd``,
        ``traj.qdd`` shape (m, n) in rad, rad/s, rad/s² (revolute) or m, m/s, m/s²
        (prismatic).
    overlays
        Extra curves per figure key, ``{"q1": [(label, t, values), ...]}`` with ``t`` and
        ``values`` 1-d of equal length (s and the joint's unit), e.g. the paper's printed
        formulas. They are drawn dashed, with a legend. A curve that runs off by orders of
        magnitude keeps the simulation's y-limits and is labelled "(off scale)".

    Returns
    -------
    dict of str to Figure
        Keys ``q1..qn``, ``qd1..qdn``, ``qdd1..qddn`` (1-based joint numbers), in that order.

    Raises
    ------
    ValueError
        An overlay for a key that is not a figure, or a malformed overlay curve.
    """
    n = traj.robot.dof
    keys = [f"{p}{i}" for p in ("q", "qd", "qdd") for i in range(1, n + 1)]
    overlays = dict(overlays or {})
    unknown = sorted(set(overlays) - set(keys))
    if unknown:
        raise ValueError(f"overlays for unknown figures {unknown}; the figures are {keys}")
    figures: dict[str, Figure] = {}
    for order, (prefix, data) in enumerate((("q", traj.q), ("qd", traj.qd), ("qdd", traj.qdd))):
        for i, joint in enumerate(traj.robot.joints, start=1):
            key = f"{prefix}{i}"
            name = (joint.symbol, joint.velocity, joint.acceleration)[order].name
            unit = _units(joint.kind)[order]
            fig = _figure()
            ax = fig.add_subplot()
            extra = overlays.get(key, ())
            _draw_curves(ax, traj.t, data[:, i - 1], "simulation", extra)
            ax.set_title(f"{name}(t)")
            ax.set_xlabel("t (s)")
            ax.set_ylabel(f"{name} ({unit})")
            ax.grid(True)
            if extra:
                ax.legend()
            figures[key] = fig
    return {k: figures[k] for k in keys}


def tool_figures(traj: Trajectory, target: Sequence[float] | None = None) -> dict[str, Figure]:
    """The gripper's path ``traj.tool`` (shape (m, 3), m) in the planes and in space.

    Parameters
    ----------
    traj
        The simulated motion.
    target
        A point ``(x, y, z)`` in m to mark with an x in every figure (a goal), or None.

    Returns
    -------
    dict of str to Figure
        ``xy``, ``xz``, ``yz`` (projections) and ``3d``, all with equal aspect; the start is marked
        with a circle, the end with a square.
    """
    path = np.asarray(traj.tool, dtype=float)
    if path.ndim != 2 or path.shape[1] != 3:
        raise ValueError(f"traj.tool: expected shape (m, 3), got {path.shape}")
    goal = None
    if target is not None:
        goal = np.asarray(target, dtype=float).reshape(-1)
        if goal.size != 3:
            raise ValueError(f"target: expected 3 coordinates (m), got {goal.size}")
    figures: dict[str, Figure] = {}
    for key, (a, b) in _PLANES.items():
        fig = _figure(5.0, 5.0)
        ax = fig.add_subplot()
        ax.plot(path[:, a], path[:, b], label="gripper path")
        ax.plot(path[:1, a], path[:1, b], "o", label=f"start, t = {traj.t[0]:.3g} s")
        ax.plot(path[-1:, a], path[-1:, b], "s", label=f"end, t = {traj.t[-1]:.3g} s")
        if goal is not None:
            ax.plot([goal[a]], [goal[b]], "x", markersize=10, label="target")
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_xlabel(f"{'xyz'[a]} (m)")
        ax.set_ylabel(f"{'xyz'[b]} (m)")
        ax.set_title(f"gripper path, {key} plane")
        ax.grid(True)
        ax.legend()
        figures[key] = fig
    fig = _figure(6.0, 6.0)
    ax = fig.add_subplot(projection="3d")
    ax.plot(path[:, 0], path[:, 1], path[:, 2], label="gripper path")
    ax.plot(path[:1, 0], path[:1, 1], path[:1, 2], "o", label="start")
    ax.plot(path[-1:, 0], path[-1:, 1], path[-1:, 2], "s", label="end")
    if goal is not None:
        ax.plot([goal[0]], [goal[1]], [goal[2]], "x", markersize=10, label="target")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_zlabel("z (m)")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_title("gripper path")
    ax.legend()
    figures["3d"] = fig
    return figures


def workspace_figures(
    points: np.ndarray, target: Sequence[float] | None = None
) -> dict[str, Figure]:
    """Sampled reachable tool points (shape (N, 3), m) in the planes and in space.

    Returns
    -------
    dict of str to Figure
        ``workspace_xy``, ``workspace_xz``, ``workspace_yz`` and ``workspace_3d``, with the
        target (if given) marked by an x.
    """
    pts = np.asarray(points, dtype=float).reshape(-1, 3)
    goal = None if target is None else np.asarray(target, dtype=float).reshape(3)
    figures: dict[str, Figure] = {}
    for key, (a, b) in _PLANES.items():
        fig = _figure(5.0, 5.0)
        ax = fig.add_subplot()
        ax.scatter(pts[:, a], pts[:, b], s=2, alpha=0.3, label="reachable (sampled)")
        if goal is not None:
            ax.plot([goal[a]], [goal[b]], "x", color="red", markersize=10, label="target")
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_xlabel(f"{'xyz'[a]} (m)")
        ax.set_ylabel(f"{'xyz'[b]} (m)")
        ax.set_title(f"workspace, {key} plane")
        ax.grid(True)
        ax.legend()
        figures[f"workspace_{key}"] = fig
    fig = _figure(6.0, 6.0)
    ax = fig.add_subplot(projection="3d")
    ax.scatter(pts[:, 0], pts[:, 1], pts[:, 2], s=1, alpha=0.2, label="reachable (sampled)")
    if goal is not None:
        ax.plot([goal[0]], [goal[1]], [goal[2]], "x", color="red", markersize=10, label="target")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_zlabel("z (m)")
    ax.set_title("workspace")
    ax.legend()
    figures["workspace_3d"] = fig
    return figures


def energy_figure(traj: Trajectory) -> Figure:
    """Energies and the energy balance over time.

    Top: kinetic energy T, potential energy P, E = T + P and the drives' work W, J.
    Bottom: the residual ``W - (E - E(t0))``, J (zero for the exact solution), titled with
    the relative residual ``traj.relative_energy_residual`` (e.g. ``3.2e-11``).

    Parameters
    ----------
    traj
        The simulated motion; ``traj.T``, ``traj.P``, ``traj.work`` shape (m,), J.
    """
    fig = _figure(6.4, 6.0)
    top, bottom = fig.subplots(2, 1, sharex=True, height_ratios=(2, 1))
    for values, label in (
        (traj.T, "T (kinetic)"),
        (traj.P, "P (potential)"),
        (traj.energy, "E = T + P"),
        (traj.work, "W (work of the drives)"),
    ):
        top.plot(traj.t, values, label=label)
    top.set_ylabel("energy (J)")
    top.set_title("energies")
    top.grid(True)
    top.legend()
    bottom.plot(traj.t, traj.energy_residual, label="W − (E − E(t0))")
    bottom.set_xlabel("t (s)")
    bottom.set_ylabel("residual (J)")
    bottom.set_title(f"energy-balance residual, relative {traj.relative_energy_residual:.1e}")
    bottom.grid(True)
    return fig


def forces_figure(traj: Trajectory) -> Figure:
    """The generalized forces Q_i(t) (N·m revolute, N prismatic), one subplot per joint,
    stacked and sharing the t axis (s).

    Parameters
    ----------
    traj
        The simulated motion; ``traj.tau`` shape (m, n).
    """
    n = traj.robot.dof
    fig = _figure(6.4, max(2.0, 1.6 * n + 0.8))
    axes = np.atleast_1d(fig.subplots(n, 1, sharex=True, squeeze=False)[:, 0])
    for i, (ax, joint) in enumerate(zip(axes, traj.robot.joints, strict=True)):
        ax.plot(traj.t, traj.tau[:, i])
        ax.set_ylabel(f"{joint.force.name} ({_units(joint.kind)[3]})")
        ax.grid(True)
    axes[0].set_title("generalized forces of the drives")
    axes[-1].set_xlabel("t (s)")
    return fig


def tracking_figure(traj: Trajectory) -> Figure:
    """The tracking error ``q_d - q`` of every joint (rad or m), one subplot each, stacked and
    sharing the t axis (s); ``traj.reference`` must be set.

    Raises
    ------
    ValueError
        The trajectory carries no reference.
    """
    error = traj.tracking_error
    if error is None:
        raise ValueError("traj.reference is not set: no tracking error to plot")
    n = traj.robot.dof
    fig = _figure(6.4, max(2.0, 1.6 * n + 0.8))
    axes = np.atleast_1d(fig.subplots(n, 1, sharex=True, squeeze=False)[:, 0])
    for i, (ax, joint) in enumerate(zip(axes, traj.robot.joints, strict=True)):
        ax.plot(traj.t, error[:, i])
        ax.set_ylabel(f"e{i + 1} ({_units(joint.kind)[0]})")
        ax.grid(True)
    axes[0].set_title("tracking error q_d - q")
    axes[-1].set_xlabel("t (s)")
    return fig


def comparison_figure(
    t: np.ndarray,
    curves: Sequence[tuple[str, np.ndarray]],
    title: str,
    ylabel: str,
) -> Figure:
    """Several labelled curves over the same times, e.g. the paper's formula beside the
    simulation.

    The first curve is the reference (the simulation), drawn solid; the others are dashed.
    NaN and infinite values leave gaps. When another curve runs off the reference's range
    by orders of magnitude (more than :data:`OFF_SCALE` times the reference's size), the
    y-limits stay those of the reference and that curve's label gets " (off scale)".

    Parameters
    ----------
    t
        Times, shape (m,), s.
    curves
        ``(label, values)`` pairs, ``values`` shape (m,), in the unit of ``ylabel``.
    title, ylabel
        Axis title and y label (with its unit, e.g. ``"q1 (rad)"``).

    Raises
    ------
    ValueError
        No curves, or a curve whose length differs from ``t``.
    """
    t = np.asarray(t, dtype=float).reshape(-1)
    if not curves:
        raise ValueError("comparison_figure: no curves")
    checked = []
    for label, values in curves:
        v = np.asarray(values, dtype=float).reshape(-1)
        if v.shape != t.shape:
            raise ValueError(f"curve {label!r}: {v.size} values for {t.size} times")
        checked.append((label, v))
    fig = _figure()
    ax = fig.add_subplot()
    (label0, y0), rest = checked[0], checked[1:]
    _draw_curves(ax, t, y0, label0, [(label, t, v) for label, v in rest])
    ax.set_title(title)
    ax.set_xlabel("t (s)")
    ax.set_ylabel(ylabel)
    ax.grid(True)
    ax.legend()
    return fig


def save_figures(
    figures: Mapping[str, Figure],
    folder: str | Path,
    formats: Sequence[str] = ("png", "svg"),
    prefix: str = "",
) -> list[Path]:
    """Write every figure as ``folder/{prefix}{key}.{fmt}``, atomically.

    Each picture is rendered into memory first and then written with
    :func:`robomodel.core.files.atomic_write_bytes`, so an interrupted run never leaves a
    half-written file. The folder is created if needed. Figures stay open (they are not
    registered with pyplot; nothing global is closed).

    Parameters
    ----------
    figures
        Figures by key (the file name stem).
    folder
        Target folder.
    formats
        File formats matplotlib can write (``"png"``, ``"svg"``, ``"pdf"``...), 120 dpi.
    prefix
        Prepended to every file name (e.g. ``"mp5-"``).

    Returns
    -------
    list of Path
        The files written, figure by figure and format by format in the order given.
    """
    import matplotlib

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    written = []
    for key, fig in figures.items():
        _thin_lines(fig)
        for fmt in formats:
            buf = io.BytesIO()
            with matplotlib.rc_context({"agg.path.chunksize": 10_000}):
                try:
                    fig.savefig(buf, format=fmt, dpi=120, bbox_inches="tight")
                except (ValueError, OverflowError, RuntimeError) as exc:
                    # values near the double range defeat matplotlib's ticks: the file stays,
                    # saying why, so that a report that shows it is still whole
                    warnings.warn(f"figure {key}: cannot be drawn ({exc})", stacklevel=2)
                    buf = io.BytesIO()
                    _placeholder(key, exc).savefig(buf, format=fmt, dpi=120)
            written.append(atomic_write_bytes(folder / f"{prefix}{key}.{fmt}", buf.getvalue()))
    return written


def _placeholder(key: str, exc: Exception) -> Figure:
    fig = _figure(6.4, 1.2)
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
make 20 MB SVGs, with nothing more to see at 120 dpi than 20 000 points show."""


def _thin_lines(fig: Figure) -> None:
    """Keep every k-th point of the long curves of ``fig`` (and the last), k as needed."""
    for ax in fig.axes:
        for line in ax.get_lines():
            x, y = (np.asarray(v) for v in line.get_data())
            if x.size > MAX_LINE_POINTS:
                k = -(-x.size // MAX_LINE_POINTS)
                keep = np.unique(np.append(np.arange(0, x.size, k), x.size - 1))
                line.set_data(x[keep], y[keep])


def error_figure(
    t: np.ndarray, curves: Sequence[tuple[str, np.ndarray]], title: str, ylabel: str
) -> Figure:
    """Absolute errors over time on a logarithmic axis (zeros and non-finite values leave
    gaps), e.g. an approximation against the integrated motion.

    Parameters
    ----------
    t : (m,) s
    curves : ``(label, |error|)`` pairs, each of shape (m,), in the unit of ``ylabel``
    """
    fig = _figure()
    ax = fig.add_subplot()
    for label, values in curves:
        v = np.abs(np.asarray(values, dtype=float).reshape(-1))
        v = np.where(np.isfinite(v) & (v > 0), v, np.nan)
        ax.semilogy(t, v, label=label)
    ax.set_title(title)
    ax.set_xlabel("t (s)")
    ax.set_ylabel(ylabel)
    ax.grid(True, which="both", alpha=0.4)
    ax.legend()
    return fig


def backbone_figure(
    curves: Sequence[tuple[str, np.ndarray, np.ndarray]], linear: Sequence[float], xlabel: str
) -> Figure:
    """Amplitude–frequency (backbone) curves of nonlinear oscillation modes.

    Parameters
    ----------
    curves : ``(label, amplitudes, frequencies)``; amplitudes in the unit of ``xlabel``,
        frequencies in rad/s
    linear : the linear (small-amplitude) frequencies, rad/s, drawn as dotted lines
    """
    fig = _figure()
    ax = fig.add_subplot()
    for label, amp, freq in curves:
        ax.plot(amp, freq, "o-", label=label)
    for w in linear:
        ax.axhline(w, linestyle=":", color="grey")
    ax.set_xlabel(xlabel)
    ax.set_ylabel("frequency (rad/s)")
    ax.set_title("amplitude–frequency relation (normal form)")
    ax.grid(True)
    if curves:
        ax.legend()
    return fig
