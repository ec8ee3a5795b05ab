"""``robomodel sweep`` and ``robomodel sizing`` end to end: the files (parquet and CSV hold
the same numbers), the report, a sweep stopped part way and started again computing only
what is missing (and ending as if never stopped), another sweep replacing the folder, and
mistakes answered in one line.

What the reports and ``sweep.json`` say (the largest forces, where, per payload) and what the
figures show are checked against the points' own numbers in ``results.parquet``, recomputed
here with pyarrow and numpy alone: the tests read the files a user reads, not the functions
that write them.
"""

from __future__ import annotations

import csv
import json
from pathlib import Path

import matplotlib.image
import numpy as np
import pyarrow.parquet as pq
import pytest
from cli_runner import run_cli
from matplotlib.collections import QuadMesh
from matplotlib.figure import Figure
from repo_paths import EXAMPLES

from robomodel.studies import sweep as sweep_module
from robomodel.studies.sweep.run import read_results

SWEEP = ["sweep", "mp5", "--param", "m5=5:40:4", "--param", "a4=0.2:0.5:3",
         "--forces", "10*sin(t),5,800,sin(3*t),0", "--t-end", "0.5", "--samples", "21",
         "--no-progress"]  # fmt: skip

FINISHED = ("completed", "reached")
"""The statuses of the points whose forces count (the others have none to size a drive)."""


def parquet_columns(path: Path) -> dict[str, np.ndarray]:
    """``results.parquet`` read with pyarrow alone (a missing number as NaN)."""
    table = pq.read_table(path)
    return {name: table.column(name).to_numpy(zero_copy_only=False) for name in table.column_names}


def markdown_tables(text: str) -> list[list[list[str]]]:
    """Every table of a Markdown text: rows of stripped cells, the ``|---|`` line left out."""
    tables, rows = [], []
    for line in [*text.splitlines(), ""]:
        if line.startswith("|"):
            if not set(line) <= set("|-: "):
                rows.append([cell.strip() for cell in line.strip().strip("|").split("|")])
        elif rows:
            tables.append(rows)
            rows = []
    return tables


def drawn_figures(monkeypatch) -> list[Figure]:
    """The figures a command saves, in the order it saves them (each once)."""
    drawn: list[Figure] = []
    save = Figure.savefig

    def keep(fig, *args, **kwargs):
        if not any(fig is f for f in drawn):
            drawn.append(fig)
        return save(fig, *args, **kwargs)

    monkeypatch.setattr(Figure, "savefig", keep)
    return drawn


def assert_not_blank(png: Path) -> np.ndarray:
    """The picture's pixels, after checking it shows something (many colours, not one)."""
    pixels = matplotlib.image.imread(png)
    assert pixels.ndim == 3 and pixels.shape[2] == 4 and min(pixels.shape[:2]) > 100, pixels.shape
    rgba = np.round(255 * pixels).astype(np.uint8)  # PNG: 4 channels of 0..1
    colours = np.unique(np.ascontiguousarray(rgba).view(np.uint32))  # one number a colour
    assert len(colours) > 50, f"{png.name}: {len(colours)} colours"
    return pixels


