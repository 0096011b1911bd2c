"""A held pose: entered, settled, fired once, released; the shared core of the posture gestures."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, NamedTuple


class Detection(NamedTuple):
    """What a detector reports; the recognizer turns it into a `GestureEvent`."""

    t: float  # [s] the action time
    confidence: float  # [-] in [0, 1]
    params: Mapping[str, Any]


@dataclass(frozen=True, kw_only=True)
class HoldConfig:
    """When a held pose fires.

    A pose fires at its action point: once it has been held `min_hold_s` and its detector's
    "settled" signal (the hands at rest, or past the top of a lift) has held for `settle_s`, or
    after `max_hold_s` in the pose in any case. It fires once per entry: it must be released
    before it can fire again, and not within `refractory_s` of its last event.
    """

    min_hold_s: float = 0.1  # [s]
    settle_s: float = 0.1  # [s]
    max_hold_s: float = 1.0  # [s]
    refractory_s: float = 1.0  # [s]
    max_gap_s: float = 0.3  # [s] a dropout up to this long keeps the pose's state

    def __post_init__(self) -> None:
        if not 0.0 <= self.min_hold_s <= self.max_hold_s:
            raise ValueError("hold times need 0 <= min_hold_s <= max_hold_s [s]")
        if self.settle_s < 0 or self.refractory_s < 0 or self.max_gap_s < 0:
            raise ValueError("settle_s, refractory_s and max_gap_s must be >= 0 [s]")


class PoseHold:
    """The state of one held pose, one `update` per frame."""

    def __init__(self, config: HoldConfig) -> None:
        self.config = config
        self.reset()

    def reset(self) -> None:
        self.in_pose = False
        self.entered_t = math.nan  # [s]
        self.settled_t = math.nan  # [s] since when the hands are at rest in the pose
        self.armed = True  # released since the last event
        self.last_known_t = -math.inf  # [s] last frame the pose was known (in or out)
        self.last_event_t = -math.inf  # [s]

    def held_s(self, t: float) -> float:
        """How long the pose has been held at time t (0 when out of it)."""
        return t - self.entered_t if self.in_pose else 0.0

    def update(self, t: float, in_pose: bool | None, settled: bool) -> bool:
        """True at the frame the pose fires. `in_pose` None: not known (a dropout)."""
        cfg = self.config
        if in_pose is None:
            if t - self.last_known_t > cfg.max_gap_s:
                self.in_pose = False
                self.armed = True
            return False
        self.last_known_t = t
        if not in_pose:
            self.in_pose = False
            self.armed = True
            return False
        if not self.in_pose:
            self.in_pose = True
            self.entered_t = t
            self.settled_t = math.nan
        if not settled:
            self.settled_t = math.nan
        elif math.isnan(self.settled_t):
            self.settled_t = t
        held = t - self.entered_t
        at_rest = settled and t - self.settled_t >= cfg.settle_s
        ready = (held >= cfg.min_hold_s and at_rest) or held >= cfg.max_hold_s
        if self.armed and ready and t - self.last_event_t >= cfg.refractory_s:
            self.armed = False
            self.last_event_t = t
            return True
        return False


def margin_confidence(*margins: float) -> float:
    """A confidence in [0, 1] from how far a pose's features are past their thresholds.

    Each margin is (value - threshold) / typical spread: 0 at the threshold (confidence 0.5),
    1 one spread beyond it (about 0.88); the weakest margin decides.
    """
    worst = min(margins)
    return 1.0 / (1.0 + math.exp(-2.0 * worst))
