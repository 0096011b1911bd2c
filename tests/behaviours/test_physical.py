"""Hand guiding: velocity along the force, a deadband, a speed cap, and the release."""

from __future__ import annotations

import numpy as np
import pytest

from behaviours.avoidance import SafetyFilter
from behaviours.command import JointReference
from behaviours.percepts import Percepts
from behaviours.physical import HandGuiding
from perception.contact import ContactPercept
from perception.robot import JointState, RobotModel

Q0 = np.radians([0.0, -30.0, 0.0, 80.0, 0.0, -70.0, 0.0])


@pytest.fixture(scope="module")
def robot() -> RobotModel:
    return RobotModel.default()


def percepts(robot: RobotModel, t: float, q: np.ndarray, force: np.ndarray | None) -> Percepts:
    contact = None
    if force is not None:
        contact = ContactPercept(
            residual=np.zeros(7),
            detected=True,
            link="link_7",
            point=robot.tool_pose(q)[:3, 3],
            force=force,
            observable=True,
        )
    return Percepts(
        t=t,
        joints=JointState(q=q, dq=np.zeros(7), tau=np.zeros(7)),
        reference=JointReference(q=q, dq=np.zeros(7), ddq=np.zeros(7)),
        tool_pose=robot.tool_pose(q),
        contact=contact,
    )


def test_the_tool_moves_along_the_force_in_proportion_above_the_deadband() -> None:
    guide = HandGuiding(admittance_m_s_n=0.02, deadband_n=3.0)
    force = np.array([6.0, -8.0, 0.0])  # 10 N
    v = guide.tool_velocity(force)
    np.testing.assert_allclose(v, 0.02 * (10.0 - 3.0) * force / 10.0)
    assert np.linalg.norm(guide.tool_velocity(1.5 * force)) == pytest.approx(0.02 * 12.0)


def test_the_deadband_holds_the_tool_and_the_law_is_continuous_at_its_edge() -> None:
    guide = HandGuiding(deadband_n=3.0)
    np.testing.assert_allclose(guide.tool_velocity(np.array([0.0, 2.9, 0.0])), 0.0)
    assert np.linalg.norm(guide.tool_velocity(np.array([0.0, 3.001, 0.0]))) < 1e-4


def test_the_speed_is_capped(robot: RobotModel) -> None:
    guide = HandGuiding(max_speed_m_s=0.25)
    guide.initialise(percepts(robot, 0.0, Q0, None))
    command = guide.update(percepts(robot, 0.0, Q0, np.array([0.0, 0.0, -200.0])))
    np.testing.assert_allclose(command.tool_twist[:3], [0.0, 0.0, -0.25])
    np.testing.assert_allclose(command.tool_twist[3:], 0.0, atol=1e-12)  # orientation held


def test_released_only_after_no_contact_for_release_s(robot: RobotModel) -> None:
    """A hand resting on the tool (a detected contact inside the deadband) still guides it."""
    guide = HandGuiding(deadband_n=3.0, release_s=0.5)
    guide.initialise(percepts(robot, 0.0, Q0, None))
    push, rest = np.array([10.0, 0.0, 0.0]), np.array([1.0, 0.0, 0.0])
    for t, force in ((0.0, push), (0.2, None), (0.6, rest), (1.0, rest), (1.09, None)):
        command = guide.update(percepts(robot, t, Q0, force))
        assert not guide.released
    np.testing.assert_allclose(command.tool_twist[:3], 0.0)  # resting: the tool stays
    guide.update(percepts(robot, 1.58, Q0, None))
    assert not guide.released
    guide.update(percepts(robot, 1.6, Q0, None))  # 0.5 s without a contact since 1.09 s
    assert guide.released
    guide.update(percepts(robot, 1.7, Q0, push))  # a new push: guiding again
    assert not guide.released


def test_guided_through_the_safety_filter_the_tool_follows_the_hand(robot: RobotModel) -> None:
    safety = SafetyFilter(robot=robot, q0=Q0, period_s=0.001)
    guide = HandGuiding()
    start = robot.tool_pose(Q0)
    guide.initialise(percepts(robot, 0.0, Q0, None))
    force = np.array([0.0, 10.0, 5.0])
    for tick in range(1000):
        reference = safety.reference
        state = Percepts(
            t=tick * 0.001,
            joints=JointState(q=reference.q, dq=reference.dq, tau=np.zeros(7)),
            reference=reference,
            tool_pose=robot.tool_pose(reference.q),
            contact=percepts(robot, 0.0, reference.q, force).contact,
        )
        safety.update(guide.update(state))
    end = robot.tool_pose(safety.reference.q)
    moved = end[:3, 3] - start[:3, 3]
    assert moved @ force / np.linalg.norm(force) > 0.1  # [m] in 1 s at up to 0.16 m/s
    assert np.linalg.norm(np.cross(moved, force)) / np.linalg.norm(force) < 0.01 * 10
    np.testing.assert_allclose(end[:3, :3], start[:3, :3], atol=0.02)
