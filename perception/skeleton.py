"""Skeletons: the Kinect v1 20-joint set, single frames and tracks, and their file formats.

Files read here:
- the Kinect skeleton CSV as public gesture datasets publish it (MSRC-12): space-separated, no
  header, 81 columns: timestamp [us], then 20 joints x (x, y, z, w) [m] in the Kinect's skeleton
  space; rows of zeros mean "nobody tracked"; LF or CRLF; plain or gzip (.gz);
- the project's own `skeleton.csv` (recording format): the same 81 columns, then `tracked`
  (0 or 1) and 20 per-joint confidences in [0, 1] (102 columns);
- `.tagstream` labels: header `XQPCTick;Tag`, lines `<tick>;G<n> <name>`, one per gesture
  instance at its action point, microseconds = tick / 49.875.

Frames: the Kinect skeleton space has y up and z pointing away from the sensor, so x points to
the sensor's left. `T_camera_kinect` maps it to the camera's optical frame (x right, y down);
`T_zup_kinect` to a z-up frame at the sensor (x away from it, y to its left, z up), the frame in
which the gesture recognizer reads a Kinect recording when no calibration to the world is known.
"""

from __future__ import annotations

import enum
import io
import re
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from perception.errors import CollabError
from perception.files import decode_utf8, gunzip, read_bytes

FloatArray = np.ndarray


class Joint(enum.IntEnum):
    """The Kinect SDK v1 joint order (NUI_SKELETON_POSITION_INDEX)."""

    HIP_CENTER = 0
    SPINE = 1
    SHOULDER_CENTER = 2
    HEAD = 3
    SHOULDER_LEFT = 4
    ELBOW_LEFT = 5
    WRIST_LEFT = 6
    HAND_LEFT = 7
    SHOULDER_RIGHT = 8
    ELBOW_RIGHT = 9
    WRIST_RIGHT = 10
    HAND_RIGHT = 11
    HIP_LEFT = 12
    KNEE_LEFT = 13
    ANKLE_LEFT = 14
    FOOT_LEFT = 15
    HIP_RIGHT = 16
    KNEE_RIGHT = 17
    ANKLE_RIGHT = 18
    FOOT_RIGHT = 19


N_JOINTS = len(Joint)
JOINT_NAMES: tuple[str, ...] = tuple(j.name.lower() for j in Joint)

#: Parent-child pairs of the Kinect skeleton, for drawing and for the body model.
BONES: tuple[tuple[Joint, Joint], ...] = (
    (Joint.HIP_CENTER, Joint.SPINE),
    (Joint.SPINE, Joint.SHOULDER_CENTER),
    (Joint.SHOULDER_CENTER, Joint.HEAD),
    (Joint.SHOULDER_CENTER, Joint.SHOULDER_LEFT),
    (Joint.SHOULDER_LEFT, Joint.ELBOW_LEFT),
    (Joint.ELBOW_LEFT, Joint.WRIST_LEFT),
    (Joint.WRIST_LEFT, Joint.HAND_LEFT),
    (Joint.SHOULDER_CENTER, Joint.SHOULDER_RIGHT),
    (Joint.SHOULDER_RIGHT, Joint.ELBOW_RIGHT),
    (Joint.ELBOW_RIGHT, Joint.WRIST_RIGHT),
    (Joint.WRIST_RIGHT, Joint.HAND_RIGHT),
    (Joint.HIP_CENTER, Joint.HIP_LEFT),
    (Joint.HIP_LEFT, Joint.KNEE_LEFT),
    (Joint.KNEE_LEFT, Joint.ANKLE_LEFT),
    (Joint.ANKLE_LEFT, Joint.FOOT_LEFT),
    (Joint.HIP_CENTER, Joint.HIP_RIGHT),
    (Joint.HIP_RIGHT, Joint.KNEE_RIGHT),
    (Joint.KNEE_RIGHT, Joint.ANKLE_RIGHT),
    (Joint.ANKLE_RIGHT, Joint.FOOT_RIGHT),
)

#: Kinect skeleton space (x sensor's left, y up, z away) -> camera optical frame (x right, y down).
T_camera_kinect = np.diag([-1.0, -1.0, 1.0, 1.0])
T_camera_kinect.setflags(write=False)

#: Kinect skeleton space -> a z-up frame at the sensor: x_zup = z_K, y_zup = x_K, z_zup = y_K.
T_zup_kinect = np.array(
    [[0.0, 0.0, 1.0, 0.0], [1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0]]
)
T_zup_kinect.setflags(write=False)

