"""URDF out: the exported file loads in Pinocchio, MuJoCo and robomodel's own reader with the
dynamics of the robot it came from, and what URDF cannot hold is refused or warned about."""

from __future__ import annotations

import os
import tomllib
import warnings
import xml.etree.ElementTree as ET
from collections import Counter
from dataclasses import replace

import numpy as np
import pytest
import sympy as sp
from repo_paths import EXAMPLES

from robomodel.description import spatial
from robomodel.description.robot import Frame, Robot
from robomodel.description.robot_file import (
    RobotFileError,
    RobotFileWarning,
    catalog_names,
    load_robot,
    parse_robot,
)
from robomodel.description.spatial import elementary
from robomodel.description.urdf import parse_urdf
from robomodel.description.urdf_export import urdf_names, urdf_text, write_urdf
from robomodel.numeric.newton_euler_numeric import Chain

pin = pytest.importorskip("pinocchio")
from urdf_arms import pinocchio_state  # noqa: E402  (imports pinocchio)

try:
    import mujoco
except ImportError:  # a test dependency: under CI its absence fails, see test_mujoco_*
    mujoco = None

TOL = 1e-12  # relative to the largest entry: float64 rounding of the same sums, in any order
MUJOCO_TOL = 1e-10  # MuJoCo diagonalises each inertia and bounds point masses' moments

# A chain with what the plain DH arms lack: a joint about a general axis (Ru), a rotated
# inertia with products, a joint offset, a DH row whose O_i is off the joint's axis, a
# prismatic joint with a negative sign between rotations, a massless link, limits of every
# kind (two-sided, one-sided, none), friction, named frames on the base and on a link (one at
# pitch of +-pi/2 each, URDF's gimbal lock) and a rotated tool.
SKEWED = """
name = "skewed"

[parameters]
l1 = 0.1

[[links]]
name = "turret"
joint = "q1"
transform = "Tz(l1) Ru(q1)"
axis = [0, 0.6, 0.8]
mass = 2.0
com = [0.01, 0.02, 0.05]
inertia = [0.02, 0.03, 0.025, 0.001, -0.002, 0.0015]
inertia_frame = "Rz(0.3) Ry(-0.2) Rx(0.1)"
limits = {lower = -2.0, upper = 2.5, velocity = 3.0, force = 40.0}
friction = {viscous = 0.3, coulomb = 0.7}

[[links]]
name = "arm"
joint = "q2"
dh = {theta = "q2 + pi/6", d = 0.05, a = 0.3, alpha = "pi/2"}
mass = 1.5
com = [-0.15, 0.0, 0.01]
inertia = [0.002, 0.012, 0.012, 0.0, 0.0, 0.0]
limits = {upper = 1.0}

[[links]]
name = "slide"
joint = "q3"
transform = "Ry(0.4) Tx(0.05 - q3) Rz(0.2) Tz(0.02)"
mass = 0.8
com = [0.0, 0.01, 0.02]
inertia = [0.001, 0.001, 0.0005, 0.0, 0.0, 0.0]
limits = {lower = -0.1, upper = 0.2, force = 100.0}

[[links]]
name = "spacer"
joint = "q4"
transform = "Rz(q4) Tx(0.02)"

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

ROBOTS = [
    "mp5",
    *(["pendulum2"] if "pendulum2" in catalog_names() else []),
    "puma560.toml",  # in examples/
    "stanford.toml",
    "skewed",
]


@pytest.fixture(params=ROBOTS)
def robot(request, tmp_path) -> Robot:
    if request.param == "skewed":
        path = tmp_path / "skewed.toml"
        path.write_text(SKEWED, encoding="utf-8")
        return load_robot(path)
    if request.param.endswith(".toml"):
        return load_robot(EXAMPLES / request.param)
    return load_robot(request.param)


def _export(robot: Robot) -> str:
    """The URDF text; the warnings of what URDF cannot say (unlimited prismatic joints) are
    the subject of their own tests."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RobotFileWarning)
        return urdf_text(robot)


def _rigid(robot: Robot) -> Chain:
    """Robomodel's numeric Newton-Euler oracle of the rigid bodies alone: URDF readers keep
    friction out of M and h (Pinocchio's nonLinearEffects, MuJoCo's qfrc_bias)."""
    return Chain(spatial.bodies(robot), spatial.gravity(robot))


def _states(n: int, count: int = 4, seed: int = 7):
    rng = np.random.default_rng(seed)
    for _ in range(count):
        yield rng.uniform(-1.5, 1.5, n), rng.uniform(-2.0, 2.0, n), rng.uniform(-3.0, 3.0, n)


