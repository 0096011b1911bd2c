"""Recognizers: the streaming interface, the voice event, and the backends by name."""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass
from pathlib import Path
from typing import Protocol

import numpy as np

from perception.errors import CollabError
from speech.audio import AudioChunk
from speech.endpointer import Endpointer, EndpointerConfig, Utterance
from speech.vocabulary import Vocabulary

BACKENDS = ("pocketsphinx", "vosk")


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
        self._open = False

    def accept(self, chunk: AudioChunk) -> list[VoiceEvent]:
        return self._step(self.endpointer.accept(chunk))

    def flush(self) -> list[VoiceEvent]:
        return self._step(self.endpointer.flush())

    def decide(self, samples: np.ndarray) -> Decision:
        """The decision on one utterance's audio (16 kHz mono int16), without the endpointer."""
        self.begin()
        self.feed(samples)
        return self.finish()

    def _step(self, utterance: Utterance | None) -> list[VoiceEvent]:
        pending = self.endpointer.take_pending()
        if pending:
            if not self._open:
                self.begin()
                self._open = True
            self.feed(np.concatenate([c.samples for c in pending]))
        if self._open and not self.endpointer.in_speech:
            self._open = False
            decision = self.finish()
            if utterance is not None:  # else the endpointer dropped it as too short
                return [
                    VoiceEvent(
                        intent=decision.intent,
                        text=decision.text,
                        confidence=decision.confidence,
                        t_start=utterance.t_start,
                        t_end=utterance.t_end,
                        t_event=utterance.t_cut,
                    )
                ]
        return []

    @abstractmethod
    def begin(self) -> None:
        """An utterance starts."""

    @abstractmethod
    def feed(self, samples: np.ndarray) -> None:
        """More audio of the utterance (16 kHz mono int16)."""

    @abstractmethod
    def finish(self) -> Decision:
        """The utterance is over: the decision on it."""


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
