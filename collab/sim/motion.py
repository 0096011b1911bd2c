"""Free motion for calibration and evaluation: jerk-limited moves between random postures."""

from __future__ import annotations

import numpy as np

from behaviours.command import JointReference
from behaviours.jerk_limiter import JerkLimiter
from perception.robot import RobotModel

FloatArray = np.ndarray


class RandomJointMotion:
    """Moves the joint reference from one random posture to the next, round and round.

    Each goal is drawn uniformly within range_fraction of every joint's limits; the reference
    heads for it at v = clip(gain (q_goal - q), +-speed_fraction dq_max) through Ruckig (the
    robot's acceleration and jerk limits), and a new goal is drawn once within 0.02 rad.
    The whole joint space is visited at speeds up to speed_fraction of the limits, which
    excites gravity, inertia, Coriolis and friction more than a pick-and-place cycle does.
    """

    def __init__(
        self,
        *,
        robot: RobotModel,
        q0: FloatArray,  # [rad] start, at rest
        period_s: float,  # [s]
        rng: np.random.Generator,
        speed_fraction: float = 0.4,  # [-] of the velocity limits
        range_fraction: float = 0.8,  # [-] of the position limits
        gain_1_s: float = 2.0,  # [1/s]
    ) -> None:
        self.rng = rng
        self.low = np.asarray(robot.q_min) * range_fraction
        self.high = np.asarray(robot.q_max) * range_fraction
        self.dq_cruise = np.asarray(robot.dq_max) * speed_fraction
        self.gain_1_s = gain_1_s
        self.limiter = JerkLimiter(
            q0=q0,
            dq_max=robot.dq_max,
            ddq_max=robot.ddq_max,
            dddq_max=robot.dddq_max,
            period_s=period_s,
        )
        self.goal = self._draw()

    def _draw(self) -> FloatArray:
        return self.rng.uniform(self.low, self.high)

    @property
    def reference(self) -> JointReference:
        return self.limiter.reference

    def step(self) -> JointReference:
        """The next reference point, one control period on."""
        q = self.limiter.reference.q
        if np.max(np.abs(self.goal - q)) < 0.02:
            self.goal = self._draw()
        target = np.clip(self.gain_1_s * (self.goal - q), -self.dq_cruise, self.dq_cruise)
        return self.limiter.step(target)
