"""The files of a recording folder: names, columns, exact numbers, skeleton rows, atomic writes."""

from __future__ import annotations

import json
import math
import os
import re
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from perception.errors import CollabError
from perception.skeleton import KINECT_COLUMNS, N_JOINTS, RECORDING_COLUMNS, T_camera_kinect

FloatArray = np.ndarray
IntArray = np.ndarray

FORMAT_VERSION = 1  # [recording] format in session.toml; a reader refuses newer ones
AUDIO_RATE_HZ = 16_000  # [Hz] mono PCM16

SESSION_TOML = "session.toml"
SKELETON_CSV = "skeleton.csv"
SKELETON_TICKS_CSV = "skeleton_ticks.csv"
AUDIO_WAV = "audio.wav"
AUDIO_CSV = "audio.csv"
DEPTH_DIR = "depth"
DEPTH_CSV = "depth.csv"
EVENTS_CSV = "events.csv"
TIMELINE_CSV = "timeline.csv"
SUMMARY_JSON = "summary.json"
# copies of the files the scenario named (collab.config.NAMED_FILES)
TRACK_CSV = "person_track.csv"
CALIBRATION_TOML = "contact_calibration.toml"
GESTURE_TEMPLATES_JSON = "gesture_templates.json"
VOCABULARY_TOML = "vocabulary.toml"
COPIED_FILES = (TRACK_CSV, CALIBRATION_TOML, GESTURE_TEMPLATES_JSON, VOCABULARY_TOML)

SKELETON_TICKS_COLUMNS = ("tick", "t")
AUDIO_COLUMNS = ("t", "sample", "count")
DEPTH_COLUMNS = ("tick", "t")
EVENTS_COLUMNS = ("t", "kind", "label", "data")
TIMELINE_COLUMNS = ("t", "tick", "kind", "text", "data")

#: Each stream and its files, in the order `[recording] streams` lists them.
STREAM_FILES: dict[str, tuple[str, ...]] = {
    "skeleton": (SKELETON_CSV, SKELETON_TICKS_CSV),
    "audio": (AUDIO_WAV, AUDIO_CSV),
    "depth": (DEPTH_CSV, DEPTH_DIR),
    "events": (EVENTS_CSV,),
    "timeline": (TIMELINE_CSV,),
}

_KIND = re.compile(r"[a-z][a-z0-9_]*")


class RecordingWarning(UserWarning):
    """Something in a recording was read around: a torn last row, a header behind its data."""


@dataclass(frozen=True, kw_only=True)
class TruthEvent:
    """A ground-truth label: what the scenario made happen, when."""

    t: float  # [s] session time
    kind: str  # e.g. "gesture", "voice", "contact", "scripted"
    label: str
    data: dict[str, Any]


def check_kind(kind: str) -> None:
    if not _KIND.fullmatch(kind):
        raise ValueError(f"event kind {kind!r}: a lower-case word like 'mode' or 'gesture'")


def number(value: float) -> str:
    """The shortest text that parses back to exactly this float64."""
    return repr(float(value))


def encode_data(data: Mapping[str, Any] | None) -> str:
    """A compact JSON object; numpy values become plain ones, floats keep every bit (repr)."""
    return json.dumps(dict(data or {}), separators=(",", ":"), default=json_default)


def json_default(value: Any) -> Any:
    """The JSON form of what `json` cannot write itself: numpy values, paths."""
    if isinstance(value, np.generic | np.ndarray):
        return value.tolist()
    if isinstance(value, os.PathLike):
        return os.fspath(value)
    raise TypeError(f"a {type(value).__name__} has no JSON form")


def decode_data(text: str, where: str) -> dict[str, Any]:
    try:
        data = json.loads(text) if text else {}
    except json.JSONDecodeError as exc:
        raise CollabError(f"{where}: data is not JSON ({exc.msg}): {text[:80]!r}") from exc
    if not isinstance(data, dict):
        raise CollabError(f"{where}: data must be a JSON object {{...}}, not {text[:80]!r}")
    return data


def parse_int(text: str, where: str, column: str) -> int:
    try:
        return int(text)
    except ValueError:
        raise CollabError(f"{where}: {column} {text[:40]!r} is not an integer") from None


