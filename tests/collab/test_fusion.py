"""Fusion: deictic voice binds to pointing, the safer command wins a conflict, agreement merges,
every decision is noted with both inputs."""

from __future__ import annotations

import pytest

from collab.fusion import Command, Fusion, FusionConfig, VoiceInput
from perception.gestures import GestureEvent

TARGET = (0.5, 0.2, 0.0)


def point(t: float) -> GestureEvent:
    return GestureEvent(gesture="point", t=t, confidence=0.9, params={"target_m": TARGET})


def gesture(name: str, t: float) -> GestureEvent:
    return GestureEvent(gesture=name, t=t, confidence=0.9, params={})


def said(intent: str | None, text: str, t: float) -> VoiceInput:
    return VoiceInput(intent=intent, text=text, confidence=0.8, t=t)


def run(fusion: Fusion, until: float, step: float = 0.01) -> list[Command]:
    out = []
    for i in range(round(until / step) + 1):
        out += fusion.update(i * step)
    return out


def test_a_point_alone_is_a_point_command_after_the_conflict_window() -> None:
    fusion = Fusion()
    fusion.gesture(point(1.0))
    assert fusion.update(1.3) == []
    (command,) = fusion.update(1.41)
    assert command.name == "point" and command.data["target_m"] == TARGET
    assert command.inputs == ("gesture point at 1.00 s",) and command.sources == "gesture"


@pytest.mark.parametrize("voice_t", [2.0, 0.2])  # said after the point, and before it
def test_put_it_there_binds_to_a_point_within_the_window(voice_t: float) -> None:
    fusion = Fusion()
    fusion.gesture(point(1.0))
    fusion.voice(said("put_there", "put it there", voice_t))
    commands = run(fusion, 4.0)
    place = [c for c in commands if c.name == "place"]
    assert len(place) == 1 and place[0].data["target_m"] == TARGET
    assert place[0].sources == "gesture+voice"
    assert 'voice "put it there"' in place[0].inputs[0] and "gesture point" in place[0].inputs[1]
    assert any("at the point" in note for note in fusion.notes)


def test_a_point_that_is_no_command_is_still_the_target_of_put_it_there() -> None:
    """A point the session took for reaching (during a handover) issues nothing of its own."""
    fusion = Fusion()
    fusion.pointed(point(1.0))
    assert run(fusion, 4.0) == []
    fusion = Fusion()
    fusion.pointed(point(1.0))
    fusion.voice(said("put_there", "put it there", 2.0))
    (place,) = run(fusion, 4.0)
    assert place.name == "place" and place.data["target_m"] == TARGET
    assert place.inputs == ('voice "put it there" at 2.00 s', "gesture point at 1.00 s")


def test_a_point_that_was_no_command_yields_to_a_later_one() -> None:
    """1.3 s before the speech (a hand held low read as pointing): not the target when the
    person points 0.9 s after the speech; the target when nothing else comes within 1 s."""
    fusion = Fusion()
    fusion.pointed(point(0.0))
    fusion.voice(said("put_there", "put it there", 1.3))
    late = GestureEvent(gesture="point", t=2.2, confidence=0.9, params={"target_m": (0.4, 0.3, 0)})
    commands = run(fusion, 2.1)
    fusion.gesture(late)
    for i in range(211, 401):
        commands += fusion.update(i * 0.01)
    [place] = [c for c in commands if c.name == "place"]
    assert place.data["target_m"] == (0.4, 0.3, 0)
    fusion = Fusion()
    fusion.pointed(point(0.0))
    fusion.voice(said("put_there", "put it there", 1.3))
    [place] = [c for c in run(fusion, 4.0) if c.name == "place"]
    assert place.data["target_m"] == TARGET and place.t >= 2.3  # [s] the speech + 1 s


def test_a_point_up_to_the_window_before_the_speech_binds_though_the_speech_comes_late() -> None:
    """The recognizer's event comes 0.2 s after the end of speech: a point 1.9 s before it is
    still kept (it had been forgotten 2 s after it happened)."""
    fusion = Fusion()
    fusion.gesture(point(1.0))
    commands = run(fusion, 3.1)
    fusion.voice(said("put_there", "put it there", 2.9))
    for i in range(311, 501):
        commands += fusion.update(i * 0.01)
    assert [c.name for c in commands] == ["point", "place"]


def test_a_point_binds_one_deictic_command_only() -> None:
    """ "put it there" and, 1.7 s later, "go there": the point went to the first."""
    fusion = Fusion()
    fusion.gesture(point(1.0))
    fusion.voice(said("put_there", "put it there", 1.2))
    fusion.voice(said("go_there", "go there", 2.9))
    assert [c.name for c in run(fusion, 6.0)] == ["place"]


