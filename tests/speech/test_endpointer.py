"""The endpointer: utterances cut where a person pauses, noise and clicks ignored."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from perception.errors import CollabError
from speech.audio import AudioChunk, chunks_of
from speech.endpointer import Endpointer, EndpointerConfig, Utterance, level_db
from speech.wav import read_wav

CORPUS = Path(__file__).resolve().parents[2] / "recordings" / "speech"


def room(seconds: float, rng: np.random.Generator) -> np.ndarray:
    return rng.normal(0, 10, int(seconds * 16000))


def cut(stream: np.ndarray, config: EndpointerConfig | None = None) -> list[Utterance]:
    endpointer = Endpointer(config)
    samples = np.clip(np.round(stream), -32768, 32767).astype(np.int16)
    out = [u for c in chunks_of(samples) if (u := endpointer.accept(c)) is not None]
    last = endpointer.flush()
    return out + ([last] if last is not None else [])


def test_a_clip_with_two_utterances_is_cut_in_two() -> None:
    rng = np.random.default_rng(0)
    stop = read_wav(CORPUS / "stop" / "flite-slt.wav")
    left = read_wav(CORPUS / "left" / "flite-rms.wav")
    stream = np.concatenate([room(0.5, rng), stop, room(0.8, rng), left, room(0.5, rng)])
    utterances = cut(stream)
    assert len(utterances) == 2
    first, second = utterances
    assert first.t_start == pytest.approx(0.5, abs=0.06)
    assert first.t_end == pytest.approx(0.5 + len(stop) / 16000, abs=0.1)
    start_left = 0.5 + len(stop) / 16000 + 0.8
    assert second.t_start == pytest.approx(start_left, abs=0.06)
    assert second.t_cut - second.t_end == pytest.approx(0.2, abs=0.021)  # the hangover
    assert len(first.samples) == pytest.approx((first.t_cut - first.t0) * 16000, abs=1)
    assert 0.2 <= first.t_start - first.t0 <= 0.3  # the pre-roll keeps the onset


def test_digital_silence_inside_speech_does_not_lower_the_noise_floor() -> None:
    """The stop of this clip is 20 ms of zeros: a floor that fell to them let the room tone after
    the word through the gate, and the utterance ran on until webrtcvad's own hangover (70 ms)."""
    rng = np.random.default_rng(3)
    clip = read_wav(CORPUS / "stop" / "espeak-en-gb-m3-s150-p40.wav")
    assert level_db(AudioChunk(t=0.28, samples=clip[4480:4800])) < -90  # the zeros
    [only] = cut(np.concatenate([room(0.5, rng), clip, room(0.6, rng)]))
    assert only.t_end == pytest.approx(0.5 + len(clip) / 16000, abs=0.025)


def test_room_tone_and_a_click_are_no_utterance() -> None:
    rng = np.random.default_rng(1)
    stream = room(3.0, rng)
    stream[16000:16080] += 20000.0  # 5 ms click
    assert cut(stream) == []


def test_speech_running_into_the_end_is_flushed_and_long_speech_is_cut() -> None:
    rng = np.random.default_rng(2)
    clip = read_wav(CORPUS / "continue" / "flite-rms.wav").astype(np.float64)
    [only] = cut(np.concatenate([room(0.5, rng), clip]))
    assert only.t_cut == pytest.approx(0.5 + len(clip) / 16000, abs=0.021)
    long = np.concatenate([room(0.5, rng), np.tile(clip, 8)])
    pieces = cut(long, EndpointerConfig(max_utterance_s=1.0))
    assert all(p.t_cut - p.t_start <= 1.0 + 1e-9 for p in pieces) and len(pieces) >= 3


def test_the_level_is_in_dbfs() -> None:
    full = AudioChunk(t=0.0, samples=np.full(320, 32767, np.int16))
    assert level_db(full) == pytest.approx(0.0, abs=0.01)
    assert level_db(AudioChunk(t=0.0, samples=np.zeros(320, np.int16))) == -100.0


def test_bad_settings_are_refused() -> None:
    with pytest.raises(CollabError, match="aggressiveness 5: valid: 0-3"):
        EndpointerConfig(aggressiveness=5)
    with pytest.raises(CollabError, match="pre_roll_s must be >= start_window_s"):
        EndpointerConfig(pre_roll_s=0.0)  # had raised an IndexError at the first utterance
    with pytest.raises(CollabError, match="max_utterance_s must exceed hangover_s"):
        EndpointerConfig(max_utterance_s=0.1)
    with pytest.raises(CollabError, match=r"floor_window_s must be in \(0, 2\]"):
        EndpointerConfig(floor_window_s=0.0)
