"""The gesture generator: seeded, labelled inside its tracks, bodies of the asked size and place."""

from __future__ import annotations

import math

import numpy as np
import pytest

from collab.sim.gesture_body import Person, solve_arm
from collab.sim.gesture_generator import CUSTOM, DISTRACTORS, GESTURES, generate
from perception.skeleton import Joint


@pytest.mark.parametrize("kind", GESTURES + DISTRACTORS + CUSTOM)
def test_a_sequence_is_seeded_and_labelled_inside_its_track(kind: str) -> None:
    a = generate(kind, rng=np.random.default_rng(4))
    b = generate(kind, rng=np.random.default_rng(4))
    np.testing.assert_array_equal(a.track.positions, b.track.positions)
    assert a.track.frame == "world" and np.all(np.diff(a.track.t) > 0)
    if kind in DISTRACTORS:
        assert a.labels == ()
    else:
        ((t, gesture),) = a.labels
        assert gesture == kind and a.track.t[0] < t < a.track.t[-1]


def test_the_body_has_the_asked_height_place_and_facing() -> None:
    person = Person(height_m=1.6, position_m=(1.0, 0.5), yaw_rad=math.pi / 2)
    sequence = generate("idle", rng=np.random.default_rng(0), person=person, noise_m=0.0)
    p = sequence.track.positions[0]
    assert p[Joint.HEAD, 2] - person.floor_z_m == pytest.approx(0.9 * 1.6)
    np.testing.assert_allclose(p[Joint.HIP_CENTER, :2], (1.0, 0.5), atol=0.02)
    # Facing +y: the person's left is -x.
    assert p[Joint.SHOULDER_LEFT, 0] < p[Joint.SHOULDER_RIGHT, 0]
    torso = np.linalg.norm(p[Joint.SHOULDER_CENTER] - p[Joint.HIP_CENTER])
    assert torso == pytest.approx(0.24 * 1.6)


def test_the_arm_keeps_its_bone_lengths_and_a_far_goal_straightens_it() -> None:
    shoulder = np.zeros(3)
    for goal in ([0.3, 0.1, -0.2], [2.0, 0.0, 0.0]):
        elbow, wrist, hand = solve_arm(
            shoulder, np.array(goal), np.array([0, 0, -1.0]), 0.26, 0.23, 0.09
        )
        assert np.linalg.norm(elbow - shoulder) == pytest.approx(0.26)
        assert np.linalg.norm(wrist - elbow) == pytest.approx(0.23)
        assert np.linalg.norm(hand - wrist) == pytest.approx(0.09)
    assert np.linalg.norm(wrist) == pytest.approx(0.49)  # the far goal: straight, aimed at it
    np.testing.assert_allclose(wrist / np.linalg.norm(wrist), [1.0, 0.0, 0.0])


def test_dropouts_are_untracked_zero_rows() -> None:
    sequence = generate("start", rng=np.random.default_rng(2), dropout_rate=2.0)
    lost = ~sequence.track.tracked
    assert lost.any()
    assert np.all(sequence.track.positions[lost] == 0.0)
    assert np.all(sequence.track.confidence[lost] == 0.0)


def test_the_point_target_is_on_the_table_in_front_of_the_person() -> None:
    person = Person(position_m=(1.4, 0.2))
    sequence = generate("point", rng=np.random.default_rng(3), person=person, table_height_m=0.05)
    assert sequence.target_m is not None
    assert sequence.target_m[2] == pytest.approx(0.05)
    assert sequence.target_m[0] < 1.4  # between the person and the robot


def test_an_unknown_kind_is_refused() -> None:
    with pytest.raises(ValueError, match="unknown gesture 'jump'"):
        generate("jump", rng=np.random.default_rng(0))


def test_the_hold_can_be_asked_for_and_must_not_be_negative() -> None:
    """A start with no hold spends no time at the top; one held 1 s spends about that."""

    def top_s(hold_s: float) -> float:
        sequence = generate("start", rng=np.random.default_rng(1), hold_s=hold_s, noise_m=0.0)
        p = sequence.track.positions
        high = p[:, Joint.HAND_LEFT, 2] > p[:, Joint.HEAD, 2] + 0.2
        return float(high.sum() / 30.0)

    assert top_s(1.0) - top_s(0.0) == pytest.approx(1.0, abs=0.1)
    with pytest.raises(ValueError, match="hold_s must be >= 0"):
        generate("stop", rng=np.random.default_rng(0), hold_s=-1.0)
