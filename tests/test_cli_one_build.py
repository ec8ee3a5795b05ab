"""One robot, one build: every verb that needs the kernels of a robot uses the same cache
entry, whichever verb built it first (issue 23: ``run`` after ``dynamics`` compiled the
same robot a second time, the study naming the form that ``dynamics`` left to the library).
"""

from __future__ import annotations

import json

import pytest
from cli_runner import run_cli
from repo_paths import EXAMPLES

from robomodel.compiled import kernel_cache as build

pytestmark = pytest.mark.slow  # end-to-end: whole commands and a study

ROBOT = EXAMPLES / "planar3.toml"


def _entries(folder) -> list[dict]:
    return [e for e in build.cache_entries(folder) if not e.get("runtime")]


@pytest.mark.parametrize("first", ["run", "dynamics"])
def test_every_verb_uses_the_one_entry_of_the_robot(first, tmp_path, monkeypatch):
    cache = tmp_path / "cache"
    monkeypatch.setenv(build.CACHE_ENV, str(cache))
    verbs = {
        "fk": ["fk", ROBOT, "--q", "0.1,0.2,0.3", "--json"],
        "dynamics": ["dynamics", ROBOT, "--q", "0.1,0.2,0.3", "--tau", "1,0,0", "--json"],
        "simulate": ["simulate", ROBOT, "--forces", "0,0,0", "--t-end", "0.05"],
        "run": ["run", "--robot", ROBOT, "--forces", "0,0,0", "--t-end", "0.05"],
        "reach": ["reach", ROBOT, "--to", "0.6,0.4,0", "--out", tmp_path / "reach"],
        "export": ["export", ROBOT, "--lang", "python", "--out", tmp_path / "export"],
    }
    verbs["run"] += ["--out", tmp_path / "run", "--samples", "50", "--no-progress"]
    order = [first, *(v for v in verbs if v != first)]
    built = []
    for verb in order:
        code, out, err = run_cli(*verbs[verb])
        assert code in (0, 1), f"{verb}: {err}"  # reach may find the point unreachable
        built.append((verb, [e["module"] for e in _entries(cache)]))
        if verb == "fk":  # kinematics alone: nothing derived, nothing compiled
            assert "building" not in err
            assert json.loads(out)["robot"] == "planar3"
        if verb == "dynamics":  # --json: stdout is the JSON alone, the build said on stderr
            assert json.loads(out)["robot"] == "planar3"
            # first: it builds and says so; after run (whose own compile of the robot
            # left the decision in the cache): it loads, silently
            said = "robomodel: building the kernels of planar3" in err
            assert said == (first == "dynamics") == ("built the kernels of" in err), err
    entries = _entries(cache)
    assert len(entries) == 1, built
    assert entries[0]["robot"] == "planar3" and entries[0]["complete"]
    # and the runtime, where this process built it (it is loaded once per process)
    assert len([e for e in build.cache_entries(cache) if e.get("runtime")]) <= 1
    # The entry was made by the first verb that needed it, never again.
    first_kernels = next(modules for verb, modules in built if modules)
    assert all(modules in ([], first_kernels) for _, modules in built)
