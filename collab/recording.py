"""Session recordings: a folder of plain files, written as the session runs, and read back."""

from __future__ import annotations

import dataclasses
import datetime as dt
import json
from collections.abc import Mapping
from pathlib import Path
from types import TracebackType
from typing import Any, Protocol

import cv2
import numpy as np

from collab import __version__
from collab.csv_stream import AppendStream, CsvStream
from collab.recording_files import (
    AUDIO_COLUMNS,
    AUDIO_CSV,
    AUDIO_RATE_HZ,
    AUDIO_WAV,
    COPIED_FILES,
    DEPTH_COLUMNS,
    DEPTH_CSV,
    DEPTH_DIR,
    EVENTS_COLUMNS,
    EVENTS_CSV,
    FORMAT_VERSION,
    SESSION_TOML,
    SKELETON_CSV,
    SKELETON_TICKS_COLUMNS,
    SKELETON_TICKS_CSV,
    STREAM_FILES,
    SUMMARY_JSON,
    TIMELINE_COLUMNS,
    TIMELINE_CSV,
    RecordingWarning,
    TruthEvent,
    check_kind,
    depth_to_mm,
    encode_data,
    json_default,
    number,
    skeleton_line,
    write_atomic,
)
from collab.recording_reader import Recording
from collab.recording_streams import AudioTrack
from collab.timeline import TimelineDifference, TimelineEntry, compare_timelines, load_timeline
from collab.toml_writer import dumps_toml
from collab.wav_stream import WavStreamWriter
from perception.camera import Camera
from perception.errors import CollabError
from perception.skeleton import N_JOINTS, Skeleton

FloatArray = np.ndarray
IntArray = np.ndarray

__all__ = [
    "AudioTrack",
    "Recording",
    "RecordingWarning",
    "RecordingWriter",
    "TimelineDifference",
    "TimelineEntry",
    "TruthEvent",
    "compare_timelines",
    "load_timeline",
]


class _Stream(Protocol):
    def flush(self) -> None: ...
    def close(self) -> None: ...


