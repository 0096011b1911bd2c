"""The simulated cell as a source of observations and a sink of joint references."""

from __future__ import annotations

import numpy as np

from behaviours.command import JointReference
from collab.config import SessionConfig
from collab.sim.arm import Friction, PointForce, SimulatedArm
from collab.sim.controller import ComputedTorqueController
from collab.sources import Observation
from perception.robot import JointState, RobotModel

FloatArray = np.ndarray


class SimulatedCell:
    """The true arm under its joint controller. `read` observes, `command` steps the physics."""

    def __init__(
        self,
        *,
        arm: SimulatedArm,
        controller: ComputedTorqueController,
    ) -> None:
        self.arm = arm
        self.controller = controller
        self.external_forces: tuple[PointForce, ...] = ()
        self.max_tracking_error_rad = 0.0

    def read(self, tick: int, t: float) -> Observation:
        joints = JointState(
            q=self.arm.q.copy(), dq=self.arm.dq.copy(), tau=self.arm.tau_motor.copy()
        )
        return Observation(t=t, tick=tick, joints=joints)

    def command(self, reference: JointReference) -> None:
        q, dq = self.arm.q, self.arm.dq
        self.max_tracking_error_rad = max(
            self.max_tracking_error_rad, float(np.max(np.abs(reference.q - q)))
        )
        tau = self.controller.torque(reference, q, dq)
        self.arm.step(tau, self.external_forces)


def true_arm_model(
    nominal: RobotModel, *, mass_error: float, rng: np.random.Generator
) -> RobotModel:
    """The simulator's "true" arm: every link mass (and its inertia) off by up to +-mass_error."""
    scales = 1.0 + rng.uniform(-mass_error, mass_error, size=nominal.nq)
    return nominal.with_dynamics(mass_scale=scales.tolist())


def build_cell(
    config: SessionConfig, *, nominal: RobotModel, q0: FloatArray, rng: np.random.Generator
) -> SimulatedCell:
    true_model = true_arm_model(nominal, mass_error=config.sim.mass_error, rng=rng)
    friction = Friction(
        viscous_nm_s_rad=config.sim.viscous_friction_nm_s_rad,
        coulomb_nm=config.sim.coulomb_friction_nm,
    )
    arm = SimulatedArm(model=true_model, friction=friction, q0=q0, period_s=config.period_s)
    controller = ComputedTorqueController(
        model=nominal, stiffness_1_s2=config.sim.stiffness_1_s2, damping_1_s=config.sim.damping_1_s
    )
    return SimulatedCell(arm=arm, controller=controller)
