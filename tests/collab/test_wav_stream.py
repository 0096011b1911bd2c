"""Streamed WAV files: valid at every flush, and read back whatever their header says."""

from __future__ import annotations

import struct
import wave
from pathlib import Path

import numpy as np
import pytest

from collab.wav_stream import WavStreamWriter, read_wav_pcm16
from perception.errors import CollabError

RATE_HZ = 16_000  # [Hz]


def samples(n: int, seed: int = 0) -> np.ndarray:
    return np.random.default_rng(seed).integers(-32768, 32768, n).astype(np.int16)


def test_the_file_is_a_valid_wav_after_every_flush(tmp_path: Path) -> None:
    path = tmp_path / "a.wav"
    writer = WavStreamWriter(path, rate_hz=RATE_HZ)
    written = []
    for i in range(3):
        chunk = samples(320, seed=i)
        writer.write(chunk)
        written.append(chunk)
        writer.flush()
        with wave.open(str(path)) as wav:
            assert wav.getnframes() == 320 * (i + 1)
            frames = np.frombuffer(wav.readframes(wav.getnframes()), dtype="<i2")
        assert np.array_equal(frames, np.concatenate(written))
    writer.close()
    writer.close()
    notes: list[str] = []
    assert np.array_equal(
        read_wav_pcm16(path, rate_hz=RATE_HZ, warnings=notes), np.concatenate(written)
    )
    assert notes == []


def test_chunks_after_the_data_are_not_taken_for_samples(tmp_path: Path) -> None:
    """A LIST chunk after the data (as some tools write) is a chunk, not audio."""
    path = tmp_path / "a.wav"
    with wave.open(str(path), "wb") as wav:
        wav.setnchannels(1)
        wav.setsampwidth(2)
        wav.setframerate(RATE_HZ)
        wav.writeframes(samples(100).tobytes())
    info = b"INFOISFT" + struct.pack("<I", 5) + b"test\x00\x00"
    with open(path, "ab") as f:
        f.write(b"LIST" + struct.pack("<I", len(info)) + info)
    notes: list[str] = []
    assert np.array_equal(read_wav_pcm16(path, rate_hz=RATE_HZ, warnings=notes), samples(100))
    assert notes == []


def test_an_unknown_size_means_the_rest_of_the_file(tmp_path: Path) -> None:
    path = tmp_path / "a.wav"
    writer = WavStreamWriter(path, rate_hz=RATE_HZ)
    writer.write(samples(50))
    writer.close()
    raw = bytearray(path.read_bytes())
    raw[40:44] = struct.pack("<I", 0xFFFFFFFF)
    path.write_bytes(bytes(raw))
    notes: list[str] = []
    assert np.array_equal(read_wav_pcm16(path, rate_hz=RATE_HZ, warnings=notes), samples(50))
    assert notes == []


@pytest.mark.parametrize(
    ("channels", "width", "match"),
    [(2, 2, r"format 1, 2 channels, 16 bits"), (1, 1, r"format 1, 1 channels, 8 bits")],
)
def test_other_formats_are_refused(tmp_path: Path, channels: int, width: int, match: str) -> None:
    path = tmp_path / "a.wav"
    with wave.open(str(path), "wb") as wav:
        wav.setnchannels(channels)
        wav.setsampwidth(width)
        wav.setframerate(RATE_HZ)
        wav.writeframes(b"\x00" * 8)
    with pytest.raises(CollabError, match=match + r"; a recording's audio is 16000 Hz mono"):
        read_wav_pcm16(path, rate_hz=RATE_HZ, warnings=[])


def test_not_a_wav_is_refused(tmp_path: Path) -> None:
    path = tmp_path / "a.wav"
    path.write_bytes(b"ID3 not a wav")
    with pytest.raises(CollabError, match=r"a.wav: not a WAV file"):
        read_wav_pcm16(path, rate_hz=RATE_HZ, warnings=[])
