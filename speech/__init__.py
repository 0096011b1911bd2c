"""Speech: audio sources, voice activity, recognizers and the command vocabulary."""

from speech.audio import AudioChunk, MicrophoneSource, WavSource, chunks_of, mix_at_snr
from speech.endpointer import Endpointer, EndpointerConfig, Utterance, level_db
from speech.recognizers import BACKENDS, Recognizer, VoiceEvent, make_recognizer
from speech.vocabulary import Vocabulary, load_vocabulary
from speech.wav import SAMPLE_RATE_HZ, read_wav, write_wav

__all__ = [
    "BACKENDS",
    "SAMPLE_RATE_HZ",
    "AudioChunk",
    "Endpointer",
    "EndpointerConfig",
    "MicrophoneSource",
    "Recognizer",
    "Utterance",
    "Vocabulary",
    "VoiceEvent",
    "WavSource",
    "chunks_of",
    "level_db",
    "load_vocabulary",
    "make_recognizer",
    "mix_at_snr",
    "read_wav",
    "write_wav",
]
