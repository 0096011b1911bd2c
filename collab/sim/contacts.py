"""Scripted contacts: force profiles at points of links, applied to the cell, with ground truth."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from collab.sim.cell import SimulatedCell
from collab.sim.truth import ContactTruth
from perception.errors import CollabError
from perception.robot import RobotModel

FloatArray = np.ndarray


@dataclass(frozen=True, kw_only=True)
class ScriptedContact:
    """A force at a point of a link, fixed in direction in W, with a smooth profile in time.

    Magnitude: a raised-cosine rise from 0 at onset_s to the peak over rise_s, the peak for
    hold_s, a raised-cosine fall over fall_s, then nothing.
    """

    link: str
    point_link_m: tuple[float, float, float]  # [m] in the link's frame
    force_world_n: tuple[float, float, float]  # [N] the peak force on the robot, in W
    onset_s: float  # [s] the force starts rising
    rise_s: float = 0.005  # [s]
    hold_s: float = 0.3  # [s]
    fall_s: float = 0.02  # [s]

    def __post_init__(self) -> None:
        for name in ("onset_s", "rise_s", "hold_s", "fall_s"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0):
                raise CollabError(f"scripted contact {name} must be >= 0 [s], got {value}")

    @property
    def peak_end_s(self) -> float:
        """[s] the end of the hold at the peak."""
        return self.onset_s + self.rise_s + self.hold_s

    @property
    def end_s(self) -> float:
        """[s] from here on the force is zero."""
        return self.peak_end_s + self.fall_s

    def scale(self, t: float) -> float:
        """[-] the fraction of the peak force at time t [s]."""
        since = t - self.onset_s
        if since < 0 or t >= self.end_s:
            return 0.0
        if since < self.rise_s:
            return 0.5 - 0.5 * math.cos(math.pi * since / self.rise_s)
        if t < self.peak_end_s:
            return 1.0
        return 0.5 + 0.5 * math.cos(math.pi * (t - self.peak_end_s) / self.fall_s)


class ScriptedContacts:
    """Applies scripted contacts to a simulated cell and reports their ground truth."""

    def __init__(self, *, robot: RobotModel, contacts: Sequence[ScriptedContact]) -> None:
        self.robot = robot
        self.contacts = tuple(contacts)

    def at(self, t: float, q: FloatArray) -> tuple[ContactTruth, ...]:
        """The contacts acting at time t [s] with the arm at q [rad]."""
        truths = []
        for contact in self.contacts:
            scale = contact.scale(t)
            if scale == 0.0:
                continue
            T = self.robot.link_pose(q, contact.link)
            truths.append(
                ContactTruth(
                    link=contact.link,
                    point_link_m=contact.point_link_m,
                    point_world_m=T[:3, :3] @ np.array(contact.point_link_m) + T[:3, 3],
                    force_world_n=scale * np.array(contact.force_world_n),
                )
            )
        return tuple(truths)

    def apply(self, cell: SimulatedCell, t: float) -> tuple[ContactTruth, ...]:
        """Set the cell's scripted forces (replacing them) for the step at t [s]."""
        truths = self.at(t, cell.arm.q)
        cell.scripted_forces = tuple(truth.point_force() for truth in truths)
        cell.scripted_truth = truths
        return truths
