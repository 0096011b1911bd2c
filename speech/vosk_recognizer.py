"""The vosk (Kaldi) backend: a model directory from config or VOSK_MODEL_PATH, grammar mode.

The grammar is every phrase of the vocabulary plus "[unk]", vosk's out-of-vocabulary word: an
utterance that vosk hears as "[unk]", or as a phrase with a mean word confidence below
`min_confidence`, is rejected. Only models with a dynamic graph (the small ones and the -lgraph
ones) take a grammar; a model with a static graph is refused.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from perception.errors import CollabError
from speech.endpointer import EndpointerConfig
from speech.recognizers import Decision, UtteranceRecognizer
from speech.vocabulary import Vocabulary
from speech.wav import SAMPLE_RATE_HZ

MODEL_ENV = "VOSK_MODEL_PATH"
UNKNOWN = "[unk]"
WHERE_MODELS_COME_FROM = (
    "vosk models are not shipped with collab: download one from "
    "https://alphacephei.com/vosk/models (e.g. vosk-model-small-en-us-0.15, 40 MB), unzip it, "
    f"and give its folder with --vosk-model or the environment variable {MODEL_ENV}"
)


@dataclass(frozen=True, kw_only=True)
class VoskConfig:
    model_path: Path | None = None  # a vosk model folder; None: the folder in $VOSK_MODEL_PATH
    min_confidence: float = 0.6  # [0, 1] mean word confidence below which a phrase is rejected

    def __post_init__(self) -> None:
        if not 0.0 <= self.min_confidence <= 1.0:
            raise CollabError(f"vosk min_confidence {self.min_confidence}: valid: 0..1")

    def resolved_model_path(self) -> Path:
        """The model folder from the config or the environment, checked to look like a model."""
        if self.model_path is not None:
            path, origin = self.model_path, "the vosk model path"
        elif os.environ.get(MODEL_ENV):
            path, origin = Path(os.environ[MODEL_ENV]), f"${MODEL_ENV}"
        else:
            raise CollabError(f"no vosk model given; {WHERE_MODELS_COME_FROM}")
        if not path.is_dir():
            raise CollabError(f"{origin} {path} is not a folder; {WHERE_MODELS_COME_FROM}")
        if not ((path / "am" / "final.mdl").is_file() or (path / "final.mdl").is_file()):
            raise CollabError(
                f"{origin} {path} does not look like a vosk model (no am/final.mdl); "
                f"{WHERE_MODELS_COME_FROM}"
            )
        graph = path / "graph"
        if (graph / "HCLG.fst").is_file() and not (graph / "Gr.fst").is_file():
            # vosk would only log that it ignores the grammar, then accept any words
            raise CollabError(
                f"{origin} {path} has a static graph (graph/HCLG.fst), which ignores the command "
                "grammar; use a model with a dynamic graph (graph/HCLr.fst and graph/Gr.fst): a "
                "small model such as vosk-model-small-en-us-0.15, or an -lgraph one"
            )
        return path


def vosk_grammar(vocabulary: Vocabulary) -> list[str]:
    """The grammar vosk gets: every phrase, then "[unk]" for everything else."""
    return [*vocabulary.phrases, UNKNOWN]


def decision_from_result(
    result: dict[str, Any], vocabulary: Vocabulary, threshold: float
) -> Decision:
    """The verdict on vosk's final result JSON (`{"text": ..., "result": [{"word", "conf"}]}`)."""
    text = " ".join(str(result.get("text", "")).split())
    words = result.get("result", [])
    confidence = float(np.mean([w["conf"] for w in words])) if words else 0.0
    intent = vocabulary.phrases.get(text)
    if intent is None or confidence < threshold:
        return Decision(intent=None, text=text, confidence=confidence)
    return Decision(intent=intent, text=text, confidence=confidence)


class VoskRecognizer(UtteranceRecognizer):
    """Vosk in grammar mode behind the project's endpointer (one decode per utterance)."""

    def __init__(
        self,
        vocabulary: Vocabulary,
        config: VoskConfig | None = None,
        *,
        endpointer: EndpointerConfig | None = None,
    ) -> None:
        super().__init__(vocabulary, endpointer)
        self.config = config or VoskConfig()
        path = self.config.resolved_model_path()
        try:
            import vosk
        except ImportError:
            raise CollabError("the vosk backend needs the vosk package: pip install vosk") from None
        vosk.SetLogLevel(-1)
        try:
            self._model = vosk.Model(str(path))
        except Exception as exc:  # vosk raises a bare Exception when the model does not load
            raise CollabError(f"vosk model {path} failed to load ({exc})") from None
        missing = [w for w in vocabulary.words if self._model.find_word(w) < 0]
        if missing:
            raise CollabError(
                f"{vocabulary.source}: word(s) {', '.join(missing)} are not in the vosk model "
                f"{path}; use other words or a model that knows them"
            )
        self._recognizer = vosk.KaldiRecognizer(
            self._model, SAMPLE_RATE_HZ, json.dumps(vosk_grammar(vocabulary))
        )
        self._recognizer.SetWords(True)

    def begin(self) -> None:
        self._recognizer.Reset()

    def feed(self, samples: np.ndarray) -> None:
        self._recognizer.AcceptWaveform(samples.astype("<i2").tobytes())

    def finish(self) -> Decision:
        result = json.loads(self._recognizer.FinalResult())
        return decision_from_result(result, self.vocabulary, self.config.min_confidence)