class RecordingWriter:
    """Writes one session's recording folder, stream by stream, as the session runs.

    Streams start when their first item arrives; each CSV row and audio chunk is appended and
    reaches the file at a flush: every `flush_period_s` of session time (the times given to the
    calls), at `flush()` and at `close()`. A process killed at any point leaves a folder that
    `Recording.open` reads up to the last flush (and usually beyond), with `complete` False.
    """

    def __init__(
        self,
        directory: Path,
        *,
        config: Mapping[str, Any],  # the scenario's full config, written to session.toml
        robot: str,  # the robot model's name
        camera: Camera | None,  # the depth camera, if the cell has one
        calibration: str,  # the contact calibration's path ("" if none)
        overwrite: bool = False,  # replace a recording already in `directory`
        flush_period_s: float = 1.0,  # [s] of session time between flushes
    ) -> None:
        if "recording" in config:
            raise CollabError(
                "a session config cannot have a 'recording' section: session.toml keeps that "
                "name for the recording's own table"
            )
        if not flush_period_s > 0:
            raise ValueError("flush_period_s must be > 0 [s]")
        self.directory = Path(directory)
        self.camera = camera
        self.flush_period_s = flush_period_s
        _prepare(self.directory, overwrite=overwrite)
        self._config_toml = dumps_toml(config)
        self._info: dict[str, Any] = {
            "format": FORMAT_VERSION,
            "software": f"collab {__version__}",
            "created": dt.datetime.now(dt.UTC).isoformat(timespec="seconds"),
            "robot": robot,
            "calibration": calibration,
            "audio_rate_hz": AUDIO_RATE_HZ,
            "streams": [],
        }
        if camera is not None:
            self._info["camera"] = {
                **dataclasses.asdict(camera.intrinsics),
                "T_world_camera": np.asarray(camera.T_world_camera).tolist(),
            }
        self._write_session_toml()
        self._skeleton: tuple[AppendStream, CsvStream] | None = None
        self._audio: tuple[WavStreamWriter, CsvStream] | None = None
        self._depth: CsvStream | None = None
        self._events: CsvStream | None = None
        self._timeline: CsvStream | None = None
        self._last_skeleton_tick: int | None = None
        self._last_depth_tick: int | None = None
        self._next_flush_t: float | None = None
        self._closed = False

    def set_config(self, config: Mapping[str, Any]) -> None:
        """Replace the config session.toml keeps (rewritten at once, atomically)."""
        self._check_open()
        if "recording" in config:
            raise CollabError("a session config cannot have a 'recording' section")
        self._config_toml = dumps_toml(config)
        self._write_session_toml()

    # --- streams ------------------------------------------------------------------------------

    def skeleton(self, tick: int, skeleton: Skeleton) -> None:
        """A tracker frame in the camera's optical frame, seen at `tick`."""
        self._check_open()
        if skeleton.frame != "camera":
            raise ValueError(f"record skeletons in the camera frame, not {skeleton.frame!r}")
        positions = np.asarray(skeleton.positions, dtype=np.float64)
        confidence = np.asarray(skeleton.confidence, dtype=np.float64)
        if positions.shape != (N_JOINTS, 3) or confidence.shape != (N_JOINTS,):
            raise ValueError("a skeleton needs positions (20, 3) [m] and confidence (20,)")
        if not (np.all(np.isfinite(positions)) and np.all(np.isfinite(confidence))):
            raise ValueError(f"skeleton at tick {tick}: positions and confidence must be finite")
        if self._last_skeleton_tick is not None and tick <= self._last_skeleton_tick:
            raise ValueError(
                f"skeleton ticks must increase: {tick} after {self._last_skeleton_tick}"
            )
        if self._skeleton is None:
            self._start("skeleton")
            self._skeleton = (
                AppendStream(self.directory / SKELETON_CSV),
                CsvStream(self.directory / SKELETON_TICKS_CSV, columns=SKELETON_TICKS_COLUMNS),
            )
        rows, ticks = self._skeleton
        rows.write_line(skeleton_line(skeleton.t, positions, confidence, skeleton.tracked))
        ticks.write_row([str(tick), number(skeleton.t)])
        self._last_skeleton_tick = tick
        self._clock(skeleton.t)

    def audio(self, t: float, samples: IntArray) -> None:
        """A chunk of 16 kHz mono int16 samples whose first sample was taken at `t` [s]."""
        self._check_open()
        samples = np.asarray(samples)
        if samples.dtype != np.int16 or samples.ndim != 1:
            raise ValueError(
                f"audio chunks are 1-D int16 samples, not {samples.dtype} {samples.shape}"
            )
        if self._audio is None:
            self._start("audio")
            # audio.csv first: a WAV never exists without the file that places it in time
            index = CsvStream(self.directory / AUDIO_CSV, columns=AUDIO_COLUMNS)
            self._audio = (
                WavStreamWriter(self.directory / AUDIO_WAV, rate_hz=AUDIO_RATE_HZ),
                index,
            )
        wav, index = self._audio
        if len(samples):
            index.write_row([number(t), str(wav.samples_written), str(len(samples))])
            wav.write(samples)
        self._clock(t)

    def depth(self, tick: int, t: float, depth_m: FloatArray) -> None:
        """A depth image [m] (float, NaN: no reading), taken at `t` [s], seen at `tick`."""
        self._check_open()
        depth = np.asarray(depth_m)
        if depth.ndim != 2 or not np.issubdtype(depth.dtype, np.floating):
            raise ValueError(
                f"a depth image is a 2-D float array [m], not {depth.dtype} {depth.shape}"
            )
        if self.camera is not None:
            k = self.camera.intrinsics
            if depth.shape != (k.height, k.width):
                raise ValueError(
                    f"depth image {depth.shape}; the camera's is {(k.height, k.width)}"
                )
        if self._last_depth_tick is not None and tick <= self._last_depth_tick:
            raise ValueError(f"depth ticks must increase: {tick} after {self._last_depth_tick}")
        mm = depth_to_mm(depth)
        # OpenCV's default PNG settings: about 30 ms and 300 kB for a noisy 640x480 frame here,
        # faster than an explicit level 1 (50 ms); level 0 is 17 ms but twice the bytes
        ok, png = cv2.imencode(".png", mm)
        if not ok:
            raise CollabError(f"depth frame at tick {tick}: OpenCV could not encode it as PNG")
        if self._depth is None:
            self._start("depth")
            (self.directory / DEPTH_DIR).mkdir()
            self._depth = CsvStream(self.directory / DEPTH_CSV, columns=DEPTH_COLUMNS)
        # the image is in place before the row that names it
        write_atomic(self.directory / DEPTH_DIR / f"{tick}.png", png.tobytes(), durable=False)
        self._depth.write_row([str(tick), number(t)])
        self._last_depth_tick = tick
        self._clock(t)

    def truth_event(
        self, t: float, kind: str, label: str, data: Mapping[str, Any] | None = None
    ) -> None:
        """A ground-truth label the scenario knows (what was scripted to happen, at `t` [s])."""
        self._check_open()
        check_kind(kind)
        if self._events is None:
            self._start("events")
            self._events = CsvStream(self.directory / EVENTS_CSV, columns=EVENTS_COLUMNS)
        # ground truth is often known ahead (a scenario's script): it does not move the clock
        self._events.write_row([number(t), kind, label, encode_data(data)])

    def timeline(
        self, t: float, tick: int, kind: str, text: str, data: Mapping[str, Any] | None = None
    ) -> None:
        """Something the session decided or perceived: a mode change, a gesture, a fault..."""
        self._check_open()
        check_kind(kind)
        if self._timeline is None:
            self._start("timeline")
            self._timeline = CsvStream(self.directory / TIMELINE_CSV, columns=TIMELINE_COLUMNS)
        self._timeline.write_row([number(t), str(tick), kind, text, encode_data(data)])
        self._clock(t)

    # --- flushing and closing -----------------------------------------------------------------

    def flush(self) -> None:
        """Hand every stream's rows to the OS: they survive the process from here on."""
        for stream in self._streams():
            stream.flush()

    def close(self, summary: Mapping[str, Any] | None = None) -> None:
        """Flush and close every stream, then write summary.json (the mark of a whole recording).

        Calling it again does nothing.
        """
        if self._closed:
            return
        self._closed = True
        for stream in self._streams():
            stream.close()
        counts = {
            "skeleton": self._skeleton[0].rows if self._skeleton else 0,
            "audio_samples": self._audio[0].samples_written if self._audio else 0,
            "depth": self._depth.rows if self._depth else 0,
            "events": self._events.rows if self._events else 0,
            "timeline": self._timeline.rows if self._timeline else 0,
        }
        body = {
            "closed": dt.datetime.now(dt.UTC).isoformat(timespec="seconds"),
            "counts": counts,
            "session": dict(summary or {}),
        }
        text = json.dumps(body, indent=2, default=json_default)
        write_atomic(self.directory / SUMMARY_JSON, (text + "\n").encode())

    def __enter__(self) -> RecordingWriter:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        traceback: TracebackType | None,
    ) -> None:
        # every stream is whole even when the session failed; the summary says how it ended
        self.close(None if exc_type is None else {"error": f"{exc_type.__name__}: {exc}"})

    # --- internals ----------------------------------------------------------------------------

    def _streams(self) -> list[_Stream]:
        out: list[_Stream] = []
        for pair in (self._skeleton, self._audio):
            if pair is not None:
                out += list(pair)
        out += [s for s in (self._depth, self._events, self._timeline) if s is not None]
        return out

    def _check_open(self) -> None:
        if self._closed:
            raise ValueError(f"{self.directory}: the recording is closed")

    def _clock(self, t: float) -> None:
        if self._next_flush_t is None:
            self._next_flush_t = t + self.flush_period_s
        elif t >= self._next_flush_t:
            self.flush()
            self._next_flush_t = t + self.flush_period_s

    def _start(self, stream: str) -> None:
        # session.toml lists a stream before its files exist, so a listed stream may be empty
        # after a crash but a file is never there unlisted
        self._info["streams"] = [s for s in STREAM_FILES if s in {*self._info["streams"], stream}]
        self._write_session_toml()

    def _write_session_toml(self) -> None:
        text = self._config_toml.rstrip("\n") + "\n\n" + dumps_toml({"recording": self._info})
        write_atomic(self.directory / SESSION_TOML, text.lstrip("\n").encode())


