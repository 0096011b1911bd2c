"""The simulated microphone: the scenario's utterances placed on the session clock, over noise.

The stream (16 kHz mono PCM16, the whole session's length) is made once: low-passed Gaussian
noise at the configured level (its own random stream, so a replay hears the same), plus each
utterance's samples added from its start time. `read(t)` gives the 20 ms chunks that ended by t.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from collab.sim.settings import MicrophoneConfig, UtteranceConfig
from perception.errors import CollabError
from speech.audio import CHUNK_SAMPLES, AudioChunk
from speech.wav import SAMPLE_RATE_HZ, read_wav

FULL_SCALE = 32768.0  # [-] int16


class SimulatedMicrophone:
    def __init__(
        self,
        *,
        utterances: Sequence[UtteranceConfig],
        duration_s: float,  # [s] of the session
        config: MicrophoneConfig,
        rng: np.random.Generator,
    ) -> None:
        n = math.ceil(duration_s * SAMPLE_RATE_HZ / CHUNK_SAMPLES) * CHUNK_SAMPLES
        noise = rng.standard_normal(n)
        noise = np.convolve(noise, np.ones(4) / 4.0, mode="same")  # duller than white: a hum
        rms = float(np.sqrt(np.mean(noise**2))) or 1.0
        stream = noise * (FULL_SCALE * 10.0 ** (config.noise_dbfs / 20.0) / rms)
        self.utterances: list[tuple[float, float, str]] = []  # (start, end [s], file)
        for utterance in utterances:
            path = Path(utterance.wav)
            if not path.is_file():
                raise CollabError(f"utterance {utterance.wav}: no such WAV file")
            samples = read_wav(path).astype(np.float64) * 10.0 ** (utterance.gain_db / 20.0)
            start = round(utterance.at_s * SAMPLE_RATE_HZ)
            end = min(start + len(samples), n)
            if start < n:
                stream[start:end] += samples[: end - start]
            self.utterances.append(
                (utterance.at_s, utterance.at_s + len(samples) / SAMPLE_RATE_HZ, path.name)
            )
        self.samples = np.clip(np.round(stream), -32768, 32767).astype(np.int16)
        self._next = 0  # the next chunk to deliver

    def read(self, t: float) -> tuple[AudioChunk, ...]:
        """The chunks that ended by time t [s] and were not read before."""
        chunks = []
        while True:
            start = self._next * CHUNK_SAMPLES
            if start >= len(self.samples):
                break
            t_end = (start + CHUNK_SAMPLES) / SAMPLE_RATE_HZ
            if t_end > t + 1e-9:
                break
            chunks.append(
                AudioChunk(
                    t=start / SAMPLE_RATE_HZ,
                    samples=self.samples[start : start + CHUNK_SAMPLES],
                )
            )
            self._next += 1
        return tuple(chunks)
