"""The session loop: observe -> perceive -> decide the mode -> behave -> filter -> command -> log.

The only place that knows the rates. One tick is one control cycle (1 kHz by default).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Mapping
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from behaviours.avoidance import SafetyFilter
from behaviours.behaviour import Behaviour, Hold
from behaviours.coexistence import Coexistence
from behaviours.command import JointReference, TaskCommand
from behaviours.percepts import Percepts
from behaviours.physical import HandGuiding
from behaviours.pick_and_place import PickAndPlace, Waypoint
from behaviours.reflex import Reflex
from collab.config import SessionConfig
from collab.contact_calibration import default_calibration_path, load_contact_calibration
from collab.decisions import COLLABORATING, Decisions
from collab.modes import Event, Mode, ModeChange, ModeMachine
from collab.perception_stack import PerceptionStack
from collab.sim.cell import SimulatedCell, build_cell
from collab.sim.contacts import ScriptedContact, ScriptedContacts
from collab.sim.scene import static_scene
from collab.sim.truth import GroundTruth
from collab.sources import Observation, Sink, Source
from perception.background import BackgroundModel
from perception.contact import ContactEstimator
from perception.depth_perception import DepthPercept
from perception.errors import CollabError
from perception.models import MODELS_DIR
from perception.render import render_depth
from perception.robot import RobotModel

FloatArray = np.ndarray


@dataclass(frozen=True, kw_only=True)
class TickRecord:
    """What one tick did, handed to the logger (which decides what to keep at its rates)."""

    tick: int
    t: float  # [s]
    observation: Observation
    reference: JointReference
    target_velocity: FloatArray  # [rad/s] what the safety filter asked Ruckig for
    command: TaskCommand
    mode: Mode
    truth: GroundTruth | None = None  # the simulator's ground truth, when the source has one
    depth: DepthPercept | None = None  # the depth percept made at this tick, if a frame came


class Logger(Protocol):
    def begin(self, session: Session) -> None: ...

    def log_tick(self, record: TickRecord) -> None: ...

    def log_change(self, change: ModeChange, tick: int) -> None: ...

    def log_text(self, t: float, tick: int, text: str) -> None: ...

    def close(self) -> None: ...


class NullLogger:
    """Logs nothing (benchmarks, tests of the loop itself)."""

    def begin(self, session: Session) -> None:
        pass

    def log_tick(self, record: TickRecord) -> None:
        pass

    def log_change(self, change: ModeChange, tick: int) -> None:
        pass

    def log_text(self, t: float, tick: int, text: str) -> None:
        pass

    def close(self) -> None:
        pass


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
    collisions: int | None = None  # ticks with any robot-person contact
    contact_time_s: float | None = None

    def to_json_dict(self) -> dict[str, Any]:
        return asdict(self)


ProgressCallback = Callable[[float], None]


class Session:
    """One run of the mode machine over a source and a sink."""

    def __init__(
        self,
        *,
        config: SessionConfig,
        robot: RobotModel,
        source: Source,
        sink: Sink,
        safety: SafetyFilter,
        behaviours: Mapping[Mode, Behaviour],
        task: PickAndPlace,
        logger: Logger,
        perception: PerceptionStack,
        cell: SimulatedCell | None = None,
        scripted_contacts: ScriptedContacts | None = None,
    ) -> None:
        missing = [m.value for m in Mode if m not in behaviours]
        if missing:
            raise CollabError(f"no behaviour for mode(s) {missing}")
        self.config = config
        self.robot = robot
        self.source = source
        self.sink = sink
        self.safety = safety
        self.behaviours = behaviours
        self.task = task
        self.logger = logger
        self.perception = perception
        self.cell = cell
        self.machine = ModeMachine()
        self.decisions = Decisions(collaboration=config.collaboration)
        self.scripted_contacts = scripted_contacts
        self._pending_events = sorted(config.events, key=lambda e: e.t_s)

    def run(self, progress: ProgressCallback | None = None) -> Summary:
        config = self.config
        period = config.period_s
        n_ticks = round(config.duration_s / period)
        progress_every = max(1, n_ticks // 200)
        modes: list[dict[str, Any]] = [
            {"mode": self.machine.mode.value, "t": 0.0, "cause": "start"}
        ]
        self.logger.begin(self)
        behaviour = self.behaviours[self.machine.mode]
        initialised = False
        wall_start = time.perf_counter()
        ticks_done = 0
        try:
            for tick in range(n_ticks):
                t = tick * period
                observation = self.source.read(tick, t)
                previous_depth = self.perception.depth
                mode = self.machine.mode
                self.perception.update(observation, allow_hand=mode in COLLABORATING)
                reference = self.safety.reference
                percepts = Percepts(
                    t=t,
                    joints=observation.joints,
                    reference=reference,
                    tool_pose=self.robot.tool_pose(reference.q),
                    depth=self.perception.depth,
                    contact=self.perception.contact,
                )
                if not initialised:
                    behaviour.initialise(percepts)
                    initialised = True
                events = self._due_events(t) + self.decisions.events(
                    mode, percepts, self.perception, behaviour
                )
                for event in events:
                    change = self.machine.fire(event, percepts)
                    if change is not None:
                        modes.append(
                            {"mode": change.mode.value, "t": change.t, "cause": change.cause}
                        )
                        self.logger.log_change(change, tick)
                        behaviour.terminate()
                        behaviour = self.behaviours[change.mode]
                        behaviour.initialise(percepts)
                command = behaviour.update(percepts)
                for text in self.task.events:
                    self.logger.log_text(t, tick, f"task: {text}")
                self.task.events.clear()
                new_reference = self.safety.update(command, depth=percepts.depth, t=t)
                if self.scripted_contacts is not None and self.cell is not None:
                    self.scripted_contacts.apply(self.cell, t)
                self.sink.command(new_reference)
                self.logger.log_tick(
                    TickRecord(
                        tick=tick,
                        t=t,
                        observation=observation,
                        reference=new_reference,
                        target_velocity=self.safety.last_target_velocity,
                        command=command,
                        mode=self.machine.mode,
                        truth=self.cell.truth if self.cell else None,
                        depth=self.perception.depth
                        if self.perception.depth is not previous_depth
                        else None,
                    )
                )
                ticks_done = tick + 1
                if progress is not None and tick % progress_every == 0:
                    progress(tick / n_ticks)
        finally:
            self.logger.close()
        wall = time.perf_counter() - wall_start
        if progress is not None:
            progress(1.0)
        sim_time = ticks_done * period
        truth = self.cell.truth if self.cell else None
        has_person = self.cell is not None and self.cell.person is not None
        return Summary(
            scenario=config.name,
            seed=config.seed,
            sim_time_s=sim_time,
            wall_time_s=wall,
            real_time_factor=sim_time / wall if wall > 0 else math.inf,
            ticks=ticks_done,
            modes=modes,
            task_cycles=self.task.cycles,
            task_progress=self.task.progress,
            max_tracking_error_rad=self.cell.max_tracking_error_rad if self.cell else 0.0,
            jerk_limiter_failures=self.safety.limiter.failures,
            end_stop_hits=self.cell.arm.end_stop_hits if self.cell else 0,
            depth_frames=truth.depth_frames if truth else 0,
            min_true_distance_m=(
                truth.min_distance_m
                if truth and has_person and math.isfinite(truth.min_distance_m)
                else None
            ),
            collisions=truth.collision_ticks if truth and has_person else None,
            contact_time_s=truth.collision_ticks * period if truth and has_person else None,
        )

    def _due_events(self, t: float) -> list[Event]:
        due = []
        while self._pending_events and self._pending_events[0].t_s <= t + 1e-9:
            scripted = self._pending_events.pop(0)
            due.append(Event(name=scripted.event, source=scripted.source, t=t))
        return due


def load_robot(model: str) -> RobotModel:
    """A shipped robot by name (`lwr4`) or a body description file."""
    shipped = MODELS_DIR / f"{model}.toml"
    if shipped.is_file():
        return RobotModel.load(shipped)
    path = Path(model)
    if path.is_file():
        return RobotModel.load(path)
    shipped_names = sorted(p.stem for p in MODELS_DIR.glob("*.toml"))
    raise CollabError(
        f"robot model {model!r} is neither a shipped model ({', '.join(shipped_names)}) "
        "nor a body description file (.toml)"
    )


def build_simulated_session(config: SessionConfig, *, logger: Logger | None = None) -> Session:
    """The default: the simulated cell as source and sink."""
    rng = np.random.default_rng(config.seed)
    robot = load_robot(config.robot.model)
    q0 = np.radians(np.array(config.robot.q0_deg))
    if np.any(q0 < robot.q_min) or np.any(q0 > robot.q_max):
        raise CollabError(
            f"robot q0_deg {list(config.robot.q0_deg)} is outside the joint limits "
            f"{np.degrees(robot.q_min).round(1).tolist()} .. "
            f"{np.degrees(robot.q_max).round(1).tolist()} deg"
        )
    cell = build_cell(config, nominal=robot, q0=q0, rng=rng)
    task = PickAndPlace(
        waypoints=tuple(
            Waypoint(
                name=w.name,
                position_m=(w.position_m[0], w.position_m[1], w.position_m[2]),
                dwell_s=w.dwell_s,
            )
            for w in config.task.waypoints
        ),
        speed_m_s=config.task.speed_m_s,
        slow_radius_m=config.task.slow_radius_m,
        tolerance_m=config.task.tolerance_m,
    )
    posture_deg = config.task.posture_deg or config.robot.q0_deg
    behaviours: dict[Mode, Behaviour] = {
        Mode.COEXISTENCE: Coexistence(
            task=task,
            posture=np.radians(np.array(posture_deg)),
            tool_radius_m=robot.control_points[-1].radius_m,
            wait_for_blocked_goal=config.avoidance.method != "none",
        ),
        Mode.CONTACTLESS: Hold("contactless"),
        Mode.PHYSICAL: HandGuiding(posture=np.radians(np.array(posture_deg))),
        Mode.REFLEX: Reflex(robot=robot),
        Mode.STOPPED: Hold("stopped"),
        Mode.FAULT: Hold("fault"),
    }
    safety = SafetyFilter(robot=robot, q0=q0, period_s=config.period_s, config=config.avoidance)
    background = None
    if cell.camera is not None and config.perception.background == "rendered":
        k = cell.camera.camera.intrinsics
        ideal, _ = render_depth(cell.camera.camera, static_scene(config.scene))
        background = BackgroundModel.rendered(
            ideal,
            min_range_m=k.min_range_m,
            max_range_m=k.max_range_m,
            k_sigma=config.perception.k_sigma,
        )
    for i, contact in enumerate(config.contacts):
        if contact.link not in robot.links:
            raise CollabError(
                f"contacts[{i}]: link {contact.link!r} is not a link of the robot; "
                f"links: {', '.join(robot.links)}"
            )
    unknown_links = sorted(set(config.collaboration.tool_links) - set(robot.links))
    if unknown_links:
        raise CollabError(
            f"collaboration tool_links {unknown_links} are not links of the robot; "
            f"links: {', '.join(robot.links)}"
        )
    calibration_path = config.collaboration.contact_calibration or str(
        default_calibration_path(config.robot.model)
    )
    calibration = load_contact_calibration(calibration_path)
    try:
        estimator = ContactEstimator(robot=robot, calibration=calibration, period_s=config.period_s)
    except CollabError as exc:
        raise CollabError(f"{calibration_path}: {exc}") from exc
    perception = PerceptionStack(
        robot=robot, config=config.perception, collaboration=config.collaboration,
        background=background, contact=estimator,
    )  # fmt: skip
    scripted = None
    if config.contacts:
        scripted = ScriptedContacts(
            robot=robot,
            contacts=[
                ScriptedContact(
                    link=c.link,
                    point_link_m=(c.point_link_m[0], c.point_link_m[1], c.point_link_m[2]),
                    force_world_n=(c.force_world_n[0], c.force_world_n[1], c.force_world_n[2]),
                    onset_s=c.onset_s,
                    rise_s=c.rise_s,
                    hold_s=c.hold_s,
                    fall_s=c.fall_s,
                )
                for c in config.contacts
            ],
        )
    return Session(
        config=config,
        robot=robot,
        source=cell,
        sink=cell,
        safety=safety,
        behaviours=behaviours,
        task=task,
        logger=logger or NullLogger(),
        perception=perception,
        cell=cell,
        scripted_contacts=scripted,
    )
