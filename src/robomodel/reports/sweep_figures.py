"""The figures of a sweep: what each drive must deliver over the swept parameters and over
the workspace.

* ``peak_force`` (reaching) — each drive's peak force over the parameters: a heat map over
  the first two swept parameters of a grid (the largest over the others and over the
  targets), a scatter coloured by the force for Latin-hypercube and random points, a curve
  for one parameter;
* ``final_state`` (simulating) — the same for where the forces take each joint at the end,
  and ``peak_force`` too where the forces depend on the state (constant forces or forces
  of time alone have the same peaks at every point);
* ``workspace_force`` (reaching) — the targets in space, coloured by the peak force each
  drive needs to reach them (the largest over the parameters), one panel per drive.

Points that did not finish (a limit, unreachable, an error) are left out of the colours.
"""

from __future__ import annotations

import math

import numpy as np
from matplotlib.figure import Figure

from robomodel.description.robot import Robot
from robomodel.reports.figures import new_figure
from robomodel.studies.sweep import OK, SweepSpec

__all__ = ["sweep_figures"]


def _panels(n: int) -> tuple[int, int]:
    cols = min(n, 3)
    return math.ceil(n / cols), cols


def _label(robot: Robot, j: int, column: str = "peak_Q") -> str:
    joint = robot.joints[j]
    if column == "peak_Q":
        return f"{joint.name}: peak |Q| ({joint.force_unit})"
    return f"{joint.name} at the end ({joint.unit})"


def _scale(values: np.ndarray, column: str) -> dict:
    """Colours from 0 for a force magnitude (a constant 0 is not shown as -0.1 .. 0.1)."""
    if column != "peak_Q":
        return {}
    top = np.nanmax(values) if np.any(np.isfinite(values)) else 0.0
    return {"vmin": 0.0, "vmax": top if top > 0 else 1.0}


def _axis(name: str) -> str:
    return "payload (kg)" if name == "payload" else name


def _column(column: str, j: int) -> str:
    return f"peak_Q{j + 1}" if column == "peak_Q" else f"q{j + 1}_final"


def _largest_by(keys: np.ndarray, values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The distinct rows of ``keys`` and the largest finite ``values`` at each."""
    unique, inverse = np.unique(keys, axis=0, return_inverse=True)
    inverse = inverse.reshape(-1)
    best = np.full(len(unique), -np.inf)
    finite = np.isfinite(values)
    np.maximum.at(best, inverse[finite], values[finite])
    best[np.isneginf(best)] = np.nan
    return unique, best


def _parameter_figure(
    spec: SweepSpec, robot: Robot, results: dict, column: str = "peak_Q"
) -> Figure | None:
    names = spec.names
    if not names or _column(column, 0) not in results:
        return None
    n = robot.dof
    rows, cols = _panels(n)
    fig = new_figure(4.2 * cols, 3.4 * rows)
    ok = np.isin(results["status"], OK)
    grid = spec.sample == "grid" and len(names) >= 2
    for j in range(n):
        ax = fig.add_subplot(rows, cols, j + 1)
        peak = np.where(ok, results[_column(column, j)], np.nan)
        label = _label(robot, j, column)
        if len(names) == 1:
            keys, best = _largest_by(results[names[0]].reshape(-1, 1), peak)
            ax.plot(keys[:, 0], best, "o-", markersize=3)
            ax.set_xlabel(_axis(names[0]))
            ax.set_ylabel(label)
            ax.grid(True)
            continue
        x, y = results[names[0]], results[names[1]]
        if grid:
            keys, best = _largest_by(np.column_stack([x, y]), peak)
            xs, ys = np.unique(keys[:, 0]), np.unique(keys[:, 1])
            image = np.full((len(ys), len(xs)), np.nan)
            image[np.searchsorted(ys, keys[:, 1]), np.searchsorted(xs, keys[:, 0])] = best
            # rasterized: a 500 x 400 grid as vectors is a 190 MB SVG
            shown = ax.pcolormesh(
                xs,
                ys,
                image,
                shading="nearest",
                cmap="viridis",
                rasterized=True,
                **_scale(best, column),
            )
        else:
            shown = ax.scatter(
                x, y, c=peak, s=12, cmap="viridis", rasterized=len(x) > 2000, **_scale(peak, column)
            )
        fig.colorbar(shown, ax=ax, label=label)
        ax.set_xlabel(_axis(names[0]))
        ax.set_ylabel(_axis(names[1]))
    others = f"; largest over {', '.join(names[2:])}" if len(names) > 2 else ""
    targets = "; largest over the targets" if spec.mode == "reach" else ""
    what = "peak drive force" if column == "peak_Q" else "where the forces take each joint"
    fig.suptitle(f"{what} over the parameters{others}{targets}")
    return fig


def _workspace_figure(spec: SweepSpec, robot: Robot, results: dict) -> Figure | None:
    if spec.mode != "reach":
        return None
    n = robot.dof
    rows, cols = _panels(n)
    fig = new_figure(4.4 * cols, 4.0 * rows)
    ok = np.isin(results["status"], OK)
    points = np.column_stack([results["x"], results["y"], results["z"]])
    for j in range(n):
        ax = fig.add_subplot(rows, cols, j + 1, projection="3d")
        peak = np.where(ok, results[f"peak_Q{j + 1}"], np.nan)
        keys, best = _largest_by(points, peak)
        reached = np.isfinite(best)
        colours = _scale(best[reached], "peak_Q")
        shown = ax.scatter(
            *keys[reached].T,
            c=best[reached],
            s=10,
            cmap="plasma",
            rasterized=len(keys) > 2000,
            **colours,
        )
        if np.any(~reached):
            ax.scatter(*keys[~reached].T, marker="x", color="grey", s=10, label="not reached")
            ax.legend(loc="upper left", fontsize="small")
        fig.colorbar(shown, ax=ax, shrink=0.7, pad=0.12, label=_label(robot, j))
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        ax.set_zlabel("z (m)")
    over = " (largest over the parameters)" if spec.names else ""
    fig.suptitle(f"the drive force needed to reach each target{over}")
    return fig


def sweep_figures(spec: SweepSpec, robot: Robot, results: dict) -> dict[str, Figure]:
    """The sweep's figures (see the module's text), keyed by file name.

    Parameters
    ----------
    spec
        The sweep.
    robot
        The robot (joint names and units).
    results
        Every point's result columns (``spec.columns()``).
    """
    figures = {}
    if spec.mode == "forces":
        made = {"final_state": _parameter_figure(spec, robot, results, "q_final")}
        peaks = [results.get(f"peak_Q{j + 1}") for j in range(robot.dof)]
        ok = np.isin(results["status"], OK)
        if any(p is not None and np.ptp(np.nan_to_num(p[ok])) > 0 for p in peaks if ok.any()):
            # forces that depend on the state (a damper, a spring): their peaks vary too
            made["peak_force"] = _parameter_figure(spec, robot, results)
    elif "peak_Q1" in results:
        made = {
            "peak_force": _parameter_figure(spec, robot, results),
            "workspace_force": _workspace_figure(spec, robot, results),
        }
    else:
        made = {}
    figures = {k: fig for k, fig in made.items() if fig is not None}
    return figures
