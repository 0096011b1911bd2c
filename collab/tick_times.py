"""The CPU time each control tick's phases took, in constant memory however long the run.

A tick has three phases: reading the sensors (the source: in the simulated cell that is the
simulator rendering its camera and tracker), the session's own work (watchdogs, perception,
speech, modes, behaviour, safety filter, logging), and commanding the arm (in the simulated cell
the simulator integrating the arm); the whole tick is kept too, and apart from it the ticks
without a depth frame (the 30 Hz frames cost most). Each keeps its count, mean and maximum
exactly and its percentiles from a histogram of logarithmic bins (2 % wide, so a percentile and
the share over a budget are within 2 %).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

PHASES = ("sensors", "session", "arm", "tick", "tick_without_frame")
_LOW_S = 1e-7  # [s] the histogram's lowest bin edge
_HIGH_S = 10.0  # [s] and its highest
_RATIO = 1.02  # [-] one bin's upper edge over its lower edge


@dataclass(frozen=True, kw_only=True)
class PhaseStats:
    count: int
    mean_s: float  # [s]
    p99_s: float  # [s]
    max_s: float  # [s]
    over_s: float  # [-] the share of ticks longer than the budget given to `stats`


class TickTimes:
    def __init__(self) -> None:
        self.n_bins = math.ceil(math.log(_HIGH_S / _LOW_S) / math.log(_RATIO)) + 2
        self._counts = np.zeros((len(PHASES), self.n_bins), dtype=np.int64)
        self._sums = np.zeros(len(PHASES))
        self._max = np.zeros(len(PHASES))
        self._log_ratio = math.log(_RATIO)

    def add(self, sensors_s: float, session_s: float, arm_s: float, *, frame: bool) -> None:
        """One tick's phases [s]; `frame`: a depth frame came at this tick."""
        tick = sensors_s + session_s + arm_s
        for i, value in enumerate((sensors_s, session_s, arm_s, tick, None if frame else tick)):
            if value is None:
                continue
            self._sums[i] += value
            if value > self._max[i]:
                self._max[i] = value
            self._counts[i, self._bin(value)] += 1

    def _bin(self, value: float) -> int:
        if value <= _LOW_S:
            return 0
        return min(self.n_bins - 1, 1 + int(math.log(value / _LOW_S) / self._log_ratio))

    def _upper_edge(self, index: int) -> float:
        return _LOW_S * _RATIO**index

    def stats(self, phase: str, *, budget_s: float) -> PhaseStats:
        i = PHASES.index(phase)
        counts = self._counts[i]
        n = int(counts.sum())
        if n == 0:
            return PhaseStats(count=0, mean_s=0.0, p99_s=0.0, max_s=0.0, over_s=0.0)
        cumulative = np.cumsum(counts)
        p99_bin = int(np.searchsorted(cumulative, math.ceil(0.99 * n)))
        over = int(counts[self._bin(budget_s) + 1 :].sum())
        return PhaseStats(
            count=n,
            mean_s=float(self._sums[i] / n),
            p99_s=min(self._upper_edge(p99_bin), float(self._max[i])),
            max_s=float(self._max[i]),
            over_s=over / n,
        )
