"""Scripted faults (a scenario's `[[faults]]`): the session's inputs and components made to fail.

Every kind in the catalogue (collab/faults.py) happens here, at the boundary where a real
device or component would fail, so that the session meets it as it would meet the real one:
the source's observations are changed (frames dropped, delayed, repeated, frozen, corrupted;
time stamps shifted; the robot's state not finite or not readable at all), the speech backend
raises, the loggers' writes raise as on a full disk. Nothing here tells the session that a
fault is scripted.
"""

from __future__ import annotations

import dataclasses
import errno
from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from collab.config import ScriptedFaultConfig
from collab.loggers import Logger, Loggers, Summary, TickRecord, logger_name
from collab.modes import ModeChange
from collab.perception_stack import PerceptionStack
from collab.recording_files import depth_to_mm
from collab.sources import Observation, Source, StreamError
from perception.camera import DepthFrame
from perception.gestures import GestureEvent
from perception.robot import JointState
from perception.skeleton import Skeleton
from speech.audio import AudioChunk
from speech.recognizers import Recognizer, VoiceEvent

if TYPE_CHECKING:
    from collab.session import Session


class Windows:
    """When each scripted fault of one input is active: from at_s for duration_s."""

    def __init__(self, faults: Sequence[ScriptedFaultConfig], sensor: str) -> None:
        self.faults = tuple(f for f in faults if f.sensor == sensor)

    def active(self, t: float) -> ScriptedFaultConfig | None:
        for fault in self.faults:
            if fault.at_s <= t < fault.at_s + fault.duration_s:
                return fault
        return None


class _Stream:
    """One frame stream (depth or skeleton) under its faults: late frames wait in a queue."""

    def __init__(self, windows: Windows) -> None:
        self.windows = windows
        self.last: DepthFrame | Skeleton | None = None  # the last frame passed on
        self.queue: list[tuple[float, DepthFrame | Skeleton]] = []  # (arrives at [s], frame)

    def frame(self, frame: DepthFrame | Skeleton | None, t: float) -> DepthFrame | Skeleton | None:
        fault = self.windows.active(t)
        kind = fault.kind if fault is not None else None
        out = frame
        if frame is not None and fault is not None:
            if kind == "late":
                self.queue.append((frame.t + fault.latency_s, frame))
                out = None
            elif kind == "silent":
                out = None
            elif kind == "repeat":
                out = self.last
            else:
                out = self.corrupt(frame, kind)
        if out is not None:
            self.queue = []  # a late frame overtaken by a newer one is lost
        else:
            due = [entry for entry in self.queue if entry[0] <= t]
            if due:
                out = due[-1][1]
                self.queue = self.queue[len(due) :]
        if out is not None:
            self.last = out
        return out

    def corrupt(self, frame: DepthFrame | Skeleton, kind: str | None) -> DepthFrame | Skeleton:
        if isinstance(frame, Skeleton):
            if kind == "untracked":
                zeros = np.zeros_like(frame.positions)
                return dataclasses.replace(
                    frame, positions=zeros, confidence=np.zeros(len(zeros)), tracked=False
                )
            assert kind == "nan", kind
            if not frame.tracked:
                return frame
            return dataclasses.replace(frame, positions=np.full_like(frame.positions, np.nan))
        depth = frame.depth
        if kind == "frozen":
            previous = self.last
            return frame if not isinstance(previous, DepthFrame) else (
                dataclasses.replace(frame, depth=previous.depth)
            )  # fmt: skip
        images = {
            "nan": lambda: np.full_like(depth, np.nan),
            "inf": lambda: np.full_like(depth, np.inf),
            "negative": lambda: -depth,
            "zeros": lambda: np.zeros_like(depth),
            "shape": lambda: np.ascontiguousarray(depth[::2, ::2]),
            "dtype": lambda: depth_to_mm(depth),
        }
        assert kind in images, kind
        return dataclasses.replace(frame, depth=images[kind]())


