"""Watchdogs: a sensor stream that stops arriving is a fault, and arriving again clears it.

The session feeds each watchdog the times its stream delivers and asks it once a tick; it says
when the stream turns faulty (silent for longer than its timeout) and when it is back (a
delivery after a fault). Leaving the `fault` mode still takes an explicit resume: a stream that
is back only lets the `sensors_ok` guard pass.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass


class Change(enum.Enum):
    FAULT = "fault"
    OK = "ok"


@dataclass(frozen=True, kw_only=True)
class WatchdogChange:
    sensor: str
    change: Change
    t: float  # [s]
    cause: str  # what the watchdog saw, for the log


class StreamWatchdog:
    """A stream expected every so often: faulty when silent for more than `timeout_s`."""

    def __init__(self, sensor: str, *, timeout_s: float) -> None:
        if not timeout_s > 0:
            raise ValueError(f"watchdog {sensor}: timeout_s must be > 0 [s]")
        self.sensor = sensor
        self.timeout_s = timeout_s
        self.faulty = False
        self.last_t = -math.inf  # [s] of the last delivery
        self._started: float | None = None  # [s] the first check: the timeout runs from there

    def delivered(self, t: float) -> None:
        self.last_t = t

    def check(self, t: float) -> WatchdogChange | None:
        if self._started is None:
            self._started = t
        since = max(self.last_t, self._started)
        if not self.faulty and t - since > self.timeout_s:
            self.faulty = True
            last = "never" if self.last_t == -math.inf else f"last at {self.last_t:.3f} s"
            cause = f"{self.sensor}: nothing for {t - since:.3f} s ({last})"
            return WatchdogChange(sensor=self.sensor, change=Change.FAULT, t=t, cause=cause)
        if self.faulty and self.last_t >= t - 1e-12:
            self.faulty = False
            cause = f"{self.sensor}: delivering again"
            return WatchdogChange(sensor=self.sensor, change=Change.OK, t=t, cause=cause)
        return None
