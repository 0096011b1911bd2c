"""Speech in Rerun: voice events as TextLog lines and the audio level as a plot, read back."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import rerun as rr
from rerun.chunk import RrdReader

from collab.viz import AUDIO_LEVEL, SPEECH_EVENTS, log_audio_levels, log_voice_event
from speech.audio import chunks_of
from speech.recognizers import VoiceEvent


def read(path: Path, entity: str, column: str) -> list[object]:
    values: list[object] = []
    for chunk in RrdReader(str(path)).stream():
        if chunk.entity_path == "/" + entity and not chunk.is_static:
            batch = chunk.to_record_batch()
            for row in batch.column(column).to_pylist():
                values.extend(row)
    return values


def test_utterances_and_the_audio_level_are_logged(tmp_path: Path) -> None:
    path = tmp_path / "speech.rrd"
    rec = rr.RecordingStream("collab-test")
    rec.set_sinks(rr.FileSink(str(path)))
    accepted = VoiceEvent(
        intent="stop", text="stop", confidence=0.9, t_start=1.0, t_end=1.4, t_event=1.6
    )
    rejected = VoiceEvent(
        intent=None, text="stock", confidence=0.0, t_start=3.0, t_end=3.3, t_event=3.5
    )
    log_voice_event(rec, accepted, tick=1600)
    log_voice_event(rec, rejected)
    loud = np.full(16000, 3277, np.int16)  # -20 dBFS
    log_audio_levels(rec, list(chunks_of(loud, t0=1.0)))
    rec.flush()
    rec.disconnect()

    texts = read(path, SPEECH_EVENTS, "TextLog:text")
    assert texts == [
        "voice: 'stop' -> stop (confidence 0.90, speech 1.00-1.40 s)",
        "voice: 'stock' rejected (confidence 0.00, speech 3.00-3.30 s)",
    ]
    assert read(path, SPEECH_EVENTS, "TextLog:level") == ["INFO", "DEBUG"]
    levels = read(path, AUDIO_LEVEL, "Scalars:scalars")
    assert len(levels) == 50
    assert levels == pytest.approx([-20.0] * 50, abs=0.01)


def test_a_session_logs_the_microphone_level_and_what_was_said(tmp_path: Path) -> None:
    """The guiding scenario's first 2.5 s: room noise at -55 dBFS, "start collaboration" at
    0.5 s; the .rrd holds one level per 20 ms chunk and the utterance's line."""
    from collab.cli import main

    path = tmp_path / "g.rrd"
    assert main(["run", "guiding", "--duration", "2.5", "--save", str(path), "--quiet"]) == 0
    levels = np.array(read(path, AUDIO_LEVEL, "Scalars:scalars"), dtype=float)
    assert len(levels) == pytest.approx(2.5 / 0.02, abs=2)
    assert np.median(levels) == pytest.approx(-55.0, abs=3.0)  # the noise floor
    assert levels.max() > -40.0  # the speech
    texts = read(path, SPEECH_EVENTS, "TextLog:text")
    assert any(
        str(t).startswith("voice: 'start collaboration' -> start_collaboration") for t in texts
    )
