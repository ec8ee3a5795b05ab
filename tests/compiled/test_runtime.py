"""The runtime: built once, kept in the kernel cache beside the robots, shared by them all."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest
from repo_paths import EXAMPLES

from robomodel.compiled import kernel_cache as build
from robomodel.compiled.runtime import RUNTIME_FLAGS, RUNTIME_PREFIX, bind
from robomodel.description.robot_file import load_robot

# Two robots built in one process, then one of them loaded in another: what the cache holds.
_BUILD_TWO = """
import json, sys
from robomodel.compiled.model import compile_model
from robomodel.description.robot_file import load_robot
models = [compile_model(load_robot(p)) for p in sys.argv[1:]]
print(json.dumps([m.info.from_cache for m in models]))
"""


def _runtime_entries(folder) -> list[dict]:
    return [e for e in build.cache_entries(folder) if e["module"].startswith(RUNTIME_PREFIX)]


def test_the_runtime_is_built_once_for_every_robot(tmp_path):
    if build.compiler() is None:
        pytest.skip("no C compiler")
    env = {"ROBOMODEL_CACHE_DIR": str(tmp_path), "PATH": "/usr/bin:/bin"}
    robots = ["pendulum2", str(EXAMPLES / "planar3.toml")]

    def run(*paths: str) -> list[bool]:
        done = subprocess.run(
            [sys.executable, "-c", _BUILD_TWO, *paths],
            capture_output=True,
            text=True,
            env=env | {"PYTHONPATH": ":".join(sys.path)},
            check=True,
        )
        return json.loads(done.stdout.splitlines()[-1])

    assert run(*robots) == [False, False]
    (entry,) = _runtime_entries(tmp_path)  # one runtime for both robots
    assert entry["complete"] and entry["flags"] == RUNTIME_FLAGS
    assert entry["label"] == "robomodel's runtime (integrator and bindings)"
    robot_entries = [e for e in build.cache_entries(tmp_path) if e.get("robot")]
    assert sorted(e["robot"] for e in robot_entries) == ["pendulum2", "planar3"]
    assert all(e["flags"] == build.FLAGS for e in robot_entries)
    record = (tmp_path / f"{entry['module']}.json").read_text()
    assert run(robots[0]) == [True]  # a later process loads both, builds neither
    assert (tmp_path / f"{entry['module']}.json").read_text() == record
    assert len(_runtime_entries(tmp_path)) == 1


def test_a_binding_checks_what_it_is_given(mp5_compiled):
    kernels = bind(mp5_compiled.module)
    assert (kernels.ndof, kernels.nparam, kernels.ny, kernels.has_friction) == (5, 0, 11, 0)
    q = np.linspace(-1, 1, 5)
    assert np.array_equal(kernels.mass_matrix(q), mp5_compiled.mass_matrix(q))
    runtime = type(kernels)
    with pytest.raises(TypeError, match="the capsule `kernels` of a robot's compiled module"):
        runtime(mp5_compiled.module.NDOF)
    with pytest.raises(ValueError, match="values must have 0 entries, got 2"):
        runtime(mp5_compiled.module.kernels, np.ones(2))
    with pytest.raises(TypeError, match=r"mass_matrix\(\) takes 1 arguments, got 2"):
        kernels.mass_matrix(q, q)


def test_bound_values_are_the_bindings_own(tmp_path):
    # Two bindings of one parametric module compute at their own values, call after call.
    from robomodel.compiled.model import compile_model

    model = compile_model(load_robot("mp5"), parameters=["m5"])
    light, heavy = bind(model.module, [1.0]), bind(model.module, [30.0])
    q = np.zeros(5)
    g_light, g_heavy = light.gravity(q), heavy.gravity(q)
    assert g_heavy[2] - g_light[2] == pytest.approx(29.0 * 9.81, rel=1e-12)  # N
    assert np.array_equal(light.gravity(q), g_light)  # not the other's, set last
