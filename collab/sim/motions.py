"""Procedural human motion: a timeline of steps (stand, walk, turn, reach, retract, sway).

A pose is a few parameters (where the person stands, which way they face, where each hand is
reaching, the gait phase); `skeleton_of()` turns it into the 20 Kinect joints in W. The
timeline is built once from the scenario's steps, so the pose at any time is a pure function of
time: a run, its recording and its replay see the same person.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np

from collab.sim.body import FOREARM_H, HAND_H, UPPER_ARM_H, neutral_pose
from collab.sim.gesture_motions import ease, keyframes
from collab.sim.settings import MotionConfig
from perception.skeleton import Joint

FloatArray = np.ndarray

WALK_SPEED_M_S = 1.0  # [m/s] default walking speed
REACH_SPEED_M_S = 0.5  # [m/s] default hand speed
TURN_RATE_RAD_S = math.radians(120.0)  # [rad/s]
RAMP_S = 0.15  # [s] to reach full speed and to stop
MAX_LEAN_RAD = math.radians(45.0)  # [rad] the upper body bends forward at most this much
_UPPER_BODY = [
    Joint.SPINE, Joint.SHOULDER_CENTER, Joint.HEAD,
    Joint.SHOULDER_LEFT, Joint.ELBOW_LEFT, Joint.WRIST_LEFT, Joint.HAND_LEFT,
    Joint.SHOULDER_RIGHT, Joint.ELBOW_RIGHT, Joint.WRIST_RIGHT, Joint.HAND_RIGHT,
]  # fmt: skip
_ARM = {
    "left": (Joint.SHOULDER_LEFT, Joint.ELBOW_LEFT, Joint.WRIST_LEFT, Joint.HAND_LEFT),
    "right": (Joint.SHOULDER_RIGHT, Joint.ELBOW_RIGHT, Joint.WRIST_RIGHT, Joint.HAND_RIGHT),
}


@dataclass(frozen=True, kw_only=True)
class Pose:
    """The parameters of the person's pose at one instant."""

    xy: tuple[float, float]  # [m] on the floor, in W
    yaw: float  # [rad] heading: the person faces (cos yaw, sin yaw, 0)
    left: tuple[float, float, float] | None = None  # [m] where the left hand reaches, in W
    right: tuple[float, float, float] | None = None
    gait_phase: float = 0.0  # [rad]
    gait: float = 0.0  # [-] 0 standing, 1 full stride
    sway: tuple[float, float] = (0.0, 0.0)  # [m] offset of the upper body, in W


_IDENTITY = np.eye(3)


