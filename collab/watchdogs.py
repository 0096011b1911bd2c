"""Watchdogs: every input of the session is checked before perception sees it.

Each input has a watch that is faulty from its first problem until it works again: a stream
that stays silent past its timeout, a frame the checks refuse (collab/frame_checks.py: bad
values, a time stamp that does not increase, a frame older than its limit), an observation off
the session's clock, a component that raised (the session reports those: the robot's state,
the speech backend, a logger). A latched watch stays faulty for the rest of the session.
`Watchdogs.screen` turns a raw observation into the one perception may see: refused frames
left out, and the last good joint state in place of one that could not be read or is not
finite. A faulty watch is good again once its input has worked for `recover_s` (0.5 s) without a
problem. Leaving the `fault` mode still takes an explicit resume: a watch that is good again only
lets the `sensors_ok` guard pass. docs/faults.md has every fault and its limit.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass
from typing import NamedTuple

from collab.config import WatchdogConfig
from collab.frame_checks import (
    DepthCheck,
    joint_state_problem,
    load_joint_state_check,
    skeleton_problem,
)
from collab.sources import Observation
from perception.camera import DepthFrame, Intrinsics
from perception.robot import JointState
from perception.skeleton import Skeleton


class Change(enum.Enum):
    FAULT = "fault"
    OK = "ok"


@dataclass(frozen=True, kw_only=True)
class WatchdogChange:
    sensor: str
    change: Change
    t: float  # [s]
    cause: str  # what the watchdog saw, for the log


class InputWatch:
    """One input: faulty from its first problem until it has been good for `recover_s` without a
    problem (never, once latched).

    With a timeout, no good delivery for longer than `timeout_s` is a problem too (counted from
    the first check, so that a stream has its timeout to start).
    """

    def __init__(
        self, sensor: str, *, timeout_s: float | None = None, recover_s: float = 0.0
    ) -> None:
        if timeout_s is not None and not timeout_s > 0:
            raise ValueError(f"watchdog {sensor}: timeout_s must be > 0 [s]")
        self.sensor = sensor
        self.timeout_s = timeout_s
        self.recover_s = recover_s
        self.faulty = False
        self.latched = False
        self.last_good_t = -math.inf  # [s]
        self._started: float | None = None  # [s] the first check
        self._good_since: float | None = None  # [s] good without a problem since, while faulty

    def good(self, t: float) -> WatchdogChange | None:
        self.last_good_t = t
        if not self.faulty or self.latched:
            return None
        if self._good_since is None:
            self._good_since = t
        if t - self._good_since < self.recover_s - 1e-9:
            return None
        self.faulty = False
        self._good_since = None
        since = f" for {self.recover_s:g} s" if self.recover_s > 0 else ""
        return WatchdogChange(
            sensor=self.sensor, change=Change.OK, t=t, cause=f"{self.sensor}: good again{since}"
        )

    def bad(self, t: float, cause: str, *, latched: bool = False) -> WatchdogChange | None:
        self.latched = self.latched or latched
        self._good_since = None
        if self.faulty:
            return None
        self.faulty = True
        return WatchdogChange(sensor=self.sensor, change=Change.FAULT, t=t, cause=cause)

    def check(self, t: float) -> WatchdogChange | None:
        if self.timeout_s is None:
            return None
        if self._started is None:
            self._started = t
        since = max(self.last_good_t, self._started)
        if t - since <= self.timeout_s:
            return None
        if self.faulty:  # silent while it recovers: its recovery starts again
            self._good_since = None
            return None
        last = "never" if self.last_good_t == -math.inf else f"last at {self.last_good_t:.3f} s"
        return self.bad(t, f"{self.sensor}: nothing good for {t - since:.3f} s ({last})")


class Screened(NamedTuple):
    observation: Observation  # what perception may see
    robot_fresh: bool  # False: the joint state is the last good one, not this tick's


class Watchdogs:
    """The watches of a session's inputs, and the checks that screen each observation."""

    def __init__(
        self,
        config: WatchdogConfig,
        *,
        nq: int,  # the robot's joints
        initial_joints: JointState,  # stands in until the robot's state is first read
        camera: Intrinsics | None = None,  # a depth stream from this camera
        skeletons: bool = False,  # a skeleton stream
        audio: bool = False,  # an audio stream
        speech: bool = False,  # a speech backend
    ) -> None:
        self.config = config
        self.nq = nq
        load_joint_state_check(nq)
        recover = config.recover_s
        self.watches: dict[str, InputWatch] = {
            name: InputWatch(name, recover_s=recover)
            for name in ("robot", "clock", "logger", "perception")
        }
        self._streams: list[InputWatch] = []
        self._depth_check: DepthCheck | None = None
        if camera is not None:
            self._stream("depth", config.depth_timeout_s)
            self._depth_check = DepthCheck(
                camera,
                min_readings=config.depth_min_readings,
                accept_identical=config.depth_accept_identical,
            )
        if skeletons:
            self._stream("skeleton", config.skeleton_timeout_s)
        if audio:
            self._stream("audio", config.audio_timeout_s)
        if speech:
            self.watches["speech"] = InputWatch("speech", recover_s=recover)
        self.changes: list[WatchdogChange] = []  # since the session last took them
        self.faulty: tuple[str, ...] = ()  # the inputs faulty now
        self.joints = initial_joints  # the last good joint state
        self._last_depth_t = -math.inf  # [s] the stamp of the last frame let through
        self._last_skeleton_t = -math.inf

    def _stream(self, sensor: str, timeout_s: float) -> None:
        watch = InputWatch(sensor, timeout_s=timeout_s, recover_s=self.config.recover_s)
        self.watches[sensor] = watch
        self._streams.append(watch)

    # --- what the session reports ------------------------------------------------------------

    def failed(self, sensor: str, t: float, cause: str, *, latched: bool = False) -> None:
        # a source may report a stream the session does not watch: it is watched from then on
        watch = self.watches.setdefault(sensor, InputWatch(sensor, recover_s=self.config.recover_s))
        self._note(watch.bad(t, cause, latched=latched))

    def worked(self, sensor: str, t: float) -> None:
        self._note(self.watches[sensor].good(t))

    def take(self) -> list[WatchdogChange]:
        """The changes since the last take."""
        changes, self.changes = self.changes, []
        return changes

    def _note(self, change: WatchdogChange | None) -> None:
        if change is not None:
            self.changes.append(change)
            self.faulty = tuple(w.sensor for w in self.watches.values() if w.faulty)

    # --- screening ---------------------------------------------------------------------------

    def screen(self, raw: Observation | None, *, tick: int, t: float) -> Screened:
        """The observation perception may see at session time t; None: the read failed."""
        screened = self._screen(raw, tick, t)
        for watch in self._streams:
            self._note(watch.check(t))
        return screened

    def _screen(self, raw: Observation | None, tick: int, t: float) -> Screened:
        if raw is None:
            return Screened(Observation(t=t, tick=tick, joints=self.joints), robot_fresh=False)
        off = raw.t - t
        if not abs(off) <= self.config.clock_tolerance_s:
            self.failed(
                "clock", t,
                f"clock: an observation stamped {raw.t:.4f} s at session time {t:.4f} s "
                f"({off:+.4f} s; clock_tolerance_s is {self.config.clock_tolerance_s:g} s)",
            )  # fmt: skip
            return Screened(Observation(t=t, tick=tick, joints=self.joints), robot_fresh=False)
        self.worked("clock", t)
        failed = set()
        for error in raw.errors:
            failed.add(error.sensor)
            self.failed(error.sensor, t, f"{error.sensor}: {error.message}")
        problem = joint_state_problem(raw.joints, self.nq)
        fresh = problem is None
        if fresh:
            self.joints = raw.joints
            self.worked("robot", t)
        else:
            self.failed("robot", t, f"robot: {problem}; the tick runs on the last good state")
        depth = self._depth(raw.depth, t)
        if raw.audio and "audio" in self.watches and "audio" not in failed:
            self.worked("audio", t)
        skeleton = self._skeleton(raw.skeleton, t)
        if (
            fresh and not failed and raw.t == t and raw.tick == tick
            and depth is raw.depth and skeleton is raw.skeleton
        ):  # fmt: skip
            return Screened(raw, robot_fresh=True)  # nothing refused: the observation as it came
        return Screened(
            Observation(
                t=t, tick=tick, joints=self.joints,
                # without this tick's joint state the robot cannot be told from its image
                depth=depth if fresh else None,
                skeleton=skeleton,
                audio=raw.audio if "audio" not in failed else (),
            ),
            robot_fresh=fresh,
        )  # fmt: skip

    def _depth(self, frame: DepthFrame | None, t: float) -> DepthFrame | None:
        if frame is None or self._depth_check is None:
            return None
        config = self.config
        problem = _time_problem(
            frame.t, self._last_depth_t, t, config.depth_max_age_s, config.clock_tolerance_s
        )
        if problem is None:
            problem = self._depth_check.problem(frame.depth)
        if problem is not None:
            self.failed("depth", t, f"depth: a frame taken at {frame.t:.3f} s refused: {problem}")
            return None
        self._last_depth_t = frame.t
        self.worked("depth", t)
        return frame

    def _skeleton(self, skeleton: Skeleton | None, t: float) -> Skeleton | None:
        if skeleton is None or "skeleton" not in self.watches:
            return None
        config = self.config
        problem = _time_problem(
            skeleton.t, self._last_skeleton_t, t, config.skeleton_max_age_s,
            config.clock_tolerance_s,
        ) or skeleton_problem(skeleton)  # fmt: skip
        if problem is not None:
            self.failed(
                "skeleton", t, f"skeleton: a frame taken at {skeleton.t:.3f} s refused: {problem}"
            )
            return None
        self._last_skeleton_t = skeleton.t
        self.worked("skeleton", t)
        return skeleton


def _time_problem(
    stamp: float, last: float, now: float, max_age_s: float, tolerance_s: float
) -> str | None:
    if not math.isfinite(stamp):
        return f"its time stamp is {stamp}"
    if stamp - now > tolerance_s:
        return f"stamped {stamp - now:.4f} s after the session's time (a frame from the future)"
    if stamp <= last:
        return f"its time stamp does not increase (the last frame's was {last:.3f} s)"
    if now - stamp > max_age_s:
        return f"{now - stamp:.3f} s old when it arrived (more than {max_age_s:g} s)"
    return None
