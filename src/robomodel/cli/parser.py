"""The command line's arguments: every verb, option, unit and default.

Each verb has one builder (:data:`VERBS`, in the order ``robomodel --help`` lists them), in
:mod:`robomodel.cli.model_verbs` and :mod:`robomodel.cli.study_verbs`; options with a closed
set of values take it from the library that defines them (:data:`robomodel.cli.options.CHOICES`),
so the two cannot drift apart.

Examples
--------
>>> args = build_parser().parse_args(normalise(["fk", "mp5", "--q", "-0.1,0,0,0,0"]))
>>> args.command, args.q
('fk', '-0.1,0,0,0,0')
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from typing import NoReturn

from robomodel.cli.model_verbs import MODEL_VERBS
from robomodel.cli.options import Verb
from robomodel.cli.study_verbs import STUDY_VERBS
from robomodel.cli.view import VIEW_VERB

__all__ = ["VECTOR_OPTIONS", "VERBS", "build_parser", "normalise"]


class _Parser(argparse.ArgumentParser):
    """argparse, but a mistake is one line (``robomodel: error: ...``), as every other is."""

    def error(self, message: str) -> NoReturn:
        text = " ".join(message.split())[:300]
        if "--symbolic" in text:
            text += "; only 'derive' can keep parameters symbolic"
        verb = self.prog.removeprefix("robomodel").strip()  # "robomodel: error: robomodel ..."
        where = f"{verb}: " if verb else ""
        self.exit(2, f"robomodel: error: {where}{text} (see '{self.prog} --help')\n")


VERBS: dict[str, Verb] = {**MODEL_VERBS, "view": VIEW_VERB, **STUDY_VERBS}
"""Every verb → its help and the builder of its options, in the order ``robomodel --help``
lists them."""


def build_parser(only: str | None = None) -> argparse.ArgumentParser:
    """The argument parser of every verb; ``args.command`` names the verb.

    Parameters
    ----------
    only
        Give the options of this verb alone (the one on the command line): the others'
        choices need not be imported. Default: every verb's options.
    """
    from robomodel.core.version import __version__

    parser = _Parser(
        prog="robomodel",
        description="Mathematical models of serial robots: readable equations, trusted "
        "numbers. SI units throughout: m, rad, kg, s, N, N·m. 'robomodel VERB --help' "
        "describes each verb.",
    )
    parser.add_argument("--version", action="version", version=f"robomodel {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="VERB", parser_class=_Parser)
    for name, verb in VERBS.items():
        p = sub.add_parser(name, help=verb.summary, description=verb.description)
        if only is None or name == only:
            verb.options(p)
    return parser


VECTOR_OPTIONS = frozenset(
    {"--q", "--qd", "--qdd", "--tau", "--forces", "--q0", "--qd0", "--to", "--from"}
    | {"--reference", "--kp", "--kd", "--about", "--reach", "--payload", "--payload-at"}
    | {"--param"}
)
"""Options whose value may start with a minus sign (a vector, a range)."""


def normalise(argv: Sequence[str]) -> list[str]:
    """Let vectors start with a minus sign: ``--q -0.1,0.2`` as well as ``--q=-0.1,0.2``."""
    out, items = [], list(argv)
    i = 0
    while i < len(items):
        if items[i] in VECTOR_OPTIONS and i + 1 < len(items):
            out.append(f"{items[i]}={items[i + 1]}")
            i += 2
            continue
        out.append(items[i])
        i += 1
    return out