def _rz(yaw: float) -> FloatArray:
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _ry(angle: float) -> FloatArray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def _two_link(
    shoulder: FloatArray, target: FloatArray, l1: float, l2: float, outward: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """(elbow, reached point) of an arm from `shoulder` towards `target`: the elbow down and a
    little out, or, for a hand above the shoulder, out to the side and a little up."""
    offset = target - shoulder
    d = float(np.linalg.norm(offset))
    u = offset / d if d > 1e-9 else np.array([1.0, 0.0, 0.0])
    d = min(max(d, abs(l1 - l2) + 1e-6), l1 + l2 - 1e-6)
    up = np.array([0.0, 0.0, 1.0])
    pole = outward + 0.3 * up if offset[2] > 0.0 else 0.4 * outward - up
    w = pole - (pole @ u) * u
    n = float(np.linalg.norm(w))
    w = w / n if n > 1e-9 else np.array([0.0, 0.0, -1.0])
    cos_a = (l1 * l1 + d * d - l2 * l2) / (2 * l1 * d)
    sin_a = math.sqrt(max(0.0, 1 - cos_a * cos_a))
    elbow = shoulder + l1 * (cos_a * u + sin_a * w)
    return elbow, shoulder + d * u


def skeleton_of(pose: Pose, *, height_m: float, floor_z: float) -> FloatArray:
    """(20, 3) joint positions in W for a pose."""
    H = height_m
    joints = neutral_pose(H)
    # Gait: the legs swing about the hips, the knees bend in the swing, the arms counter-swing.
    if pose.gait > 0:
        for side, sign in (("left", 1.0), ("right", -1.0)):
            hip, knee, ankle, foot = (
                (Joint.HIP_LEFT, Joint.KNEE_LEFT, Joint.ANKLE_LEFT, Joint.FOOT_LEFT)
                if side == "left"
                else (Joint.HIP_RIGHT, Joint.KNEE_RIGHT, Joint.ANKLE_RIGHT, Joint.FOOT_RIGHT)
            )
            swing = sign * math.sin(pose.gait_phase)
            flex = -0.35 * pose.gait * swing  # [rad] negative about y: the leg goes forward
            bend = 0.5 * pose.gait * max(0.0, math.cos(pose.gait_phase) * sign)
            R_thigh = _ry(flex)
            R_shin = _ry(flex + bend)
            knee_p = joints[hip] + R_thigh @ (joints[knee] - joints[hip])
            ankle_p = knee_p + R_shin @ (joints[ankle] - joints[knee])
            joints[foot] = ankle_p + R_shin @ (joints[foot] - joints[ankle])
            joints[knee], joints[ankle] = knee_p, ankle_p
            shoulder, *below = _ARM[side]
            R_arm = _ry(0.3 * pose.gait * swing)
            for j in below:
                joints[j] = joints[shoulder] + R_arm @ (joints[j] - joints[shoulder])
    # Into W: heading, position on the floor.
    R = _rz(pose.yaw)
    origin = np.array([pose.xy[0], pose.xy[1], floor_z])
    world = joints @ R.T + origin
    world[_UPPER_BODY] += np.array([pose.sway[0], pose.sway[1], 0.0])
    # Reaching arms: lean forward as far as needed (up to 45 deg), then a two-link arm.
    targets = {side: t for side, t in (("left", pose.left), ("right", pose.right)) if t is not None}
    if targets:
        pelvis = world[Joint.HIP_CENTER]
        lateral = R[:, 1]
        reach = (UPPER_ARM_H + FOREARM_H + HAND_H) * H - 1e-4  # a straight arm needs no lean
        lean = 0.0
        about_lateral = _axis_terms(lateral)
        for side, target in targets.items():
            arm = world[_ARM[side][0]] - pelvis
            goal = np.asarray(target)
            for step in range(24):
                angle = step * MAX_LEAN_RAD / 23
                rotation = _rotation(about_lateral, angle) if step else _IDENTITY  # upright first
                leaned = pelvis + rotation @ arm
                if np.linalg.norm(goal - leaned) <= reach:
                    break
            lean = max(lean, angle)
        if lean > 0:
            R_lean = _rotation(about_lateral, lean)
            world[_UPPER_BODY] = (world[_UPPER_BODY] - pelvis) @ R_lean.T + pelvis
        for side, target in targets.items():
            shoulder_j, elbow_j, wrist_j, hand_j = _ARM[side]
            outward = lateral if side == "left" else -lateral
            elbow, reached = _two_link(
                world[shoulder_j],
                np.asarray(target),
                UPPER_ARM_H * H,
                (FOREARM_H + HAND_H) * H,
                outward,
            )
            world[elbow_j] = elbow
            world[wrist_j] = elbow + (reached - elbow) * (FOREARM_H / (FOREARM_H + HAND_H))
            world[hand_j] = reached
    return np.asarray(world)


def _axis_terms(axis: FloatArray) -> tuple[FloatArray, FloatArray]:
    """(K, K^2) of Rodrigues' formula for the axis, K the cross-product matrix of its unit."""
    k = np.asarray(axis) / np.linalg.norm(axis)
    K = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return K, K @ K


def _rotation(terms: tuple[FloatArray, FloatArray], angle: float) -> FloatArray:
    """Rotation by `angle` [rad] about an axis given by its `_axis_terms` (Rodrigues);
    positive about the person's lateral axis leans the body forward."""
    K, K2 = terms
    return np.asarray(_IDENTITY + math.sin(angle) * K + (1 - math.cos(angle)) * K2)


def _with_hand(pose: Pose, side: str, target: tuple[float, float, float] | None) -> Pose:
    return replace(pose, left=target) if side == "left" else replace(pose, right=target)


def _profile(length: float, speed: float) -> tuple[float, float, float, float]:
    """(acceleration, peak speed, ramp time, cruise time) of a trapezoidal move over `length`."""
    a = speed / RAMP_S
    v = min(speed, math.sqrt(a * length))
    t_ramp = v / a
    t_cruise = (length - v * t_ramp) / v if v > 0 else 0.0
    return a, v, t_ramp, t_cruise


def travel_time(length: float, speed: float) -> float:
    """[s] to move `length` [m] at `speed` [m/s], ramping up and down in RAMP_S."""
    if length <= 0:
        return 0.0
    _, _, t_ramp, t_cruise = _profile(length, speed)
    return 2 * t_ramp + t_cruise


def travelled(length: float, speed: float, t: float) -> float:
    """[m] covered after t [s] of the move of `travel_time`."""
    if length <= 0 or t <= 0:
        return 0.0
    a, v, t_ramp, t_cruise = _profile(length, speed)
    if t < t_ramp:
        return 0.5 * a * t * t
    if t < t_ramp + t_cruise:
        return 0.5 * a * t_ramp * t_ramp + v * (t - t_ramp)
    left = max(2 * t_ramp + t_cruise - t, 0.0)
    return length - 0.5 * a * left * left


@dataclass(frozen=True, kw_only=True)
class Segment:
    t0: float  # [s]
    t1: float  # [s]
    motion: MotionConfig
    start: Pose
    end: Pose
    hand_from: tuple[float, float, float] | None = None  # reach/retract: where the hand starts
    hand_to: tuple[float, float, float] | None = None
    # gesture: ([s] from t0, left, right) hand targets in W; None is the hand at rest
    keyframes: tuple[tuple[float, FloatArray | None, FloatArray | None], ...] = ()


class MotionTimeline:
    """The scenario's steps laid out in time from a start pose; `pose(t)` at any time."""

    def __init__(
        self, *, motions: Sequence[MotionConfig], start: Pose, height_m: float, floor_z: float
    ) -> None:
        self.height_m = height_m
        self.floor_z = floor_z
        self.segments: list[Segment] = []
        t, pose = 0.0, start
        for motion in motions:
            segment = self._segment(motion, t, pose)
            self.segments.append(segment)
            t, pose = segment.t1, segment.end
        self.final = pose
        self.duration_s = t

    def _hand(self, pose: Pose, side: str) -> FloatArray:
        joint = Joint.HAND_LEFT if side == "left" else Joint.HAND_RIGHT
        return np.asarray(skeleton_of(pose, height_m=self.height_m, floor_z=self.floor_z)[joint])

    def _segment(self, motion: MotionConfig, t0: float, pose: Pose) -> Segment:
        kind = motion.kind
        if kind in ("stand", "sway"):
            return Segment(t0=t0, t1=t0 + motion.duration_s, motion=motion, start=pose, end=pose)
        if kind == "walk":
            speed = motion.speed_m_s or WALK_SPEED_M_S
            goal = (float(motion.to_m[0]), float(motion.to_m[1]))
            length = math.dist(pose.xy, goal)
            yaw = (
                math.atan2(goal[1] - pose.xy[1], goal[0] - pose.xy[0])
                if length > 1e-6
                else pose.yaw
            )
            end = replace(pose, xy=goal, yaw=yaw, left=None, right=None)
            return Segment(
                t0=t0, t1=t0 + travel_time(length, speed), motion=motion, start=pose, end=end
            )
        if kind == "turn":
            yaw = math.radians(motion.yaw_deg)
            delta = math.remainder(yaw - pose.yaw, 2 * math.pi)
            end = replace(pose, yaw=pose.yaw + delta)
            return Segment(
                t0=t0, t1=t0 + abs(delta) / TURN_RATE_RAD_S, motion=motion, start=pose, end=end
            )
        if kind == "gesture":
            return self._gesture(motion, t0, pose)
        speed = motion.speed_m_s or REACH_SPEED_M_S
        side = motion.hand
        hand = self._hand(pose, side)
        start_hand = (float(hand[0]), float(hand[1]), float(hand[2]))
        if kind == "reach":
            target = (float(motion.to_m[0]), float(motion.to_m[1]), float(motion.to_m[2]))
            end = _with_hand(pose, side, target)
        else:  # retract: back to the arm hanging at rest
            end = _with_hand(pose, side, None)
            rest = self._hand(end, side)
            target = (float(rest[0]), float(rest[1]), float(rest[2]))
        moving = travel_time(math.dist(start_hand, target), speed)
        return Segment(
            t0=t0, t1=t0 + moving + motion.duration_s, motion=motion, start=pose, end=end,
            hand_from=start_hand, hand_to=target,
        )  # fmt: skip

    def _gesture(self, motion: MotionConfig, t0: float, pose: Pose) -> Segment:
        """Keyframes of the gesture in the person's frame, turned into W at this pose."""
        R = np.array(
            [
                [math.cos(pose.yaw), -math.sin(pose.yaw), 0.0],
                [math.sin(pose.yaw), math.cos(pose.yaw), 0.0],
                [0.0, 0.0, 1.0],
            ]
        )
        origin = np.array([pose.xy[0], pose.xy[1], self.floor_z])
        target = None
        if motion.to_m:
            target = R.T @ (np.asarray(motion.to_m, dtype=float) - origin)
        frames = keyframes(
            motion.gesture, self.height_m, target_body=target, hold_s=motion.duration_s
        )

        def world(p: FloatArray | None) -> FloatArray | None:
            return None if p is None else np.asarray(R @ p + origin)

        keys = tuple((t, world(left), world(right)) for t, left, right in frames)
        rest = replace(pose, left=None, right=None)
        return Segment(
            t0=t0, t1=t0 + keys[-1][0], motion=motion, start=rest, end=rest, keyframes=keys
        )

    def _keyframed(self, segment: Segment, dt: float) -> Pose:
        rest_left = self._hand(segment.start, "left")
        rest_right = self._hand(segment.start, "right")
        previous: tuple[float, FloatArray | None, FloatArray | None] = (0.0, None, None)
        for key in segment.keyframes:
            if dt <= key[0]:
                f = ease((dt - previous[0]) / max(key[0] - previous[0], 1e-9))
                hands = []
                for i, rest in ((1, rest_left), (2, rest_right)):
                    a = rest if previous[i] is None else previous[i]
                    b = rest if key[i] is None else key[i]
                    p = np.asarray(a) + f * (np.asarray(b) - np.asarray(a))
                    hands.append(
                        None
                        if previous[i] is None and key[i] is None
                        else (float(p[0]), float(p[1]), float(p[2]))
                    )
                return replace(segment.start, left=hands[0], right=hands[1])
            previous = key
        return segment.end

    def pose(self, t: float) -> Pose:
        for segment in self.segments:
            if t < segment.t1:
                return self._within(segment, max(t - segment.t0, 0.0))
        return self.final

    def _within(self, segment: Segment, dt: float) -> Pose:
        motion, start = segment.motion, segment.start
        if motion.kind == "stand":
            return start
        if motion.kind == "gesture":
            return self._keyframed(segment, dt)
        if motion.kind == "sway":
            phase = 2 * math.pi * dt / 4.0  # [rad] a 4 s sway period
            side = (
                np.array([-math.sin(start.yaw), math.cos(start.yaw)])
                * motion.amplitude_m
                * math.sin(phase)
            )
            return replace(start, sway=(float(side[0]), float(side[1])))
        if motion.kind == "walk":
            speed = motion.speed_m_s or WALK_SPEED_M_S
            length = math.dist(start.xy, segment.end.xy)
            s = travelled(length, speed, dt)
            f = s / length if length > 0 else 1.0
            xy = (
                start.xy[0] + f * (segment.end.xy[0] - start.xy[0]),
                start.xy[1] + f * (segment.end.xy[1] - start.xy[1]),
            )
            turn = math.remainder(segment.end.yaw - start.yaw, 2 * math.pi)
            yaw = start.yaw + turn * min(1.0, dt / 0.4)
            stride = 0.75 * self.height_m / 1.75  # [m] per gait cycle
            # The stride grows over the first and shrinks over the last 10 cm.
            gait = min(1.0, speed / WALK_SPEED_M_S, s / 0.1, (length - s) / 0.1)
            return replace(
                start, xy=xy, yaw=yaw, left=None, right=None,
                gait_phase=2 * math.pi * s / stride, gait=max(gait, 0.0),
            )  # fmt: skip
        if motion.kind == "turn":
            delta = segment.end.yaw - start.yaw
            f = min(1.0, dt * TURN_RATE_RAD_S / abs(delta)) if delta else 1.0
            f = f * f * (3 - 2 * f)  # smoothstep
            return replace(start, yaw=start.yaw + f * delta)
        assert segment.hand_from is not None and segment.hand_to is not None
        speed = motion.speed_m_s or REACH_SPEED_M_S
        a, b = np.array(segment.hand_from), np.array(segment.hand_to)
        length = float(np.linalg.norm(b - a))
        s = travelled(length, speed, dt)
        point = a + (b - a) * (s / length if length > 0 else 1.0)
        if motion.kind == "retract" and s >= length:
            return segment.end
        return _with_hand(start, motion.hand, (float(point[0]), float(point[1]), float(point[2])))

    def skeleton(self, t: float) -> FloatArray:
        return skeleton_of(self.pose(t), height_m=self.height_m, floor_z=self.floor_z)
