"""What a behaviour asks of the arm, and the joint reference the safety filter gives the arm."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

FloatArray = np.ndarray


@dataclass(frozen=True, kw_only=True)
class TaskCommand:
    """One control cycle's wish: a tool twist in W, and a posture for the redundancy.

    A zero twist with no posture means "hold still"; the safety filter brakes jerk-limited.
    """

    tool_twist: FloatArray  # [m/s, rad/s] (6,) linear then angular velocity of the tool in W
    posture: FloatArray | None = None  # [rad] (nq,) joint posture pursued in the null space

    @staticmethod
    def hold() -> TaskCommand:
        return TaskCommand(tool_twist=np.zeros(6))


@dataclass(frozen=True, kw_only=True)
class JointReference:
    """The jerk-limited joint trajectory point the arm's controller tracks."""

    q: FloatArray  # [rad]
    dq: FloatArray  # [rad/s]
    ddq: FloatArray  # [rad/s^2]
