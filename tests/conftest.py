"""Session fixtures of the tests. The helper modules beside this file (``robots``,
``cli_runner``...) are importable by name: pyproject.toml's ``pythonpath`` puts tests/ on the
path."""

from pathlib import Path

import pytest

from robomodel.compiled.model import CompiledModel, compile_model
from robomodel.description.robot import Robot
from robomodel.description.robot_file import load_robot
from robomodel.symbolic.lagrange import SymbolicModel


# The seed paper's robot, derived and compiled once per test session for every test that
# only reads it (models are never modified: they cache what they derive).
@pytest.fixture(scope="session")
def mp5_robot() -> Robot:
    return load_robot("mp5")


@pytest.fixture(scope="session")
def mp5_symbolic(mp5_robot) -> SymbolicModel:
    return SymbolicModel(mp5_robot)


@pytest.fixture(scope="session")
def mp5_compiled(mp5_robot) -> CompiledModel:
    return compile_model(mp5_robot)


# -- where the tests run under pytest-xdist (``--dist loadgroup``, pyproject.toml) ----------
# A module-scoped fixture, or a functools.cache of a helper module, is built once per worker
# process. Spread test by test over the workers, a module whose tests share a derivation, a
# compiled model or a browser built it on every worker. The tests of each module (or family
# of modules sharing one helper's cache) below run on one worker, so it is built once per run.
# xdist hands out these groups first (largest first), the other tests one by one after them,
# so the workers still finish together.
_SHARED_HELPERS = {
    # export_cases' compiled models, prepared exports, derivatives and Pinocchio oracles
    "export": ("export/",),
    # recursive_cases' Lagrange models and kernels
    "recursive": ("symbolic/test_newton_euler.py", "symbolic/test_articulated_body.py"),
    # oscillators' systems (the double pendulum is derived)
    "oscillators": (
        "analytic/test_normal_form.py",
        "analytic/test_jordan.py",
        "analytic/test_solution.py",
        "analytic/test_system.py",
        "analytic/test_result.py",
    ),
}
# Modules with module-scoped fixtures (or caches) that derive, compile, simulate, analyse or
# start a browser: each one a group of its own.
_SHARED_IN_MODULE = (
    "analytic/test_equilibrium.py",
    "analytic/test_power_series.py",
    "analytic/test_robot_analysis.py",
    "compiled/test_drive_kernels.py",
    "compiled/test_integrator.py",
    "compiled/test_model.py",
    "compiled/test_public_robots.py",
    "compiled/test_regressor.py",
    "description/test_mjcf_menagerie.py",
    "description/test_mjcf_oracle.py",
    "paper/test_printed.py",
    "reports/test_analytic_report.py",
    "reports/test_figures.py",
    "reports/test_html_browser.py",
    "reports/test_view_browser.py",
    "studies/test_batch.py",
    "studies/test_bounds.py",
    "studies/test_control.py",
    "studies/test_excitation.py",
    "studies/test_identification.py",
    "studies/test_inverse_kinematics.py",
    "studies/test_planning.py",
    "studies/test_pose_targets.py",
    "studies/test_python_engine.py",
    "studies/test_simulation.py",
    "studies/test_stiff.py",
    "studies/test_sweep.py",
    "studies/test_sweep_distributed.py",
    "symbolic/test_composite_bodies.py",
    "symbolic/test_drive_terms.py",
    "symbolic/test_lagrange.py",
    "symbolic/test_latex_document.py",
    "symbolic/test_pinocchio_oracle.py",
    "symbolic/test_printing_sections.py",
    "test_cli_derivatives.py",
    "test_cli_dynamics.py",
    "test_cli_figures.py",
    "test_cli_sweep.py",
)
_TESTS = Path(__file__).resolve().parent


def _xdist_group(path: Path) -> str | None:
    """The xdist group of the test module at ``path``, or ``None`` (spread test by test)."""
    try:
        name = path.resolve().relative_to(_TESTS).as_posix()
    except ValueError:  # the doctests under src/
        return None
    for group, prefixes in _SHARED_HELPERS.items():
        if name.startswith(prefixes):
            return group
    return name if name in _SHARED_IN_MODULE else None


def pytest_collection_modifyitems(config, items) -> None:
    for item in items:
        group = _xdist_group(item.path)
        if group is not None:
            item.add_marker(pytest.mark.xdist_group(group))
