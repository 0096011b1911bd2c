"""Rerun logging: the only module that imports rerun.

Entity tree (design brief section 10):
  world/robot/links            Capsules3D, the collision capsules, at the scene rate
  world/robot/control_points   Points3D with the control points' radii
  world/task/waypoints         Points3D, static; world/task/goal the current goal
  plots/joints/{position,velocity,torque,tracking_error}   one series per joint, plot rate
  plots/mode                   the mode's index (see the series name), plot rate
  events                       TextLog: mode transitions with their cause, task events
Timelines: `time` (duration, s) and `tick` (sequence). Plots are buffered and sent in columns,
so logging costs the 1 kHz loop little; the 3D scene is logged at its own lower rate.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from collab.config import VizConfig
from collab.modes import Mode, ModeChange
from perception.robot import RobotModel

if TYPE_CHECKING:
    from collab.session import Session, TickRecord

FloatArray = np.ndarray

MODE_INDEX = {mode: i for i, mode in enumerate(Mode)}
_ROBOT_COLOR = (255, 140, 0)
_CONTROL_POINT_COLOR = (0, 160, 255)


def capsule_poses(a: FloatArray, b: FloatArray) -> tuple[FloatArray, FloatArray]:
    """(lengths, quaternions xyzw) of Rerun capsules (origin, along +z) for the segments a-b."""
    d = b - a
    lengths = np.linalg.norm(d, axis=1)
    safe = np.where(lengths > 1e-12, lengths, 1.0)
    u = d / safe[:, None]
    # The half-way quaternion from z to u: (z x u, 1 + z.u), normalised; u = -z turns about x.
    quats = np.stack([-u[:, 1], u[:, 0], np.zeros(len(u)), 1.0 + u[:, 2]], axis=1)
    quats[lengths <= 1e-12] = (0.0, 0.0, 0.0, 1.0)
    opposite = (1.0 + u[:, 2] < 1e-9) & (lengths > 1e-12)
    quats[opposite] = (1.0, 0.0, 0.0, 0.0)
    quats /= np.linalg.norm(quats, axis=1, keepdims=True)
    return lengths, quats


class _Columns:
    """Rows of one plot entity, sent to Rerun as columns when the buffer fills."""

    def __init__(self, path: str, width: int, capacity: int = 500) -> None:
        self.path = path
        self.ticks = np.zeros(capacity, dtype=np.int64)
        self.times = np.zeros(capacity)
        self.values = np.zeros((capacity, width))
        self.n = 0

    def add(self, tick: int, t: float, values: FloatArray) -> bool:
        self.ticks[self.n] = tick
        self.times[self.n] = t
        self.values[self.n] = values
        self.n += 1
        return self.n == len(self.ticks)

    def flush(self, rec: rr.RecordingStream) -> None:
        if self.n == 0:
            return
        rec.send_columns(
            self.path,
            indexes=[
                rr.TimeColumn("tick", sequence=self.ticks[: self.n]),
                rr.TimeColumn("time", duration=self.times[: self.n]),
            ],
            columns=rr.Scalars.columns(scalars=self.values[: self.n]),
        )
        self.n = 0


class RerunLogger:
    """The session's logger to a `.rrd` file and/or a spawned viewer."""

    def __init__(
        self,
        *,
        config: VizConfig,
        control_period_s: float,  # [s]
        save: Path | None = None,
        spawn: bool = False,
        application_id: str = "collab",
        recording_name: str = "session",
    ) -> None:
        self.config = config
        self.scene_every = max(1, round(1.0 / (config.scene_rate_hz * control_period_s)))
        self.plot_every = max(1, round(1.0 / (config.plot_rate_hz * control_period_s)))
        self.rec = rr.RecordingStream(application_id)
        self.rec.send_recording_name(recording_name)
        sinks: list[rr.FileSink | rr.GrpcSink] = []
        if spawn:
            rr.spawn(connect=False)
            sinks.append(rr.GrpcSink())
        if save is not None:
            sinks.append(rr.FileSink(str(save)))
        if sinks:
            self.rec.set_sinks(*sinks)
        self.robot: RobotModel | None = None
        self._columns: list[_Columns] = []
        self._closed = False

    # --- the Logger protocol -------------------------------------------------------------------

    def begin(self, session: Session) -> None:
        self.robot = session.robot
        rec = self.rec
        rec.send_blueprint(self.blueprint())
        rec.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
        joints = list(session.robot.joint_names)
        for name in ("position", "velocity", "torque", "tracking_error"):
            rec.log(f"plots/joints/{name}", rr.SeriesLines(names=joints), static=True)
        rec.log(
            "plots/mode",
            rr.SeriesLines(names=[" ".join(f"{i}={m.value}" for m, i in MODE_INDEX.items())]),
            static=True,
        )
        waypoints = session.task.waypoints
        rec.log(
            "world/task/waypoints",
            rr.Points3D(
                [w.position_m for w in waypoints],
                radii=0.015,
                colors=(80, 200, 80),
                labels=[w.name for w in waypoints],
            ),
            static=True,
        )
        n = session.robot.nq
        self._position = _Columns("plots/joints/position", n)
        self._velocity = _Columns("plots/joints/velocity", n)
        self._torque = _Columns("plots/joints/torque", n)
        self._error = _Columns("plots/joints/tracking_error", n)
        self._mode = _Columns("plots/mode", 1)
        self._columns = [self._position, self._velocity, self._torque, self._error, self._mode]
        self._task = session.task

    def log_tick(self, record: TickRecord) -> None:
        tick, t = record.tick, record.t
        if tick % self.plot_every == 0:
            joints = record.observation.joints
            full = self._position.add(tick, t, joints.q)
            self._velocity.add(tick, t, joints.dq)
            self._torque.add(tick, t, joints.tau)
            self._error.add(tick, t, record.reference.q - joints.q)
            self._mode.add(tick, t, np.array([MODE_INDEX[record.mode]]))
            if full:
                for columns in self._columns:
                    columns.flush(self.rec)
        if tick % self.scene_every == 0:
            self._log_scene(record)

    def log_change(self, change: ModeChange, tick: int) -> None:
        self._at(tick, change.t)
        read = ", ".join(f"{k}={v}" for k, v in change.guard_read.items())
        text = f"mode {change.previous.value} -> {change.mode.value}: {change.cause}"
        self.rec.log("events", rr.TextLog(text + (f" [{read}]" if read else ""), level="INFO"))

    def log_text(self, t: float, tick: int, text: str) -> None:
        self._at(tick, t)
        self.rec.log("events", rr.TextLog(text, level="DEBUG"))

    def close(self) -> None:
        if self._closed:
            return
        self._closed = True
        for columns in self._columns:
            columns.flush(self.rec)
        self.rec.flush()
        self.rec.disconnect()

    # --- helpers -------------------------------------------------------------------------------

    def _at(self, tick: int, t: float) -> None:
        self.rec.set_time("tick", sequence=tick)
        self.rec.set_time("time", duration=t)

    def _log_scene(self, record: TickRecord) -> None:
        assert self.robot is not None
        self._at(record.tick, record.t)
        q = record.observation.joints.q
        capsules = self.robot.capsules_world(q)
        lengths, quats = capsule_poses(capsules.a, capsules.b)
        self.rec.log(
            "world/robot/links",
            rr.Capsules3D(
                lengths=lengths,
                radii=capsules.radius,
                translations=capsules.a,
                quaternions=quats,
                colors=_ROBOT_COLOR,
            ),
        )
        self.rec.log(
            "world/robot/control_points",
            rr.Points3D(
                self.robot.control_point_positions(q),
                radii=self.robot.control_point_radius,
                colors=_CONTROL_POINT_COLOR,
            ),
        )
        goal = self._task.goal
        self.rec.log(
            "world/task/goal",
            rr.Points3D([goal.position_m], radii=0.025, colors=(255, 60, 60), labels=[goal.name]),
        )

    @staticmethod
    def blueprint() -> rrb.Blueprint:
        return rrb.Blueprint(
            rrb.Horizontal(
                rrb.Spatial3DView(origin="world", name="cell"),
                rrb.Vertical(
                    rrb.TimeSeriesView(
                        origin="plots/joints/position", name="joint positions [rad]"
                    ),
                    rrb.TimeSeriesView(
                        origin="plots/joints/velocity", name="joint velocities [rad/s]"
                    ),
                    rrb.TimeSeriesView(origin="plots/joints/torque", name="motor torques [Nm]"),
                    rrb.TimeSeriesView(origin="plots/mode", name="mode"),
                ),
                rrb.TextLogView(origin="events", name="events"),
                column_shares=[3, 2, 1],
            ),
            collapse_panels=True,
        )


