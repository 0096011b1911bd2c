"""Custom gestures: enrolment from three generated examples, the template file, the DTW kernel."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from collab.sim.gesture_generator import CUSTOM, DISTRACTORS, GESTURES, generate
from perception.errors import CollabError
from perception.gesture_dtw import (
    dtw_distance,
    dtw_gap_step,
    dtw_step,
    dtw_step_reference,
    start_column,
)
from perception.gesture_templates import (
    TEMPLATE_FEATURES,
    GestureTemplate,
    enrol,
    read_templates,
    write_templates,
)
from perception.gestures import GestureRecognizer
from perception.skeleton import SkeletonTrack


@pytest.fixture(scope="module")
def circle() -> GestureTemplate:
    rng = np.random.default_rng(11)
    examples = [generate("circle", rng=rng, speed=rng.uniform(0.8, 1.2)).track for _ in range(3)]
    return enrol("circle", examples)


def fired(kind: str, seed: int, template: GestureTemplate) -> list[str]:
    rng = np.random.default_rng(seed)
    sequence = generate(
        kind, rng=rng, speed=rng.uniform(0.8, 1.25), amplitude=rng.uniform(0.85, 1.15)
    )
    recognizer = GestureRecognizer(templates=[template])
    track = sequence.track
    return [e.gesture for i in range(len(track)) for e in recognizer.update(track[i])]


def test_a_gesture_through_tracker_dropouts_is_recognised(circle: GestureTemplate) -> None:
    """Bursts of 2-8 lost frames, twice a second: each is bridged, none restarts the match
    (restarted at 0.3 s and charged for the frames skipped, 5 of these 20 were missed)."""
    found = []
    for seed in range(300, 320):
        track = generate("circle", rng=np.random.default_rng(seed), dropout_rate=2.0).track
        assert not track.tracked.all()
        recognizer = GestureRecognizer(templates=[circle])
        found.append([e.gesture for i in range(len(track)) for e in recognizer.update(track[i])])
    assert found == [["circle"]] * 20


def test_a_stream_that_stops_for_longer_than_max_gap_s_restarts_the_matching(
    circle: GestureTemplate,
) -> None:
    """No frames at all for 3 s (a tracker that went silent) is no gap to bridge: bridged, its
    free steps would make a whole circle of nothing."""
    fired = []
    for seed in range(5):
        track = generate("clap", rng=np.random.default_rng(seed), lead_s=1.0, tail_s=3.0).track
        t0 = track.t[0] + 1.0
        recognizer = GestureRecognizer(templates=[circle])
        for i in range(len(track)):
            if not t0 <= track.t[i] < t0 + 3.0:
                fired += [e.gesture for e in recognizer.update(track[i]) if e.gesture == "circle"]
    assert fired == []


def test_the_custom_gesture_is_not_a_built_in() -> None:
    assert set(CUSTOM).isdisjoint(GESTURES)


@pytest.mark.parametrize("seed", range(100, 106))
def test_a_gesture_enrolled_from_three_examples_is_recognised(
    circle: GestureTemplate, seed: int
) -> None:
    assert fired("circle", seed, circle) == ["circle"]


@pytest.mark.parametrize("kind", GESTURES + DISTRACTORS)
def test_the_enrolled_gesture_does_not_fire_on_other_motions(
    circle: GestureTemplate, kind: str
) -> None:
    assert "circle" not in fired(kind, 200, circle)


def test_enrolment_needs_three_examples() -> None:
    track = generate("circle", rng=np.random.default_rng(0)).track
    with pytest.raises(ValueError, match="at least 3 examples"):
        enrol("circle", [track, track])


def test_a_template_named_like_a_built_in_is_refused(circle: GestureTemplate) -> None:
    clash = GestureTemplate(name="stop", examples=circle.examples, threshold=circle.threshold)
    with pytest.raises(ValueError, match="'stop' is already defined"):
        GestureRecognizer(templates=[clash])


def test_the_template_file_round_trips(tmp_path: Path, circle: GestureTemplate) -> None:
    path = tmp_path / "gestures.json"
    write_templates(path, [circle])
    (back,) = read_templates(path)
    assert back.name == "circle" and back.threshold == pytest.approx(circle.threshold)
    for a, b in zip(back.examples, circle.examples, strict=True):
        np.testing.assert_allclose(a, b, atol=1e-5)
    data = json.loads(path.read_text())
    assert data["format"] == "collab-gesture-templates" and data["version"] == 1
    assert data["features"] == list(TEMPLATE_FEATURES)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("not json", "not a JSON gesture template file"),
        ('{"format": "other"}', "not a gesture template file"),
        ('{"format": "collab-gesture-templates", "version": 9}', "version 9"),
        (
            '{"format": "collab-gesture-templates", "version": 1, "features": ["x"]}',
            '"features" must be',
        ),
    ],
)
def test_bad_template_files_say_what_is_wrong(tmp_path: Path, text: str, message: str) -> None:
    path = tmp_path / "bad.json"
    path.write_text(text)
    with pytest.raises(CollabError, match=message) as info:
        read_templates(path)
    assert "bad.json" in str(info.value)


def test_a_template_missing_a_key_is_named(tmp_path: Path, circle: GestureTemplate) -> None:
    path = tmp_path / "t.json"
    write_templates(path, [circle])
    data = json.loads(path.read_text())
    del data["gestures"][0]["threshold"]
    path.write_text(json.dumps(data))
    with pytest.raises(CollabError, match="gesture 1: missing key 'threshold'"):
        read_templates(path)


def test_the_dtw_kernel_equals_the_reference() -> None:
    rng = np.random.default_rng(0)
    template = rng.normal(size=(25, 8))
    fast, plain = start_column(25), start_column(25)
    out = np.empty(26)
    for x in rng.normal(size=(60, 8)):
        dtw_step(fast, x, template, out)
        fast, out = out, fast
        plain = dtw_step_reference(plain, x, template)
        np.testing.assert_allclose(fast, plain)


def test_the_streaming_cost_finds_the_template_inside_a_stream() -> None:
    """A copy of the template inside noise ends with a near-zero cost at its last frame."""
    rng = np.random.default_rng(1)
    template = np.cumsum(rng.normal(size=(20, 8)), axis=0)
    stream = np.concatenate([rng.normal(size=(15, 8)) * 5, template, rng.normal(size=(10, 8)) * 5])
    column = start_column(20)
    costs = []
    for x in stream:
        column = dtw_step_reference(column, x, template)
        costs.append(column[-1] / 20)
    assert int(np.argmin(costs)) == 15 + 20 - 1 and min(costs) == pytest.approx(0.0)
    assert dtw_distance(template, template) == 0.0


def test_frames_missed_in_the_middle_of_a_match_cost_nothing() -> None:
    """The template with six of its frames lost: the gap steps let the alignment advance over
    them, and the match ends at zero cost; without them it pays for each skipped frame."""
    rng = np.random.default_rng(2)
    template = np.cumsum(rng.normal(size=(20, 8)), axis=0)
    seen = [*template[:8], None, None, None, None, None, None, *template[14:]]
    bridged, charged = start_column(20), start_column(20)
    spare = np.empty(21)
    for x in seen:
        if x is None:
            dtw_gap_step(bridged, spare)
            bridged, spare = spare, bridged
            continue
        bridged = dtw_step_reference(bridged, x, template)
        charged = dtw_step_reference(charged, x, template)
    assert bridged[-1] == pytest.approx(0.0)
    assert charged[-1] / 20 > 1.0


def test_an_example_without_motion_or_too_short_is_refused() -> None:
    track = generate("circle", rng=np.random.default_rng(1)).track
    standing = SkeletonTrack(
        t=track.t,
        positions=np.repeat(track.positions[:1], len(track), axis=0),
        confidence=track.confidence,
        tracked=track.tracked,
        frame=track.frame,
    )
    with pytest.raises(ValueError, match="no motion"):
        enrol("circle", [track, track, standing])
    middle = slice(len(track) // 2, len(track) // 2 + 6)  # 0.2 s in the middle of the motion
    short = SkeletonTrack(
        t=track.t[middle],
        positions=track.positions[middle],
        confidence=track.confidence[middle],
        tracked=track.tracked[middle],
        frame=track.frame,
    )
    with pytest.raises(ValueError, match="of motion; an example is one performance of at least"):
        enrol("circle", [track, track, short])


def test_an_example_of_another_gesture_is_refused() -> None:
    rng = np.random.default_rng(12)
    circles = [generate("circle", rng=rng, speed=rng.uniform(0.8, 1.2)).track for _ in range(2)]
    wave = generate("wave", rng=rng).track
    with pytest.raises(ValueError, match="example 3 is far from the others"):
        enrol("circle", [*circles, wave])
