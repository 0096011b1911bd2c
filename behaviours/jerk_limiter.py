"""Ruckig's velocity interface as a jerk-limited joint reference generator."""

from __future__ import annotations

import numpy as np
from ruckig import (
    ControlInterface,
    InputParameter,
    OutputParameter,
    Result,
    Ruckig,
    Synchronization,
)

from behaviours.command import JointReference

FloatArray = np.ndarray


class JerkLimiter:
    """Turns a target joint velocity into the next point of a jerk-limited reference.

    One `step()` per control cycle, as Ruckig is meant to be used: the reference's own state
    (not the measured one) is the next cycle's input, so the reference is smooth whatever the
    arm does. Velocity, acceleration and jerk limits hold by Ruckig's construction; position
    limits hold through the velocity bounds the caller passes (see joint_limits).
    """

    def __init__(
        self,
        *,
        q0: FloatArray,  # [rad] initial reference, at rest
        dq_max: FloatArray,  # [rad/s]
        ddq_max: FloatArray,  # [rad/s^2]
        dddq_max: FloatArray,  # [rad/s^3]
        period_s: float,  # [s] control cycle
    ) -> None:
        n = len(q0)
        self._dq_max = np.asarray(dq_max, dtype=float)
        self._dq_min = -self._dq_max
        self._otg = Ruckig(n, period_s)
        self._input = InputParameter(n)
        self._output = OutputParameter(n)
        self._input.control_interface = ControlInterface.Velocity
        # Each joint time-optimal on its own: a joint told to stop stops as fast as it can,
        # which the position-limit guard relies on (time synchronisation would stretch it).
        self._input.synchronization = Synchronization.No
        self._input.current_position = [float(v) for v in q0]
        self._input.current_velocity = [0.0] * n
        self._input.current_acceleration = [0.0] * n
        self._input.target_acceleration = [0.0] * n
        self._input.max_velocity = [float(v) for v in dq_max]
        self._input.max_acceleration = [float(v) for v in ddq_max]
        self._input.max_jerk = [float(v) for v in dddq_max]
        self.failures = 0  # cycles where Ruckig refused the input and the reference braked
        self._reference = JointReference(
            q=np.array(q0, dtype=float), dq=np.zeros(n), ddq=np.zeros(n)
        )

    @property
    def reference(self) -> JointReference:
        return self._reference

    def step(self, target_velocity: FloatArray) -> JointReference:
        """Advance one cycle towards `target_velocity` [rad/s] (clipped to the velocity limit)."""
        target = np.minimum(np.maximum(target_velocity, self._dq_min), self._dq_max)
        if not np.isfinite(target).all():
            target[~np.isfinite(target)] = 0.0
        self._input.target_velocity = target.tolist()
        result = self._otg.update(self._input, self._output)
        if result not in (Result.Working, Result.Finished):
            # Never leave the reference undefined: brake with the same limits.
            self.failures += 1
            self._input.target_velocity = [0.0] * len(target)
            result = self._otg.update(self._input, self._output)
            if result not in (Result.Working, Result.Finished):
                n = len(target)
                self._input.current_velocity = [0.0] * n
                self._input.current_acceleration = [0.0] * n
                self._reference = JointReference(
                    q=self._reference.q.copy(), dq=np.zeros(n), ddq=np.zeros(n)
                )
                return self._reference
        self._output.pass_to_input(self._input)
        self._reference = JointReference(
            q=np.array(self._output.new_position),
            dq=np.array(self._output.new_velocity),
            ddq=np.array(self._output.new_acceleration),
        )
        return self._reference