def parse_float(text: str, where: str, column: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise CollabError(f"{where}: {column} {text[:40]!r} is not a number") from None
    if not math.isfinite(value):
        raise CollabError(f"{where}: {column} {text[:40]!r} is not finite")
    return value


def write_atomic(path: Path, data: bytes, *, durable: bool = True) -> None:
    """Replace `path` by `data` in one step: a reader sees the old file or the new, never a part.

    `durable` also waits for the disk (fsync), which only a power cut, not a killed process,
    needs; depth frames skip it, at 30 Hz it would slow the session down.
    """
    tmp = path.with_name(f".{path.name}.tmp")
    with open(tmp, "wb") as f:
        f.write(data)
        if durable:
            f.flush()
            os.fsync(f.fileno())
    os.replace(tmp, path)


# --- depth images -------------------------------------------------------------------------------

MAX_DEPTH_MM = 65535  # [mm] the largest uint16


def depth_to_mm(depth_m: FloatArray) -> IntArray:
    """uint16 millimetres (0: no reading) of a float metre depth image (NaN: no reading).

    Exact for depths on a 1 mm grid (np.float32(k / 1000.0), as the simulated camera gives):
    rounding k / 1000 * 1000 in float64 gives k back. Other depths round to the nearest mm.
    """
    depth = np.asarray(depth_m, dtype=np.float64)
    finite = np.isfinite(depth)
    if np.any(np.isinf(depth)):
        raise ValueError("a depth image holds inf; no reading is NaN")
    mm = np.round(np.where(finite, depth, 0.0) * 1000.0)
    bad = finite & ((mm < 1) | (mm > MAX_DEPTH_MM))
    if np.any(bad):
        raise ValueError(
            f"a depth of {depth[bad][0]} m has no uint16 millimetre form "
            f"(valid: 0.0005 to {MAX_DEPTH_MM / 1000} m, NaN for no reading)"
        )
    return mm.astype(np.uint16)


def mm_to_depth(mm: IntArray) -> FloatArray:
    """float32 metres (NaN: no reading) of a uint16 millimetre image (0: no reading)."""
    metres = (mm / 1000.0).astype(np.float32)
    metres[mm == 0] = np.nan
    return metres


# --- skeleton rows ------------------------------------------------------------------------------


def _kinect_axes() -> tuple[IntArray, FloatArray]:
    """T_camera_kinect as a signed permutation: camera[i] = sign[i] * kinect[axis[i]].

    Applied by index and sign, not by a matrix product, so that every value maps exactly
    (including the sign of a zero) and a recorded skeleton reads back bit for bit.
    """
    R = np.asarray(T_camera_kinect)[:3, :3]
    axis = np.argmax(np.abs(R), axis=1)
    sign = R[np.arange(3), axis]
    exact = np.array_equal(np.abs(R), np.eye(3)[axis]) and not np.any(T_camera_kinect[:3, 3])
    if not exact or sorted(axis.tolist()) != [0, 1, 2]:
        raise AssertionError("T_camera_kinect must be a signed permutation without translation")
    return axis, sign


_AXIS, _SIGN = _kinect_axes()


def camera_to_kinect(positions: FloatArray) -> FloatArray:
    kinect = np.empty_like(positions, dtype=np.float64)
    kinect[:, _AXIS] = positions * _SIGN
    return kinect


def kinect_to_camera(positions: FloatArray) -> FloatArray:
    return np.asarray(positions[:, _AXIS] * _SIGN)


def skeleton_line(t: float, positions: FloatArray, confidence: FloatArray, tracked: bool) -> str:
    """One skeleton.csv row (102 columns): every number written to round-trip exactly.

    `format_skeleton_rows` writes the same layout to 1 um and 0.001 of confidence, which is
    enough for a track but not for a replay that must see the very floats the session saw.
    """
    joints = np.concatenate(
        [camera_to_kinect(positions), np.full((N_JOINTS, 1), 1.0 if tracked else 0.0)], axis=1
    )
    values = " ".join(map(repr, joints.ravel().tolist()))
    conf = " ".join(map(repr, np.asarray(confidence, dtype=np.float64).tolist()))
    return f"{round(t * 1e6)} {values} {int(tracked)} {conf}\n"


@dataclass(frozen=True)
class SkeletonRows:
    """Parsed skeleton.csv rows: Kinect-CSV timestamps, positions in the camera frame."""

    timestamp_us: IntArray  # [us] (n,)
    positions: FloatArray  # [m] (n, 20, 3) camera optical frame
    confidence: FloatArray  # [-] (n, 20)
    tracked: FloatArray  # (n,) bool


def parse_skeleton_lines(lines: list[tuple[int, str]], path: Path) -> SkeletonRows:
    """skeleton.csv rows (102 columns, or the Kinect CSV's 81), checked line by line."""
    rows = [(number, line.split()) for number, line in lines]
    width = len(rows[0][1]) if rows else RECORDING_COLUMNS
    if width not in (KINECT_COLUMNS, RECORDING_COLUMNS):
        width = RECORDING_COLUMNS
    values = np.zeros((len(rows), width))
    for i, (number, fields) in enumerate(rows):
        where = f"{path}: line {number}"
        if len(fields) != width:
            raise CollabError(
                f"{where} has {len(fields)} columns; skeleton.csv has {RECORDING_COLUMNS} "
                f"(timestamp [us], 20 x (x, y, z, w), tracked, 20 confidences) or the Kinect "
                f"CSV's {KINECT_COLUMNS}, the same on every line"
            )
        values[i] = [parse_float(text, where, "a value") for text in fields]
    joints = values[:, 1:KINECT_COLUMNS].reshape(len(rows), N_JOINTS, 4)
    if width == RECORDING_COLUMNS:
        flags = values[:, KINECT_COLUMNS]
        bad = np.flatnonzero((flags != 0) & (flags != 1))
        if bad.size:
            raise CollabError(f"{path}: line {rows[bad[0]][0]}: tracked must be 0 or 1")
        tracked = flags == 1
        confidence = values[:, KINECT_COLUMNS + 1 :]
    else:
        tracked = np.any(joints != 0.0, axis=(1, 2))
        confidence = np.where(tracked[:, None], 1.0, 0.0) * np.ones((1, N_JOINTS))
    positions = np.stack([kinect_to_camera(j[:, :3]) for j in joints]) if rows else joints[..., :3]
    return SkeletonRows(
        timestamp_us=values[:, 0].astype(np.int64),
        positions=positions,
        confidence=confidence,
        tracked=tracked,
    )
