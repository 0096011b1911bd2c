"""Gestures as procedural motion steps: where the hands go, and when, for each built-in gesture.

A gesture is keyframes of the two hands' targets in the person's own frame (x forward, y left,
z up, origin on the floor between the feet; H the body height), from the hands at rest; the
motion step turns them into W at the pose the gesture starts from and eases between them.

- start ("lift outstretched arms"): both straight arms swing up from the sides, past shoulder
  height to 60 deg above it, are held there, and come down;
- stop ("had enough"): both hands to the sides of the head, held, and down;
- point: the right arm straight towards a target in W, held, and down;
- handover: the right hand held out in front of the chest, held, and down;
- wave: the right hand up beside the head, swinging side to side, and down.
"""

from __future__ import annotations

import math

import numpy as np

from collab.sim.body import FOREARM_H, HAND_H, NEUTRAL_POSE_H, UPPER_ARM_H
from perception.skeleton import Joint

FloatArray = np.ndarray
Keyframe = tuple[
    float, FloatArray | None, FloatArray | None
]  # ([s], left, right) in the body frame

GESTURE_NAMES = ("start", "stop", "point", "handover", "wave")


def _arm(side: str, height_m: float, angle_deg: float, forward: float = 0.15) -> FloatArray:
    """A straight arm in the side plane, `angle_deg` above the horizontal, a little forward."""
    sign = 1.0 if side == "left" else -1.0
    shoulder = (
        NEUTRAL_POSE_H[Joint.SHOULDER_LEFT if side == "left" else Joint.SHOULDER_RIGHT] * height_m
    )
    length = (UPPER_ARM_H + FOREARM_H + HAND_H) * height_m * 0.97
    a = math.radians(angle_deg)
    direction = np.array([forward, sign * math.cos(a), math.sin(a)])
    return np.asarray(shoulder + length * direction / np.linalg.norm(direction))


def keyframes(
    name: str, height_m: float, *, target_body: FloatArray | None = None, hold_s: float = 0.0
) -> list[Keyframe]:
    """The hands' keyframes of a gesture (times from its start), ending back at rest (None)."""
    H = height_m
    if name == "start":
        hold = hold_s or 0.6
        up_l, up_r = _arm("left", H, 60.0), _arm("right", H, 60.0)
        return [
            (0.5, _arm("left", H, 0.0), _arm("right", H, 0.0)),
            (1.0, up_l, up_r),
            (1.0 + hold, up_l, up_r),
            (1.8 + hold, None, None),
        ]
    if name == "stop":
        hold = hold_s or 1.2
        head = NEUTRAL_POSE_H[Joint.HEAD] * H
        left, right = head + np.array([0.0, 0.07, 0.04]), head + np.array([0.0, -0.07, 0.04])
        return [(0.7, left, right), (0.7 + hold, left, right), (1.4 + hold, None, None)]
    if name == "point":
        if target_body is None:
            raise ValueError("a point gesture needs a target")
        hold = hold_s or 1.5
        # people aim along the eye-fingertip line: the hand where that line, from the eye to the
        # target, is an arm's length from the shoulder
        shoulder = NEUTRAL_POSE_H[Joint.SHOULDER_RIGHT] * H
        eye = NEUTRAL_POSE_H[Joint.HEAD] * H
        reach = (UPPER_ARM_H + FOREARM_H + HAND_H) * H * 0.98
        ray = np.asarray(target_body) - eye
        ray /= np.linalg.norm(ray)
        # |eye + s ray - shoulder| = reach, the far root
        e = eye - shoulder
        b = float(e @ ray)
        s = -b + math.sqrt(max(b * b - float(e @ e) + reach * reach, 0.0))
        hand = eye + s * ray
        return [(0.6, None, hand), (0.6 + hold, None, hand), (1.2 + hold, None, None)]
    if name == "handover":
        hold = hold_s or 2.0
        hand = np.array([0.42, -0.08, 0.62 * H])
        return [(0.7, None, hand), (0.7 + hold, None, hand), (1.3 + hold, None, None)]
    if name == "wave":
        up = NEUTRAL_POSE_H[Joint.HEAD] * H + np.array([0.12, -0.28, 0.0])
        frames: list[Keyframe] = [(0.5, None, up)]
        for k in range(6):  # three swings each way at about 1.5 Hz
            frames.append(
                (
                    0.5 + (k + 1) / 3.0,
                    None,
                    up + np.array([0.0, 0.12 if k % 2 == 0 else -0.12, 0.0]),
                )
            )
        frames.append((frames[-1][0] + 0.6, None, None))
        return frames
    raise ValueError(f"unknown gesture {name!r}; gestures: {', '.join(GESTURE_NAMES)}")


def ease(f: float) -> float:
    """Smoothstep: 0 -> 1 with zero speed at both ends."""
    f = min(max(f, 0.0), 1.0)
    return f * f * (3.0 - 2.0 * f)
