"""The vosk backend: grammar, model configuration and errors without a model; decoding with one."""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np
import pytest

from perception.errors import CollabError
from speech.audio import chunks_of
from speech.recognizers import make_recognizer
from speech.vocabulary import load_vocabulary, vocabulary_from_dict
from speech.vosk_recognizer import (
    MODEL_ENV,
    VoskConfig,
    VoskRecognizer,
    decision_from_result,
    vosk_grammar,
)
from speech.wav import read_wav

CORPUS = Path(__file__).resolve().parents[2] / "recordings" / "speech"


def test_the_grammar_is_every_phrase_and_unk() -> None:
    vocabulary = vocabulary_from_dict({"intents": {"stop": ["stop", "robot stop"], "go": "go"}})
    grammar = vosk_grammar(vocabulary)
    assert grammar == ["stop", "robot stop", "go", "[unk]"]
    assert json.loads(json.dumps(grammar)) == grammar  # what KaldiRecognizer is given


def test_results_become_decisions() -> None:
    vocabulary = load_vocabulary()
    sure = {
        "text": "robot stop",
        "result": [{"word": "robot", "conf": 0.9}, {"word": "stop", "conf": 1.0}],
    }
    decision = decision_from_result(sure, vocabulary, 0.6)
    assert decision.intent == "stop" and decision.confidence == pytest.approx(0.95)
    unsure = {"text": "left", "result": [{"word": "left", "conf": 0.4}]}
    assert decision_from_result(unsure, vocabulary, 0.6).intent is None
    unknown = {"text": "[unk]", "result": [{"word": "[unk]", "conf": 1.0}]}
    assert decision_from_result(unknown, vocabulary, 0.6).intent is None
    assert decision_from_result({"text": ""}, vocabulary, 0.6).text == ""


def test_no_model_says_where_models_come_from(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv(MODEL_ENV, raising=False)
    with pytest.raises(CollabError, match=r"no vosk model given; .*alphacephei.com/vosk/models"):
        VoskRecognizer(load_vocabulary())
    with pytest.raises(CollabError, match=MODEL_ENV):
        make_recognizer("vosk", load_vocabulary())


def test_the_model_path_comes_from_config_or_environment(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    model = tmp_path / "vosk-model-small-en-us"
    (model / "am").mkdir(parents=True)
    (model / "am" / "final.mdl").write_bytes(b"")
    monkeypatch.setenv(MODEL_ENV, str(model))
    assert VoskConfig().resolved_model_path() == model
    other = tmp_path / "other"
    (other / "am").mkdir(parents=True)
    (other / "am" / "final.mdl").write_bytes(b"")
    assert VoskConfig(model_path=other).resolved_model_path() == other


def test_bad_model_folders_are_clear(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv(MODEL_ENV, str(tmp_path / "missing"))
    with pytest.raises(CollabError, match=r"\$VOSK_MODEL_PATH .*missing is not a folder"):
        VoskConfig().resolved_model_path()
    with pytest.raises(CollabError, match="does not look like a vosk model"):
        VoskConfig(model_path=tmp_path).resolved_model_path()
    broken = tmp_path / "broken"
    (broken / "am").mkdir(parents=True)
    (broken / "am" / "final.mdl").write_bytes(b"not a model")
    with pytest.raises(CollabError, match="failed to load"):
        VoskRecognizer(load_vocabulary(), VoskConfig(model_path=broken))


def test_a_model_with_a_static_graph_is_refused(tmp_path: Path) -> None:
    """A static graph ignores the grammar, so nothing would be rejected."""
    model = tmp_path / "vosk-model-en-us-0.22"
    (model / "am").mkdir(parents=True)
    (model / "am" / "final.mdl").write_bytes(b"")
    (model / "graph").mkdir()
    (model / "graph" / "HCLG.fst").write_bytes(b"")
    with pytest.raises(CollabError, match=r"static graph \(graph/HCLG.fst\).*dynamic graph"):
        VoskConfig(model_path=model).resolved_model_path()
    (model / "graph" / "HCLr.fst").write_bytes(b"")
    (model / "graph" / "Gr.fst").write_bytes(b"")
    assert VoskConfig(model_path=model).resolved_model_path() == model


def test_bad_thresholds_and_backends_are_refused() -> None:
    with pytest.raises(CollabError, match="min_confidence 2"):
        VoskConfig(min_confidence=2)
    with pytest.raises(CollabError, match="speech backend 'kaldi': valid: pocketsphinx, vosk"):
        make_recognizer("kaldi", load_vocabulary())


@pytest.mark.skipif(not os.environ.get(MODEL_ENV), reason=f"{MODEL_ENV} names no vosk model")
def test_a_model_decodes_a_command_and_rejects_a_stranger() -> None:
    recognizer = VoskRecognizer(load_vocabulary())
    assert not recognizer.listens_again  # one decoder: no pass after the words
    rng = np.random.default_rng(0)
    for label, expected in (("stop", "stop"), ("bird", None)):
        clip = read_wav(
            CORPUS / label / "flite-slt.wav"
            if label == "stop"
            else next((CORPUS / label).glob("*.wav"))
        )
        stream = np.concatenate([rng.normal(0, 10, 8000), clip, rng.normal(0, 10, 16000)])
        events = [e for c in chunks_of(stream.astype(np.int16)) for e in recognizer.accept(c)]
        assert [e.intent for e in events + recognizer.flush()] == [expected]
