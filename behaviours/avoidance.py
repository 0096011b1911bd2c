"""The safety filter, always on in every mode: task command -> bounded, jerk-limited reference.

The pipeline of ICRA 2012's motion control, one stage at a time:
1. the tool twist becomes joint velocities with a damped pseudo-inverse, the redundancy serving
   a posture task in the null space;
2. the joint velocities are scaled down as one vector to the velocity limits (which keeps the
   tool's direction of motion), then clipped to the bounds that keep room to brake before every
   position limit;
3. Ruckig's velocity interface makes the result a jerk-limited reference.
Repulsion from obstacles plugs in between 1 and 2 (the depth-space issue).
"""

from __future__ import annotations

import numpy as np

from behaviours.command import JointReference, TaskCommand
from behaviours.differential_ik import joint_velocity_for_twist_fast
from behaviours.jerk_limiter import JerkLimiter
from behaviours.joint_limits import BRAKE_FRACTION, velocity_bounds_fast
from perception.robot import RobotModel

FloatArray = np.ndarray


def scale_to_limits(dq: FloatArray, dq_max: FloatArray) -> FloatArray:
    """dq scaled by one factor so that no joint exceeds its velocity limit."""
    ratio = max(abs(float(v)) / float(limit) for v, limit in zip(dq, dq_max, strict=True))
    return dq / ratio if ratio > 1.0 else dq


class SafetyFilter:
    """Owns the jerk-limited reference; one `update()` per control cycle."""

    def __init__(
        self,
        *,
        robot: RobotModel,
        q0: FloatArray,  # [rad] where the reference starts, at rest
        period_s: float,  # [s]
        posture_gain: float = 1.0,  # [1/s]
        limit_margin_rad: float = 0.02,  # [rad]
    ) -> None:
        self.robot = robot
        self.posture_gain = posture_gain
        self.limit_margin_rad = limit_margin_rad
        self.limiter = JerkLimiter(
            q0=q0,
            dq_max=robot.dq_max,
            ddq_max=robot.ddq_max,
            dddq_max=robot.dddq_max,
            period_s=period_s,
        )
        self.last_target_velocity = np.zeros(robot.nq)
        # Compile the kernels now, so the first control cycle is not the slow one.
        joint_velocity_for_twist_fast(robot.tool_jacobian(q0), np.zeros(6), q=q0, posture=q0)
        zeros = np.zeros(robot.nq)
        velocity_bounds_fast(
            q0,
            zeros,
            zeros,
            robot.q_min,
            robot.q_max,
            robot.dq_max,
            robot.ddq_max,
            robot.dddq_max,
            0.0,
            0.5,
        )

    @property
    def reference(self) -> JointReference:
        return self.limiter.reference

    def update(self, command: TaskCommand) -> JointReference:
        robot = self.robot
        reference = self.limiter.reference
        J = robot.tool_jacobian(reference.q)
        dq = joint_velocity_for_twist_fast(
            J,
            command.tool_twist,
            q=reference.q,
            posture=command.posture,
            posture_gain=self.posture_gain,
        )
        dq = scale_to_limits(dq, robot.dq_max)
        lower, upper = velocity_bounds_fast(
            reference.q,
            reference.dq,
            reference.ddq,
            robot.q_min,
            robot.q_max,
            robot.dq_max,
            robot.ddq_max,
            robot.dddq_max,
            self.limit_margin_rad,
            BRAKE_FRACTION,
        )
        self.last_target_velocity = np.clip(dq, lower, upper)
        return self.limiter.step(self.last_target_velocity)
