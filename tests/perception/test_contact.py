"""The contact estimator end to end on the real model: detect, isolate, locate, estimate, let go."""

from __future__ import annotations

from collections.abc import Callable, Iterator
from typing import Any

import numpy as np
import pytest

from perception.contact import ContactEstimator, ContactLocation, ContactPercept
from perception.contact_calibration import ContactCalibration
from perception.errors import CollabError
from perception.friction import FrictionModel
from perception.robot import RobotModel

Loop = Callable[..., Iterator[Any]]
LINK = "link_6"
POINT = np.array([0.07, 0.0, 0.0])  # [m] on link 6's surface (normal +x), link frame
Q_HOLD = np.radians([10.0, -30.0, 20.0, 80.0, -20.0, -70.0, 30.0])  # the loop's posture
#: [N] in W: 20 N pushing into the surface at POINT, 30 deg off its normal.
FORCE = RobotModel.default().link_pose(Q_HOLD, LINK)[:3, :3] @ (
    20.0 * np.array([-np.cos(np.radians(30)), np.sin(np.radians(30)), 0.0])
)
ON, OFF = 0.1, 0.3  # [s]
CALIBRATION = ContactCalibration(
    robot="lwr4",
    gain_1_s=300.0,
    thresholds_nm=(0.05,) * 7,
    free_motion_max_nm=(0.02,) * 7,
    friction=FrictionModel.none(7),
)


Seen = list[tuple[float, np.ndarray, ContactPercept]]  # t [s], q [rad], percept


def run(robot: RobotModel, loop: Loop, *, given: bool) -> Seen:
    def external(t: float, q: np.ndarray) -> np.ndarray:
        if not ON <= t < OFF:
            return np.zeros(7)
        return robot.point_jacobian(q, LINK, POINT).T @ FORCE

    estimator = ContactEstimator(robot=robot, calibration=CALIBRATION, period_s=0.001)
    seen = []
    for sample in loop(robot, seconds=0.4, external=external):
        location = None
        if given:
            T = robot.link_pose(sample.joints.q, LINK)
            location = ContactLocation(link=LINK, point=T[:3, :3] @ POINT + T[:3, 3])
        seen.append((sample.t, sample.joints.q, estimator.update(sample.joints, location)))
    return seen


def at(seen: Seen, t: float) -> tuple[np.ndarray, ContactPercept]:
    _, q, percept = min(seen, key=lambda item: abs(item[0] - t))
    return q, percept


def test_a_push_is_detected_at_once_and_let_go_when_it_ends(robot: RobotModel, loop: Loop) -> None:
    seen = run(robot, loop, given=True)
    detected = [t for t, _, percept in seen if percept.detected]
    assert detected[0] > ON
    assert detected[0] - ON <= 0.003  # [s]
    assert OFF < detected[-1] < OFF + 0.03
    assert all(not percept.detected for t, _, percept in seen if t > OFF + 0.03)
    assert all(percept.link is None for _, _, percept in seen if not percept.detected)


def test_with_the_point_given_the_force_is_the_true_one(robot: RobotModel, loop: Loop) -> None:
    _, percept = at(run(robot, loop, given=True), 0.2)
    assert percept.link == LINK
    assert percept.point_source == "given"
    assert percept.surface_link == LINK
    assert percept.observable
    assert percept.force is not None
    np.testing.assert_allclose(percept.force, FORCE, atol=0.01 * np.linalg.norm(FORCE))


def test_without_it_the_point_comes_from_the_line_of_action(robot: RobotModel, loop: Loop) -> None:
    q, percept = at(run(robot, loop, given=False), 0.2)
    assert percept.point_source == "residual"
    assert percept.observable
    assert percept.point is not None and percept.force is not None
    T = robot.link_pose(q, LINK)
    assert np.linalg.norm(percept.point - (T[:3, :3] @ POINT + T[:3, 3])) < 0.01  # [m]
    np.testing.assert_allclose(percept.force, FORCE, atol=0.05 * np.linalg.norm(FORCE))


def test_the_percept_arrays_are_read_only(robot: RobotModel, loop: Loop) -> None:
    _, percept = at(run(robot, loop, given=True), 0.2)
    with pytest.raises(ValueError):
        percept.residual[0] = 0.0


def test_a_calibration_for_another_robot_is_refused(robot: RobotModel) -> None:
    other = ContactCalibration(
        robot="two_link",
        gain_1_s=300.0,
        thresholds_nm=(0.05, 0.05),
        free_motion_max_nm=(0.02, 0.02),
        friction=FrictionModel.none(2),
    )
    with pytest.raises(
        CollabError, match="calibration for two_link has 2 joints; this robot has 7"
    ):
        ContactEstimator(robot=robot, calibration=other, period_s=0.001)


def test_a_stale_baseline_does_not_hold_a_detection_for_ever(robot: RobotModel, loop: Loop) -> None:
    """Model error where a contact began (-0.4 of the threshold on joint 4) and another where it
    ended (+0.5: the robot was moved): the residual is back within its thresholds but 0.9 of a
    threshold from the baseline. The detection still ends, quiet_release_s later, so that the
    next contact is an onset of its own."""
    joint = 3

    def external(t: float, q: np.ndarray) -> np.ndarray:
        tau = np.zeros(7)
        tau[joint] = -0.02 if t < ON else (0.08 if t < OFF else 0.025)  # [Nm]
        return tau

    estimator = ContactEstimator(
        robot=robot, calibration=CALIBRATION, period_s=0.001, quiet_release_s=0.3
    )
    seen = [
        (sample.t, estimator.update(sample.joints))
        for sample in loop(robot, seconds=0.9, external=external)
    ]
    detected = [t for t, percept in seen if percept.detected]
    assert ON < detected[0] < ON + 0.01
    assert OFF + 0.3 <= detected[-1] < OFF + 0.36  # released once quiet for 0.3 s
    stuck = ContactEstimator(
        robot=robot, calibration=CALIBRATION, period_s=0.001, quiet_release_s=10.0
    )
    held = [stuck.update(s.joints).detected for s in loop(robot, seconds=0.9, external=external)]
    assert held[-1]  # without the quiet release the stale baseline holds it