def test_a_sweep_writes_its_results_and_report(tmp_path, monkeypatch):
    out = tmp_path / "sweep"
    drawn = drawn_figures(monkeypatch)
    status, printed, err = run_cli(*SWEEP, "--out", str(out), "--workers", "2")
    assert status == 0, err
    assert "12 points: 12 completed" in printed
    names = {p.name for p in out.iterdir()}
    assert {"results.parquet", "results.csv", "sweep.json", "report.md", "report.html"} <= names
    assert not (out / "chunks").exists() or not any((out / "chunks").iterdir())
    results = read_results(out / "results.parquet")
    assert results["point"].tolist() == list(range(12))
    assert sorted(set(results["m5"].tolist())) == pytest.approx([5, 16.6666667, 28.3333333, 40])
    with (out / "results.csv").open() as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 12 and list(rows[0]) == list(results)
    for k in (0, 7):
        assert float(rows[k]["q3_final"]) == results["q3_final"][k]  # CSV keeps every digit
        assert rows[k]["status"] == "completed" and rows[k]["message"] == ""
    summary = json.loads((out / "sweep.json").read_text())
    assert summary["complete"] and summary["points"] == 12
    assert summary["statuses"] == {"completed": 12}
    assert [d["joint"] for d in summary["drives"]] == ["q1", "q2", "q3", "q4", "q5"]
    assert "![final_state](figures/final_state.png)" in (out / "report.md").read_text()
    page = (out / "report.html").read_text()
    assert "data:image/png;base64," in page and "figures/" not in page.split("<body")[-1]
    # the heat map shows each joint's final position on the 4 x 3 grid of (m5, a4), exactly
    # the parquet's column reshaped (forces of time alone: no peak-force figure)
    assert_not_blank(out / "figures" / "final_state.png")
    assert len(drawn) == 1
    columns = parquet_columns(out / "results.parquet")
    m5, a4 = np.unique(columns["m5"]), np.unique(columns["a4"])
    panels = [ax for ax in drawn[0].axes if ax.get_xlabel() == "m5"]
    assert len(panels) == 5 and all(ax.get_ylabel() == "a4" for ax in panels)
    for j, ax in enumerate(panels):
        (mesh,) = [c for c in ax.collections if isinstance(c, QuadMesh)]
        want = np.full((len(a4), len(m5)), np.nan)
        for k in range(12):
            row, col = np.searchsorted(a4, columns["a4"][k]), np.searchsorted(m5, columns["m5"][k])
            want[row, col] = columns[f"q{j + 1}_final"][k]
        assert np.array_equal(np.ma.getdata(mesh.get_array()), want), f"q{j + 1}"
        assert not np.ma.is_masked(mesh.get_array())


def test_a_stopped_sweep_resumes_and_ends_as_if_never_stopped(tmp_path, monkeypatch):
    whole = tmp_path / "whole"
    assert run_cli(*SWEEP, "--out", str(whole), "--workers", "1")[0] == 0
    real = sweep_module.execution.evaluate_chunk
    calls = []

    def stop_at_the_third(spec, rows):
        calls.append(len(rows["point"]))
        if len(calls) == 3:
            raise KeyboardInterrupt
        return real(spec, rows)

    monkeypatch.setattr(sweep_module.execution, "evaluate_chunk", stop_at_the_third)
    out = tmp_path / "resumed"
    status, _, err = run_cli(*SWEEP, "--out", str(out), "--workers", "1")
    assert status == 130 and "interrupted" in err
    assert (out / "INCOMPLETE.txt").exists()
    kept = sorted((out / "chunks").glob("*.parquet"))
    assert len(kept) == 2  # the two chunks that finished
    done = sum(calls[:2])
    monkeypatch.setattr(sweep_module.execution, "evaluate_chunk", real)
    status, printed, err = run_cli(*SWEEP, "--out", str(out), "--workers", "1")
    assert status == 0, err
    assert f"({done} kept from before)" in printed
    assert f"{12 - done} computed" in printed
    assert not (out / "INCOMPLETE.txt").exists()
    a, b = read_results(whole / "results.parquet"), read_results(out / "results.parquet")
    for column in a:
        if column in ("status", "message"):
            assert list(a[column]) == list(b[column])
        else:
            assert np.array_equal(a[column], b[column]), column
    # started again once more: nothing is left to compute
    status, printed, _ = run_cli(*SWEEP, "--out", str(out), "--workers", "1")
    assert status == 0 and "0 computed" in printed and "(12 kept from before)" in printed


def test_another_sweep_replaces_the_folder(tmp_path):
    out = tmp_path / "sweep"
    assert run_cli(*SWEEP, "--out", str(out), "--workers", "1")[0] == 0
    first = assert_not_blank(out / "figures" / "final_state.png")
    other = [a if a != "m5=5:40:4" else "m5=5:40:2" for a in SWEEP]
    status, printed, _ = run_cli(*other, "--out", str(out), "--workers", "1")
    assert status == 0 and "6 points: 6 completed" in printed and "kept" not in printed
    assert len(read_results(out / "results.parquet")["point"]) == 6
    second = assert_not_blank(out / "figures" / "final_state.png")  # the new sweep's picture
    assert first.shape != second.shape or not np.array_equal(first, second)


NEEDS = [
    ("peak_Q", "largest_peak_force", "at_peak"),
    ("rms_Q", "largest_rms_force", "at_rms"),
    ("peak_qd", "largest_peak_velocity", "at_peak_velocity"),
]
"""The parquet's column per drive, ``sweep.json``'s largest of it, and where that is."""