class FaultySource:
    """A source whose observations suffer the scripted faults of the robot, depth, skeleton,
    audio and clock."""

    def __init__(self, inner: Source, faults: Sequence[ScriptedFaultConfig]) -> None:
        self.inner = inner
        #: the last read's observation before the faults: what a recording keeps, so that a
        #: replay, which applies the same faults again, meets what this session met
        self.clean: Observation | None = None
        self.robot = Windows(faults, "robot")
        self.audio = Windows(faults, "audio")
        self.clock = Windows(faults, "clock")
        self.depth = _Stream(Windows(faults, "depth"))
        self.skeleton = _Stream(Windows(faults, "skeleton"))

    def read(self, tick: int, t: float) -> Observation:
        self.clean = None
        observation = self.clean = self.inner.read(tick, t)
        robot = self.robot.active(t)
        if robot is not None and robot.kind == "raises":
            raise ConnectionError("no answer from the robot's controller (scripted fault)")
        joints = observation.joints
        if robot is not None:
            nan = np.full_like(joints.q, np.nan)
            joints = JointState(q=nan, dq=nan, tau=nan)
        depth = self.depth.frame(observation.depth, t)
        skeleton = self.skeleton.frame(observation.skeleton, t)
        assert depth is None or isinstance(depth, DepthFrame)
        assert skeleton is None or isinstance(skeleton, Skeleton)
        audio, errors = observation.audio, observation.errors
        fault = self.audio.active(t)
        if fault is not None:
            audio = ()
            if fault.kind == "raises":
                message = f"OSError: [Errno {errno.EIO}] input/output error (scripted fault)"
                errors = (*errors, StreamError(sensor="audio", message=message))
        jump = self.clock.active(t)
        if (
            robot is None and fault is None and jump is None
            and depth is observation.depth and skeleton is observation.skeleton
        ):  # fmt: skip
            return observation  # no fault now: the observation as it came
        out = dataclasses.replace(
            observation, joints=joints, depth=depth, skeleton=skeleton, audio=audio, errors=errors
        )
        return out if jump is None else _shifted(out, jump.jump_s)


def _shifted(observation: Observation, jump_s: float) -> Observation:
    """Every time stamp of the observation moved by jump_s [s]."""
    depth, skeleton = observation.depth, observation.skeleton
    return dataclasses.replace(
        observation,
        t=observation.t + jump_s,
        depth=None if depth is None else dataclasses.replace(depth, t=depth.t + jump_s),
        skeleton=None if skeleton is None else dataclasses.replace(skeleton, t=skeleton.t + jump_s),
        audio=tuple(AudioChunk(t=c.t + jump_s, samples=c.samples) for c in observation.audio),
    )


class FaultyPerception(PerceptionStack):
    """The perception stack, raising on every observation during its scripted faults."""

    windows = Windows((), "perception")

    def scripted(self, faults: Sequence[ScriptedFaultConfig]) -> None:
        self.windows = Windows(faults, "perception")

    def update(
        self,
        observation: Observation,
        *,
        allow_hand: bool = False,
        hand_guides: bool = False,
        joints_fresh: bool = True,
    ) -> None:
        if self.windows.active(observation.t) is not None:
            raise RuntimeError("perception failed on an observation (scripted fault)")
        super().update(
            observation, allow_hand=allow_hand, hand_guides=hand_guides, joints_fresh=joints_fresh
        )


class FaultyRecognizer:
    """A speech backend that raises on every chunk taken during its scripted faults."""

    def __init__(self, inner: Recognizer, faults: Sequence[ScriptedFaultConfig]) -> None:
        self.inner = inner
        self.vocabulary = inner.vocabulary
        self.windows = Windows(faults, "speech")

    def accept(self, chunk: AudioChunk) -> list[VoiceEvent]:
        if self.windows.active(chunk.t) is not None:
            raise RuntimeError("the speech backend failed on a chunk (scripted fault)")
        return self.inner.accept(chunk)

    def flush(self) -> list[VoiceEvent]:
        return self.inner.flush()


class FullDisk:
    """A logger whose every call raises during its scripted faults, as on a full disk."""

    def __init__(self, inner: Logger, faults: Sequence[ScriptedFaultConfig]) -> None:
        self.inner = inner
        self.name = logger_name(inner)
        self.windows = Windows(faults, "logger")
        self._t = 0.0  # [s] the latest time a call carried

    def _at(self, t: float) -> None:
        self._t = t
        if self.windows.active(t) is not None:
            raise OSError(errno.ENOSPC, "No space left on device (scripted fault)")

    def begin(self, session: Session) -> None:
        self._at(0.0)
        self.inner.begin(session)

    def log_tick(self, record: TickRecord) -> None:
        self._at(record.t)
        self.inner.log_tick(record)

    def log_change(self, change: ModeChange, tick: int) -> None:
        self._at(change.t)
        self.inner.log_change(change, tick)

    def log_text(self, t: float, tick: int, text: str, level: str = "INFO") -> None:
        self._at(t)
        self.inner.log_text(t, tick, text, level)

    def log_gesture(self, tick: int, event: GestureEvent) -> None:
        self._at(event.t)
        self.inner.log_gesture(tick, event)

    def log_voice(self, tick: int, event: VoiceEvent) -> None:
        self._at(event.t_event)
        self.inner.log_voice(tick, event)

    def close(self, summary: Summary | None = None) -> None:
        self._at(self._t)
        self.inner.close(summary)


def with_faults(logger: Logger, faults: Sequence[ScriptedFaultConfig]) -> Logger:
    """The session's loggers, each under the logger faults (none scripted: unchanged)."""
    if not any(f.sensor == "logger" for f in faults):
        return logger
    inner = logger.loggers if isinstance(logger, Loggers) else [logger]
    return Loggers(*(FullDisk(each, faults) for each in inner))
