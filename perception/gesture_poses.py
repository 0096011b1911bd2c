"""The two-handed posture gestures: `start` (lift outstretched arms) and `stop` (hands on the head).

Both are held poses (`gesture_hold.PoseHold`) over body features that are divided by the body
size (`gesture_features`), with hysteresis: a pose is entered at its thresholds and left only
`hysteresis` beyond them, so tracker noise at a threshold does not split one pose into two.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from perception.gesture_features import ArmFeatures, BodyFeatures
from perception.gesture_hold import Detection, HoldConfig, PoseHold, margin_confidence


def _start_hold() -> HoldConfig:
    return HoldConfig(min_hold_s=0.3, settle_s=0.0, max_hold_s=0.4)


def _stop_hold() -> HoldConfig:
    return HoldConfig(min_hold_s=0.6, settle_s=0.1, max_hold_s=1.2)


@dataclass(frozen=True, kw_only=True)
class StartConfig:
    """`start`: both arms straight and both hands above the head."""

    hands_above_head: float = 0.1  # [-] body sizes, both hands
    min_extension: float = 0.9  # [-] shoulder-wrist / arm length, both arms
    hysteresis: float = 0.1  # [-] body sizes (extension: arm lengths)
    max_top_speed_1_s: float = 3.0  # [1/s] hands still faster after min_hold: a swing, not a lift
    apex_rise_1_s: float = -0.5  # [1/s] body sizes per second: the hands fall, past the top
    lifted_within_s: float = 1.0  # [s] both hands were below the shoulders this recently
    lift_extension: float = 0.6  # [-] mean extension of both arms from the shoulders up
    hold: HoldConfig = field(default_factory=_start_hold)

    def __post_init__(self) -> None:
        _check_positive(self.hysteresis, self.max_top_speed_1_s, self.lifted_within_s)


@dataclass(frozen=True, kw_only=True)
class StopConfig:
    """`stop`: both hands on the head, elbows raised (not held in front of the face)."""

    max_hand_to_head: float = 0.8  # [-] body sizes, both hands
    hands_above_head: float = -0.3  # [-] body sizes, both hands
    elbows_above_shoulders: float = 0.0  # [-] body sizes, both elbows
    max_ahead_of_head: float = 0.25  # [-] body sizes, both hands: further ahead cover the eyes
    hysteresis: float = 0.1  # [-] body sizes
    settle_speed_1_s: float = 1.5  # [1/s] body sizes per second, both hands
    lifted_within_s: float = 1.0  # [s] both hands were below the shoulders this recently
    hold: HoldConfig = field(default_factory=_stop_hold)

    def __post_init__(self) -> None:
        _check_positive(
            self.hysteresis, self.max_hand_to_head, self.settle_speed_1_s, self.lifted_within_s
        )


def _check_positive(*values: float) -> None:
    if not all(v > 0 for v in values):
        raise ValueError(
            "hysteresis, distances, speeds [1/s] and times [s] of a gesture must be > 0"
        )


def _both(body: BodyFeatures) -> tuple[ArmFeatures, ArmFeatures] | None:
    if not (body.valid and body.left.valid and body.right.valid):
        return None
    return body.left, body.right


class _Lift:
    """The last lift of the hands: when they were last below the shoulders, how straight the
    arms were since then. A raised pose counts only if it was lifted into."""

    def __init__(self) -> None:
        self.reset()

    def reset(self) -> None:
        self.low_t = [-math.inf, -math.inf]  # [s] left, right
        self.extension_sum = 0.0  # [-] over the frames since both hands were low
        self.frames = 0

    def update(self, t: float, left: ArmFeatures, right: ArmFeatures, top: float) -> float:
        """The time since both hands were last below the shoulders [s]; `top` is the height
        above the head [body sizes] where the lift ends and the pose begins."""
        low = False
        for i, arm in enumerate((left, right)):
            if arm.above_shoulder <= 0.0:
                self.low_t[i] = t
                low = True
        if low:
            self.extension_sum, self.frames = 0.0, 0
        elif min(left.up, right.up) < top:
            self.extension_sum += min(left.extension, right.extension)
            self.frames += 1
        return t - min(self.low_t)

    @property
    def mean_extension(self) -> float:
        """The mean extension of the less straight arm from the shoulders up to the pose."""
        return self.extension_sum / self.frames if self.frames else 1.0


def _settled(left: ArmFeatures, right: ArmFeatures, limit: float) -> bool:
    fastest = max(left.speed, right.speed)
    return not math.isnan(fastest) and fastest <= limit


class StartDetector:
    """Fires `start` when outstretched arms are lifted above the head and come to rest there."""

    def __init__(self, config: StartConfig | None = None) -> None:
        self.config = config or StartConfig()
        self.hold = PoseHold(self.config.hold)
        self.lift = _Lift()

    def reset(self) -> None:
        self.hold.reset()
        self.lift.reset()

    def update(self, body: BodyFeatures) -> Detection | None:
        cfg = self.config
        arms = _both(body)
        if arms is None:
            self.hold.update(body.t, None, False)
            return None
        left, right = arms
        slack = cfg.hysteresis if self.hold.in_pose else 0.0
        up = min(left.up, right.up) - (cfg.hands_above_head - slack)
        straight = min(left.extension, right.extension) - (cfg.min_extension - slack)
        lifted = (
            self.lift.update(body.t, left, right, cfg.hands_above_head) <= cfg.lifted_within_s
            and self.lift.mean_extension >= cfg.lift_extension
        )
        # Arms lifted into the pose stop at the top; arms swinging through it (windmills, beats)
        # are still fast once it has been held min_hold_s, and that ends the pose.
        swinging = (
            self.hold.held_s(body.t) >= cfg.hold.min_hold_s
            and max(left.speed, right.speed) > cfg.max_top_speed_1_s
        )
        in_pose = up >= 0.0 and straight >= 0.0 and (lifted or self.hold.in_pose) and not swinging
        rising = max(left.rise, right.rise)
        at_apex = not math.isnan(rising) and rising <= cfg.apex_rise_1_s
        if not self.hold.update(body.t, in_pose, at_apex):
            return None
        confidence = margin_confidence(up / cfg.hysteresis, straight / cfg.hysteresis)
        return Detection(body.t, confidence, {})


class StopDetector:
    """Fires `stop` when both hands are put on the head and rest there."""

    def __init__(self, config: StopConfig | None = None) -> None:
        self.config = config or StopConfig()
        self.hold = PoseHold(self.config.hold)
        self.lift = _Lift()

    def reset(self) -> None:
        self.hold.reset()
        self.lift.reset()

    def update(self, body: BodyFeatures) -> Detection | None:
        cfg = self.config
        arms = _both(body)
        if arms is None:
            self.hold.update(body.t, None, False)
            return None
        left, right = arms
        slack = cfg.hysteresis if self.hold.in_pose else 0.0
        near = (cfg.max_hand_to_head + slack) - max(left.to_head, right.to_head)
        up = min(left.up, right.up) - (cfg.hands_above_head - slack)
        elbows = min(left.elbow_up, right.elbow_up) - (cfg.elbows_above_shoulders - slack)
        lifted = self.lift.update(body.t, left, right, cfg.hands_above_head) <= cfg.lifted_within_s
        behind = (cfg.max_ahead_of_head + slack) - max(left.ahead_of_head, right.ahead_of_head)
        in_pose = (
            near >= 0.0
            and up >= 0.0
            and elbows >= 0.0
            and behind >= 0.0
            and (lifted or self.hold.in_pose)
        )
        if not self.hold.update(body.t, in_pose, _settled(left, right, cfg.settle_speed_1_s)):
            return None
        h = cfg.hysteresis
        confidence = margin_confidence(near / h, up / h, elbows / h, behind / h)
        return Detection(body.t, confidence, {})
