"""Coexistence: the robot does its own task while a person may share the cell."""

from __future__ import annotations

import numpy as np

from behaviours.command import TaskCommand
from behaviours.percepts import Percepts
from behaviours.pick_and_place import PickAndPlace

FloatArray = np.ndarray


class Coexistence:
    """Runs the pick-and-place task; the safety filter keeps it away from people."""

    name = "coexistence"

    def __init__(self, *, task: PickAndPlace, posture: FloatArray) -> None:
        self.task = task
        self.posture = np.array(posture, dtype=float)

    def initialise(self, percepts: Percepts) -> None:
        pass

    def update(self, percepts: Percepts) -> TaskCommand:
        command = self.task.update(percepts.t, percepts.tool_pose)
        return TaskCommand(tool_twist=command.tool_twist, posture=self.posture)

    def terminate(self) -> None:
        pass
