"""The parser's verbs are the package's verbs, and its closed sets of values are the
library's (issue 22): neither can drift from what the code runs."""

from __future__ import annotations

import argparse
import re
from importlib import import_module

from cli_runner import run_cli

from robomodel.cli.commands import COMMANDS
from robomodel.cli.options import CHOICES
from robomodel.cli.parser import VERBS, build_parser


def _subparsers(parser: argparse.ArgumentParser) -> dict[str, argparse.ArgumentParser]:
    (action,) = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
    return dict(action.choices)


def test_help_lists_every_verb_the_package_runs():
    code, out, _ = run_cli("--help")
    assert code == 0
    listed = re.findall(r"^    (\S+)\s", out, flags=re.MULTILINE)
    assert listed == list(VERBS)
    assert set(VERBS) == set(COMMANDS) == set(_subparsers(build_parser()))


def test_every_choice_is_the_library_constant():
    verbs = _subparsers(build_parser())
    found = {}
    for verb, parser in verbs.items():
        for action in parser._actions:
            if action.choices is not None:
                for option in action.option_strings[-1:]:
                    found[verb, option] = list(action.choices)
    assert set(found) == set(CHOICES)
    for key, (module, name) in CHOICES.items():
        assert found[key] == list(getattr(import_module(module), name)), key


def test_the_metrics_help_names_every_metric():
    from robomodel.studies.sweep.spec import METRICS

    (action,) = [
        a for a in _subparsers(build_parser())["sweep"]._actions if "--metrics" in a.option_strings
    ]
    for metric in METRICS:
        assert metric in action.help
