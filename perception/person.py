"""The person as the robot sees them: where they stand, which way they face, where their hands are.

From a tracked skeleton in W (z up, the robot's base at the origin): the hips' horizontal
distance to the base, the facing direction (the horizontal normal of the shoulder line, forward
= up x (right shoulder - left shoulder)), the angle between it and the direction to the base, and
the hands. Pure; the mode guards and the contactless behaviours read it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from perception.skeleton import Joint, Skeleton

FloatArray = np.ndarray

_UP = np.array([0.0, 0.0, 1.0])


@dataclass(frozen=True, kw_only=True)
class PersonPercept:
    """The latest tracked person, in W."""

    t: float  # [s] when the skeleton was taken
    hip_m: FloatArray  # [m] (3,) the hip centre
    forward: FloatArray  # (3,) unit, horizontal: the way the person faces
    left: FloatArray  # (3,) unit, horizontal: the person's left
    hand_m: FloatArray  # [m] (3,) the collaborating hand
    other_hand_m: FloatArray  # [m] (3,) the other hand
    distance_m: float  # [m] horizontal, hips to the robot's base
    facing_deg: float  # [deg] between `forward` and the direction from the hips to the base

    def seen_within(self, t: float, max_age_s: float) -> bool:
        """Whether this percept is at most `max_age_s` old at time t [s]."""
        return t - self.t <= max_age_s


def person_of(
    skeleton: Skeleton,
    *,
    hand: str = "right",
    base_m: tuple[float, float] = (0.0, 0.0),  # [m] the robot base on the floor plane, in W
) -> PersonPercept | None:
    """The person of a tracked skeleton in W; None when nobody is tracked."""
    if skeleton.frame != "world":
        raise ValueError(f"person_of needs a skeleton in W (frame 'world'), got {skeleton.frame!r}")
    if not skeleton.tracked:
        return None
    p = skeleton.positions
    hip = np.asarray(p[Joint.HIP_CENTER], dtype=float)
    across = p[Joint.SHOULDER_RIGHT] - p[Joint.SHOULDER_LEFT]
    forward = np.cross(_UP, across)
    forward[2] = 0.0
    norm = float(np.linalg.norm(forward))
    forward = forward / norm if norm > 1e-9 else np.array([1.0, 0.0, 0.0])
    left = np.cross(_UP, forward)
    to_base = np.array([base_m[0] - hip[0], base_m[1] - hip[1], 0.0])
    distance = float(np.linalg.norm(to_base))
    if distance > 1e-9:
        cos = float(np.clip(forward @ to_base / distance, -1.0, 1.0))
        facing = math.degrees(math.acos(cos))
    else:
        facing = 0.0
    right = hand == "right"
    return PersonPercept(
        t=skeleton.t,
        hip_m=hip,
        forward=forward,
        left=left,
        hand_m=np.asarray(p[Joint.HAND_RIGHT if right else Joint.HAND_LEFT], dtype=float),
        other_hand_m=np.asarray(p[Joint.HAND_LEFT if right else Joint.HAND_RIGHT], dtype=float),
        distance_m=distance,
        facing_deg=facing,
    )
