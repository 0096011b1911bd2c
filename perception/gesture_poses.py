"""The two-handed posture gestures: `start` (lift outstretched arms) and `stop` (hands on the head).

Both read body features divided by the body size (`gesture_features`), with hysteresis: a pose is
entered at its thresholds and left only `hysteresis` beyond them, so tracker noise at a threshold
does not split one pose into two. Each fires at most once per entry into its pose (the hands must
go back down below the shoulders before it can fire again) and not within `refractory_s` of its
last event.

`start` fires when the lift ends: at the top, once the hands have been still there for
`still_s` (slower than `still_speed_1_s` and than `still_fraction` of the lift's peak speed, so
a slow lift still creeping upwards has not ended), or, for people who lift and lower in one
swing, at the moment the arms come down past the head after stopping at the top. Arms that pump
up and down above the head, or beat in and out at head height (MSRC-12's "beat both"), are not a
start: the hands rise again after the top, or leave the pose sideways rather than downwards, or
were wound up first (held above the shoulders bent, with the hands together, before the arms
opened); nor are straight arms flicked up with the hands together (the recoil of aiming,
MSRC-12's "shoot").

`stop` fires once the hands have been on the head for `hold_s`. Its pose asks for bent arms and
both elbows raised: hands on the head put the elbows out to the sides, above the shoulders, while
hands held round the eyes ("goggles") keep them at shoulder height. Elbows at shoulder height
still make a stop when both hands are on or behind the head rather than in front of the face.
It takes the evidence from both arms: one hand may read low when the tracker folds that forearm
down behind the head, as long as its elbow stays raised and the other hand is on the head.
Hands held in front of the eyes and no higher than the head's centre do not fire even with the
elbows raised (goggles); the event waits until they are on the head.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from perception.gesture_features import ArmFeatures, BodyFeatures
from perception.gesture_hold import Detection, margin_confidence

FloatArray = np.ndarray
_MAX_STEP_S = 0.1  # [s] a longer step between seen frames (a dropout) counts as this long


@dataclass(frozen=True, kw_only=True)
class StartConfig:
    """`start`: both arms straight and both hands above the head, lifted into."""

    hands_above_head: float = 0.1  # [-] body sizes, both hands
    min_extension: float = 0.9  # [-] shoulder-wrist / arm length, both arms
    min_hand_separation: float = 0.4  # [-] body sizes: hands held together are aiming (shoot)
    hysteresis: float = 0.1  # [-] body sizes (extension: arm lengths)
    lifted_from: float = 0.0  # [-] body sizes: a lift starts with the hands below the shoulders
    lifted_within_s: float = 1.0  # [s] both hands were that low this recently
    bent_extension: float = 0.8  # [-] an arm less straight than this is bent ...
    bent_together: float = 2.0  # [-] body sizes: ... with the hands closer than this ...
    max_bent_s: float = 0.2  # [s] ... above the shoulders this long: a wind-up, not a lift
    apex_speed_1_s: float = 1.5  # [1/s] the hands slow below this at the top of a lift
    still_speed_1_s: float = 2.0  # [1/s] body sizes per second, both hands slower: still ...
    still_fraction: float = 0.5  # [-] ... and slower than this fraction of the lift's peak
    still_s: float = 0.2  # [s] held still this long at the top: fire
    pump: float = 0.1  # [-] body sizes: the hands rising again this much after the top: a beat
    lower_within_s: float = 1.0  # [s] arms lowered this soon after the top: a lift and lower
    lowering: float = 0.5  # [-] lowered: each hand's downward speed / its speed, at least
    refractory_s: float = 1.0  # [s]
    max_gap_s: float = 0.3  # [s] a dropout up to this long keeps the pose's state

    def __post_init__(self) -> None:
        _check_positive(
            self.hysteresis,
            self.lifted_within_s,
            self.apex_speed_1_s,
            self.still_speed_1_s,
            self.still_fraction,
            self.pump,
            self.lower_within_s,
        )
        _check_non_negative(self.max_bent_s, self.still_s, self.refractory_s, self.max_gap_s)


@dataclass(frozen=True, kw_only=True)
class StopConfig:
    """`stop`: both hands on the head, elbows raised, arms bent."""

    max_hand_to_head: float = 0.8  # [-] body sizes, a hand on the head
    hands_above_head: float = -0.3  # [-] body sizes, a hand on the head is no lower than this
    max_ahead_of_head: float = 0.6  # [-] body sizes: further ahead is held out, not on the head
    elbows_above_shoulders: float = 0.2  # [-] body sizes, both elbows
    low_elbows: float = 0.0  # [-] body sizes: elbows this high ...
    low_elbows_ahead: float = 0.25  # [-] body sizes: ... with both hands no further ahead
    max_extension: float = 0.9  # [-] both arms bent (a straight arm does not reach the head)
    eyes_ahead: float = 0.2  # [-] body sizes: both hands further ahead of the head ...
    eyes_up: float = 0.1  # [-] body sizes: ... and neither higher above it: at the eyes
    hysteresis: float = 0.1  # [-] body sizes (extension: arm lengths)
    lifted_from: float = 0.0  # [-] body sizes: the hands come up from below the shoulders
    lifted_within_s: float = 1.0  # [s] both hands were that low this recently
    hold_s: float = 0.7  # [s] held this long: fire
    refractory_s: float = 1.0  # [s]
    max_gap_s: float = 0.3  # [s] a dropout up to this long keeps the pose's state

    def __post_init__(self) -> None:
        _check_positive(self.hysteresis, self.max_hand_to_head, self.lifted_within_s)
        _check_non_negative(self.hold_s, self.refractory_s, self.max_gap_s)


def _check_positive(*values: float) -> None:
    if not all(v > 0 for v in values):
        raise ValueError(
            "hysteresis, distances, speeds [1/s] and times [s] of a gesture must be > 0"
        )


def _check_non_negative(*values: float) -> None:
    if not all(v >= 0 for v in values):
        raise ValueError("hold times, refractory periods and gaps [s] must be >= 0")


def _both(body: BodyFeatures) -> tuple[ArmFeatures, ArmFeatures] | None:
    if not (body.valid and body.left.valid and body.right.valid):
        return None
    return body.left, body.right


def _distance(a: FloatArray, b: FloatArray) -> float:
    return math.dist(a.tolist(), b.tolist())  # plain floats: numpy is slow on 3-vectors


def _fastest(left: ArmFeatures, right: ArmFeatures) -> float:
    """The faster hand's speed [1/s]; infinite while a speed is not known yet."""
    fastest = max(left.speed, right.speed)
    return math.inf if math.isnan(fastest) else fastest


