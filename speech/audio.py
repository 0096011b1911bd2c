"""Audio: 20 ms chunks with times, WAV and microphone sources, and noise mixing at an SNR."""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from perception.errors import CollabError
from speech.wav import SAMPLE_RATE_HZ, read_wav

CHUNK_SAMPLES = 320  # [samples] 20 ms at 16 kHz
CHUNK_S = CHUNK_SAMPLES / SAMPLE_RATE_HZ  # [s]


@dataclass(frozen=True, kw_only=True)
class AudioChunk:
    """20 ms of 16 kHz mono audio; `t` [s] is the time of its first sample."""

    t: float  # [s]
    samples: np.ndarray  # (320,) int16, read-only

    def __post_init__(self) -> None:
        samples = np.asarray(self.samples)
        if samples.dtype != np.int16 or samples.shape != (CHUNK_SAMPLES,):
            raise CollabError(
                f"an AudioChunk holds ({CHUNK_SAMPLES},) int16 samples (20 ms at 16 kHz), "
                f"got {samples.shape} {samples.dtype}"
            )
        view = samples.view()
        view.flags.writeable = False
        object.__setattr__(self, "samples", view)

    @property
    def t_end(self) -> float:
        """[s] the time just after its last sample."""
        return self.t + CHUNK_S


def chunks_of(samples: np.ndarray, *, t0: float = 0.0) -> Iterator[AudioChunk]:
    """16 kHz mono int16 samples cut into chunks from time t0 [s]; the last is zero-padded."""
    n = len(samples)
    for i, start in enumerate(range(0, n, CHUNK_SAMPLES)):
        block = samples[start : start + CHUNK_SAMPLES]
        if len(block) < CHUNK_SAMPLES:
            block = np.concatenate([block, np.zeros(CHUNK_SAMPLES - len(block), np.int16)])
        yield AudioChunk(t=t0 + i * CHUNK_S, samples=block)


class WavSource:
    """A WAV file as a stream of chunks, starting at time t0 [s]; any rate or channel count.

    Iterate over it for every chunk, or call `read(t)` from a loop with its own clock: it returns
    the chunks that have ended by time t [s] and were not returned before.
    """

    def __init__(self, path: Path, *, t0: float = 0.0) -> None:
        self.path = path
        self.samples = read_wav(path)
        self.t0 = t0
        self._chunks = list(chunks_of(self.samples, t0=t0))
        self._next = 0

    @property
    def duration_s(self) -> float:
        """[s] the audio's length."""
        return len(self.samples) / SAMPLE_RATE_HZ

    def __iter__(self) -> Iterator[AudioChunk]:
        return iter(self._chunks)

    def read(self, t: float) -> list[AudioChunk]:
        """The chunks that ended by time t [s] and were not read before (none past the end)."""
        start = self._next
        while self._next < len(self._chunks) and self._chunks[self._next].t_end <= t + 1e-9:
            self._next += 1
        return self._chunks[start : self._next]


class MicrophoneSource:
    """The default (or a named) input device through sounddevice (the optional extra `mic`).

    Use as a context manager; `chunks()` blocks on the device until each 20 ms chunk is there.
    Times count from the opening of the stream.
    """

    def __init__(self, *, device: int | str | None = None) -> None:
        self.device = device
        self._stream: Any = None
        self._t = 0.0

    def __enter__(self) -> MicrophoneSource:
        try:
            import sounddevice
        except (ImportError, OSError) as exc:
            raise CollabError(
                f"microphone: sounddevice is not usable ({exc}); install the extra with "
                "`pip install 'collab[mic]'` and the PortAudio library (Debian: libportaudio2)"
            ) from None
        try:
            self._stream = sounddevice.RawInputStream(
                samplerate=SAMPLE_RATE_HZ,
                channels=1,
                dtype="int16",
                blocksize=CHUNK_SAMPLES,
                device=self.device,
            )
            self._stream.start()
        except Exception as exc:  # PortAudioError, ValueError: both mean no usable device
            raise CollabError(
                f"microphone: cannot open input device {self.device!r} at 16 kHz mono ({exc}); "
                "list the devices with `python -m sounddevice`"
            ) from None
        return self

    def __exit__(self, *exc: object) -> None:
        if self._stream is not None:
            self._stream.stop()
            self._stream.close()
            self._stream = None

    def chunks(self) -> Iterator[AudioChunk]:
        """Chunks as the device delivers them, until the source is closed."""
        while self._stream is not None:
            data, _overflowed = self._stream.read(CHUNK_SAMPLES)
            samples = np.frombuffer(bytes(data), dtype=np.int16).copy()
            yield AudioChunk(t=self._t, samples=samples)
            self._t += CHUNK_S


def active_power(samples: np.ndarray, *, floor_db: float = 40.0) -> float:
    """Mean power of the 20 ms frames within floor_db [dB] of the loudest one (speech level)."""
    x = samples.astype(np.float64)
    n = len(x) // CHUNK_SAMPLES * CHUNK_SAMPLES
    if n == 0:
        return float(np.mean(x**2)) if len(x) else 0.0
    frames = np.mean(x[:n].reshape(-1, CHUNK_SAMPLES) ** 2, axis=1)
    active = frames[frames >= frames.max() * 10.0 ** (-floor_db / 10.0)]
    return float(active.mean())


def mix_at_snr(
    speech: np.ndarray, noise: np.ndarray, *, snr_db: float, rng: np.random.Generator
) -> np.ndarray:
    """Speech plus noise scaled to snr_db [dB] against the speech's active level (int16).

    The noise starts at a random offset (drawn from rng) and loops if it is shorter than the
    speech. SNR = 10 log10(active_power(speech) / mean noise power); clipping at int16 is the
    only deviation from it.
    """
    if len(noise) == 0 or not np.any(noise):
        raise CollabError("mix_at_snr: the noise is empty or silent")
    start = int(rng.integers(len(noise)))
    reps = -(-(start + len(speech)) // len(noise))
    segment = np.tile(noise.astype(np.float64), reps)[start : start + len(speech)]
    p_noise = float(np.mean(segment**2))
    if p_noise == 0.0:
        raise CollabError("mix_at_snr: the noise drawn is silent; use noise without gaps")
    gain = np.sqrt(active_power(speech) / (p_noise * 10.0 ** (snr_db / 10.0)))
    mixed = speech.astype(np.float64) + gain * segment
    out: np.ndarray = np.clip(np.round(mixed), -32768, 32767).astype(np.int16)
    return out
