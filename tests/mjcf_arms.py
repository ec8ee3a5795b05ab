"""The MuJoCo Menagerie arms of ``tests/data/menagerie``, and MuJoCo's own model of each chain:
an oracle for the MJCF reader that uses nothing of robomodel.

The shipped XML files name mesh files that are not shipped (a user often has the XML alone), so
MuJoCo cannot load them as they are. :func:`stripped_xml` edits a copy with ``xml.etree``:
``<include>`` files are spliced in (paths relative to the including file), every ``<geom>`` with
a ``mesh`` and every ``<mesh>`` asset is removed, as are file textures (and the materials' and
layers' references to them). Every body that moves carries an explicit ``<inertial>`` in these
files, which MuJoCo then uses (``inertiafromgeom="auto"``), so removing the meshes changes no
mass or inertia of a moving body; :func:`bodies_without_inertial` lists the bodies that lack one
(all of them fixed to the world or without any geom, hence massless).

A chain from ``base`` (default: the world) to ``tip`` is the joints on the bodies from the one
to the other. Every other joint (a gripper's fingers, the joints past the tip) is **locked**:
its ``<joint>`` element is removed, which welds its body to the parent in the pose of
``qpos = ref`` (0 in every shipped file), with the equality constraints, tendons, keyframes,
sensors and actuators that name removed joints. For the mass matrix this means the locked
bodies' mass is carried rigidly by the chain link they hang from: MuJoCo's full ``M`` of the
unlocked tree, restricted to the chain's dofs at ``qpos = ref`` of the others, equals the
locked model's ``M``; and its ``qfrc_bias`` restricted so, with the others' velocity 0, equals the
locked model's bias (:func:`full_model_restricted` gives those restrictions; a test checks it).
Forward dynamics is the locked chain's (the unlocked tree's fingers would accelerate too).

The oracle disables actuation (a position actuator pushes at ``ctrl = 0``) and every constraint
(joint limits, contacts, equalities and ``frictionloss``, which MuJoCo treats as a constraint,
not as a force in ``qfrc_passive``): what it computes is the rigid chain with armature on M's
diagonal and joint damping in ``qfrc_passive``, the model robomodel's equations compare with when
Coulomb friction is set to 0.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

__all__ = [
    "ARMS",
    "MENAGERIE",
    "MjcfArm",
    "MujocoOracle",
    "arm_path",
    "bodies_without_inertial",
    "chain_of",
    "full_model_restricted",
    "relative_to_scale",
    "stripped_xml",
]

MENAGERIE = Path(__file__).resolve().parent / "data" / "menagerie"
"""The folder of the shipped Menagerie files (see its README.md for sources and licences)."""


@dataclass(frozen=True)
class MjcfArm:
    """One arm: its file below :data:`MENAGERIE`, the tip body, the number of chain joints."""

    file: str
    tip: str
    dof: int
    base: str | None = None


ARMS: dict[str, MjcfArm] = {
    "panda": MjcfArm("franka_emika_panda/panda.xml", "hand", 7),  # fingers locked
    "panda-link7": MjcfArm("franka_emika_panda/panda.xml", "link7", 7),  # hand past the tip
    "panda-nohand": MjcfArm("franka_emika_panda/panda_nohand.xml", "link7", 7),
    "panda-scene": MjcfArm("franka_emika_panda/scene.xml", "hand", 7),  # through <include>
    "fr3": MjcfArm("franka_fr3/fr3.xml", "fr3_link7", 7),
    "ur5e": MjcfArm("universal_robots_ur5e/ur5e.xml", "wrist_3_link", 6),
    "xarm7": MjcfArm("ufactory_xarm7/xarm7.xml", "xarm_gripper_base_link", 7),  # 6 locked
    "lite6": MjcfArm("ufactory_lite6/lite6.xml", "link6", 6),
    "gen3": MjcfArm("kinova_gen3/gen3.xml", "bracelet_link", 7),
    "iiwa14": MjcfArm("kuka_iiwa_14/iiwa14.xml", "link7", 7),
}

_MOVING = ("joint", "freejoint")
_REFERRING = ("tendon", "equality", "keyframe", "sensor")


def arm_path(arm: str) -> Path:
    """The shipped XML file of one of :data:`ARMS`."""
    return MENAGERIE / ARMS[arm].file


def relative_to_scale(a, b) -> float:
    """``max |a − b| / max |b|``: the largest error relative to the largest entry of ``b``."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-300))


def _expanded(path: Path) -> ET.Element:
    """The ``<mujoco>`` root of ``path`` with every ``<include file>`` spliced in."""
    root = ET.parse(path).getroot()
    _splice(root, path.parent)
    return root


def _splice(element: ET.Element, folder: Path) -> None:
    for index, child in reversed(list(enumerate(element))):
        if child.tag == "include":
            included = _expanded(folder / child.get("file", ""))
            element.remove(child)
            for k, grandchild in enumerate(list(included)):
                element.insert(index + k, grandchild)
        else:
            _splice(child, folder)


