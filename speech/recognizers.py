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
    """A recognizer that cuts the stream with an endpointer and decides per utterance."""

    def __init__(self, vocabulary: Vocabulary, endpointer: EndpointerConfig | None) -> None:
        self.vocabulary = vocabulary
        self.endpointer = Endpointer(endpointer)

    def accept(self, chunk: AudioChunk) -> list[VoiceEvent]:
        utterance = self.endpointer.accept(chunk)
        return [] if utterance is None else [self._event(utterance)]

    def flush(self) -> list[VoiceEvent]:
        utterance = self.endpointer.flush()
        return [] if utterance is None else [self._event(utterance)]

    def _event(self, utterance: Utterance) -> VoiceEvent:
        decision = self.decide(utterance.samples)
        return VoiceEvent(
            intent=decision.intent,
            text=decision.text,
            confidence=decision.confidence,
            t_start=utterance.t_start,
            t_end=utterance.t_end,
            t_event=utterance.t_cut,
        )

    @abstractmethod
    def decide(self, samples: np.ndarray) -> Decision:
        """The verdict on one utterance's audio (16 kHz mono int16)."""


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
