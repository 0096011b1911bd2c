"""A joint velocity written as the task command the safety filter turns back into it."""

from __future__ import annotations

import numpy as np

from behaviours.command import TaskCommand

FloatArray = np.ndarray


def joint_velocity_command(
    J_tool: FloatArray,  # (6, n) tool Jacobian at q
    q: FloatArray,  # [rad] (n,) the reference the safety filter works on
    dq: FloatArray,  # [rad/s] (n,) the joint velocity wanted
    *,
    posture_gain_1_s: float = 1.0,  # [1/s] the safety filter's posture gain
) -> TaskCommand:
    """TaskCommand(v = J dq, posture = q + dq / K): the filter gives back dq itself.

    The filter's differential IK is dq' = J^# (v - J z) + z with z = K (posture - q)
    (behaviours.differential_ik); here z = dq and v - J z = 0, so dq' = dq whatever J^#'s
    damping, before the filter's own velocity, position and jerk limits.
    """
    dq = np.asarray(dq, dtype=float)
    return TaskCommand(
        tool_twist=np.asarray(J_tool) @ dq,
        posture=np.asarray(q, dtype=float) + dq / posture_gain_1_s,
    )
