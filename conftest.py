"""Test-wide settings, for the tests under tests/ and the doctests under src/ alike.

Nothing is written to the user's home: compiled kernels go to a cache folder of this test
session (``ROBOMODEL_CACHE_DIR`` is set before any test runs) and matplotlib keeps its font
cache in a temporary folder too. Set ``ROBOMODEL_TEST_CACHE_DIR`` to keep the kernel cache
between runs (quicker local iterations); CI always starts empty.
"""

from __future__ import annotations

import os
import tempfile

import pytest

# Before anything imports matplotlib (it reads MPLCONFIGDIR once, at import).
os.environ.setdefault("MPLCONFIGDIR", tempfile.mkdtemp(prefix="robomodel-tests-mpl-"))


@pytest.fixture(scope="session", autouse=True)
def isolated_kernel_cache(tmp_path_factory):
    """Point the kernel cache at a folder of this session for every test and doctest."""
    folder = os.environ.get("ROBOMODEL_TEST_CACHE_DIR") or str(tmp_path_factory.mktemp("kernels"))
    previous = os.environ.get("ROBOMODEL_CACHE_DIR")
    os.environ["ROBOMODEL_CACHE_DIR"] = folder
    yield folder
    if previous is None:
        os.environ.pop("ROBOMODEL_CACHE_DIR", None)
    else:
        os.environ["ROBOMODEL_CACHE_DIR"] = previous
