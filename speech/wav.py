"""WAV files: read any PCM or float WAV as 16 kHz mono int16, write 16 kHz mono PCM16.

Read: RIFF/WAVE with format 1 (integer PCM, 8/16/24/32 bit), 3 (IEEE float, 32/64 bit) or
0xFFFE (extensible, with either of those as its subformat), any rate and channel count. Channels
are averaged; other rates are resampled with a Kaiser-windowed sinc (polyphase) low-pass at
0.95 of the lower Nyquist frequency.
"""

from __future__ import annotations

import math
import struct
import wave
from pathlib import Path

import numpy as np

from perception.errors import CollabError

SAMPLE_RATE_HZ = 16_000  # [Hz] the rate every recognizer here runs at

_PCM, _FLOAT, _EXTENSIBLE = 1, 3, 0xFFFE
_TAPS_PER_PHASE = 32  # [-] resampling filter length, in input samples at the lower rate
_KAISER_BETA = 8.0  # [-] about 80 dB stop-band attenuation
_MAX_RATE_HZ = 768_000  # [Hz] the highest rate read
_MAX_UP = 640  # [-] the largest up-sampling term of rate ratio 16 kHz / rate (11.025 kHz: 640/441)


def read_wav(path: Path) -> np.ndarray:
    """The samples of a WAV file as 16 kHz mono int16, converted where needed."""
    samples, rate = read_wav_raw(path)
    if rate > _MAX_RATE_HZ or SAMPLE_RATE_HZ // math.gcd(rate, SAMPLE_RATE_HZ) > _MAX_UP:
        # the resampler's filter grows with the terms of the ratio: an odd rate would take
        # unbounded time and memory
        raise CollabError(
            f"{path}: a sample rate of {rate} Hz cannot be converted to 16 kHz here; use a "
            f"common rate up to {_MAX_RATE_HZ // 1000} kHz (e.g. 8, 11.025, 22.05, 44.1, 48)"
        )
    mono = samples.mean(axis=1) if samples.shape[1] > 1 else samples[:, 0]
    if rate != SAMPLE_RATE_HZ:
        mono = resample(mono, rate, SAMPLE_RATE_HZ)
    out: np.ndarray = np.clip(np.round(mono * 32768.0), -32768, 32767).astype(np.int16)
    return out


def read_wav_raw(path: Path) -> tuple[np.ndarray, int]:
    """(samples (n, channels) float64 in [-1, 1), rate [Hz]) as stored in the file."""
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise CollabError(f"{path}: cannot read the file ({exc.strerror})") from None
    if len(data) < 12 or data[:4] != b"RIFF" or data[8:12] != b"WAVE":
        raise CollabError(f"{path}: not a WAV file (no RIFF/WAVE header)")
    fmt: bytes | None = None
    payload: bytes | None = None
    offset = 12
    while offset + 8 <= len(data):
        tag, size = struct.unpack_from("<4sI", data, offset)
        body = data[offset + 8 : offset + 8 + size]
        if tag == b"fmt ":
            fmt = body
        elif tag == b"data":
            payload = body  # a truncated last chunk keeps what is there
        offset += 8 + size + (size & 1)
    if fmt is None or len(fmt) < 16:
        raise CollabError(f"{path}: WAV file without a valid 'fmt ' chunk")
    if payload is None:
        raise CollabError(f"{path}: WAV file without a 'data' chunk")
    code, channels, rate, _, block, bits = struct.unpack_from("<HHIIHH", fmt)
    if code == _EXTENSIBLE and len(fmt) >= 26:
        code = struct.unpack_from("<H", fmt, 24)[0]  # the subformat GUID starts with the code
    if channels < 1 or rate < 1000:
        raise CollabError(f"{path}: WAV header says {channels} channel(s) at {rate} Hz")
    kinds = {(_PCM, 8), (_PCM, 16), (_PCM, 24), (_PCM, 32), (_FLOAT, 32), (_FLOAT, 64)}
    if (code, bits) not in kinds:
        raise CollabError(
            f"{path}: unsupported WAV encoding (format {code:#x}, {bits} bit); valid: integer "
            "PCM of 8, 16, 24 or 32 bit, or float of 32 or 64 bit"
        )
    width = bits // 8
    if block != width * channels:
        raise CollabError(f"{path}: WAV block size {block} does not fit {channels} x {bits} bit")
    frames = len(payload) // block
    raw = np.frombuffer(payload[: frames * block], dtype=np.uint8).reshape(frames, channels, width)
    return _decode(raw, code, bits).reshape(frames, channels), rate


