"""Which of a redundant arm's solutions to take: the one nearest a preferred configuration.

Where the task (the tool point: 3 equations; the whole pose: 6) has fewer equations than the
arm has joints, its solutions form a manifold, and inverse kinematics must say which point of
it it returns. :func:`nearest_solution` moves a solution along that manifold to the point
nearest a reference ``q_ref`` (in the joint-space norm): gradient steps projected onto the
null space of the task Jacobian, ``Δq = N (q_ref − q)`` with ``N = I − J⁺J``, each followed
by Gauss–Newton steps back onto the task, kept while they bring ``q`` nearer.
Two rules use it (:data:`RULES`):

- ``"start"`` — nearest the start configuration: the smallest joint motion;
- ``"centre"`` — nearest the centres of the joint ranges (the start for an unlimited joint):
  the farthest from the limits, the classic null-space objective.

Examples
--------
>>> import numpy as np
>>> from robomodel.compiled.model import compile_model
>>> from robomodel.description.robot_file import load_robot
>>> from robomodel.studies.ik_task import PoseTask
>>> model = compile_model(load_robot("mp5"), progress=False)
>>> q = np.array([0.2, 0.5, 0.1, -0.6, 0.7])
>>> task = PoseTask(model, model.tool(q), None)
>>> near = nearest_solution(task, q, np.zeros(5), np.full(5, -np.inf), np.full(5, np.inf))
>>> bool(np.linalg.norm(task.residual(near)) < 1e-10)
True
>>> bool(np.linalg.norm(near) < np.linalg.norm(q))  # nearer zero, the same tool point
True
"""

from __future__ import annotations

import numpy as np

from robomodel.studies.ik_task import PoseTask, polish

__all__ = ["RULES", "nearest_solution", "preferred_configuration"]

RULES = ("start", "centre")
"""The redundancy rules: the solution nearest the start, or nearest the joint-range centres."""

_STEPS = 60  # projected steps at most: each is a least-squares solve of an n-joint arm
_SMALL = 1e-9  # rad | m: a step this short ends the walk


def preferred_configuration(rule: str, q_start: np.ndarray, lower, upper) -> np.ndarray:
    """The configuration a rule prefers: ``q_start``, or the joint ranges' centres.

    Parameters
    ----------
    rule : {"start", "centre"}
    q_start : ndarray, shape (n,)
        rad | m.
    lower, upper : ndarray, shape (n,)
        The joint limits (``±inf`` where unlimited).

    Returns
    -------
    ndarray, shape (n,)
        The centre of each limited joint's range, ``q_start`` where a joint is unlimited
        (on either side) or for the rule ``"start"``.
    """
    if rule not in RULES:
        raise ValueError(f"redundancy must be one of {', '.join(RULES)}, not {rule!r}")
    q_start = np.asarray(q_start, dtype=float)
    if rule == "start":
        return q_start.copy()
    lower, upper = np.asarray(lower, dtype=float), np.asarray(upper, dtype=float)
    limited = np.isfinite(lower) & np.isfinite(upper)
    return np.where(
        limited, (np.where(limited, lower, 0) + np.where(limited, upper, 0)) / 2, q_start
    )


def nearest_solution(
    task: PoseTask,
    q: np.ndarray,
    q_ref: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    tol: float = 1e-10,
) -> np.ndarray:
    """Move the solution ``q`` of ``task`` along its solutions to the one nearest ``q_ref``.

    Parameters
    ----------
    task
        The task ``q`` solves.
    q : ndarray, shape (n,)
        A solution (rad | m).
    q_ref : ndarray, shape (n,)
        The preferred configuration.
    lower, upper : ndarray, shape (n,)
        Joint limits; every step stays inside them.
    tol : float
        The task error (m, rad) every accepted point keeps.

    Returns
    -------
    ndarray, shape (n,)
        A solution at most as far from ``q_ref`` as ``q`` (``q`` itself where the task
        leaves no freedom, m ≥ n with a full-rank Jacobian).
    """
    q = np.asarray(q, dtype=float).copy()
    q_ref = np.asarray(q_ref, dtype=float)
    distance = float(np.linalg.norm(q - q_ref))
    for _ in range(_STEPS):
        jac = task.jacobian(q)
        # N (q_ref − q) = d − J⁺ J d: the part of the way to q_ref that the task allows
        d = q_ref - q
        step = d - np.linalg.lstsq(jac, jac @ d, rcond=1e-10)[0]
        if float(np.linalg.norm(step)) < _SMALL:
            break
        for fraction in (1.0, 0.5):  # a full step, or half of it where it overshot
            trial = polish(task, np.clip(q + fraction * step, lower, upper), lower, upper)
            trial_distance = float(np.linalg.norm(trial - q_ref))
            if task.reached(trial, tol) and trial_distance < distance:
                break
        else:  # neither stays on the task and comes nearer: q is the nearest found
            break
        q, distance = trial, trial_distance
    return q
