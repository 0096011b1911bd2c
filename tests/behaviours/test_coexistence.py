"""Coexistence: the task goes on, waits while the person blocks the goal, resumes by itself."""

from __future__ import annotations

import numpy as np

from behaviours.coexistence import Coexistence
from behaviours.command import JointReference
from behaviours.percepts import Percepts
from behaviours.pick_and_place import PickAndPlace, Waypoint
from collab.benchmarks.scenes import hand_near_tool
from perception.depth_perception import DepthPerception
from perception.robot import JointState


def test_a_hand_on_the_goal_makes_the_robot_wait_and_it_resumes_when_the_hand_goes() -> None:
    scene = hand_near_tool(0)
    assert scene.cell.camera is not None
    perception = DepthPerception(
        camera=scene.cell.camera.camera, robot=scene.robot, background=scene.background
    )
    goal = np.array([0.5, 0.35, 0.15])
    task = PickAndPlace(waypoints=(Waypoint(name="place", position_m=(0.5, 0.35, 0.15)),))
    behaviour = Coexistence(task=task, posture=scene.q, tool_radius_m=0.05)
    zeros = np.zeros(7)
    tool_pose = scene.robot.tool_pose(scene.q)

    def step(t: float, hand: np.ndarray | None) -> np.ndarray:
        if hand is None:  # the person has gone
            assert scene.cell.camera is not None
            frame = scene.cell.camera.capture(t, scene.cell.moving_primitives(None))
        else:
            frame, _ = scene.frame(hand, t=t)
        percepts = Percepts(
            t=t, joints=JointState(q=scene.q, dq=zeros, tau=zeros),
            reference=JointReference(q=scene.q, dq=zeros, ddq=zeros), tool_pose=tool_pose,
            depth=perception.update(frame, scene.q),
        )  # fmt: skip
        return behaviour.update(percepts).tool_twist

    moving = step(0.0, None)  # nobody near: the task moves
    assert np.linalg.norm(moving[:3]) > 0.1 and not behaviour.waiting
    t = 0.0
    for _ in range(5):  # the hand on the goal
        t += 1 / 30
        twist = step(t, goal + np.array([0.05, 0.0, 0.06]))
    assert behaviour.waiting and np.all(twist == 0)
    assert any(e.startswith("waiting: place blocked") for e in task.events)
    for _ in range(10):  # gone, but not yet for long enough
        t += 1 / 30
        step(t, None)
    assert behaviour.waiting
    for _ in range(15):
        t += 1 / 30
        twist = step(t, None)
    assert not behaviour.waiting and np.linalg.norm(twist[:3]) > 0.1
    assert any(e.startswith("resuming: place clear") for e in task.events)
