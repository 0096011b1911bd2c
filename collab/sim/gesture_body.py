"""A kinematic person for generated gestures: Kinect-like joints from a height, a place, arm goals.

The body is standing, its proportions those the Kinect v1 tracker reports for adults (torso hip
centre to shoulder centre 0.24 H, shoulder width 0.19 H, upper arm 0.15 H, forearm 0.13 H), scaled
by the height H. Each arm reaches for a wrist goal given in the body frame (x forward, y left,
z up; origin on the floor between the feet) with an elbow pole (where the elbow points), solved
in closed form as a two-link arm; the hand joint continues the forearm.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from perception.skeleton import N_JOINTS, Joint

FloatArray = np.ndarray


@dataclass(frozen=True, kw_only=True)
class Person:
    """Who is gesturing and where."""

    height_m: float = 1.75  # [m]
    position_m: tuple[float, float] = (1.3, 0.0)  # [m] on the floor, world x, y
    yaw_rad: float = math.pi  # [rad] facing direction about z; pi faces the robot at the origin
    floor_z_m: float = -0.75  # [m] the floor in W (the table top is z = 0)

    def __post_init__(self) -> None:
        if not 0.5 <= self.height_m <= 2.5:
            raise ValueError("height_m must be in [0.5, 2.5] [m]")

    @property
    def upper_arm_m(self) -> float:
        return 0.15 * self.height_m

    @property
    def forearm_m(self) -> float:
        return 0.13 * self.height_m

    @property
    def hand_m(self) -> float:
        return 0.05 * self.height_m

    @property
    def reach_m(self) -> float:
        return self.upper_arm_m + self.forearm_m

    def shoulder(self, side: str) -> FloatArray:
        return np.asarray(
            self.rest_pose()[Joint.SHOULDER_LEFT if side == "left" else Joint.SHOULDER_RIGHT]
        )

    def rest_pose(self) -> FloatArray:
        """(20, 3) joint positions in the body frame, arms hanging [m]."""
        h = self.height_m
        p = np.zeros((N_JOINTS, 3))
        p[Joint.HIP_CENTER] = (0.0, 0.0, 0.57 * h)
        p[Joint.SPINE] = (0.0, 0.0, 0.63 * h)
        p[Joint.SHOULDER_CENTER] = (0.0, 0.0, 0.81 * h)
        p[Joint.HEAD] = (0.0, 0.0, 0.90 * h)
        for side, y in (("LEFT", 1.0), ("RIGHT", -1.0)):
            shoulder = np.array([0.0, y * 0.095 * h, 0.79 * h])
            p[Joint[f"SHOULDER_{side}"]] = shoulder
            p[Joint[f"ELBOW_{side}"]] = shoulder - (0.0, 0.0, self.upper_arm_m)
            p[Joint[f"WRIST_{side}"]] = shoulder - (0.0, 0.0, self.reach_m)
            p[Joint[f"HAND_{side}"]] = shoulder - (0.0, 0.0, self.reach_m + self.hand_m)
            p[Joint[f"HIP_{side}"]] = (0.0, y * 0.06 * h, 0.53 * h)
            p[Joint[f"KNEE_{side}"]] = (0.0, y * 0.06 * h, 0.285 * h)
            p[Joint[f"ANKLE_{side}"]] = (0.0, y * 0.06 * h, 0.04 * h)
            p[Joint[f"FOOT_{side}"]] = (0.06 * h, y * 0.06 * h, 0.0)
        return p

    def T_world_body(self, position_m: tuple[float, float] | None = None) -> FloatArray:
        """Body frame -> world (4x4), at `position_m` if given (for a person who walks)."""
        x, y = self.position_m if position_m is None else position_m
        c, s = math.cos(self.yaw_rad), math.sin(self.yaw_rad)
        T = np.eye(4)
        T[:3, :3] = ((c, -s, 0.0), (s, c, 0.0), (0.0, 0.0, 1.0))
        T[:3, 3] = (x, y, self.floor_z_m)
        return T


def solve_arm(
    shoulder: FloatArray,
    wrist_goal: FloatArray,
    pole: FloatArray,
    upper_m: float,
    fore_m: float,
    hand_m: float,
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """(elbow, wrist, hand) of a two-link arm reaching for wrist_goal, the elbow towards pole.

    A goal out of reach is moved onto the reach sphere (the arm straight, aimed at it).
    """
    d = wrist_goal - shoulder
    dist = float(np.linalg.norm(d))
    u = d / dist if dist > 1e-9 else np.array([0.0, 0.0, -1.0])
    dist = min(max(dist, abs(upper_m - fore_m) + 1e-6), upper_m + fore_m)
    along = (upper_m**2 - fore_m**2 + dist**2) / (2.0 * dist)
    radial = math.sqrt(max(upper_m**2 - along**2, 0.0))
    side = pole - (pole @ u) * u
    norm = float(np.linalg.norm(side))
    if norm < 1e-9:  # pole along the arm: any perpendicular will do
        side = np.cross(u, (1.0, 0.0, 0.0) if abs(u[0]) < 0.9 else (0.0, 1.0, 0.0))
        norm = float(np.linalg.norm(side))
    elbow = shoulder + along * u + radial * side / norm
    wrist = shoulder + dist * u
    forearm = (wrist - elbow) / fore_m
    return elbow, wrist, wrist + hand_m * forearm


def pose_joints(
    person: Person,
    goals: dict[str, tuple[FloatArray, FloatArray]],  # side -> (wrist goal, elbow pole), body
) -> FloatArray:
    """(20, 3) joints in the body frame with each arm reaching for its goal."""
    p = person.rest_pose()
    for side, (goal, pole) in goals.items():
        s = "LEFT" if side == "left" else "RIGHT"
        elbow, wrist, hand = solve_arm(
            p[Joint[f"SHOULDER_{s}"]],
            goal,
            pole,
            person.upper_arm_m,
            person.forearm_m,
            person.hand_m,
        )
        p[Joint[f"ELBOW_{s}"]], p[Joint[f"WRIST_{s}"]], p[Joint[f"HAND_{s}"]] = elbow, wrist, hand
    return p
