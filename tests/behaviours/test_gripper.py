"""The gripper: the task grasps and lets go at its grip waypoints; a handover empties it, and
the next grasp of the task fills it again (it had stayed empty for the rest of the session)."""

from __future__ import annotations

import numpy as np
import pytest

from behaviours.command import JointReference
from behaviours.contactless import Contactless, ContactlessCommand
from behaviours.gripper import Gripper
from behaviours.percepts import Percepts
from behaviours.pick_and_place import PickAndPlace, Waypoint
from perception.person import PersonPercept
from perception.robot import JointState

PICK = (0.5, -0.35, 0.15)
PLACE = (0.5, 0.35, 0.15)


def at(position: tuple[float, float, float]) -> np.ndarray:
    pose = np.eye(4)
    pose[:3, 3] = position
    return pose


def percepts(tool: tuple[float, float, float]) -> Percepts:
    zeros = np.zeros(7)
    person = PersonPercept(
        t=0.0, hip_m=np.array([1.2, 0.0, -0.2]), forward=np.array([-1.0, 0.0, 0.0]),
        left=np.array([0.0, -1.0, 0.0]), hand_m=np.array([0.75, -0.1, 0.3]),
        other_hand_m=np.array([1.2, 0.2, -0.1]), distance_m=1.2, facing_deg=0.0,
    )  # fmt: skip
    return Percepts(
        t=0.0, joints=JointState(q=zeros, dq=zeros, tau=zeros),
        reference=JointReference(q=zeros, dq=zeros, ddq=zeros), tool_pose=at(tool), person=person,
    )  # fmt: skip


def test_the_task_grasps_and_lets_go_and_a_handover_waits_for_its_next_grasp() -> None:
    task = PickAndPlace(
        waypoints=(
            Waypoint(name="pick", position_m=PICK, dwell_s=0.4, grip="close"),
            Waypoint(name="place", position_m=PLACE, dwell_s=0.4, grip="open"),
        )
    )
    contactless = Contactless(gripper=task.gripper)
    assert not contactless.holding  # nothing grasped yet
    task.update(0.0, at(PICK))  # reached: the dwell, then the grasp
    assert not contactless.holding
    task.update(0.5, at(PICK))
    assert contactless.holding
    contactless.command(ContactlessCommand(name="handover"), percepts(PICK))
    contactless.command(ContactlessCommand(name="taken", felt=True), percepts(PICK))
    assert not task.gripper.holding  # handed over
    contactless.command(ContactlessCommand(name="handover"), percepts(PICK))
    assert contactless.events[-1] == "handover: holding nothing, staying"
    task.update(1.0, at(PLACE))
    task.update(1.5, at(PLACE))  # let go where it had nothing: still empty
    task.update(2.0, at(PICK))
    task.update(2.5, at(PICK))
    assert contactless.holding  # the next grasp


def test_a_task_that_says_nothing_of_the_gripper_holds_an_object_throughout() -> None:
    task = PickAndPlace(waypoints=(Waypoint(name="a", position_m=PICK),))
    assert task.gripper.holding


def test_a_grip_other_than_close_or_open_is_refused() -> None:
    with pytest.raises(ValueError, match="grip 'shut'"):
        Waypoint(name="a", position_m=PICK, grip="shut")


def test_a_grasp_left_for_another_mode_happens_at_the_pick_not_where_the_tool_is() -> None:
    """Collaboration began during the dwell at the pick: back in coexistence, the task goes to
    the pick again, and grasps there."""
    task = PickAndPlace(
        waypoints=(
            Waypoint(name="pick", position_m=PICK, dwell_s=0.4, grip="close"),
            Waypoint(name="place", position_m=PLACE, dwell_s=0.4, grip="open"),
        )
    )
    task.update(0.0, at(PICK))  # dwelling at the pick, then the mode changed
    task.reenter()
    task.update(8.0, at((0.45, 0.0, 0.4)))  # back, the tool at the ready pose
    assert not task.gripper.holding and task.goal.name == "pick"
    task.update(9.0, at(PICK))
    task.update(9.5, at(PICK))
    assert task.gripper.holding


def test_put_it_there_with_nothing_held_only_goes_above_the_place() -> None:
    contactless = Contactless(gripper=Gripper(holding=False))
    contactless.command(ContactlessCommand(name="place", target_m=(0.5, 0.2, 0.0)), percepts(PICK))
    assert contactless.events[0] == "place: holding nothing, only going above it"
    assert contactless.state.value == "going"
