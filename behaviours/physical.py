"""Physical collaboration: admittance hand guiding by the estimated contact force."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from behaviours.command import TaskCommand
from behaviours.percepts import Percepts

FloatArray = np.ndarray


class HandGuiding:
    """The tool follows the hand: v = admittance (|F| - deadband) F/|F|, capped at max_speed.

    F [N] is the contact force the contact percept estimates (zero when none is detected or
    estimated; a force component the rank check could not observe is already zero in it, so
    the robot never moves in a direction it cannot feel). Inside the deadband the tool stays;
    the law is continuous at its edge. The tool's orientation is held at its orientation on
    entry (w = k_R log(R_0 R^T)); the safety filter limits velocity, acceleration and jerk.
    `released` turns true once no contact has been detected for release_s (the session fires
    contact_released): a hand that rests on the tool without pushing past the deadband still
    guides it.
    """

    name = "physical"

    def __init__(
        self,
        *,
        admittance_m_s_n: float = 0.02,  # [m/s per N] above the deadband
        deadband_n: float = 3.0,  # [N]
        max_speed_m_s: float = 0.25,  # [m/s]
        release_s: float = 1.0,  # [s] no contact this long: let go (a regrip within it guides on)
        orientation_gain_1_s: float = 2.0,  # [1/s]
        posture: FloatArray | None = None,  # [rad] null-space posture; None: none
    ) -> None:
        self.admittance_m_s_n = admittance_m_s_n
        self.deadband_n = deadband_n
        self.max_speed_m_s = max_speed_m_s
        self.release_s = release_s
        self.orientation_gain_1_s = orientation_gain_1_s
        self.posture = None if posture is None else np.array(posture, dtype=float)
        self._orientation = np.eye(3)
        self._quiet_since: float | None = None
        self._released = False

    @property
    def released(self) -> bool:
        """No contact has been detected for release_s."""
        return self._released

    def initialise(self, percepts: Percepts) -> None:
        self._orientation = np.array(percepts.tool_pose[:3, :3])
        self._quiet_since = None
        self._released = False

    def tool_velocity(self, force: FloatArray) -> FloatArray:
        """[m/s] (3,) the admittance law for a force [N] (3,) in W."""
        magnitude = float(np.linalg.norm(force))
        if magnitude <= self.deadband_n:
            return np.zeros(3)
        speed = min(self.admittance_m_s_n * (magnitude - self.deadband_n), self.max_speed_m_s)
        velocity: FloatArray = np.asarray(force) * (speed / magnitude)
        return velocity

    def update(self, percepts: Percepts) -> TaskCommand:
        contact = percepts.contact
        force = np.zeros(3)
        if contact is not None and contact.detected and contact.force is not None:
            force = np.asarray(contact.force)
        linear = self.tool_velocity(force)
        touching = contact is not None and contact.detected
        if np.any(linear) or touching:
            self._quiet_since = None
        elif self._quiet_since is None:
            self._quiet_since = percepts.t
        self._released = (
            self._quiet_since is not None and percepts.t - self._quiet_since >= self.release_s
        )
        rotation = percepts.tool_pose[:3, :3]
        angular = self.orientation_gain_1_s * pin.log3(self._orientation @ rotation.T)
        return TaskCommand(tool_twist=np.concatenate([linear, angular]), posture=self.posture)

    def terminate(self) -> None:
        self._quiet_since = None
