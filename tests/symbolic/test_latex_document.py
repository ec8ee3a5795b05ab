"""``model.tex`` is a standalone document: pdflatex compiles it as written, and it fits the page.

``render(model, "latex")`` (what ``robomodel run`` writes as model.tex and ``derive --format
latex`` prints) is compiled with ``pdflatex -interaction=nonstopmode -halt-on-error`` in a
temporary folder for mp5 (numbers, and every parameter left symbolic), pendulum2, planar3 (joint
friction) and the PUMA 560 (the general form's named intermediates, rotors and friction). It
must exit 0, write a PDF, and leave no line wider than the text by more than
:data:`OVERFULL_PT` (TeX's "Overfull \\hbox" warnings; none at all on these robots today).

Needs pdflatex, from Debian's texlive-latex-base and texlive-latex-recommended (``make setup``
installs them as root). Without it the compiling tests skip, except under ``CI=true``, where
they fail; the checks of the document's text run everywhere.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import warnings
from functools import cache
from pathlib import Path

import pytest

from robomodel.description.robot_file import load_robot
from robomodel.symbolic.lagrange import SymbolicModel
from robomodel.symbolic.latex_document import latex_text
from robomodel.symbolic.printing import render

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"

#: How far past the text's width (pt) a line may run: 1 pt is under half a character, so the
#: bound allows no visible overflow (TeX itself warns from 0.1 pt, its \hfuzz).
OVERFULL_PT = 1.0

#: The packages the document may load: each is in texlive-latex-base or -recommended.
PACKAGES = {"geometry", "amsmath", "graphicx", "breqn"}

CASES = {
    "mp5": ("mp5", {}, [6000, 1000, 700, 900, 0.01]),
    # every parameter a symbol: the longest sums, where a numbered "long sum = Q_2" once ran
    # 23 pt past the margin (breqn breaks "Q_2 = long sum" well, the other way round not)
    "mp5-symbolic": ("mp5", {"symbolic": ["all"]}, None),
    "pendulum2": ("pendulum2", {}, None),
    "planar3-friction": (str(EXAMPLES / "planar3.toml"), {}, [5, 1, 0]),
    "puma560-general": (str(EXAMPLES / "puma560.toml"), {}, None),
}


# Derived and rendered once per case (most of a test's time: mp5 with every parameter a
# symbol takes seconds), for the tests that compile the text and those that read it; the
# module is one xdist group (tests/conftest.py) so that this happens on one worker.
@cache
def _latex(case: str) -> tuple[SymbolicModel, str]:
    source, options, forces = CASES[case]
    with warnings.catch_warnings():  # puma560's published inertias break the triangle rule
        warnings.simplefilter("ignore")
        model = SymbolicModel(load_robot(source, **options))
    return model, render(model, "latex", forces=forces)


def _pdflatex() -> str:
    """The pdflatex path; skips (fails under CI=true) when it is missing."""
    path = shutil.which("pdflatex")
    if path is None:
        reason = "pdflatex not found (Debian: apt-get install texlive-latex-base "
        reason += "texlive-latex-recommended, or make setup as root)"
        if os.environ.get("CI", "").lower() == "true":
            pytest.fail(f"LaTeX test cannot run under CI: {reason}")
        pytest.skip(reason)
    return path


def _compile(tex: str, folder: Path) -> tuple[subprocess.CompletedProcess, str]:
    (folder / "model.tex").write_text(tex, encoding="utf-8")
    env = os.environ | {"TEXMFVAR": str(folder / "texmf-var")}  # nothing written in $HOME
    run = subprocess.run(
        [_pdflatex(), "-interaction=nonstopmode", "-halt-on-error", "-no-shell-escape",
         "model.tex"],
        cwd=folder, capture_output=True, text=True, timeout=300, env=env,
    )  # fmt: skip
    log = (folder / "model.log").read_text(encoding="latin-1") if run.returncode == 0 else ""
    return run, log or run.stdout


@pytest.mark.parametrize("case", list(CASES))
def test_the_document_compiles_and_fits_the_page(case, tmp_path):
    model, tex = _latex(case)
    run, log = _compile(tex, tmp_path)
    assert run.returncode == 0, f"{case}: pdflatex failed:\n{run.stdout[-3000:]}"
    pdf = tmp_path / "model.pdf"
    assert pdf.read_bytes()[:5] == b"%PDF-" and pdf.stat().st_size > 10_000
    over = [float(x) for x in re.findall(r"Overfull \\hbox \(([\d.]+)pt too wide\)", log)]
    assert max(over, default=0.0) <= OVERFULL_PT, f"{case}: lines too wide by {sorted(over)} pt"
    # Every joint's equation is there, numbered as the text format numbers it.
    for i in range(1, model.n + 1) if model.simplify == "fourier" else ():
        assert f"\\begin{{dmath}}[number={{{i}}}]" in tex
    assert "Missing character" not in log  # a glyph the fonts lack would be dropped silently


@pytest.mark.parametrize("case", list(CASES))
def test_the_document_is_standalone_with_si_units(case):
    model, tex = _latex(case)
    assert tex.startswith("% robomodel: the model of") and "\\documentclass" in tex
    assert tex.index(r"\begin{document}") < tex.rindex(r"\end{document}")
    assert tex.rstrip().endswith(r"\end{document}")
    used = set()
    for group in re.findall(r"\\usepackage(?:\[[^]]*\])?\{([^}]*)\}", tex):
        used |= {p.strip() for p in group.split(",")}
    assert used == PACKAGES
    assert "Units are SI" in tex and "N\\,m" in tex and "rad/s$^2$" in tex
    for j in model.robot.joints:  # the joint table: variable, q's unit, Q's unit
        row = f"${j.name[0]}_{{{j.name[1:]}}}$ & {j.kind} & {j.unit} & "
        assert row in tex, row


def test_text_with_tex_specials_and_unicode_compiles(tmp_path):
    hard = "50% of a_b & c #1 {x} ~ ^ \\ $ < > | π·m² ≤ 3 — é, ü, ł, Ω, α and “q”"
    escaped = latex_text(hard)
    assert "ł" not in escaped and "\\pi" in escaped and "\\Omega" in escaped
    assert escaped.isascii()
    model, tex = _latex("pendulum2")
    tex = tex.replace(r"\begin{document}", r"\begin{document}" + "\n" + escaped + "\n", 1)
    run, log = _compile(tex, tmp_path)
    assert run.returncode == 0, run.stdout[-3000:]
    assert "Missing character" not in log