def _close(actual, expected, tol: float, what: str) -> None:
    actual, expected = np.asarray(actual), np.asarray(expected)
    scale = max(1.0, float(np.abs(expected).max()))
    err = float(np.abs(actual - expected).max()) / scale
    assert err <= tol, f"{what}: relative error {err:.3g} > {tol:g}"


def _product(factors) -> np.ndarray:
    out = np.eye(4)
    for f in factors:
        out = out @ elementary(f.kind, f.axis, float(f.value))
    return out


def _placements(robot: Robot, q) -> dict[str, np.ndarray]:
    """Robomodel's frames at ``q`` under their URDF names: every O_i, named frame and the
    tool, as 4x4 placements in O_0."""
    r, names = robot.resolved(), urdf_names(robot)
    frames = [np.eye(4), *_rigid(r).frames(q)]
    out = dict(zip(names.links, frames[1:], strict=True))
    for f in r.frames:
        out[names.frames[f.name]] = frames[f.parent] @ _product(f.transform)
    tool = np.array(r.tool_matrix().evalf(), dtype=float)
    out[names.tip] = frames[-1] @ tool
    return out


# ---- Pinocchio ---------------------------------------------------------------------------


def test_pinocchio_loads_it_with_the_same_dynamics_and_frames(robot):
    names = urdf_names(robot)
    chain = _rigid(robot)
    model = pin.buildModelFromXML(_export(robot))
    model.gravity.linear[:] = chain.gravity
    data = model.createData()
    assert model.nv == robot.dof
    _, _, _, order = pinocchio_state(model, list(names.joints), np.zeros(robot.dof))
    _close(model.damping[order], [float(j.viscous) for j in robot.joints], 0, "damping")
    _close(model.friction[order], [float(j.coulomb) for j in robot.joints], 0, "friction")
    for q, qd, qdd in _states(robot.dof):
        pq, pv, pa, order = pinocchio_state(model, list(names.joints), q, qd, qdd)
        at = np.ix_(order, order)
        m = pin.crba(model, data, pq)
        m = np.triu(m) + np.triu(m, 1).T  # crba fills the upper triangle
        _close(m[at], chain.mass_matrix(q), TOL, "M")
        _close(pin.nonLinearEffects(model, data, pq, pv)[order], chain.bias(q, qd), TOL, "h")
        tau = pin.rnea(model, data, pq, pv, pa)[order]
        _close(tau, chain.inverse_dynamics(q, qd, qdd), TOL, "rnea")
        pin.framesForwardKinematics(model, data, pq)
        for name, placement in _placements(robot, q).items():
            frame = model.getFrameId(name, pin.FrameType.BODY)
            assert frame < model.nframes, f"no frame {name}"
            _close(data.oMf[frame].homogeneous, placement, TOL, f"frame {name}")


# ---- MuJoCo ------------------------------------------------------------------------------


def _mujoco():
    if mujoco is None:
        message = "mujoco is not importable (pip install -e '.[test]')"
        if os.environ.get("CI") == "true":
            pytest.fail(message)
        pytest.skip(message)
    return mujoco


def _physical(robot: Robot) -> Robot:
    """PUMA 560 with its two published inertias that no real body has (link 1: one moment
    only; link 3: 0.086 > 0.066 + 0.0125) made real ones: MuJoCo refuses such moments (the
    next test)."""
    if robot.name != "puma560":
        return robot
    links = list(robot.links)
    r = sp.Rational
    links[0] = replace(
        links[0], mass=sp.Integer(1), inertia=(r(2, 10), r(35, 100), r(2, 10), 0, 0, 0)
    )
    ixx, _, izz, *products = links[2].inertia
    links[2] = replace(links[2], inertia=(ixx, r(78, 1000), izz, *products))
    return replace(robot, links=tuple(links))


def test_mujoco_refuses_an_inertia_no_real_body_has():
    mj = _mujoco()
    with pytest.raises(ValueError, match="(?i)inertia"):
        mj.MjModel.from_xml_string(_export(load_robot(EXAMPLES / "puma560.toml")))


def test_mujoco_loads_it_with_the_same_mass_matrix_and_bias(robot):
    mj = _mujoco()
    robot = _physical(robot)
    names = urdf_names(robot)
    chain = _rigid(robot)
    model = mj.MjModel.from_xml_string(_export(robot))
    model.opt.gravity[:] = chain.gravity
    data = mj.MjData(model)
    assert model.nv == robot.dof
    # MuJoCo fuses fixed links into their parents and orders joints its own way: by name
    qpos = [model.joint(j).qposadr[0] for j in names.joints]
    dofs = [model.joint(j).dofadr[0] for j in names.joints]
    _close(model.dof_damping[dofs], [float(j.viscous) for j in robot.joints], 0, "damping")
    _close(model.dof_frictionloss[dofs], [float(j.coulomb) for j in robot.joints], 0, "friction")
    for q, qd, _ in _states(robot.dof):
        data.qpos[qpos], data.qvel[dofs] = q, qd
        mj.mj_forward(model, data)
        full = np.zeros((model.nv, model.nv))
        mj.mj_fullM(model, data, full)
        _close(full[np.ix_(dofs, dofs)], chain.mass_matrix(q), MUJOCO_TOL, "M")
        _close(data.qfrc_bias[dofs], chain.bias(q, qd), MUJOCO_TOL, "bias")