# --- speech ---------------------------------------------------------------------------------------
# Voice events as TextLog lines and the audio level as a plot, for the session to call (not wired
# in yet). Times are the stream's `t` [s] on the `time` timeline, plus `tick` where given.

if TYPE_CHECKING:
    from collections.abc import Sequence

    from speech.audio import AudioChunk
    from speech.recognizers import VoiceEvent

SPEECH_EVENTS = "events"
AUDIO_LEVEL = "plots/audio/level_db"


def voice_event_text(event: VoiceEvent) -> str:
    """One line per utterance: what was heard, the intent or the rejection, the confidence."""
    heard = repr(event.text) if event.text else "nothing matched"
    verdict = f"-> {event.intent}" if event.intent is not None else "rejected"
    return (
        f"voice: {heard} {verdict} (confidence {event.confidence:.2f}, "
        f"speech {event.t_start:.2f}-{event.t_end:.2f} s)"
    )


def log_voice_event(rec: rr.RecordingStream, event: VoiceEvent, *, tick: int | None = None) -> None:
    """Log an utterance at the time of its decision (INFO if accepted, DEBUG if rejected)."""
    if tick is not None:
        rec.set_time("tick", sequence=tick)
    rec.set_time("time", duration=event.t_event)
    level = "INFO" if event.intent is not None else "DEBUG"
    rec.log(SPEECH_EVENTS, rr.TextLog(voice_event_text(event), level=level))


def log_audio_levels(
    rec: rr.RecordingStream, chunks: Sequence[AudioChunk], *, ticks: Sequence[int] | None = None
) -> None:
    """Log the RMS level [dBFS] of each chunk as one plot, sent as columns."""
    from speech.endpointer import level_db

    if not chunks:
        return
    rec.log(AUDIO_LEVEL, rr.SeriesLines(names=["audio level [dBFS]"]), static=True)
    indexes = [rr.TimeColumn("time", duration=np.array([c.t for c in chunks]))]
    if ticks is not None:
        indexes.append(rr.TimeColumn("tick", sequence=np.asarray(ticks, dtype=np.int64)))
    levels = np.array([level_db(c) for c in chunks])
    rec.send_columns(AUDIO_LEVEL, indexes=indexes, columns=rr.Scalars.columns(scalars=levels))
