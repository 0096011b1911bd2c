"""What a gesture means when the robot is busy with the hand: reaching, not a command."""

from __future__ import annotations

import numpy as np
import pytest

from behaviours.command import JointReference
from behaviours.contactless import Contactless, ContactlessCommand
from behaviours.percepts import Percepts
from collab.config import CollaborationConfig
from collab.decisions import Decisions
from perception.person import PersonPercept
from perception.robot import JointState, RobotModel

Q0 = np.radians([0.0, -30.0, 0.0, 80.0, 0.0, -70.0, 0.0])


def percepts(robot: RobotModel, hand: tuple[float, float, float]) -> Percepts:
    """The arm at Q0, a person at x = 1.2 m facing it, the right hand at `hand` [m]."""
    zeros = np.zeros(7)
    person = PersonPercept(
        t=0.0, hip_m=np.array([1.2, 0.0, -0.2]), forward=np.array([-1.0, 0.0, 0.0]),
        left=np.array([0.0, -1.0, 0.0]), hand_m=np.array(hand),
        other_hand_m=np.array([1.2, 0.2, -0.1]), distance_m=1.2, facing_deg=0.0,
    )  # fmt: skip
    return Percepts(
        t=0.0,
        joints=JointState(q=Q0, dq=zeros, tau=zeros),
        reference=JointReference(q=Q0, dq=zeros, ddq=zeros),
        tool_pose=robot.tool_pose(Q0),
        person=person,
    )


@pytest.mark.parametrize("gesture", ["point", "handover", "wave"])
def test_a_hand_held_out_during_a_handover_is_reaching_for_the_object(gesture: str) -> None:
    robot = RobotModel.default()
    decisions = Decisions(collaboration=CollaborationConfig())
    seen = percepts(robot, (0.9, 0.1, -0.15))  # a hand far from the tool, low
    contactless = Contactless()
    assert decisions.ignore_gesture(gesture, seen, contactless) is None  # idle: a command
    contactless.command(ContactlessCommand(name="handover"), seen)  # waits for the hand
    assert contactless.handing_over
    why = decisions.ignore_gesture(gesture, seen, contactless)
    assert why is not None and "handing over" in why
    assert decisions.ignore_gesture("stop", seen, contactless) is None  # not a reaching gesture


def test_an_enrolled_gesture_asking_for_a_handover_does_not_restart_one() -> None:
    robot = RobotModel.default()
    collaboration = CollaborationConfig(
        gesture_templates="enrolled.json", gesture_commands=("offer=handover", "circle=follow")
    )
    decisions = Decisions(collaboration=collaboration)
    seen = percepts(robot, (0.9, 0.1, -0.15))
    contactless = Contactless()
    contactless.command(ContactlessCommand(name="handover"), seen)
    why = decisions.ignore_gesture("offer", seen, contactless)
    assert why == "the robot is handing over already"
    assert decisions.ignore_gesture("circle", seen, contactless) is None  # follow: a command
