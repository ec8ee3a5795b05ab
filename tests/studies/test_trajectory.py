"""The Trajectory of a simulation: its CSV columns, units and summary."""

from __future__ import annotations

import numpy as np

from robomodel.studies.simulation import simulate
from robomodel.studies.trajectory import Trajectory

PAPER_FORCES = [6000, 1000, 700, 900, 0.01]


def test_trajectory_csv_columns_and_summary(mp5_compiled):
    traj = simulate(mp5_compiled, PAPER_FORCES, 0.5, samples=6)
    assert isinstance(traj, Trajectory)
    lines = traj.csv().splitlines()
    header = "t,q1,q2,q3,q4,q5,qd1,qd2,qd3,qd4,qd5,qdd1,qdd2,qdd3,qdd4,qdd5,Q1,Q2,Q3,Q4,Q5,x,y,z"
    assert lines[0] == header
    assert len(lines) == 7
    row = np.array([float(v) for v in lines[-1].split(",")])
    assert row[0] == 0.5 and np.allclose(row[1:6], traj.q[-1], rtol=0, atol=0)
    assert np.allclose(row[21:24], mp5_compiled.tool(traj.q[-1]))
    s = traj.summary()
    assert s["status"] == "completed" and s["final"]["q"] == traj.q[-1].tolist()
    assert s["units"]["q3"] == "m" and s["units"]["Q1"] == "N*m"
    assert s["energy"]["residual_relative"] < 1e-8
