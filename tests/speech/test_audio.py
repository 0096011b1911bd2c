"""Audio chunks, the WAV source, the microphone's errors and noise mixing at an SNR."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

from perception.errors import CollabError
from speech.audio import (
    CHUNK_S,
    CHUNK_SAMPLES,
    AudioChunk,
    MicrophoneSource,
    WavSource,
    active_power,
    chunks_of,
    mix_at_snr,
)
from speech.wav import write_wav


def test_a_chunk_is_20_ms_of_int16_and_read_only() -> None:
    chunk = AudioChunk(t=1.5, samples=np.zeros(CHUNK_SAMPLES, np.int16))
    assert chunk.t_end == pytest.approx(1.52)
    with pytest.raises(ValueError):
        chunk.samples[0] = 1
    with pytest.raises(CollabError, match=r"\(320,\) int16 samples"):
        AudioChunk(t=0.0, samples=np.zeros(160, np.int16))
    with pytest.raises(CollabError, match="float64"):
        AudioChunk(t=0.0, samples=np.zeros(CHUNK_SAMPLES))


def test_samples_cut_into_timed_chunks_with_the_last_padded() -> None:
    x = np.arange(1000, dtype=np.int16)
    chunks = list(chunks_of(x, t0=2.0))
    assert [c.t for c in chunks] == pytest.approx([2.0, 2.02, 2.04, 2.06])
    np.testing.assert_array_equal(np.concatenate([c.samples for c in chunks])[:1000], x)
    assert not chunks[-1].samples[1000 - 3 * CHUNK_SAMPLES :].any()


def test_a_wav_source_is_read_by_the_clock(tmp_path: Path) -> None:
    write_wav(tmp_path / "a.wav", np.ones(16000, np.int16))
    source = WavSource(tmp_path / "a.wav", t0=10.0)
    assert source.duration_s == pytest.approx(1.0)
    assert len(list(source)) == 50
    assert source.read(10.01) == []
    first = source.read(10.05)
    assert [c.t for c in first] == pytest.approx([10.0, 10.02])
    assert len(source.read(100.0)) == 48 and source.read(200.0) == []


def test_the_microphone_without_portaudio_is_a_clear_error(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    monkeypatch.setitem(sys.modules, "sounddevice", None)  # import fails as if not installed
    message = r"microphone: sounddevice is not usable .*collab\[mic\]"
    with pytest.raises(CollabError, match=message), MicrophoneSource():
        pass


@pytest.mark.parametrize("snr_db", [20.0, 10.0, 0.0])
def test_noise_is_mixed_at_the_asked_snr(snr_db: float) -> None:
    rng = np.random.default_rng(3)
    t = np.arange(16000) / 16000
    speech = np.zeros(24000)
    speech[4000:20000] = 8000 * np.sin(2 * np.pi * 300 * t) * np.hanning(16000)
    speech = speech.astype(np.int16)
    noise = rng.normal(0, 1000, 7000).astype(np.int16)  # shorter: it must loop
    mixed = mix_at_snr(speech, noise, snr_db=snr_db, rng=rng)
    added = mixed.astype(np.float64) - speech
    measured = 10 * np.log10(active_power(speech) / np.mean(added**2))
    assert measured == pytest.approx(snr_db, abs=0.05)


def test_the_speech_level_ignores_silence() -> None:
    x = np.zeros(32000)
    x[: CHUNK_SAMPLES * 10] = 1000.0
    assert active_power(x) == pytest.approx(1e6)
    assert pytest.approx(0.02) == CHUNK_S


def test_silent_noise_is_refused() -> None:
    with pytest.raises(CollabError, match="silent"):
        mix_at_snr(
            np.ones(100, np.int16), np.zeros(50, np.int16), snr_db=10, rng=np.random.default_rng()
        )