TAG_TICKS_PER_US = 49.875  # tagstream ticks per microsecond (MSRC-12)
KINECT_COLUMNS = 1 + 4 * N_JOINTS  # 81
RECORDING_COLUMNS = KINECT_COLUMNS + 1 + N_JOINTS  # 102
MAX_COORDINATE_M = 1000.0  # [m] a joint coordinate beyond this is garbage, not a person


@dataclass(frozen=True, kw_only=True)
class Skeleton:
    """One tracker frame: 20 joints in metres, in the named frame."""

    t: float  # [s]
    positions: FloatArray  # [m] (20, 3)
    confidence: FloatArray  # [-] (20,) in [0, 1]; 0 where the joint is not seen
    tracked: bool  # False: nobody tracked, positions meaningless
    frame: str = "kinect"  # "kinect", "camera" (optical) or "world"

    def joint(self, joint: Joint) -> FloatArray:
        return np.asarray(self.positions[joint])

    def transformed(self, T_target_frame: FloatArray, frame: str) -> Skeleton:
        """The same skeleton with positions mapped by a 4x4 transform into `frame`."""
        positions = self.positions @ T_target_frame[:3, :3].T + T_target_frame[:3, 3]
        return Skeleton(
            t=self.t,
            positions=positions,
            confidence=self.confidence,
            tracked=self.tracked,
            frame=frame,
        )


@dataclass(frozen=True, kw_only=True)
class SkeletonTrack:
    """A sequence of skeleton frames with their times."""

    t: FloatArray  # [s] (n,) increasing
    positions: FloatArray  # [m] (n, 20, 3)
    confidence: FloatArray  # [-] (n, 20)
    tracked: FloatArray  # (n,) bool
    frame: str = "kinect"

    def __post_init__(self) -> None:
        n = len(self.t)
        if self.positions.shape != (n, N_JOINTS, 3) or self.confidence.shape != (n, N_JOINTS):
            raise ValueError("a skeleton track needs positions (n, 20, 3) and confidence (n, 20)")
        if self.tracked.shape != (n,):
            raise ValueError("a skeleton track needs one tracked flag per frame")

    def __len__(self) -> int:
        return len(self.t)

    def __getitem__(self, i: int) -> Skeleton:
        return Skeleton(
            t=float(self.t[i]),
            positions=self.positions[i],
            confidence=self.confidence[i],
            tracked=bool(self.tracked[i]),
            frame=self.frame,
        )

    @property
    def duration_s(self) -> float:
        return float(self.t[-1] - self.t[0]) if len(self.t) else 0.0

    def transformed(self, T_target_frame: FloatArray, frame: str) -> SkeletonTrack:
        positions = self.positions @ T_target_frame[:3, :3].T + T_target_frame[:3, 3]
        return SkeletonTrack(
            t=self.t,
            positions=positions,
            confidence=self.confidence,
            tracked=self.tracked,
            frame=frame,
        )


@dataclass(frozen=True, kw_only=True)
class Tag:
    """A labelled gesture instance at its action point."""

    t: float  # [s] on the skeleton CSV's clock
    gesture: str  # "G1" .. "G12"
    name: str  # the label's text, e.g. "lift outstretched arms"


# --- reading --------------------------------------------------------------------------------------


def _read_text(path: Path) -> str:
    raw = read_bytes(path)
    if raw[:2] == b"\x1f\x8b":
        raw = gunzip(raw, path)
    return decode_utf8(raw, path)


def _lines(text: str) -> list[tuple[int, str]]:
    """(line number from 1, text) of the lines that are not blank; LF or CRLF ends a line."""
    return [(n, line) for n, line in enumerate(text.split("\n"), start=1) if line.strip()]


