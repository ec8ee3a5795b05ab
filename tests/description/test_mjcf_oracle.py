"""The MuJoCo oracle of tests/mjcf_arms.py checked on its own (it uses no robomodel), and the
shipped Menagerie fixtures: what they are, and that the oracle computes what it says."""

from __future__ import annotations

import re

import mujoco
import numpy as np
import pytest
from mjcf_arms import (
    ARMS,
    MENAGERIE,
    MujocoOracle,
    arm_path,
    bodies_without_inertial,
    full_model_restricted,
    relative_to_scale,
    stripped_xml,
)

TOL = 1e-12  # relative to the largest entry: the same MuJoCo arithmetic two ways
STATES = 5


@pytest.fixture(scope="module", params=sorted(ARMS))
def oracle(request) -> MujocoOracle:
    spec = ARMS[request.param]
    return MujocoOracle(arm_path(request.param), spec.tip, spec.base)


def states(oracle: MujocoOracle, seed: int = 26):
    """``STATES`` seeded (q, q̇, q̈) inside the joints' ranges (±π where unlimited)."""
    rng = np.random.default_rng(seed)
    low = np.where(np.isnan(oracle.ranges[:, 0]), -np.pi, oracle.ranges[:, 0])
    high = np.where(np.isnan(oracle.ranges[:, 1]), np.pi, oracle.ranges[:, 1])
    for _ in range(STATES):
        yield rng.uniform(low, high), rng.uniform(-1.5, 1.5, oracle.n), rng.uniform(-2, 2, oracle.n)


def test_the_fixtures_are_real_files_with_licences_and_sources_and_no_meshes():
    readme = (MENAGERIE / "README.md").read_text(encoding="utf-8")
    files = sorted(MENAGERIE.glob("*/*.xml"))
    assert len(files) == 9
    for xml in files:
        assert (xml.parent / "LICENSE").read_text(encoding="utf-8").strip()
        name = re.escape(f"{xml.parent.name}/{xml.name}")
        row = re.search(rf"\| {name} \|.*\| ([0-9a-f]{{40}}) \|", readme)
        assert row, f"{xml.name} has no source row in README.md"
    assert not [p for p in MENAGERIE.rglob("*") if p.suffix.lower() in (".stl", ".obj", ".png")]


def test_mujoco_refuses_the_files_as_shipped_for_their_missing_meshes():
    with pytest.raises(ValueError, match=r"(?i)mesh|file|resource"):
        mujoco.MjModel.from_xml_path(str(arm_path("ur5e")))


def test_stripping_keeps_every_body_and_inertia():
    path = arm_path("xarm7")
    text = stripped_xml(path)
    assert ' mesh="' not in text and "<mesh " not in text  # defaults may keep type="mesh"
    model = mujoco.MjModel.from_xml_string(text)
    assert model.nbody == 1 + 15 and model.njnt == 13
    link1 = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "link1")
    assert model.body_mass[link1] == pytest.approx(2.382, rel=1e-15)


def test_include_is_spliced_in():
    plain, scene = (MujocoOracle(arm_path(a), ARMS[a].tip) for a in ("panda", "panda-scene"))
    q = np.linspace(-1, 1, 7)
    assert relative_to_scale(scene.mass_matrix(q), plain.mass_matrix(q)) == 0


def test_bodies_without_inertial_never_move_with_a_mesh_mass():
    found = {a: bodies_without_inertial(arm_path(a)) for a in ARMS}
    assert found["panda"] == [("link8", False, True)]  # between link7 and hand: no geom, no mass
    assert found["fr3"] == [("base", False, False), ("fr3_link0", True, False)]  # world-fixed
    assert all(not (mesh and moves) for bodies in found.values() for _, mesh, moves in bodies)
    assert not found["ur5e"] and not found["xarm7"] and not found["gen3"] and not found["iiwa14"]


