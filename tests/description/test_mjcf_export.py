"""MJCF out: MuJoCo loads the exported file with robomodel's mass matrix (rotors included),
bias, damping, friction loss, ranges and frames, and what MuJoCo would refuse is refused or
bounded with a warning."""

from __future__ import annotations

import os
import tomllib
import warnings
import xml.etree.ElementTree as ET
from dataclasses import replace

import numpy as np
import pytest
import sympy as sp
from repo_paths import EXAMPLES
from robots import random_robot

from robomodel.compiled.frames import LinkFrames, frame_placements
from robomodel.description.mjcf_export import mjcf_names, mjcf_text, write_mjcf
from robomodel.description.robot import Frame, Robot
from robomodel.description.robot_file import (
    RobotFileError,
    RobotFileWarning,
    load_robot,
    parse_robot,
)
from robomodel.numeric.newton_euler_numeric import Chain

try:
    import mujoco
except ImportError:  # a test dependency: under CI its absence fails, see _mujoco
    mujoco = None

TOL = 1e-10  # relative to the largest entry (at least 1): MuJoCo diagonalises each inertia
# and its quaternions are the written 17-digit floats, normalised

# A chain with what the plain DH arms lack: a joint about a general axis (Ru) with a force
# limit and friction, a rotated inertia with products, a joint offset, a DH row whose O_i is
# off the joint's axis, a prismatic joint with a negative sign between rotations, a massless
# link, limits of every kind, rotors with gears, named frames on the base and on a link, and a
# rotated tool.
SKEWED = """
name = "skewed"

[parameters]
l1 = 0.1

[[links]]
name = "turret"
joint = "q1"
joint_name = "pan"
transform = "Tz(l1) Ru(q1)"
axis = [0, 0.6, 0.8]
mass = 2.0
com = [0.01, 0.02, 0.05]
inertia = [0.02, 0.03, 0.025, 0.001, -0.002, 0.0015]
inertia_frame = "Rz(0.3) Ry(-0.2) Rx(0.1)"
limits = {lower = -2.0, upper = 2.5, velocity = 3.0, force = 40.0}
friction = {viscous = 0.3, coulomb = 0.7}
armature = 2e-5
gear_ratio = 100

[[links]]
name = "arm"
joint = "q2"
dh = {theta = "q2 + pi/6", d = 0.05, a = 0.3, alpha = "pi/2"}
mass = 1.5
com = [-0.15, 0.0, 0.01]
inertia = [0.002, 0.012, 0.012, 0.0, 0.0, 0.0]
limits = {upper = 1.0}
friction = {viscous = 0.1}

[[links]]
name = "slide"
joint = "q3"
transform = "Ry(0.4) Tx(0.05 - q3) Rz(0.2) Tz(0.02)"
mass = 0.8
com = [0.0, 0.01, 0.02]
inertia = [0.001, 0.001, 0.0005, 0.0, 0.0, 0.0]
limits = {lower = -0.1, upper = 0.2, force = 100.0}
armature = 0.5

[[links]]
name = "spacer"
joint = "q4"
transform = "Rz(q4 - 0.7) Tx(0.02)"

[[links]]
name = "wrist"
joint = "q5"
transform = "Tx(0.1) Ry(-q5) Tz(0.03) Rx(-pi/2)"
mass = 0.3
com = [0.0, 0.0, 0.04]
inertia = [0.0004, 0.0003, 0.0002, 0.0, 0.0, 0.0]

[[frames]]
name = "camera"
link = "arm"
transform = "Tx(0.05) Rz(0.3) Ry(pi/2) Rx(-0.2)"

[[frames]]
name = "mount"
link = "base"
transform = "Tz(-0.01) Rz(0.2) Ry(-pi/2) Rx(0.5)"

[tool]
transform = "Tz(0.1) Rx(pi/2)"
"""


def _mujoco():
    if mujoco is None:
        message = "mujoco is not importable (pip install -e '.[test]')"
        if os.environ.get("CI") == "true":
            pytest.fail(message)
        pytest.skip(message)
    return mujoco


def _skewed() -> Robot:
    return parse_robot(tomllib.loads(SKEWED), source="skewed.toml")


def _with_drives(robot: Robot, seed: int) -> Robot:
    """``robot`` with random friction, rotors and gears on every joint."""
    rng = np.random.default_rng(seed)
    links = []
    for link in robot.links:
        v, c, a, g = (sp.Rational(round(x * 1000), 1000) for x in rng.uniform(0.05, 2, 4))
        joint = replace(link.joint, viscous=v, coulomb=c, armature=a / 100, gear_ratio=10 * g)
        links.append(replace(link, joint=joint))
    return replace(robot, links=tuple(links))


