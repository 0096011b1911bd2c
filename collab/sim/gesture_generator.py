"""Procedural gesture sequences: the built-ins and distractors, labelled at their action points.

A sequence is a person (`gesture_body.Person`: height, place, facing) going through arm poses:
each arm's wrist goal moves between keyframes along arcs about the shoulder (the direction
slerped, the distance interpolated, minimum-jerk in time), so a straight arm sweeps like a
straight arm. Speed, amplitude, joint noise and tracker dropouts vary per sequence. The label of a
gesture is its action point (the moment a person expects the response): the arms arriving above
the head (start), the hands arriving on the head (stop), the arm arriving on its aim (point), the
hand arriving held out (handover), the third reversal of the swing (wave).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from collab.sim.gesture_body import Person, pose_joints
from collab.sim.gesture_scripts import SCRIPTS, Goals, World
from perception.skeleton import N_JOINTS, SkeletonTrack

FloatArray = np.ndarray

GESTURES = ("start", "stop", "point", "handover", "wave")
DISTRACTORS = ("idle", "walk", "scratch_head", "goggles", "reach_up", "clap", "beat", "shoot")
CUSTOM = ("circle",)  # not built in: for enrolment
RATE_HZ = 30.0  # [Hz] the Kinect's frame rate


@dataclass(frozen=True, kw_only=True)
class GeneratedGesture:
    """One generated sequence in the world frame, with its labels."""

    kind: str
    track: SkeletonTrack
    labels: tuple[tuple[float, str], ...]  # ([s] action point, gesture); none for distractors
    target_m: tuple[float, float, float] | None = None  # [m] what `point` aims at


def random_person(rng: np.random.Generator) -> Person:
    """A short to a tall adult, somewhere in front of the robot, roughly facing it."""
    distance = rng.uniform(1.0, 2.0)  # [m]
    bearing = rng.uniform(-0.6, 0.6)  # [rad]
    x, y = distance * math.cos(bearing), distance * math.sin(bearing)
    facing = math.atan2(-y, -x) + rng.uniform(-0.3, 0.3)
    return Person(height_m=rng.uniform(1.45, 1.95), position_m=(x, y), yaw_rad=facing)


def generate(
    kind: str,
    *,
    rng: np.random.Generator,
    person: Person | None = None,
    speed: float = 1.0,  # [-] > 1 is faster
    amplitude: float = 1.0,  # [-] scales how far poses depart from the body's defaults
    noise_m: float = 0.005,  # [m] joint jitter, standard deviation, white
    dropout_rate: float = 0.0,  # [1/s] untracked bursts (2-8 frames) per second
    lead_s: float = 1.0,  # [s] standing still before the gesture
    tail_s: float = 1.0,  # [s] and after it
    table_height_m: float = 0.0,  # [m] where `point` aims, z in W
    robot_position_m: tuple[float, float, float] = (0.0, 0.0, 0.0),  # [m] `handover` reaches here
    hold_s: float | None = None,  # [s] how long a held gesture is held (None: drawn); 0 for
    #   `start` lifts and lowers the arms in one swing
) -> GeneratedGesture:
    """A sequence of one gesture (GESTURES), distractor (DISTRACTORS) or custom (CUSTOM)."""
    if kind not in SCRIPTS:
        raise ValueError(f"unknown gesture {kind!r}; valid: {', '.join(SCRIPTS)}")
    person = person or random_person(rng)
    T = person.T_world_body()
    to_body = np.linalg.inv(T)
    if hold_s is not None and hold_s < 0:
        raise ValueError(f"hold_s must be >= 0 [s], not {hold_s}")
    world = World(
        hold_s=hold_s,
        table_z=table_height_m - T[2, 3],
        robot=to_body[:3, :3] @ np.asarray(robot_position_m, dtype=float) + to_body[:3, 3],
    )
    script = SCRIPTS[kind](person, rng, amplitude, world)
    times = [lead_s + k / speed for k, _ in script.keyframes]
    duration = times[-1] + tail_s
    t = np.arange(0.0, duration, 1.0 / RATE_HZ)
    positions = np.zeros((len(t), N_JOINTS, 3))
    walk = rng.uniform(-0.8, 0.8) if kind == "walk" else 0.0  # [m] sideways over the sequence
    for i, ti in enumerate(t):
        body = pose_joints(person, _goals_at(ti, times, script.keyframes, person))
        sway = 0.01 * math.sin(2 * math.pi * 0.3 * ti)  # [m] standing people sway
        offset = np.array([0.0, walk * ti / duration + sway, 0.0])
        body = body + offset
        positions[i] = body @ T[:3, :3].T + T[:3, 3]
    positions += rng.normal(0.0, noise_m, positions.shape)
    tracked = np.ones(len(t), dtype=bool)
    for _ in range(rng.poisson(dropout_rate * duration)):
        start = int(rng.integers(0, len(t)))
        tracked[start : start + int(rng.integers(2, 9))] = False
    positions[~tracked] = 0.0
    confidence = np.where(tracked[:, None], 1.0, 0.0) * np.ones((1, N_JOINTS))
    track = SkeletonTrack(
        t=t, positions=positions, confidence=confidence, tracked=tracked, frame="world"
    )
    labels = () if script.action_s is None else ((lead_s + script.action_s / speed, kind),)
    target = None
    if script.target_m is not None:
        x, y, z = (float(v) for v in T[:3, :3] @ script.target_m + T[:3, 3])
        target = (x, y, z)
    return GeneratedGesture(kind=kind, track=track, labels=labels, target_m=target)


# --- interpolation ------------------------------------------------------------------------------


def _goals_at(
    t: float, times: list[float], keyframes: list[tuple[float, Goals]], person: Person
) -> Goals:
    k = int(np.searchsorted(times, t, side="right"))
    if k == 0:
        return keyframes[0][1]
    if k == len(times):
        return keyframes[-1][1]
    tau = (t - times[k - 1]) / (times[k] - times[k - 1])
    s = tau**3 * (10 - 15 * tau + 6 * tau**2)  # minimum jerk
    a, b = keyframes[k - 1][1], keyframes[k][1]
    return {side: _blend(person.shoulder(side), a[side], b[side], s) for side in a}


def _blend(
    shoulder: FloatArray,
    a: tuple[FloatArray, FloatArray],
    b: tuple[FloatArray, FloatArray],
    s: float,
) -> tuple[FloatArray, FloatArray]:
    da, db = a[0] - shoulder, b[0] - shoulder
    ra, rb = float(np.linalg.norm(da)), float(np.linalg.norm(db))
    ua, ub = da / ra, db / rb
    angle = math.acos(float(np.clip(ua @ ub, -1.0, 1.0)))
    if angle < 1e-6:
        u = ua
    else:
        u = (math.sin((1 - s) * angle) * ua + math.sin(s * angle) * ub) / math.sin(angle)
    pole = (1 - s) * a[1] + s * b[1]
    return shoulder + ((1 - s) * ra + s * rb) * u, pole
