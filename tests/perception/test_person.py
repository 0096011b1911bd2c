"""The person percept: distance to the base, facing, hands, from a skeleton in W."""

from __future__ import annotations

import math

import numpy as np
import pytest

from collab.sim.motions import Pose, skeleton_of
from perception.person import person_of
from perception.skeleton import Joint, Skeleton


def standing(x: float, y: float, yaw_deg: float) -> Skeleton:
    joints = skeleton_of(Pose(xy=(x, y), yaw=math.radians(yaw_deg)), height_m=1.75, floor_z=-0.75)
    return Skeleton(t=1.0, positions=joints, confidence=np.ones(20), tracked=True, frame="world")


def test_a_person_facing_the_robot_faces_it_at_their_distance() -> None:
    person = person_of(standing(1.5, 0.0, 180.0))
    assert person is not None
    assert person.distance_m == pytest.approx(1.5, abs=0.02)
    assert person.facing_deg == pytest.approx(0.0, abs=2.0)
    np.testing.assert_allclose(person.forward, [-1.0, 0.0, 0.0], atol=0.02)
    np.testing.assert_allclose(person.left, [0.0, -1.0, 0.0], atol=0.02)  # their left is -y


@pytest.mark.parametrize("yaw_deg, facing_deg", [(90.0, 90.0), (0.0, 180.0), (135.0, 45.0)])
def test_facing_is_the_angle_to_the_base(yaw_deg: float, facing_deg: float) -> None:
    person = person_of(standing(1.5, 0.0, yaw_deg))
    assert person is not None
    assert person.facing_deg == pytest.approx(facing_deg, abs=2.0)


def test_the_collaborating_hand_is_the_one_asked_for() -> None:
    skeleton = standing(1.5, 0.0, 180.0)
    right = person_of(skeleton, hand="right")
    left = person_of(skeleton, hand="left")
    assert right is not None and left is not None
    np.testing.assert_array_equal(right.hand_m, skeleton.positions[Joint.HAND_RIGHT])
    np.testing.assert_array_equal(left.hand_m, skeleton.positions[Joint.HAND_LEFT])
    assert right.seen_within(1.4, 0.5) and not right.seen_within(1.6, 0.5)


def test_nobody_tracked_is_no_person_and_other_frames_are_refused() -> None:
    skeleton = standing(1.5, 0.0, 180.0)
    untracked = Skeleton(
        t=0.0, positions=skeleton.positions, confidence=np.zeros(20), tracked=False, frame="world"
    )
    assert person_of(untracked) is None
    with pytest.raises(ValueError, match="frame 'world'"):
        person_of(skeleton.transformed(np.eye(4), "camera"))
