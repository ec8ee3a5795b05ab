"""The parser's verbs are the package's verbs, and its closed sets of values are the
library's (issue 22): neither can drift from what the code runs."""

from __future__ import annotations

import argparse
import re
import subprocess
import sys
from importlib import import_module

import pytest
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


@pytest.mark.parametrize(
    ("argument", "shows"), [("--help", "simulate"), ("-h", "simulate"), ("--version", "0")]
)
def test_help_and_version_answer_before_numpy_and_sympy_load(argument, shows):
    # `robomodel --help` and `--version` are the first commands people type: ~0.1 s each
    probe = (
        "import sys\nfrom robomodel.cli import main\n"
        f"code = main([{argument!r}])\n"
        "print(code, sorted(m for m in ('numpy', 'sympy', 'scipy', 'matplotlib') "
        "if m in sys.modules))"
    )
    done = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, check=True)
    assert "robomodel" in done.stdout and shows in done.stdout
    assert done.stdout.splitlines()[-1] == "0 []"