def test_mujoco_bounds_only_what_it_would_refuse():
    """A point mass (zero moments) and a massless link would be refused by MuJoCo; the
    compiler extension raises them to 1e-14, and only where needed."""
    plain = ET.fromstring(_export(load_robot("mp5")))
    assert plain.find("mujoco") is None
    pendulum = """
    [[links]]
    joint = "q1"
    transform = "Rx(q1)"
    mass = 1.0
    com = [0.0, 0.0, -1.0]
    [[links]]
    joint = "q2"
    transform = "Tz(-1.0) Rx(q2)"
    """
    compiler = ET.fromstring(_export(parse_robot(tomllib.loads(pendulum)))).find("mujoco/compiler")
    assert compiler.attrib == {"boundinertia": "1e-14", "boundmass": "1e-14"}


# ---- robomodel's reader ------------------------------------------------------------------


def test_the_reader_gives_back_the_same_dynamics_and_frames(robot):
    names = urdf_names(robot)
    chain = _rigid(robot)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RobotFileWarning)  # the placeholders: read as none
        back = parse_urdf(_export(robot), tip=names.tip)
    assert [j.label for j in back.joints] == list(names.joints)
    assert [j.name for j in back.joints] == [f"q{i}" for i in range(1, robot.dof + 1)]
    ours = _rigid(back)
    for q, qd, qdd in _states(robot.dof):
        _close(ours.mass_matrix(q), chain.mass_matrix(q), TOL, "M")
        _close(ours.bias(q, qd), chain.bias(q, qd), TOL, "h")
        _close(ours.inverse_dynamics(q, qd, qdd), chain.inverse_dynamics(q, qd, qdd), TOL, "Q")
        # the reader's frames: its links (the moving URDF links) and its named frames (the
        # fixed ones, where the tool and each O_i off its joint's axis are)
        frames = [np.eye(4), *ours.frames(q)]
        theirs = {link.name: frames[i] for i, link in enumerate(back.links, start=1)}
        for f in back.frames:
            theirs[f.name] = frames[f.parent] @ _product(f.transform)
        for name, placement in _placements(robot, q).items():
            _close(theirs[name], placement, TOL, f"frame {name}")
        tool = np.array(back.tool_matrix().evalf(), dtype=float)
        _close(frames[-1] @ tool, _placements(robot, q)[names.tip], TOL, "tool")


def test_the_reader_gives_back_limits_friction_and_inertia_frame(tmp_path):
    path = tmp_path / "skewed.toml"
    path.write_text(SKEWED, encoding="utf-8")
    robot = load_robot(path)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RobotFileWarning)
        back = parse_urdf(_export(robot), tip="tool")
    limits = [link.limits for link in back.links]
    assert (limits[0].lower, limits[0].upper, limits[0].velocity, limits[0].force) == (
        -2.0, 2.5, 3.0, 40.0,
    )  # fmt: skip
    assert limits[1].upper == 1.0 and limits[1].lower == -1e300  # one-sided: the other far off
    assert (limits[2].lower, limits[2].upper, limits[2].force, limits[2].velocity) == (
        -0.1, 0.2, 100.0, None,
    )  # fmt: skip
    assert limits[3] == limits[4] == type(limits[3])()  # continuous, no placeholders left
    assert (float(back.joints[0].viscous), float(back.joints[0].coulomb)) == (0.3, 0.7)
    assert len(back.links[0].inertia_frame) == 3  # kept as rotations: the link is alone
    assert [link.name for link in back.links] == [
        "turret", "arm_axis", "slide", "spacer_axis", "wrist_axis",
    ]  # fmt: skip


# ---- what the file says ------------------------------------------------------------------


