"""Command line: a thin shell over the library; every command is one library call.

``robomodel run`` (the paper's study) · ``robomodel simulate ROBOT --forces ... --out DIR`` ·
``robomodel reach ROBOT --to x,y,z --out DIR`` · ``robomodel analytic ROBOT --out DIR`` ·
``robomodel catalog`` · ``robomodel derive ROBOT`` · ``robomodel fk ROBOT --q ...`` ·
``robomodel dynamics ROBOT --q ... [--tau ... | --qdd ...]`` · ``robomodel import ARM.urdf`` ·
``robomodel export-urdf ROBOT`` · ``robomodel cache``

A user mistake (a :class:`robomodel.Error`) prints one line ``robomodel: error: ...`` to
stderr and exits with status 2; it never shows a traceback. Any other exception is a bug of
robomodel: one line says so and where its traceback was written (exit status 3,
:mod:`robomodel.cli.failures`). Ctrl-C and SIGTERM stop a run the same way, keeping what it did
(a results folder is marked incomplete), and exit with 130 and 143. This module imports
nothing heavy, so that an interrupt while numpy and sympy load is an interrupt too;
:mod:`robomodel.cli.commands` holds the verbs, :mod:`robomodel.cli.parser` their options.
"""

from __future__ import annotations

import signal
import sys
from collections.abc import Sequence

__all__ = ["main"]


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised where the program is, so that it stops as Ctrl-C stops it."""


_received: list[int] = []  # the signals that stopped this run, even where C code caught them


def _stop(signum, frame) -> None:
    _received.append(signum)
    raise Terminated if signum == signal.SIGTERM else KeyboardInterrupt


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit status (0 ok, 1 stopped early, 2 user error,
    3 a bug of robomodel, 130 interrupted, 143 terminated)."""
    _received.clear()
    arguments = list(sys.argv[1:] if argv is None else argv)
    if arguments == ["--version"]:  # answered before numpy and sympy load
        from robomodel.core.version import __version__

        print(f"robomodel {__version__}")
        return 0
    if arguments in (["--help"], ["-h"]):  # the verbs, also before numpy and sympy load
        from robomodel.cli.parser import build_parser

        try:
            build_parser(only="").parse_args(arguments)
        except SystemExit as exc:  # argparse ends --help so
            return exc.code if isinstance(exc.code, int) else 0
    try:
        previous = {s: signal.signal(s, _stop) for s in (signal.SIGTERM, signal.SIGINT)}
    except ValueError:  # not the main thread: leave signals alone
        previous = {}
    try:
        from robomodel.cli.commands import run_command

        status = run_command(arguments)
        if _received:  # a simulation stopped by the signal returned what it had
            raise Terminated if _received[0] == signal.SIGTERM else KeyboardInterrupt
        return status
    except Terminated:
        print("robomodel: terminated (SIGTERM); what was done is kept", file=sys.stderr)
        return 143
    except KeyboardInterrupt:
        print("robomodel: interrupted; what was done is kept", file=sys.stderr)
        return 130
    except Exception as exc:  # not a robomodel.Error (run_command shows those): a bug
        from robomodel.cli.failures import bug_report

        return bug_report(exc, arguments)
    finally:
        for number, handler in previous.items():
            signal.signal(number, handler)


if __name__ == "__main__":
    sys.exit(main())