def _parents(root: ET.Element) -> dict[ET.Element, ET.Element]:
    return {child: parent for parent in root.iter() for child in parent}


def _body(root: ET.Element, name: str) -> ET.Element:
    for body in root.iter("body"):
        if body.get("name") == name:
            return body
    raise KeyError(f"no body {name!r}")


def chain_of(root: ET.Element, tip: str, base: str | None = None) -> list[tuple[str, str]]:
    """``[(joint name, body name), ...]`` from ``base`` (default the world) to ``tip``."""
    parents = _parents(root)
    path, body = [], _body(root, tip)
    while body.tag == "body" and body.get("name") != base:
        path.append(body)
        body = parents[body]
    if base is not None and body.get("name") != base:
        raise KeyError(f"body {base!r} is not above {tip!r}")
    out = []
    for body in reversed(path):
        for joint in body:
            if joint.tag in _MOVING:
                out.append((joint.get("name", ""), body.get("name", "")))
    return out


def _strip_meshes(root: ET.Element) -> None:
    parents = _parents(root)
    # a texture's name is its file's stem where it has none (as MuJoCo names it)
    files = {
        t.get("name") or Path(t.get("file")).stem for t in root.iter("texture") if t.get("file")
    }
    for element in list(root.iter()):
        drop = (
            (element.tag == "geom" and element.get("mesh"))
            or element.tag == "mesh"
            or (element.tag == "texture" and element.get("file"))
            or (element.tag == "layer" and element.get("texture") in files)
        )
        if drop and element in parents:
            parents[element].remove(element)
        elif element.tag == "material" and element.get("texture") in files:
            del element.attrib["texture"]


def _lock(root: ET.Element, keep: set[str]) -> None:
    """Remove every joint not in ``keep`` and whatever names joints or tendons."""
    world = root.find("worldbody")
    for body in world.iter("body"):
        for joint in [j for j in body if j.tag in _MOVING and j.get("name") not in keep]:
            body.remove(joint)
    for tag in _REFERRING:
        for section in root.findall(tag):
            root.remove(section)
    for section in root.findall("actuator"):
        for actuator in list(section):
            if actuator.get("joint") not in keep:
                section.remove(actuator)


def stripped_xml(path: Path, *, keep: set[str] | None = None) -> str:
    """The MJCF text of ``path`` without meshes, includes spliced in; joints not in ``keep``
    locked (``None``: none locked)."""
    root = _expanded(Path(path))
    _strip_meshes(root)
    if keep is not None:
        _lock(root, keep)
    return ET.tostring(root, encoding="unicode")


def bodies_without_inertial(path: Path) -> list[tuple[str, bool, bool]]:
    """``(body, has a mesh geom, moves)`` for each body of ``path`` without ``<inertial>``;
    a body moves when it or a body above it has a joint."""
    root = _expanded(Path(path))
    parents = _parents(root)
    out = []
    for body in root.find("worldbody").iter("body"):
        if body.find("inertial") is not None:
            continue
        mesh = any(g.get("mesh") for g in body.findall("geom"))
        moves, above = False, body
        while above.tag == "body":
            moves = moves or any(c.tag in _MOVING for c in above)
            above = parents[above]
        out.append((body.get("name", ""), mesh, moves))
    return out


