"""Where the repository's own files are, whatever folder the tests run from."""

from __future__ import annotations

from pathlib import Path

__all__ = ["DOCS", "EXAMPLES", "REPO"]

REPO = Path(__file__).resolve().parents[1]
"""The repository's root folder (this file is ``tests/repo_paths.py``)."""

EXAMPLES = REPO / "examples"
"""The example robot files (``examples/*.toml``)."""

DOCS = REPO / "docs"
