"""Voice activity: cut a stream of 20 ms chunks into utterances (webrtcvad and an energy gate)."""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

import numpy as np
import webrtcvad

from perception.errors import CollabError
from speech.audio import CHUNK_S, AudioChunk
from speech.wav import SAMPLE_RATE_HZ


@dataclass(frozen=True, kw_only=True)
class EndpointerConfig:
    aggressiveness: int = 2  # [0-3] webrtcvad's mode: higher calls less of the audio speech
    gate_db: float = 6.0  # [dB] a voiced chunk must also be this far above the noise floor
    start_s: float = 0.06  # [s] this much voiced audio within start_window_s starts speech
    start_window_s: float = 0.1  # [s]
    hangover_s: float = 0.2  # [s] unvoiced audio that ends an utterance
    pre_roll_s: float = 0.3  # [s] audio kept before the detected start (the onset)
    min_speech_s: float = 0.1  # [s] shorter bursts of voice are dropped as noise
    max_utterance_s: float = 5.0  # [s] an utterance is cut after this long
    floor_start_db: float = -60.0  # [dBFS] noise floor assumed when the stream starts
    floor_rise_db_s: float = 3.0  # [dB/s] how fast the noise floor follows a louder background
    floor_window_s: float = 0.1  # [s] the floor follows the level averaged over this long
    silence_db: float = -90.0  # [dBFS] quieter audio (1 LSB rms is -90.3) is digital silence

    def __post_init__(self) -> None:
        if self.aggressiveness not in (0, 1, 2, 3):
            raise CollabError(f"endpointer aggressiveness {self.aggressiveness}: valid: 0-3")
        if not 0 < self.start_s <= self.start_window_s:
            raise CollabError("endpointer: need 0 < start_s <= start_window_s [s]")
        for name in ("hangover_s", "pre_roll_s", "min_speech_s", "max_utterance_s"):
            if getattr(self, name) < 0:
                raise CollabError(f"endpointer {name} must be >= 0 [s]")
        if self.pre_roll_s < self.start_window_s:  # the onset is found within the pre-roll
            raise CollabError("endpointer pre_roll_s must be >= start_window_s [s]")
        if self.max_utterance_s <= self.hangover_s:
            raise CollabError("endpointer max_utterance_s must exceed hangover_s [s]")
        if not 0 < self.floor_window_s <= 2.0:
            raise CollabError("endpointer floor_window_s must be in (0, 2] [s]")


@dataclass(frozen=True, kw_only=True)
class Utterance:
    """The audio of one utterance: pre-roll, speech and hangover; speech ran t_start..t_end."""

    samples: np.ndarray  # int16 at 16 kHz, from time t0
    t0: float  # [s] time of the first sample
    t_start: float  # [s] first voiced chunk
    t_end: float  # [s] end of the last voiced chunk
    t_cut: float  # [s] when the endpointer decided that the utterance was over
    voiced_t: tuple[float, ...] = ()  # [s] start times of its voiced chunks


def level_db(chunk: AudioChunk) -> float:
    """RMS level of a chunk [dBFS], at least -100."""
    power = float(np.mean(chunk.samples.astype(np.float64) ** 2)) / 32768.0**2
    return max(-100.0, 10.0 * float(np.log10(power + 1e-10)))


class Endpointer:
    """Streaming utterance cutter: feed chunks, get each utterance once its end is heard.

    A chunk is voiced when webrtcvad calls it speech and its level is gate_db above the noise
    floor: the running minimum of the level, which falls at once and rises at floor_rise_db_s
    (from floor_start_db at the start of the stream).
    Speech starts when start_s of the last start_window_s is voiced; it ends after hangover_s
    without voice, or at max_utterance_s.
    """

    def __init__(self, config: EndpointerConfig | None = None) -> None:
        self.config = config or EndpointerConfig()
        self._vad = webrtcvad.Vad(self.config.aggressiveness)
        c = self.config
        self._window: deque[bool] = deque(maxlen=max(1, round(c.start_window_s / CHUNK_S)))
        self._pre: deque[AudioChunk] = deque(maxlen=max(1, round(c.pre_roll_s / CHUNK_S)))
        self._speech: list[AudioChunk] = []
        self._pending: list[AudioChunk] = []
        self._in_speech = False
        self._t_start = 0.0
        self._t_last_voiced = 0.0
        self._voiced_s = 0.0
        self._voiced_t: list[float] = []
        self._floor_db = self.config.floor_start_db
        self._powers: deque[float] = deque(maxlen=max(1, round(c.floor_window_s / CHUNK_S)))
        self._t_prev: float | None = None

    @property
    def in_speech(self) -> bool:
        return self._in_speech

    def accept(self, chunk: AudioChunk) -> Utterance | None:
        """Take one chunk; return the utterance that this chunk ended, if any."""
        c = self.config
        voiced = self._voiced(chunk)
        if not self._in_speech:
            self._pre.append(chunk)
            self._window.append(voiced)
            if sum(self._window) * CHUNK_S >= c.start_s - 1e-9:
                first = len(self._pre) - len(self._window) + self._window.index(True)
                self._in_speech = True
                self._speech = list(self._pre)
                self._pending = list(self._pre)
                self._t_start = self._pre[first].t
                self._t_last_voiced = chunk.t_end
                self._voiced_s = sum(self._window) * CHUNK_S
                offset = len(self._pre) - len(self._window)
                self._voiced_t = [self._pre[offset + i].t for i, v in enumerate(self._window) if v]
                self._pre.clear()
                self._window.clear()
            return None
        self._speech.append(chunk)
        self._pending.append(chunk)
        if voiced:
            self._t_last_voiced = chunk.t_end
            self._voiced_s += CHUNK_S
            self._voiced_t.append(chunk.t)
        silent_s = chunk.t_end - self._t_last_voiced
        too_long = chunk.t_end - self._t_start >= c.max_utterance_s
        if silent_s >= c.hangover_s - 1e-9 or too_long:
            return self._cut(chunk.t_end)
        return None

    def take_pending(self) -> list[AudioChunk]:
        """The chunks of the open utterance (pre-roll first) not taken before."""
        pending, self._pending = self._pending, []
        return pending

    def flush(self) -> Utterance | None:
        """End of stream: the utterance still open, if any."""
        if not self._in_speech or not self._speech:
            return None
        return self._cut(self._speech[-1].t_end)

    def _cut(self, t_cut: float) -> Utterance | None:
        chunks, self._speech = self._speech, []
        self._in_speech = False
        if self._voiced_s < self.config.min_speech_s - 1e-9:
            return None
        return Utterance(
            samples=np.concatenate([ch.samples for ch in chunks]),
            t0=chunks[0].t,
            t_start=self._t_start,
            t_end=self._t_last_voiced,
            t_cut=t_cut,
            voiced_t=tuple(self._voiced_t),
        )

    def _voiced(self, chunk: AudioChunk) -> bool:
        level = level_db(chunk)
        dt = CHUNK_S if self._t_prev is None else max(0.0, chunk.t - self._t_prev)
        self._t_prev = chunk.t
        self._powers.append(10.0 ** (level / 10.0))
        smooth_db = 10.0 * math.log10(sum(self._powers) / len(self._powers))
        if smooth_db >= self.config.silence_db:  # digital silence, or a dropout, is not the floor
            rise = self.config.floor_rise_db_s * dt
            self._floor_db = min(smooth_db, self._floor_db + rise)
        if level < self._floor_db + self.config.gate_db:
            return False
        return bool(self._vad.is_speech(chunk.samples.tobytes(), SAMPLE_RATE_HZ))
