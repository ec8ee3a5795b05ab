"""docs/architecture.md's tree of the package is the package: every module under
src/robomodel is in it, and every module, subpackage and folder it names exists there.

The tree is read as it is written: a line ``  name/`` starts a subpackage, the ``xxx.py``
words after it (until the next such line) are its modules, and ``sub/ (...)`` inside it is
a folder of that subpackage whose ``xxx.py`` words are in the parentheses. A subpackage's
``__init__.py`` is the ``name/`` line itself (it may be named too).
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest
from repo_paths import DOCS

import robomodel

PACKAGE = Path(robomodel.__file__).resolve().parent
DOC = DOCS / "architecture.md"


def tree_block() -> str:
    """The fenced block of the doc that draws ``src/robomodel/``."""
    blocks = re.findall(r"^```\w*\n(.*?)^```", DOC.read_text(encoding="utf-8"), re.M | re.S)
    trees = [b for b in blocks if b.startswith("src/robomodel/")]
    assert len(trees) == 1, "docs/architecture.md: one fenced block starting src/robomodel/"
    return trees[0]


def _groups(text: str) -> tuple[str, list[tuple[str, str]]]:
    """``text`` without its ``sub/ (...)`` groups, and each group's name and inside."""
    groups, rest, at = [], [], 0
    for found in re.finditer(r"(?<![\w/])(\w+)/ \(", text):
        if found.start() < at:
            continue  # inside a group already taken
        depth, end = 1, found.end()
        while depth and end < len(text):
            depth += {"(": 1, ")": -1}.get(text[end], 0)
            end += 1
        assert depth == 0, f"unclosed parenthesis after {found.group(1)}/ in the tree"
        rest.append(text[at : found.start()])
        groups.append((found.group(1), text[found.end() : end - 1]))
        at = end
    rest.append(text[at:])
    return "".join(rest), groups


def named_in_tree() -> tuple[set[str], set[str]]:
    """The modules (paths under src/robomodel) and the folders the tree names."""
    entries: list[tuple[str, str]] = []  # (name at the left, the text after it)
    for line in tree_block().splitlines()[1:]:
        head = re.match(r"^  (\S+)(.*)$", line)
        if head:
            entries.append((head.group(1), head.group(2)))
        elif line.strip():
            assert entries, f"a tree line before any entry: {line!r}"
            entries[-1] = (entries[-1][0], entries[-1][1] + " " + line.strip())
    modules, folders = set(), set()
    for name, text in entries:
        if not name.endswith("/"):
            modules.add(name)  # a module of the package itself (__init__.py)
            continue
        package = name.rstrip("/")
        folders.add(package)
        outer, groups = _groups(text)
        modules |= {f"{package}/{m}" for m in re.findall(r"\b\w+\.py\b", outer)}
        for sub, inside in groups:
            folders.add(f"{package}/{sub}")
            modules |= {f"{package}/{sub}/{m}" for m in re.findall(r"\b\w+\.py\b", inside)}
    return modules, folders


def package_modules() -> set[str]:
    return {
        p.relative_to(PACKAGE).as_posix()
        for p in PACKAGE.rglob("*.py")
        if "__pycache__" not in p.parts
    }


def test_the_tree_is_read_as_written():
    # a few entries the tree has had for long: the parse finds them where they are
    modules, folders = named_in_tree()
    assert {"core", "description", "cli"} <= folders
    assert {"__init__.py", "core/files.py", "cli/__init__.py"} <= modules
    assert len(modules) > 50


def test_every_module_of_the_package_is_in_the_tree():
    modules, folders = named_in_tree()
    missing = sorted(
        m
        for m in package_modules() - modules
        if not (m.endswith("/__init__.py") and m.rpartition("/")[0] in folders)
    )
    assert not missing, f"docs/architecture.md's tree lacks {', '.join(missing)}"


@pytest.mark.parametrize("kind", ["modules", "folders"])
def test_everything_the_tree_names_exists(kind):
    modules, folders = named_in_tree()
    named = modules if kind == "modules" else folders
    absent = sorted(n for n in named if not (PACKAGE / n).exists())
    assert not absent, f"docs/architecture.md's tree names {', '.join(absent)}: not in the package"
    if kind == "folders":
        assert all((PACKAGE / n).is_dir() for n in named)
