"""Test-wide settings, for the tests under tests/ and the doctests under src/ alike.

Nothing is written to the user's home: compiled kernels go to a cache folder of this test
session (``ROBOMODEL_CACHE_DIR`` is set before any test runs; the xdist workers of one run
share it) and matplotlib keeps its font cache in a temporary folder too. Set
``ROBOMODEL_TEST_CACHE_DIR`` to keep the kernel cache between runs (quicker local
iterations); CI always starts empty.
"""

from __future__ import annotations

import os
import tempfile

import pytest

# Before anything imports matplotlib (it reads MPLCONFIGDIR once, at import).
os.environ.setdefault("MPLCONFIGDIR", tempfile.mkdtemp(prefix="robomodel-tests-mpl-"))


def _session_cache_folder(tmp_path_factory) -> str:
    """The kernel cache folder of this test session.

    Under pytest-xdist every worker is a session of its own, but all of one run share the
    parent of their temporary folders: the workers share one cache folder there, so a robot
    that tests on both workers compile is derived and compiled once per run, not once per
    worker (the cache is safe for concurrent builds: each entry is written whole and renamed
    into place). Run alone, the session's own temporary folder.
    """
    if os.environ.get("PYTEST_XDIST_WORKER"):
        folder = tmp_path_factory.getbasetemp().parent / "kernels"
        folder.mkdir(mode=0o700, exist_ok=True)
        return str(folder)
    return str(tmp_path_factory.mktemp("kernels"))


@pytest.fixture(scope="session", autouse=True)
def isolated_kernel_cache(tmp_path_factory):
    """Point the kernel cache at a folder of this session for every test and doctest."""
    folder = os.environ.get("ROBOMODEL_TEST_CACHE_DIR") or _session_cache_folder(tmp_path_factory)
    previous = os.environ.get("ROBOMODEL_CACHE_DIR")
    os.environ["ROBOMODEL_CACHE_DIR"] = folder
    yield folder
    if previous is None:
        os.environ.pop("ROBOMODEL_CACHE_DIR", None)
    else:
        os.environ["ROBOMODEL_CACHE_DIR"] = previous
