"""The simulated arm: torque-controlled, with "true" dynamics that differ from the nominal model."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from perception.friction import FrictionModel
from perception.robot import RobotModel

FloatArray = np.ndarray


#: Joint friction of the true arm, tau_f = -(F_v dq + F_c tanh(dq / smoothing)): the form the
#: contact estimator identifies, with the simulator's own coefficients.
Friction = FrictionModel


@dataclass(frozen=True, kw_only=True)
class PointForce:
    """An external force applied at a point of a link."""

    link: str
    point_link_m: tuple[float, float, float]  # [m] in the link frame
    force_world_n: tuple[float, float, float]  # [N] in W


class SimulatedArm:
    """Integrates M(q) ddq + C dq + g = tau_m + tau_f + J^T F_ext at a fixed step.

    Semi-implicit Euler: dq first, then q with the new dq (stable for these stiff, damped joints at
    1 kHz). Motor torques saturate at the torque limits; a joint that reaches its position limit
    stops there, as at a mechanical end stop, and the stop is counted.
    """

    def __init__(
        self,
        *,
        model: RobotModel,  # the true dynamics
        friction: Friction,
        q0: FloatArray,  # [rad]
        period_s: float,  # [s] integration step
    ) -> None:
        self.model = model
        self.friction = friction
        self.period_s = period_s
        self._tau_min = -np.asarray(model.tau_max)
        self._q = np.array(q0, dtype=float)
        self._dq = np.zeros(model.nq)
        self._q.setflags(write=False)
        self._dq.setflags(write=False)
        self.tau_motor = np.zeros(model.nq)  # [Nm] last applied (saturated) motor torque
        self.tau_external = np.zeros(model.nq)  # [Nm] last J^T F_ext
        self.end_stop_hits = 0

    # Every step makes new state arrays and never writes into old ones, so q and dq can be
    # handed out as they are: read-only snapshots that later steps leave alone.

    @property
    def q(self) -> FloatArray:
        return self._q

    @property
    def dq(self) -> FloatArray:
        return self._dq

    def step(self, tau_motor: FloatArray, external: Sequence[PointForce] = ()) -> None:
        model = self.model
        self.tau_motor = np.minimum(np.maximum(tau_motor, self._tau_min), model.tau_max)
        self.tau_motor.setflags(write=False)
        tau = self.tau_motor + self.friction.torque(self._dq)
        tau_ext = np.zeros(model.nq)
        for force in external:
            J = model.point_jacobian(self._q, force.link, np.asarray(force.point_link_m))
            tau_ext += J.T @ np.asarray(force.force_world_n)
        self.tau_external = tau_ext
        if external:
            tau += tau_ext
        ddq = model.forward_dynamics(self._q, self._dq, tau)
        dq = self._dq + ddq * self.period_s
        q = self._q + dq * self.period_s
        stopped = (q < model.q_min) | (q > model.q_max)
        if stopped.any():
            self.end_stop_hits += 1
            q = np.clip(q, model.q_min, model.q_max)
            dq[stopped] = 0.0
        q.setflags(write=False)
        dq.setflags(write=False)
        self._q, self._dq = q, dq