def _urdf_arm(arm: str) -> Robot:
    """One of example-robot-data's arms, read by robomodel's URDF reader."""
    from robomodel.description.urdf import parse_urdf

    pytest.importorskip("pinocchio")  # urdf_arms imports it
    from urdf_arms import ARMS, urdf_path

    path = urdf_path(arm)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RobotFileWarning)  # the locked fingers
        return parse_urdf(path.read_bytes(), tip=ARMS[arm][1], source=path.name)


ROBOTS = {
    "mp5": lambda: load_robot("mp5"),
    "pendulum2": lambda: load_robot("pendulum2"),
    "ur5_dh": lambda: _with_drives(load_robot(EXAMPLES / "ur5_dh.toml"), 1),
    "stanford": lambda: load_robot(EXAMPLES / "stanford.toml"),
    "irb140": lambda: load_robot(EXAMPLES / "irb140.toml"),
    "skewed": _skewed,
    **{f"urdf-{a}": (lambda a=a: _urdf_arm(a)) for a in ("ur5-tool0", "panda-finger", "xarm7")},
    **{f"random{s}": (lambda s=s: _with_drives(random_robot(s), s)) for s in (3, 11, 19, 27)},
    "random-floats": lambda: _with_drives(random_robot(5, n=7, digits=None), 5),
}


@pytest.fixture(params=sorted(ROBOTS))
def robot(request) -> Robot:
    return ROBOTS[request.param]()


