"""Stopping a run from outside: SIGINT (Ctrl-C) and SIGTERM end it cleanly at a tick's end.

An exception raised wherever the signal lands could tear a recording's rows apart (a skeleton
row written, its tick row not yet); asking the session to stop after the tick under way closes
every logger as at the end of a run, so the recording and the `.rrd` are whole. A second signal
while it stops raises KeyboardInterrupt at once (the loggers still close on the way out).
"""

from __future__ import annotations

import signal
from collections.abc import Iterator
from contextlib import contextmanager
from types import FrameType
from typing import Protocol

SIGNALS = (signal.SIGINT, signal.SIGTERM)


class Stoppable(Protocol):
    def request_stop(self, cause: str) -> None: ...


@contextmanager
def stop_on_signals(run: Stoppable) -> Iterator[list[signal.Signals]]:
    """Within the block, SIGINT and SIGTERM ask `run` to stop; yields the signals received."""
    received: list[signal.Signals] = []

    def handle(signum: int, frame: FrameType | None) -> None:
        if received:
            raise KeyboardInterrupt
        received.append(signal.Signals(signum))
        run.request_stop(signal.Signals(signum).name)

    previous = {s: signal.signal(s, handle) for s in SIGNALS}
    try:
        yield received
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)


def exit_code(received: list[signal.Signals]) -> int:
    """The shell's code for a run ended by a signal (128 + its number), 0 for none."""
    return 128 + int(received[0]) if received else 0
