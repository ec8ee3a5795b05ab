"""A defect of robomodel is not the user's mistake: exit status 3, one line that says so, and
the traceback in a file of the cache folder (issue 22). A user's mistake stays status 2."""

from __future__ import annotations

import ast
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from cli_runner import run_cli

import robomodel
from robomodel.cli import failures as cli_errors
from robomodel.cli.commands import COMMANDS

SOURCE = Path(robomodel.__file__).parent


def broadcast(*args, **kwargs):
    """A shape bug, as numpy reports it."""
    return np.ones(2) + np.ones(3)


MP5 = ["mp5"]
# verb -> its arguments, the library function to break (module, name) for it
VERB_CASES = {
    "catalog": ([], ("robomodel.cli.commands", "catalog_names")),
    "cache": ([], ("robomodel.compiled.kernel_cache", "cache_dir")),
    "import": (["arm.urdf"], ("robomodel.cli.arguments", "load_robot")),
    "export-urdf": (MP5, ("robomodel.description.urdf_export", "urdf_text")),
    "export-mjcf": (MP5, ("robomodel.description.mjcf_export", "mjcf_text")),
    "export": ([*MP5, "--lang", "c", "--out", "{tmp}/code"], ("robomodel.export", "export_files")),
    "derive": (MP5, ("robomodel.symbolic.lagrange", "SymbolicModel")),
    "fk": ([*MP5, "--q", "0,0,0,0,0", "--json"], ("robomodel.cli.arguments", "load_robot")),
    "dynamics": ([*MP5, "--q", "0,0,0,0,0", "--json"], ("robomodel.cli.arguments", "load_robot")),
    "view": ([*MP5, "--out", "{tmp}/v.html"], ("robomodel.cli.arguments", "load_robot")),
    "regressor": ([*MP5, "--q", "0,0,0,0,0"], ("robomodel.numeric.regressor_numeric", "Regressor")),
    "excite": (
        [*MP5, "--duration", "2", "--out", "{tmp}/e"],
        ("robomodel.cli.arguments", "load_robot"),
    ),
    "identify": (
        [*MP5, "--data", "{tmp}/log.csv", "--out", "{tmp}/i"],
        ("robomodel.studies.identification.measurements", "read_measurements"),
    ),
    "sweep": (
        [*MP5, "--param", "m5=1:2:2", "--forces", "0,0,0,0,0", "--out", "{tmp}/s"],
        ("robomodel.studies.sweep", "SweepSpec"),
    ),
    "sizing": (
        [*MP5, "--payload", "0:1:2", "--out", "{tmp}/z"],
        ("robomodel.studies.sweep", "SweepSpec"),
    ),
    "simulate": ([*MP5, "--forces", "0,0,0,0,0"], ("robomodel.cli.arguments", "load_robot")),
    "run": (["--out", "{tmp}/r"], ("robomodel.cli.arguments", "load_robot")),
    "reach": (
        [*MP5, "--to", "0.2,0.3,0.7", "--out", "{tmp}/h"],
        ("robomodel.cli.arguments", "load_robot"),
    ),
    "analytic": ([*MP5, "--out", "{tmp}/a"], ("robomodel.cli.arguments", "load_robot")),
}


@pytest.fixture
def cache(tmp_path, monkeypatch) -> Path:
    folder = tmp_path / "cache"
    monkeypatch.setenv("ROBOMODEL_CACHE_DIR", str(folder))
    return folder


def test_every_verb_is_covered():
    assert set(VERB_CASES) == set(COMMANDS)


@pytest.mark.parametrize("verb", sorted(VERB_CASES))
def test_a_bug_is_one_line_exit_3_and_a_traceback_file(verb, tmp_path, cache, monkeypatch, capsys):
    args, (module, name) = VERB_CASES[verb]
    monkeypatch.setattr(__import__(module, fromlist=[name]), name, broadcast)
    (tmp_path / "log.csv").write_text("t,q1\n0,0\n")
    code, out, err = run_cli(verb, *(a.replace("{tmp}", str(tmp_path)) for a in args))
    assert code == 3, err
    assert out == ""  # --json output stays clean
    assert "Traceback" not in err and "robomodel: error" not in err
    (line,) = [line for line in err.splitlines() if line.startswith("robomodel: bug:")]
    assert line.startswith("robomodel: bug: ValueError: operands could not be broadcast")
    assert "a defect of robomodel, not a mistake of yours" in line
    (report,) = (cache / "crash-reports").iterdir()
    assert str(report) in line and re.fullmatch(r"\d{8}-\d{6}-\d+\.txt", report.name)
    text = report.read_text()
    assert "Traceback (most recent call last)" in text and "in broadcast" in text
    assert f"command: robomodel {verb}" in text


@pytest.mark.parametrize(
    ("args", "expected"),
    [
        (["derive", "nowhere.toml"], "nowhere.toml: no such robot file"),
        (
            [
                "sweep",
                "mp5",
                "--param",
                "m5=1:2:2",
                "--forces",
                "0,0,0,0,0",
                "--workers",
                "0",
                "--out",
                "{tmp}/s",
            ],
            "--workers: must be at least 1, got 0",
        ),
        (
            ["sweep", "mp5", "--param", "m5=1:2:x", "--forces", "0,0,0,0,0", "--out", "{tmp}/s"],
            "--param m5: N must be a whole number, got 'x'",
        ),
        (["fk", "mp5", "--q", "1,2"], "--q: expected 5 comma-separated values, got 2"),
    ],
)
def test_a_mistake_is_still_exit_2_and_no_report(args, expected, tmp_path, cache, capsys):
    code, _, err = run_cli(*(a.replace("{tmp}", str(tmp_path)) for a in args))
    assert code == 2, err
    lines = err.splitlines()
    assert len(lines) == 1 and lines[0].startswith("robomodel: error: ") and expected in err
    assert not (cache / "crash-reports").exists()


