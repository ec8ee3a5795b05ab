"""The one base class of the errors robomodel raises on purpose.

An :class:`Error` is a user's mistake (a bad robot file, an option out of range, a log that
cannot be used), never a defect of robomodel: the command line shows it as one line and
exits with status 2, and treats any other exception as a bug. Each subclass keeps the
built-in base it had (``ValueError``, ``RuntimeError``), so ``except ValueError`` in a
caller still catches it.

Examples
--------
>>> error = Error("must be at least 1, got 0", argument="workers")
>>> str(error), error.argument, error.detail
('workers: must be at least 1, got 0', 'workers', 'must be at least 1, got 0')
>>> str(Error("N must be at least 1, got 0", argument="ranges", item="m5"))
'ranges m5: N must be at least 1, got 0'
"""

from __future__ import annotations

__all__ = ["Error"]


class Error(Exception):
    """The base of every error robomodel raises on purpose: a user's mistake.

    Parameters
    ----------
    detail
        What is wrong, in one line (without the argument's name).
    argument
        The library argument the mistake is in (``"workers"``, ``"ranges"``, ``"out"``), as
        the function that raised it names it; ``None`` where no one argument is to blame.
        The message then starts with it, and a caller (the command line) can name its own
        spelling of the argument instead (``--workers``).
    item
        Which part of the argument, where it holds several (a parameter's name in
        ``ranges``); shown after the argument's name.

    Attributes
    ----------
    detail, argument, item
        As given.
    """

    def __init__(
        self, detail: object = "", *args: object, argument: str | None = None, item: str = ""
    ) -> None:
        self.detail = str(detail)
        self.argument = argument
        self.item = item
        if argument is None:
            super().__init__(detail, *args)
        else:
            where = f"{argument} {item}" if item else argument
            super().__init__(f"{where}: {detail}", *args)
