"""The lifecycle every way of working follows (after py_trees): cheap to build, one step a cycle."""

from __future__ import annotations

from typing import Protocol

from behaviours.command import TaskCommand
from behaviours.percepts import Percepts


class Behaviour(Protocol):
    """A mode's behaviour: `initialise` on entry, `update` once a cycle, `terminate` on exit.

    `update` does one non-blocking step and returns at once; it never sleeps or does I/O.
    """

    name: str

    def initialise(self, percepts: Percepts) -> None: ...

    def update(self, percepts: Percepts) -> TaskCommand: ...

    def terminate(self) -> None: ...


class Hold:
    """Hold still: zero twist, so the safety filter brakes to rest, jerk-limited."""

    def __init__(self, name: str = "hold") -> None:
        self.name = name

    def initialise(self, percepts: Percepts) -> None:
        pass

    def update(self, percepts: Percepts) -> TaskCommand:
        return TaskCommand.hold()

    def terminate(self) -> None:
        pass
