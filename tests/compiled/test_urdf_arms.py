"""Every serial arm of example-robot-data, read from its URDF as published, against Pinocchio.

Pinocchio parses the same file with its own parser (urdfdom), so the reader (fixed joints
merged, inertial frames rotated, general axes, continuous joints, locked fingers) and the
whole pipeline down to the compiled kernels are checked by an independent implementation:
M, h, inverse and forward dynamics and every link frame, at random states.
"""

from __future__ import annotations

import warnings

import numpy as np
import pinocchio as pin
import pytest
from urdf_arms import ARMS, pinocchio_chain, pinocchio_state, urdf_path
from urdf_arms import relative_error as _rel

from robomodel.compiled.frames import frame_placements
from robomodel.compiled.model import compile_model
from robomodel.description.robot_file import load_robot

TOL = 1e-12  # relative to the largest entry (at least 1)


@pytest.mark.parametrize("arm", sorted(ARMS))
def test_urdf_arm_matches_pinocchio(arm):
    path, tip = urdf_path(arm), ARMS[arm][1]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # locked fingers, placeholder limits: said, not tested
        robot = load_robot(path, tip=tip)
    model = compile_model(robot, progress=False)  # its time: benchmarks/bench_urdf.py
    labels = [j.label for j in robot.joints]
    pmodel, data = pinocchio_chain(path, labels)
    assert pmodel.nv == robot.dof
    rng = np.random.default_rng(len(arm))
    for _ in range(4):
        q, qd, qdd = (rng.uniform(-2.0, 2.0, robot.dof) for _ in range(3))
        pq, pv, pa, order = pinocchio_state(pmodel, labels, q, qd, qdd)
        m = pin.crba(pmodel, data, pq)
        m = (np.triu(m) + np.triu(m, 1).T)[np.ix_(order, order)]
        # The joints' <dynamics damping friction> is in robomodel's h and τ and in none of
        # Pinocchio's algorithms: added here as Pinocchio's own parser read it.
        f = (pmodel.damping * pv + pmodel.friction * np.sign(pv))[order]
        h = pin.nonLinearEffects(pmodel, data, pq, pv)[order] + f
        tau = pin.rnea(pmodel, data, pq, pv, pa)[order] + f
        assert _rel(model.mass_matrix(q), m) < TOL
        assert _rel(model.bias(q, qd), h) < TOL
        assert _rel(model.inverse_dynamics(q, qd, qdd), tau) < TOL
        # forward dynamics as a solver is judged by its backward error, M·(a - a*) against
        # the force: its forward error grows with cond(M) (here up to ~2e3) for any method
        ours = model.forward_dynamics(q, qd, tau)
        assert np.max(np.abs(m @ (ours - qdd))) / max(1.0, np.max(np.abs(tau))) < TOL
        assert _rel(ours, pin.aba(pmodel, data, pq, pv, pin.rnea(pmodel, data, pq, pv, pa))[
            order
        ]) < 1e-9  # fmt: skip
        pin.framesForwardKinematics(pmodel, data, pq)
        frames = model.frames(q)
        for i, link in enumerate(robot.links):
            placement = data.oMf[pmodel.getFrameId(link.name, pin.FrameType.BODY)]
            assert _rel(frames[i], placement.homogeneous) < TOL, (arm, link.name)
        # the URDF's other links are named frames; the tip is the tool frame
        placements = frame_placements(model, q)
        expected = {f.name for f in robot.frames} | {"tool"}
        assert set(placements) == expected
        tip = ARMS[arm][1] or robot.links[-1].name
        for name, matrix in placements.items():
            body = tip if name == "tool" else name
            placement = data.oMf[pmodel.getFrameId(body, pin.FrameType.BODY)]
            assert _rel(matrix, placement.homogeneous) < TOL, (arm, name)
