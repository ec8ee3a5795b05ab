"""Figures of a simulated motion: joint curves, the gripper's path, energies and drive forces.

One figure per quantity, every joint in it: q(t), q̇(t), q̈(t), the forces Q(t) and the
tracking error each stack one panel per joint over a shared t axis, labelled with the joint's
name and SI unit; the gripper's path is one figure of four panels (the xy, xz, yz planes and
space). PNG by default (:data:`FORMATS`), SVG only when asked (:func:`figure_formats`).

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
>>> list(joint_figures(traj)), list(tool_figures(traj))
(['q', 'qd', 'qdd'], ['tool_path'])
>>> [ax.get_ylabel() for ax in joint_figures(traj)["q"].axes][:3]
['q1 (rad)', 'q2 (rad)', 'q3 (m)']
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence

import numpy as np
from matplotlib import rcParams
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.ticker import MaxNLocator, NullLocator
from mpl_toolkits.mplot3d import Axes3D  # noqa: F401  (registers the "3d" projection)

from robomodel.reports.figure_files import (
    DENSE_POINTS,
    DPI,
    FORMATS,
    MAX_LINE_POINTS,
    figure_formats,
    save_figures,
)
from robomodel.studies.trajectory import Trajectory

__all__ = [
    "OFF_SCALE",
    "backbone_figure",
    "comparison_figure",
    "comparison_panels",
    "DENSE_POINTS",
    "DPI",
    "FORMATS",
    "MAX_LINE_POINTS",
    "error_figure",
    "energy_figure",
    "figure_formats",
    "forces_figure",
    "joint_figures",
    "new_figure",
    "save_figures",
    "stacked_figure",
    "tool_figures",
    "tracking_figure",
    "workspace_figures",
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
    """A new figure on its own Agg canvas (not known to pyplot), inches, laid out by
    matplotlib's constrained layout (for colour bars and panels of any kind; it costs a
    second drawing pass when saved)."""
    fig = Figure(figsize=(width, height), layout="constrained")
    FigureCanvasAgg(fig)
    return fig


MARGINS = {"left": 0.95, "right": 0.25, "bottom": 0.55, "top": 0.45}
"""The fixed margins of the figures of a motion, inches: room for the tick labels and the y
label on the left, the x label below, the title above. A fixed layout is drawn once when
saved; a layout engine draws every figure twice (it measures, then draws)."""


def _figure(
    width: float = 6.4, height: float = 4.0, *, gap: float = 0.0, **margins: float
) -> Figure:
    """A figure on its own Agg canvas with fixed margins (inches, :data:`MARGINS` unless
    given) and ``gap`` inches between panels; no layout engine."""
    m = MARGINS | margins
    fig = Figure(figsize=(width, height), layout="none")
    FigureCanvasAgg(fig)
    fig.subplots_adjust(
        left=m["left"] / width,
        right=1 - m["right"] / width,
        bottom=m["bottom"] / height,
        top=1 - m["top"] / height,
        hspace=gap,
        wspace=gap,
    )
    return fig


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


_QUANTITIES = (("q", "positions"), ("qd", "velocities"), ("qdd", "accelerations"))


def _joint_label(joint, name: str, unit: str) -> str:
    """``"q3 (m)"``, or ``"shoulder_pan: q1 (rad)"`` for a joint with its own name (a URDF
    joint's, ``joint.label``)."""
    head = f"{joint.label}: {name}" if joint.label else name
    return f"{head} ({unit})"


PANEL_HEIGHT = 1.4
"""The height of one joint's panel in a stacked figure, inches."""


def stacked_figure(
    n: int, t: np.ndarray | None = None, width: float = 6.4
) -> tuple[Figure, np.ndarray]:
    """A figure of ``n`` panels (one per joint) stacked over one t axis, on its own Agg
    canvas with fixed margins; returns the figure and its axes, top to bottom, shape (n,).

    With the times ``t`` (s, shape (m,)) every panel spans ``t[0] .. t[-1]`` and only the
    bottom one has t ticks (label it ``"t (s)"``); the others draw the same vertical grid
    lines as one line collection, without ticks: a tick is the most costly thing matplotlib
    draws, and an inner panel's would be hidden anyway.
    """
    gap = 0.12  # in, between panels
    fig = _figure(width, n * PANEL_HEIGHT + (n - 1) * gap + MARGINS["top"] + MARGINS["bottom"])
    fig.subplots_adjust(hspace=gap / PANEL_HEIGHT)
    t = None if t is None else np.asarray(t, dtype=float).reshape(-1)
    if t is None or t.size < 2 or not np.all(np.isfinite(t[[0, -1]])) or t[-1] <= t[0]:
        return fig, np.atleast_1d(fig.subplots(n, 1, sharex=True, squeeze=False)[:, 0])
    axes = np.atleast_1d(fig.subplots(n, 1, squeeze=False)[:, 0])
    for ax in axes:
        ax.set_xlim(t[0], t[-1])
        ax.yaxis.set_major_locator(MaxNLocator(nbins=4, steps=[1, 2, 2.5, 5, 10]))
    ticks = axes[-1].xaxis.get_majorticklocs()
    ticks = ticks[(ticks >= t[0]) & (ticks <= t[-1])]
    grid = {"color": rcParams["grid.color"], "linewidth": rcParams["grid.linewidth"]}
    for ax in axes[:-1]:
        ax.xaxis.set_major_locator(NullLocator())
        ax.xaxis.set_minor_locator(NullLocator())
        ax.vlines(ticks, 0, 1, transform=ax.get_xaxis_transform(), zorder=0.5, **grid)
    return fig, axes


_stacked = stacked_figure


def joint_figures(
    traj: Trajectory,
    overlays: Mapping[str, Sequence[Overlay]] | None = None,
    quantities: Sequence[str] = ("q", "qd", "qdd"),
) -> dict[str, Figure]:
    """q(t), q̇(t) and q̈(t): one figure per quantity, one panel per joint.

    Parameters
    ----------
    traj
        The simulated motion: ``traj.t`` shape (m,) in s, ``traj.q``, ``traj.qd``,
        ``traj.qdd`` shape (m, n) in rad, rad/s, rad/s² (revolute) or m, m/s, m/s²
        (prismatic).
    overlays
        Extra curves per joint panel, ``{"q1": [(label, t, values), ...]}`` (keys ``q1..qn``,
        ``qd1..qdn``, ``qdd1..qddn``, 1-based) with ``t`` and ``values`` 1-d of equal length
        (s and the joint's unit), e.g. the paper's printed formulas. They are drawn dashed in
        that joint's panel; a legend names them in the first panel of each run of panels
        with the same labels. A curve that runs off by orders of magnitude keeps
        the simulation's y-limits and is labelled "(off scale)".
    quantities
        Which of ``"q"``, ``"qd"``, ``"qdd"`` to draw.

    Returns
    -------
    dict of str to Figure
        Keys ``q``, ``qd``, ``qdd`` (those asked for), in that order; panel ``i``
        (``fig.axes[i]``) is joint ``i + 1``, its y label the joint's name and unit (e.g.
        ``"q3 (m)"``), the bottom panel's x label ``"t (s)"``.

    Raises
    ------
    ValueError
        An overlay for a panel that does not exist, or a malformed overlay curve.
    """
    n = traj.robot.dof
    panels = [f"{p}{i}" for p, _ in _QUANTITIES for i in range(1, n + 1)]
    overlays = dict(overlays or {})
    unknown = sorted(set(overlays) - set(panels))
    if unknown:
        raise ValueError(f"overlays for unknown figures {unknown}; the panels are {panels}")
    figures: dict[str, Figure] = {}
    data = (traj.q, traj.qd, traj.qdd)
    for order, (prefix, what) in enumerate(_QUANTITIES):
        if prefix not in quantities:
            continue
        fig, axes = _stacked(n, traj.t)
        shown: list[str] = []  # the labels of the last legend drawn
        for i, (ax, joint) in enumerate(zip(axes, traj.robot.joints, strict=True)):
            name = (joint.symbol, joint.velocity, joint.acceleration)[order].name
            extra = overlays.get(f"{prefix}{i + 1}", ())
            _draw_curves(ax, traj.t, data[order][:, i], "simulation", extra)
            ax.set_ylabel(_joint_label(joint, name, _units(joint.kind)[order]))
            ax.grid(True)
            labels = [line.get_label() for line in ax.lines]
            if extra and labels != shown:  # a legend where the curves change, not repeated
                ax.legend(fontsize="small")
                shown = labels
        axes[0].set_title(f"joint {what} {prefix}(t)")
        axes[-1].set_xlabel("t (s)")
        figures[prefix] = fig
    return figures


def _plane_panels(fig: Figure) -> tuple[list[Axes], Axes]:
    """The xy, xz and yz panels and the 3-d one of a 2 × 2 figure (at most 6 ticks an axis:
    an equal aspect would stretch the shorter one to a dozen)."""
    planes = [fig.add_subplot(2, 2, k) for k in (1, 2, 3)]
    for ax in planes:
        for axis in (ax.xaxis, ax.yaxis):
            axis.set_major_locator(MaxNLocator(nbins=5, steps=[1, 2, 2.5, 5, 10]))
    return planes, fig.add_subplot(2, 2, 4, projection="3d")


def _space_labels(ax: Axes, title: str) -> None:
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_zlabel("z (m)")
    ax.set_title(title)


def tool_figures(traj: Trajectory, target: Sequence[float] | None = None) -> dict[str, Figure]:
    """The gripper's path ``traj.tool`` (shape (m, 3), m) in the planes and in space.

    Parameters
    ----------
    traj
        The simulated motion.
    target
        A point ``(x, y, z)`` in m to mark with an x in every panel (a goal), or None.

    Returns
    -------
    dict of str to Figure
        ``{"tool_path": figure}``: four panels, the xy, xz and yz projections with equal
        aspect and the path in space, drawn alike; the start is marked with a circle, the end
        with a square, the target with an x; one legend for all four.
    """
    path = np.asarray(traj.tool, dtype=float)
    if path.ndim != 2 or path.shape[1] != 3:
        raise ValueError(f"traj.tool: expected shape (m, 3), got {path.shape}")
    goal = None
    if target is not None:
        goal = np.asarray(target, dtype=float).reshape(-1)
        if goal.size != 3:
            raise ValueError(f"target: expected 3 coordinates (m), got {goal.size}")
    fig = _figure(9.0, 8.6, top=0.75, right=0.6, gap=0.35)
    planes, space = _plane_panels(fig)
    for ax, (key, (a, b)) in zip(planes, _PLANES.items(), strict=True):
        ax.plot(path[:, a], path[:, b], label="gripper path")
        ax.plot(path[:1, a], path[:1, b], "o", label=f"start, t = {traj.t[0]:.3g} s")
        ax.plot(path[-1:, a], path[-1:, b], "s", label=f"end, t = {traj.t[-1]:.3g} s")
        if goal is not None:
            ax.plot([goal[a]], [goal[b]], "x", markersize=10, label="target")
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_xlabel(f"{'xyz'[a]} (m)")
        ax.set_ylabel(f"{'xyz'[b]} (m)")
        ax.set_title(f"{key} plane")
        ax.grid(True)
    space.plot(path[:, 0], path[:, 1], path[:, 2])
    space.plot(path[:1, 0], path[:1, 1], path[:1, 2], "o")
    space.plot(path[-1:, 0], path[-1:, 1], path[-1:, 2], "s")
    if goal is not None:
        space.plot([goal[0]], [goal[1]], [goal[2]], "x", markersize=10)
    _space_labels(space, "in space")
    space.set_aspect("equal", adjustable="datalim")
    # one legend for the four panels (the same curves and markers in each)
    fig.legend(*planes[0].get_legend_handles_labels(), loc="upper right", fontsize="small")
    fig.suptitle("gripper path")
    return {"tool_path": fig}


def workspace_figures(
    points: np.ndarray, target: Sequence[float] | None = None
) -> dict[str, Figure]:
    """Sampled reachable tool points (shape (N, 3), m) in the planes and in space.

    Returns
    -------
    dict of str to Figure
        ``{"workspace": figure}``: the xy, xz, yz projections and the points in space, with
        the target (if given) marked by an x; the projections' points are rasterized in an
        SVG.
    """
    pts = np.asarray(points, dtype=float).reshape(-1, 3)
    goal = None if target is None else np.asarray(target, dtype=float).reshape(3)
    fig = _figure(9.0, 8.6, top=0.75, right=0.6, gap=0.35)
    planes, space = _plane_panels(fig)
    for ax, (key, (a, b)) in zip(planes, _PLANES.items(), strict=True):
        ax.scatter(
            pts[:, a], pts[:, b], s=2, alpha=0.3, label="reachable (sampled)", rasterized=True
        )
        if goal is not None:
            ax.plot([goal[a]], [goal[b]], "x", color="red", markersize=10, label="target")
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_xlabel(f"{'xyz'[a]} (m)")
        ax.set_ylabel(f"{'xyz'[b]} (m)")
        ax.set_title(f"{key} plane")
        ax.grid(True)
    space.scatter(*pts.T, s=1, alpha=0.2)  # 3-d: mplot3d does not rasterize
    if goal is not None:
        space.plot([goal[0]], [goal[1]], [goal[2]], "x", color="red", markersize=10)
    _space_labels(space, "in space")
    fig.legend(*planes[0].get_legend_handles_labels(), loc="upper right", fontsize="small")
    fig.suptitle("workspace")
    return {"workspace": fig}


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
    fig.subplots_adjust(hspace=0.25)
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
    """The generalized forces Q_i(t) (N·m revolute, N prismatic), one panel per joint,
    stacked and sharing the t axis (s), with the robot file's force limits dashed (a
    time-optimal motion runs along them).

    Parameters
    ----------
    traj
        The simulated motion; ``traj.tau`` shape (m, n).
    """
    fig, axes = _stacked(traj.robot.dof, traj.t)
    for i, (ax, joint) in enumerate(zip(axes, traj.robot.joints, strict=True)):
        ax.plot(traj.t, traj.tau[:, i])
        limit = traj.robot.links[i].limits.force
        if limit is not None:
            for side in (-limit, limit):
                ax.axhline(side, color="tab:red", linestyle="--", linewidth=0.8)
        ax.set_ylabel(_joint_label(joint, joint.force.name, _units(joint.kind)[3]))
        ax.grid(True)
    axes[0].set_title("generalized forces of the drives Q(t)")
    axes[-1].set_xlabel("t (s)")
    return fig


def tracking_figure(traj: Trajectory) -> Figure:
    """The tracking error ``q_d - q`` of every joint (rad or m), one panel each, stacked and
    sharing the t axis (s); ``traj.reference`` must be set.

    Raises
    ------
    ValueError
        The trajectory carries no reference.
    """
    error = traj.tracking_error
    if error is None:
        raise ValueError("traj.reference is not set: no tracking error to plot")
    fig, axes = _stacked(traj.robot.dof, traj.t)
    for i, (ax, joint) in enumerate(zip(axes, traj.robot.joints, strict=True)):
        ax.plot(traj.t, error[:, i])
        ax.set_ylabel(_joint_label(joint, f"e{i + 1}", _units(joint.kind)[0]))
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


def comparison_panels(
    t: np.ndarray,
    panels: Sequence[tuple[str, Sequence[tuple[str, np.ndarray]]]],
    title: str,
    *,
    log: bool = False,
) -> Figure:
    """:func:`comparison_figure` for several joints at once: one stacked panel each.

    Parameters
    ----------
    t
        Times, shape (m,), s, shared by every panel.
    panels
        ``(ylabel, curves)`` per panel, top to bottom: the y label with its unit (e.g.
        ``"tau1 (N·m)"``) and ``(label, values)`` pairs of shape (m,), the first the
        reference (solid), the others dashed, with the off-scale rule of
        :func:`comparison_figure`. A legend names them in the first panel of each run of
        panels with the same labels.
    title
        Over the top panel.
    log
        Absolute values on a logarithmic axis instead (errors; zeros leave gaps).

    Raises
    ------
    ValueError
        No panels, a panel without curves, or a curve whose length differs from ``t``.
    """
    t = np.asarray(t, dtype=float).reshape(-1)
    if not panels:
        raise ValueError("comparison_panels: no panels")
    fig, axes = stacked_figure(len(panels), t)
    shown: list[str] = []  # the labels of the last legend drawn
    for ax, (ylabel, curves) in zip(axes, panels, strict=True):
        if not curves:
            raise ValueError(f"comparison_panels: no curves for {ylabel!r}")
        checked = []
        for label, values in curves:
            v = np.asarray(values, dtype=float).reshape(-1)
            if v.shape != t.shape:
                raise ValueError(f"curve {label!r}: {v.size} values for {t.size} times")
            checked.append((label, v))
        if log:
            for label, v in checked:
                v = np.abs(v)
                ax.semilogy(t, np.where(np.isfinite(v) & (v > 0), v, np.nan), label=label)
        else:
            (label0, y0), rest = checked[0], checked[1:]
            _draw_curves(ax, t, y0, label0, [(label, t, v) for label, v in rest])
        ax.set_ylabel(ylabel)
        ax.grid(True, which="both" if log else "major", alpha=0.4 if log else 1.0)
        labels = [line.get_label() for line in ax.lines]
        if labels != shown:  # a legend where the curves change, not in every panel
            ax.legend(fontsize="small")
            shown = labels
    axes[0].set_title(title)
    axes[-1].set_xlabel("t (s)")
    return fig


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
