"""Names from a robot file reach the exported code only where they cannot break it: in
comments and docstrings (escaped), and in Python's JOINTS (as string literals); the code's
own identifier is made from the robot's name and never clashes with the generated names."""

from __future__ import annotations

import importlib.util
import subprocess

import pytest
from c_library import STRICT, compiler, write_files

from robomodel.description.robot_file import parse_robot
from robomodel.export.c_code import c_files
from robomodel.export.interface import export_model, identifier, name_problem
from robomodel.export.octave_code import octave_files
from robomodel.export.python_code import python_files

LABELS = ["elbow */ int x = 1; /*", 'a"""b \\N{x} \\', "c\x00d ??/ %e\nf"]


def _robot(name: str):
    links = [
        {"name": f"l{k}", "joint": f"q{k}", "joint_name": label,
         "transform": f"Rz(q{k}) Tx(0.3)" if k % 2 else f"Ry(q{k}) Tx(0.2)",
         "mass": 1 + k, "com": [0.1, 0, 0], "inertia": [0.01, 0.02, 0.03, 0, 0, 0]}
        for k, label in enumerate(LABELS, start=1)
    ]  # fmt: skip
    return parse_robot({"name": name, "gravity": [0, 0, -9.81], "links": links})


@pytest.fixture(scope="module")
def model():
    return export_model(_robot("K-1 */ arm"))


def test_the_identifier_is_made_from_the_name_and_avoids_the_code_s_own(model):
    assert model.name == "robot_k_1_arm"
    assert identifier("example") == "robot_example" and identifier("k") == "robot_k"
    assert identifier("sin") == "sin" and name_problem("sin") is None  # prefixes: sin_gravity
    for bad in ["k", "k_arm", "example", "int", "Arm", "9a", "a" * 41]:
        assert name_problem(bad) is not None, bad
        with pytest.raises(ValueError, match=f"^name: '{bad}'"):
            export_model(_robot("x"), name=bad)


def test_c_with_hostile_labels_builds_strictly(model, tmp_path):
    folder = write_files(c_files(model), tmp_path)
    source = (folder / f"{model.name}.c").read_text()
    assert "int x = 1;" in source  # kept, but inside the comment
    obj = tmp_path / "m.o"
    command = [compiler(), *STRICT, "-c", "-o", str(obj), str(folder / f"{model.name}.c")]
    run = subprocess.run(command, capture_output=True, text=True)
    assert run.returncode == 0 and not run.stderr, run.stderr
    symbols = subprocess.run(["nm", str(obj)], capture_output=True, text=True).stdout
    assert " x\n" not in symbols  # the label's "int x" was not compiled


def test_python_with_hostile_labels_imports_and_keeps_them_exactly(model, tmp_path):
    folder = write_files(python_files(model), tmp_path)
    spec = importlib.util.spec_from_file_location("hostile_labels", folder / f"{model.name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    assert tuple(LABELS) == module.JOINTS
    assert module.DOF == 3


def test_octave_comments_stay_comments(model):
    for name, text in octave_files(model).items():
        assert "\x00" not in text and "\r" not in text, name
        for line in text.splitlines():
            stripped = line.strip()
            if "elbow" in stripped or 'a"""b' in stripped:
                assert stripped.startswith("%"), (name, line)


@pytest.mark.parametrize("name", ["os", "math", "json", "random", "numpy", "casadi", "typing"])
def test_a_name_that_would_shadow_a_module_is_refused_and_avoided(name):
    # export --name os wrote os.py, which every script beside it then imported instead of
    # Python's os (issue 25)
    assert name_problem(name) is not None
    made = identifier(name)
    assert made != name and name_problem(made) is None
