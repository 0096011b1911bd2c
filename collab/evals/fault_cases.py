"""The fault cases of `collab eval faults`: one short simulated session per kind of fault.

Each case runs the default cell (the arm on its pick-and-place task, a person standing at the
table, the depth camera, the tracker; a microphone for the audio faults, and the speech backend
on it for the speech fault) for 2.1 s with one scripted fault from 0.6 s to 1.0 s, a `resume`
while it lasts, one 0.2 s after it (the input has not worked for `recover_s` = 0.5 s yet) and
one 0.6 s after it. It passes when the session

- raised nothing and ran every tick, with no fault before the scripted one;
- saw it within its bound (`detection_bound_s`; depth: two frame periods);
- went to `fault` at once with the watchdog's cause, and braked the arm to rest within
  STOP_WITHIN_S, jerk-limited (no joint's jerk over its limit), staying at rest;
- refused the `resume` while the fault lasted and the one while the input recovered, and took
  the one after it (a latched fault refuses all three);

or, for the tracker that sees nobody (`human_lost`), when collaboration started before the
fault ended within its bound and the task went on.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from importlib import resources
from typing import Any

import numpy as np

from behaviours.command import JointReference
from collab.config import ScriptedEvent, ScriptedFaultConfig, SessionConfig, VoiceConfig
from collab.faults import FaultKind
from collab.sim.settings import HumanConfig, MotionConfig, TrackerConfig, UtteranceConfig
from collab.sources import Sink

AT_S = 0.6  # [s] the fault begins (the arm is on its way to the first waypoint)
FOR_S = 0.4  # [s] and lasts this long
RESUME_DURING_S = 0.8  # [s] a resume while it lasts: refused
RESUME_RECOVERING_S = 1.2  # [s] one before the input has worked for recover_s: refused
RESUME_AFTER_S = 1.6  # [s] a resume after it: taken (unless latched)
START_COLLABORATION_S = 0.3  # [s] the human_lost case collaborates first
END_S = 2.1  # [s] of simulated time
STOP_WITHIN_S = 0.5  # [s] after detection the arm is at rest
REST_RAD_S = 1e-3  # [rad/s] every joint slower than this is at rest
MOVING_RAD_S = 0.02  # [rad/s] a joint this fast when the fault is seen: there is something to stop
LATENCY_S = 0.2  # [s] of a late stream
JUMP_S = -0.25  # [s] the clock jumps back
VOICE_WAV = "voice/follow_me.wav"  # said at 0.1 s: a command with no effect in coexistence


@dataclass(frozen=True, kw_only=True)
class CaseResult:
    name: str
    passed: bool
    detected_after_ms: float | None  # [ms] from the fault's start to its detection
    detail: str

    def to_json_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)


def case_name(fault: FaultKind) -> str:
    return f"{fault.sensor}-{fault.kind}"


def case_config(fault: FaultKind) -> SessionConfig:
    """The short session of one fault."""
    lost = fault.event == "human_lost"
    scripted = ScriptedFaultConfig(
        sensor=fault.sensor,
        kind=fault.kind,
        at_s=AT_S,
        duration_s=END_S - AT_S if lost else FOR_S,
        latency_s=LATENCY_S if fault.kind == "late" else 0.0,
        jump_s=JUMP_S if fault.kind == "jump" else 0.0,
    )
    events: tuple[ScriptedEvent, ...]
    if lost:
        events = (ScriptedEvent(t_s=START_COLLABORATION_S, event="start_collaboration"),)
    else:
        events = tuple(
            ScriptedEvent(t_s=t, event="resume")
            for t in (RESUME_DURING_S, RESUME_RECOVERING_S, RESUME_AFTER_S)
        )
    speech: tuple[UtteranceConfig, ...] = ()
    if fault.sensor in ("audio", "speech"):
        wav = resources.files("collab.scenarios").joinpath(VOICE_WAV)
        speech = (UtteranceConfig(at_s=0.1, wav=str(wav)),)
    # the audio stream is watched without a recognizer on it (building one takes seconds)
    voice = VoiceConfig(enabled=fault.sensor == "speech")
    return SessionConfig(
        name=case_name(fault),
        duration_s=END_S,
        human=HumanConfig(
            enabled=True,
            start_m=(1.2, 0.5),
            start_yaw_deg=200.0,  # facing the robot's base
            motions=(MotionConfig(kind="stand", duration_s=2 * END_S),),
        ),
        tracker=TrackerConfig(dropout_rate_hz=0.0),  # the tracker loses nobody by itself
        speech=speech,
        voice=voice,
        events=events,
        faults=(scripted,),
    )


def detection_bound_s(fault: ScriptedFaultConfig, config: SessionConfig) -> float:
    """[s] how soon after it begins the fault must be seen: its watchdog's limit, or the first
    frame or chunk it spoils, plus the tick that sees it."""
    watchdog, tick = config.watchdog, config.period_s
    chunk_s = 0.02  # [s] an audio chunk
    if fault.sensor == "depth":
        return 2.0 / config.camera.rate_hz + tick  # two frame periods
    if fault.sensor == "skeleton":
        frame_s = 1.0 / config.tracker.rate_hz
        if fault.kind == "untracked":
            return config.collaboration.human_lost_s + frame_s + tick
        if fault.kind in ("silent", "late"):
            return watchdog.skeleton_timeout_s + tick
        return frame_s + tick
    if fault.sensor == "audio":
        return (watchdog.audio_timeout_s if fault.kind == "silent" else chunk_s) + tick
    if fault.sensor == "speech":
        return chunk_s + tick
    return 2 * tick  # robot, perception, clock at once; a logger's failure is seen next tick


class ReferenceTrace:
    """The sink, keeping every reference it is given (the arm's commanded motion)."""

    def __init__(self, inner: Sink) -> None:
        self.inner = inner
        self.dq: list[np.ndarray] = []
        self.ddq: list[np.ndarray] = []

    def command(self, reference: JointReference) -> None:
        self.dq.append(np.array(reference.dq))
        self.ddq.append(np.array(reference.ddq))
        self.inner.command(reference)


def run_case(fault: FaultKind, *, config: SessionConfig | None = None) -> CaseResult:
    """Run the fault's case (its `case_config`, or the one given) and check what it did."""
    from collab.session import build_simulated_session

    config = config or case_config(fault)
    session = build_simulated_session(config)
    trace = ReferenceTrace(session.sink)
    session.sink = trace
    try:
        summary = session.run().to_json_dict()
    except Exception as exc:  # the loop must never raise: a failed case, not a failed eval
        return CaseResult(
            name=config.name,
            passed=False,
            detected_after_ms=None,
            detail=f"the session raised {type(exc).__name__}: {exc}",
        )
    jerk_max = np.asarray(session.robot.dddq_max)
    check = _human_lost if fault.event == "human_lost" else _sensor_fault
    return check(fault, config, summary, trace, jerk_max)


def _common(config: SessionConfig, summary: dict[str, Any]) -> list[str]:
    problems = []
    ticks = round(config.duration_s / config.period_s)
    if summary["ticks"] != ticks:
        problems.append(f"ran {summary['ticks']} of {ticks} ticks")
    early = [f for f in summary["faults"] if f["t"] < AT_S - 1e-9]
    if early:
        problems.append(f"a fault before the scripted one: {early[0]['cause']}")
    return problems


def _sensor_fault(
    fault: FaultKind,
    config: SessionConfig,
    summary: dict[str, Any],
    trace: ReferenceTrace,
    jerk_max: np.ndarray,
) -> CaseResult:
    scripted = config.faults[0]
    problems = _common(config, summary)
    seen = [f for f in summary["faults"] if f["change"] == "fault"]
    if not seen or seen[0]["sensor"] != fault.sensor:
        what = f"{seen[0]['sensor']} first ({seen[0]['cause']})" if seen else "nothing"
        problems.append(f"not seen: the watchdogs saw {what}")
        return _result(config.name, problems, None, "")
    first = seen[0]
    after_s = first["t"] - AT_S
    bound = detection_bound_s(scripted, config)
    if after_s > bound + 1e-9:
        problems.append(f"seen after {1e3 * after_s:.0f} ms, later than {1e3 * bound:.0f} ms")
    modes = summary["modes"]
    fault_mode = next((m for m in modes if m["mode"] == "fault"), None)
    if fault_mode is None or abs(fault_mode["t"] - first["t"]) > 1e-9:
        problems.append(f"no fault mode at {first['t']:.3f} s: modes {_modes(modes)}")
    elif fault_mode["cause"] != "sensor_fault (watchdog)" or "cause" not in fault_mode["read"]:
        problems.append(f"fault mode without the watchdog's cause: {fault_mode}")
    stop = _stop(trace, first["t"], config.period_s, jerk_max)
    if stop.problem:
        problems.append(stop.problem)
    refused = {(r["event"], r["t"]) for r in summary["refused"]}
    if ("resume", RESUME_DURING_S) not in refused:
        problems.append(f"the resume at {RESUME_DURING_S} s, during the fault, was not refused")
    if ("resume", RESUME_RECOVERING_S) not in refused:
        problems.append(
            f"the resume at {RESUME_RECOVERING_S} s, before the input had worked for recover_s, "
            "was not refused"
        )
    resumed = [m for m in modes if m["cause"] == "resume (script)"]
    if fault.latched:
        if resumed or ("resume", RESUME_AFTER_S) not in refused:
            problems.append(f"a latched fault resumed: modes {_modes(modes)}")
    elif [m["t"] for m in resumed] != [RESUME_AFTER_S]:
        problems.append(f"no resume at {RESUME_AFTER_S} s after the fault: modes {_modes(modes)}")
    detail = (
        f"{first['cause']}; at rest {1e3 * stop.rest_after_s:.0f} ms later, max jerk "
        f"{stop.jerk_share:.0%} of the limit; resume refused during it and while it recovered, "
        + ("refused after it (latched)" if fault.latched else "taken after it")
    )
    return _result(config.name, problems, after_s, detail)


def _human_lost(
    fault: FaultKind,
    config: SessionConfig,
    summary: dict[str, Any],
    trace: ReferenceTrace,
    jerk_max: np.ndarray,
) -> CaseResult:
    problems = _common(config, summary)
    problems += [f"a sensor fault: {f['cause']}" for f in summary["faults"]]
    modes = summary["modes"]
    started = [m for m in modes if m["mode"] == "contactless"]
    lost = [m for m in modes if m["cause"] == "human_lost (perception)"]
    if not started:
        problems.append(f"collaboration never started: modes {_modes(modes)}")
    if not lost:
        problems.append(f"no human_lost: modes {_modes(modes)}")
        return _result(config.name, problems, None, "")
    after_s = lost[0]["t"] - AT_S
    bound = detection_bound_s(config.faults[0], config)
    if after_s > bound + 1e-9 or lost[0]["mode"] != "coexistence":
        problems.append(f"human_lost to {lost[0]['mode']} after {1e3 * after_s:.0f} ms")
    if modes[-1]["mode"] != "coexistence":
        problems.append(f"ended in {modes[-1]['mode']}: modes {_modes(modes)}")
    detail = f"collaboration ended {1e3 * after_s:.0f} ms after the person was lost; task goes on"
    return _result(config.name, problems, after_s, detail)


@dataclass(frozen=True)
class _Stop:
    problem: str
    rest_after_s: float  # [s]
    jerk_share: float  # [-] the largest jerk over its limit, while stopping


def _stop(trace: ReferenceTrace, t_seen: float, period_s: float, jerk_max: np.ndarray) -> _Stop:
    """The arm's reference from the tick that saw the fault until the resume after it."""
    k0 = round(t_seen / period_s)
    k1 = min(round(RESUME_AFTER_S / period_s), len(trace.dq))
    dq = np.abs(np.array(trace.dq[k0:k1]))
    ddq = np.array(trace.ddq[k0 - 1 : k1])
    jerk = np.abs(np.diff(ddq, axis=0)) / period_s
    share = float(np.max(jerk / jerk_max))
    speed = np.max(dq, axis=1)
    if speed[0] < MOVING_RAD_S:
        return _Stop(f"the arm was at rest ({speed[0]:.4f} rad/s): nothing to stop", 0.0, share)
    moving = np.nonzero(speed >= REST_RAD_S)[0]
    rest = (int(moving[-1]) + 1) if len(moving) else 0
    rest_s = rest * period_s
    if rest >= len(speed):
        return _Stop(f"not at rest by {RESUME_AFTER_S} s", math.inf, share)
    if rest_s > STOP_WITHIN_S + 1e-9:
        return _Stop(f"at rest only {1e3 * rest_s:.0f} ms after the fault was seen", rest_s, share)
    if share > 1.0 + 1e-6:
        return _Stop(f"a jerk of {share:.2f} times the limit while stopping", rest_s, share)
    return _Stop("", rest_s, share)


def _modes(modes: list[dict[str, Any]]) -> str:
    return " -> ".join(f"{m['mode']}@{m['t']:.3f}" for m in modes)


def _result(name: str, problems: list[str], after_s: float | None, detail: str) -> CaseResult:
    return CaseResult(
        name=name,
        passed=not problems,
        detected_after_ms=None if after_s is None else round(1e3 * after_s, 1),
        detail="; ".join(problems) if problems else detail,
    )
