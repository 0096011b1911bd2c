"""Recognizers: the streaming interface, the voice event, and the backends by name."""

from __future__ import annotations

import itertools
from abc import ABC, abstractmethod
from dataclasses import dataclass
from pathlib import Path
from typing import Protocol

import numpy as np

from perception.errors import CollabError
from speech.audio import CHUNK_S, AudioChunk
from speech.endpointer import Endpointer, EndpointerConfig, Utterance
from speech.vocabulary import Vocabulary
from speech.wav import SAMPLE_RATE_HZ

BACKENDS = ("pocketsphinx", "vosk")
#: Intents listened for in speech that follows the decided phrase within one utterance (two
#: commands less than the endpointer's hangover apart are one utterance): "hand over, stop now"
#: must not lose the stop.
HEARD_AFTER = ("stop",)
#: [s] voiced audio after the decided words that is decoded again, for HEARD_AFTER
AFTER_VOICED_S = 0.1
#: [s] of audio decoded again in one pass (a stop phrase is under a second), and [passes] the
#: most after one utterance: each pass in a later chunk, so that no chunk's work grows with the
#: length of what was said (an utterance runs up to 5 s)
AFTER_WINDOW_S = 1.5
AFTER_PASSES = 20
#: [s] an unvoiced gap this long inside an utterance may be between two words: a pass starts
#: after it too (the decision's words may cover both: "bed, stop now" heard as "move down")
AFTER_GAP_S = 0.1


@dataclass(frozen=True, kw_only=True)
class VoiceEvent:
    """One utterance heard: the intent it says, or None when it was rejected."""

    intent: str | None  # None: rejected (out of vocabulary, or not sure enough)
    text: str  # the best matching phrase ("" when nothing matched at all)
    confidence: float  # [0, 1]; accepted events have confidence >= the backend's threshold
    t_start: float  # [s] start of speech
    t_end: float  # [s] end of speech
    t_event: float  # [s] stream time at which the decision was made

    @property
    def rejected(self) -> bool:
        return self.intent is None


@dataclass(frozen=True, kw_only=True)
class Decision:
    """A backend's verdict on one utterance."""

    intent: str | None
    text: str
    confidence: float  # [0, 1]


class Recognizer(Protocol):
    """Streaming recognition: chunks in, events out as utterances end."""

    vocabulary: Vocabulary

    def accept(self, chunk: AudioChunk) -> list[VoiceEvent]:
        """Take the next 20 ms chunk; return the events of the utterances it ended."""
        ...

    def flush(self) -> list[VoiceEvent]:
        """End of stream: decide on the utterance still open."""
        ...