def test_the_report_goes_to_the_temporary_folder_where_the_cache_cannot_be_written(
    tmp_path, monkeypatch, capsys
):
    blocked = tmp_path / "file"
    blocked.write_text("not a folder")
    monkeypatch.setenv("ROBOMODEL_CACHE_DIR", str(blocked))
    monkeypatch.setattr(cli_errors.tempfile, "gettempdir", lambda: str(tmp_path / "tmp"))
    monkeypatch.setattr("robomodel.cli.commands.catalog_names", broadcast)
    code, _, err = run_cli("catalog")
    assert code == 3
    (report,) = (tmp_path / "tmp" / "robomodel-crash-reports").iterdir()
    assert str(report) in err


def test_the_reports_live_in_the_kernel_cache_folder(tmp_path, monkeypatch):
    from robomodel.compiled import kernel_cache

    assert cli_errors.CACHE_ENV == kernel_cache.CACHE_ENV
    monkeypatch.setenv("ROBOMODEL_CACHE_DIR", str(tmp_path))
    assert cli_errors.report_folder().parent == kernel_cache.default_cache_dir()
    monkeypatch.delenv("ROBOMODEL_CACHE_DIR")
    kernels = kernel_cache.default_cache_dir()  # <user cache>/robomodel/kernels
    assert cli_errors.report_folder() == kernels.parent / "crash-reports"


def _raised_arguments() -> set[str]:
    """Every ``argument="..."`` the library gives an error it raises."""
    names = set()
    for path in SOURCE.rglob("*.py"):
        if "cli" in path.relative_to(SOURCE).parts:
            continue
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Call):
                for kw in node.keywords:
                    if kw.arg == "argument" and isinstance(kw.value, ast.Constant):
                        names.add(kw.value.value)
    return names


def test_every_argument_the_library_names_has_an_option():
    raised = _raised_arguments()
    assert raised and raised <= set(cli_errors.FLAGS), raised - set(cli_errors.FLAGS)


def test_the_command_line_names_its_options_for_the_library_arguments():
    from robomodel.studies.sweep.sampling import SweepError

    error = SweepError("values between equal bounds 1", argument="ranges", item="payload")
    assert str(error) == "ranges payload: values between equal bounds 1"
    assert cli_errors.error_lines(error, "sweep") == [
        "robomodel: error: --param payload: values between equal bounds 1"
    ]
    assert cli_errors.error_lines(error, "sizing") == [
        "robomodel: error: --payload: values between equal bounds 1"
    ]
    t_end = SweepError("must be positive", argument="t_end")
    assert cli_errors.error_lines(t_end, "sizing") == [
        "robomodel: error: --duration: must be positive"
    ]


def test_every_purposeful_error_is_a_robomodel_error():
    from robomodel.analytic.system import AnalysisError, NotApplicable
    from robomodel.cli.arguments import UsageError
    from robomodel.compiled.kernel_cache import BuildError
    from robomodel.description.expressions import ExpressionError
    from robomodel.description.robot import DescriptionError
    from robomodel.description.validation import RobotFileError
    from robomodel.export import ExportError
    from robomodel.studies.forces import SimulationError
    from robomodel.studies.identification.measurements import MeasurementError
    from robomodel.studies.sweep.sampling import SweepError
    from robomodel.symbolic.articulated_body import SingularChainError
    from robomodel.symbolic.lagrange import CanonicalFormTooLarge

    values = (
        RobotFileError,
        DescriptionError,
        ExpressionError,
        SingularChainError,
        SimulationError,
        SweepError,
        MeasurementError,
        ExportError,
        AnalysisError,
    )
    for cls in values:
        assert issubclass(cls, robomodel.Error) and issubclass(cls, ValueError), cls
    for cls in (CanonicalFormTooLarge, BuildError):
        assert issubclass(cls, robomodel.Error) and issubclass(cls, RuntimeError), cls
    for cls in (NotApplicable, UsageError):
        assert issubclass(cls, robomodel.Error), cls


def test_version_imports_nothing_heavy():
    probe = (
        "import sys\nfrom robomodel.cli import main\nassert main(['--version']) == 0\n"
        "print(sorted(m for m in ('numpy', 'sympy', 'scipy') if m in sys.modules))"
    )
    done = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, check=True)
    assert done.stdout.splitlines() == [f"robomodel {robomodel.__version__}", "[]"]


def test_a_file_the_system_refuses_is_one_line_not_a_bug(tmp_path, cache, monkeypatch, capsys):
    def refuse(path, text):
        raise PermissionError(13, "Permission denied", str(path))

    monkeypatch.setattr("robomodel.cli.arguments.atomic_write_text", refuse)
    target = tmp_path / "model.txt"
    code, _, err = run_cli("derive", "mp5", "--out", target)
    assert code == 2
    assert err == f"robomodel: error: {target}: Permission denied\n"
    assert not (cache / "crash-reports").exists()


def test_numbers_beyond_double_precision_are_the_robot_file_s(tmp_path, cache, capsys):
    big = tmp_path / "big.toml"
    big.write_text(
        '[[links]]\njoint = "q1"\ntransform = "Rz(q1) Tx(1e200)"\nmass = 1e300\n'
        "inertia = [1, 1, 1, 0, 0, 0]\n"
    )
    code, _, err = run_cli("fk", big, "--q", "0")
    assert code == 2
    # the file's own field says it, before any product of the model is formed
    assert "robomodel: error: big.toml: link 1 'link1', field 'transform': Tx: too large" in err
    assert "field 'mass': too large (1e+300)" in err
    assert not (cache / "crash-reports").exists()
