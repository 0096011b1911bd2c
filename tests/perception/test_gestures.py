"""The recognizer on generated sequences: each built-in fires once on its gesture, at its action
point, and never on the distractors; where, which way and how tall the person is does not matter;
dropouts and unseen joints are survived."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from collab.sim.gesture_body import Person
from collab.sim.gesture_generator import DISTRACTORS, GESTURES, GeneratedGesture, generate
from perception.gesture_features import BodyTracker
from perception.gestures import BUILT_IN, GestureEvent, GestureRecognizer, RecognizerConfig
from perception.skeleton import Joint, SkeletonTrack

#: How late after the generator's action point each gesture may fire [s]: the held gestures
#: fire once the pose has been held (stop: 0.7 s on the head; point and handover: held still).
LATE_S = {"start": 0.5, "stop": 1.0, "point": 1.2, "handover": 1.2, "wave": 0.5}


def events_of(
    track: SkeletonTrack, recognizer: GestureRecognizer | None = None
) -> list[GestureEvent]:
    recognizer = recognizer or GestureRecognizer()
    return [event for i in range(len(track)) for event in recognizer.update(track[i])]


def varied(kind: str, seed: int, **kwargs: float) -> GeneratedGesture:
    rng = np.random.default_rng(seed)
    return generate(
        kind,
        rng=rng,
        speed=rng.uniform(0.75, 1.3),
        amplitude=rng.uniform(0.85, 1.15),
        **kwargs,  # type: ignore[arg-type]
    )


@pytest.mark.parametrize("kind", GESTURES)
@pytest.mark.parametrize("seed", range(6))
def test_each_built_in_fires_once_on_its_gesture_at_its_action_point(kind: str, seed: int) -> None:
    sequence = varied(kind, seed)
    events = events_of(sequence.track)
    assert [e.gesture for e in events] == [kind]
    (action_t, _), event = sequence.labels[0], events[0]
    assert action_t - 0.3 <= event.t <= action_t + LATE_S[kind]
    assert 0.0 <= event.confidence <= 1.0


@pytest.mark.parametrize("kind", DISTRACTORS)
@pytest.mark.parametrize("seed", range(6))
def test_no_built_in_fires_on_a_distractor(kind: str, seed: int) -> None:
    assert events_of(varied(kind, seed).track) == []


@pytest.mark.parametrize("kind", GESTURES)
def test_where_the_person_stands_faces_and_how_tall_they_are_does_not_matter(kind: str) -> None:
    people = [
        Person(height_m=1.75, position_m=(1.3, 0.0), yaw_rad=math.pi),
        Person(height_m=1.5, position_m=(0.9, -0.8), yaw_rad=2.4),
        Person(height_m=1.95, position_m=(1.6, 1.0), yaw_rad=-2.2),
    ]
    times = []
    for person in people:
        sequence = generate(kind, rng=np.random.default_rng(7), person=person)
        events = events_of(sequence.track)
        assert [e.gesture for e in events] == [kind], person
        times.append(events[0].t)
    assert max(times) - min(times) <= 0.2


def test_the_body_features_are_invariant_to_place_heading_and_size() -> None:
    """A track moved, turned about z and scaled about a floor point gives the same features."""
    track = varied("start", 3).track
    c, s = math.cos(1.1), math.sin(1.1)
    T = np.eye(4)
    T[:3, :3] = 1.3 * np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    T[:3, 3] = (0.7, -2.0, 0.4)
    moved = track.transformed(T, "world")
    first, second = BodyTracker(), BodyTracker()
    for i in range(len(track)):
        a, b = first.update(track[i]), second.update(moved[i])
        assert b.size == pytest.approx(1.3 * a.size)
        for arm_a, arm_b in ((a.left, b.left), (a.right, b.right)):
            values_a = [v for v in arm_a[3:] if not math.isnan(v)]
            values_b = [v for v in arm_b[3:] if not math.isnan(v)]
            np.testing.assert_allclose(values_b, values_a, atol=1e-9)


@pytest.mark.parametrize("kind", GESTURES)
def test_short_dropouts_do_not_split_or_lose_a_gesture(kind: str) -> None:
    hits = 0
    for seed in range(4):
        sequence = varied(kind, seed, dropout_rate=1.5)
        assert (~sequence.track.tracked).any()
        gestures = [e.gesture for e in events_of(sequence.track)]
        assert gestures.count(kind) <= 1 and set(gestures) <= {kind}
        hits += gestures.count(kind)
    assert hits >= 3


def test_unseen_hands_hold_the_pose_for_a_short_while() -> None:
    """Both hands unseen (confidence 0) for 0.2 s while they rest on the head: one stop."""
    sequence = varied("stop", 1)
    track = sequence.track
    confidence = track.confidence.copy()
    held = np.flatnonzero(
        (track.t > sequence.labels[0][0] + 0.1) & (track.t < sequence.labels[0][0] + 0.3)
    )
    confidence[np.ix_(held, [Joint.HAND_LEFT, Joint.HAND_RIGHT])] = 0.0
    blinded = dataclasses.replace(track, confidence=confidence)
    assert [e.gesture for e in events_of(blinded)] == ["stop"]


def test_point_gives_the_target_on_the_table_with_its_uncertainty() -> None:
    for seed in range(5):
        sequence = varied("point", seed)
        (event,) = events_of(sequence.track)
        target = np.array(event.params["target_m"])
        assert target[2] == pytest.approx(0.0, abs=1e-9)  # on the table top, z = 0
        error = np.linalg.norm(target[:2] - np.array(sequence.target_m)[:2])
        assert error < 0.1
        sigma = event.params["sigma_m"]
        assert 0.01 < sigma < 0.5
        covariance = np.array(event.params["covariance_m2"])
        assert np.allclose(covariance, covariance.T) and np.all(np.linalg.eigvalsh(covariance) > 0)


def test_the_table_height_is_a_parameter() -> None:
    sequence = varied("point", 2, table_height_m=0.1)
    config = RecognizerConfig(
        point=dataclasses.replace(RecognizerConfig().point, table_height_m=0.1)
    )
    (event,) = events_of(sequence.track, GestureRecognizer(config))
    assert event.params["target_m"][2] == pytest.approx(0.1)
    assert np.linalg.norm(np.subtract(event.params["target_m"], sequence.target_m)) < 0.1


def test_handover_gives_the_hand_position() -> None:
    sequence = varied("handover", 4)
    (event,) = events_of(sequence.track)
    i = int(np.searchsorted(sequence.track.t, event.t))
    arm = event.params["arm"]
    hand = sequence.track.positions[i, Joint.HAND_LEFT if arm == "left" else Joint.HAND_RIGHT]
    np.testing.assert_allclose(event.params["hand_m"], hand)


def test_a_gesture_held_long_fires_once() -> None:
    """A stop held 5 s is one event (the refractory period and the release both guard it)."""
    rng = np.random.default_rng(0)
    sequence = generate("stop", rng=rng, speed=0.3, tail_s=2.0)
    assert [e.gesture for e in events_of(sequence.track)] == ["stop"]


def test_a_repeated_gesture_fires_each_time() -> None:
    parts = [varied("start", seed) for seed in range(3)]
    offsets = np.cumsum([0.0] + [p.track.duration_s + 1 / 30 for p in parts[:-1]])
    track = SkeletonTrack(
        t=np.concatenate([p.track.t + o for p, o in zip(parts, offsets, strict=True)]),
        positions=np.concatenate([p.track.positions for p in parts]),
        confidence=np.concatenate([p.track.confidence for p in parts]),
        tracked=np.concatenate([p.track.tracked for p in parts]),
        frame="world",
    )
    assert [e.gesture for e in events_of(track)] == ["start"] * 3


def test_untracked_frames_alone_give_nothing() -> None:
    track = varied("idle", 0).track
    blank = dataclasses.replace(
        track, tracked=np.zeros(len(track), dtype=bool), positions=np.zeros_like(track.positions)
    )
    assert events_of(blank) == []


def test_the_recognizer_can_run_a_subset_and_refuses_unknown_names() -> None:
    recognizer = GestureRecognizer(RecognizerConfig(gestures=("stop",)))
    assert recognizer.gestures == ("stop",)
    assert events_of(varied("start", 0).track, recognizer) == []
    with pytest.raises(ValueError, match="unknown gestures \\['jump'\\]"):
        RecognizerConfig(gestures=("stop", "jump"))
    assert set(BUILT_IN) == set(GESTURES)


def test_goggles_are_not_a_stop_because_the_elbows_are_low_and_the_hands_ahead() -> None:
    """Hands round the eyes keep the elbows at shoulder height and the hands in front of the
    face; with the elbow rule loosened, they would be a stop."""
    loose = dataclasses.replace(RecognizerConfig().stop, elbows_above_shoulders=-1.0)
    track = varied("goggles", 0).track
    assert events_of(track) == []
    assert [
        e.gesture for e in events_of(track, GestureRecognizer(RecognizerConfig(stop=loose)))
    ] == ["stop"]


def test_a_stop_survives_one_forearm_folded_down_by_the_tracker() -> None:
    """Hands behind the head can make the tracker fold one forearm down from its raised elbow;
    the other hand on the head and both elbows raised still make one stop."""
    sequence = varied("stop", 2)
    track = sequence.track
    positions = track.positions.copy()
    action_t = sequence.labels[0][0]
    held = np.flatnonzero((track.t > action_t + 0.1) & (track.t < action_t + 1.0))
    elbow = positions[held, Joint.ELBOW_RIGHT]
    forearm = np.linalg.norm(positions[held, Joint.WRIST_RIGHT] - elbow, axis=1)[:, None]
    down = np.array([0.0, 0.0, -1.0])
    positions[held, Joint.WRIST_RIGHT] = elbow + forearm * down
    positions[held, Joint.HAND_RIGHT] = elbow + 1.3 * forearm * down
    folded = dataclasses.replace(track, positions=positions)
    assert [e.gesture for e in events_of(folded)] == ["stop"]


def test_beats_above_the_head_are_not_a_start_because_the_hands_rise_again() -> None:
    """Arms beaten up and down above the head pass through the start pose; the hands dipping and
    rising again rules them out (without that rule some beats would be a start)."""
    no_beat_rule = RecognizerConfig(
        gestures=("start",), start=dataclasses.replace(RecognizerConfig().start, pump=math.inf)
    )
    loose = []
    for seed in range(8):
        track = varied("beat", seed).track
        assert events_of(track) == []
        loose += [e.gesture for e in events_of(track, GestureRecognizer(no_beat_rule))]
    assert "start" in loose


def test_hands_held_together_are_aiming_not_a_start() -> None:
    """A recoil from aiming (both hands together) flicks straight arms above the head; only the
    hands' separation tells it from a start."""
    together = RecognizerConfig(
        start=dataclasses.replace(RecognizerConfig().start, min_hand_separation=0.0)
    )
    for seed in range(3):
        track = varied("shoot", seed).track
        assert events_of(track) == []
        assert [e.gesture for e in events_of(track, GestureRecognizer(together))] == ["start"]