class MujocoOracle:
    """MuJoCo's model of one chain of an MJCF file; each method at one state of the chain.

    Parameters
    ----------
    path
        The MJCF file (its meshes need not exist).
    tip, base
        The chain's end body and the body it starts from (``None``: the world).

    Attributes
    ----------
    joints, bodies : tuple of str
        The chain's joint names base to tip, and the body that holds each (its frame is the
        link frame ``O_i``).
    model, data
        The compiled locked model (``model.nv`` is the chain's n).
    armature, damping, frictionloss : numpy.ndarray, shape (n,)
        ``dof_armature`` (kg·m² | kg), ``dof_damping`` (N·m·s/rad | N·s/m),
        ``dof_frictionloss`` (N·m | N).
    ranges : numpy.ndarray, shape (n, 2)
        ``jnt_range`` (rad | m), NaN where the joint is not limited.
    gravity : numpy.ndarray, shape (3,)
        ``opt.gravity`` in the world, m/s².
    """

    def __init__(self, path: Path, tip: str, base: str | None = None):
        self.path, self.tip, self.base = Path(path), tip, base
        root = _expanded(self.path)
        pairs = chain_of(root, tip, base)
        self.joints = tuple(j for j, _ in pairs)
        self.bodies = tuple(b for _, b in pairs)
        self.model = mujoco.MjModel.from_xml_string(stripped_xml(self.path, keep=set(self.joints)))
        self.model.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONSTRAINT) | int(
            mujoco.mjtDisableBit.mjDSBL_ACTUATION
        )
        self.data = mujoco.MjData(self.model)
        m = self.model
        ids = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, j) for j in self.joints]
        self._qpos = np.array([m.jnt_qposadr[i] for i in ids])
        self._dof = np.array([m.jnt_dofadr[i] for i in ids])
        if m.nv != len(self.joints) or m.nq != len(self.joints):
            raise ValueError(f"{path}: the chain to {tip} has a joint that is not 1-dof")
        self.armature = m.dof_armature[self._dof].copy()
        self.damping = m.dof_damping[self._dof].copy()
        self.frictionloss = m.dof_frictionloss[self._dof].copy()
        limited = m.jnt_limited[ids].astype(bool)
        self.ranges = np.where(limited[:, None], m.jnt_range[ids], np.nan)
        self.gravity = m.opt.gravity.copy()

    @property
    def n(self) -> int:
        return len(self.joints)

    def _set(self, q, qd=None, qdd=None, tau=None) -> None:
        d, n = self.data, self.n
        mujoco.mj_resetData(self.model, d)
        d.qpos[self._qpos] = np.asarray(q, float)
        d.qvel[self._dof] = np.zeros(n) if qd is None else np.asarray(qd, float)
        d.qacc[self._dof] = np.zeros(n) if qdd is None else np.asarray(qdd, float)
        d.qfrc_applied[self._dof] = np.zeros(n) if tau is None else np.asarray(tau, float)

    def mass_matrix(self, q) -> np.ndarray:
        """``mj_fullM`` (n, n), armature on the diagonal."""
        self._set(q)
        mujoco.mj_forward(self.model, self.data)
        full = np.zeros((self.model.nv, self.model.nv))
        mujoco.mj_fullM(self.model, self.data, full)
        return full[np.ix_(self._dof, self._dof)]

    def bias(self, q, qd) -> np.ndarray:
        """``qfrc_bias`` = C q̇ + g (n,), N·m | N; no damping (that is in :meth:`passive`)."""
        self._set(q, qd)
        mujoco.mj_forward(self.model, self.data)
        return self.data.qfrc_bias[self._dof].copy()

    def gravity_forces(self, q) -> np.ndarray:
        """``qfrc_bias`` at q̇ = 0: g(q) (n,)."""
        return self.bias(q, np.zeros(self.n))

    def passive(self, q, qd) -> np.ndarray:
        """``qfrc_passive`` (n,): −damping q̇ where the chain's joints have no spring."""
        self._set(q, qd)
        mujoco.mj_forward(self.model, self.data)
        return self.data.qfrc_passive[self._dof].copy()

    def inverse(self, q, qd, qdd) -> np.ndarray:
        """``mj_inverse``'s ``qfrc_inverse`` = M q̈ + C q̇ + g − qfrc_passive (n,)."""
        self._set(q, qd, qdd)
        mujoco.mj_inverse(self.model, self.data)
        return self.data.qfrc_inverse[self._dof].copy()

    def forward(self, q, qd, tau) -> np.ndarray:
        """``qacc`` of ``mj_forward`` with ``qfrc_applied = tau`` (n,), rad/s² | m/s²."""
        self._set(q, qd, tau=tau)
        mujoco.mj_forward(self.model, self.data)
        return self.data.qacc[self._dof].copy()

    def pose(self, body: str, q) -> np.ndarray:
        """The 4x4 pose of ``body`` (``xpos``, ``xmat``) in the base body's frame (m)."""
        self._set(q)
        mujoco.mj_kinematics(self.model, self.data)
        return self._base_inverse() @ self._world_pose(body)

    def frames(self, q) -> list[np.ndarray]:
        """``[A_01, ..., A_0n]``: each chain body's pose in the base frame."""
        self._set(q)
        mujoco.mj_kinematics(self.model, self.data)
        inverse = self._base_inverse()
        return [inverse @ self._world_pose(b) for b in self.bodies]

    def _world_pose(self, body: str) -> np.ndarray:
        i = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_BODY, body)
        out = np.eye(4)
        out[:3, :3] = self.data.xmat[i].reshape(3, 3)
        out[:3, 3] = self.data.xpos[i]
        return out

    def _base_inverse(self) -> np.ndarray:
        if self.base is None:
            return np.eye(4)
        return np.linalg.inv(self._world_pose(self.base))


def full_model_restricted(oracle: MujocoOracle, q, qd) -> tuple[np.ndarray, np.ndarray]:
    """MuJoCo's ``M`` and ``qfrc_bias`` of the **unlocked** tree (meshes stripped), restricted
    to the chain's dofs, the other joints at ``qpos0`` with velocity 0: what the locked
    oracle's :meth:`~MujocoOracle.mass_matrix` and :meth:`~MujocoOracle.bias` must equal."""
    model = mujoco.MjModel.from_xml_string(stripped_xml(oracle.path))
    model.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONSTRAINT) | int(
        mujoco.mjtDisableBit.mjDSBL_ACTUATION
    )
    data = mujoco.MjData(model)
    ids = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, j) for j in oracle.joints]
    qadr, dadr = model.jnt_qposadr[ids], model.jnt_dofadr[ids]
    data.qpos[:] = model.qpos0
    data.qpos[qadr], data.qvel[dadr] = q, qd
    mujoco.mj_forward(model, data)
    full = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, full)
    return full[np.ix_(dadr, dadr)], data.qfrc_bias[dadr].copy()
