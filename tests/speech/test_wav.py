"""WAV files: every common encoding, rate and channel count read as 16 kHz mono; bad files."""

from __future__ import annotations

import struct
import wave
from pathlib import Path

import numpy as np
import pytest

from perception.errors import CollabError
from speech.wav import SAMPLE_RATE_HZ, read_wav, read_wav_raw, resample, write_wav


def tone(rate: int, seconds: float, hz: float = 440.0) -> np.ndarray:
    t = np.arange(int(rate * seconds)) / rate
    return 0.5 * np.sin(2 * np.pi * hz * t)


def riff(path: Path, data: bytes, *, code: int, channels: int, rate: int, bits: int) -> Path:
    block = channels * bits // 8
    fmt = struct.pack("<HHIIHH", code, channels, rate, rate * block, block, bits)
    if code == 0xFFFE:  # extensible: cbSize, valid bits, channel mask, subformat GUID
        fmt += struct.pack("<HHI", 22, bits, 0) + struct.pack("<H", 1) + bytes(14)
    body = b"WAVE" + b"fmt " + struct.pack("<I", len(fmt)) + fmt
    body += b"data" + struct.pack("<I", len(data)) + data
    path.write_bytes(b"RIFF" + struct.pack("<I", len(body)) + body)
    return path


def dominant_hz(x: np.ndarray) -> float:
    spectrum = np.abs(np.fft.rfft(x * np.hanning(len(x))))
    return float(np.fft.rfftfreq(len(x), 1.0 / SAMPLE_RATE_HZ)[np.argmax(spectrum)])


@pytest.mark.parametrize("rate", [8000, 11025, 16000, 22050, 44100, 48000])
def test_other_rates_are_resampled_keeping_pitch_and_level(tmp_path: Path, rate: int) -> None:
    path = tmp_path / "t.wav"
    with wave.open(str(path), "wb") as out:
        out.setnchannels(1)
        out.setsampwidth(2)
        out.setframerate(rate)
        out.writeframes((tone(rate, 0.5) * 32767).astype("<i2").tobytes())
    x = read_wav(path)
    assert x.dtype == np.int16
    assert len(x) == pytest.approx(0.5 * SAMPLE_RATE_HZ, abs=1)
    middle = x[1000:-1000].astype(np.float64) / 32768
    assert dominant_hz(middle) == pytest.approx(440.0, abs=3.0)
    assert np.sqrt(np.mean(middle**2)) == pytest.approx(0.5 / np.sqrt(2), rel=0.01)


def test_stereo_is_averaged_to_mono(tmp_path: Path) -> None:
    left, right = tone(16000, 0.2, 300.0), tone(16000, 0.2, 1000.0)
    frames = (np.stack([left, right], axis=1) * 32767).astype("<i2").tobytes()
    path = riff(tmp_path / "s.wav", frames, code=1, channels=2, rate=16000, bits=16)
    x = read_wav(path).astype(np.float64) / 32768
    np.testing.assert_allclose(x, (left + right) / 2, atol=2e-4)


@pytest.mark.parametrize(
    ("code", "bits", "dtype"),
    [
        (1, 8, None),
        (1, 24, None),
        (1, 32, "<i4"),
        (3, 32, "<f4"),
        (3, 64, "<f8"),
        (0xFFFE, 16, "<i2"),
    ],
)
def test_every_common_encoding_reads(
    tmp_path: Path, code: int, bits: int, dtype: str | None
) -> None:
    x = tone(16000, 0.1)
    if bits == 8:
        data = np.round(x * 127 + 128).astype(np.uint8).tobytes()
    elif bits == 24:
        ints = np.round(x * (2**23 - 1)).astype("<i4")
        data = b"".join(int(v).to_bytes(3, "little", signed=True) for v in ints)
    elif code == 3:
        data = x.astype(dtype).tobytes()
    else:
        data = np.round(x * (2 ** (bits - 1) - 1)).astype(dtype).tobytes()
    path = riff(tmp_path / "e.wav", data, code=code, channels=1, rate=16000, bits=bits)
    samples, rate = read_wav_raw(path)
    assert rate == 16000 and samples.shape == (1600, 1)
    np.testing.assert_allclose(samples[:, 0], x, atol=1.0 / 100 if bits == 8 else 1e-4)


def test_a_written_file_reads_back_unchanged(tmp_path: Path) -> None:
    x = np.random.default_rng(0).integers(-30000, 30000, 5000).astype(np.int16)
    write_wav(tmp_path / "w.wav", x)
    np.testing.assert_array_equal(read_wav(tmp_path / "w.wav"), x)


@pytest.mark.parametrize(
    ("content", "message"),
    [
        (b"", "not a WAV file"),
        (b"ID3\x03 an mp3 file, really", "not a WAV file"),
        (b"RIFF\x04\x00\x00\x00WAVE", "without a valid 'fmt ' chunk"),
    ],
)
def test_bad_files_name_the_file(tmp_path: Path, content: bytes, message: str) -> None:
    path = tmp_path / "bad.wav"
    path.write_bytes(content)
    with pytest.raises(CollabError) as error:
        read_wav(path)
    assert str(path) in str(error.value) and message in str(error.value)


def test_unsupported_encodings_and_missing_data_are_clear(tmp_path: Path) -> None:
    alaw = riff(tmp_path / "a.wav", bytes(100), code=6, channels=1, rate=8000, bits=8)
    message = r"a\.wav: unsupported WAV encoding \(format 0x6, 8 bit\)"
    with pytest.raises(CollabError, match=message):
        read_wav(alaw)
    path = riff(tmp_path / "n.wav", b"", code=1, channels=1, rate=16000, bits=16)
    path.write_bytes(path.read_bytes().replace(b"data", b"junk"))
    with pytest.raises(CollabError, match=r"n\.wav: WAV file without a 'data' chunk"):
        read_wav(path)
    with pytest.raises(CollabError, match="cannot read the file"):
        read_wav(tmp_path / "missing.wav")


def test_resampling_removes_what_the_lower_rate_cannot_hold() -> None:
    x = tone(48000, 0.5, 11000.0)  # above 8 kHz: must not alias into the 16 kHz signal
    y = resample(x, 48000, 16000)
    assert np.sqrt(np.mean(y[200:-200] ** 2)) < 1e-3
