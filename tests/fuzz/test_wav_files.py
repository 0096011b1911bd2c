"""WAV files (speech.wav): a damaged one fails with a clear error naming it, and no header can
make the reader take unbounded time or memory."""

from __future__ import annotations

import struct
from collections.abc import Callable
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from speech.wav import read_wav

VOICE = resources.files("collab.scenarios").joinpath("voice/stop_now.wav").read_bytes()
#: a real file, cut to its header and the first 0.1 s (the fuzzing is in the header and the cut)
SHORT = VOICE[:44] + VOICE[44 : 44 + 3200]
SHORT = SHORT[:4] + struct.pack("<I", len(SHORT) - 8) + SHORT[8:40] + struct.pack("<I", 3200)

#: the header's fields: (offset, struct format)
FIELDS = (
    (4, "<I"),  # RIFF size
    (16, "<I"),  # fmt chunk size
    (20, "<H"),  # format code
    (22, "<H"),  # channels
    (24, "<I"),  # sample rate [Hz]
    (28, "<I"),  # byte rate
    (32, "<H"),  # block align
    (34, "<H"),  # bits per sample
    (40, "<I"),  # data size
)
ODD = (0, 1, 2, 3, 7, 8, 24, 255, 256, 65535, 2**31 - 1, 2**32 - 1, 8000, 44100, 192000)


def valid(samples: np.ndarray) -> None:
    assert samples.dtype == np.int16 and samples.ndim == 1


@pytest.fixture(scope="module")
def path(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("wav") / "voice.wav"


def test_the_short_file_reads() -> None:
    assert SHORT[:4] == b"RIFF" and SHORT[36:40] == b"data"


@settings(max_examples=40, deadline=None)
@given(raw=st.binary(max_size=300))
def test_arbitrary_bytes_are_refused_or_read(
    raw: bytes, path: Path, reads_or_refuses: Callable[..., Any]
) -> None:
    path.write_bytes(raw)
    reads_or_refuses(lambda: read_wav(path), path, valid)


@settings(max_examples=120, deadline=None)
@given(data=st.data())
def test_a_damaged_real_wav_is_refused_or_read(
    data: st.DataObject,
    path: Path,
    reads_or_refuses: Callable[..., Any],
    garble: Callable[[st.DataObject, bytes], bytes],
) -> None:
    path.write_bytes(garble(data, SHORT))
    reads_or_refuses(lambda: read_wav(path), path, valid)


@settings(max_examples=150, deadline=None)
@given(data=st.data())
def test_odd_header_fields_are_refused_or_read(
    data: st.DataObject, path: Path, reads_or_refuses: Callable[..., Any]
) -> None:
    raw = bytearray(SHORT)
    for _ in range(data.draw(st.integers(1, 3), label="fields")):
        offset, fmt = data.draw(st.sampled_from(FIELDS), label="field")
        top = 2 ** (8 * struct.calcsize(fmt)) - 1
        value = data.draw(st.one_of(st.sampled_from(ODD), st.integers(0, top)), label="value")
        struct.pack_into(fmt, raw, offset, min(value, top))
    path.write_bytes(bytes(raw))
    reads_or_refuses(lambda: read_wav(path), path, valid)
