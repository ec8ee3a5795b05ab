"""The one results-folder writer, and the simulate command's files written through it."""

from __future__ import annotations

import base64
import json

import numpy as np
import pytest
from matplotlib.figure import Figure

from robomodel.reports.results_folder import ResultsFolder
from robomodel.reports.simulate import write_simulation
from robomodel.studies.simulation import simulate


def _strict(text: str):
    def refuse(token):
        raise ValueError(f"not JSON: {token}")

    return json.loads(text, parse_constant=refuse)


def test_files_land_in_order_with_their_folders(tmp_path):
    place = tmp_path / "a" / "b"
    with ResultsFolder(place) as folder:
        fig = Figure()
        fig.add_subplot().plot([0, 1], [1, 0])
        written = [
            folder.text("x.csv", "t,q1\n0,1\n"),
            folder.json("deep/summary.json", {"v": np.array([1.0, np.nan])}),
            *folder.figures({"line": fig}, formats=("png",)),
            folder.report("# A run\n\n![line](figures/line.png)\n", title="a run"),
        ]
        assert not place.exists()  # written beside its place until finished
    names = ["x.csv", "deep/summary.json", "figures/line.png", "report.md", "report.html"]
    assert folder.files == [place / name for name in names]
    assert written[0].name == "x.csv"
    assert all(p.is_file() for p in folder.files) and folder.path == place
    assert _strict((place / "deep" / "summary.json").read_text()) == {"v": [1.0, "nan"]}
    page = (place / "report.html").read_text()
    png = (place / "figures" / "line.png").read_bytes()
    assert base64.b64encode(png).decode() in page  # the picture is inlined: one offline file
    assert "<title>a run</title>" in page
    assert not list(place.rglob(".*.tmp"))  # atomic writes leave nothing behind
    assert not [p for p in place.parent.iterdir() if p.name.startswith(".b.")]
    assert repr(folder).endswith(": 5 files>")


def test_a_new_run_replaces_the_old_folder_as_a_whole(tmp_path):
    place = tmp_path / "run"
    with ResultsFolder(place) as first:
        first.text("report.html", "old page")
        first.text("trajectory.csv", "old")
    with ResultsFolder(place) as second:
        second.text("trajectory.csv", "new")
    assert (place / "trajectory.csv").read_text() == "new"
    assert not (place / "report.html").exists()  # no mix of two runs


def test_an_interrupted_run_keeps_what_it_did_marked_incomplete(tmp_path):
    place = tmp_path / "run"
    with ResultsFolder(place) as old:
        old.text("report.html", "old page")
    with pytest.raises(KeyboardInterrupt), ResultsFolder(place) as folder:
        folder.text("summary.json", "{}")
        raise KeyboardInterrupt
    assert sorted(p.name for p in place.iterdir() if not p.name.startswith(".")) == [
        "INCOMPLETE.txt", "summary.json",
    ]  # fmt: skip
    assert "stopped" in (place / "INCOMPLETE.txt").read_text()


def test_a_failed_run_leaves_the_old_folder_untouched(tmp_path):
    place = tmp_path / "run"
    with ResultsFolder(place) as old:
        old.text("report.html", "old page")
    with pytest.raises(RuntimeError), ResultsFolder(place) as folder:
        folder.text("report.html", "half")
        raise RuntimeError("boom")
    assert (place / "report.html").read_text() == "old page"
    assert [p.name for p in tmp_path.iterdir()] == ["run"]


def test_a_folder_of_someone_elses_files_is_refused(tmp_path):
    (tmp_path / "notes.txt").write_text("mine")
    with pytest.raises(ValueError, match="holds files robomodel did not write"):
        ResultsFolder(tmp_path)
    assert (tmp_path / "notes.txt").read_text() == "mine"


def test_a_file_where_the_folder_should_be_is_refused(tmp_path):
    (tmp_path / "out").write_text("not a folder")
    with pytest.raises(ValueError, match="exists and is not a folder"):
        ResultsFolder(tmp_path / "out")


def test_simulation_files_are_complete_and_strict_even_for_a_failed_run(tmp_path, mp5_compiled):
    ok = simulate(mp5_compiled, [0, 0, 686.7, 0, 0], 0.5, samples=11)
    files = write_simulation(ok, tmp_path / "ok", formats=("png",))
    names = {p.relative_to(tmp_path / "ok").as_posix() for p in files}
    assert {"trajectory.csv", "energy.csv", "summary.json", "figures/forces.png"} <= names
    rows = (tmp_path / "ok" / "trajectory.csv").read_text().splitlines()
    assert len(rows) == 12 and rows[0].startswith("t,q1,")
    assert _strict((tmp_path / "ok" / "summary.json").read_text())["status"] == "completed"

    def nan_later(t, q, qd):
        return np.full(5, np.nan if t > 0.25 else 0.0)

    bad = simulate(mp5_compiled, nan_later, 0.5)
    files = write_simulation(bad, tmp_path / "bad", figures=False)
    summary = _strict((tmp_path / "bad" / "summary.json").read_text())
    assert summary["status"] == "force error"
    # what was done before the failure, viewable too
    assert [p.name for p in files] == ["trajectory.csv", "view.html", "energy.csv", "summary.json"]