class _Lift:
    """The last lift of the hands: when they were last low (`low` body sizes or more below the
    shoulders), and for how long since then the hands have been held up with an arm bent and
    the hands together (the wind-up of a beat, not a lift of outstretched arms). A raised pose
    counts only if it was lifted into."""

    def __init__(self, low: float, bent: float = 0.0, together: float = 0.0) -> None:
        self.low = low  # [-] body sizes, hand height above the shoulder
        self.bent = bent  # [-] an arm less straight than this is bent
        self.together = together  # [-] body sizes: hands closer than this are together
        self.reset()

    def reset(self) -> None:
        self.low_t = [-math.inf, -math.inf]  # [s] left, right
        self.bent_s = 0.0  # [s] held up bent and together since both hands were low
        self.peak_speed = 0.0  # [1/s] the faster hand's, since either hand was low
        self.last_t = -math.inf  # [s]
        self.both_low = False  # both hands low at the last update

    def update(
        self, t: float, left: ArmFeatures, right: ArmFeatures, top: float, size: float
    ) -> float:
        """The time since both hands were last low [s]; `top` is the height above the head
        [body sizes] where the lift ends and the pose begins; `size` the body size [m]."""
        lows = [arm.above_shoulder <= self.low for arm in (left, right)]
        for i, low in enumerate(lows):
            if low:
                self.low_t[i] = t
        self.both_low = all(lows)
        dt = min(max(t - self.last_t, 0.0), _MAX_STEP_S)
        self.last_t = t
        fastest = _fastest(left, right)
        known = 0.0 if math.isinf(fastest) else fastest  # [1/s]
        if any(lows):
            self.bent_s, self.peak_speed = 0.0, known
            return t - min(self.low_t)
        self.peak_speed = max(self.peak_speed, known)
        if min(left.up, right.up) < top and self._bent_together(left, right, size):
            self.bent_s += dt
        return t - min(self.low_t)

    def _bent_together(self, left: ArmFeatures, right: ArmFeatures, size: float) -> bool:
        if min(left.extension, right.extension) >= self.bent:
            return False
        return _distance(left.hand, right.hand) / size < self.together


