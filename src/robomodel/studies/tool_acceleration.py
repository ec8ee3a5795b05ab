"""The tool point's acceleration at ``q̈ = 0``: ``J̇ q̇``, exactly.

A Cartesian motion needs the joint accelerations that give the tool point its acceleration,
``q̈ = J⁺ (p̈ − J̇ q̇)``: :func:`tool_bias_acceleration` is ``J̇ q̇``, the point's
acceleration at ``q̈ = 0`` without gravity. It is the compiled model's own kernel
(``CompiledModel.jacobian_dot_qd``, the recursive forward pass) where the model has one, and
otherwise :func:`tool_bias_from_jacobian`, the same from the Jacobian and the tool point
alone (no differences, no second derivative of the kinematics compiled), which stays the
independent check of the kernel.

Examples
--------
>>> import numpy as np
>>> from robomodel.compiled.model import compile_model
>>> from robomodel.description.robot_file import load_robot
>>> model = compile_model(load_robot("mp5"), progress=False)
>>> qd = np.array([1.0, 0.0, 0.0, 0.0, 0.0])  # turning about the vertical first axis
>>> (model.tool(np.zeros(5)) + 0.0).round(9).tolist()  # 0.4 m from it
[0.0, 0.4, 0.6]
>>> (tool_bias_acceleration(model, np.zeros(5), qd) + 0.0).round(9).tolist()  # -ω² r
[[0.0, -0.4, 0.0]]
>>> (tool_bias_from_jacobian(model, np.zeros(5), qd) + 0.0).round(9).tolist()
[[0.0, -0.4, 0.0, 0.0, 0.0, 0.0]]
"""

from __future__ import annotations

import numpy as np

__all__ = ["tool_bias_acceleration", "tool_bias_from_jacobian"]


def tool_bias_acceleration(model, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
    """``J̇ q̇`` of the tool point: its acceleration at ``q̈ = 0`` without gravity, exactly.

    The model's kernel ``jacobian_dot_qd(q, qd)`` (its linear rows) where it has one, else
    :func:`tool_bias_from_jacobian`.

    Parameters
    ----------
    model : CompiledModel
        Supplies ``jacobian_dot_qd(q, qd)``, or ``tool(q)`` and ``jacobian(q)``.
    q, qd : numpy.ndarray, shape (N, n) or (n,)
        Joint positions (rad | m) and velocities (rad/s | m/s).

    Returns
    -------
    numpy.ndarray, shape (N, 3)
        m/s², in ``O_0`` (N = 1 for one state).
    """
    q, qd = np.atleast_2d(q), np.atleast_2d(qd)
    kernel = getattr(model, "jacobian_dot_qd", None)
    if kernel is None:
        return tool_bias_from_jacobian(model, q, qd)[:, :3]
    return np.asarray(kernel(q, qd)).reshape(len(q), 6)[:, :3]


def tool_bias_from_jacobian(model, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
    """``J̇ q̇`` in the Jacobian's six rows from the Jacobian and the tool point alone,
    exactly.

    From two batched kernels: each joint's motion as a spatial vector at ``O_0``,
    ``S_k = (ω_k, v_k − ω_k × p)`` from the Jacobian's columns at the point ``p``, changes
    as ``Ṡ_k = V_k × S_k`` (``V_k = Σ_{m≤k} S_m q̇_m``, the spatial velocity of link k), so
    the last link's spatial acceleration is ``a = Σ_k (V_k × S_k) q̇_k``, and the point's
    classical acceleration is ``a_lin + a_ang × p + ω × ṗ`` (Featherstone, *Rigid Body
    Dynamics Algorithms*, 2.11); the last link's angular acceleration is ``a_ang``.

    Parameters
    ----------
    model : CompiledModel
        Supplies ``tool(q)`` and ``jacobian(q)`` (6 × n, linear rows first, in ``O_0``).
    q, qd : numpy.ndarray, shape (N, n) or (n,)
        Joint positions (rad | m) and velocities (rad/s | m/s).

    Returns
    -------
    numpy.ndarray, shape (N, 6)
        The tool point's acceleration (m/s²), then the last link's angular acceleration
        (rad/s²), in ``O_0`` (N = 1 for one state).
    """
    q, qd = np.atleast_2d(q), np.atleast_2d(qd)
    jac = np.asarray(model.jacobian(q)).reshape(len(q), 6, -1)
    point = np.asarray(model.tool(q)).reshape(len(q), 3)
    linear, angular = jac[:, :3, :], jac[:, 3:, :]
    # the joints' motions at O_0: the velocity of the body point there, v_O = v_p - ω × p
    at_origin = linear - _cross(angular, point[:, :, None])
    omega = np.cumsum(angular * qd[:, None, :], axis=2)  # link k's ω and v_O, (N, 3, n)
    velocity = np.cumsum(at_origin * qd[:, None, :], axis=2)
    turning = _cross(omega, angular)  # (V_k × S_k): angular part
    moving = _cross(velocity, angular) + _cross(omega, at_origin)
    alpha = np.einsum("kin,kn->ki", turning, qd)
    accel = np.einsum("kin,kn->ki", moving, qd)
    point_velocity = np.einsum("kin,kn->ki", linear, qd)
    linear = accel + _cross(alpha, point) + _cross(omega[:, :, -1], point_velocity)
    return np.concatenate([linear, alpha], axis=1)


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``a × b`` along axis 1 (3 components there), the other axes broadcast."""
    x = a[:, 1] * b[:, 2] - a[:, 2] * b[:, 1]
    y = a[:, 2] * b[:, 0] - a[:, 0] * b[:, 2]
    z = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]
    return np.stack([x, y, z], axis=1)
