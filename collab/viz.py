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
from perception.skeleton import BONES, JOINT_NAMES, Skeleton

if TYPE_CHECKING:
    from collab.session import Session, TickRecord
    from perception.gestures import GestureEvent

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


# --- gestures ---------------------------------------------------------------------------------
# Skeleton, gesture events and the pointing ray/target, each logged to a given RecordingStream
# at whatever time the caller has set (the session wires them in).

_SKELETON_COLOR = (60, 200, 120)
_UNSEEN_COLOR = (150, 150, 150)
_POINT_COLOR = (255, 220, 0)


def log_skeleton(
    rec: rr.RecordingStream,
    skeleton: Skeleton,
    *,
    entity: str = "world/human",
    min_confidence: float = 0.5,  # [-] joints below this are drawn grey, bones to them not at all
) -> None:
    """Joints as points (`<entity>/joints`) and bones as line strips (`<entity>/bones`).

    An untracked skeleton clears both, so the viewer does not show a stale body.
    """
    if not skeleton.tracked:
        rec.log(entity, rr.Clear(recursive=True))
        return
    seen = skeleton.confidence >= min_confidence
    colors = np.where(seen[:, None], _SKELETON_COLOR, _UNSEEN_COLOR).astype(np.uint8)
    rec.log(
        f"{entity}/joints",
        rr.Points3D(skeleton.positions, radii=0.03, colors=colors, labels=list(JOINT_NAMES)),
    )
    bones = [skeleton.positions[[a, b]] for a, b in BONES if seen[a] and seen[b]]
    rec.log(f"{entity}/bones", rr.LineStrips3D(bones, radii=0.012, colors=_SKELETON_COLOR))


def log_gesture_event(
    rec: rr.RecordingStream, event: GestureEvent, *, entity: str = "events"
) -> None:
    """The event as a line of the text log; a `point` also logs its ray and target."""
    text = f"gesture {event.gesture} at {event.t:.2f} s (confidence {event.confidence:.2f})"
    if "target_m" in event.params:
        x, y, z = event.params["target_m"]
        text += f": target ({x:.2f}, {y:.2f}, {z:.2f}) m +- {event.params['sigma_m']:.2f} m"
    rec.log(entity, rr.TextLog(text, level="INFO"))
    if event.gesture == "point":
        log_pointing(rec, event)


def log_pointing(
    rec: rr.RecordingStream, event: GestureEvent, *, entity: str = "world/targets/point"
) -> None:
    """The eye-hand ray as an arrow to the target (`<entity>/ray`) and the target as a point
    whose radius is its 1-sigma uncertainty (`<entity>/target`)."""
    origin = np.asarray(event.params["ray_origin_m"], dtype=float)
    target = np.asarray(event.params["target_m"], dtype=float)
    rec.log(
        f"{entity}/ray",
        rr.Arrows3D(origins=[origin], vectors=[target - origin], colors=_POINT_COLOR, radii=0.01),
    )
    rec.log(
        f"{entity}/target",
        rr.Points3D(
            [target],
            radii=float(event.params["sigma_m"]),
            colors=_POINT_COLOR,
            labels=[f"{event.gesture} {event.confidence:.2f}"],
        ),
    )