def _export(robot: Robot) -> str:
    """The MJCF text; the warning of bounded point masses has its own test."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RobotFileWarning)
        return mjcf_text(robot)


def _states(n: int, count: int = 4, seed: int = 7):
    rng = np.random.default_rng(seed)
    for _ in range(count):
        yield rng.uniform(-1.5, 1.5, n), rng.uniform(-2.0, 2.0, n)


def _close(actual, expected, tol: float, what: str) -> None:
    actual, expected = np.asarray(actual, dtype=float), np.asarray(expected, dtype=float)
    scale = max(1.0, float(np.abs(expected).max(initial=0.0)))
    err = float(np.abs(actual - expected).max(initial=0.0)) / scale
    assert err <= tol, f"{what}: relative error {err:.3g} > {tol:g}"


def _loaded(robot: Robot):
    mj = _mujoco()
    model = mj.MjModel.from_xml_string(_export(robot))
    return mj, model, mj.MjData(model)


def test_mujoco_loads_it_with_the_same_dynamics(robot):
    mj, model, data = _loaded(robot)
    names = mjcf_names(robot)
    chain = Chain.from_robot(robot)
    assert (model.nq, model.nv, model.nu) == (robot.dof,) * 3
    qpos = [model.joint(j).qposadr[0] for j in names.joints]
    dofs = [model.joint(j).dofadr[0] for j in names.joints]
    viscous = chain.viscous if chain.viscous is not None else np.zeros(robot.dof)
    _close(model.dof_damping[dofs], viscous, 0, "damping")
    coulomb = chain.coulomb if chain.coulomb is not None else np.zeros(robot.dof)
    _close(model.dof_frictionloss[dofs], coulomb, 0, "frictionloss")
    rotor = chain.rotor if chain.rotor is not None else np.zeros(robot.dof)
    _close(model.dof_armature[dofs], rotor, 1e-15, "armature")
    for q, qd in _states(robot.dof):
        data.qpos[qpos], data.qvel[dofs] = q, qd
        mj.mj_forward(model, data)
        full = np.zeros((model.nv, model.nv))
        mj.mj_fullM(model, data, full)
        _close(full[np.ix_(dofs, dofs)], chain.mass_matrix(q), TOL, "M (rotors on the diagonal)")
        rigid = chain.inverse_dynamics(q, qd, np.zeros(robot.dof), friction=False)
        _close(data.qfrc_bias[dofs], rigid, TOL, "bias C qd + g")
        _close(data.qfrc_passive[dofs], -viscous * qd, TOL, "passive: -viscous qd")


def test_mujoco_puts_every_body_and_site_where_robomodel_has_the_frames(robot):
    mj, model, data = _loaded(robot)
    names = mjcf_names(robot)
    kinematics = LinkFrames(robot)
    qpos = [model.joint(j).qposadr[0] for j in names.joints]
    tool = "tool" if all(f.name != "tool" for f in robot.frames) else None
    for q, _ in _states(robot.dof, seed=3):
        data.qpos[qpos] = q
        mj.mj_kinematics(model, data)
        expected = dict(zip(names.bodies, kinematics.frames(q), strict=True))
        for name, placement in expected.items():
            body = model.body(name).id
            _close(data.xpos[body], placement[:3, 3], TOL, f"body {name} position")
            _close(data.xmat[body].reshape(3, 3), placement[:3, :3], TOL, f"body {name} axes")
        placements = frame_placements(kinematics, q)
        sites = {names.sites[f.name]: placements[f.name] for f in robot.frames}
        if tool:
            sites[names.tool] = placements["tool"]
        for name, placement in sites.items():
            site = model.site(name).id
            _close(data.site_xpos[site], placement[:3, 3], TOL, f"site {name} position")
            _close(data.site_xmat[site].reshape(3, 3), placement[:3, :3], TOL, f"site {name}")


def test_the_offset_is_folded_into_the_body_so_qpos0_is_q_zero():
    mj, model, data = _loaded(_skewed())
    assert np.all(model.qpos0 == 0) and np.all(model.jnt_range[3] == 0)  # q4: Rz(q4 - 0.7)
    mj.mj_kinematics(model, data)
    frames = LinkFrames(_skewed()).frames(np.zeros(5))
    _close(data.xmat[model.body("spacer").id].reshape(3, 3), frames[3][:3, :3], TOL, "q = 0")


def test_ranges_force_limits_and_the_velocity_comment():
    mj, model, _ = _loaded(_skewed())
    joints = [model.joint(n) for n in ("pan", "q2", "q3", "q4", "q5")]
    assert [bool(j.limited[0]) for j in joints] == [True, True, True, False, False]
    assert joints[0].range.tolist() == [-2.0, 2.5]
    assert joints[1].range.tolist() == [-1e300, 1.0]  # one-sided: the other far off
    assert joints[2].range.tolist() == [-0.1, 0.2]
    ids = [j.id for j in joints]
    assert model.jnt_actfrclimited[ids].tolist() == [1, 0, 1, 0, 0]
    assert model.jnt_actfrcrange[ids[0]].tolist() == [-40.0, 40.0]
    assert model.jnt_actfrcrange[ids[2]].tolist() == [-100.0, 100.0]
    assert model.jnt_type[ids].tolist() == [
        mj.mjtJoint.mjJNT_HINGE, mj.mjtJoint.mjJNT_HINGE, mj.mjtJoint.mjJNT_SLIDE,
        mj.mjtJoint.mjJNT_HINGE, mj.mjtJoint.mjJNT_HINGE,
    ]  # fmt: skip
    assert [model.actuator(k).trnid[0] for k in range(5)] == ids
    assert np.all(model.actuator_gear[:, 0] == 1)
    text = _export(_skewed())
    assert "<!-- pan: velocity limit 3.0 rad/s; MJCF has none -->" in text
    assert text.count("velocity limit") == 1


def test_gravity_and_a_motor_drive_it():
    """ctrl is the joint's generalized force: with it equal to the bias, M q̈ = -F_friction."""
    robot = replace(_skewed(), gravity=(sp.Integer(3), sp.Integer(-2), sp.Rational(-95, 10)))
    mj, model, data = _loaded(robot)
    assert model.opt.gravity.tolist() == [3.0, -2.0, -9.5]
    chain = Chain.from_robot(robot)
    q, qd = np.array([0.3, -0.2, 0.05, 1.0, -0.4]), np.zeros(5)
    data.qpos[:], data.qvel[:] = q, qd
    data.ctrl[:] = chain.bias(q, qd)
    mj.mj_forward(model, data)
    _close(data.qacc, np.zeros(5), TOL, "qacc held by the motors")


def test_names_are_the_links_labels_and_made_unique():
    pendulum = load_robot("pendulum2")
    twice = replace(
        pendulum,
        links=(replace(pendulum.links[0], name="world"), replace(pendulum.links[1], name="world")),
        frames=(Frame("tool", 2, ()), Frame("world", 0, ())),
    )
    names = mjcf_names(twice)
    assert names.bodies == ("world_2", "world_3")  # "world" is MuJoCo's
    assert names.sites == {"tool": "tool", "world": "world"} and names.tool == "tool_2"
    model = _mujoco().MjModel.from_xml_string(_export(twice))  # names MuJoCo takes
    assert [model.site(k).name for k in range(model.nsite)] == ["world", "tool", "tool_2"]
    assert mjcf_names(_skewed()).joints == ("pan", "q2", "q3", "q4", "q5")
    assert mjcf_names(_skewed()).sites == {"camera": "camera", "mount": "mount"}
    root = ET.fromstring(_export(_skewed()))
    assert root.tag == "mujoco" and root.get("model") == "skewed"
    assert [b.get("name") for b in root.iter("body")] == [
        "turret", "arm", "slide", "spacer", "wrist",
    ]  # fmt: skip
    escaped = replace(
        pendulum,
        name='a<b & "c"',
        links=(replace(pendulum.links[0], name="<l>"), pendulum.links[1]),
    )
    root = ET.fromstring(_export(escaped))
    assert root.get("model") == 'a<b & "c"' and root.find("worldbody/body").get("name") == "<l>"