def check_recording_folder(directory: Path, *, overwrite: bool) -> tuple[list[Path], list[Path]]:
    """Raise unless `directory` can take a recording: absent, empty, or (`overwrite`) holding
    a recording's files and nothing else; returns its entries and depth frames."""
    if directory.exists() and not directory.is_dir():
        raise CollabError(f"{directory} is a file; a recording is a folder")
    entries = sorted(directory.iterdir()) if directory.exists() else []
    if entries and not overwrite:
        names = ", ".join(p.name for p in entries[:5])
        raise CollabError(
            f"{directory} is not empty ({names}{', ...' if len(entries) > 5 else ''}); "
            "record into a new or empty folder, or overwrite (--overwrite) the recording there"
        )
    known = {name for files in STREAM_FILES.values() for name in files} | {
        SESSION_TOML,
        SUMMARY_JSON,
        *COPIED_FILES,
    }
    depth = directory / DEPTH_DIR
    depth_files = sorted(depth.iterdir()) if depth.is_dir() else []
    foreign = [p for p in entries if p.name not in known and not _is_tmp(p.name)]
    foreign += [p for p in depth_files if not (p.suffix == ".png" or _is_tmp(p.name))]
    if foreign:
        raise CollabError(
            f"{directory}: will not overwrite, it holds files that are not a recording's: "
            + ", ".join(str(p.relative_to(directory)) for p in foreign[:5])
        )
    return entries, depth_files


def _prepare(directory: Path, *, overwrite: bool) -> None:
    """Make `directory` an empty folder, removing a recording's files there if `overwrite`."""
    entries, depth_files = check_recording_folder(directory, overwrite=overwrite)
    for path in depth_files:
        path.unlink()
    for path in entries:
        if path.is_dir():
            path.rmdir()
        else:
            path.unlink()
    directory.mkdir(parents=True, exist_ok=True)


def _is_tmp(name: str) -> bool:
    return name.startswith(".") and name.endswith(".tmp")
