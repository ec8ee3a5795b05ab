"""Figures of a simulated motion: the right keys, units, data, files and off-scale handling."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
from matplotlib.backends.backend_agg import FigureCanvasAgg

from robomodel.description.robot_file import load_robot
from robomodel.reports.figures import (
    DENSE_POINTS,
    DPI,
    comparison_figure,
    comparison_panels,
    energy_figure,
    figure_formats,
    forces_figure,
    joint_figures,
    save_figures,
    tool_figures,
)
from robomodel.studies.simulation import simulate

TOL = 1e-12


@pytest.fixture(scope="module")
def traj():
    return simulate(load_robot("mp5"), [10, 5, 700, 2, 0.01], 1.0, samples=101)


@pytest.fixture(scope="module")
def joints(traj):
    return joint_figures(traj)


def test_joint_figure_keys(traj, joints):
    assert list(joints) == ["q", "qd", "qdd"]  # one figure per quantity
    assert all(isinstance(f.canvas, FigureCanvasAgg) for f in joints.values())
    assert all(len(f.axes) == 5 for f in joints.values())  # a panel per joint
    assert all(f.get_layout_engine() is None for f in joints.values())  # drawn once
    assert list(joint_figures(traj, quantities=("qd",))) == ["qd"]


def test_joint_units_titles_and_grid(traj, joints):
    labels = {key: [ax.get_ylabel() for ax in fig.axes] for key, fig in joints.items()}
    assert labels["q"] == ["q1 (rad)", "q2 (rad)", "q3 (m)", "q4 (rad)", "q5 (rad)"]
    assert labels["qd"][2] == "qd3 (m/s)" and labels["qd"][0] == "qd1 (rad/s)"
    assert labels["qdd"][2] == "qdd3 (m/s²)" and labels["qdd"][0] == "qdd1 (rad/s²)"
    q1 = joints["q"].axes[0]
    assert [ax.get_xlabel() for ax in joints["q"].axes] == ["", "", "", "", "t (s)"]
    assert q1.get_title() == "joint positions q(t)"
    assert joints["qd"].axes[0].get_title() == "joint velocities qd(t)"
    assert q1.get_legend() is None  # no overlays: one curve, no legend
    assert_one_t_axis(joints["q"], traj.t)


def assert_one_t_axis(fig, t):
    """Every panel spans t; the bottom one has the t ticks and grid, the others the same
    vertical grid lines without ticks."""
    *inner, bottom = fig.axes
    assert all(ax.get_xlim() == (t[0], t[-1]) for ax in fig.axes)
    bottom.figure.canvas.draw()
    ticks = [x for x in bottom.get_xticks() if t[0] <= x <= t[-1]]
    assert len(ticks) >= 3 and all(g.get_visible() for g in bottom.get_xgridlines())
    for ax in inner:
        assert len(ax.get_xticks()) == 0
        (grid,) = ax.collections
        np.testing.assert_allclose([seg[0, 0] for seg in grid.get_segments()], ticks, atol=TOL)


def test_joint_lines_are_the_trajectory(traj, joints):
    for prefix, data in (("q", traj.q), ("qd", traj.qd), ("qdd", traj.qdd)):
        for i, ax in enumerate(joints[prefix].axes):
            (line,) = ax.lines
            np.testing.assert_allclose(line.get_xdata(), traj.t, rtol=0, atol=TOL)
            np.testing.assert_allclose(line.get_ydata(), data[:, i], rtol=0, atol=TOL)


def test_a_joint_named_apart_from_its_symbol_is_labelled_with_both(traj):
    from dataclasses import replace

    robot = traj.robot
    links = list(robot.links)
    links[0] = replace(links[0], joint=replace(links[0].joint, label="column"))
    named = replace(traj, robot=replace(robot, links=tuple(links)))  # as a URDF's joints are
    fig = joint_figures(named, quantities=("qd",))["qd"]
    assert fig.axes[0].get_ylabel() == "column: qd1 (rad/s)"
    assert fig.axes[1].get_ylabel() == "qd2 (rad/s)"


def test_overlays_dashed_with_legend(traj):
    paper = 0.095 * traj.t**2  # the paper's closed form of the lift, m
    figs = joint_figures(traj, overlays={"q3": [("paper (9)", traj.t, paper)]})
    ax = figs["q"].axes[2]
    assert len(ax.lines) == 2
    assert ax.lines[1].get_linestyle() == "--"
    np.testing.assert_allclose(ax.lines[1].get_ydata(), paper, rtol=0, atol=TOL)
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert labels == ["simulation", "paper (9)"]
    np.testing.assert_allclose(ax.lines[0].get_ydata(), ax.lines[1].get_ydata(), atol=1e-8)
    assert [len(a.lines) for a in figs["q"].axes] == [1, 1, 2, 1, 1]
    assert figs["q"].axes[0].get_legend() is None and len(figs["qd"].axes[2].lines) == 1
    with pytest.raises(ValueError, match="unknown figures"):
        joint_figures(traj, overlays={"q9": [("x", traj.t, paper)]})


def test_one_legend_for_a_run_of_panels_with_the_same_overlays(traj):
    same = {f"q{i}": [("plan", traj.t, traj.q[:, i - 1])] for i in (1, 2)}
    other = {"q4": [("paper", traj.t, traj.q[:, 3])]}
    axes = joint_figures(traj, overlays=same | other, quantities=("q",))["q"].axes
    assert [a.get_legend() is not None for a in axes] == [True, False, False, True, False]


def test_tool_figures(traj):
    target = (0.1, 0.2, 0.7)
    figs = tool_figures(traj, target=target)
    assert list(figs) == ["tool_path"]  # the planes and space in one figure
    fig = figs["tool_path"]
    planes, ax3 = fig.axes[:3], fig.axes[3]
    for ax, (a, b) in zip(planes, ((0, 1), (0, 2), (1, 2)), strict=True):
        path, start, end, goal = ax.lines
        np.testing.assert_allclose(path.get_xdata(), traj.tool[:, a], rtol=0, atol=TOL)
        np.testing.assert_allclose(path.get_ydata(), traj.tool[:, b], rtol=0, atol=TOL)
        assert start.get_marker() == "o" and end.get_marker() == "s"
        assert goal.get_marker() == "x"
        assert (goal.get_xdata()[0], goal.get_ydata()[0]) == (target[a], target[b])
        np.testing.assert_allclose(end.get_xdata(), traj.tool[-1:, a], rtol=0, atol=TOL)
        assert ax.get_aspect() == 1.0
        assert ax.get_xlabel() == f"{'xyz'[a]} (m)" and ax.get_ylabel() == f"{'xyz'[b]} (m)"
        assert ax.get_title() == f"{'xyz'[a]}{'xyz'[b]} plane"
    (legend,) = fig.legends  # one for the four panels
    assert [t.get_text() for t in legend.get_texts()] == [
        "gripper path",
        "start, t = 0 s",
        "end, t = 1 s",
        "target",
    ]
    assert ax3.name == "3d"
    path, start, end, goal = ax3.lines
    np.testing.assert_allclose(np.array(path.get_data_3d()).T, traj.tool, rtol=0, atol=TOL)
    assert start.get_marker() == "o" and end.get_marker() == "s"
    assert goal.get_marker() == "x"
    np.testing.assert_allclose(np.ravel(goal.get_data_3d()), target, rtol=0, atol=TOL)
    assert [len(ax.lines) for ax in tool_figures(traj)["tool_path"].axes] == [3, 3, 3, 3]


def test_workspace_figure(traj):
    from robomodel.reports.figures import workspace_figures

    rng = np.random.default_rng(0)
    points = rng.uniform(-0.5, 0.5, (3000, 3))
    (fig,) = workspace_figures(points, target=(0.1, 0.2, 0.3)).values()
    for ax, (a, b) in zip(fig.axes[:3], ((0, 1), (0, 2), (1, 2)), strict=True):
        (dots,) = ax.collections
        np.testing.assert_array_equal(dots.get_offsets(), points[:, [a, b]])
        assert dots.get_rasterized()  # 3000 points: pixels in an SVG
        assert ax.lines[0].get_xdata()[0] == (0.1, 0.2, 0.3)[a]
    assert fig.axes[3].name == "3d" and len(fig.legends) == 1


def test_energy_figure(traj):
    fig = energy_figure(traj)
    top, bottom = fig.axes
    for line, values in zip(top.lines, (traj.T, traj.P, traj.energy, traj.work), strict=True):
        np.testing.assert_allclose(line.get_ydata(), values, rtol=0, atol=1e-9)
    np.testing.assert_allclose(bottom.lines[0].get_ydata(), traj.energy_residual, atol=TOL)
    assert f"{traj.relative_energy_residual:.1e}" in bottom.get_title()
    assert "e-" in bottom.get_title()
    assert top.get_ylabel() == "energy (J)" and bottom.get_ylabel() == "residual (J)"


def test_forces_figure(traj):
    fig = forces_figure(traj)
    assert len(fig.axes) == 5
    assert [ax.get_ylabel() for ax in fig.axes] == [
        "Q1 (N·m)",
        "Q2 (N·m)",
        "Q3 (N)",
        "Q4 (N·m)",
        "Q5 (N·m)",
    ]
    for i, ax in enumerate(fig.axes):
        np.testing.assert_allclose(ax.lines[0].get_ydata(), traj.tau[:, i], rtol=0, atol=TOL)
    assert fig.axes[-1].get_xlabel() == "t (s)"
    assert_one_t_axis(fig, traj.t)


def test_save_figures(tmp_path, joints, traj):
    figures = {"q": joints["q"], "energy": energy_figure(traj)}
    out = tmp_path / "figures"
    assert save_figures(figures, out, prefix="mp5-") == [out / "mp5-q.png", out / "mp5-energy.png"]
    paths = save_figures(figures, out, formats=("png", "svg"), prefix="mp5-")
    names = ["mp5-q.png", "mp5-q.svg", "mp5-energy.png", "mp5-energy.svg"]
    assert paths == [out / n for n in names]
    assert sorted(p.name for p in out.iterdir()) == sorted(p.name for p in paths)  # no temps
    for p in paths:
        data = p.read_bytes()
        assert len(data) > 1000
        if p.suffix == ".png":
            assert data.startswith(b"\x89PNG")
        else:
            assert b"<svg" in data[:2000]
    assert save_figures({}, out) == []
    assert save_figures(figures, tmp_path / "none", formats=()) == []
    assert not (tmp_path / "none").exists()  # nothing to write: no folder


def test_figure_formats():
    assert figure_formats() == ("png",)
    assert figure_formats(svg=True) == ("png", "svg")
    assert figure_formats(plots=False) == figure_formats(plots=False, svg=True) == ()


def test_a_png_is_as_wide_as_the_figure_at_the_resolution(tmp_path, joints):
    import struct

    (path,) = save_figures({"q": joints["q"]}, tmp_path)
    width, height = struct.unpack(">II", path.read_bytes()[16:24])  # the IHDR chunk
    w, h = joints["q"].get_size_inches()
    assert (width, height) == (round(w * DPI), round(h * DPI))  # no "tight" crop, no 2nd pass


def test_dense_curves_are_rasterized_in_an_svg_and_sparse_ones_stay_vectors(tmp_path, traj):
    from matplotlib.figure import Figure

    fig = Figure()
    ax = fig.add_subplot()
    t = np.linspace(0.0, 1.0, DENSE_POINTS + 1)
    (dense,) = ax.plot(t, np.sin(7 * t))
    (sparse,) = ax.plot(t[::10], np.cos(7 * t[::10]))
    (svg,) = save_figures({"d": fig}, tmp_path, formats=("svg",))
    assert dense.get_rasterized() and not sparse.get_rasterized()
    text = svg.read_text()
    assert "<image" in text  # the dense curve, as pixels
    assert text.count("<path") >= 2  # the sparse curve and the axes stay vectors


def test_comparison_panels(traj):
    panels = [
        (f"tau{j + 1} (N·m)", [("measured", traj.tau[:, j]), ("predicted", 2 * traj.tau[:, j])])
        for j in range(2)
    ]
    fig = comparison_panels(traj.t, panels, "drive forces")
    top, bottom = fig.axes
    assert top.get_title() == "drive forces" and bottom.get_xlabel() == "t (s)"
    assert [ax.get_ylabel() for ax in fig.axes] == ["tau1 (N·m)", "tau2 (N·m)"]
    np.testing.assert_allclose(bottom.lines[1].get_ydata(), 2 * traj.tau[:, 1], rtol=0, atol=TOL)
    assert bottom.lines[1].get_linestyle() == "--"
    assert top.get_legend() is not None and bottom.get_legend() is None  # the same curves
    errors = comparison_panels(traj.t, [("e (rad)", [("a", -traj.q[:, 0])])], "e", log=True)
    (ax,) = errors.axes
    assert ax.get_yscale() == "log"
    np.testing.assert_allclose(ax.lines[0].get_ydata()[1:], np.abs(traj.q[1:, 0]), rtol=0)
    assert np.isnan(ax.lines[0].get_ydata()[0])  # q1(0) = 0: a gap on a log axis
    with pytest.raises(ValueError, match="values for"):
        comparison_panels(traj.t, [("y", [("a", traj.t[:-1])])], "x")
    with pytest.raises(ValueError, match="no panels"):
        comparison_panels(traj.t, [], "x")


def test_comparison_off_scale_keeps_the_simulation_limits(traj):
    sim = traj.q[:, 0]
    fig = comparison_figure(
        traj.t, [("simulation", sim), ("paper", 1e6 * sim)], "q1(t)", "q1 (rad)"
    )
    ax = fig.axes[0]
    lo, hi = ax.get_ylim()
    span = sim.max() - sim.min()
    assert sim.min() - 0.2 * span <= lo <= sim.min()
    assert sim.max() <= hi <= sim.max() + 0.2 * span
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert labels == ["simulation", "paper (off scale)"]
    assert ax.get_title() == "q1(t)" and ax.get_ylabel() == "q1 (rad)"


def test_comparison_nan_inf_and_near_curves(traj):
    sim = traj.q[:, 0]
    gappy = np.where(traj.t > 0.5, np.nan, sim * 1.01)
    blown = np.where(traj.t > 0.9, np.inf, sim)
    fig = comparison_figure(
        traj.t,
        [("simulation", sim), ("gappy", gappy), ("blown", blown), ("empty", np.full(101, np.nan))],
        "q1(t)",
        "q1 (rad)",
    )
    ax = fig.axes[0]
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert labels == ["simulation", "gappy", "blown (off scale)", "empty (no finite values)"]
    lo, hi = ax.get_ylim()
    assert np.isfinite(lo) and np.isfinite(hi) and hi - lo < 1
    assert np.isnan(ax.lines[2].get_ydata()[-1])  # inf drawn as a gap
    # a curve on the same scale is not flagged, and autoscaling includes it
    fig = comparison_figure(traj.t, [("a", sim), ("b", 2 * sim)], "t", "y")
    assert fig.axes[0].get_ylim()[1] >= 2 * sim.max()
    with pytest.raises(ValueError, match="values for"):
        comparison_figure(traj.t, [("a", sim[:-1])], "t", "y")
    with pytest.raises(ValueError, match="no curves"):
        comparison_figure(traj.t, [], "t", "y")


def test_no_pyplot():
    code = "import sys, robomodel.reports.figures; sys.exit('matplotlib.pyplot' in sys.modules)"
    assert subprocess.run([sys.executable, "-c", code], check=False).returncode == 0


def test_tracking_figure_plots_the_reference_error(traj):
    from dataclasses import replace

    from robomodel.reports import figures as plots

    with pytest.raises(ValueError, match="reference"):
        plots.tracking_figure(traj)
    ref = traj.q + 1e-3
    fig = plots.tracking_figure(replace(traj, reference=ref))
    axes = fig.axes
    assert len(axes) == traj.robot.dof
    assert np.allclose(axes[0].lines[0].get_ydata(), 1e-3, rtol=0, atol=1e-15)
    assert axes[2].get_ylabel() == "e3 (m)"


def test_a_figure_matplotlib_cannot_draw_is_kept_as_a_note(tmp_path):
    from matplotlib.figure import Figure

    from robomodel.reports.figures import save_figures

    fig = Figure()
    fig.add_subplot().plot([0.0, 1.0], [-1e308, 1e308])
    with pytest.warns(UserWarning, match="figure huge: cannot be drawn"):
        (path,) = save_figures({"huge": fig}, tmp_path, formats=("png",))
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_a_million_points_are_drawn_as_twenty_thousand(tmp_path):
    from matplotlib.figure import Figure

    from robomodel.reports.figures import MAX_LINE_POINTS, save_figures

    fig = Figure()
    t = np.linspace(0.0, 1.0, 1_000_001)
    (line,) = fig.add_subplot().plot(t, np.sin(t))
    save_figures({"long": fig}, tmp_path, formats=("png",))
    x, _ = line.get_data()
    assert len(x) <= MAX_LINE_POINTS + 1 and x[-1] == 1.0
