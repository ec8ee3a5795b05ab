"""``robomodel sweep`` and ``robomodel sizing`` end to end: the files (parquet and CSV hold
the same numbers), the report, a sweep stopped part way and started again computing only
what is missing (and ending as if never stopped), another sweep replacing the folder, and
mistakes answered in one line."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest

from robomodel.cli import main
from robomodel.studies import sweep as sweep_module
from robomodel.studies.sweep.run import read_results

SWEEP = ["sweep", "mp5", "--param", "m5=5:40:4", "--param", "a4=0.2:0.5:3",
         "--forces", "10*sin(t),5,800,sin(3*t),0", "--t-end", "0.5", "--samples", "21",
         "--no-progress"]  # fmt: skip


def run(args, capsys) -> tuple[int, str, str]:
    status = main(args)
    out, err = capsys.readouterr()
    return status, out, err


def test_a_sweep_writes_its_results_and_report(tmp_path, capsys):
    out = tmp_path / "sweep"
    status, printed, err = run([*SWEEP, "--out", str(out), "--workers", "2"], capsys)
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
    assert (out / "figures" / "final_state.png").stat().st_size > 1000
    assert "![final_state](figures/final_state.png)" in (out / "report.md").read_text()
    page = (out / "report.html").read_text()
    assert "data:image/png;base64," in page and "figures/" not in page.split("<body")[-1]


def test_a_stopped_sweep_resumes_and_ends_as_if_never_stopped(tmp_path, capsys, monkeypatch):
    whole = tmp_path / "whole"
    assert run([*SWEEP, "--out", str(whole), "--workers", "1"], capsys)[0] == 0
    real = sweep_module.execution.evaluate_chunk
    calls = []

    def stop_at_the_third(spec, rows):
        calls.append(len(rows["point"]))
        if len(calls) == 3:
            raise KeyboardInterrupt
        return real(spec, rows)

    monkeypatch.setattr(sweep_module.execution, "evaluate_chunk", stop_at_the_third)
    out = tmp_path / "resumed"
    status, _, err = run([*SWEEP, "--out", str(out), "--workers", "1"], capsys)
    assert status == 130 and "interrupted" in err
    assert (out / "INCOMPLETE.txt").exists()
    kept = sorted((out / "chunks").glob("*.parquet"))
    assert len(kept) == 2  # the two chunks that finished
    done = sum(calls[:2])
    monkeypatch.setattr(sweep_module.execution, "evaluate_chunk", real)
    status, printed, err = run([*SWEEP, "--out", str(out), "--workers", "1"], capsys)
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
    status, printed, _ = run([*SWEEP, "--out", str(out), "--workers", "1"], capsys)
    assert status == 0 and "0 computed" in printed and "(12 kept from before)" in printed


def test_another_sweep_replaces_the_folder(tmp_path, capsys):
    out = tmp_path / "sweep"
    assert run([*SWEEP, "--out", str(out), "--workers", "1"], capsys)[0] == 0
    other = [a if a != "m5=5:40:4" else "m5=5:40:2" for a in SWEEP]
    status, printed, _ = run([*other, "--out", str(out), "--workers", "1"], capsys)
    assert status == 0 and "6 points: 6 completed" in printed and "kept" not in printed
    assert len(read_results(out / "results.parquet")["point"]) == 6


def test_sizing_reports_each_drive_per_payload(tmp_path, capsys):
    out = tmp_path / "sizing"
    status, printed, err = run(["sizing", "mp5", "--payload", "0:10:2", "--target-count", "8",
                                "--duration", "1.5", "--samples", "41", "--out", str(out),
                                "--workers", "1", "--no-progress"], capsys)  # fmt: skip
    assert status == 0, err
    assert "16 points: 16 reached" in printed
    report = (out / "report.md").read_text()
    assert "## Drive sizing" in report and "| 10 | 8 of 8 |" in report
    results = read_results(out / "results.parquet")
    light, heavy = results["payload"] == 0, results["payload"] == 10
    # the same targets: the lift (q3, N) needs more with 10 kg in the gripper at every one
    assert np.all(results["peak_Q3"][heavy] > results["peak_Q3"][light])
    assert (out / "figures" / "workspace_force.png").exists()


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--param", "m6=1:2:2"], "no parameter 'm6'"),
        (["--param", "m5=1:2:x"], "N must be a whole number"),
        (["--param", "m4=-5:40:3"], "m4 = -5: mp5.toml: link 4 'wrist', field 'mass': must not"),
        (["--sample", "lhs"], "--points"),
        (["--metrics", "tool_error"], "tool_error: needs --reach"),
        (["--scheduler", "nowhere"], "'local' or a Dask address"),
        (["--workers", "0"], "--workers: must be at least 1"),
        (["--q0", "1,2"], "q0"),
        (["--samples", "1"], "--samples"),
        (["--set", "m5=3"], "--set m5: the parameter is also swept"),
        (["--param", "payload=-1:2:3"], "a mass must not be negative"),
        (["--metrics", "peak_forces"], "did you mean 'peak_force'"),
    ],
)
def test_mistakes_are_one_line(tmp_path, capsys, args, message):
    base = [a for a in SWEEP]
    status, _, err = run([*base, *args, "--out", str(tmp_path / "x")], capsys)
    assert status == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("robomodel: error:") and message in lines[0]
    assert not (tmp_path / "x").exists()  # no half-written results folder


def test_a_sweep_needs_forces_or_targets(tmp_path, capsys):
    with pytest.raises(SystemExit) as stop:
        main(["sweep", "mp5", "--param", "m5=1:2:2", "--out", str(tmp_path / "x")])
    assert stop.value.code == 2
    err = capsys.readouterr().err
    assert "one of the arguments --forces --reach --targets is required" in err


def test_points_whose_task_failed_are_computed_again(tmp_path, capsys, monkeypatch):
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
    status, printed, _ = run([*SWEEP, "--out", str(out), "--workers", "1"], capsys)
    assert status == 0 and "error" in printed
    lost = read_results(out / "results.parquet")
    failed = [k for k, s in enumerate(lost["status"]) if s == "error"]
    assert failed and lost["message"][failed[0]] == "ConnectionError: worker lost"
    monkeypatch.setattr(sweep_module.execution, "evaluate_chunk", real)
    status, printed, _ = run([*SWEEP, "--out", str(out), "--workers", "1"], capsys)
    assert status == 0 and f"{len(failed)} computed" in printed and "12 completed" in printed
    again = read_results(out / "results.parquet")
    assert again["point"].tolist() == list(range(12))
    kept = [k for k in range(12) if k not in failed]
    assert np.array_equal(again["q3_final"][kept], lost["q3_final"][kept])


def test_a_point_is_robomodel_simulate_with_set(tmp_path, capsys):
    # the command a user would compare against: simulate --set with the point's values
    out = tmp_path / "sweep"
    assert run([*SWEEP, "--out", str(out), "--workers", "1"], capsys)[0] == 0
    results = read_results(out / "results.parquet")
    k = 7
    values = f"m5={float(results['m5'][k])!r},a4={float(results['a4'][k])!r}"
    alone = tmp_path / "alone"
    status, _, err = run(["simulate", "mp5", "--set", values, "--forces",
                          "10*sin(t),5,800,sin(3*t),0", "--t-end", "0.5", "--samples", "21",
                          "--out", str(alone), "--no-plots", "--no-progress"], capsys)  # fmt: skip
    assert status == 0, err
    with (alone / "trajectory.csv").open() as f:
        last = list(csv.DictReader(f))[-1]
    for j in range(1, 6):
        assert results[f"q{j}_final"][k] == pytest.approx(float(last[f"q{j}"]), abs=1e-10)
        assert results[f"qd{j}_final"][k] == pytest.approx(float(last[f"qd{j}"]), abs=1e-10)
    assert results["z_final"][k] == pytest.approx(float(last["z"]), abs=1e-10)


def test_needs_beyond_the_limits_are_said(tmp_path, capsys):
    # planar3's drives are limited to 40, 20 and 5 N·m and 3, 3, 4 rad/s: 3 kg moved in 1 s
    # needs more, which the console, the report and sweep.json say
    out = tmp_path / "sizing"
    args = ["sizing", "examples/planar3.toml", "--payload", "0:3:2", "--target-count", "6",
            "--duration", "1", "--samples", "101", "--out", str(out), "--workers", "1",
            "--no-progress"]  # fmt: skip
    status, _, err = run(args, capsys)
    assert status == 0, err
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


def test_a_sweep_where_no_point_finishes_says_so(tmp_path, capsys):
    status, printed, err = run(["sweep", "mp5", "--param", "m5=5:40:2", "--reach", "5,5,5",
                                "--out", str(tmp_path / "x"), "--workers", "1",
                                "--no-progress"], capsys)  # fmt: skip
    assert status == 1
    assert "2 points: 2 unreachable" in printed
    assert "no point finished" in err
    assert "No point finished" in (tmp_path / "x" / "report.md").read_text()


def test_a_chunk_that_fails_locally_is_recorded_and_the_sweep_goes_on(tmp_path, capsys,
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
    status, printed, err = run([*SWEEP, "--out", str(out), "--workers", "1"], capsys)
    assert status == 0, err
    results = read_results(out / "results.parquet")
    failed = [m for m in results["message"] if m]
    assert failed and all(m == "MemoryError: Unable to allocate 488. MiB" for m in failed)
    assert "completed" in set(results["status"])
