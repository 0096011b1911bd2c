"""The scenarios of `collab eval avoidance`: people who come near the working robot.

Each is the default cell and task with a person scripted against the robot's own trajectory:
the robot is first simulated alone, and the person's hand is sent to where the tool will be at a
chosen time, from the front, the side or above, at a chosen speed (overshooting the tool's
position a little, so that without avoidance the hand does meet it). Others: a hand reaching
into the robot's path as it passes, a forearm held across its path, a hand waiting by a goal,
a person walking along the table, arms waving near the elbow, and recorded skeleton tracks.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from collab.config import SessionConfig, load_session_config
from collab.sim.motions import travel_time
from collab.sim.settings import HumanConfig, MotionConfig

FloatArray = np.ndarray
ToolAt = Callable[[float], FloatArray]

DURATION_S = 16.0  # [s] every scenario
APPROACH_ARRIVAL_S = 6.0  # [s] when an approaching hand reaches where the tool is
APPROACH_LENGTH_M = 0.45  # [m] of the approach, from outside rho
#: [m/s] the approaching hand's speeds; 2.0 m/s is ISO 13855's hand speed
APPROACH_SPEEDS_M_S = (0.3, 0.6, 1.0, 2.0)
OVERSHOOT_M = 0.04  # [m] the hand's target lies this far past the tool's position
PREPARE_SPEED_M_S = 0.4  # [m/s] the hand's move to the start of its approach
TRACKS_DIR = Path(__file__).resolve().parents[2] / "recordings" / "tracks"


@dataclass(frozen=True, kw_only=True)
class Scenario:
    name: str
    config: SessionConfig


def base_config() -> SessionConfig:
    config = load_session_config("coexistence")
    return dataclasses.replace(config, duration_s=DURATION_S, human=HumanConfig(enabled=False))


def tool_trajectory(config: SessionConfig) -> ToolAt:
    """The tool's position over time when the robot works alone (no person, no avoidance)."""
    from collab.session import NullLogger, TickRecord, build_simulated_session

    alone = dataclasses.replace(
        config,
        human=HumanConfig(enabled=False),
        camera=dataclasses.replace(config.camera, enabled=False),
    )
    times: list[float] = []
    points: list[FloatArray] = []

    class Keep(NullLogger):
        def log_tick(self, record: TickRecord) -> None:
            if record.tick % 10 == 0:
                times.append(record.t)
                points.append(session.robot.tool_pose(record.reference.q)[:3, 3])

    session = build_simulated_session(alone, logger=Keep())
    session.run()
    t, p = np.array(times), np.array(points)

    def at(time: float) -> FloatArray:
        return np.array([np.interp(time, t, p[:, k]) for k in range(3)])

    return at


def _human(
    start_m: tuple[float, float], yaw_deg: float, motions: list[MotionConfig]
) -> HumanConfig:
    return HumanConfig(enabled=True, start_m=start_m, start_yaw_deg=yaw_deg, motions=tuple(motions))


def _reach(to: FloatArray, speed: float, hold: float = 0.0) -> MotionConfig:
    return MotionConfig(
        kind="reach",
        hand="right",
        to_m=tuple(float(v) for v in to),
        speed_m_s=speed,
        duration_s=hold,
    )


def approach(tool_at: ToolAt, direction: str, speed: float) -> HumanConfig:
    """The right hand meets the tool's position at APPROACH_ARRIVAL_S, moving along `direction`."""
    tool = tool_at(APPROACH_ARRIVAL_S)
    along = {
        "front": np.array([-1.0, 0.0, 0.0]),
        "side": np.array([0.0, -1.0, 0.0]),
        "above": np.array([0.0, 0.0, -1.0]),
    }[direction]
    target = tool + OVERSHOOT_M * along
    start = target - APPROACH_LENGTH_M * along
    if direction == "side":  # standing beside the table's +y edge, facing -y
        root, yaw = (float(tool[0]) + 0.2, 1.0), -90.0
    else:  # across the table, facing the robot; the right shoulder in line with the tool
        root, yaw = (1.15, float(tool[1]) - 0.2), 180.0
    begin = APPROACH_ARRIVAL_S - travel_time(APPROACH_LENGTH_M + OVERSHOOT_M, speed)
    return _timed(
        root, yaw,
        first=[_reach(start, PREPARE_SPEED_M_S)],  # to the start of the approach, just in time
        start_by=begin,
        then=[_reach(target, speed, hold=1.5), MotionConfig(kind="retract", speed_m_s=0.5)],
    )  # fmt: skip


