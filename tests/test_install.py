"""``make run`` installs the lean set (the package without extras), ``make test`` the test
extras; and the lean set stays lean: what ``pip install robomodel`` pulls in holds no test
tool or sweep extra, and fits in the size issue 23 allows.

The Makefile is read as text (its targets, prerequisites and recipes), and the lean set is
the closure of ``pyproject.toml``'s dependencies over the metadata of the installed
distributions, so neither check needs the network or a second virtual environment.
"""

from __future__ import annotations

import re
import tomllib
from importlib import metadata

import pytest
from packaging.requirements import Requirement
from packaging.utils import canonicalize_name
from repo_paths import REPO

MAKEFILE = (REPO / "Makefile").read_text(encoding="utf-8")
PROJECT = tomllib.loads((REPO / "pyproject.toml").read_text(encoding="utf-8"))["project"]

LEAN_LIMIT_MB = 500
"""Issue 23: `make run`'s .venv at most 500 MB."""
VENV_OVERHEAD_MB = 40
"""What a venv holds besides the dependencies: pip, setuptools, the interpreter's links."""


def make_variables() -> dict[str, str]:
    """The Makefile's ``NAME := value`` variables, references to earlier ones expanded."""
    out: dict[str, str] = {}
    for name, value in re.findall(r"^(\w+) :?= (.*)$", MAKEFILE, flags=re.M):
        out[name] = re.sub(r"\$\((\w+)\)", lambda m: out.get(m.group(1), m.group(0)), value)
    return out


def expand(text: str) -> str:
    variables = make_variables()
    return re.sub(r"\$\((\w+)\)", lambda m: variables.get(m.group(1), m.group(0)), text)


def rule(target: str) -> tuple[list[str], list[str]]:
    """A target's prerequisites and its recipe's lines (``define``\\ d macros expanded)."""
    match = re.search(rf"^{re.escape(target)}:([^=\n]*)\n((?:\t.*\n)*)", expand(MAKEFILE), re.M)
    assert match, f"the Makefile has no rule for {target}"
    lines = [line.strip() for line in match.group(2).splitlines()]
    macros = dict(re.findall(r"^define ([\w-]+)\n(.*?)^endef", MAKEFILE, flags=re.M | re.S))
    recipe = []
    for line in lines:
        called = re.fullmatch(r"\$\(([\w-]+)\)", line)
        if called and called.group(1) in macros:
            recipe += [expand(m).strip() for m in macros[called.group(1)].splitlines()]
        else:
            recipe.append(line)
    return match.group(1).split(), recipe


def installs(target: str) -> list[str]:
    """What the pip installs behind ``target``'s prerequisites install (``-e`` arguments)."""
    found = []
    for prerequisite in rule(target)[0]:
        if prerequisite.startswith(".venv/"):
            for line in rule(prerequisite)[1]:
                found += re.findall(r"pip install .*?-e '?([^' ]+)'?", line)
    return found


def test_make_run_installs_the_package_without_extras():
    assert installs("run") == ["."]
    assert any("robomodel run" in line for line in rule("run")[1])


def test_make_test_installs_the_test_extras_and_runs_the_suite():
    # `make test` is what .ci/run calls: the lint, then every test, with every extra
    prerequisites, recipe = rule("test")
    assert set(prerequisites) >= {"setup", "lint"}
    assert installs("setup") == [".[test]"] and installs("lint") == [".[test]"]
    assert any("pytest" in line for line in recipe)


def test_the_test_install_stamps_the_run_install_too():
    # `make run` after `make test` installs nothing: the test set holds the run set
    run_stamp = rule("run")[0][0]
    (test_stamp,) = [p for p in rule("setup")[0] if p.startswith(".venv/")]
    assert run_stamp != test_stamp
    assert any(line.startswith("touch") and run_stamp in line for line in rule(test_stamp)[1])


def lean_set() -> set[str]:
    """The distributions ``pip install robomodel`` (no extras) installs: the closure of
    pyproject's dependencies over the installed distributions' own requirements."""
    todo = [Requirement(r) for r in PROJECT["dependencies"]]
    seen: set[str] = set()
    while todo:
        requirement = todo.pop()
        name = canonicalize_name(requirement.name)
        if name in seen or (requirement.marker and not requirement.marker.evaluate({"extra": ""})):
            continue
        seen.add(name)
        todo += [Requirement(r) for r in metadata.distribution(name).requires or []]
    return seen


def test_the_lean_install_holds_no_test_tool_and_no_sweep_extra():
    heavy = {
        canonicalize_name(Requirement(r).name)
        for extra, requirements in PROJECT["optional-dependencies"].items()
        for r in requirements
    } - {"robomodel"}
    lean = lean_set()
    assert {"numpy", "sympy", "matplotlib"} <= lean
    assert not lean & heavy, sorted(lean & heavy)


def test_the_lean_install_fits_in_the_size_allowed():
    megabytes = 0.0
    for name in lean_set():
        files = metadata.distribution(name).files
        if not files:  # installed without a RECORD: no size to add up
            pytest.skip(f"{name} lists no files")
        megabytes += sum(f.size or 0 for f in files) / 1e6
    assert megabytes + VENV_OVERHEAD_MB <= LEAN_LIMIT_MB, f"{megabytes:.0f} MB"
