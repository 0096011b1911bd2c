"""Where observations come from and where commands go: the boundary to simulation or hardware.

Perception and control only ever see an `Observation` and hand a `JointReference` to a sink; they
cannot tell the simulated cell from a replay or a real robot.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

from behaviours.command import JointReference
from perception.camera import DepthFrame
from perception.robot import JointState
from perception.skeleton import Skeleton
from speech.audio import AudioChunk


@dataclass(frozen=True, kw_only=True)
class Observation:
    """What the sensors gave at one control tick (slower streams are None between frames)."""

    t: float  # [s]
    tick: int
    joints: JointState
    depth: DepthFrame | None = None  # a depth frame, when one arrived at this tick
    skeleton: Skeleton | None = None  # the tracker's skeleton (camera frame), when one arrived
    audio: tuple[AudioChunk, ...] = ()  # the microphone's 20 ms chunks that ended since the last


class Source(Protocol):
    def read(self, tick: int, t: float) -> Observation: ...


class Sink(Protocol):
    def command(self, reference: JointReference) -> None: ...
