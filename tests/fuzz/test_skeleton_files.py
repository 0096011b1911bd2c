"""Skeleton CSVs and tagstreams (perception.skeleton): damaged ones fail with a clear error."""

from __future__ import annotations

import gzip
import re
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from collab.sim.gesture_generator import generate
from perception import files
from perception.errors import CollabError
from perception.skeleton import (
    MAX_COORDINATE_M,
    N_JOINTS,
    SkeletonTrack,
    Tag,
    format_skeleton_rows,
    read_skeleton_csv,
    read_tagstream,
)

ROOT = Path(__file__).resolve().parents[2]
MSRC = ROOT.parent / "shared" / "data" / "msrc12-dev"
LINES = 40  # frames of each real file the mutations start from


def head(text: str, lines: int = LINES) -> bytes:
    return "".join(text.splitlines(keepends=True)[:lines]).encode()


def recording_csv() -> bytes:
    """The project's skeleton.csv (102 columns) of a generated wave, untracked frames and all."""
    track = generate("wave", rng=np.random.default_rng(3), dropout_rate=2.0).track
    return head(format_skeleton_rows(track.t, track.positions, track.confidence, track.tracked))


TAGSTREAM = b"XQPCTick;Tag\r\n139167732109;G10 Change weapon\r\n139374887102;G1 Start system\r\n"
CSVS = {
    "kinect": head((ROOT / "recordings" / "tracks" / "waving.csv").read_text()),
    "recording": recording_csv(),
}
TAGSTREAMS = {"written": TAGSTREAM}
if MSRC.is_dir():  # the published MSRC-12 files, where they are beside the project
    CSVS["msrc12"] = head(gzip.decompress((MSRC / "P1_1_1_p06.csv.gz").read_bytes()).decode())
    TAGSTREAMS["msrc12"] = gzip.decompress((MSRC / "P1_1_1_p06.tagstream.gz").read_bytes())


def valid_track(track: SkeletonTrack) -> None:
    n = len(track)
    assert n >= 1
    assert track.positions.shape == (n, N_JOINTS, 3) and track.confidence.shape == (n, N_JOINTS)
    assert track.tracked.dtype == bool and track.tracked.shape == (n,)
    for array in (track.t, track.positions, track.confidence):
        assert np.all(np.isfinite(array))
    assert np.all(np.diff(track.t) >= 0)
    assert np.all((track.confidence >= 0) & (track.confidence <= 1))
    assert np.all(np.abs(track.positions) <= MAX_COORDINATE_M)


def valid_tags(tags: list[Tag]) -> None:
    times = [tag.t for tag in tags]
    assert all(np.isfinite(times)) and all(t >= 0 for t in times) and times == sorted(times)
    assert all(re.fullmatch(r"G[0-9]+", tag.gesture) for tag in tags)
    assert all("\n" not in tag.name and tag.name == tag.name.strip() for tag in tags)


