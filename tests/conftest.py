import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))


import pytest  # noqa: E402

from robomodel.compiled.model import CompiledModel, compile_model  # noqa: E402
from robomodel.description.robot import Robot  # noqa: E402
from robomodel.description.robot_file import load_robot  # noqa: E402
from robomodel.symbolic.lagrange import SymbolicModel  # noqa: E402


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
