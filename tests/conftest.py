"""Session fixtures of the tests. The helper modules beside this file (``robots``,
``cli_runner``...) are importable by name: pyproject.toml's ``pythonpath`` puts tests/ on the
path."""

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