class _Entry:
    """One entry into a pose: when, and whether it has fired or been ruled out."""

    def __init__(self) -> None:
        self.in_pose = False
        self.entered_t = math.nan  # [s]
        self.armed = True  # released (hands below the shoulders) since the last event
        self.last_known_t = -math.inf  # [s]
        self.last_event_t = -math.inf  # [s]

    def dropout(self, t: float, max_gap_s: float) -> None:
        """The pose is not known at t; past `max_gap_s` without it, the pose ends."""
        if t - self.last_known_t > max_gap_s:
            self.in_pose = False

    def fire(self, t: float, refractory_s: float) -> bool:
        if not self.armed or t - self.last_event_t < refractory_s:
            return False
        self.armed = False
        self.last_event_t = t
        return True


class StartDetector:
    """Fires `start` when outstretched arms are lifted above the head: at the top of the lift."""

    def __init__(self, config: StartConfig | None = None) -> None:
        self.config = config or StartConfig()
        self.reset()

    def reset(self) -> None:
        cfg = self.config
        self.lift = _Lift(cfg.lifted_from, cfg.bent_extension, cfg.bent_together)
        self.entry = _Entry()
        self._new_entry()

    def _new_entry(self) -> None:
        self.apex_t = math.nan  # [s] when the hands first slowed at the top
        self.peak = -math.inf  # [-] the highest mean hand height above the head in the pose
        self.trough = -math.inf  # [-] the lowest since that peak
        self.still_t = math.nan  # [s] since when both hands are still
        self.beat = False  # the hands rose again after the top: not a start
        self.margins = (0.0, 0.0)

    def update(self, body: BodyFeatures) -> Detection | None:
        cfg = self.config
        entry = self.entry
        arms = _both(body)
        if arms is None:
            entry.dropout(body.t, cfg.max_gap_s)
            return None
        t = body.t
        entry.last_known_t = t
        left, right = arms
        since_low = self.lift.update(t, left, right, cfg.hands_above_head, body.size)
        if self.lift.both_low:
            entry.armed = True
        slack = cfg.hysteresis if entry.in_pose else 0.0
        up = min(left.up, right.up) - (cfg.hands_above_head - slack)
        straight = min(left.extension, right.extension) - (cfg.min_extension - slack)
        apart = _distance(left.hand, right.hand) / body.size - (cfg.min_hand_separation - slack)
        raised = up >= 0.0 and straight >= 0.0 and apart >= 0.0
        if not entry.in_pose:
            lifted = since_low <= cfg.lifted_within_s
            lifted = lifted and self.lift.bent_s <= cfg.max_bent_s
            if not (raised and lifted):
                return None
            entry.in_pose, entry.entered_t = True, t
            self._new_entry()
        elif not raised:
            entry.in_pose = False
            # Lowered after stopping at the top (a lift and lower in one swing): the hands
            # left the pose below the head, both going down more than sideways. Beating arms
            # leave the pose sideways; arms bent or hands brought together over the head are
            # not lowered.
            lowered = up < 0.0 and all(
                -arm.rise >= cfg.lowering * arm.speed for arm in (left, right)
            )
            recent = t - self.apex_t <= cfg.lower_within_s
            if lowered and recent and not self.beat and entry.fire(t, cfg.refractory_s):
                return self._detection(t)
            return None
        self.margins = (up / cfg.hysteresis, straight / cfg.hysteresis)
        fastest = _fastest(left, right)
        height = 0.5 * (left.up + right.up)
        if math.isnan(self.apex_t) and fastest <= cfg.apex_speed_1_s:
            self.apex_t = t
        # A beat: the hands dip from their highest and rise again, each by at least `pump`.
        if height > self.peak:
            self.peak, self.trough = height, height
        elif self.peak - self.trough >= cfg.pump and height - self.trough >= cfg.pump:
            self.beat = True
        else:
            self.trough = min(self.trough, height)
        if fastest <= min(cfg.still_speed_1_s, cfg.still_fraction * self.lift.peak_speed):
            if math.isnan(self.still_t):
                self.still_t = t
        else:
            self.still_t = math.nan
        still = not math.isnan(self.still_t) and t - self.still_t >= cfg.still_s
        if still and not self.beat and entry.fire(t, cfg.refractory_s):
            return self._detection(t)
        return None

    def _detection(self, t: float) -> Detection:
        return Detection(t, margin_confidence(*self.margins), {})


