"""The safety filter never leaves the joint limits, whatever it is asked (many seeded runs)."""

from __future__ import annotations

import numpy as np
import pytest

from behaviours.avoidance import SafetyFilter
from behaviours.command import TaskCommand
from perception.robot import RobotModel

PERIOD_S = 0.001


@pytest.fixture(scope="module")
def robot() -> RobotModel:
    return RobotModel.default()


@pytest.mark.parametrize("seed", range(12))
def test_limits_hold_for_random_targets(robot: RobotModel, seed: int) -> None:
    """Random, often infeasible twists and postures, changing every 0.2 s, for 3 s each."""
    rng = np.random.default_rng(seed)
    q0 = rng.uniform(robot.q_min * 0.8, robot.q_max * 0.8)
    safety = SafetyFilter(robot=robot, q0=q0, period_s=PERIOD_S)
    previous_ddq = np.zeros(robot.nq)
    command = TaskCommand.hold()
    for tick in range(3000):
        if tick % 200 == 0:
            twist = rng.normal(scale=[1.0, 1.0, 1.0, 3.0, 3.0, 3.0])
            posture = rng.uniform(robot.q_min * 1.5, robot.q_max * 1.5)  # partly beyond the limits
            command = TaskCommand(tool_twist=twist, posture=posture)
        ref = safety.update(command)
        assert np.all(ref.q >= robot.q_min) and np.all(ref.q <= robot.q_max)
        assert np.all(np.abs(ref.dq) <= robot.dq_max * (1 + 1e-9))
        assert np.all(np.abs(ref.ddq) <= robot.ddq_max * (1 + 1e-9))
        jerk = (ref.ddq - previous_ddq) / PERIOD_S
        assert np.all(np.abs(jerk) <= robot.dddq_max * (1 + 1e-6))
        previous_ddq = ref.ddq
    assert safety.limiter.failures == 0


def test_hold_brings_the_reference_to_rest(robot: RobotModel) -> None:
    q0 = np.radians([0.0, -30.0, 0.0, 80.0, 0.0, -70.0, 0.0])
    safety = SafetyFilter(robot=robot, q0=q0, period_s=PERIOD_S)
    moving = TaskCommand(tool_twist=np.array([0.2, 0.0, 0.0, 0.0, 0.0, 0.0]))
    for _ in range(500):
        safety.update(moving)
    assert np.abs(safety.reference.dq).max() > 0.05
    for _ in range(1000):
        ref = safety.update(TaskCommand.hold())
    np.testing.assert_allclose(ref.dq, 0.0, atol=1e-9)
    np.testing.assert_allclose(ref.ddq, 0.0, atol=1e-9)


def test_a_non_finite_command_brakes_instead_of_moving(robot: RobotModel) -> None:
    q0 = np.radians([0.0, -30.0, 0.0, 80.0, 0.0, -70.0, 0.0])
    safety = SafetyFilter(robot=robot, q0=q0, period_s=PERIOD_S)
    bad = TaskCommand(tool_twist=np.full(6, np.nan))
    for _ in range(100):
        ref = safety.update(bad)
    assert np.all(np.isfinite(ref.q))
    np.testing.assert_allclose(ref.q, q0, atol=1e-12)
