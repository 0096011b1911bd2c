"""The simulated arm's joint controller: computed torque on the nominal model."""

from __future__ import annotations

import numpy as np

from behaviours.command import JointReference
from perception.robot import RobotModel

FloatArray = np.ndarray


class ComputedTorqueController:
    """tau = M(q) (ddq_r + K_p (q_r - q) + K_d (dq_r - dq)) + C(q, dq) dq + g(q), nominal model.

    With a perfect model the error obeys e'' + K_d e' + K_p e = 0; the true arm's different
    masses and its friction leave a small tracking error, as on a real robot.
    """

    def __init__(
        self,
        *,
        model: RobotModel,  # nominal
        stiffness_1_s2: float = 2500.0,  # [1/s^2] K_p (natural frequency 50 rad/s)
        damping_1_s: float = 100.0,  # [1/s] K_d (critical damping for K_p)
    ) -> None:
        self.model = model
        self.kp = stiffness_1_s2
        self.kd = damping_1_s

    def torque(self, reference: JointReference, q: FloatArray, dq: FloatArray) -> FloatArray:
        ddq = reference.ddq + self.kp * (reference.q - q) + self.kd * (reference.dq - dq)
        return self.model.inverse_dynamics(q, dq, ddq)
