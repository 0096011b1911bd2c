"""Body features for gestures: the body frame, the body's size, each arm's pose and hand speed.

The recognizer reads skeletons in a z-up frame. Every feature is measured in the person's own
frame (origin at the shoulders, up = z, forward = the horizontal normal of the shoulder and hip
lines) and divided by the person's size, so it does not change with where the person stands,
which way they face or how tall they are. The size is the torso length (hip centre to shoulder
centre, about 0.25 of body height), low-pass filtered over the frames seen so far.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from perception.skeleton import Joint, Skeleton

FloatArray = np.ndarray

_BODY_JOINTS = (
    Joint.HIP_CENTER,
    Joint.SHOULDER_CENTER,
    Joint.HEAD,
    Joint.SHOULDER_LEFT,
    Joint.SHOULDER_RIGHT,
    Joint.HIP_LEFT,
    Joint.HIP_RIGHT,
)
_ACROSS_JOINTS = (Joint.SHOULDER_LEFT, Joint.SHOULDER_RIGHT, Joint.HIP_LEFT, Joint.HIP_RIGHT)
_ARM_JOINTS = {
    "left": (Joint.SHOULDER_LEFT, Joint.ELBOW_LEFT, Joint.WRIST_LEFT, Joint.HAND_LEFT),
    "right": (Joint.SHOULDER_RIGHT, Joint.ELBOW_RIGHT, Joint.WRIST_RIGHT, Joint.HAND_RIGHT),
}


@dataclass(frozen=True, kw_only=True)
class BodyConfig:
    """How the body features are measured."""

    min_confidence: float = 0.5  # [-] a joint below this counts as not seen
    size_time_constant_s: float = 2.0  # [s] low-pass of the body size and arm lengths
    speed_time_constant_s: float = 0.08  # [s] low-pass of the hand velocities
    max_gap_s: float = 0.3  # [s] a longer dropout restarts the speed filters

    def __post_init__(self) -> None:
        if not 0.0 <= self.min_confidence <= 1.0:
            raise ValueError("min_confidence must be in [0, 1]")
        if self.size_time_constant_s <= 0 or self.speed_time_constant_s <= 0:
            raise ValueError("time constants must be > 0 [s]")
        if self.max_gap_s <= 0:
            raise ValueError("max_gap_s must be > 0 [s]")


class ArmFeatures(NamedTuple):
    """One arm at one frame; lengths divided by the body size."""

    valid: bool  # the arm's joints are seen
    hand: FloatArray  # [m] (3,) hand position in the skeleton's frame
    shoulder: FloatArray  # [m] (3,)
    up: float  # [-] hand height above the head
    above_shoulder: float  # [-] hand height above the shoulder
    to_head: float  # [-] hand-head distance
    ahead_of_head: float  # [-] hand ahead of the head, along the body's forward direction
    forward: float  # [-] hand ahead of the shoulder, along the body's forward direction
    outward: float  # [-] hand out from the shoulder, away from the body's midline
    extension: float  # [-] shoulder-wrist distance / (upper arm + forearm): 1 = straight arm
    elbow_up: float  # [-] elbow height above the shoulder
    speed: float  # [1/s] hand speed (of the low-pass filtered velocity)
    rise: float  # [1/s] hand's vertical velocity (up > 0), low-pass filtered


class BodyFeatures(NamedTuple):
    """The body at one frame."""

    t: float  # [s]
    valid: bool  # tracked, and the torso, head and shoulders are seen
    size: float  # [m] torso length (filtered)
    forward: FloatArray  # (3,) unit horizontal vector the person faces
    head: FloatArray  # [m] (3,)
    left: ArmFeatures
    right: ArmFeatures


_NAN3 = np.full(3, np.nan)
_NAN3.setflags(write=False)
_NO_ARM = ArmFeatures(False, _NAN3, _NAN3, *(math.nan,) * 10)


class BodyTracker:
    """Turns skeletons into body features; keeps the filtered size, arm lengths and speeds."""

    def __init__(self, config: BodyConfig | None = None) -> None:
        self.config = config or BodyConfig()
        self.reset()

    def reset(self) -> None:
        self._size = math.nan  # [m]
        self._reach = {"left": math.nan, "right": math.nan}  # [m] upper arm + forearm
        self._last_hand: dict[str, list[float] | None] = {"left": None, "right": None}  # [m]
        self._last_t = {"left": -math.inf, "right": -math.inf}  # [s]
        self._velocity: dict[str, list[float] | None] = {"left": None, "right": None}  # [m/s]
        self._last_body_t = -math.inf  # [s]

    def update(self, skeleton: Skeleton) -> BodyFeatures:
        # Plain floats rather than numpy: a frame is 20 small vectors, where numpy's per-call
        # overhead dominates (this made the whole recognizer about 2.5 times faster).
        cfg = self.config
        t = skeleton.t
        seen = [c >= cfg.min_confidence for c in skeleton.confidence.tolist()]
        if not skeleton.tracked or not all(seen[j] for j in _BODY_JOINTS):
            return BodyFeatures(t, False, self._size, _NAN3, _NAN3, _NO_ARM, _NO_ARM)
        q = skeleton.positions.tolist()
        hip, neck, head = q[Joint.HIP_CENTER], q[Joint.SHOULDER_CENTER], q[Joint.HEAD]
        torso = _distance(neck, hip)
        if torso < 1e-3:
            return BodyFeatures(t, False, self._size, _NAN3, _NAN3, _NO_ARM, _NO_ARM)
        dt = t - self._last_body_t
        self._size = _low_pass(self._size, torso, dt, cfg.size_time_constant_s)
        self._last_body_t = t
        sl, sr, hl, hr = (q[j] for j in _ACROSS_JOINTS)
        across_x = sl[0] - sr[0] + hl[0] - hr[0]
        across_y = sl[1] - sr[1] + hl[1] - hr[1]
        # forward = across x up, made horizontal; left = up x forward
        norm = math.hypot(across_x, across_y)
        fx, fy = (across_y / norm, -across_x / norm) if norm > 1e-6 else (1.0, 0.0)
        size = self._size
        positions = skeleton.positions
        left = self._arm("left", q, positions, seen, t, head, (fx, fy), (-fy, fx), size)
        right = self._arm("right", q, positions, seen, t, head, (fx, fy), (fy, -fx), size)
        forward = np.array([fx, fy, 0.0])
        return BodyFeatures(t, True, size, forward, positions[Joint.HEAD], left, right)

    def _arm(
        self,
        side: str,
        q: list[list[float]],
        positions: FloatArray,
        seen: list[bool],
        t: float,
        head: list[float],
        forward: tuple[float, float],
        outward: tuple[float, float],
        size: float,
    ) -> ArmFeatures:
        cfg = self.config
        s_j, e_j, w_j, h_j = _ARM_JOINTS[side]
        if not (seen[e_j] and seen[w_j] and seen[h_j]):
            self._last_hand[side] = None
            return _NO_ARM
        shoulder, elbow, wrist, hand = q[s_j], q[e_j], q[w_j], q[h_j]
        reach = _distance(elbow, shoulder) + _distance(wrist, elbow)
        dt = t - self._last_t[side]
        self._reach[side] = _low_pass(self._reach[side], reach, dt, cfg.size_time_constant_s)
        last = self._last_hand[side]
        velocity = self._velocity[side]
        if last is None or dt > cfg.max_gap_s or dt <= 0:
            velocity = None
        else:
            step = [(a - b) / dt for a, b in zip(hand, last, strict=True)]
            if velocity is None:
                velocity = step
            else:
                alpha = 1.0 - math.exp(-dt / cfg.speed_time_constant_s)
                velocity = [v + alpha * (s - v) for v, s in zip(velocity, step, strict=True)]
        self._velocity[side] = velocity
        self._last_hand[side] = hand
        self._last_t[side] = t
        speed = math.nan if velocity is None else math.hypot(*velocity)
        rise = math.nan if velocity is None else velocity[2]
        dx, dy, dz = hand[0] - shoulder[0], hand[1] - shoulder[1], hand[2] - shoulder[2]
        return ArmFeatures(
            True,
            positions[h_j],
            positions[s_j],
            (hand[2] - head[2]) / size,
            dz / size,
            _distance(hand, head) / size,
            ((hand[0] - head[0]) * forward[0] + (hand[1] - head[1]) * forward[1]) / size,
            (dx * forward[0] + dy * forward[1]) / size,
            (dx * outward[0] + dy * outward[1]) / size,
            _distance(wrist, shoulder) / self._reach[side],
            (elbow[2] - shoulder[2]) / size,
            speed / size,
            rise / size,
        )


def _distance(a: list[float], b: list[float]) -> float:
    return math.hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2])


def _low_pass(previous: float, value: float, dt: float, time_constant: float) -> float:
    """First-order low-pass; starts at the first value (NaN previous or an infinite dt)."""
    if math.isnan(previous) or not math.isfinite(dt):
        return value
    alpha = 1.0 - math.exp(-max(dt, 0.0) / time_constant)
    return previous + alpha * (value - previous)
