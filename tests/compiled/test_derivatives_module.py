"""The compiled derivatives (robomodel.compiled.derivatives_module) against Pinocchio's
``computeRNEADerivatives`` / ``computeABADerivatives`` (friction added) and central
differences of the numeric Newton–Euler, ≤ 1e-10 relative at random states; batches, the
Python fallback, the cache, and a singular mass matrix."""

from __future__ import annotations

import numpy as np
import pytest
from derivative_cases import QUICK, SLOW, numeric_derivatives, pinocchio_derivatives, robot, states
from urdf_arms import relative_error

from robomodel.compiled import derivatives_module, kernel_cache
from robomodel.compiled.derivatives_module import SingularMassMatrix, compile_derivatives
from robomodel.core.errors import Error
from robomodel.description.robot_file import load_robot

pytest.importorskip("pinocchio")

TOL = 1e-10
KEYS = ["dtau_dq", "dtau_dqd", "dg_dq", "dqdd_dq", "dqdd_dqd", "dqdd_dtau"]


def _ours(d, q, qd, qdd, tau) -> dict[str, np.ndarray]:
    dtau_dq, dtau_dqd = d.inverse_dynamics_derivatives(q, qd, qdd)
    dqdd_dq, dqdd_dqd, minv = d.forward_dynamics_derivatives(q, qd, tau)
    return dict(
        zip(
            KEYS, (dtau_dq, dtau_dqd, d.gravity_derivative(q), dqdd_dq, dqdd_dqd, minv), strict=True
        )
    )


def _check(key: str, count: int) -> None:
    r = robot(key)
    d = compile_derivatives(r, progress=False)
    assert d.backend == "c"
    for q, qd, qdd in states(r.dof, count=count):
        numeric = numeric_derivatives(r, q, qd, qdd)
        ours = _ours(d, q, qd, qdd, numeric["tau"])
        pinocchio = pinocchio_derivatives(r, q, qd, qdd)
        for k in KEYS:
            assert relative_error(ours[k], numeric[k]) < TOL, (key, k, "differences")
            assert relative_error(ours[k], pinocchio[k]) < TOL, (key, k, "Pinocchio")


@pytest.mark.parametrize("key", QUICK)
def test_small_robots(key):
    _check(key, count=3)


@pytest.mark.slow
@pytest.mark.parametrize("key", SLOW)
def test_six_and_seven_axis_arms(key):
    _check(key, count=3)


@pytest.mark.parametrize(("key", "count"), [("mp5-drives", 6), ("random7-drives", 9)])
def test_a_batch_is_the_states_one_by_one(key, count):
    """A batch goes four states at a time through the lanes kernels (AVX2 where the CPU has
    it) and the rest one by one: every state's numbers are the one-state call's, bit for bit
    (``count`` is no multiple of 4, so both paths run)."""
    r = robot(key)
    d = compile_derivatives(r, progress=False)
    rows = states(r.dof, count=count, seed=3)
    q, qd, qdd = (np.array(x) for x in zip(*rows, strict=True))
    tau = np.array([numeric_derivatives(r, *s)["tau"] for s in rows])
    batch = [*d.inverse_dynamics_derivatives(q, qd, qdd), d.gravity_derivative(q)]
    batch += list(d.forward_dynamics_derivatives(q, qd, tau))
    assert [b.shape for b in batch] == [(count, r.dof, r.dof)] * 6
    for i in range(count):
        one = [*d.inverse_dynamics_derivatives(q[i], qd[i], qdd[i]), d.gravity_derivative(q[i])]
        one += list(d.forward_dynamics_derivatives(q[i], qd[i], tau[i]))
        for b, o in zip(batch, one, strict=True):
            np.testing.assert_array_equal(b[i], o)


