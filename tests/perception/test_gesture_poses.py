"""`start` and `stop` on body features scripted frame by frame: the rules that tell a lift of
outstretched arms from the wind-up of a beat, a lift and lower from arms bent over the head, and
hands on the head from hands round the eyes, each checked with the rule switched off too."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence

import numpy as np

from perception.gesture_features import ArmFeatures, BodyFeatures
from perception.gesture_poses import StartConfig, StartDetector, StopConfig, StopDetector

RATE_HZ = 30.0  # [Hz]
HEAD_ABOVE_SHOULDERS = 0.6  # [-] body sizes (the body size is 1 m here)

#: A pose of both arms, mirrored: hand height above the shoulders, distance between the hands,
#: arm extension, hand ahead of the head, hand-head distance, elbow height above the shoulders
#: (lengths in body sizes).
Pose = dict[str, float]
REST: Pose = {"z": -1.4, "sep": 1.0, "ext": 1.0, "ahead": 0.1, "to_head": 2.0, "elbow": -0.6}


def pose(**changes: float) -> Pose:
    return {**REST, **changes}


def frames(keys: Sequence[tuple[float, Pose]]) -> list[BodyFeatures]:
    """Body features at 30 Hz, each value linear between the keyframes ([s], pose); the hands'
    speed and rise from their positions' differences."""
    times = [k for k, _ in keys]
    t = np.arange(0.0, times[-1] + 1e-9, 1.0 / RATE_HZ)
    track = {name: np.interp(t, times, [p[name] for _, p in keys]) for name in REST}
    out, last = [], None
    for i, ti in enumerate(t):
        hands = {
            side: np.array([0.0, sign * track["sep"][i] / 2, track["z"][i]])
            for side, sign in (("left", 1.0), ("right", -1.0))
        }
        arms = {}
        for side, hand in hands.items():
            velocity = (hand - last[side]) * RATE_HZ if last is not None else np.zeros(3)
            arms[side] = ArmFeatures(
                valid=True,
                hand=hand,
                shoulder=np.array([0.0, math.copysign(0.2, hand[1]), 0.0]),
                up=track["z"][i] - HEAD_ABOVE_SHOULDERS,
                above_shoulder=track["z"][i],
                to_head=track["to_head"][i],
                ahead_of_head=track["ahead"][i],
                forward=track["ahead"][i],
                outward=abs(hand[1]) - 0.2,
                extension=track["ext"][i],
                elbow_up=track["elbow"][i],
                speed=float(np.linalg.norm(velocity)),
                rise=float(velocity[2]),
            )
        last = hands
        out.append(
            BodyFeatures(
                float(ti), True, 1.0, np.array([1.0, 0.0, 0.0]), np.zeros(3), arms["left"],
                arms["right"],
            )
        )  # fmt: skip
    return out


def fired(detector: StartDetector | StopDetector, body: list[BodyFeatures]) -> list[float]:
    return [found.t for b in body if (found := detector.update(b)) is not None]


#: Straight arms lifted from the sides to a V above the head, held, lowered.
V = pose(z=1.0, sep=2.6)
LIFT = [(0.0, REST), (0.5, REST), (1.0, V), (2.0, V), (2.5, REST)]


def test_a_lift_of_outstretched_arms_is_a_start_at_the_top() -> None:
    (t,) = fired(StartDetector(), frames(LIFT))
    assert 1.0 <= t <= 1.5


def test_a_wind_up_with_the_hands_together_then_opened_is_not_a_start() -> None:
    """Hands brought up together with bent arms and held there 0.3 s before the arms open into
    the V (the first beat of MSRC-12's "beat both"): without the wind-up rule it is a start."""
    together = pose(z=0.5, sep=0.8, ext=0.6)
    keys = [(0.0, REST), (0.5, REST), (0.9, together), (1.2, together), (1.5, V), (2.5, V)]
    assert fired(StartDetector(), frames(keys)) == []
    no_rule = StartDetector(StartConfig(max_bent_s=math.inf))
    assert len(fired(no_rule, frames(keys))) == 1


