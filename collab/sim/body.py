"""The person's body: anthropometric proportions and the capsules hung on a Kinect skeleton.

Segment lengths are fractions of body height H after Drillis and Contini (1966), as tabulated in
Winter, Biomechanics and Motor Control of Human Movement (4th ed., 2009, fig. 4.1): shoulder
height 0.818 H, biacromial width 0.259 H, upper arm 0.186 H, forearm 0.146 H, hand 0.108 H,
hip height 0.530 H, thigh 0.245 H, shank 0.246 H, ankle height 0.039 H, foot length 0.152 H.
Radii are chosen to cover the segment (a 1.75 m person: head 9 cm, torso 13 cm, upper arm 4.2 cm,
forearm 3.5 cm, hand 4 cm, thigh 7 cm, shin 5 cm), so distances to the body are conservative.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from perception.skeleton import N_JOINTS, Joint

FloatArray = np.ndarray

#: The neutral standing pose, in fractions of H, in the person's frame (x forward, y left, z up,
#: origin on the floor between the feet).
NEUTRAL_POSE_H = np.zeros((N_JOINTS, 3))
for _joint, _xyz in {
    Joint.HIP_CENTER: (0.0, 0.0, 0.530),
    Joint.SPINE: (0.0, 0.0, 0.640),
    Joint.SHOULDER_CENTER: (0.0, 0.0, 0.818),
    Joint.HEAD: (0.0, 0.0, 0.935),
    Joint.SHOULDER_LEFT: (0.0, 0.1295, 0.800),
    Joint.ELBOW_LEFT: (0.0, 0.1295, 0.614),
    Joint.WRIST_LEFT: (0.0, 0.1295, 0.468),
    Joint.HAND_LEFT: (0.0, 0.1295, 0.414),
    Joint.SHOULDER_RIGHT: (0.0, -0.1295, 0.800),
    Joint.ELBOW_RIGHT: (0.0, -0.1295, 0.614),
    Joint.WRIST_RIGHT: (0.0, -0.1295, 0.468),
    Joint.HAND_RIGHT: (0.0, -0.1295, 0.414),
    Joint.HIP_LEFT: (0.0, 0.06, 0.500),
    Joint.KNEE_LEFT: (0.0, 0.06, 0.285),
    Joint.ANKLE_LEFT: (0.0, 0.06, 0.039),
    Joint.FOOT_LEFT: (0.07, 0.06, 0.012),
    Joint.HIP_RIGHT: (0.0, -0.06, 0.500),
    Joint.KNEE_RIGHT: (0.0, -0.06, 0.285),
    Joint.ANKLE_RIGHT: (0.0, -0.06, 0.039),
    Joint.FOOT_RIGHT: (0.07, -0.06, 0.012),
}.items():
    NEUTRAL_POSE_H[_joint] = _xyz
NEUTRAL_POSE_H.setflags(write=False)

UPPER_ARM_H = 0.186
FOREARM_H = 0.146
HAND_H = 0.054  # wrist to the Kinect's hand joint (mid palm): half the hand


@dataclass(frozen=True, kw_only=True)
class BodyPart:
    """A capsule from joint a to joint b (extended beyond b by `extend` of a-b), radius r H."""

    name: str
    a: Joint
    b: Joint
    radius_h: float  # [-] radius as a fraction of body height
    extend: float = 0.0  # [-] the capsule goes on past b by this fraction of |b - a|


#: The body. The head is a ball (a = b), the hands reach past the palm joint to the fingertips.
BODY_PARTS: tuple[BodyPart, ...] = (
    BodyPart(name="head", a=Joint.HEAD, b=Joint.HEAD, radius_h=0.052),
    BodyPart(name="neck", a=Joint.SHOULDER_CENTER, b=Joint.HEAD, radius_h=0.03),
    BodyPart(name="torso", a=Joint.HIP_CENTER, b=Joint.SHOULDER_CENTER, radius_h=0.075),
    BodyPart(name="shoulders", a=Joint.SHOULDER_LEFT, b=Joint.SHOULDER_RIGHT, radius_h=0.034),
    BodyPart(name="pelvis", a=Joint.HIP_LEFT, b=Joint.HIP_RIGHT, radius_h=0.05),
    BodyPart(name="left_upper_arm", a=Joint.SHOULDER_LEFT, b=Joint.ELBOW_LEFT, radius_h=0.024),
    BodyPart(name="left_forearm", a=Joint.ELBOW_LEFT, b=Joint.WRIST_LEFT, radius_h=0.02),
    BodyPart(name="left_hand", a=Joint.WRIST_LEFT, b=Joint.HAND_LEFT, radius_h=0.023, extend=0.8),
    BodyPart(name="right_upper_arm", a=Joint.SHOULDER_RIGHT, b=Joint.ELBOW_RIGHT, radius_h=0.024),
    BodyPart(name="right_forearm", a=Joint.ELBOW_RIGHT, b=Joint.WRIST_RIGHT, radius_h=0.02),
    BodyPart(
        name="right_hand", a=Joint.WRIST_RIGHT, b=Joint.HAND_RIGHT, radius_h=0.023, extend=0.8
    ),
    BodyPart(name="left_thigh", a=Joint.HIP_LEFT, b=Joint.KNEE_LEFT, radius_h=0.04),
    BodyPart(name="left_shin", a=Joint.KNEE_LEFT, b=Joint.ANKLE_LEFT, radius_h=0.029),
    BodyPart(name="left_foot", a=Joint.ANKLE_LEFT, b=Joint.FOOT_LEFT, radius_h=0.024),
    BodyPart(name="right_thigh", a=Joint.HIP_RIGHT, b=Joint.KNEE_RIGHT, radius_h=0.04),
    BodyPart(name="right_shin", a=Joint.KNEE_RIGHT, b=Joint.ANKLE_RIGHT, radius_h=0.029),
    BodyPart(name="right_foot", a=Joint.ANKLE_RIGHT, b=Joint.FOOT_RIGHT, radius_h=0.024),
)
PART_NAMES: tuple[str, ...] = tuple(part.name for part in BODY_PARTS)
_A = np.array([p.a for p in BODY_PARTS])
_B = np.array([p.b for p in BODY_PARTS])
_EXTEND = np.array([p.extend for p in BODY_PARTS])[:, None]
_RADIUS_H = np.array([p.radius_h for p in BODY_PARTS])

# Lengths used to estimate the height of a skeleton, whatever its pose: head to ankle along the
# body's chain, as fractions of H (0.117 + 0.288 + 0.245 + 0.246 + ... from NEUTRAL_POSE_H).
_CHAIN = (
    (Joint.HEAD, Joint.SHOULDER_CENTER),
    (Joint.SHOULDER_CENTER, Joint.HIP_CENTER),
    (Joint.HIP_LEFT, Joint.KNEE_LEFT),
    (Joint.KNEE_LEFT, Joint.ANKLE_LEFT),
)
_CHAIN_H = sum(float(np.linalg.norm(NEUTRAL_POSE_H[a] - NEUTRAL_POSE_H[b])) for a, b in _CHAIN)


def neutral_pose(height_m: float) -> FloatArray:
    """(20, 3) joints of the standing person in their own frame [m]."""
    return np.asarray(NEUTRAL_POSE_H * height_m)


def estimate_height(positions: FloatArray) -> float:
    """[m] body height from one skeleton's segment lengths (independent of the pose)."""
    chain = sum(float(np.linalg.norm(positions[a] - positions[b])) for a, b in _CHAIN)
    return chain / _CHAIN_H


def body_capsules(positions: FloatArray, height_m: float) -> FloatArray:
    """(17, 7) capsules (a, b, radius) of the body on skeleton joints `positions` [m]."""
    a = positions[_A]
    b = positions[_B]
    b = b + _EXTEND * (b - a)
    return np.concatenate([a, b, (_RADIUS_H * height_m)[:, None]], axis=1)