def assert_sizing_is_the_points(out: Path) -> None:
    """``sweep.json``'s and the report's largest forces, where they occur, and the report's
    per-payload tables are what ``results.parquet``'s points give (recomputed here).

    ``sweep.json`` keeps every digit: its numbers must be the points' exactly. The report
    shows 4 significant digits: its text must be the recomputed numbers written so.
    """
    columns = parquet_columns(out / "results.parquet")
    drives = json.loads((out / "sweep.json").read_text())["drives"]
    tables = markdown_tables((out / "report.md").read_text())
    finished = np.isin(columns["status"], FINISHED)
    assert finished.any()
    inputs = ("point", "payload", "x", "y", "z")
    # each drive's largest need over every finished point, and a point that needs it
    (overall,) = [t for t in tables if t[0][0] == "drive"]
    assert [row[0] for row in overall[1:]] == [d["joint"] for d in drives]
    for j, (d, row) in enumerate(zip(drives, overall[1:], strict=True)):
        at = {}
        for column, largest, where in NEEDS:
            values = columns[f"{column}{j + 1}"]
            want = values[finished].max()
            assert d[largest] == want, (d["joint"], largest, d[largest], want)
            (k,) = np.flatnonzero(columns["point"] == d[where]["point"])
            assert finished[k] and values[k] == want, (d["joint"], where)  # it occurs there
            assert d[where] == {c: columns[c][k].item() for c in inputs}, (d["joint"], where)
            at[where] = k
        limit = d["force_limit"]
        within = None if limit is None else bool(d["largest_peak_force"] <= limit)
        assert d.get("within_limit") == within, d["joint"]
        unit, k = d["unit"], at["at_peak"]
        assert row[1] == f"{d['largest_peak_force']:.4g} {unit}"
        assert row[2] == ", ".join(f"{c} = {columns[c][k]:.4g}" for c in inputs[1:])
        assert row[3] == f"{d['largest_rms_force']:.4g} {unit}"
        assert row[5] == f"{d['largest_peak_velocity']:.4g} {d['velocity_unit']}"
    # per payload, each drive's largest peak then RMS force over the targets it reached
    payloads = np.unique(columns["payload"])
    per_payload = [t for t in tables if t[0][0] == "payload (kg)"]
    assert len(per_payload) == 2
    for metric, table in zip(("peak", "rms"), per_payload, strict=True):
        assert table[0][2:] == [f"{d['joint']} ({d['unit']})" for d in drives]
        body = [row for row in table[1:] if row[0] != "force limit"]
        assert [row[0] for row in body] == [f"{p:g}" for p in payloads]
        for row, payload in zip(body, payloads, strict=True):
            mine = columns["payload"] == payload
            here = mine & finished
            assert row[1] == f"{here.sum()} of {mine.sum()}"
            for j, d in enumerate(drives):
                if not here.any():
                    assert row[2 + j] == ""
                    continue
                need = columns[f"{metric}_Q{j + 1}"][here].max()
                limit = d["force_limit"]
                beyond = metric == "peak" and limit is not None and need > limit
                assert row[2 + j] == (f"**{need:.4g}**" if beyond else f"{need:.4g}"), (
                    metric, payload, d["joint"])  # fmt: skip


@pytest.fixture(scope="module")
def sizing(tmp_path_factory) -> tuple[Path, str, list[Figure]]:
    """mp5 sized for 0 and 10 kg at 8 targets: its folder, what it printed, its figures."""
    out = tmp_path_factory.mktemp("sizing") / "sizing"
    with pytest.MonkeyPatch.context() as patch:
        drawn = drawn_figures(patch)
        status, printed, err = run_cli("sizing", "mp5", "--payload", "0:10:2", "--target-count",
                                       "8", "--duration", "1.5", "--samples", "41", "--out", out,
                                       "--workers", "1", "--no-progress")  # fmt: skip
    assert status == 0, err
    return out, printed, drawn


def test_sizing_reports_each_drive_per_payload(sizing):
    out, printed, _ = sizing
    assert "16 points: 16 reached" in printed
    report = (out / "report.md").read_text()
    assert "## Drive sizing" in report and "| 10 | 8 of 8 |" in report
    results = read_results(out / "results.parquet")
    light, heavy = results["payload"] == 0, results["payload"] == 10
    # the same targets: the lift (q3, N) needs more with 10 kg in the gripper at every one
    assert np.all(results["peak_Q3"][heavy] > results["peak_Q3"][light])


def test_sizing_says_what_the_points_need(sizing):
    assert_sizing_is_the_points(sizing[0])


