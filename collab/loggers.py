"""What a session hands its loggers: one record a tick, the mode changes, the lines of its log.

`Loggers` fans the calls out to several loggers. A logger whose call raises (its disk is full,
its viewer went away) is dropped and the others go on: one logger must neither stop the others
nor stop the session. The session turns a dropped logger into a fault (docs/faults.md).
"""

from __future__ import annotations

import contextlib
from dataclasses import asdict, dataclass, field
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np

from behaviours.command import JointReference, TaskCommand
from collab.modes import Mode, ModeChange
from collab.sim.truth import GroundTruth
from collab.sources import Observation
from perception.depth_perception import DepthPercept
from perception.errors import CollabError
from perception.gestures import GestureEvent
from speech.recognizers import VoiceEvent

if TYPE_CHECKING:
    from collab.session import Session

FloatArray = np.ndarray


@dataclass(frozen=True, kw_only=True)
class TickRecord:
    """What one tick did, handed to the logger (which decides what to keep at its rates)."""

    tick: int
    t: float  # [s]
    observation: Observation  # what perception saw (refused frames left out)
    reference: JointReference
    target_velocity: FloatArray  # [rad/s] what the safety filter asked Ruckig for
    command: TaskCommand
    mode: Mode
    truth: GroundTruth | None = None  # the simulator's ground truth, when the source has one
    depth: DepthPercept | None = None  # the depth percept made at this tick, if a frame came
    #: what the sensors delivered before the simulator's scripted faults (None: no faults, or
    #: not simulated): what a recording keeps, since a replay applies the faults again
    sensed: Observation | None = None


@dataclass(kw_only=True)
class Summary:
    scenario: str
    seed: int
    sim_time_s: float
    wall_time_s: float
    real_time_factor: float
    ticks: int
    modes: list[dict[str, Any]] = field(default_factory=list)
    task_cycles: int = 0
    task_progress: float = 0.0  # cycles, counting the waypoints of the cycle under way
    max_tracking_error_rad: float = 0.0
    jerk_limiter_failures: int = 0
    end_stop_hits: int = 0
    depth_frames: int = 0
    min_true_distance_m: float | None = None  # robot to person, over the run (None: no person)
    collisions: int | None = None  # ticks of robot-person contact that was not intended
    contact_time_s: float | None = None  # [s] of such contact
    intended_contact_s: float | None = None  # [s] the collaborating hand on the tool, collaborating
    scripted_contact_s: float = 0.0  # [s] scripted pushes (collab/sim/contacts.py)
    gestures: int = 0
    utterances: list[dict[str, Any]] = field(default_factory=list)  # heard: t, text, intent
    commands: list[dict[str, Any]] = field(default_factory=list)  # fused: t, name, inputs
    refused: list[dict[str, Any]] = field(default_factory=list)  # events a guard turned down
    faults: list[dict[str, Any]] = field(default_factory=list)  # watchdog changes
    stopped_by: str | None = None  # what ended the run early (SIGINT, SIGTERM); None: it ran out

    def to_json_dict(self) -> dict[str, Any]:
        return asdict(self)


class Logger(Protocol):
    def begin(self, session: Session) -> None: ...

    def log_tick(self, record: TickRecord) -> None: ...

    def log_change(self, change: ModeChange, tick: int) -> None: ...

    def log_text(self, t: float, tick: int, text: str, level: str = "INFO") -> None: ...

    def log_gesture(self, tick: int, event: GestureEvent) -> None: ...

    def log_voice(self, tick: int, event: VoiceEvent) -> None: ...

    def close(self, summary: Summary | None = None) -> None:
        """The end: the summary once the run is over (None when it ended on an exception)."""
        ...


class NullLogger:
    """Logs nothing (benchmarks, tests of the loop itself)."""

    def begin(self, session: Session) -> None:
        pass

    def log_tick(self, record: TickRecord) -> None:
        pass

    def log_change(self, change: ModeChange, tick: int) -> None:
        pass

    def log_text(self, t: float, tick: int, text: str, level: str = "INFO") -> None:
        pass

    def log_gesture(self, tick: int, event: GestureEvent) -> None:
        pass

    def log_voice(self, tick: int, event: VoiceEvent) -> None:
        pass

    def close(self, summary: Summary | None = None) -> None:
        pass


@dataclass(frozen=True, kw_only=True)
class LoggerFailure:
    logger: str  # the logger's class
    call: str  # the call that raised
    error: str  # the exception, as text


def logger_name(logger: Logger) -> str:
    """A logger's name for the log: its `name` if it has one, else its class's."""
    name = getattr(logger, "name", None)
    return name if isinstance(name, str) else type(logger).__name__


class Loggers:
    """Several loggers as one: each call goes to each, in order; one that raises is dropped.

    `failures` lists the dropped loggers' failures until the session takes them (`take`).
    """

    def __init__(self, *loggers: Logger) -> None:
        self.loggers: list[Logger] = list(loggers)
        self.dropped: list[Logger] = []
        self.failures: list[LoggerFailure] = []

    def take(self) -> list[LoggerFailure]:
        """The failures since the last take."""
        failures, self.failures = self.failures, []
        return failures

    def _drop(self, logger: Logger, call: str, exc: Exception) -> None:
        # rebinding (not changing) the list: a loop over the old one runs on to its end
        self.loggers = [other for other in self.loggers if other is not logger]
        self.dropped.append(logger)
        error = f"{type(exc).__name__}: {exc}"
        self.failures.append(LoggerFailure(logger=logger_name(logger), call=call, error=error))

    def begin(self, session: Session) -> None:
        for logger in self.loggers:
            try:
                logger.begin(session)
            except Exception as exc:
                self._drop(logger, "begin", exc)

    def log_tick(self, record: TickRecord) -> None:
        for logger in self.loggers:
            try:
                logger.log_tick(record)
            except Exception as exc:
                self._drop(logger, "log_tick", exc)

    def log_change(self, change: ModeChange, tick: int) -> None:
        for logger in self.loggers:
            try:
                logger.log_change(change, tick)
            except Exception as exc:
                self._drop(logger, "log_change", exc)

    def log_text(self, t: float, tick: int, text: str, level: str = "INFO") -> None:
        for logger in self.loggers:
            try:
                logger.log_text(t, tick, text, level)
            except Exception as exc:
                self._drop(logger, "log_text", exc)

    def log_gesture(self, tick: int, event: GestureEvent) -> None:
        for logger in self.loggers:
            try:
                logger.log_gesture(tick, event)
            except Exception as exc:
                self._drop(logger, "log_gesture", exc)

    def log_voice(self, tick: int, event: VoiceEvent) -> None:
        for logger in self.loggers:
            try:
                logger.log_voice(tick, event)
            except Exception as exc:
                self._drop(logger, "log_voice", exc)

    def close(self, summary: Summary | None = None) -> None:
        """Close every logger, the dropped ones too (each keeps what it wrote before it failed);
        a working logger that fails to close is an error naming it, once all had their turn."""
        errors = []
        for logger in self.loggers:
            try:
                logger.close(summary)
            except Exception as exc:
                errors.append(f"{logger_name(logger)}: {type(exc).__name__}: {exc}")
        for logger in self.dropped:
            # it failed before, and that failure was reported when it was dropped
            with contextlib.suppress(Exception):
                logger.close(summary)
        if errors:
            raise CollabError(f"the session ran, but a logger could not finish: {errors[0]}")
