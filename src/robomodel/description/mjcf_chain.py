"""The chain of a compiled MuJoCo model (``mujoco.MjModel``) as a robot description.

How MuJoCo's terms become robomodel's (docs/robot-file.md, "MJCF in"):

- A body holding hinge or slide joint ``i`` of the chain gives link ``i``; its frame ``O_i`` is
  the body's frame. ``A_{i-1,i}`` is the body's placement in its parent (``pos``, then the
  rotation as ``Rz Ry Rx``, angles within 1e-12 rad of a quarter turn written exactly), then
  the joint: ``T(p) R_axis(q − ref) T(−p)`` for a hinge at ``pos = p``, ``T_axis(q − ref)``
  for a slide. ``q = ref`` is the pose the file draws, as in MuJoCo. A body with several
  joints gives one link per joint, the first ones massless (named ``BODY@JOINT``).
- Bodies without joints are welded to the moving body above them: masses added, inertias
  moved by the parallel-axis theorem; they stay as named frames (the tip, when welded, is
  the tool frame). Branches off the chain (a gripper's fingers) are locked at q = 0 and
  carried rigidly, with a warning naming their joints. Bodies on a free joint (loose
  objects of a scene) are not part of any chain.
- ``armature`` → the joint's rotor inertia (added to M's diagonal, as MuJoCo does),
  ``damping`` → viscous friction, ``frictionloss`` → Coulomb friction (MuJoCo enforces it as
  a constraint, robomodel as ``coulomb·sign(q̇)``), ``range`` → position limits, actuator
  ``forcerange``·``gear`` (or a motor's ``ctrlrange``·``gear``) and ``actuatorfrcrange`` →
  force limits, ``<option gravity>`` → gravity (in the base body's axes).
- Refused, one line each: ball and free joints on the chain, equality constraints and
  tendons that involve the chain's joints or bodies (they couple or close the chain), a
  carried body whose inertia would come from a missing mesh.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import replace

import numpy as np
import sympy as sp

from robomodel.description.expressions import exact
from robomodel.description.link_tree import Edge, LinkTree
from robomodel.description.robot import (
    DescriptionError,
    Elementary,
    Frame,
    Joint,
    Limits,
    Link,
    Robot,
    axis_factors,
    transform_matrix,
)
from robomodel.description.spatial import combined_inertia, elementary
from robomodel.description.validation import (
    Mistakes,
    RobotFileError,
    RobotFileWarning,
    validate_values,
)

__all__ = ["chain_from_model", "MAX_BODIES", "pose_factors"]

MAX_BODIES = 10_000
"""The most bodies an MJCF file may hold."""

_QUARTER = 1e-12
"""rad: an angle this near a multiple of π/2 is that multiple (MuJoCo normalises quaternions:
'1 0 0 1' is a quarter turn to the last bit)."""
_NOISE = 1e-14
"""m: a computed offset below this is round-off of composed frames, written as 0."""

_FREE, _BALL, _SLIDE, _HINGE = 0, 1, 2, 3  # mjtJoint
_TRN_JOINT, _WRAP_JOINT = 0, 1  # mjtTrn, mjtWrap
_EQ_CONNECT, _EQ_WELD, _EQ_JOINT, _EQ_TENDON = 0, 1, 2, 3  # mjtEq


def pose_factors(matrix: np.ndarray) -> list[Elementary]:
    """A 4x4 rigid transform as ``Tx Ty Tz Rz(yaw) Ry(pitch) Rx(roll)``, zeros left out.

    Near ``pitch = ±π/2`` those angles lose digits; the rotation is then written
    ``Rx Ry Rz``, whichever of the two rebuilds the matrix closer.

    Examples
    --------
    >>> m = np.eye(4); m[:3, :3] = [[0, -1, 0], [1, 0, 0], [0, 0, 1]]; m[2, 3] = 0.1
    >>> [str(f) for f in pose_factors(m)]
    ['Tz(0.1)', 'Rz(pi/2)']
    """
    matrix = np.asarray(matrix, dtype=float)
    out = [Elementary("T", a, _length(v)) for a, v in zip("xyz", matrix[:3, 3], strict=True)]
    best = min((_euler(matrix[:3, :3], order) for order in ("zyx", "xyz")), key=lambda t: t[0])
    return [f for f in out + best[1] if f.value != 0]


def _euler(r: np.ndarray, order: str) -> tuple[float, list[Elementary]]:
    """``r`` as three turns about the axes of ``order`` (left to right), and how far the
    product of the written turns is from ``r``."""
    if order == "xyz":  # r = Rx(a) Ry(b) Rz(c): the transpose is Rz(-c) Ry(-b) Rx(-a)
        _, turns = _euler(r.T, "zyx")
        factors = [Elementary("R", f.axis, -f.value) for f in reversed(turns)]
    else:  # r = Rz(yaw) Ry(pitch) Rx(roll)
        pitch = math.atan2(-r[2, 0], math.hypot(r[0, 0], r[1, 0]))
        if math.hypot(r[0, 0], r[1, 0]) > 1e-12:
            roll, yaw = math.atan2(r[2, 1], r[2, 2]), math.atan2(r[1, 0], r[0, 0])
        else:  # gimbal lock: the roll folds into the yaw
            roll, yaw = 0.0, math.atan2(-r[0, 1], r[1, 1])
        factors = [
            Elementary("R", a, _angle(v)) for a, v in zip("zyx", (yaw, pitch, roll), strict=True)
        ]
    rebuilt = np.eye(3)
    for f in factors:
        rebuilt = rebuilt @ elementary("R", f.axis, float(f.value))[:3, :3]
    return float(np.abs(rebuilt - r).max()), factors


def _length(value: float) -> sp.Expr:
    return sp.Integer(0) if abs(value) < _NOISE else _tidy(value)


def _tidy(value: float) -> sp.Expr:
    """A computed number as the shortest decimal within 4 units in its last place: MuJoCo's
    frames compose to 0.29999999999999993 where the file wrote 0.3."""
    value = float(value) + 0.0
    for digits in range(1, 17):
        candidate = float(f"{value:.{digits}g}")
        if abs(candidate - value) <= 4 * math.ulp(value):
            return exact(candidate)
    return exact(value)  # pragma: no cover - 17 digits always round-trip


def _angle(value: float) -> sp.Expr:
    turns = round(value / (math.pi / 2))
    if abs(value - turns * math.pi / 2) < _QUARTER:
        return sp.pi * sp.Rational(turns, 2)
    return exact(float(value))


def _quat_matrix(quat: np.ndarray) -> np.ndarray:
    w, x, y, z = np.asarray(quat, dtype=float) / np.linalg.norm(quat)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def _placement(pos: np.ndarray, quat: np.ndarray) -> np.ndarray:
    out = np.eye(4)
    out[:3, :3], out[:3, 3] = _quat_matrix(quat), pos
    return out


class _Names:
    """Bodies' and joints' names, made up where the file gives none."""

    def __init__(self, model):
        import mujoco

        def name(kind, i):
            return mujoco.mj_id2name(model, kind, i) or ""

        self.body = [name(mujoco.mjtObj.mjOBJ_BODY, b) or f"body{b}" for b in range(model.nbody)]
        self.body[0] = self.body[0] or "world"
        self.joint = [
            name(mujoco.mjtObj.mjOBJ_JOINT, j)
            or f"{self.body[model.jnt_bodyid[j]]}:joint{j - model.body_jntadr[model.jnt_bodyid[j]]}"
            for j in range(model.njnt)
        ]


def chain_from_model(
    model,
    *,
    base: str | None,
    tip: str | None,
    name: str,
    source: str,
    unknown: dict[str, str] | None = None,
) -> Robot:
    """The chain ``base`` → ``tip`` of a compiled model.

    Parameters
    ----------
    model
        A ``mujoco.MjModel``.
    base, tip
        Body names; default the world body and the end of the only chain.
    name, source
        The robot's name, and the file's name for messages.
    unknown
        Bodies whose inertia is unknown (a missing mesh), with why: refused if carried.

    Raises
    ------
    RobotFileError
        One line per mistake: a chain that cannot be chosen or modelled.
    """
    return _Builder(model, source, unknown or {}, base).robot(base, tip, name)


class _Builder:
    def __init__(self, model, source: str, unknown: dict[str, str], base: str | None = None):
        import mujoco

        self.mujoco, self.model, self.source, self.unknown = mujoco, model, source, unknown
        self.names = _Names(model)
        # A floating robot is modelled from its base: the free joint above it is no loose
        # object then (the chain starts below it; gravity is taken in the pose qpos0 draws).
        above_base = set()
        b = self.names.body.index(base) if base in self.names.body else -1
        while b > 0:
            above_base.add(b)
            b = int(model.body_parentid[b])
        self.loose: dict[str, str] = {}  # body on a free joint (and below it) → the joint
        self.edges: dict[str, tuple[int, int | None]] = {}  # edge → (body, joint or None)
        links, edges = [], []
        for b in range(model.nbody):
            body, parent = self.names.body[b], int(model.body_parentid[b])
            joints = range(model.body_jntadr[b], model.body_jntadr[b] + model.body_jntnum[b])
            if b and self.names.body[parent] in self.loose:
                self.loose[body] = self.loose[self.names.body[parent]]
                continue
            if any(model.jnt_type[j] == _FREE for j in joints) and b not in above_base:
                self.loose[body] = self.names.joint[joints[0]]
                continue
            links.append(body)
            if not b:
                continue
            above = self.names.body[parent]
            if not len(joints):
                edges.append(Edge(f"{body} (welded)", above, body, False))
                self.edges[edges[-1].name] = (b, None)
            for k, j in enumerate(joints):
                below = body if k == len(joints) - 1 else f"{body}@{self.names.joint[j]}"
                if below != body:
                    links.append(below)
                edges.append(Edge(self.names.joint[j], above, below, True))
                self.edges[edges[-1].name] = (b, j)
                above = below
        self.tree = LinkTree(links, edges, source, noun="body", form="MJCF")
        self.world = self._zero_pose()

    def _zero_pose(self) -> np.ndarray:
        """Every body's world placement with the hinges and slides at q = 0, (nbody, 4, 4)."""
        m, mujoco = self.model, self.mujoco
        data = mujoco.MjData(m)
        data.qpos[:] = m.qpos0
        for j in range(m.njnt):
            if m.jnt_type[j] in (_HINGE, _SLIDE):
                data.qpos[m.jnt_qposadr[j]] = 0.0
        mujoco.mj_kinematics(m, data)
        out = np.tile(np.eye(4), (m.nbody, 1, 1))
        out[:, :3, :3] = data.xmat.reshape(-1, 3, 3)
        out[:, :3, 3] = data.xpos
        return out

    def _default_tip(self, base: str) -> str:
        """The tree's tip; where no joint moves below the base but an arm hangs on a free
        joint, say so (the arm of a mobile robot, a floating base)."""
        moving = any(e.moving for e in self.tree.parent_edge.values())
        if not moving and self.loose and base == self.tree.root:
            body, joint = next(iter(self.loose.items()))
            raise RobotFileError(
                f"{self.source}: the robot hangs on the free joint '{joint}' (body '{body}'): "
                f"robomodel models a chain on a fixed base; give the body as the base "
                f"(--base {body}) to model the chain from it",
                argument="base",
            )
        return self.tree.default_tip(base)

    def _chosen(self, name: str | None, argument: str) -> str | None:
        if name in self.loose:
            raise RobotFileError(
                f"{self.source}: body '{name}' hangs on the free joint '{self.loose[name]}': "
                "robomodel models a chain on a fixed base",
                argument=argument,
            )
        return name

    def robot(self, base: str | None, tip: str | None, name: str) -> Robot:
        tree = self.tree
        base = tree.checked(self._chosen(base, "base") or tree.root, "base")
        tip = tree.checked(self._chosen(tip, "tip"), "tip") if tip else self._default_tip(base)
        path = tree.path(base, tip)
        self._refuse(path)
        above = [e.name for e in tree.path(tree.root, base) if e.moving]
        if above:
            warnings.warn(
                f"{self.source}: the joints above the base '{base}' are held at 0 (gravity is "
                f"taken in the base's axes in that pose): {', '.join(above[:10])}",
                RobotFileWarning,
                stacklevel=4,
            )
        links, owner, frames, tool = self._links(base, path)
        carried = self._carried(base, path, owner, frames)
        mistakes = Mistakes()
        massive: dict[int, list[int]] = {i: [] for i in range(len(links) + 1)}
        for b, i in carried.items():
            if i and self.names.body[b] in self.unknown:
                with mistakes.check():
                    raise RobotFileError(
                        f"{self.source}: body '{self.names.body[b]}': "
                        f"{self.unknown[self.names.body[b]]}"
                    )
            if self.model.body_mass[b] > 0:
                massive[i].append(b)
        mistakes.raise_any()
        self._warn(carried, path)
        body_of = {i: b for b, i in owner.items() if self.model.body_jntnum[b] and i}
        links = [
            self._inertial(link, body_of[k], massive[k]) if k in body_of else link
            for k, link in enumerate(links, start=1)
        ]
        robot = Robot(
            name=name,
            links=tuple(links),
            gravity=self._gravity(base),
            tool=tuple(_translation(tool)),
            description=f"from {self.source}, chain {base} → {tip}",
            source=self.source,
            tool_transform=tuple(tool),
            frames=tuple(frames),
        )
        validate_values(robot)
        return robot

    def _refuse(self, path: list[Edge]) -> None:
        """Ball joints, and constraints or tendons that involve the chain, in one run."""
        m, mistakes = self.model, Mistakes()
        chain_joints = {self.edges[e.name][1] for e in path} - {None}
        chain_bodies = {self.edges[e.name][0] for e in path}
        for j in sorted(chain_joints):
            with mistakes.check():
                if m.jnt_type[j] == _BALL:
                    raise RobotFileError(
                        f"{self.source}: joint '{self.names.joint[j]}' is a ball joint: a "
                        "chain holds hinge and slide joints"
                    )
        for e in range(m.neq):
            kind, one, two = int(m.eq_type[e]), int(m.eq_obj1id[e]), int(m.eq_obj2id[e])
            objects = chain_joints if kind == _EQ_JOINT else chain_bodies
            if kind in (_EQ_JOINT, _EQ_CONNECT, _EQ_WELD) and {one, two} & objects:
                names = self.names.joint if kind == _EQ_JOINT else self.names.body
                ends = " and ".join(f"'{names[k]}'" for k in (one, two) if 0 <= k < len(names))
                what = (
                    f"couples the joints {ends}"
                    if kind == _EQ_JOINT
                    else f"closes a loop through {ends}"
                )
                with mistakes.check():
                    raise RobotFileError(
                        f"{self.source}: <equality> {e + 1} ({_EQ_NAMES[kind]}) {what} on the "
                        "chain: robomodel models an open chain without constraints"
                    )
        for t in range(m.ntendon):
            wraps = range(m.tendon_adr[t], m.tendon_adr[t] + m.tendon_num[t])
            held = [
                self.names.joint[m.wrap_objid[w]]
                for w in wraps
                if m.wrap_type[w] == _WRAP_JOINT and m.wrap_objid[w] in chain_joints
            ]
            if held:
                with mistakes.check():
                    raise RobotFileError(
                        f"{self.source}: <tendon> {t + 1} couples the chain's joints "
                        f"{', '.join(held)}: robomodel models independent joints"
                    )
        mistakes.raise_any()

    def _links(self, base: str, path: list[Edge]):
        """The moving links (massless yet), each body's link, the frames and the tool."""
        m = self.model
        owner: dict[int, int] = {self._body_id(base): 0}
        links: list[Link] = []
        frames: list[Frame] = []
        pending: list[Elementary] = []
        tool: list[Elementary] = []
        for e in path:
            b, j = self.edges[e.name]
            first = j is None or j == m.body_jntadr[b]
            place = pose_factors(_placement(m.body_pos[b], m.body_quat[b])) if first else []
            if j is None:
                pending = pending + place
                owner[b] = len(links)
                frames.append(Frame(e.child, len(links), tuple(pending)))
                tool = pending
                continue
            links.append(self._moving(len(links) + 1, e.child, j, pending + place))
            pending, tool = [], []
            if e.child == self.names.body[b]:
                owner[b] = len(links)
        return links, owner, frames, tool

    def _body_id(self, name: str) -> int:
        return self.names.body.index(name)

    def _moving(self, k: int, name: str, j: int, before: list[Elementary]) -> Link:
        m = self.model
        q = sp.Symbol(f"q{k}", real=True)
        kind = "revolute" if m.jnt_type[j] == _HINGE else "prismatic"
        axis = [exact(float(c) + 0.0) for c in m.jnt_axis[j]]
        ref = exact(float(m.qpos0[m.jnt_qposadr[j]]))
        try:
            motion = axis_factors("R" if kind == "revolute" else "T", axis, q - ref)
        except DescriptionError as exc:
            where = f"{self.source}: joint '{self.names.joint[j]}' axis"
            raise RobotFileError(f"{where}: {exc}") from None
        at = [Elementary("T", a, _length(v)) for a, v in zip("xyz", m.jnt_pos[j], strict=True)]
        at = [f for f in at if f.value != 0] if kind == "revolute" else []
        back = [Elementary("T", f.axis, -f.value) for f in reversed(at)]
        transform = [*before, *at, *motion, *back]
        position = next(i for i, f in enumerate(transform) if q in f.value.free_symbols)
        value = sp.expand(transform[position].value)
        sign = int(value.coeff(q))
        dof = m.jnt_dofadr[j]
        joint = Joint(
            name=str(q),
            kind=kind,
            axis=transform[position].axis,
            position=position,
            sign=sign,
            offset=sp.expand(value - sign * q),
            label=self.names.joint[j],
            viscous=exact(float(m.dof_damping[dof])),
            coulomb=exact(float(m.dof_frictionloss[dof])),
            armature=exact(float(m.dof_armature[dof])),
            direction=tuple(axis) if len(motion) > 1 else (),
        )
        zero = (sp.Integer(0),) * 3
        return Link(name, joint, tuple(transform), sp.Integer(0), zero, zero * 2, self._limits(j))

    def _limits(self, j: int) -> Limits:
        m = self.model
        out: dict[str, float] = {}
        if m.jnt_limited[j]:
            out.update(lower=float(m.jnt_range[j][0]), upper=float(m.jnt_range[j][1]))
        forces = [self._actuator_force(a) for a in range(m.nu) if self._drives(a, j)]
        bounds = [sum(forces)] if forces and None not in forces else []
        if getattr(m, "jnt_actfrclimited", None) is not None and m.jnt_actfrclimited[j]:
            bounds.append(float(np.max(np.abs(m.jnt_actfrcrange[j]))))
        if bounds and min(bounds) > 0:
            out["force"] = min(bounds)
        return Limits(**out)

    def _drives(self, a: int, j: int) -> bool:
        m = self.model
        return int(m.actuator_trntype[a]) == _TRN_JOINT and int(m.actuator_trnid[a][0]) == j

    def _actuator_force(self, a: int) -> float | None:
        """The most force actuator ``a`` puts on its joint (gear included), or None."""
        m = self.model
        gear = abs(float(m.actuator_gear[a][0]))
        if m.actuator_forcelimited[a]:
            return gear * float(np.max(np.abs(m.actuator_forcerange[a])))
        motor = (
            int(m.actuator_gaintype[a]) == 0
            and int(m.actuator_biastype[a]) == 0
            and int(m.actuator_dyntype[a]) == 0
        )
        if motor and m.actuator_ctrllimited[a]:
            gain = abs(float(m.actuator_gainprm[a][0]))
            return gear * gain * float(np.max(np.abs(m.actuator_ctrlrange[a])))
        return None

    def _carried(self, base: str, path: list[Edge], owner: dict[int, int], frames) -> dict:
        """Every body the chain carries → its link; branches locked (frames added)."""
        m = self.model
        carried = dict(owner)
        self.locked: list[str] = []
        on_path = {self.edges[e.name][0] for e in path} | {self._body_id(base)}
        children: dict[int, list[int]] = {}
        for b in range(1, m.nbody):
            children.setdefault(int(m.body_parentid[b]), []).append(b)
        stack = [(b, carried[p]) for p in on_path for b in children.get(p, []) if b not in on_path]
        while stack:
            b, i = stack.pop()
            if self.names.body[b] in self.loose:
                continue
            joints = range(m.body_jntadr[b], m.body_jntadr[b] + m.body_jntnum[b])
            if i == 0 and len(joints):  # another arm beside the chain: nothing to do with it
                continue
            self.locked += [j for j in joints]
            carried[b] = i
            anchor = self.world[self._body_at(i, owner, base)]
            rel = np.linalg.solve(anchor, self.world[b])
            frames.append(Frame(self.names.body[b], i, tuple(pose_factors(rel))))
            stack += [(c, i) for c in children.get(b, [])]
        return carried

    def _body_at(self, i: int, owner: dict[int, int], base: str) -> int:
        return next(b for b, k in owner.items() if k == i and self._ends_link(b, i, base))

    def _ends_link(self, b: int, i: int, base: str) -> bool:
        """Whether body ``b`` is the frame ``O_i`` itself (not a body welded to it)."""
        if i == 0:
            return b == self._body_id(base)
        return self.model.body_jntnum[b] > 0

    def _inertial(self, link: Link, body: int, massive: list[int]) -> Link:
        """The link with the mass of the bodies it carries."""
        m = self.model
        if massive == [body] and np.allclose(m.body_iquat[body], (1, 0, 0, 0), rtol=0, atol=0):
            return _with_body(  # as the file writes it: mass, centre, principal moments
                link,
                exact(float(m.body_mass[body])),
                tuple(_length(c) for c in m.body_ipos[body]),
                (*(exact(float(v)) for v in m.body_inertia[body]), *(sp.Integer(0),) * 3),
                (),
            )
        anchor = self.world[body]
        parts = []
        for b in massive:
            rel = np.linalg.solve(anchor, self.world[b])
            rot = rel[:3, :3] @ _quat_matrix(m.body_iquat[b])
            centre = rel[:3, :3] @ m.body_ipos[b] + rel[:3, 3]
            parts.append((float(m.body_mass[b]), centre, rot @ np.diag(m.body_inertia[b]) @ rot.T))
        if not parts:
            return link
        mass, com, inertia = combined_inertia(parts)
        six = (
            inertia[0, 0],
            inertia[1, 1],
            inertia[2, 2],
            inertia[0, 1],
            inertia[0, 2],
            inertia[1, 2],
        )
        return _with_body(
            link,
            _tidy(mass),
            tuple(_length(c) for c in com),
            tuple(_tidy(v) for v in six),
            (),
        )

    def _gravity(self, base: str) -> tuple[sp.Expr, sp.Expr, sp.Expr]:
        g = self.world[self._body_id(base)][:3, :3].T @ self.model.opt.gravity
        return tuple(exact(float(v) + 0.0) if abs(v) > 1e-12 else sp.Integer(0) for v in g)

    def _warn(self, carried: dict[int, int], path: list[Edge]) -> None:
        m = self.model
        if self.locked:
            names = [self.names.joint[j] for j in self.locked]
            outside = [
                f"{self.names.joint[j]} [{m.jnt_range[j][0]:.4g}, {m.jnt_range[j][1]:.4g}]"
                for j in self.locked
                if m.jnt_limited[j] and not m.jnt_range[j][0] <= 0.0 <= m.jnt_range[j][1]
            ]
            beyond = f"; 0 is outside the range of {', '.join(outside[:5])}" if outside else ""
            warnings.warn(
                f"{self.source}: joints off the chain are locked at 0 and their bodies carried "
                f"rigidly: {', '.join(names[:10])}{beyond}",
                RobotFileWarning,
                stacklevel=5,
            )
        lifted = [self.names.body[b] for b, i in carried.items() if i and m.body_gravcomp[b]]
        if lifted:
            warnings.warn(
                f"{self.source}: gravcomp on {', '.join(lifted[:10])}: MuJoCo lifts these "
                "bodies by a passive force; robomodel's g(q) is gravity's full load, so Q "
                "includes what gravcomp supplies",
                RobotFileWarning,
                stacklevel=5,
            )
        springs = [
            self.names.joint[j]
            for _, j in (self.edges[e.name] for e in path)
            if j is not None and m.jnt_stiffness[j]
        ]
        if springs:
            warnings.warn(
                f"{self.source}: joint stiffness (springs) is not modelled: "
                f"{', '.join(springs[:10])}",
                RobotFileWarning,
                stacklevel=5,
            )


_EQ_NAMES = {_EQ_CONNECT: "connect", _EQ_WELD: "weld", _EQ_JOINT: "joint", _EQ_TENDON: "tendon"}


def _with_body(link: Link, mass, com, inertia, inertia_frame) -> Link:
    return replace(link, mass=mass, com=com, inertia=inertia, inertia_frame=inertia_frame)


def _translation(factors: list[Elementary]) -> tuple[sp.Expr, sp.Expr, sp.Expr]:
    return tuple(transform_matrix(tuple(factors))[:3, 3])
