"""The simulated microphone: a session's audio as 20 ms chunks, made as it is read."""

from __future__ import annotations

import tracemalloc
from pathlib import Path

import numpy as np
import pytest

from collab.sim.microphone import SimulatedMicrophone
from collab.sim.settings import MicrophoneConfig, UtteranceConfig
from speech.audio import CHUNK_SAMPLES
from speech.wav import SAMPLE_RATE_HZ, read_wav

VOICE = Path(__file__).resolve().parents[2] / "collab" / "scenarios" / "voice" / "stop_now.wav"


def microphone(duration_s: float, *, seed: int = 0, at_s: float = 1.3) -> SimulatedMicrophone:
    return SimulatedMicrophone(
        utterances=[UtteranceConfig(at_s=at_s, wav=str(VOICE))],
        duration_s=duration_s,
        config=MicrophoneConfig(noise_dbfs=-50.0),
        rng=np.random.default_rng(seed),
    )


def everything(mic: SimulatedMicrophone, step_s: float, until_s: float) -> np.ndarray:
    chunks = [c for t in np.arange(0.0, until_s + step_s, step_s) for c in mic.read(float(t))]
    times = np.array([c.t for c in chunks])
    np.testing.assert_allclose(np.diff(times), CHUNK_SAMPLES / SAMPLE_RATE_HZ)  # none lost
    assert all(len(c.samples) == CHUNK_SAMPLES and c.samples.dtype == np.int16 for c in chunks)
    return np.concatenate([c.samples for c in chunks])


def test_the_chunks_tile_the_session_and_end_with_it() -> None:
    mic = microphone(3.01)
    audio = everything(mic, 0.001, 4.0)
    assert len(audio) == 151 * CHUNK_SAMPLES  # 3.01 s in 20 ms chunks, the last one whole
    assert mic.read(100.0) == ()


def test_the_stream_does_not_depend_on_how_it_is_read() -> None:
    by_tick = everything(microphone(4.0), 0.001, 4.0)
    by_second = everything(microphone(4.0), 0.7, 4.0)
    np.testing.assert_array_equal(by_tick, by_second)
    assert not np.array_equal(by_tick, everything(microphone(4.0, seed=1), 0.001, 4.0))


def test_the_voice_is_at_its_time_over_noise_at_its_level() -> None:
    audio = everything(microphone(4.0), 0.02, 4.0).astype(float)
    voice = read_wav(VOICE).astype(float)
    first = round(1.3 * SAMPLE_RATE_HZ)
    noise = audio.copy()
    noise[first : first + len(voice)] -= voice  # what is left is the noise alone
    level_dbfs = 20 * np.log10(np.sqrt(np.mean(noise**2)) / 32768.0)
    assert level_dbfs == pytest.approx(-50.0, abs=0.3)
    spoken = audio[first : first + len(voice)]
    assert np.corrcoef(spoken, voice)[0, 1] > 0.99
    # the noise is duller than white: neighbouring samples are correlated (a 4-tap average: 3/4)
    assert np.corrcoef(noise[:-1], noise[1:])[0, 1] == pytest.approx(0.75, abs=0.02)


def test_a_long_session_holds_a_second_of_audio_not_the_session() -> None:
    tracemalloc.start()
    mic = microphone(2 * 3600.0)  # two hours: 230 MB of 16-bit audio, 1.8 GB as floats
    for t in np.arange(0.0, 5.0, 0.02):
        mic.read(float(t))
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    assert peak < 5e6, f"{peak / 1e6:.1f} MB"
