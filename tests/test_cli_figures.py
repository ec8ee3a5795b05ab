"""Every verb that writes figures: ``--no-plots`` leaves every picture out, a default folder
holds PNG only, ``--svg`` adds SVG beside each PNG, and the report still works without
pictures. The verbs are walked from the parser's own table, so a new verb that writes
figures without these options fails here."""

from __future__ import annotations

import csv
import re

import numpy as np
import pytest
from cli_runner import run_cli
from repo_paths import EXAMPLES

from robomodel.cli.parser import VERBS, build_parser, normalise
from robomodel.cli.study_verbs import FIGURE_VERBS
from robomodel.compiled.model import compile_model
from robomodel.description.robot_file import load_robot

pytestmark = pytest.mark.slow  # end-to-end: whole commands

PLANAR = EXAMPLES / "planar3.toml"
IMAGES = {".png", ".svg", ".jpg", ".jpeg", ".gif", ".webp", ".pdf"}

COMMANDS: dict[str, list[str]] = {
    "simulate": ["simulate", "mp5", "--forces", "10,5,700,2,0.01", "--t-end", "0.5"]
    + ["--samples", "51"],
    "run": ["run", "--robot", "mp5", "--forces", "10,5,700,2,0.01", "--t-end", "0.5"]
    + ["--samples", "51", "--no-progress"],
    "reach": ["reach", "mp5", "--to", "0.2,0.3,0.7", "--control", "pd", "--duration", "0.5"],
    "sweep": ["sweep", "mp5", "--param", "m5=5:40:2", "--forces", "10,5,700,2,0.01"]
    + ["--t-end", "0.2", "--samples", "21", "--workers", "1", "--no-progress"],
    "sizing": ["sizing", PLANAR, "--payload", "0:1:2", "--target-count", "3"]
    + ["--duration", "0.5", "--samples", "21", "--workers", "1", "--no-progress"],
    "analytic": ["analytic", "pendulum2", "--q0", "0.2,0.1", "--order", "3", "--t-end", "1"],
    "excite": ["excite", PLANAR, "--duration", "2", "--harmonics", "2", "--max-iterations", "5"],
    "identify": ["identify", PLANAR, "--data", "LOG"],
}
"""A short run of each verb that writes figures (``--out`` is added); ``LOG`` is a log."""

PENDING: dict[str, str] = {}
"""Options the parser takes whose command does not pass them on yet (another module's)."""


def verbs(pending: set[str]) -> list:
    """Every verb that writes figures; those in ``pending`` expected to fail, strictly."""
    return [
        pytest.param(v, marks=pytest.mark.xfail(reason=PENDING[v], strict=True))
        if v in pending
        else v
        for v in sorted(FIGURE_VERBS)
    ]


def images(folder) -> list[str]:
    return sorted(p.relative_to(folder).as_posix() for p in folder.rglob("*") if p.suffix in IMAGES)


@pytest.fixture(scope="module")
def log(tmp_path_factory):
    """A log of planar3 along a short excitation: the forces it needs, as ``identify`` reads."""
    folder = tmp_path_factory.mktemp("log")
    code, _, err = run_cli(*COMMANDS["excite"], "--out", folder / "excite", "--no-plots")
    assert code == 0, err
    with (folder / "excite" / "trajectory.csv").open() as f:
        rows = list(csv.reader(f))
    data = np.array(rows[1:], dtype=float)
    n = 3
    q, qd, qdd = data[:, 1 : 1 + n], data[:, 1 + n : 1 + 2 * n], data[:, 1 + 2 * n :]
    tau = compile_model(load_robot(PLANAR)).inverse_dynamics(q, qd, qdd)
    path = folder / "log.csv"
    with path.open("w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(rows[0] + [f"tau{i} [N·m]" for i in range(1, n + 1)])
        writer.writerows(np.column_stack([data, tau]).tolist())
    return path


def command(verb: str, out, log=None) -> list:
    argv = list(COMMANDS[verb])
    return [log if a == "LOG" else a for a in argv] + ["--out", out]


def test_the_verbs_that_write_figures_are_known_and_take_both_options():
    writes = {
        name
        for name, verb in VERBS.items()
        if re.search(r"\b(figures?|plots?|plot)\b", verb.description)
    }
    assert writes == FIGURE_VERBS, "a verb says it writes figures but is not in FIGURE_VERBS"
    assert set(COMMANDS) == FIGURE_VERBS
    for verb in sorted(FIGURE_VERBS):
        argv = [str(a) for a in command(verb, "OUT", "LOG")]
        args = build_parser(only=verb).parse_args(normalise([*argv, "--no-plots", "--svg"]))
        assert args.no_plots is True and args.svg is True, verb
        plain = build_parser(only=verb).parse_args(normalise(argv))
        assert plain.no_plots is False and plain.svg is False, verb


@pytest.mark.parametrize("verb", verbs(set(PENDING)))
def test_no_plots_writes_no_image_and_the_report_still_works(verb, tmp_path, log):
    out = tmp_path / "out"
    code, _, err = run_cli(*command(verb, out, log), "--no-plots")
    assert code == 0, err
    assert (out / ".robomodel").exists()
    assert images(out) == []
    assert not (out / "figures").exists()
    for page in out.glob("*.html"):  # the report says nothing of missing pictures
        if page.name.startswith("view"):  # the 3D view (a page of its own, no report)
            continue
        text = page.read_text(encoding="utf-8")
        assert "<img" not in text
        assert "figures/" not in text
        assert (out / f"{page.stem}.md").exists()


@pytest.mark.parametrize("verb", verbs(set(PENDING)))
def test_figures_are_png_and_svg_adds_svg(verb, tmp_path, log):
    png = tmp_path / "png"
    code, _, err = run_cli(*command(verb, png, log))
    assert code == 0, err
    pictures = images(png)
    assert pictures and all(p.startswith("figures/") and p.endswith(".png") for p in pictures)
    for page in png.glob("*.html"):  # a report shows its pictures inline, from the PNGs
        if page.name.startswith("view"):  # the 3D view: no pictures, a script
            continue
        text = page.read_text(encoding="utf-8")
        assert text.count("data:image/png;base64,") >= 1 and "image/svg" not in text
    both = tmp_path / "both"
    code, _, err = run_cli(*command(verb, both, log), "--svg")
    assert code == 0, err
    with_svg = images(both)
    stems = sorted(p[: -len(".png")] for p in pictures)
    assert with_svg == sorted([f"{s}.png" for s in stems] + [f"{s}.svg" for s in stems])
    for stem in stems:
        svg = (both / f"{stem}.svg").read_text(encoding="utf-8")
        assert svg.lstrip().startswith("<?xml") and "<svg" in svg[:2000]
