"""The simulated person: true joints in W over time, from procedural motions or a skeleton track."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Protocol

import numpy as np

from collab.sim.body import body_capsules, estimate_height
from collab.sim.motions import MotionTimeline, Pose
from collab.sim.settings import HumanConfig
from perception.errors import CollabError
from perception.skeleton import Joint, SkeletonTrack, T_zup_kinect, read_skeleton_csv

FloatArray = np.ndarray

#: Kinect skeleton space (x sensor's left, y up, z away from the sensor) -> a z-up frame with x
#: pointing away from the sensor: a person facing the sensor faces -x.
R_ZUP_KINECT = T_zup_kinect[:3, :3]


class Motion(Protocol):
    def joints(self, t: float) -> FloatArray | None:
        """(20, 3) true joint positions in W at time t [s], or None when nobody is there."""
        ...


class ProceduralMotion:
    def __init__(self, timeline: MotionTimeline) -> None:
        self.timeline = timeline

    def joints(self, t: float) -> FloatArray | None:
        return self.timeline.skeleton(t)


class TrackMotion:
    """A recorded skeleton track placed in the cell: its mean hip position at `position_m` (x, y),
    its feet on the floor, turned by `yaw` about z; frames with nobody tracked are absent."""

    def __init__(
        self, track: SkeletonTrack, *, position_m: tuple[float, ...], yaw_rad: float,
        floor_z: float, time_offset_s: float, loop: bool,
    ) -> None:  # fmt: skip
        if not np.any(track.tracked):
            raise CollabError("the skeleton track has no frame with a person tracked")
        c, s = math.cos(yaw_rad), math.sin(yaw_rad)
        R = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]) @ R_ZUP_KINECT
        points = track.positions @ R.T
        tracked = points[track.tracked]
        hips = tracked[:, Joint.HIP_CENTER]
        feet = np.minimum(tracked[:, Joint.FOOT_LEFT, 2], tracked[:, Joint.FOOT_RIGHT, 2])
        shift = np.array(
            [
                position_m[0] - hips[:, 0].mean(),
                position_m[1] - hips[:, 1].mean(),
                floor_z - np.median(feet),
            ]
        )
        self.positions = points + shift
        self.tracked = track.tracked
        self.t = track.t - track.t[0]
        self.time_offset_s = time_offset_s
        self.loop = loop
        self.height_m = float(
            np.median([estimate_height(p) for p in self.positions[self.tracked][::10]])
        )
        if not (np.all(np.isfinite(self.positions)) and 0.5 <= self.height_m <= 3.0):
            raise CollabError(
                f"the skeleton track is not a person's: its bone lengths give a body height of "
                f"{self.height_m:.3g} m (valid: 0.5-3 m; positions are in metres)"
            )

    def joints(self, t: float) -> FloatArray | None:
        t = t + self.time_offset_s
        duration = self.t[-1]
        if self.loop and duration > 0:
            t = t % duration
        if t < 0 or t > duration:
            return None
        i = int(np.searchsorted(self.t, t, side="right")) - 1
        i = min(max(i, 0), len(self.t) - 1)
        if not self.tracked[i]:
            return None
        j = min(i + 1, len(self.t) - 1)
        if j == i or not self.tracked[j]:
            return np.array(self.positions[i])
        f = (t - self.t[i]) / (self.t[j] - self.t[i])
        return np.asarray(self.positions[i] + f * (self.positions[j] - self.positions[i]))


class Person:
    """The person's true joints and body capsules at any time."""

    def __init__(self, motion: Motion, *, height_m: float) -> None:
        self.motion = motion
        self.height_m = height_m

    def joints(self, t: float) -> FloatArray | None:
        return self.motion.joints(t)

    def capsules(self, joints: FloatArray) -> FloatArray:
        """(17, 7) body capsules on the given joints (see collab/sim/body.py)."""
        return body_capsules(joints, self.height_m)


def build_person(config: HumanConfig, *, floor_z: float) -> Person | None:
    """The scenario's person, or None when the scenario has none."""
    if not config.enabled:
        return None
    if config.track:
        path = Path(config.track)
        track = read_skeleton_csv(path)
        try:
            motion = TrackMotion(
                track, position_m=config.track_position_m,
                yaw_rad=math.radians(config.track_yaw_deg), floor_z=floor_z,
                time_offset_s=config.track_time_offset_s, loop=config.track_loop,
            )  # fmt: skip
        except CollabError as exc:
            raise CollabError(f"{path}: {exc}") from exc
        return Person(motion, height_m=motion.height_m)
    start = Pose(xy=(config.start_m[0], config.start_m[1]), yaw=math.radians(config.start_yaw_deg))
    timeline = MotionTimeline(
        motions=config.motions, start=start, height_m=config.height_m, floor_z=floor_z
    )
    return Person(ProceduralMotion(timeline), height_m=config.height_m)
