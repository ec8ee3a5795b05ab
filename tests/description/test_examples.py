"""The robot files of examples/: each loads as documented, and the imported UR5 is its URDF."""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pytest
from urdf_arms import robots_folder

from robomodel.description.robot_file import RobotFileWarning, load_robot
from robomodel.numeric.newton_euler_numeric import Chain

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


@pytest.mark.parametrize("name", sorted(p.stem for p in EXAMPLES.glob("*.toml")))
def test_every_example_loads_without_surprises(name):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        robot = load_robot(EXAMPLES / f"{name}.toml")
    assert robot.name == name
    assert robot.dof >= 3
    expected = {"puma560": 2}.get(name, 0)  # PUMA 560's published inertias, said in its file
    messages = [str(w.message) for w in caught if issubclass(w.category, RobotFileWarning)]
    assert len(messages) == expected, messages
    assert all("triangle inequality" in m for m in messages)


def test_the_imported_ur5_is_the_urdf():
    urdf = robots_folder() / "ur_description/urdf/ur5_robot.urdf"
    ours, theirs = load_robot(EXAMPLES / "ur5.toml"), load_robot(urdf, tip="tool0")
    assert [j.label for j in ours.joints] == [j.label for j in theirs.joints]
    assert ours.tool_transform == theirs.tool_transform
    assert [(f.name, f.parent, f.transform) for f in ours.frames] == [
        (f.name, f.parent, f.transform) for f in theirs.frames
    ]
    a, b = Chain.from_robot(ours), Chain.from_robot(theirs)
    rng = np.random.default_rng(5)
    for _ in range(3):
        q, qd, qdd = (rng.uniform(-2, 2, 6) for _ in range(3))
        np.testing.assert_array_equal(a.mass_matrix(q), b.mass_matrix(q))  # the same numbers
        np.testing.assert_array_equal(
            a.inverse_dynamics(q, qd, qdd), b.inverse_dynamics(q, qd, qdd)
        )
