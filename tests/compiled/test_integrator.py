"""The integrator's statuses and force kinds: one IntEnum each, rendered into the C template,
and the compiled module built from it answers with those numbers."""

from __future__ import annotations

import re
from functools import cache
from importlib import resources

import numpy as np
import pytest
from robots import random_robot_data

from robomodel.compiled.codegen import runtime_source
from robomodel.compiled.integrator import ForceKind, Status, c_enum, c_enums
from robomodel.compiled.model import compile_model
from robomodel.description.robot_file import parse_robot
from robomodel.studies.simulation import simulate

# What Trajectory.status has always said (tests, result files and reports read these).
TEXTS = {
    0: "completed",
    1: "lower limit",
    2: "upper limit",
    3: "velocity limit",
    4: "force limit",
    5: "non-finite state",
    6: "singular mass matrix",
    7: "step size too small",
    8: "force error",
    9: "interrupted",
    10: "progress error",
    11: "step budget",
}


def _enum_members(text: str) -> dict[str, int]:
    """``NAME = value`` pairs of the C ``enum { ... };`` declarations in ``text``."""
    bodies = re.findall(r"enum\s*\{([^}]*)\}\s*;", text)
    pairs = [item.split("=") for body in bodies for item in body.split(",") if item.strip()]
    return {name.strip(): int(value) for name, value in pairs}


def test_status_texts_are_the_trajectory_statuses():
    assert {int(s): s.text for s in Status} == TEXTS
    assert Status(3) is Status.VELOCITY_LIMIT and Status.VELOCITY_LIMIT.text == "velocity limit"
    assert [int(k) for k in ForceKind] == [0, 1, 2]


@pytest.mark.parametrize("members", [Status, ForceKind])
def test_rendered_c_enum_lists_every_member(members):
    line = c_enum(members)
    assert line.startswith("enum {") and line.endswith("};")
    assert _enum_members(line) == {m.c_name: int(m) for m in members}
    assert line in c_enums().splitlines()


def test_c_names_are_distinct_and_prefixed():
    names = [m.c_name for m in Status] + [m.c_name for m in ForceKind]
    assert len(set(names)) == len(names)
    assert all(n.startswith("STATUS_") for n in names[: len(Status)])
    assert all(n.startswith("FORCE_") for n in names[len(Status) :])


def test_template_takes_its_enums_from_the_module():
    csrc = resources.files("robomodel.compiled").joinpath("csrc")
    template = csrc.joinpath("runtime.c").read_text()
    assert "@INTEGRATOR_ENUMS@" in template
    for part in ("runtime.c", "runtime_bindings.c", "runtime_integrator.c", "runtime_batch.c"):
        assert _enum_members(csrc.joinpath(part).read_text()) == {}  # nothing typed by hand
    source = runtime_source("_robomodel_test")
    assert "@INTEGRATOR_ENUMS@" not in source
    assert c_enums() in source
    members = _enum_members(source)
    assert members == {m.c_name: int(m) for m in [*Status, *ForceKind]}
    used = set(re.findall(r"\b(?:STATUS|FORCE)_[A-Z_]+\b", source))
    assert used <= set(members), used - set(members)  # every name the C uses is declared


@cache
def _limited():
    data = random_robot_data(5, 2)
    data["gravity"] = [0.0, 0.0, 0.0]
    data["links"][0]["limits"] = {"velocity": 0.5}
    return compile_model(parse_robot(data, source="limited.toml"))


def _integrate(model, force, kind: ForceKind, t_end: float = 5.0) -> dict:
    """The compiled integrator called directly, with the velocity limit of :func:`_limited`."""
    n = model.n
    inf = np.full(n, np.inf)
    return model.integrator(
        y0=np.zeros(2 * n + 1), t_eval=np.linspace(0.0, t_end, 11), t_end=t_end, rtol=1e-10,
        atol=1e-12, max_step=np.inf, first_step=0.0, dt=0.0, every=1, force=force,
        force_kind=kind, lower=-inf, upper=inf, velocity=np.array([0.5, np.inf]),
        force_limit=inf, progress=None, progress_steps=64,
    )  # fmt: skip


def test_compiled_integrator_answers_with_the_enum_values():
    model = _limited()
    if model.integrator is None:
        pytest.skip("no C compiler: no compiled integrator")
    raw = _integrate(model, np.array([5.0, 0.0]), ForceKind.CONSTANT)
    assert raw["status"] == Status.VELOCITY_LIMIT
    assert simulate(model, [5.0, 0.0], 5.0, engine="c").status == Status.VELOCITY_LIMIT.text

    def failing(t, q, qd):
        raise RuntimeError("sensor lost")

    raw = _integrate(model, failing, ForceKind.PYTHON)
    assert raw["status"] == Status.FORCE_ERROR and "sensor lost" in raw["message"]
    raw = _integrate(model, lambda t, q, qd: np.zeros(2), ForceKind.PYTHON, t_end=1.0)
    assert raw["status"] == Status.COMPLETED


def test_python_engine_answers_with_the_same_statuses():
    traj = simulate(_limited(), [5.0, 0.0], 5.0, engine="python")
    assert traj.status == Status.VELOCITY_LIMIT.text


def _options(model, **changed) -> dict:
    """The integrator's keyword options for a 1 s run of ``model`` at rest, with ``changed``."""
    n = model.n
    inf = np.full(n, np.inf)
    options = dict(
        y0=np.zeros(2 * n + 1),
        t_eval=np.linspace(0.0, 1.0, 5),
        t_end=1.0,
        rtol=1e-10,
        atol=1e-12,
        max_step=np.inf,
        first_step=0.0,
        dt=0.0,
        every=1,
        force=np.zeros(n),
        force_kind=int(ForceKind.CONSTANT),
        lower=-inf,
        upper=inf,
        velocity=inf,
        force_limit=inf,
    )
    return options | changed


def test_the_options_take_numpy_integers_and_name_an_unknown_one():
    model = _limited()
    run = model.integrator(**_options(model, max_steps=np.int64(5000), max_samples=np.int64(9)))
    assert Status(run["status"]) == Status.COMPLETED
    with pytest.raises(TypeError, match=r"^integrate\(\) has no option 'bogus'$"):
        model.integrator(**_options(model, bogus=1))
    with pytest.raises(TypeError, match=r"^integrate\(\) needs the option rtol$"):
        model.integrator(**{k: v for k, v in _options(model).items() if k != "rtol"})
    batch = _options(model, y0=np.zeros((2, 2 * model.n + 1)), force=np.zeros((2, model.n)))
    with pytest.raises(TypeError, match="no progress option"):  # it runs without the GIL
        model.batch_integrator(**batch, progress=print, progress_steps=1)
    assert len(model.batch_integrator(**batch)["status"]) == 2


def test_a_force_that_fails_with_a_long_non_ascii_message_ends_the_run_with_it():
    # The message is cut at 511 bytes, maybe inside a character: read with "replace".
    def force(t, q, qd):
        raise RuntimeError("é" * 300)

    model = _limited()
    run = model.integrator(**_options(model, force=force, force_kind=int(ForceKind.PYTHON)))
    assert Status(run["status"]) == Status.FORCE_ERROR
    assert run["message"].startswith("RuntimeError: éé") and len(run["message"]) < 300
