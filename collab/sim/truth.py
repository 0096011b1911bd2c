"""Ground truth of the simulated cell: what the simulator knows and the robot does not."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from collab.sim.arm import PointForce

FloatArray = np.ndarray


@dataclass(frozen=True, kw_only=True)
class ContactTruth:
    """One contact force acting on the arm at one instant: what the simulator applies.

    The ground-truth type of every simulated contact, scripted or from the person's body.
    """

    link: str
    point_link_m: tuple[float, float, float]  # [m] in the link's frame
    point_world_m: FloatArray  # [m] (3,) the same point in W
    force_world_n: FloatArray  # [N] (3,) the force on the robot, in W
    part: str = ""  # the body part pushing ("" for a scripted contact)

    def point_force(self) -> PointForce:
        """The force as the simulated arm takes it."""
        fx, fy, fz = (float(v) for v in self.force_world_n)
        return PointForce(
            link=self.link, point_link_m=self.point_link_m, force_world_n=(fx, fy, fz)
        )


@dataclass(kw_only=True)
class GroundTruth:
    """The cell's truth at the last tick, and over the run."""

    distance_m: float = math.inf  # least robot-body surface distance now (< 0: overlap)
    cp_distance_m: FloatArray = field(default_factory=lambda: np.full(0, math.inf))
    contacts: tuple[ContactTruth, ...] = ()  # every contact force on the arm now
    # the person's true joints (20, 3) and body capsules (17, 7) in W: now at every camera or
    # tracker frame and wherever the person is near the arm, else as of the last body-rate step
    person_joints: FloatArray | None = None
    person_capsules: FloatArray | None = None
    min_distance_m: float = math.inf  # over the run
    collision_ticks: int = 0  # ticks with any robot-person contact
    depth_frames: int = 0