def test_a_point_that_was_no_command_binds_within_a_short_deictic_window() -> None:
    fusion = Fusion(FusionConfig(deictic_window_s=0.8))
    fusion.pointed(point(1.9))
    fusion.voice(said("put_there", "put it there", 2.0))
    assert [c.name for c in run(fusion, 4.0)] == ["place"]


def test_a_deictic_command_without_pointing_is_dropped_and_says_why() -> None:
    fusion = Fusion()
    fusion.voice(said("go_there", "go there", 1.0))
    assert run(fusion, 4.0) == []
    assert any("dropped: no pointing within 2.0 s" in note for note in fusion.notes)


def test_a_point_too_far_in_time_does_not_bind() -> None:
    fusion = Fusion()
    fusion.gesture(point(1.0))
    fusion.voice(said("put_there", "put it there", 3.5))
    assert [c.name for c in run(fusion, 7.0)] == ["point"]


def test_voice_stop_beats_a_handover_gesture_at_once() -> None:
    fusion = Fusion()
    fusion.gesture(gesture("handover", 1.0))
    fusion.voice(said("stop", "stop", 1.1))
    (command,) = fusion.update(1.1)  # stop does not wait for the window
    assert command.name == "stop"
    assert run(fusion, 3.0) == []  # the handover was dropped
    (note,) = [n for n in fusion.notes if "conflict" in n]
    assert "gesture handover" in note and 'voice "stop"' in note and "stop wins" in note


@pytest.mark.parametrize(("resume_t", "issued"), [(1.0, ["stop"]), (0.8, ["stop"]),
                                                  (1.2, ["stop", "resume"])])  # fmt: skip
def test_a_stop_takes_back_a_command_of_the_same_modality_said_before_it(
    resume_t: float, issued: list[str]
) -> None:
    """ "resume, stop now" (one utterance: both end together; or two, 0.2 s apart): the stop,
    and no resume once the window is over. A resume said after the stop is the person's."""
    fusion = Fusion()
    fusion.voice(said("resume", "resume", resume_t))
    fusion.voice(said("stop", "stop now", 1.0))
    assert [c.name for c in run(fusion, 3.0)] == issued
    assert any("resume" in n and "dropped" in n for n in fusion.notes) is (resume_t <= 1.0)


@pytest.mark.parametrize("voice_first", [True, False])
def test_the_safer_of_two_disagreeing_commands_wins_whichever_comes_first(
    voice_first: bool,
) -> None:
    fusion = Fusion()
    voice, hands = said("follow", "follow me", 1.0), gesture("stop", 1.1)
    if voice_first:
        fusion.voice(voice)
        fusion.gesture(hands)
    else:
        fusion.gesture(hands)
        fusion.voice(voice)
    assert [c.name for c in run(fusion, 3.0)] == ["stop_collaboration"]
    assert any("stop_collaboration wins, the safer" in n for n in fusion.notes)


def test_a_late_less_safe_command_does_not_undo_an_issued_stop() -> None:
    fusion = Fusion()
    fusion.voice(said("stop", "stop", 1.0))
    assert [c.name for c in fusion.update(1.0)] == ["stop"]
    fusion.gesture(gesture("start", 1.2))
    assert run(fusion, 3.0) == []


def test_agreeing_modalities_give_one_command_with_both_inputs() -> None:
    fusion = Fusion()
    fusion.gesture(gesture("start", 1.0))
    fusion.voice(said("start_collaboration", "start collaboration", 1.2))
    (command,) = run(fusion, 3.0)
    assert command.name == "start_collaboration" and command.sources == "gesture+voice"
    assert len(command.inputs) == 2


def test_commands_far_apart_in_time_do_not_interact() -> None:
    fusion = Fusion()
    fusion.gesture(gesture("handover", 1.0))
    fusion.voice(said("left", "left", 2.0))
    commands = run(fusion, 3.0)
    assert [c.name for c in commands] == ["handover", "nudge"]
    assert commands[1].data["direction"] == "left"


def test_rejected_speech_and_commandless_intents_only_leave_notes() -> None:
    fusion = Fusion()
    fusion.voice(said(None, "stop", 1.0))
    fusion.voice(said("yes", "yes", 1.5))
    assert run(fusion, 3.0) == []
    assert fusion.notes == [
        'voice "stop" at 1.00 s: rejected (0.80)',
        'voice "yes" at 1.50 s: intent yes asks for no command',
    ]


def test_windows_must_not_be_negative() -> None:
    with pytest.raises(ValueError, match=">= 0"):
        FusionConfig(conflict_window_s=-0.1)