def test_the_text_is_deterministic_and_every_number_reads_back():
    text = _export(_skewed())
    assert _export(_skewed()) == text
    # parsed (comments kept) and written again, it is the same text
    parser = ET.XMLParser(target=ET.TreeBuilder(insert_comments=True))
    again = ET.fromstring(text, parser)
    ET.indent(again, space="  ")
    declaration = '<?xml version="1.0" encoding="utf-8"?>\n'
    assert declaration + ET.tostring(again, "unicode") + "\n" == text
    root = ET.fromstring(text)
    assert root.find("compiler").attrib == {
        "angle": "radian",
        "autolimits": "true",
        "inertiafromgeom": "false",
        "boundinertia": "1e-14",
        "boundmass": "1e-14",
    }  # fmt: skip  (the massless spacer)
    numeric = ("pos", "quat", "axis", "range", "mass", "fullinertia", "armature", "damping")
    for el in root.iter():
        for key, value in el.attrib.items():
            if key in numeric or key in ("frictionloss", "actuatorfrcrange", "gravity"):
                for word in value.split():
                    assert repr(float(word)) == word, (el.tag, key, value)


def test_write_mjcf_writes_the_text(tmp_path):
    robot = load_robot("mp5")
    out = write_mjcf(robot, tmp_path / "mp5.xml")
    assert out.read_text(encoding="utf-8") == mjcf_text(robot)
    assert [p.name for p in tmp_path.iterdir()] == ["mp5.xml"]  # no temporary left behind


# ---- refusals and warnings ---------------------------------------------------------------


def test_a_point_mass_is_bounded_with_a_warning_naming_the_links():
    with pytest.warns(RobotFileWarning, match=r"1 'upper', 2 'lower'"):
        text = mjcf_text(load_robot("pendulum2"))
    assert ET.fromstring(text).find("compiler").get("boundinertia") == "1e-14"
    assert ET.fromstring(text).find("compiler").get("boundmass") is None  # both bobs weigh
    with warnings.catch_warnings():
        warnings.simplefilter("error", RobotFileWarning)
        mp5 = mjcf_text(load_robot("mp5"))  # real bodies: nothing to bound, no warning
    assert "bound" not in mp5


def test_mujoco_refuses_a_massless_body_without_the_bound():
    """Why the bound is there: MuJoCo refuses a moving body of zero mass even where the
    bodies it carries weigh (the skewed arm's spacer)."""
    mj = _mujoco()
    text = _export(_skewed())
    plain = text.replace(' boundinertia="1e-14" boundmass="1e-14"', "")
    assert plain != text
    with pytest.raises(ValueError, match="(?s)inertia.*Element name 'spacer'"):
        mj.MjModel.from_xml_string(plain)


def test_an_inertia_no_rigid_body_has_is_refused_in_one_line():
    """PUMA 560's published link 3 (0.086 > 0.066 + 0.0125 kg·m²): MuJoCo refuses it."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RobotFileWarning)  # the reader's: "used as given"
        puma = load_robot(EXAMPLES / "puma560.toml")
    with pytest.raises(RobotFileError) as info:
        mjcf_text(puma)
    message = str(info.value)
    assert "\n" not in message and "triangle inequality" in message and "MuJoCo" in message
    assert "puma560.toml: link 1" in message  # the first: one moment only


def test_a_symbolic_parameter_is_refused_in_one_line():
    with pytest.raises(RobotFileError) as info:
        mjcf_text(load_robot("mp5", symbolic=["a2"]))
    message = str(info.value)
    assert "\n" not in message
    assert (info.value.argument, info.value.item) == ("values", "a2")
    assert message.startswith("values a2: mp5.toml: parameter 'a2' is symbolic")
    with pytest.raises(RobotFileError) as info:
        mjcf_names(load_robot("mp5", symbolic=["a2"]))
    assert info.value.argument == "values"


def test_a_symbolic_value_is_refused_in_one_line():
    with pytest.raises(RobotFileError) as info:
        mjcf_text(load_robot("pendulum2").with_symbolic_inertia())
    message = str(info.value)
    assert "\n" not in message
    assert "link 1 'upper', mass is symbolic (m1)" in message
