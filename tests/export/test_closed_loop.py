"""The exported C in a control loop: its computed-torque law (``NAME_computed_torque``, on the
exported inverse dynamics) drives robomodel's simulator through the force callback along a
planned motion.

With the controller's model equal to the simulated robot, the tracking error obeys
e'' + 2ω e' + ω² e = 0 exactly, so from an initial offset e0 at rest it is
e0 (1 + ω t) e^{-ω t}: the test checks the simulated error against that closed form, which
holds only if the C model and the simulator's model agree along the whole motion.
"""

from __future__ import annotations

import ctypes

import numpy as np
from c_library import CLibrary, write_files
from export_cases import compiled, exported

from robomodel.export.c_code import c_files
from robomodel.studies.planning import quintic
from robomodel.studies.simulation import simulate

OMEGA = 8.0  # rad/s: the closed loop's natural frequency


def test_the_c_computed_torque_law_tracks_a_planned_motion_in_the_simulator(tmp_path):
    key = "puma560"
    model = exported(key)
    lib = CLibrary(model, write_files(c_files(model), tmp_path)).lib
    law = lib.puma560_computed_torque
    vector = np.ctypeslib.ndpointer(dtype=np.float64, flags="C_CONTIGUOUS")
    law.argtypes = [vector] * 5 + [ctypes.c_double, vector]
    law.restype = None

    n = model.n
    q_start = np.zeros(n)
    q_goal = np.array([0.8, -0.5, 0.6, 1.0, -0.7, 0.4])
    plan = quintic(q_start, q_goal, 2.0)
    offset = np.full(n, 0.05)  # rad: the robot starts 0.05 rad off the plan, at rest

    def force(t, q, qd):
        q_ref, qd_ref, qdd_ref = plan.at(t)
        tau = np.empty(n)
        law(np.ascontiguousarray(q), np.ascontiguousarray(qd), q_ref, qd_ref, qdd_ref, OMEGA, tau)
        return tau

    times = np.linspace(0.0, 3.0, 61)
    traj = simulate(compiled(key), force, 3.0, q0=q_start - offset, t_eval=times, rtol=1e-11)
    assert traj.completed, traj.message

    error = plan.at(traj.t)[0] - traj.q
    theory = offset * ((1 + OMEGA * traj.t) * np.exp(-OMEGA * traj.t))[:, None]
    deviation = float(np.max(np.abs(error - theory)))
    # The tracking error reported: its worst value over the motion, and after 1 s.
    worst_after = float(np.max(np.abs(error[traj.t >= 1.0])))
    print(f"tracking error: max {np.max(np.abs(error)):.3g} rad, after 1 s {worst_after:.3g} "
          f"rad; off the closed form by {deviation:.2g} rad")  # fmt: skip
    assert deviation < 1e-7, deviation
    assert worst_after < 0.05 * 9 * np.exp(-8) + 1e-7  # e0 (1 + ω) e^-ω at t = 1 s