def read_skeleton_csv(path: Path | str) -> SkeletonTrack:
    """A Kinect skeleton CSV (81 columns) or the project's skeleton.csv (102 columns).

    Times are the file's timestamps in seconds. In a Kinect CSV a frame whose joints are all zero
    is untracked and a tracked frame's joints have confidence 1. Every value must be a finite
    decimal number; a joint coordinate beyond MAX_COORDINATE_M is refused as garbage (a Kinect
    sees 0.5-4.5 m). Lines end in LF or CRLF; blank lines are skipped (error messages count them).
    """
    path = Path(path)
    lines = _lines(_read_text(path))
    if not lines:
        raise CollabError(f"{path}: no skeleton frames (an empty file)")
    rows = [line.split() for _, line in lines]
    width = len(rows[0]) if len(rows[0]) in (KINECT_COLUMNS, RECORDING_COLUMNS) else KINECT_COLUMNS
    bad = next((i for i, r in enumerate(rows) if len(r) != width), None)
    if bad is not None:
        raise CollabError(
            f"{path}: line {lines[bad][0]} has {len(rows[bad])} columns; a skeleton CSV has "
            f"{KINECT_COLUMNS} (timestamp [us], 20 x (x, y, z, w)) or {RECORDING_COLUMNS} "
            "(that, then tracked and 20 confidences), the same on every line"
        )
    try:
        data = np.array(rows, dtype=float)
    except ValueError:
        data = _numbers(rows, lines, path)  # raises, naming the line and the value
    finite = np.isfinite(data)
    if not np.all(finite):
        i = int(np.argmax(~np.all(finite, axis=1)))
        raise CollabError(f"{path}: line {lines[i][0]} holds a value that is not finite")
    joints = data[:, 1:KINECT_COLUMNS].reshape(len(data), N_JOINTS, 4)
    positions = joints[:, :, :3].copy()
    far = np.abs(positions).max(axis=(1, 2)) > MAX_COORDINATE_M
    if np.any(far):
        i = int(np.argmax(far))
        raise CollabError(
            f"{path}: line {lines[i][0]} has a joint coordinate beyond {MAX_COORDINATE_M:g} m "
            "(skeleton coordinates are metres)"
        )
    t = data[:, 0] * 1e-6
    if np.any(np.diff(t) < 0):
        i = int(np.argmax(np.diff(t) < 0)) + 1
        raise CollabError(f"{path}: line {lines[i][0]}: timestamps go backwards")
    if data.shape[1] == RECORDING_COLUMNS:
        tracked = data[:, KINECT_COLUMNS] > 0.5
        confidence = np.clip(data[:, KINECT_COLUMNS + 1 :], 0.0, 1.0)
    else:
        tracked = np.any(joints != 0.0, axis=(1, 2))
        confidence = np.where(tracked[:, None], 1.0, 0.0) * np.ones((1, N_JOINTS))
    return SkeletonTrack(
        t=t, positions=positions, confidence=confidence, tracked=tracked, frame="kinect"
    )


def _numbers(rows: list[list[str]], lines: list[tuple[int, str]], path: Path) -> FloatArray:
    """The rows as numbers, or a CollabError naming the first value that is not one."""
    for (number, _), row in zip(lines, rows, strict=True):
        for column, value in enumerate(row, start=1):
            try:
                float(value)
            except ValueError:
                raise CollabError(
                    f"{path}: line {number}, column {column}: {value[:40]!r} is not a number"
                ) from None
    raise CollabError(f"{path}: a value is not a number")  # pragma: no cover - float() agrees


_TAG_LINE = re.compile(r"([0-9]{1,18})\s*;\s*(G[0-9]{1,9})(.*)", re.ASCII | re.DOTALL)


def read_tagstream(path: Path | str) -> list[Tag]:
    """The labelled action points of a `.tagstream` file (plain or gzip), in time order.

    A tick is a decimal integer of at most 18 digits (a 64-bit counter); blank lines are skipped.
    """
    path = Path(path)
    lines = _lines(_read_text(path))
    if not lines or lines[0][1].strip().replace(" ", "") != "XQPCTick;Tag":
        raise CollabError(f"{path}: a tagstream starts with the header 'XQPCTick;Tag'")
    tags = []
    for number, line in lines[1:]:
        match = _TAG_LINE.fullmatch(line.strip())
        if match is None:
            raise CollabError(f"{path}: line {number} is not '<tick>;G<n> <name>': {line[:80]!r}")
        tick, gesture, name = match.groups()
        tags.append(
            Tag(t=int(tick) / TAG_TICKS_PER_US * 1e-6, gesture=gesture, name=" ".join(name.split()))
        )
    return sorted(tags, key=lambda tag: tag.t)


# --- formatting ---------------------------------------------------------------------------------


def format_skeleton_rows(
    t: Sequence[float] | FloatArray,
    positions: FloatArray,
    confidence: FloatArray,
    tracked: Sequence[bool] | FloatArray,
) -> str:
    """Lines of the project's skeleton.csv (102 columns) for the given frames."""
    out = io.StringIO()
    for ti, p, c, k in zip(t, positions, confidence, tracked, strict=True):
        joints = (
            np.concatenate([p, np.ones((N_JOINTS, 1))], axis=1).ravel()
            if k
            else np.zeros(4 * N_JOINTS)
        )
        values = " ".join(f"{v:.6f}" for v in joints)
        conf = " ".join(f"{v:.3f}" for v in (c if k else np.zeros(N_JOINTS)))
        out.write(f"{round(ti * 1e6)} {values} {int(bool(k))} {conf}\n")
    return out.getvalue()
