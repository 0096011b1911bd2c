"""Coexistence: the robot does its own task while a person may share the cell.

The pick-and-place cycle goes on; the safety filter keeps the robot away from the person. When
the person blocks the goal the tool is heading to (the goal's depth-space distance to the
obstacles is below `block_m`), the robot waits: its task asks for no motion, so only the
repulsion moves it, keeping it at a safe distance. It resumes by itself once the goal has been
clear (beyond `clear_m`) for `clear_s`.
"""

from __future__ import annotations

import numpy as np

from behaviours.command import TaskCommand
from behaviours.percepts import Percepts
from behaviours.pick_and_place import PickAndPlace

FloatArray = np.ndarray


class Coexistence:
    name = "coexistence"

    def __init__(
        self,
        *,
        task: PickAndPlace,
        posture: FloatArray,  # [rad]
        tool_radius_m: float = 0.05,  # [m] the tool's size around the goal point
        block_m: float = 0.12,  # [m] a goal nearer than this to an obstacle is blocked
        clear_m: float = 0.18,  # [m] and clear again beyond this
        clear_s: float = 0.5,  # [s] for this long
        wait_for_blocked_goal: bool = True,  # off: go on whatever (the no-avoidance baseline)
    ) -> None:
        self.wait_for_blocked_goal = wait_for_blocked_goal
        self.task = task
        self.posture = np.array(posture, dtype=float)
        self.tool_radius_m = tool_radius_m
        self.block_m = block_m
        self.clear_m = clear_m
        self.clear_s = clear_s
        self.waiting = False
        self._clear_since: float | None = None
        self._last_frame_t: float | None = None

    def initialise(self, percepts: Percepts) -> None:
        self.waiting = False
        self._clear_since = None
        self.task.reenter()

    def update(self, percepts: Percepts) -> TaskCommand:
        self._watch_goal(percepts)
        if self.waiting:
            return TaskCommand(tool_twist=np.zeros(6), posture=self.posture)
        command = self.task.update(percepts.t, percepts.tool_pose)
        return TaskCommand(tool_twist=command.tool_twist, posture=self.posture)

    def terminate(self) -> None:
        self.waiting = False

    def _watch_goal(self, percepts: Percepts) -> None:
        depth = percepts.depth
        if not self.wait_for_blocked_goal or depth is None or depth.t == self._last_frame_t:
            return
        self._last_frame_t = depth.t
        goal = np.array(self.task.goal.position_m)
        distance = float(depth.distance_of(goal[None], np.array([self.tool_radius_m]))[0])
        if not self.waiting and distance < self.block_m:
            self.waiting = True
            self._clear_since = None
            self.task.events.append(f"waiting: {self.task.goal.name} blocked ({distance:.2f} m)")
        elif self.waiting:
            if distance <= self.clear_m:
                self._clear_since = None
            elif self._clear_since is None:
                self._clear_since = percepts.t
            elif percepts.t - self._clear_since >= self.clear_s:
                self.waiting = False
                self.task.events.append(f"resuming: {self.task.goal.name} clear ({distance:.2f} m)")