def test_joint_types_names_and_numbers(tmp_path):
    path = tmp_path / "skewed.toml"
    path.write_text(SKEWED, encoding="utf-8")
    robot = load_robot(path)
    root = ET.fromstring(_export(robot))
    joints = {j.get("name"): j for j in root.findall("joint")}
    assert [joints[n].get("type") for n in ("q1", "q2", "q3", "q4", "q5")] == [
        "revolute", "revolute", "prismatic", "continuous", "continuous",
    ]  # fmt: skip
    # q1 turns about its Ru axis in O_1 (E is the last two factors of the Ru spelling)
    axis = [float(v) for v in joints["q1"].find("axis").get("xyz").split()]
    assert np.allclose(axis, [0.0, 0.6, 0.8], rtol=0, atol=1e-16)
    # q3 enters with a minus sign: URDF's axis points the other way, along -x of Rz(0.2) Tz
    axis = [float(v) for v in joints["q3"].find("axis").get("xyz").split()]
    assert np.allclose(axis, [-np.cos(0.2), np.sin(0.2), 0.0], rtol=0, atol=1e-16)
    assert joints["q3"].find("limit").attrib == {
        "lower": "-0.1", "upper": "0.2", "effort": "100.0", "velocity": "0.0",
    }  # fmt: skip
    assert joints["q1"].find("dynamics").attrib == {"damping": "0.3", "friction": "0.7"}
    assert joints["q4"].find("limit") is None and joints["q4"].find("dynamics") is None
    links = [link.get("name") for link in root.findall("link")]
    assert sorted(links) == sorted(
        ["base", "turret", "arm_axis", "arm", "slide", "spacer_axis", "spacer", "wrist_axis"]
        + ["wrist"]
        + ["camera", "mount", "tool"]
    )
    # every number is the shortest repr of a float: it reads back to itself
    for el in root.iter():
        for key, value in el.attrib.items():
            if key in ("xyz", "rpy", "value") or key.startswith("i"):
                for word in value.split():
                    assert repr(float(word)) == word, (el.tag, key, value)


def test_names_are_made_unique():
    names = urdf_names(load_robot(EXAMPLES / "stanford.toml"))  # its link 1 is called "base"
    assert names.links[0] == "base" and names.base == "base_2"
    assert names.tool is None and names.tip == "flange"
    pendulum = load_robot("pendulum2")
    twice = replace(
        pendulum,
        links=(pendulum.links[0], replace(pendulum.links[1], name="upper")),
        frames=(Frame("tool", 2, ()), Frame("base", 0, ())),
    )
    names = urdf_names(twice)
    assert names.links == ("upper", "upper_2") and names.base == "base_2"
    assert names.frames == {"tool": "tool", "base": "base"} and names.tool == "tool_2"
    assert Counter(el.get("name") for el in ET.fromstring(_export(twice)).iter("link")) == {
        n: 1 for n in ("upper", "upper_2", "base_2", "tool", "base", "tool_2")
    }


def test_write_urdf_writes_the_text(tmp_path):
    robot = load_robot(EXAMPLES / "puma560.toml")
    out = write_urdf(robot, tmp_path / "puma.urdf")
    assert out.read_text(encoding="utf-8") == urdf_text(robot)
    assert [p.name for p in tmp_path.iterdir()] == ["puma.urdf"]  # no temporary left behind


# ---- refusals and warnings ---------------------------------------------------------------


def test_a_symbolic_parameter_is_refused_in_one_line():
    with pytest.raises(RobotFileError) as info:
        urdf_text(load_robot("mp5", symbolic=["a2"]))
    message = str(info.value)
    assert "\n" not in message
    # the library's argument first (the command line names its own option instead)
    assert (info.value.argument, info.value.item) == ("values", "a2")
    assert message.startswith("values a2: mp5.toml: parameter 'a2' is symbolic")


def test_a_symbolic_value_is_refused_in_one_line():
    robot = load_robot("pendulum2").with_symbolic_inertia()
    with pytest.raises(RobotFileError) as info:
        urdf_text(robot)
    message = str(info.value)
    assert "\n" not in message
    assert "link 1 'upper', mass is symbolic (m1)" in message


def test_what_urdf_cannot_hold_is_warned_about():
    robot = load_robot("mp5")
    links = list(robot.links)
    links[1] = replace(links[1], joint=replace(links[1].joint, armature=0.01, gear_ratio=50))
    links[3] = replace(links[3], joint=replace(links[3].joint, label="wrist_roll", gear_ratio=2))
    robot = replace(robot, links=tuple(links), gravity=(0, -9.81, 0))
    with pytest.warns(RobotFileWarning) as record:
        text = urdf_text(robot)
    messages = [str(w.message) for w in record]
    assert len(messages) == 3, messages
    assert "left out for joints q2, wrist_roll" in messages[0]
    assert "without lower/upper" in messages[1] and messages[1].endswith(": q3")
    assert "gravity (0, -9.81, 0) m/s² is not along -z" in messages[2]
    assert "(0.0, -9.81, 0.0) m/s^2" in text  # the file's comment still says it


def test_a_robot_urdf_can_hold_gives_no_warning():
    robot = load_robot(EXAMPLES / "kr5.toml")  # (PUMA 560 has rotors, Stanford an unlimited slide)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        urdf_text(robot)
