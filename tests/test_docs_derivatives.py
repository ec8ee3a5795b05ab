"""docs/derivatives.md's worked example runs, and what its comments say holds."""

from __future__ import annotations

import re

from repo_paths import REPO

DOC = REPO / "docs" / "derivatives.md"


def test_the_lqr_example_linearises_stabilises_and_settles():
    text = DOC.read_text(encoding="utf-8")
    (block,) = [
        b
        for b in re.findall(r"^```python\n(.*?)^```", text, re.M | re.S)
        if "solve_discrete_are" in b
    ]
    namespace: dict = {}
    exec(compile(block, str(DOC), "exec"), namespace)  # noqa: S102 - the repository's own doc
    assert bool(namespace["unstable"])
    assert bool(namespace["stable"])
    assert namespace["settled"] < 1e-6