def test_a_start_lifted_and_lowered_in_one_swing_fires_as_the_arms_come_down() -> None:
    """No hold at the top: the start fires when the arms come down, within 0.4 s of the top."""
    for seed in range(4):
        sequence = generate("start", rng=np.random.default_rng(seed), hold_s=0.0)
        (event,) = events_of(sequence.track)
        assert event.gesture == "start"
        assert 0.0 <= event.t - sequence.labels[0][0] <= 0.4


@pytest.mark.parametrize(
    ("section", "change", "message"),
    [
        ("start", {"hysteresis": 0.0}, "must be > 0"),
        ("start", {"still_fraction": 0.0}, "must be > 0"),
        ("start", {"max_bent_s": -0.1}, "must be >= 0"),
        ("stop", {"max_hand_to_head": -1.0}, "must be > 0"),
        ("stop", {"hold_s": -0.1}, "must be >= 0"),
        ("point", {"min_depression_deg": 80.0}, "min_depression_deg < max_depression_deg"),
        ("handover", {"robot_position_m": (0.0, 0.0)}, "needs 3 numbers"),
        ("wave", {"reversals": 0}, "reversals >= 1"),
    ],
)
def test_bad_thresholds_are_refused(section: str, change: dict, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        dataclasses.replace(getattr(RecognizerConfig(), section), **change)