def test_sizing_figures_show_what_the_points_need(sizing):
    out, _, drawn = sizing
    for name in ("peak_force", "workspace_force"):
        assert_not_blank(out / "figures" / f"{name}.png")
    columns = parquet_columns(out / "results.parquet")
    finished = np.isin(columns["status"], FINISHED)
    payloads = np.unique(columns["payload"])
    curves = [ax for fig in drawn for ax in fig.axes if ax.get_xlabel() == "payload (kg)"]
    spaces = [ax for fig in drawn for ax in fig.axes if ax.name == "3d"]
    assert len(curves) == len(spaces) == 5
    targets = np.column_stack([columns["x"], columns["y"], columns["z"]])
    places, which = np.unique(targets, axis=0, return_inverse=True)
    assert len(places) == 8
    for j in range(5):
        peak = np.where(finished, columns[f"peak_Q{j + 1}"], np.nan)
        # the curve: the largest peak force at each payload, over the targets
        (line,) = curves[j].get_lines()
        assert np.array_equal(line.get_xdata(), payloads)
        want = [np.nanmax(peak[columns["payload"] == p]) for p in payloads]
        assert np.array_equal(line.get_ydata(), want), f"peak_Q{j + 1}"
        # the workspace: each target coloured by its largest peak force over the payloads
        shown = np.ma.getdata(spaces[j].collections[0].get_array())
        want = [np.nanmax(peak[which.reshape(-1) == t]) for t in range(len(places))]
        assert np.array_equal(np.sort(shown), np.sort(want)), f"peak_Q{j + 1}"


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--param", "m6=1:2:2"], "no parameter 'm6'"),
        (["--param", "m5=1:2:x"], "N must be a whole number"),
        (["--param", "m4=-5:40:3"], "m4 = -5: mp5.toml: link 4 'wrist', field 'mass': must not"),
        (["--sample", "lhs"], "--points"),
        (["--metrics", "tool_error"], "--metrics tool_error: needs targets to reach"),
        (["--scheduler", "nowhere"], "'local' or a Dask address"),
        (["--workers", "0"], "--workers: must be at least 1"),
        (["--q0", "1,2"], "q0"),
        (["--samples", "1"], "--samples"),
        (["--set", "m5=3"], "--set m5: the parameter is also swept"),
        (["--param", "payload=-1:2:3"], "a mass must not be negative"),
        (["--metrics", "peak_forces"], "did you mean 'peak_force'"),
    ],
)
def test_mistakes_are_one_line(tmp_path, args, message):
    base = [a for a in SWEEP]
    status, _, err = run_cli(*base, *args, "--out", str(tmp_path / "x"))
    assert status == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("robomodel: error:") and message in lines[0]
    assert not (tmp_path / "x").exists()  # no half-written results folder


def test_a_sweep_needs_forces_or_targets(tmp_path):
    status, _, err = run_cli("sweep", "mp5", "--param", "m5=1:2:2", "--out", tmp_path / "x")
    assert status == 2  # argparse's refusal
    assert "one of the arguments --forces --reach --targets is required" in err


def test_points_whose_task_failed_are_computed_again(tmp_path, monkeypatch):
    # a chunk lost with its worker records 'error' for its points; the same sweep again
    # computes those, and keeps the others
    real = sweep_module.execution.evaluate_chunk
    calls = []

    def lose_the_second(spec, rows):
        calls.append(1)
        if len(calls) == 2:
            return sweep_module.failed_chunk(spec, rows, ConnectionError("worker lost"))
        return real(spec, rows)

    monkeypatch.setattr(sweep_module.execution, "evaluate_chunk", lose_the_second)
    out = tmp_path / "sweep"
    status, printed, _ = run_cli(*SWEEP, "--out", str(out), "--workers", "1")
    assert status == 0 and "error" in printed
    lost = read_results(out / "results.parquet")
    failed = [k for k, s in enumerate(lost["status"]) if s == "error"]
    assert failed and lost["message"][failed[0]] == "ConnectionError: worker lost"
    monkeypatch.setattr(sweep_module.execution, "evaluate_chunk", real)
    status, printed, _ = run_cli(*SWEEP, "--out", str(out), "--workers", "1")
    assert status == 0 and f"{len(failed)} computed" in printed and "12 completed" in printed
    again = read_results(out / "results.parquet")
    assert again["point"].tolist() == list(range(12))
    kept = [k for k in range(12) if k not in failed]
    assert np.array_equal(again["q3_final"][kept], lost["q3_final"][kept])


