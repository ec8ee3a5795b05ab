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
    folder = ResultsFolder(tmp_path / "a" / "b")
    fig = Figure()
    fig.add_subplot().plot([0, 1], [1, 0])
    written = [
        folder.text("x.csv", "t,q1\n0,1\n"),
        folder.json("deep/summary.json", {"v": np.array([1.0, np.nan])}),
        *folder.figures({"line": fig}, formats=("png",)),
        folder.report("# A run\n\n![line](figures/line.png)\n", title="a run"),
    ]
    assert folder.files == [*written[:3], tmp_path / "a" / "b" / "report.md", written[3]]
    assert all(p.is_file() for p in folder.files)
    assert _strict((folder.path / "deep" / "summary.json").read_text()) == {"v": [1.0, "nan"]}
    page = (folder.path / "report.html").read_text()
    png = (folder.path / "figures" / "line.png").read_bytes()
    assert base64.b64encode(png).decode() in page  # the picture is inlined: one offline file
    assert "<title>a run</title>" in page
    assert not list(folder.path.rglob(".*.tmp"))  # atomic writes leave nothing behind
    assert repr(folder).endswith(": 5 files>")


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
    assert [p.name for p in files] == ["trajectory.csv", "energy.csv", "summary.json"]
