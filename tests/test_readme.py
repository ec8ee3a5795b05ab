"""README.md's Python example runs, and what it shows is what the code gives.

The example is written as a session: a bare expression's trailing comment (or the comment
line right below it) shows its value. Each shown value is checked here: a ``<...>`` comment
is the value's repr, ``text  (unit)`` its str, ``[a, b, ...]`` the start of a list; the
other comments say something that a check of :data:`CLAIMS` asserts. A shown value this test
does not know fails it: a README edit then says what the new line's comment promises.
"""

from __future__ import annotations

import ast
import contextlib
import io
import re
import tokenize
from collections.abc import Callable

import numpy as np
import pytest
from matplotlib.figure import Figure
from repo_paths import REPO

README = REPO / "README.md"


def python_blocks() -> list[str]:
    """The README's fenced ``python`` blocks."""
    return re.findall(r"^```python\n(.*?)^```", README.read_text(encoding="utf-8"), re.M | re.S)


def comments(code: str) -> dict[int, tuple[str, bool]]:
    """Each line's comment (without ``#``) and whether the line holds nothing else."""
    out = {}
    for token in tokenize.generate_tokens(io.StringIO(code).readline):
        if token.type == tokenize.COMMENT:
            alone = not token.line[: token.start[1]].strip()
            out[token.start[0]] = (token.string[1:].strip(), alone)
    return out


def _shapes(value, comment: str, ns: dict) -> None:  # traj.q, traj.qd, ... traj.tool
    m, n = len(ns["traj"].t), ns["robot"].dof
    assert [np.shape(v) for v in value] == [(m, n)] * 4 + [(m, 3)]


def _forward_dynamics(value, comment: str, ns: dict) -> None:
    n = ns["robot"].dof
    assert np.shape(value) == (n,) and np.all(np.isfinite(value))
    batch = ns["fast"].forward_dynamics(
        *(np.tile(v, (3, 1)) for v in (ns["q"], ns["qd"], ns["tau"]))
    )
    assert batch.shape == (3, n)
    np.testing.assert_allclose(batch, np.tile(value, (3, 1)), rtol=1e-12, atol=0)


def _energy_residual(value, comment: str, ns: dict) -> None:
    shown = float(re.search(r"e\.g\. ([0-9.e+-]+)", comment).group(1))
    assert 0 <= value < 10 * shown, (value, shown)  # the order of magnitude the README gives


def _status(value, comment: str, ns: dict) -> None:
    assert value[0] == re.search(r'"(\w+)"', comment).group(1)
    assert value[1].startswith(value[0])  # e.g. "completed at t = 10 s"


def _written(value, comment: str, ns: dict) -> None:
    folder = ns["__folder__"] / "results" / "sim"
    for name in (n.strip() for n in comment.split(",")):
        assert (folder / name.rstrip("/")).exists(), name
    assert any((folder / "figures").iterdir())


def _printed_table(value, comment: str, ns: dict) -> None:
    text = ns["__printed__"][-1]
    for joint in ns["robot"].joints:
        assert f" {joint.name} " in text
    assert "transform" in text


CLAIMS: dict[str, Callable[[object, str, dict], None]] = {
    "print(robot)": _printed_table,
    "fast.forward_dynamics(q, qd, tau)": _forward_dynamics,
    "traj.q, traj.qd, traj.qdd, traj.tau, traj.tool": _shapes,
    "traj.relative_energy_residual": _energy_residual,
    "traj.status, traj.message": _status,
    'rm.write_simulation(traj, "results/sim")': _written,
}
"""What the README's descriptive comments claim, checked, by the expression's source."""


def check_shown(source: str, value, comment: str, ns: dict) -> None:
    if source in CLAIMS:
        CLAIMS[source](value, comment, ns)
    elif comment.startswith("<") and comment.endswith(">"):
        assert repr(value) == comment
    elif comment.startswith("[") and "..." in comment:
        start = comment.split("...")[0].rstrip(", ")
        assert str(value).startswith(start), (str(value), start)
    elif (unit := re.fullmatch(r"(.*?)\s{2,}\(([^()]+)\)", comment)) is not None:
        assert str(value) == unit.group(1)
    else:
        raise AssertionError(f"README: {source}  # {comment}: no check says what it shows")


@pytest.mark.slow
def test_the_readme_python_example_runs_and_shows_what_it_gives(tmp_path, monkeypatch):
    blocks = python_blocks()
    assert blocks, "README.md has no python block"
    monkeypatch.chdir(tmp_path)  # it writes results/sim
    # the figures are drawn but not rendered (their pictures are the simulate tests')
    monkeypatch.setattr(Figure, "savefig", lambda self, fname, **kw: fname.write(b"figure"))
    ns: dict = {"__name__": "readme", "__folder__": tmp_path, "__printed__": []}
    checked = []
    for code in blocks:
        notes = comments(code)
        lines = code.splitlines()
        for statement in ast.parse(code).body:
            source = ast.get_source_segment(code, statement)
            printed = io.StringIO()
            with contextlib.redirect_stdout(printed):
                if isinstance(statement, ast.Expr):
                    value = eval(compile(ast.Expression(statement.value), "README", "eval"), ns)
                else:
                    exec(compile(ast.Module([statement], []), "README", "exec"), ns)
            ns["__printed__"].append(printed.getvalue())
            if not isinstance(statement, ast.Expr):
                continue
            end = statement.end_lineno
            comment, _ = notes.get(end, ("", False))
            below = notes.get(end + 1)
            if not comment and below and below[1] and end < len(lines):
                comment = below[0]  # the value shown on the line below
            if comment:
                check_shown(source, value, comment, ns)
                checked.append(source)
    assert len(checked) >= 8, checked  # each shown value of the example was checked