def test_a_point_is_robomodel_simulate_with_set(tmp_path):
    # the command a user would compare against: simulate --set with the point's values
    out = tmp_path / "sweep"
    assert run_cli(*SWEEP, "--out", str(out), "--workers", "1")[0] == 0
    results = read_results(out / "results.parquet")
    k = 7
    values = f"m5={float(results['m5'][k])!r},a4={float(results['a4'][k])!r}"
    alone = tmp_path / "alone"
    status, _, err = run_cli("simulate", "mp5", "--set", values, "--forces",
                             "10*sin(t),5,800,sin(3*t),0", "--t-end", "0.5", "--samples", "21",
                             "--out", alone, "--no-plots", "--no-progress")  # fmt: skip
    assert status == 0, err
    with (alone / "trajectory.csv").open() as f:
        last = list(csv.DictReader(f))[-1]
    for j in range(1, 6):
        assert results[f"q{j}_final"][k] == pytest.approx(float(last[f"q{j}"]), abs=1e-10)
        assert results[f"qd{j}_final"][k] == pytest.approx(float(last[f"qd{j}"]), abs=1e-10)
    assert results["z_final"][k] == pytest.approx(float(last["z"]), abs=1e-10)


def test_needs_beyond_the_limits_are_said(tmp_path):
    # planar3's drives are limited to 40, 20 and 5 N·m and 3, 3, 4 rad/s: 3 kg moved in 1 s
    # needs more, which the console, the report and sweep.json say
    out = tmp_path / "sizing"
    args = ["sizing", EXAMPLES / "planar3.toml", "--payload", "0:3:2", "--target-count", "6",
            "--duration", "1", "--samples", "101", "--out", str(out), "--workers", "1",
            "--no-progress"]  # fmt: skip
    status, _, err = run_cli(*args)
    assert status == 0, err
    assert_sizing_is_the_points(out)  # with force limits: bold where a need is beyond
    assert "warning: q3 needs" in err and "beyond its force limit 5 N·m" in err
    report = (out / "report.md").read_text()
    assert "**5 N·m: exceeded**" in report and "Beyond the robot file's limits" in report
    drives = json.loads((out / "sweep.json").read_text())["drives"]
    assert drives[2]["within_limit"] is False
    results = read_results(out / "results.parquet")
    assert set(results["within_limits"].tolist()) <= {0.0, 1.0}
    heavy = results["payload"] == 3
    assert np.all(results["within_limits"][heavy] == 0.0)
    assert np.all(results["peak_qd1"] > 0)  # rad/s


def test_a_sweep_where_no_point_finishes_says_so(tmp_path):
    status, printed, err = run_cli("sweep", "mp5", "--param", "m5=5:40:2", "--reach", "5,5,5",
                                   "--out", tmp_path / "x", "--workers", "1",
                                   "--no-progress")  # fmt: skip
    assert status == 1
    assert "2 points: 2 unreachable" in printed
    assert "no point finished" in err
    assert "No point finished" in (tmp_path / "x" / "report.md").read_text()


def test_a_chunk_that_fails_locally_is_recorded_and_the_sweep_goes_on(tmp_path,
                                                                       monkeypatch):  # fmt: skip
    real = sweep_module.execution.evaluate_chunk
    calls = []

    def fail_the_second(spec, rows):
        calls.append(1)
        if len(calls) == 2:
            raise MemoryError("Unable to allocate 488. MiB")
        return real(spec, rows)

    monkeypatch.setattr(sweep_module.execution, "evaluate_chunk", fail_the_second)
    out = tmp_path / "sweep"
    status, printed, err = run_cli(*SWEEP, "--out", str(out), "--workers", "1")
    assert status == 0, err
    results = read_results(out / "results.parquet")
    failed = [m for m in results["message"] if m]
    assert failed and all(m == "MemoryError: Unable to allocate 488. MiB" for m in failed)
    assert "completed" in set(results["status"])


KILLED = """
import glob, os, signal, sys, time
sys.path.insert(0, {tests!r})
from cli_runner import run_cli
from robomodel.studies import sweep as sweep_module

real = sweep_module.execution.evaluate_chunk
calls = []

def killed_at_the_third(spec, rows):
    calls.append(1)
    if len(calls) == 3:
        # once the writer has stored the first two chunks (on a busy machine it may not yet
        # have, and a rerun would rightly find nothing to keep)
        stored = os.path.join({parent!r}, ".killed.partial-*", "chunks", "*.parquet")
        deadline = time.monotonic() + 60
        while len(glob.glob(stored)) < 2 and time.monotonic() < deadline:
            time.sleep(0.05)
        os.kill(os.getpid(), signal.SIGKILL)  # no handler runs, nothing is cleaned up
    return real(spec, rows)

sweep_module.execution.evaluate_chunk = killed_at_the_third
run_cli(*{args!r})
"""


