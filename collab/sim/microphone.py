"""The simulated microphone: the scenario's utterances placed on the session clock, over noise.

The stream (16 kHz mono PCM16, the session's length) is made one block at a time as the session
reads it, so a long session holds only the utterances and one second of audio: Gaussian noise
through a four-sample moving average (duller than white: a hum) at the configured level, from
its own random stream (a rerun with the seed hears the same), plus each utterance's samples
from its start time. `read(t)` gives the 20 ms chunks that ended by t.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from collab.sim.settings import MicrophoneConfig, UtteranceConfig
from perception.errors import CollabError
from perception.files import is_file
from speech.audio import CHUNK_SAMPLES, AudioChunk
from speech.wav import SAMPLE_RATE_HZ, read_wav

FULL_SCALE = 32768.0  # [-] int16
HUM_TAPS = 4  # [samples] of the moving average that dulls the noise
#: [-] RMS of unit Gaussian noise through that average: sqrt(taps * (1 / taps)^2)
HUM_RMS = 1.0 / math.sqrt(HUM_TAPS)
BLOCK_CHUNKS = 50  # [chunks] made at a time (1 s)


class SimulatedMicrophone:
    def __init__(
        self,
        *,
        utterances: Sequence[UtteranceConfig],
        duration_s: float,  # [s] of the session
        config: MicrophoneConfig,
        rng: np.random.Generator,
    ) -> None:
        self.n_chunks = math.ceil(duration_s * SAMPLE_RATE_HZ / CHUNK_SAMPLES)
        self.n_samples = self.n_chunks * CHUNK_SAMPLES
        self._rng = rng
        self._scale = FULL_SCALE * 10.0 ** (config.noise_dbfs / 20.0) / HUM_RMS
        self._tail = np.zeros(HUM_TAPS - 1)  # the raw noise before the next block
        self.utterances: list[tuple[float, float, str]] = []  # (start, end [s], file)
        self._sounds: list[tuple[int, np.ndarray]] = []  # (first sample, samples)
        for utterance in utterances:
            path = Path(utterance.wav)
            if not is_file(path):
                raise CollabError(f"utterance {utterance.wav}: no such WAV file")
            samples = read_wav(path).astype(np.float64) * 10.0 ** (utterance.gain_db / 20.0)
            self._sounds.append((round(utterance.at_s * SAMPLE_RATE_HZ), samples))
            self.utterances.append(
                (utterance.at_s, utterance.at_s + len(samples) / SAMPLE_RATE_HZ, path.name)
            )
        self._block = np.zeros(0, dtype=np.int16)
        self._block_start = 0  # [samples] where the block in hand starts
        self._next = 0  # the next chunk to deliver

    def read(self, t: float) -> tuple[AudioChunk, ...]:
        """The chunks that ended by time t [s] and were not read before."""
        chunks = []
        while self._next < self.n_chunks:
            start = self._next * CHUNK_SAMPLES
            if (start + CHUNK_SAMPLES) / SAMPLE_RATE_HZ > t + 1e-9:
                break
            if start >= self._block_start + len(self._block):
                self._make_block(start)
            offset = start - self._block_start
            samples = self._block[offset : offset + CHUNK_SAMPLES]
            chunks.append(AudioChunk(t=start / SAMPLE_RATE_HZ, samples=samples))
            self._next += 1
        return tuple(chunks)

    def _make_block(self, start: int) -> None:
        """The stream's samples from `start` (the end of the last block) for BLOCK_CHUNKS chunks."""
        n = min(BLOCK_CHUNKS * CHUNK_SAMPLES, self.n_samples - start)
        raw = np.concatenate([self._tail, self._rng.standard_normal(n)])
        self._tail = raw[-(HUM_TAPS - 1) :]
        # y[i] = mean of x[i - 3 .. i], the raw noise carried over from the block before
        stream = np.convolve(raw, np.full(HUM_TAPS, 1.0 / HUM_TAPS), mode="valid") * self._scale
        for first, samples in self._sounds:
            lo, hi = max(first, start), min(first + len(samples), start + n)
            if lo < hi:
                stream[lo - start : hi - start] += samples[lo - first : hi - first]
        self._block = np.clip(np.round(stream), -32768, 32767).astype(np.int16)
        self._block_start = start
