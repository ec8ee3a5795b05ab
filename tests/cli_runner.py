"""The one way the tests run the command line: :func:`run_cli` in this process (what
``robomodel ...`` would print, and its exit status), :func:`cli_command` for a real process.

Output is caught here (not with pytest's ``capsys``), so module- and session-scoped fixtures
can run a command too, and a test gets exactly what that one command printed.
"""

from __future__ import annotations

import contextlib
import io
import sys
from pathlib import Path
from typing import NamedTuple

from robomodel.cli import main

__all__ = ["CliRun", "cli_command", "run_cli"]


class CliRun(NamedTuple):
    """What one command did: its exit status and what it printed on stdout and stderr."""

    code: int
    out: str
    err: str


def run_cli(*args: str | Path | float) -> CliRun:
    """Run ``robomodel *args`` in this process.

    Every argument is passed as ``str(arg)`` (paths and numbers as they are written). An
    argparse refusal (it ends the process with status 2) is returned as the status.
    """
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            code = main([str(a) for a in args])
        except SystemExit as exc:  # argparse's own refusals, and --help
            code = exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 1)
    return CliRun(code, out.getvalue(), err.getvalue())


def cli_command(*args: str | Path | float) -> list[str]:
    """The command line that runs ``robomodel *args`` in a new process (this Python)."""
    return [sys.executable, "-m", "robomodel.cli", *(str(a) for a in args)]
