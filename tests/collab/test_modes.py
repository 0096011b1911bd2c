"""The mode machine: every row of the table, safety-first properties, the generated diagram."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from behaviours.command import JointReference
from behaviours.percepts import Percepts
from collab.modes import EVENTS, TRANSITIONS, Event, Mode, ModeMachine, Transition, mermaid_diagram
from perception.robot import JointState

DOCS = Path(__file__).resolve().parents[2] / "docs"


def percepts() -> Percepts:
    zeros = np.zeros(7)
    return Percepts(
        t=1.0,
        joints=JointState(q=zeros, dq=zeros, tau=zeros),
        reference=JointReference(q=zeros, dq=zeros, ddq=zeros),
        tool_pose=np.eye(4),
    )


ROWS = [(t, source) for t in TRANSITIONS for source in t.sources]


@pytest.mark.parametrize(("row", "source"), ROWS, ids=[f"{s.value}-{t.event}" for t, s in ROWS])
def test_every_row_of_the_table(row: Transition, source: Mode) -> None:
    machine = ModeMachine(initial=source)
    change = machine.fire(Event(name=row.event, source="test", t=1.0), percepts())
    assert change is not None
    assert machine.mode is row.dest
    assert (change.previous, change.mode, change.event, change.source) == (
        source,
        row.dest,
        row.event,
        "test",
    )


@pytest.mark.parametrize("mode", list(Mode))
def test_events_the_table_does_not_list_change_nothing(mode: Mode) -> None:
    listed = {t.event for t in TRANSITIONS if mode in t.sources}
    for event in set(EVENTS) - listed:
        machine = ModeMachine(initial=mode)
        assert machine.fire(Event(name=event, source="test", t=0.0), percepts()) is None
        assert machine.mode is mode


def test_a_fault_leaves_every_other_mode() -> None:
    for mode in Mode:
        if mode is not Mode.FAULT:
            machine = ModeMachine(initial=mode)
            machine.fire(Event(name="sensor_fault", source="fault", t=0.0))
            assert machine.mode is Mode.FAULT


def test_stopped_and_fault_are_left_only_by_resume() -> None:
    for mode in (Mode.STOPPED, Mode.FAULT):
        leaving = {t.event for t in TRANSITIONS if mode in t.sources and t.dest is not Mode.FAULT}
        assert leaving == {"resume"}


def test_resume_from_a_fault_needs_a_robot_state() -> None:
    machine = ModeMachine(initial=Mode.FAULT)
    assert machine.fire(Event(name="resume", source="voice", t=0.0), None) is None
    change = machine.fire(Event(name="resume", source="voice", t=0.5), percepts())
    assert change is not None and change.guard_read == {"robot_state": True}


def test_an_unknown_event_is_an_error_listing_the_events() -> None:
    with pytest.raises(ValueError, match=r"unknown event 'jump'; events: .*resume"):
        ModeMachine().fire(Event(name="jump", source="test", t=0.0))


def test_the_diagram_in_docs_is_generated_from_the_table() -> None:
    assert mermaid_diagram() in (DOCS / "modes.md").read_text()
