"""A reaching sweep's targets for the 3D view: each target once, with the force it needs.

:func:`target_loads` takes a sweep's results (``x, y, z`` targets, ``status``, ``peak_Q1..n``)
and returns each distinct target with one number to colour it by: where every drive has a
force limit, the **largest share of its limit** any drive needs there (``max_j peak |Q_j| /
limit_j``, dimensionless: 1 is a drive at its limit); otherwise the peak force of the drive
that needs the most over the whole sweep, in its unit. Over a sweep's other parameters (a
payload...) the largest is kept, as the report's ``workspace_force`` figure does. A target
no point reached has NaN.

Examples
--------
>>> import numpy as np
>>> from robomodel.description.robot_file import load_robot
>>> results = {"x": np.array([0.1, 0.1, 0.2]), "y": np.zeros(3), "z": np.zeros(3),
...            "status": np.array(["reached", "reached", "failed"]),
...            **{f"peak_Q{j}": np.array([1.0, 3.0, 9.0]) for j in range(1, 6)}}
>>> points, values, label = target_loads(load_robot("mp5"), results)
>>> points.shape, float(values[0]), bool(np.isnan(values[1]))
((2, 3), 3.0, True)
"""

from __future__ import annotations

import numpy as np

from robomodel.description.robot import Robot
from robomodel.studies.sweep.sizing import OK

__all__ = ["target_loads"]


def target_loads(robot: Robot, results: dict) -> tuple[np.ndarray, np.ndarray, str]:
    """``(points (M, 3) m, values (M,), label)``: each target and the load it needs.

    Parameters
    ----------
    robot
        The swept robot (its force limits and units).
    results
        The sweep's columns: ``x, y, z``, ``status``, ``peak_Q1..peak_Qn``.
    """
    n = robot.dof
    points = np.column_stack([results["x"], results["y"], results["z"]]).astype(float)
    ok = np.isin(results["status"], OK)
    peaks = np.column_stack([np.asarray(results[f"peak_Q{j + 1}"], float) for j in range(n)])
    peaks = np.where(ok[:, None], np.abs(peaks), np.nan)
    limits = [link.limits.force for link in robot.links]
    if all(limit is not None and limit > 0 for limit in limits):
        load = np.nanmax(peaks / np.asarray(limits, float), axis=1, initial=-np.inf)
        label = "largest drive load: peak |Q| / force limit"
    else:
        j = int(np.nanargmax(np.nanmax(peaks, axis=0, initial=-np.inf)))
        load = peaks[:, j]
        joint = robot.joints[j]
        label = f"{joint.name}: peak |Q| ({joint.force_unit}), the drive needing the most"
    load = np.where(np.isfinite(load), load, np.nan)
    unique, where = np.unique(points, axis=0, return_inverse=True)
    where = where.ravel()
    best = np.full(len(unique), -np.inf)
    np.fmax.at(best, where, np.nan_to_num(load, nan=-np.inf))
    return unique, np.where(np.isfinite(best), best, np.nan), label