def test_python_fallback_gives_the_same_numbers(monkeypatch, tmp_path):
    monkeypatch.setenv(kernel_cache.CACHE_ENV, str(tmp_path))
    monkeypatch.setattr(derivatives_module, "_modules", {})
    monkeypatch.setattr(kernel_cache, "compiler", lambda: None)
    r = robot("mp5-drives")
    fallback = compile_derivatives(r, progress=False)
    assert fallback.backend == "python"
    monkeypatch.undo()
    compiled = compile_derivatives(r, progress=False)
    assert compiled.backend == "c"
    rows = states(r.dof, count=2, seed=5)
    q, qd, qdd = (np.array(x) for x in zip(*rows, strict=True))
    for one in (0, slice(None)):
        a = fallback.forward_dynamics_derivatives(q[one], qd[one], qdd[one])
        b = compiled.forward_dynamics_derivatives(q[one], qd[one], qdd[one])
        a += fallback.inverse_dynamics_derivatives(q[one], qd[one], qdd[one])
        b += compiled.inverse_dynamics_derivatives(q[one], qd[one], qdd[one])
        for x, y in zip(a, b, strict=True):
            np.testing.assert_allclose(x, y, rtol=1e-13, atol=1e-13)
        np.testing.assert_allclose(
            fallback.gravity_derivative(q[one]), compiled.gravity_derivative(q[one]), atol=1e-12
        )


def test_built_once_then_from_the_cache(monkeypatch, tmp_path, capsys):
    monkeypatch.setenv(kernel_cache.CACHE_ENV, str(tmp_path))
    monkeypatch.setattr(derivatives_module, "_modules", {})
    compile_derivatives(robot("pendulum2"), progress=None)
    said = capsys.readouterr().err
    assert "building the derivatives of pendulum2" in said and "built the derivatives" in said
    entries = [e for e in kernel_cache.cache_entries(tmp_path) if e.get("derivatives")]
    assert len(entries) == 1
    monkeypatch.setattr(derivatives_module, "_modules", {})
    monkeypatch.setattr(derivatives_module, "kernels", lambda r: pytest.fail("derived again"))
    assert compile_derivatives(robot("pendulum2"), progress=None).backend == "c"
    assert capsys.readouterr().err == ""


def test_the_ordinary_build_builds_no_derivatives(monkeypatch, tmp_path):
    from robomodel.compiled.model import compile_model

    monkeypatch.setenv(kernel_cache.CACHE_ENV, str(tmp_path))
    monkeypatch.setattr(derivatives_module, "kernels", lambda r: pytest.fail("derived"))
    compile_model(robot("pendulum2"), progress=False)
    assert not [e for e in kernel_cache.cache_entries(tmp_path) if e.get("derivatives")]


def test_singular_mass_matrix_is_one_error():
    from export.export_cases import massless_turntable

    d = compile_derivatives(massless_turntable(), progress=False)
    singular, fine = np.zeros(2), np.array([0.0, 0.7])
    with pytest.raises(SingularMassMatrix, match="not positive definite at this state") as e:
        d.forward_dynamics_derivatives(singular, np.zeros(2), np.zeros(2))
    assert isinstance(e.value, Error) and isinstance(e.value, ValueError)
    assert "\n" not in str(e.value)
    with pytest.raises(SingularMassMatrix, match="at state 1"):
        d.forward_dynamics_derivatives(
            np.array([fine, singular]), np.zeros((2, 2)), np.zeros((2, 2))
        )
    # in a group of four that the lanes kernels take at once, and after one
    for states_, bad in (([fine, fine, singular, singular, fine], 2), ([fine] * 5 + [singular], 5)):
        with pytest.raises(SingularMassMatrix, match=f"at state {bad}$"):
            d.forward_dynamics_derivatives(
                np.array(states_), np.zeros((len(states_), 2)), np.zeros((len(states_), 2))
            )
    assert np.isfinite(d.forward_dynamics_derivatives(fine, np.zeros(2), np.zeros(2))[0]).all()


def test_shapes_are_checked():
    d = compile_derivatives(robot("pendulum2"), progress=False)
    with pytest.raises(ValueError, match="qd must have shape"):
        d.inverse_dynamics_derivatives(np.zeros(2), np.zeros(3), np.zeros(2))
    with pytest.raises(ValueError, match="tau must have shape"):
        d.forward_dynamics_derivatives(np.zeros((4, 2)), np.zeros((4, 2)), np.zeros((3, 2)))
    with pytest.raises(ValueError, match="q must be one state"):
        d.gravity_derivative([["a", "b"]])


