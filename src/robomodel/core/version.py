"""The package's version (part of every kernel cache key).

Written here once: ``pyproject.toml`` reads it (``[tool.setuptools.dynamic]``), so a source
tree never installed has the same version as its installed copy, and ``robomodel
--version`` answers without ``importlib.metadata`` (which loads ``email``, ``zipfile`` and
``csv``: a quarter of that command's time).
"""

from __future__ import annotations

__all__ = ["__version__"]

__version__ = "0.1.0"
