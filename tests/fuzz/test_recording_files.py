"""Recordings (collab.recording.Recording): a damaged file in a recording's folder fails with a
clear error naming that file, or the recording reads (what a torn write leaves is read around)."""

from __future__ import annotations

import runpy
import shutil
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from collab.recording import Recording, RecordingWriter

CHILD = runpy.run_path(str(Path(__file__).resolve().parents[1] / "collab" / "recording_child.py"))
TICKS = 600  # 0.6 s: skeletons, audio, six depth images, timeline and events


def valid(recording: Recording) -> None:
    """Every stream as the session would read it: finite skeletons, int16 audio, depth images
    of the camera's shape in metres."""
    for _, skeleton in recording.skeletons:
        assert np.all(np.isfinite(skeleton.positions)) and skeleton.positions.shape == (20, 3)
    if recording.audio is not None:
        assert recording.audio.samples.dtype == np.int16
    camera = recording.camera()
    for tick in recording.depth_ticks:
        depth = recording.depth(tick)
        assert depth.dtype == np.float32
        if camera is not None:
            assert depth.shape == (camera.intrinsics.height, camera.intrinsics.width)


@pytest.fixture(scope="module")
def pristine(tmp_path_factory: pytest.TempPathFactory) -> Path:
    directory = tmp_path_factory.mktemp("recording") / "pristine"
    writer = RecordingWriter(
        directory, config={"name": "fuzz"}, robot="lwr4", camera=CHILD["CAMERA"], calibration=""
    )
    for tick in range(TICKS):
        CHILD["write_tick"](writer, tick)
    writer.close({"ticks": TICKS})
    return directory


@pytest.fixture(scope="module")
def files(pristine: Path) -> list[str]:
    return sorted(str(p.relative_to(pristine)) for p in pristine.rglob("*") if p.is_file())


@pytest.fixture(scope="module")
def work(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("recording") / "work"


def test_the_pristine_recording_is_whole(pristine: Path, files: list[str]) -> None:
    recording = Recording.open(pristine)
    assert recording.complete and recording.warnings == ()
    assert {"session.toml", "skeleton.csv", "audio.wav", "depth/0.png"} <= set(files)
    valid(recording)


def _open(directory: Path) -> Recording:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # torn rows are read around with a warning
        recording = Recording.open(directory)
    valid(recording)  # inside the reader's time limit and error check: depth images load lazily
    return recording


@settings(max_examples=200, deadline=None)
@given(data=st.data())
def test_a_damaged_file_of_a_recording_is_refused_or_read(
    data: st.DataObject,
    pristine: Path,
    files: list[str],
    work: Path,
    reads_or_refuses: Callable[..., Any],
    garble: Callable[[st.DataObject, bytes], bytes],
) -> None:
    if work.exists():
        shutil.rmtree(work)
    shutil.copytree(pristine, work)
    damaged = work / data.draw(st.sampled_from(files), label="file")
    damaged.write_bytes(garble(data, damaged.read_bytes()))
    reads_or_refuses(lambda: _open(work), damaged, lambda recording: None)


@settings(max_examples=40, deadline=None)
@given(data=st.data())
def test_a_missing_file_of_a_recording_is_refused_or_read(
    data: st.DataObject,
    pristine: Path,
    files: list[str],
    work: Path,
    reads_or_refuses: Callable[..., Any],
) -> None:
    if work.exists():
        shutil.rmtree(work)
    shutil.copytree(pristine, work)
    missing = work / data.draw(st.sampled_from(files), label="file")
    missing.unlink()
    reads_or_refuses(lambda: _open(work), missing, lambda recording: None)