class UtteranceRecognizer(ABC):
    """A recognizer behind the endpointer: audio is decoded as it comes, decided at the cut.

    A backend implements `begin` (an utterance starts), `feed` (more of its audio) and `finish`
    (its end: the decision); the decoding runs while the person speaks, so that only the final
    search is left when the endpointer cuts.
    """

    def __init__(self, vocabulary: Vocabulary, endpointer: EndpointerConfig | None) -> None:
        self.vocabulary = vocabulary
        self.endpointer = Endpointer(endpointer)
        self.heard_after = tuple(i for i in HEARD_AFTER if i in vocabulary.intents)
        #: [s] after `finish`: where the decided words end, from the utterance's first sample
        #: (None: not known, or nothing but silence); a backend that knows sets it
        self.words_end_s: float | None = None
        self._open = False
        # an utterance whose audio is still to be listened to, and where the passes start
        self._after: tuple[Utterance, list[float]] | None = None

    def accept(self, chunk: AudioChunk) -> list[VoiceEvent]:
        return self._step(self.endpointer.accept(chunk), chunk.t_end)

    def flush(self) -> list[VoiceEvent]:
        events = self._step(self.endpointer.flush(), None)
        while self._after is not None:  # the end of the stream: every pass left, now
            events += self._heard_after(None)
        return events

    def decide(self, samples: np.ndarray) -> Decision:
        """The decision on one utterance's audio (16 kHz mono int16), without the endpointer."""
        self.begin()
        self.feed(samples)
        return self.finish()

    def _step(self, utterance: Utterance | None, now: float | None) -> list[VoiceEvent]:
        out = self._heard_after(now)
        pending = self.endpointer.take_pending()
        if pending:
            if not self._open:
                self.begin()
                self._open = True
            self.feed(np.concatenate([c.samples for c in pending]))
        if self._open and not self.endpointer.in_speech:
            self._open = False
            self.words_end_s = None
            self._after = None  # a new decision: what the one before left unheard is past
            decision = self.finish()
            if utterance is not None:  # else the endpointer dropped it as too short
                out.append(_event(decision, utterance.t_start, utterance.t_end, utterance.t_cut))
                # listened to in the next steps, so that this decision is not held up by it
                listen = self.listens_again and self.heard_after
                if listen and decision.intent not in self.heard_after:
                    starts = _pass_starts(utterance, self.words_end_s)
                    self._after = (utterance, starts) if starts else None
        return out

    def _heard_after(self, now: float | None) -> list[VoiceEvent]:
        """One pass over the utterance last decided: up to AFTER_WINDOW_S of its audio decoded
        again from the next start (where its words end, then after each gap in its voice);
        the HEARD_AFTER intent it finds, or nothing and the next pass in the next step."""
        if self._after is None:
            return []
        utterance, starts = self._after
        start = starts.pop(0)
        self._after = (utterance, starts) if starts else None
        k = round((start - utterance.t0) * SAMPLE_RATE_HZ)
        window = utterance.samples[k : k + round(AFTER_WINDOW_S * SAMPLE_RATE_HZ)]
        decision = self.decide_again(window)
        if decision.intent not in self.heard_after:
            return []
        self._after = None
        t_start = next(t for t in utterance.voiced_t if t >= start)
        return [_event(decision, t_start, utterance.t_end, utterance.t_cut if now is None else now)]

    @property
    def listens_again(self) -> bool:
        """The backend decides audio again (`decide_again`) without disturbing the utterance
        it is decoding, on a decoder of its own; else no pass is made."""
        return False

    def decide_again(self, samples: np.ndarray) -> Decision:
        """`decide` on audio already heard, leaving the state of the utterance being decoded
        (its cepstral mean, say) as it was; only a backend that `listens_again` has it."""
        raise NotImplementedError(f"{type(self).__name__} does not listen again")

    @abstractmethod
    def begin(self) -> None:
        """An utterance starts."""

    @abstractmethod
    def feed(self, samples: np.ndarray) -> None:
        """More audio of the utterance (16 kHz mono int16)."""

    @abstractmethod
    def finish(self) -> Decision:
        """The utterance is over: the decision on it."""


def _event(decision: Decision, t_start: float, t_end: float, t_event: float) -> VoiceEvent:
    return VoiceEvent(
        intent=decision.intent,
        text=decision.text,
        confidence=decision.confidence,
        t_start=t_start,
        t_end=t_end,
        t_event=t_event,
    )


def _pass_starts(utterance: Utterance, words_end_s: float | None) -> list[float]:
    """[s] where to listen again in an utterance, in the order to try them: where its decided
    words end, then after each unvoiced gap of AFTER_GAP_S within it, the latest first (a stop
    ends what is said, and must come before fusion issues the command decided first); each
    with AFTER_VOICED_S of voice after it, at most AFTER_PASSES."""
    voiced = utterance.voiced_t

    def heard_after(t: float) -> bool:
        return sum(1 for v in voiced if v >= t - 1e-9) * CHUNK_S >= AFTER_VOICED_S - 1e-9

    gap = AFTER_GAP_S - 1e-9
    gaps = [t for previous, t in itertools.pairwise(voiced) if t - previous - CHUNK_S >= gap]
    first = [] if words_end_s is None else [utterance.t0 + words_end_s]
    starts = [t for t in first + gaps[::-1] if heard_after(t)]
    return list(dict.fromkeys(starts))[:AFTER_PASSES]


def make_recognizer(
    backend: str,
    vocabulary: Vocabulary,
    *,
    vosk_model: Path | None = None,
    endpointer: EndpointerConfig | None = None,
) -> UtteranceRecognizer:
    """A recognizer by backend name (one of BACKENDS)."""
    if backend == "pocketsphinx":
        from speech.pocketsphinx_recognizer import PocketsphinxRecognizer

        return PocketsphinxRecognizer(vocabulary, endpointer=endpointer)
    if backend == "vosk":
        from speech.vosk_recognizer import VoskConfig, VoskRecognizer

        return VoskRecognizer(vocabulary, VoskConfig(model_path=vosk_model), endpointer=endpointer)
    raise CollabError(f"speech backend {backend!r}: valid: {', '.join(BACKENDS)}")
