"""The simulated arm: tracking under model error, external forces, end stops."""

from __future__ import annotations

import numpy as np
import pytest

from behaviours.command import JointReference
from behaviours.jerk_limiter import JerkLimiter
from collab.sim.arm import Friction, PointForce, SimulatedArm
from collab.sim.cell import true_arm_model
from collab.sim.controller import ComputedTorqueController
from perception.robot import RobotModel

PERIOD_S = 0.001
FRICTION = Friction(
    viscous_nm_s_rad=(1.0, 1.0, 0.6, 0.6, 0.3, 0.2, 0.2),
    coulomb_nm=(1.5, 1.5, 1.0, 1.0, 0.5, 0.3, 0.3),
)
Q0 = np.radians([0.0, -30.0, 0.0, 80.0, 0.0, -70.0, 0.0])


@pytest.fixture(scope="module")
def nominal() -> RobotModel:
    return RobotModel.default()


def test_the_arm_tracks_a_jerk_limited_trajectory_despite_model_error(nominal: RobotModel) -> None:
    true_model = true_arm_model(nominal, mass_error=0.05, rng=np.random.default_rng(0))
    arm = SimulatedArm(model=true_model, friction=FRICTION, q0=Q0, period_s=PERIOD_S)
    controller = ComputedTorqueController(model=nominal)
    limiter = JerkLimiter(
        q0=Q0,
        dq_max=nominal.dq_max,
        ddq_max=nominal.ddq_max,
        dddq_max=nominal.dddq_max,
        period_s=PERIOD_S,
    )
    worst = 0.0
    for tick in range(4000):
        t = tick * PERIOD_S
        target = (
            0.6 * np.sin(2 * np.pi * 0.4 * t + np.arange(7)) * nominal.dq_max / nominal.dq_max.max()
        )
        reference = limiter.step(target)
        arm.step(controller.torque(reference, arm.q, arm.dq))
        worst = max(worst, float(np.abs(reference.q - arm.q).max()))
    assert worst < 0.01  # [rad]
    assert np.abs(arm.q - Q0).max() > 0.2  # it really moved


def test_without_a_controller_the_arm_falls(nominal: RobotModel) -> None:
    arm = SimulatedArm(model=nominal, friction=FRICTION, q0=Q0, period_s=PERIOD_S)
    for _ in range(300):
        arm.step(np.zeros(7))
    assert np.abs(arm.q - Q0).max() > 0.05


def test_gravity_is_held_at_rest(nominal: RobotModel) -> None:
    arm = SimulatedArm(model=nominal, friction=FRICTION, q0=Q0, period_s=PERIOD_S)
    controller = ComputedTorqueController(model=nominal)
    hold = JointReference(q=Q0.copy(), dq=np.zeros(7), ddq=np.zeros(7))
    for _ in range(2000):
        arm.step(controller.torque(hold, arm.q, arm.dq))
    np.testing.assert_allclose(arm.q, Q0, atol=1e-6)


def test_an_external_force_accelerates_the_arm_as_its_jacobian_says(nominal: RobotModel) -> None:
    force = PointForce(
        link="link_5", point_link_m=(0.0, 0.05, 0.2), force_world_n=(10.0, -5.0, 20.0)
    )
    free = SimulatedArm(model=nominal, friction=FRICTION, q0=Q0, period_s=PERIOD_S)
    pushed = SimulatedArm(model=nominal, friction=FRICTION, q0=Q0, period_s=PERIOD_S)
    tau = nominal.gravity(Q0)
    free.step(tau)
    pushed.step(tau, [force])
    J = nominal.point_jacobian(Q0, "link_5", np.array(force.point_link_m))
    expected_ddq = np.linalg.solve(nominal.mass_matrix(Q0), J.T @ np.array(force.force_world_n))
    np.testing.assert_allclose((pushed.dq - free.dq) / PERIOD_S, expected_ddq, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(pushed.tau_external, J.T @ np.array(force.force_world_n))


def test_motor_torques_saturate_and_end_stops_hold(nominal: RobotModel) -> None:
    arm = SimulatedArm(model=nominal, friction=FRICTION, q0=np.zeros(7), period_s=PERIOD_S)
    for _ in range(3000):
        arm.step(np.full(7, 1000.0))
    np.testing.assert_allclose(arm.tau_motor, nominal.tau_max)
    assert np.all(arm.q <= nominal.q_max) and np.all(arm.q >= nominal.q_min)
    assert arm.end_stop_hits > 0


def test_the_state_cannot_be_changed_from_outside(nominal: RobotModel) -> None:
    arm = SimulatedArm(model=nominal, friction=FRICTION, q0=Q0, period_s=PERIOD_S)
    with pytest.raises(ValueError):
        arm.q[0] = 1.0
