"""Differential IK: exact away from singularities, bounded near them, fast equals reference."""

from __future__ import annotations

import numpy as np
import pytest

from behaviours.differential_ik import (
    damped_pseudo_inverse,
    joint_velocity_for_twist,
    joint_velocity_for_twist_fast,
)
from perception.robot import RobotModel


@pytest.fixture(scope="module")
def robot() -> RobotModel:
    return RobotModel.default()


def test_the_twist_is_realised_exactly_away_from_singularities(robot: RobotModel) -> None:
    q = np.radians([0.0, -30.0, 0.0, 80.0, 0.0, -70.0, 0.0])
    J = robot.tool_jacobian(q)
    twist = np.array([0.1, -0.2, 0.05, 0.1, 0.0, -0.3])
    dq = joint_velocity_for_twist(J, twist, q=q, posture=q + 0.3)
    np.testing.assert_allclose(J @ dq, twist, atol=1e-10)


def test_the_posture_task_moves_only_in_the_null_space(robot: RobotModel) -> None:
    q = np.radians([10.0, -40.0, 20.0, 70.0, -10.0, -60.0, 30.0])
    J = robot.tool_jacobian(q)
    without = joint_velocity_for_twist(J, np.zeros(6), q=q, posture=None)
    with_posture = joint_velocity_for_twist(J, np.zeros(6), q=q, posture=np.zeros(7))
    np.testing.assert_allclose(without, 0.0)
    assert np.linalg.norm(with_posture) > 0.01
    np.testing.assert_allclose(J @ with_posture, 0.0, atol=1e-10)


def test_damping_bounds_joint_velocities_at_a_singularity(robot: RobotModel) -> None:
    q = np.zeros(7)  # straight up: the arm is singular
    J = robot.tool_jacobian(q)
    dq = damped_pseudo_inverse(J) @ np.array([0.0, 0.0, 0.1, 0.0, 0.0, 0.0])
    assert np.all(np.isfinite(dq))
    assert np.abs(dq).max() < 5.0


def test_fast_equals_reference_on_random_and_singular_configurations(robot: RobotModel) -> None:
    rng = np.random.default_rng(7)
    for k in range(300):
        q = rng.uniform(robot.q_min, robot.q_max)
        if k % 3 == 0:  # near the wrist and elbow singularities
            q[[1, 3, 5]] = rng.normal(scale=0.02, size=3)
        J = robot.tool_jacobian(q)
        twist = rng.normal(size=6)
        posture = None if k % 5 == 0 else rng.uniform(robot.q_min, robot.q_max)
        reference = joint_velocity_for_twist(J, twist, q=q, posture=posture)
        fast = joint_velocity_for_twist_fast(J, twist, q=q, posture=posture)
        np.testing.assert_allclose(fast, reference, rtol=1e-9, atol=1e-9)
