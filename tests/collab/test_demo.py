"""The demo (`collab run` with no arguments): every mode, each with the cause the scenario meant,
the handover taken by the hand, and no contact outside the intended ones."""

from __future__ import annotations

from typing import Any

import pytest

from collab.config import load_session_config
from collab.modes import Mode
from collab.session import NullLogger, build_simulated_session


class Texts(NullLogger):
    def __init__(self) -> None:
        self.lines: list[tuple[float, str]] = []

    def log_text(self, t: float, tick: int, text: str, level: str = "INFO") -> None:
        self.lines.append((t, text))


TEXTS = Texts()


@pytest.fixture(scope="module")
def summary() -> dict[str, Any]:
    session = build_simulated_session(load_session_config(None), logger=TEXTS)
    return session.run().to_json_dict()


def test_the_demo_visits_every_mode_with_its_cause(summary: dict[str, Any]) -> None:
    causes = [(m["mode"], m["cause"]) for m in summary["modes"]]
    assert {mode for mode, _ in causes} == {m.value for m in Mode}
    expected = [  # in this order, with the guiding hand's regrips allowed in between
        ("coexistence", "start"),
        ("contactless", "start_collaboration (gesture)"),
        ("physical", "contact_intentional (contact)"),
        ("contactless", "contact_released (contact)"),
        ("stopped", "stop (voice)"),
        ("coexistence", "resume (voice)"),
        ("reflex", "contact_accidental (contact)"),
        ("stopped", "reflex_done (reflex)"),
        ("coexistence", "resume (voice)"),
        ("fault", "sensor_fault (watchdog)"),
        ("coexistence", "resume (voice)"),
    ]
    remaining = iter(causes)
    assert all(step in remaining for step in expected), causes
    start = summary["modes"][1]
    assert start["read"]["tracked"] and start["read"]["distance_m"] < 1.8  # what the guard read


def test_the_robot_is_handed_over_pointed_and_never_collides(summary: dict[str, Any]) -> None:
    names = [c["name"] for c in summary["commands"]]
    assert names[:3] == ["start_collaboration", "point", "handover"]
    handover = summary["commands"][2]
    assert {i.split()[0] for i in handover["inputs"]} == {"gesture", "voice"}  # both, fused
    heard = [u["intent"] for u in summary["utterances"]]
    assert heard == ["handover", "stop", "resume", "resume", "resume"]
    assert summary["collisions"] == 0 and summary["contact_time_s"] == 0.0
    assert summary["intended_contact_s"] > 0.5  # the hand took the object and guided the tool
    assert summary["faults"][0]["sensor"] == "depth"
    released = [t for t, text in TEXTS.lines if text == "contactless: released the object"]
    physical = next(m["t"] for m in summary["modes"] if m["mode"] == "physical")
    assert len(released) == 1 and released[0] < physical  # taken by the hand, before guiding
