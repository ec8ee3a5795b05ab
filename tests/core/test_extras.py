"""A feature whose optional extra is missing says, in one line, how to install it (exit 2),
and :data:`robomodel.core.extras.EXTRAS` agrees with the extras of ``pyproject.toml``."""

from __future__ import annotations

import os
import re
import subprocess
import sys
import textwrap
import tomllib

from repo_paths import REPO

from robomodel.core.errors import Error
from robomodel.core.extras import EXTRAS, MissingExtra

PYPROJECT = tomllib.loads((REPO / "pyproject.toml").read_text(encoding="utf-8"))["project"]


def _name(requirement: str) -> str:
    """The distribution a requirement string names, normalised (``pin>=3.0`` → ``pin``)."""
    return re.match(r"[A-Za-z0-9._-]+", requirement).group(0).lower().replace("_", "-")


def test_every_optional_module_belongs_to_its_extra_and_not_to_the_lean_install():
    core = {_name(r) for r in PYPROJECT["dependencies"]}
    extras = PYPROJECT["optional-dependencies"]
    for module, (extra, _) in EXTRAS.items():
        assert module in {_name(r) for r in extras[extra]}, (module, extra)
        assert module not in core, module


def test_the_test_extra_installs_every_other_extra():
    # `make test` installs `.[test]`: every feature's tests run, none skips for a missing extra
    extras = PYPROJECT["optional-dependencies"]
    nested = {
        name
        for r in extras["test"]
        if _name(r) == "robomodel"
        for name in re.search(r"\[(.*)\]", r).group(1).split(",")
    }
    needed = {extra for extra, _ in EXTRAS.values()}
    assert needed <= nested, needed - nested


def test_a_missing_extra_is_a_users_error_that_names_the_install():
    error = MissingExtra("dask")
    assert isinstance(error, Error) and isinstance(error, ImportError)
    assert str(error).endswith("pip install 'robomodel[sweep]'")


HIDE = """
import importlib.util, sys
HIDDEN = {"pyarrow", "dask", "distributed"}

class Hide:  # this Python without the sweep extra: no finder finds its packages
    def __init__(self, finder):
        self.finder = finder

    def find_spec(self, name, path=None, target=None):
        if name.partition(".")[0] in HIDDEN:
            return None
        return self.finder.find_spec(name, path, target)

sys.meta_path[:] = [Hide(f) if hasattr(f, "find_spec") else f for f in sys.meta_path]
"""


def _without_sweep_extra(code: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-c", HIDE + textwrap.dedent(code)],
        capture_output=True,
        text=True,
        env=os.environ | {"PYTHONPATH": os.pathsep.join(sys.path)},
        timeout=300,
    )


def test_a_sweep_without_its_extra_says_how_to_install_it(tmp_path):
    done = _without_sweep_extra(
        f"""
        from robomodel.cli import main
        sys.exit(main(["sweep", "mp5", "--param", "m5=5:40:2", "--forces", "10,5,800,1,0",
                       "--t-end", "0.1", "--samples", "5", "--no-progress", "--workers", "1",
                       "--out", {str(tmp_path / "sweep")!r}]))
        """
    )
    assert done.returncode == 2, done.stderr
    (line,) = done.stderr.strip().splitlines()
    assert line.startswith("robomodel: error: ") and "pip install 'robomodel[sweep]'" in line


def test_other_code_still_sees_a_missing_package_as_missing():
    # only robomodel's own imports raise MissingExtra; a library's probe gets the usual answer
    done = _without_sweep_extra(
        """
        import robomodel
        assert importlib.util.find_spec("pyarrow") is None
        try:
            import pyarrow
        except ImportError as exc:
            print(type(exc).__name__)
        """
    )
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "ModuleNotFoundError"
