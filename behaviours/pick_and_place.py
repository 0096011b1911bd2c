"""The robot's own task: a pick-and-place cycle through waypoints above the table."""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass

import numpy as np

from behaviours.approach import TOOL_DOWN, approach_velocity, hold_orientation
from behaviours.command import TaskCommand
from behaviours.gripper import GRIPS, Gripper

FloatArray = np.ndarray

__all__ = ["TOOL_DOWN", "PickAndPlace", "Waypoint"]


@dataclass(frozen=True, kw_only=True)
class Waypoint:
    name: str
    position_m: tuple[float, float, float]  # [m] tool position in W
    dwell_s: float = 0.0  # [s] time to stay once reached (a grasp, a release)
    grip: str = ""  # "close" (a grasp) or "open" (a release) at the end of the dwell; "": none

    def __post_init__(self) -> None:
        if self.grip not in ("", *GRIPS):
            raise ValueError(f"waypoint {self.name}: grip {self.grip!r}: valid: {GRIPS} or ''")


class Phase(enum.Enum):
    MOVING = "moving"
    DWELLING = "dwelling"


class PickAndPlace:
    """Moves the tool through the waypoints in order, round and round.

    The tool velocity is a proportional law saturated at the cruise speed,
    v = e min(k, speed / |e|) with k = speed / slow_radius, so the tool cruises at `speed` and
    slows down within `slow_radius` of a waypoint; the orientation is held by w = k_R log(R_d R^T).
    One cycle is counted each time the last waypoint's dwell ends. The gripper closes or opens
    as a waypoint's `grip` says when its dwell ends; with no waypoint that grips, the task says
    nothing of the gripper (it holds an object throughout), else it starts empty.
    """

    def __init__(
        self,
        *,
        waypoints: tuple[Waypoint, ...],
        speed_m_s: float = 0.3,  # [m/s] cruise speed of the tool
        slow_radius_m: float = 0.08,  # [m] where the tool starts slowing down
        tolerance_m: float = 0.005,  # [m] a waypoint counts as reached within this
        orientation_gain: float = 2.0,  # [1/s]
        orientation: FloatArray = TOOL_DOWN,
        gripper: Gripper | None = None,  # shared with the contactless behaviour
    ) -> None:
        if not waypoints:
            raise ValueError("a pick-and-place task needs at least one waypoint")
        self.waypoints = waypoints
        self.speed_m_s = speed_m_s
        self.slow_radius_m = slow_radius_m
        self.tolerance_m = tolerance_m
        self.orientation_gain = orientation_gain
        self.orientation = np.array(orientation, dtype=float)
        self.index = 0
        self.phase = Phase.MOVING
        self.cycles = 0
        self._dwell_until = 0.0
        self.events: list[str] = []  # what happened since the caller last emptied it
        grips = any(w.grip for w in waypoints)
        self.gripper = gripper if gripper is not None else Gripper(holding=not grips)

    def reenter(self) -> None:
        """The task resumes after another behaviour moved the tool: a dwell under way is over,
        and the waypoint must be reached again (its grip happens there, not where the tool is:
        a grasp left at the pick had closed the gripper at the ready pose)."""
        self.phase = Phase.MOVING

    @property
    def goal(self) -> Waypoint:
        return self.waypoints[self.index]

    @property
    def progress(self) -> float:
        """Cycles done, counting the waypoints of the cycle under way as fractions of one."""
        return self.cycles + self.index / len(self.waypoints)

    def error(self, tool_pose: FloatArray) -> FloatArray:
        """[m] from the tool to the current goal, in W."""
        error: FloatArray = np.asarray(self.goal.position_m) - tool_pose[:3, 3]
        return error

    def update(self, t: float, tool_pose: FloatArray) -> TaskCommand:
        e = self.error(tool_pose)
        distance = math.sqrt(float(e @ e))
        if self.phase is Phase.MOVING and distance < self.tolerance_m:
            self.phase = Phase.DWELLING
            self._dwell_until = t + self.goal.dwell_s
            self.events.append(f"reached {self.goal.name}")
        if self.phase is Phase.DWELLING and t >= self._dwell_until:
            if self.goal.grip:
                self.gripper.holding = self.goal.grip == "close"
            self.index = (self.index + 1) % len(self.waypoints)
            self.phase = Phase.MOVING
            if self.index == 0:
                self.cycles += 1
                self.events.append(f"cycle {self.cycles} done")
            e = self.error(tool_pose)
        linear = approach_velocity(e, speed_m_s=self.speed_m_s, slow_radius_m=self.slow_radius_m)
        angular = hold_orientation(
            self.orientation, tool_pose[:3, :3], gain_1_s=self.orientation_gain
        )
        return TaskCommand(tool_twist=np.concatenate([linear, angular]))