def _decode(raw: np.ndarray, code: int, bits: int) -> np.ndarray:
    flat = np.ascontiguousarray(raw).reshape(-1)
    if code == _FLOAT:
        return np.frombuffer(flat.tobytes(), dtype=f"<f{bits // 8}").astype(np.float64)
    if bits == 8:  # unsigned, offset by 128
        return (flat.astype(np.float64) - 128.0) / 128.0
    if bits == 24:
        b = raw.reshape(-1, 3).astype(np.int32)
        value = b[:, 0] | (b[:, 1] << 8) | (b[:, 2] << 16)
        value = np.where(value >= 1 << 23, value - (1 << 24), value)
        return value.astype(np.float64) / float(1 << 23)
    dtype = {16: "<i2", 32: "<i4"}[bits]
    return np.frombuffer(flat.tobytes(), dtype=dtype).astype(np.float64) / float(1 << (bits - 1))


def write_wav(path: Path, samples: np.ndarray) -> None:
    """Write int16 samples as a 16 kHz mono PCM16 WAV file."""
    if samples.dtype != np.int16 or samples.ndim != 1:
        raise CollabError(f"{path}: write_wav takes 1-D int16 samples, got {samples.dtype}")
    with wave.open(str(path), "wb") as out:
        out.setnchannels(1)
        out.setsampwidth(2)
        out.setframerate(SAMPLE_RATE_HZ)
        out.writeframes(samples.astype("<i2").tobytes())


def resample(x: np.ndarray, rate_in: int, rate_out: int) -> np.ndarray:
    """`x` sampled at rate_in [Hz] resampled to rate_out [Hz] (polyphase windowed sinc).

    With up/down = rate_out/rate_in in lowest terms, output sample m lies at input position
    m * down / up; it is sum_k h[(p mod up) + k up] x[p div up - k] with p = m down + delay and h
    the low-pass designed at the up-sampled rate (gain `up`, cutoff at 0.95 of the lower Nyquist).
    """
    g = math.gcd(rate_in, rate_out)
    up, down = rate_out // g, rate_in // g
    n_out = (len(x) * up) // down
    taps = _TAPS_PER_PHASE * up * max(1, math.ceil(down / up))
    taps_per_phase = taps // up
    cutoff = 0.95 * 0.5 * min(rate_in, rate_out) / (rate_in * up)  # [cycles/sample], up-sampled
    n = np.arange(taps) - (taps - 1) / 2.0
    h = up * 2.0 * cutoff * np.sinc(2.0 * cutoff * n) * np.kaiser(taps, _KAISER_BETA)
    polyphase = h.reshape(taps_per_phase, up).T  # [phase, k] = h[phase + k up]
    delay = (taps - 1) // 2
    padded = np.concatenate([np.zeros(taps_per_phase), x, np.zeros(taps_per_phase)])
    out = np.empty(n_out)
    block = 8192
    for start in range(0, n_out, block):
        m = np.arange(start, min(start + block, n_out))
        p = m * down + delay
        index = (p // up)[:, None] - np.arange(taps_per_phase)[None, :] + taps_per_phase
        out[start : start + len(m)] = np.sum(polyphase[p % up] * padded[index], axis=1)
    return out
