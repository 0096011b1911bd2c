"""Mono PCM16 WAV files written as a stream (crash-safe header) and read back tolerantly.

The writer appends samples and rewrites the header's two sizes at every `flush()`, so a process
killed at any moment leaves a valid WAV holding at least the audio up to the last flush. The
reader believes the samples actually in the file when the header's sizes disagree with its length
(a writer killed between appending and rewriting the header), and says so.
"""

from __future__ import annotations

import os
import struct
from pathlib import Path
from typing import BinaryIO

import numpy as np

from perception.errors import CollabError

IntArray = np.ndarray

_HEADER_BYTES = 44  # [B] RIFF header, 16-byte fmt chunk, data chunk header
_PCM = 1  # WAVE_FORMAT_PCM
_EXTENSIBLE = 0xFFFE  # WAVE_FORMAT_EXTENSIBLE, whose sub-format GUID starts with the format code
_UNKNOWN_SIZE = 0xFFFFFFFF  # what streaming writers put in a size they never knew


class WavStreamWriter:
    """Appends int16 samples to a mono PCM16 WAV file; `flush()` makes them durable and valid."""

    def __init__(self, path: Path, *, rate_hz: int) -> None:
        self.path = path
        self.rate_hz = rate_hz
        self.samples_written = 0
        self._file: BinaryIO | None = open(path, "xb")  # noqa: SIM115 - a long-lived stream
        self._file.write(_header(rate_hz, 0))
        self._file.flush()

    def write(self, samples: IntArray) -> None:
        if self._file is None:
            raise ValueError(f"{self.path}: the audio stream is closed")
        self._file.write(np.asarray(samples, dtype="<i2").tobytes())
        self.samples_written += len(samples)

    def flush(self) -> None:
        """Push the samples to the OS, then the sizes that count them into the header."""
        if self._file is None:
            return
        f = self._file
        f.flush()
        data_bytes = 2 * self.samples_written  # [B]
        f.seek(4)
        f.write(struct.pack("<I", 36 + data_bytes))
        f.seek(40)
        f.write(struct.pack("<I", data_bytes))
        f.seek(0, os.SEEK_END)
        f.flush()

    def close(self) -> None:
        if self._file is None:
            return
        self.flush()
        os.fsync(self._file.fileno())
        self._file.close()
        self._file = None


def _header(rate_hz: int, data_bytes: int) -> bytes:
    return (
        b"RIFF"
        + struct.pack("<I", 36 + data_bytes)
        + b"WAVEfmt "
        + struct.pack("<IHHIIHH", 16, _PCM, 1, rate_hz, 2 * rate_hz, 2, 16)
        + b"data"
        + struct.pack("<I", data_bytes)
    )


def read_wav_pcm16(path: Path, *, rate_hz: int, warnings: list[str]) -> IntArray:
    """The int16 samples of a mono PCM16 WAV file at `rate_hz`; disagreements go to `warnings`."""
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise CollabError(f"cannot read {path}: {exc.strerror}") from exc
    want = f"a recording's audio is {rate_hz} Hz mono 16-bit PCM WAV"
    if len(raw) < 12 or raw[:4] != b"RIFF" or raw[8:12] != b"WAVE":
        raise CollabError(f"{path}: not a WAV file (no RIFF/WAVE header); {want}")
    fmt: tuple[int, ...] | None = None
    pos = 12
    while pos + 8 <= len(raw):
        chunk_id, size = raw[pos : pos + 4], struct.unpack_from("<I", raw, pos + 4)[0]
        body = pos + 8
        if chunk_id == b"fmt ":
            if size < 16 or body + size > len(raw):
                raise CollabError(f"{path}: a damaged fmt chunk; {want}")
            fmt = struct.unpack_from("<HHIIHH", raw, body)
            if fmt[0] == _EXTENSIBLE and size >= 26:
                fmt = (struct.unpack_from("<H", raw, body + 24)[0], *fmt[1:])
        elif chunk_id == b"data":
            if fmt is None:
                raise CollabError(f"{path}: the data chunk comes before any fmt chunk; {want}")
            code, channels, rate, _, _, bits = fmt
            if (code, channels, bits) != (_PCM, 1, 16):
                raise CollabError(
                    f"{path}: format {code}, {channels} channels, {bits} bits; {want}"
                )
            if rate != rate_hz:
                raise CollabError(f"{path}: {rate} Hz; {want}")
            end = _data_end(raw, body, size, path, warnings)
            return np.frombuffer(raw[body:end], dtype="<i2").astype(np.int16)
        pos = body + size + (size & 1)  # chunks are padded to an even length
    raise CollabError(f"{path}: no data chunk; {want}")


def _data_end(raw: bytes, body: int, size: int, path: Path, warnings: list[str]) -> int:
    """Where the samples end: the header's size when the file agrees, else the file's end."""
    available = len(raw) - body
    usable = available - (available & 1)  # a torn last sample is no sample
    if size == _UNKNOWN_SIZE or size > available:
        if size != _UNKNOWN_SIZE:
            warnings.append(
                f"{path}: the header promises {size // 2} samples, the file holds {usable // 2}; "
                "reading those (the file was cut short)"
            )
        return body + usable
    if size < available and not _chunks_follow(raw, body + size + (size & 1)):
        warnings.append(
            f"{path}: the header counts {size // 2} samples, the file holds {usable // 2}; "
            "reading them all (the writer stopped before its last flush)"
        )
        return body + usable
    return body + size - (size & 1)


def _chunks_follow(raw: bytes, pos: int) -> bool:
    """Whether the bytes from pos on are well-formed RIFF chunks (e.g. a LIST chunk after data)."""
    while pos + 8 <= len(raw):
        chunk_id, size = raw[pos : pos + 4], struct.unpack_from("<I", raw, pos + 4)[0]
        if not all(0x20 <= b < 0x7F for b in chunk_id) or pos + 8 + size > len(raw):
            return False
        pos += 8 + size + (size & 1)
    return pos == len(raw)