def _same(bound, folded, seed: int, count: int = 9) -> None:
    """Every derivative of ``bound`` equals ``folded``'s at random states, one by one and in
    a batch through the lanes (relative to the largest entry: round-off only)."""
    r = folded.robot
    rows = states(r.dof, count=count, seed=seed)
    q, qd, qdd = (np.array(x) for x in zip(*rows, strict=True))
    for args in ((q, qd, qdd), (q[0], qd[0], qdd[0])):
        got = [*bound.inverse_dynamics_derivatives(*args), bound.gravity_derivative(args[0])]
        got += bound.forward_dynamics_derivatives(*args)
        ref = [*folded.inverse_dynamics_derivatives(*args), folded.gravity_derivative(args[0])]
        ref += folded.forward_dynamics_derivatives(*args)
        for k, (a, b) in enumerate(zip(got, ref, strict=True)):
            assert relative_error(a, b) < 1e-12, k


def test_run_time_parameters_are_the_build_with_them_folded_in():
    d = compile_derivatives(load_robot("mp5"), parameters=["m5", "a4"], progress=False)
    assert d.backend == "c" and d.parameter_names == ("m5", "a4")
    assert d.parameter_values.tolist() == [20.0, 0.3]  # mp5.toml: kg, m
    for k, (m5, a4) in enumerate([(35.5, 0.45), (1.0, 0.05)]):
        folded = compile_derivatives(load_robot("mp5", values={"m5": m5, "a4": a4}))
        bound = d.at({"m5": m5, "a4": a4})
        assert float(bound.robot.links[-1].mass) == pytest.approx(m5, abs=1e-12)
        _same(bound, folded, seed=k)
    assert d.parameter_values.tolist() == [20.0, 0.3]  # binding leaves d as it was


@pytest.mark.slow
def test_a_payload_and_a_random_arm_with_run_time_parameters():
    """The Panda URDF with a payload mass (the general form) and a random 7-link arm with
    arbitrary angles, its last mass and a tilt of its first transform run-time parameters:
    the bound derivatives are the folded builds', which the tests above check against
    Pinocchio and differences."""
    from compiled.test_runtime_parameters import _random_with_parameters, _tool_point

    from robomodel.description.variants import perturbed_robot, with_payload

    panda = robot("panda-hand")
    d = compile_derivatives(with_payload(panda), parameters=["payload"], progress=False)
    folded = perturbed_robot(panda, 1.0, payload=7.0, payload_at=_tool_point(panda))
    _same(d.at([7.0]), compile_derivatives(folded, progress=False), seed=5)
    arm = _random_with_parameters(3)
    d = compile_derivatives(arm, parameters=["mtip", "tilt"], progress=False)
    values = {"mtip": 0.4, "tilt": -1.2}  # kg, rad
    folded = compile_derivatives(arm.with_parameters(values=values), progress=False)
    _same(d.at(values), folded, seed=6)


def test_bad_run_time_parameters_are_one_error():
    r = load_robot("mp5")
    with pytest.raises(Error, match="no parameter 'm6'"):
        compile_derivatives(r, parameters=["m6"])
    with pytest.raises(Error, match="named twice"):
        compile_derivatives(r, parameters=["m5", "m5"])
    d = compile_derivatives(r, parameters=["m5"], progress=False)
    with pytest.raises(Error, match="no run-time parameter 'a4'"):
        d.at({"a4": 0.2})
    with pytest.raises(Error, match="expected 1 values"):
        d.at([1.0, 2.0])
    with pytest.raises(Error, match="finite"):
        d.at([float("nan")])
    with pytest.raises(Error, match="a2"):
        compile_derivatives(load_robot("mp5", symbolic=["a2"]), parameters=["m5"])


def test_a_model_with_run_time_parameters_shares_one_build_of_its_derivatives():
    """derivatives_of(model): the model's run-time parameters stay the derivatives' (a sweep
    over them builds once), at the model's values."""
    from robomodel.compiled.model import compile_model

    model = compile_model(load_robot("mp5"), parameters=["m5"], progress=False)
    light, heavy = (
        derivatives_module.derivatives_of(model),
        derivatives_module.derivatives_of(model.at({"m5": 33.0})),
    )
    assert heavy.parameter_names == ("m5",) and heavy.parameter_values.tolist() == [33.0]
    assert heavy.backend == light.backend == "c"
    folded = compile_derivatives(load_robot("mp5", values={"m5": 33.0}), progress=False)
    _same(heavy, folded, seed=8)
    plain = derivatives_module.derivatives_of(compile_model(load_robot("mp5"), progress=False))
    assert plain.parameter_names == ()