@pytest.fixture(scope="module")
def folder(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("skeleton")


def write(folder: Path, raw: bytes, name: str, gz: bool) -> Path:
    path = folder / (name + ".gz" if gz else name)
    path.write_bytes(gzip.compress(raw, mtime=0) if gz else raw)
    return path


# Text that looks like a CSV: rows of numbers and odd tokens, of varying width.
CSV_LIKE = st.lists(
    st.lists(
        st.one_of(
            st.floats(allow_nan=True, allow_infinity=True).map(repr),
            st.integers().map(str),
            st.sampled_from(["nan", "-inf", "1e400", "", "x", "0", "1", "\u0661", "\x00"]),
        ),
        min_size=0,
        max_size=110,
    ).map(" ".join),
    max_size=6,
).map(lambda rows: "\n".join(rows).encode())


@settings(max_examples=80, deadline=None)
@given(
    raw=st.one_of(st.binary(max_size=400), st.text(max_size=400).map(str.encode), CSV_LIKE),
    gz=st.booleans(),
)
def test_arbitrary_bytes_are_refused_or_read(
    raw: bytes, gz: bool, folder: Path, reads_or_refuses: Callable[..., Any]
) -> None:
    csv = write(folder, raw, "any.csv", gz)
    reads_or_refuses(lambda: read_skeleton_csv(csv), csv, valid_track)
    tags = write(folder, raw, "any.tagstream", gz)
    reads_or_refuses(lambda: read_tagstream(tags), tags, valid_tags)


@settings(max_examples=200, deadline=None)
@given(name=st.sampled_from(sorted(CSVS)), gz=st.booleans(), data=st.data())
def test_a_damaged_skeleton_csv_is_refused_or_read(
    name: str,
    gz: bool,
    data: st.DataObject,
    folder: Path,
    reads_or_refuses: Callable[..., Any],
    garble: Callable[[st.DataObject, bytes], bytes],
) -> None:
    csv = write(folder, garble(data, CSVS[name]), f"{name}.csv", gz)
    reads_or_refuses(lambda: read_skeleton_csv(csv), csv, valid_track)


@settings(max_examples=60, deadline=None)
@given(name=st.sampled_from(sorted(CSVS)), data=st.data())
def test_a_damaged_gzip_file_is_refused_or_read(
    name: str,
    data: st.DataObject,
    folder: Path,
    reads_or_refuses: Callable[..., Any],
    garble: Callable[[st.DataObject, bytes], bytes],
) -> None:
    """The compressed bytes themselves garbled or truncated."""
    csv = folder / f"{name}.csv.gz"
    csv.write_bytes(garble(data, gzip.compress(CSVS[name], mtime=0)))
    reads_or_refuses(lambda: read_skeleton_csv(csv), csv, valid_track)


@settings(max_examples=150, deadline=None)
@given(name=st.sampled_from(sorted(TAGSTREAMS)), gz=st.booleans(), data=st.data())
def test_a_damaged_tagstream_is_refused_or_read(
    name: str,
    gz: bool,
    data: st.DataObject,
    folder: Path,
    reads_or_refuses: Callable[..., Any],
    garble: Callable[[st.DataObject, bytes], bytes],
) -> None:
    tags = write(folder, garble(data, TAGSTREAMS[name]), f"{name}.tagstream", gz)
    reads_or_refuses(lambda: read_tagstream(tags), tags, valid_tags)


def kinect_line(stamp: str = "1000", value: str = "0.5") -> str:
    return " ".join([stamp, *([value] * (4 * N_JOINTS))])


@pytest.mark.parametrize(
    ("text", "message"),
    [
        (b"\n\n" + kinect_line(value="x").encode(), "line 3, column 2: 'x' is not a number"),
        (f"{kinect_line()}\n\n\n1 2 3\n".encode(), "line 4 has 3 columns"),
        (f"{kinect_line()}\n{kinect_line(value='2e3')}\n".encode(), "line 2 has a joint coord"),
        (f"{kinect_line('5')}\n\n{kinect_line('4')}\n".encode(), "line 3: timestamps go back"),
        (b"\xef\xbb\xbf" + kinect_line().encode() + b"\xff", "not a UTF-8 text file"),
        (b"\x1f\x8b\x08\x00", "a damaged gzip file"),
    ],
)
def test_what_the_fuzzing_found_in_csvs_is_a_clear_error(
    tmp_path: Path, text: bytes, message: str
) -> None:
    path = tmp_path / "bad.csv"
    path.write_bytes(text)
    with pytest.raises(CollabError, match=message) as info:
        read_skeleton_csv(path)
    assert str(path) in str(info.value)


def test_a_byte_order_mark_is_not_a_value(tmp_path: Path) -> None:
    path = tmp_path / "bom.csv"
    path.write_bytes(b"\xef\xbb\xbf" + kinect_line().encode() + b"\r\n")
    assert len(read_skeleton_csv(path)) == 1


@pytest.mark.parametrize(
    ("text", "message"),
    [
        (b"XQPCTick;Tag\n" + b"1" * 5000 + b";G1 x\n", "line 2 is not '<tick>;G<n> <name>'"),
        (b"XQPCTick;Tag\n\n\n" + b"1" * 400 + b";G1 x\n", "line 4 is not"),
        ("XQPCTick;Tag\n\u0661;G1 x\n".encode(), "line 2 is not"),
    ],
)
def test_what_the_fuzzing_found_in_tagstreams_is_a_clear_error(
    tmp_path: Path, text: bytes, message: str
) -> None:
    path = tmp_path / "bad.tagstream"
    path.write_bytes(text)
    with pytest.raises(CollabError, match=message):
        read_tagstream(path)


def test_a_gzip_bomb_is_refused(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(files, "MAX_DECOMPRESSED_BYTES", 1 << 16)
    path = tmp_path / "bomb.csv.gz"
    path.write_bytes(gzip.compress(b"0" * (1 << 20)))
    with pytest.raises(CollabError, match=r"bomb.csv.gz: decompresses to more than 0.0625 MB"):
        read_skeleton_csv(path)
