"""The embedded default: corpus WAVs through pocketsphinx; commands heard, strangers rejected."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from perception.errors import CollabError
from speech.audio import chunks_of
from speech.garbage import one_substitution_apart
from speech.pocketsphinx_recognizer import (
    PocketsphinxConfig,
    PocketsphinxRecognizer,
    jsgf_grammar,
)
from speech.recognizers import VoiceEvent
from speech.vocabulary import load_vocabulary, vocabulary_from_dict
from speech.wav import read_wav

CORPUS = Path(__file__).resolve().parents[2] / "recordings" / "speech"


@pytest.fixture(scope="module")
def recognizer() -> PocketsphinxRecognizer:
    return PocketsphinxRecognizer(load_vocabulary())


def stream(*clips: str, gap_s: float = 0.8) -> np.ndarray:
    rng = np.random.default_rng(0)
    parts = [rng.normal(0, 10, 8000)]
    for clip in clips:
        parts += [read_wav(CORPUS / clip).astype(np.float64), rng.normal(0, 10, int(gap_s * 16000))]
    return np.clip(np.round(np.concatenate(parts)), -32768, 32767).astype(np.int16)


def hear(recognizer: PocketsphinxRecognizer, samples: np.ndarray) -> list[VoiceEvent]:
    events = [e for c in chunks_of(samples) for e in recognizer.accept(c)]
    return events + recognizer.flush()


@pytest.mark.parametrize(
    ("clip", "intent"),
    [
        ("stop/flite-slt.wav", "stop"),
        ("robot_stop/festival-kal_diphone.wav", "stop"),
        ("yes/flite-slt.wav", "yes"),
        ("follow_me/flite-rms.wav", "follow"),
    ],
)
def test_commands_are_heard(recognizer: PocketsphinxRecognizer, clip: str, intent: str) -> None:
    [event] = hear(recognizer, stream(clip))
    assert event.intent == intent
    assert event.text in recognizer.vocabulary.intents[intent]
    assert 0.0 < event.confidence <= 1.0
    assert event.t_start == pytest.approx(0.5, abs=0.08)
    assert event.t_start < event.t_end < event.t_event


@pytest.mark.parametrize(
    "clip",
    [
        "go/espeak-en-us-s160-p50.wav",
        "bed/flite-slt.wav",
        "house/flite-rms.wav",
        "marvin/espeak-en-us-s160-p50.wav",
    ],
)
def test_out_of_vocabulary_words_are_rejected(
    recognizer: PocketsphinxRecognizer, clip: str
) -> None:
    [event] = hear(recognizer, stream(clip))
    assert event.rejected and event.confidence == 0.0


def test_a_fresh_recognizer_hears_its_first_command() -> None:
    """The first utterance of a session is heard from the cepstral mean of real speech.

    Live CMN carries the mean from one utterance to the next, so a fresh recognizer hears its
    first command with the mean it starts from: from the decoder's own (40,3,-1,0,...), 7 of
    these 30 first utterances (voices of the held-out split) were heard.
    """
    vocabulary = load_vocabulary()
    words = ["stop", "left", "right", "yes", "no", "down", "up", "resume", "follow", "release"]
    voices = ["espeak-en-us-m3-s145-p40", "flite-slt", "festival-kal_diphone"]
    heard = 0
    for word in words:
        for voice in voices:
            events = hear(PocketsphinxRecognizer(vocabulary), stream(f"{word}/{voice}.wav"))
            heard += [e.intent for e in events] == [word]
    assert heard >= 12


def test_two_commands_in_one_stream_are_two_events(recognizer: PocketsphinxRecognizer) -> None:
    events = hear(recognizer, stream("stop/flite-slt.wav", "follow_me/flite-rms.wav"))
    assert [e.intent for e in events] == ["stop", "follow"]
    assert events[0].t_event < events[1].t_start


def spoken(*clips: tuple[str, float]) -> np.ndarray:
    """Clips, each followed by its gap [s] of room tone."""
    rng = np.random.default_rng(0)
    parts = [rng.normal(0, 10, 8000)]
    for clip, gap_s in clips:
        parts += [read_wav(CORPUS / clip).astype(np.float64), rng.normal(0, 10, int(gap_s * 16000))]
    return np.clip(np.round(np.concatenate(parts)), -32768, 32767).astype(np.int16)


WARM_UP = ("follow_me/flite-rms.wav", 0.8)  # a first utterance: the cepstral mean of this voice


@pytest.mark.parametrize(
    ("first", "intent"),
    [
        ("hand_over/flite-slt.wav", "handover"),
        ("resume/flite-rms.wav", "resume"),
        ("bed/flite-slt.wav", None),  # rejected, as "bets" with the stop: after the gap
    ],
)
def test_a_stop_said_right_after_another_phrase_is_not_lost(first: str, intent: str | None) -> None:
    """0.16 s apart, under the endpointer's 0.2 s hangover: one utterance, decided as one
    phrase; its audio is decoded again after the decided words and after each gap in the voice,
    and the stop is heard."""
    recognizer = PocketsphinxRecognizer(load_vocabulary())
    events = hear(recognizer, spoken(WARM_UP, (first, 0.16), ("stop_now/flite-slt.wav", 0.8)))
    assert events[0].intent == "follow"
    assert events[-1].intent == "stop" and len(events) == 3
    first_event, stop = events[1:]
    assert first_event.intent == intent
    assert first_event.t_start < stop.t_start < stop.t_end == first_event.t_end


def test_only_a_stop_is_listened_for_after_a_command() -> None:
    """ "stop now, resume" in one utterance: the stop; a resume after it is not acted on."""
    recognizer = PocketsphinxRecognizer(load_vocabulary())
    clips = spoken(WARM_UP, ("stop_now/flite-slt.wav", 0.16), ("resume/flite-rms.wav", 0.8))
    assert [e.intent for e in hear(recognizer, clips)] == ["follow", "stop"]


def test_a_vocabulary_without_stop_listens_for_nothing_after_a_command() -> None:
    vocabulary = vocabulary_from_dict({"intents": {"go": ["go"], "halt": ["halt"]}})
    recognizer = PocketsphinxRecognizer(vocabulary)
    assert recognizer.heard_after == () and not recognizer.listens_again
    assert PocketsphinxRecognizer(load_vocabulary()).listens_again  # a second decoder for it


def test_the_garbage_holds_no_command_and_no_homophone(recognizer: PocketsphinxRecognizer) -> None:
    garbage = set(recognizer.garbage)
    assert {"go", "stock", "step"} <= garbage  # a frequent word and near misses
    assert {"start", "move"} <= garbage  # parts of phrases are not commands when said alone
    assert not garbage & {p for p in recognizer.vocabulary.phrases if " " not in p}
    assert not {"write", "rite", "know"} & garbage  # homophones of "right" and "no"
    assert one_substitution_apart(("S", "T", "AA", "P"), ("S", "T", "AA", "K"))
    assert not one_substitution_apart(("S", "T", "AA", "P"), ("S", "T", "AA", "M", "P"))


def test_the_garbage_list_is_cached_per_vocabulary(tmp_path: Path) -> None:
    """The cached list is the one built; a second recognizer reads it; a vocabulary has its own."""
    vocabulary = load_vocabulary()
    built = PocketsphinxRecognizer(vocabulary, PocketsphinxConfig(cache=False)).garbage
    config = PocketsphinxConfig(cache_dir=tmp_path)
    assert PocketsphinxRecognizer(vocabulary, config).garbage == built
    [path] = tmp_path.glob("garbage-*.txt")
    path.write_text("stock\nstep\n")
    assert PocketsphinxRecognizer(vocabulary, config).garbage == ["stock", "step"]
    PocketsphinxRecognizer(vocabulary_from_dict({"intents": {"stop": ["stop"]}}), config)
    assert len(list(tmp_path.glob("garbage-*.txt"))) == 2


def test_the_grammar_is_phrases_or_garbage() -> None:
    """Each garbage word has garbage_prior times the prior of each phrase."""
    grammar = jsgf_grammar(["stop", "robot stop"], ["top", "shop", "stock", "step"], 1e-6)
    assert grammar.endswith(
        "public <utterance> = /1/ (stop | robot stop) | /2e-06/ (top | shop | stock | step);\n"
    )
    assert jsgf_grammar(["stop"], []).endswith("public <utterance> = stop;\n")
    flat = jsgf_grammar(["stop", "robot stop"], ["top"], 1.0)
    assert flat.endswith("public <utterance> = stop | robot stop | top;\n")


def test_a_custom_vocabulary_with_a_new_word(tmp_path: Path) -> None:
    vocabulary = vocabulary_from_dict(
        {"intents": {"stop": ["kuka stop"]}, "pronunciations": {"kuka": ["K UW K AH"]}}
    )
    recognizer = PocketsphinxRecognizer(
        vocabulary, PocketsphinxConfig(garbage_frequent=0, garbage_near_pool=0)
    )
    assert recognizer.garbage == []
    assert recognizer.decide(stream("stop/flite-slt.wav")).intent in ("stop", None)


def test_unknown_words_are_a_clear_error() -> None:
    vocabulary = vocabulary_from_dict({"intents": {"grab": ["grabulate"]}}, source="mine.toml")
    with pytest.raises(
        CollabError, match=r"mine.toml: word\(s\) grabulate are not in .*\[pronunciations\]"
    ):
        PocketsphinxRecognizer(
            vocabulary, PocketsphinxConfig(garbage_near_pool=0, garbage_frequent=0)
        )
    bad = vocabulary_from_dict(
        {"intents": {"go": ["zork"]}, "pronunciations": {"zork": ["Q Q"]}}, source="bad.toml"
    )
    with pytest.raises(CollabError, match=r"bad\.toml: pronunciation 'Q Q' of 'zork' was refused"):
        PocketsphinxRecognizer(bad, PocketsphinxConfig(garbage_near_pool=0, garbage_frequent=0))


def test_bad_settings_are_refused() -> None:
    with pytest.raises(CollabError, match="garbage_frequent <= garbage_near_pool"):
        PocketsphinxConfig(garbage_frequent=10, garbage_near_pool=5)
    with pytest.raises(CollabError, match=r"min_confidence 1\.5"):
        PocketsphinxConfig(min_confidence=1.5)
    with pytest.raises(CollabError, match=r"garbage_prior 0\.0: valid: \(0, 1\]"):
        PocketsphinxConfig(garbage_prior=0.0)
    with pytest.raises(CollabError, match=r"tail_silence_s must be in \[0, 1\]"):
        PocketsphinxConfig(tail_silence_s=-0.1)