def _timed(
    root: tuple[float, float],
    yaw: float,
    *,
    first: list[MotionConfig],
    start_by: float,  # [s]
    then: list[MotionConfig],
) -> HumanConfig:
    """Stand, then `first`, then `then` from `start_by` on."""
    from collab.sim.motions import MotionTimeline, Pose

    timeline = MotionTimeline(
        motions=first,
        start=Pose(xy=root, yaw=math.radians(yaw)),
        height_m=HumanConfig().height_m,
        floor_z=-0.75,
    )
    wait = max(0.0, start_by - timeline.duration_s)
    return _human(root, yaw, [MotionConfig(kind="stand", duration_s=wait), *first, *then])


def scenarios(tool_at: ToolAt, base: SessionConfig) -> list[Scenario]:
    out = []
    for direction in ("front", "side", "above"):
        for speed in APPROACH_SPEEDS_M_S:
            human = approach(tool_at, direction, speed)
            out.append(
                Scenario(
                    name=f"approach_{direction}_{speed:.1f}",
                    config=dataclasses.replace(base, human=human),
                )
            )
    # the tool passes y = 0 between the two places: a hand reaches into the path as it passes
    passing = _passing_time(tool_at)
    into_path = np.array([0.5, 0.0, 0.33])
    reach_in = _timed(
        (1.15, -0.2), 180.0, first=[], start_by=passing - travel_time(0.55, 0.6),
        then=[_reach(into_path, 0.6, hold=2.0), MotionConfig(kind="retract", speed_m_s=0.5)],
    )  # fmt: skip
    out.append(Scenario(name="reach_into_path", config=dataclasses.replace(base, human=reach_in)))
    # a forearm held across the path for most of the run
    across = _human(
        (1.15, 0.1),
        180.0,
        [
            MotionConfig(kind="stand", duration_s=1.0),
            _reach(np.array([0.45, 0.05, 0.33]), 0.4, hold=9.0),
            MotionConfig(kind="retract"),
        ],
    )
    out.append(Scenario(name="forearm_across_path", config=dataclasses.replace(base, human=across)))
    # a hand waiting by the place goal, then leaving
    place = np.array([0.5, 0.35, 0.15])
    by_goal = _human(
        (1.15, 0.15),
        180.0,
        [
            MotionConfig(kind="stand", duration_s=2.0),
            _reach(place + np.array([0.1, 0.0, 0.1]), 0.4, hold=5.0),
            MotionConfig(kind="retract"),
        ],
    )
    out.append(Scenario(name="standing_by_goal", config=dataclasses.replace(base, human=by_goal)))
    # walking along the table and back
    walk = _human(
        (1.2, -1.8),
        90.0,
        [
            MotionConfig(kind="walk", to_m=(1.2, 1.8), speed_m_s=0.8),
            MotionConfig(kind="walk", to_m=(1.2, -1.8), speed_m_s=0.8),
        ],
    )
    out.append(Scenario(name="walking_along_table", config=dataclasses.replace(base, human=walk)))
    # arms waving near the elbow (the elbow at the home pose is near (0.2, 0, 0.66))
    elbow = np.array([0.35, 0.0, 0.65])
    waving: list[MotionConfig] = [MotionConfig(kind="stand", duration_s=1.0)]
    for k in range(8):
        offset = np.array([0.12, 0.25 if k % 2 else -0.25, 0.05])  # sweeping past, 12 cm in front
        waving.append(_reach(elbow + offset, 0.8))
    waving.append(MotionConfig(kind="retract"))
    out.append(
        Scenario(
            name="waving_near_elbow",
            config=dataclasses.replace(base, human=_human((1.1, 0.0), 180.0, waving)),
        )
    )
    for track in sorted(TRACKS_DIR.glob("*.csv")):
        out.append(track_scenario(track, base))
    return out


def track_scenario(track: Path, base: SessionConfig, *, name: str | None = None) -> Scenario:
    """A skeleton track (Kinect CSV) placed across the table from the robot, facing it, so that
    the person's hands sweep through the robot's workspace."""
    human = HumanConfig(
        enabled=True,
        track=str(track),
        track_position_m=(1.1, 0.0, 0.0),
        track_yaw_deg=0.0,
        track_loop=True,
    )
    return Scenario(
        name=name or f"track_{track.stem}", config=dataclasses.replace(base, human=human)
    )


def _passing_time(tool_at: ToolAt) -> float:
    """[s] the first time after 3 s that the tool crosses y = 0."""
    times = np.arange(3.0, DURATION_S, 0.01)
    y = np.array([tool_at(t)[1] for t in times])
    crossing = np.nonzero(np.sign(y[1:]) != np.sign(y[:-1]))[0]
    return float(times[crossing[0]]) if len(crossing) else 8.0