def test_arms_bent_on_the_way_up_with_the_hands_apart_are_still_a_start() -> None:
    """Some people swing bent arms up at their sides; with the hands apart that is no wind-up."""
    bent_apart = pose(z=0.4, sep=2.2, ext=0.6)
    keys = [(0.0, REST), (0.5, REST), (0.8, bent_apart), (1.1, bent_apart), (1.4, V), (2.5, V)]
    assert len(fired(StartDetector(), frames(keys))) == 1


def test_a_lift_and_lower_fires_as_the_arms_come_down_below_the_head() -> None:
    """A 0.1 s turn at the top, too short to be held still: it fires on the way down."""
    keys = [(0.0, REST), (0.5, REST), (1.0, V), (1.1, V), (1.6, REST)]
    (t,) = fired(StartDetector(), frames(keys))
    assert 1.1 <= t <= 1.5


def test_arms_bent_onto_the_head_from_a_lift_are_not_a_lift_and_lower() -> None:
    """Arms swung up straight and then bent down onto the head leave the start pose above the
    head, not going down past it: no start (a stop may follow)."""
    over_head = pose(z=1.1, sep=0.6, ext=0.95)
    on_head = pose(z=0.75, sep=0.5, ext=0.6)
    keys = [(0.0, REST), (0.5, REST), (1.0, V), (1.1, V), (1.4, over_head), (1.7, on_head)]
    start = StartConfig(still_s=1.0)  # only the lift and lower can fire in this short swing
    assert fired(StartDetector(start), frames(keys)) == []


def test_a_slow_lift_fires_once_the_hands_have_slowed_to_half_their_peak_speed() -> None:
    """A lift that never goes faster than 1.6 body sizes/s is "still" all the way up by the
    absolute threshold (2 /s), and the hands go on rising at 1 /s in the pose; it fires only once
    they have slowed below half their peak speed, at the top."""
    high = pose(z=1.3, sep=2.6)
    keys = [(0.0, REST), (0.5, REST), (2.0, pose(z=0.8, sep=2.6)), (2.5, high), (3.5, high)]
    (t,) = fired(StartDetector(), frames(keys))
    (early,) = fired(StartDetector(StartConfig(still_fraction=math.inf)), frames(keys))
    assert t >= 2.5 > early


#: Hands put on the head with the elbows out, or held round the eyes with the elbows raised.
ON_HEAD = pose(z=0.75, sep=0.5, ext=0.7, ahead=0.05, to_head=0.4, elbow=0.35)
EYES = pose(z=0.55, sep=0.5, ext=0.65, ahead=0.3, to_head=0.35, elbow=0.3)


def test_hands_on_the_head_are_a_stop_after_the_hold() -> None:
    (t,) = fired(StopDetector(), frames([(0.0, REST), (0.5, REST), (1.2, ON_HEAD), (3.0, ON_HEAD)]))
    assert 1.5 <= t <= 2.2


def test_hands_held_round_the_eyes_with_raised_elbows_are_not_a_stop() -> None:
    keys = [(0.0, REST), (0.5, REST), (1.2, EYES), (3.0, EYES)]
    assert fired(StopDetector(), frames(keys)) == []
    no_rule = StopDetector(dataclasses.replace(StopConfig(), eyes_ahead=math.inf))
    assert len(fired(no_rule, frames(keys))) == 1


def test_hands_passing_the_face_on_their_way_to_the_head_do_not_delay_the_stop() -> None:
    """The eyes are checked when the hold is up, so the hold counts from entering the pose."""
    direct = [(0.0, REST), (0.5, REST), (1.0, ON_HEAD), (3.0, ON_HEAD)]
    via_eyes = [(0.0, REST), (0.5, REST), (1.0, EYES), (1.3, EYES), (1.5, ON_HEAD), (3.0, ON_HEAD)]
    (t_direct,) = fired(StopDetector(), frames(direct))
    (t_via,) = fired(StopDetector(), frames(via_eyes))
    assert abs(t_via - t_direct) <= 0.2