class StopDetector:
    """Fires `stop` when both hands are put on the head and rest there."""

    def __init__(self, config: StopConfig | None = None) -> None:
        self.config = config or StopConfig()
        self.reset()

    def reset(self) -> None:
        self.lift = _Lift(self.config.lifted_from)
        self.entry = _Entry()

    def _on_head(self, arm: ArmFeatures, slack: float) -> float:
        """How far a hand is inside the on-the-head region [body sizes] (< 0: outside)."""
        cfg = self.config
        return min(
            cfg.max_hand_to_head + slack - arm.to_head,
            arm.up - (cfg.hands_above_head - slack),
            cfg.max_ahead_of_head + slack - arm.ahead_of_head,
        )

    def update(self, body: BodyFeatures) -> Detection | None:
        cfg = self.config
        entry = self.entry
        arms = _both(body)
        if arms is None:
            entry.dropout(body.t, cfg.max_gap_s)
            return None
        t = body.t
        entry.last_known_t = t
        left, right = arms
        since_low = self.lift.update(t, left, right, cfg.hands_above_head, body.size)
        if self.lift.both_low:
            entry.armed = True
        slack = cfg.hysteresis if entry.in_pose else 0.0
        elbows = min(left.elbow_up, right.elbow_up) - (cfg.elbows_above_shoulders - slack)
        bent = cfg.max_extension + slack - max(left.extension, right.extension)
        # One forearm may be folded down by the tracker: the better hand must be on the head,
        # the other either on it too or below its own raised elbow.
        (worse, worse_arm), (better, _) = sorted(
            ((self._on_head(left, slack), left), (self._on_head(right, slack), right)),
            key=lambda pair: pair[0],
        )
        folded = worse_arm.above_shoulder < worse_arm.elbow_up  # the hand below its elbow
        hands = better if worse < 0.0 and folded else worse
        # Elbows lower than that are still a stop with both hands on or behind the head's
        # centre line, not in front of the face.
        low_elbows = min(left.elbow_up, right.elbow_up) - (cfg.low_elbows - slack)
        behind = cfg.low_elbows_ahead + slack - max(left.ahead_of_head, right.ahead_of_head)
        elbows = max(elbows, min(low_elbows, behind))
        in_pose = elbows >= 0.0 and hands >= 0.0 and bent >= 0.0
        if not entry.in_pose:
            if not (in_pose and since_low <= cfg.lifted_within_s):
                return None
            entry.in_pose, entry.entered_t = True, t
        elif not in_pose:
            entry.in_pose = False
            return None
        if t - entry.entered_t < cfg.hold_s or _at_the_eyes(left, right, cfg):
            return None
        if not entry.fire(t, cfg.refractory_s):
            return None
        h = cfg.hysteresis
        return Detection(t, margin_confidence(elbows / h, hands / h, bent / h), {})


def _at_the_eyes(left: ArmFeatures, right: ArmFeatures, cfg: StopConfig) -> bool:
    """Both hands in front of the face and neither above the head's centre: held round the eyes
    (goggles), not on the head. It holds back the event, not the pose's entry: hands on their
    way to the head pass the face, and the hold counts from entering the pose."""
    in_front = min(left.ahead_of_head, right.ahead_of_head) > cfg.eyes_ahead
    return in_front and max(left.up, right.up) < cfg.eyes_up