def test_what_each_file_gives_the_chain():
    fr3 = MujocoOracle(arm_path("fr3"), "fr3_link7")
    np.testing.assert_array_equal(fr3.armature, [0.195] * 4 + [0.074] * 3)
    np.testing.assert_array_equal(fr3.damping, [0.21] * 7)
    np.testing.assert_array_equal(fr3.frictionloss, [1.137] * 4 + [0.763, 0.44, 0.248])
    np.testing.assert_array_equal(fr3.ranges[5], [0.5445, 4.5169])
    ur5e = MujocoOracle(arm_path("ur5e"), "wrist_3_link")
    np.testing.assert_array_equal(ur5e.damping, [200, 200, 200, 15, 15, 15])
    np.testing.assert_array_equal(ur5e.ranges[2], [-3.1415, 3.1415])  # class size3_limited
    gen3 = MujocoOracle(arm_path("gen3"), "bracelet_link")
    assert np.isnan(gen3.ranges[0]).all() and not gen3.armature.any()
    np.testing.assert_array_equal(gen3.gravity, [0, 0, -9.81])


LAST_BODY = {"panda": "link7", "panda-link7": "link7", "panda-nohand": "link7",
             "panda-scene": "link7", "xarm7": "link7"}  # fmt: skip


@pytest.mark.parametrize("arm", sorted(ARMS))
def test_the_chain_is_as_long_as_listed(arm):
    spec = ARMS[arm]
    oracle = MujocoOracle(arm_path(arm), spec.tip, spec.base)
    assert oracle.n == spec.dof == oracle.model.nv
    assert oracle.bodies[-1] == LAST_BODY.get(arm, spec.tip)  # the tip, or what it is fixed to


def test_mass_matrix_is_symmetric_positive_definite_with_armature_on_its_diagonal(oracle):
    saved = oracle.model.dof_armature.copy()
    for q, _, _ in states(oracle):
        m = oracle.mass_matrix(q)
        assert relative_to_scale(m.T, m) == 0
        assert np.linalg.eigvalsh(m).min() > 0
        oracle.model.dof_armature[:] = 0
        try:
            rigid = oracle.mass_matrix(q)
        finally:
            oracle.model.dof_armature[:] = saved
        np.testing.assert_allclose(
            m - rigid, np.diag(oracle.armature), rtol=0, atol=TOL * np.abs(m).max()
        )


def test_bias_is_gravity_at_rest_and_quadratic_in_velocity(oracle):
    for q, qd, _ in states(oracle):
        g = oracle.gravity_forces(q)
        np.testing.assert_array_equal(oracle.bias(q, np.zeros(oracle.n)), g)
        c1, c2 = oracle.bias(q, qd) - g, oracle.bias(q, 2 * qd) - g
        assert relative_to_scale(c2, 4 * c1) < 1e-11
        assert np.abs(g).max() > 0.1  # every arm has a joint that holds weight


def test_passive_is_the_damping_only(oracle):
    for q, qd, _ in states(oracle):
        np.testing.assert_allclose(oracle.passive(q, qd), -oracle.damping * qd, rtol=0, atol=1e-12)


def test_inverse_and_forward_dynamics_agree_with_m_and_bias(oracle):
    for q, qd, qdd in states(oracle):
        m, h, p = oracle.mass_matrix(q), oracle.bias(q, qd), oracle.passive(q, qd)
        tau = oracle.inverse(q, qd, qdd)
        assert relative_to_scale(tau, m @ qdd + h - p) < TOL
        assert relative_to_scale(oracle.forward(q, qd, tau), qdd) < 1e-10


def test_locked_joints_carry_their_mass_rigidly(oracle):
    """The locked model is MuJoCo's full tree restricted to the chain, the others at rest."""
    for q, qd, _ in states(oracle):
        m, h = full_model_restricted(oracle, q, qd)
        assert relative_to_scale(oracle.mass_matrix(q), m) < TOL
        assert relative_to_scale(oracle.bias(q, qd), h) < TOL


def test_frames_are_rigid_motions_and_the_base_is_the_world(oracle):
    for q, _, _ in states(oracle):
        for a in oracle.frames(q):
            np.testing.assert_allclose(a[:3, :3].T @ a[:3, :3], np.eye(3), rtol=0, atol=1e-12)
            np.testing.assert_array_equal(a[3], [0, 0, 0, 1])
        assert relative_to_scale(oracle.pose(oracle.bodies[-1], q), oracle.frames(q)[-1]) == 0
