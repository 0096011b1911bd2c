"""The session loop on the simulated cell: the task runs, events switch modes, runs repeat."""

from __future__ import annotations

import dataclasses

import numpy as np

from collab.config import ScriptedEvent, load_session_config
from collab.session import NullLogger, Session, TickRecord, build_simulated_session


def run(config_name: str = "pick_and_place", **overrides: float) -> tuple[Session, dict]:
    config = load_session_config(config_name).with_overrides(**overrides)
    session = build_simulated_session(config)
    summary = session.run().to_json_dict()
    return session, summary


def without_timing(summary: dict) -> dict:
    return {k: v for k, v in summary.items() if k not in ("wall_time_s", "real_time_factor")}


def test_the_same_seed_gives_the_same_run() -> None:
    first, a = run(duration_s=3.0)
    second, b = run(duration_s=3.0)
    assert without_timing(a) == without_timing(b)
    assert np.array_equal(first.cell.arm.q, second.cell.arm.q)


def test_another_seed_gives_another_true_arm() -> None:
    _, a = run(duration_s=1.0, seed=1)
    _, b = run(duration_s=1.0, seed=2)
    assert a["max_tracking_error_rad"] != b["max_tracking_error_rad"]


def test_the_pick_and_place_cycle_goes_round() -> None:
    _, summary = run(duration_s=25.0)
    assert summary["task_cycles"] >= 2
    assert summary["ticks"] == 25_000
    assert summary["jerk_limiter_failures"] == 0 and summary["end_stop_hits"] == 0
    assert summary["max_tracking_error_rad"] < 0.01


def test_the_tool_reaches_every_waypoint() -> None:
    config = load_session_config("pick_and_place").with_overrides(duration_s=12.0)
    session = build_simulated_session(config)
    reached: list[str] = []

    class Texts(NullLogger):
        def log_text(self, t: float, tick: int, text: str, level: str = "INFO") -> None:
            reached.append(text)

    session.logger = Texts()
    session.run()
    names = {w.name for w in config.task.waypoints}
    assert {f"task: reached {name}" for name in names} <= set(reached)


def test_scripted_stop_and_resume_switch_modes_and_the_arm_rests_while_stopped() -> None:
    config = load_session_config("stop_and_resume")
    speeds: dict[int, float] = {}

    class Speeds(NullLogger):
        def log_tick(self, record: TickRecord) -> None:
            speeds[record.tick] = float(np.abs(record.reference.dq).max())

    session = build_simulated_session(config, logger=Speeds())
    summary = session.run().to_json_dict()
    assert [(m["mode"], m["t"], m["cause"]) for m in summary["modes"]] == [
        ("coexistence", 0.0, "start"),
        ("stopped", 3.0, "stop (script)"),
        ("coexistence", 5.0, "resume (script)"),
    ]
    assert max(speeds[t] for t in range(3000, 3050)) > 0.01  # moving when the stop came
    assert max(speeds[t] for t in range(4000, 5000)) < 1e-9  # at rest a second later
    assert max(speeds[t] for t in range(6000, 7000)) > 0.01  # working again


def test_an_event_the_mode_ignores_is_not_a_transition() -> None:
    base = load_session_config("pick_and_place").with_overrides(duration_s=1.0)
    config = dataclasses.replace(base, events=(ScriptedEvent(t_s=0.5, event="resume"),))
    summary = build_simulated_session(config).run().to_json_dict()
    assert [m["mode"] for m in summary["modes"]] == ["coexistence"]


def test_the_default_scenario_has_no_collision_with_avoidance_on() -> None:
    summary = build_simulated_session(load_session_config("coexistence")).run().to_json_dict()
    assert summary["collisions"] == 0
    assert summary["min_true_distance_m"] > 0.05
    assert summary["task_progress"] >= 1.0
