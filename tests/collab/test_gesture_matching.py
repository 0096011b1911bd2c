"""The gesture eval's protocol on small hand-made label and detection sets."""

from __future__ import annotations

import pytest

from collab.evals.gesture_matching import ClassCounts, Score, match_times, score_sequence

MAP = {"G1": "start", "G9": "stop"}


def test_each_action_point_matches_at_most_once() -> None:
    """Two detections near one label: one true positive, one false positive."""
    score = score_sequence(
        labels=[(10.0, "G1")],
        detections=[(10.1, "start"), (10.3, "start")],
        class_map=MAP,
        span_s=(0.0, 20.0),
        tolerance_s=0.5,
    )
    start = score.classes["start"]
    assert (start.true_positives, start.false_positives, start.false_negatives) == (1, 1, 0)
    assert start.precision == 0.5 and start.recall == 1.0
    assert start.f1 == pytest.approx(2 * 0.5 * 1.0 / 1.5)
    assert start.latencies_s == pytest.approx((0.1,))


def test_the_matching_is_maximal() -> None:
    """Greedy nearest matching would pair d=1.4 with l=1.0 and lose l=1.8; the protocol does not."""
    pairs = match_times([1.0, 1.8], [1.4, 0.6], tolerance_s=0.5)
    assert sorted(pairs) == [(0, 1), (1, 0)]


def test_a_detection_outside_the_tolerance_is_a_miss_and_a_false_positive() -> None:
    score = score_sequence(
        labels=[(5.0, "G9")],
        detections=[(5.6, "stop")],
        class_map=MAP,
        span_s=(0.0, 10.0),
        tolerance_s=0.5,
    )
    stop = score.classes["stop"]
    assert (stop.true_positives, stop.false_positives, stop.false_negatives) == (0, 1, 1)
    assert stop.f1 == 0.0 and stop.latency_ms_median is None
    assert score.false_triggers == 0  # near a stop label: a mistimed stop, not a false trigger


def test_detections_during_negative_gestures_are_false_triggers() -> None:
    score = score_sequence(
        labels=[(10.0, "G4"), (20.0, "G4")],
        detections=[(10.2, "stop"), (19.0, "start"), (25.0, "point")],
        class_map=MAP,
        span_s=(0.0, 30.0),
        tolerance_s=0.5,
    )
    assert score.false_triggers == 2  # point is not a mapped class: not scored at all
    assert score.negative_s == pytest.approx(30.0)
    assert score.false_triggers_per_min == pytest.approx(4.0)
    assert score.classes["start"].false_positives == 1


def test_negative_time_is_the_share_nearest_to_negative_labels() -> None:
    """Labels at 10 (G1) and 20 (G4) in 0-30 s: the G4 label owns 15-30 s."""
    score = score_sequence(
        labels=[(10.0, "G1"), (20.0, "G4")],
        detections=[(14.0, "start"), (16.0, "start")],
        class_map=MAP,
        span_s=(0.0, 30.0),
        tolerance_s=0.5,
    )
    assert score.negative_s == pytest.approx(15.0)
    assert score.false_triggers == 1  # 16 s is nearer G4; 14 s is a mistimed start
    assert score.classes["start"].false_negatives == 1


def test_a_sequence_without_labels_is_all_negative() -> None:
    score = score_sequence(
        labels=[], detections=[(1.0, "start")], class_map=MAP, span_s=(0.0, 60.0), tolerance_s=0.5
    )
    assert score.negative_s == 60.0 and score.false_triggers == 1


def test_scores_add_up() -> None:
    a = Score(classes={"start": ClassCounts(true_positives=2, latencies_s=(0.1, 0.2))})
    b = Score(
        classes={"start": ClassCounts(false_negatives=1, latencies_s=(0.3,))},
        false_triggers=1,
        negative_s=30.0,
    )
    total = a + b
    assert total.classes["start"].recall == pytest.approx(2 / 3)
    assert total.classes["start"].latency_ms_median == pytest.approx(200.0)
    assert total.false_triggers_per_min == pytest.approx(2.0)
    assert ClassCounts().precision is None and ClassCounts().f1 is None
    # never detected, or detected where nothing was labelled: F1 is 0, not unknown
    assert ClassCounts(false_negatives=3).f1 == 0.0 and ClassCounts(false_positives=2).f1 == 0.0