def test_a_killed_sweep_resumes_from_what_it_left(tmp_path):
    # SIGKILL left .NAME.partial-PID for good and the rerun started from zero (issue 25)
    import subprocess
    import sys

    out = tmp_path / "killed"
    args = [*SWEEP, "--out", str(out), "--workers", "1"]
    script = KILLED.format(
        tests=str(Path(__file__).parent), args=[str(a) for a in args], parent=str(tmp_path)
    )
    proc = subprocess.run([sys.executable, "-c", script], capture_output=True, timeout=300)
    assert proc.returncode == -9, proc.stderr.decode()[-2000:]
    partials = list(tmp_path.glob(".killed.partial-*"))
    assert len(partials) == 1 and not out.exists()
    status, printed, err = run_cli(*args)
    assert status == 0, err
    assert "kept from before" in printed and "(0 kept" not in printed
    assert not list(tmp_path.glob(".killed.partial-*"))  # read, then removed
    assert len(read_results(out / "results.parquet")["point"]) == 12


def test_a_second_sweep_into_a_busy_folder_is_refused_naming_the_first(tmp_path):
    import subprocess
    import sys

    out = tmp_path / "busy"
    hold = (
        "import sys, time\nfrom robomodel.core.locks import folder_lock\n"
        "with folder_lock(sys.argv[1]):\n    print('held', flush=True)\n    time.sleep(60)\n"
    )
    holder = subprocess.Popen(
        [sys.executable, "-c", hold, str(out.resolve())], stdout=subprocess.PIPE, text=True
    )
    try:
        assert holder.stdout.readline().strip() == "held"
        status, _, err = run_cli(*SWEEP, "--out", str(out), "--workers", "1")
    finally:
        holder.kill()
        holder.wait()
    errors = [line for line in err.splitlines() if line.startswith("robomodel: error:")]
    assert status == 2 and len(errors) == 1, err
    assert f"process {holder.pid}) is writing into it" in errors[0]
    assert not out.exists()


def test_a_rerun_after_a_stop_in_the_figures_writes_the_report(tmp_path, monkeypatch):
    # every point was done and results.parquet written when Ctrl-C came: the rerun found the
    # sweep "complete" and left INCOMPLETE.txt and no report (issue 25)
    from robomodel.reports import sweep_report

    def stopped(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(sweep_report, "sweep_figures", stopped)
    out = tmp_path / "stopped"
    status, _, _ = run_cli(*SWEEP, "--out", str(out), "--workers", "1")
    assert status == 130 and (out / "INCOMPLETE.txt").exists()
    assert (out / "results.parquet").exists() and not (out / "report.md").exists()
    monkeypatch.undo()
    status, printed, err = run_cli(*SWEEP, "--out", str(out), "--workers", "1")
    assert status == 0, err
    assert "0 computed" in printed and "(12 kept from before)" in printed
    assert (out / "report.md").exists() and (out / "figures" / "final_state.png").exists()
    assert not (out / "INCOMPLETE.txt").exists()


def test_sizing_for_a_cycle_with_the_fastest_motion(tmp_path):
    out = tmp_path / "fast"
    status, printed, err = run_cli(
        "sizing", EXAMPLES / "ur5.toml", "--payload", "0:2:2", "--target-count", "3",
        "--motion", "fastest", "--cycle", "1.5", "--out", out, "--workers", "1",
    )  # fmt: skip
    assert status == 0, err
    results = read_results(out / "results.parquet")
    assert set(results["status"]) == {"reached"}
    # within the cycle; shorter where holding the arm up is what sets the drives
    assert np.all(results["duration"] <= 1.5) and np.all(results["duration"] > 0.5)
    report = (out / "report.md").read_text(encoding="utf-8")
    assert "on the fastest motion" in report and "Quintic peak:" in report
    status, _, err = run_cli(
        "sizing", "mp5", "--payload", "0:1:2", "--motion", "fastest", "--out", tmp_path / "x"
    )
    assert status == 2 and "gives no force limits" in err and not (tmp_path / "x").exists()
