"""Contact in the session: an accidental bump gives reflex and stop, a push in collaboration
gives hand guiding; each transition with its cause."""

from __future__ import annotations

import numpy as np

from collab.config import load_session_config
from collab.session import NullLogger, Session, TickRecord, build_simulated_session


class Trace(NullLogger):
    def __init__(self) -> None:
        self.tool: dict[int, np.ndarray] = {}
        self.modes: dict[int, str] = {}
        self.speed: dict[int, float] = {}
        self.texts: list[str] = []

    def begin(self, session: Session) -> None:
        self.session = session

    def log_tick(self, record: TickRecord) -> None:
        if record.tick % 10 == 0:
            self.tool[record.tick] = self.session.robot.tool_pose(record.reference.q)[:3, 3]
            self.modes[record.tick] = record.mode.value
            self.speed[record.tick] = float(np.abs(record.reference.dq).max())


def test_an_accidental_bump_gives_the_reflex_then_the_stop_until_resume() -> None:
    trace = Trace()
    session = build_simulated_session(load_session_config("accidental_bump"), logger=trace)
    summary = session.run().to_json_dict()
    causes = [(m["mode"], m["cause"]) for m in summary["modes"]]
    assert causes == [
        ("coexistence", "start"),
        ("reflex", "contact_accidental (contact)"),
        ("stopped", "reflex_done (reflex)"),
        ("coexistence", "resume (script)"),
    ]
    reflex_t, stopped_t = summary["modes"][1]["t"], summary["modes"][2]["t"]
    assert 4.0 <= reflex_t < 4.02  # detected within 20 ms of the bump's onset
    # while stopped the arm rests; the reflex moved the tool only a few centimetres
    resting = [trace.speed[k] for k in trace.speed if stopped_t + 0.2 < k / 1000 < 7.9]
    assert max(resting) < 1e-6
    start = trace.tool[round(reflex_t * 100) * 10]
    after = [trace.tool[k] for k in trace.tool if reflex_t < k / 1000 < 7.9]
    moved = max(np.linalg.norm(p - start) for p in after)
    assert moved < 0.08


def test_a_push_in_collaboration_is_followed_and_let_go() -> None:
    trace = Trace()
    config = load_session_config("hand_guiding").with_overrides(duration_s=9.0)
    summary = build_simulated_session(config, logger=trace).run().to_json_dict()
    modes = [(m["mode"], m["cause"]) for m in summary["modes"]]
    assert ("physical", "contact_intentional (contact)") in modes
    assert ("contactless", "contact_released (contact)") in modes
    assert all(mode != "reflex" for mode, _ in modes)
    # the hand pushes along -x: the tool follows it
    guided = [trace.tool[k] for k in trace.tool if trace.modes[k] == "physical"]
    assert trace.tool[0][0] - min(p[0] for p in guided) > 0.06
    assert max(trace.speed[k] for k in trace.speed if k > 8500) < 1e-3  # at rest once let go
