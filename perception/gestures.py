"""The streaming gesture recognizer: one `update(skeleton)` per frame, events at action points."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol

from perception.gesture_features import BodyConfig, BodyFeatures, BodyTracker
from perception.gesture_hold import Detection
from perception.gesture_poses import StartConfig, StartDetector, StopConfig, StopDetector
from perception.gesture_reach import HandoverConfig, HandoverDetector, PointConfig, PointDetector
from perception.gesture_templates import GestureTemplate, TemplateDetector
from perception.gesture_wave import WaveConfig, WaveDetector
from perception.skeleton import Skeleton

BUILT_IN = ("start", "stop", "point", "handover", "wave")


@dataclass(frozen=True, kw_only=True)
class GestureEvent:
    """A recognised gesture at its action point (the moment a person expects a response)."""

    gesture: str
    t: float  # [s] the action time, on the skeletons' clock
    confidence: float  # [-] in [0, 1]
    params: Mapping[str, Any]  # per gesture: see docs/gestures.md


@dataclass(frozen=True, kw_only=True)
class RecognizerConfig:
    """Which gestures to recognise and how; see docs/gestures.md for every threshold."""

    gestures: tuple[str, ...] = BUILT_IN  # the built-ins to run
    body: BodyConfig = field(default_factory=BodyConfig)
    start: StartConfig = field(default_factory=StartConfig)
    stop: StopConfig = field(default_factory=StopConfig)
    point: PointConfig = field(default_factory=PointConfig)
    handover: HandoverConfig = field(default_factory=HandoverConfig)
    wave: WaveConfig = field(default_factory=WaveConfig)

    def __post_init__(self) -> None:
        unknown = sorted(set(self.gestures) - set(BUILT_IN))
        if unknown:
            raise ValueError(f"unknown gestures {unknown}; built-in: {', '.join(BUILT_IN)}")


class _Detector(Protocol):
    def update(self, body: BodyFeatures) -> Detection | None: ...

    def reset(self) -> None: ...


class GestureRecognizer:
    """Recognises the built-in gestures and enrolled ones in a stream of skeletons (z-up frame).

    Constant work per frame, no I/O. Feed every frame, tracked or not: untracked frames and
    unseen joints are dropouts, which a pose survives for up to `max_gap_s`.
    """

    def __init__(
        self,
        config: RecognizerConfig | None = None,
        templates: Sequence[GestureTemplate] = (),
    ) -> None:
        self.config = config or RecognizerConfig()
        cfg = self.config
        self.body = BodyTracker(cfg.body)
        available: dict[str, _Detector] = {
            "start": StartDetector(cfg.start),
            "stop": StopDetector(cfg.stop),
            "point": PointDetector(cfg.point),
            "handover": HandoverDetector(cfg.handover),
            "wave": WaveDetector(cfg.wave),
        }
        self.detectors: dict[str, _Detector] = {name: available[name] for name in cfg.gestures}
        for template in templates:
            if template.name in available or template.name in self.detectors:
                raise ValueError(f"gesture {template.name!r} is already defined")
            self.detectors[template.name] = TemplateDetector(template)
        self.last_body: BodyFeatures | None = None  # the latest frame's features, for logging

    @property
    def gestures(self) -> tuple[str, ...]:
        return tuple(self.detectors)

    def reset(self) -> None:
        self.body.reset()
        for detector in self.detectors.values():
            detector.reset()
        self.last_body = None

    def update(self, skeleton: Skeleton) -> list[GestureEvent]:
        """The events whose action point is this frame (usually none)."""
        body = self.body.update(skeleton)
        self.last_body = body
        events = []
        for name, detector in self.detectors.items():
            found = detector.update(body)
            if found is not None:
                events.append(
                    GestureEvent(
                        gesture=name, t=found.t, confidence=found.confidence, params=found.params
                    )
                )
        return events
