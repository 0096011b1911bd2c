"""Config sections of the simulated cell: the scene, the depth camera, the person, the tracker."""

from __future__ import annotations

import math
from dataclasses import dataclass

from collab.checks import require

#: [px] the largest simulated depth image (under the 4 M samples of its noise table)
MAX_CAMERA_PIXELS = 1 << 21


@dataclass(frozen=True, kw_only=True)
class SceneConfig:
    """The static cell: a table (the robot mounted on its top, at the world origin), the floor
    under it and a wall behind the robot."""

    table_min_m: tuple[float, ...] = (-0.3, -0.7)  # [m] x, y of the table top's near corner
    table_max_m: tuple[float, ...] = (0.9, 0.7)  # [m] x, y of the far corner
    table_height_m: float = 0.75  # [m] the floor is this far below the table top (z = 0)
    wall_x_m: float = -1.2  # [m] the back wall is the plane x = wall_x_m

    def __post_init__(self) -> None:
        require(
            len(self.table_min_m) == 2 and len(self.table_max_m) == 2, "table corners need x, y [m]"
        )
        require(
            all(a < b for a, b in zip(self.table_min_m, self.table_max_m, strict=True)),
            "table_min_m must be below table_max_m in x and y",
        )
        require(self.table_height_m > 0, "table_height_m must be > 0 [m]")


@dataclass(frozen=True, kw_only=True)
class CameraConfig:
    """A Kinect v1-like depth camera looking at the cell."""

    enabled: bool = True
    position_m: tuple[float, ...] = (1.5, -2.4, 1.8)  # [m] in W: beside and above, about 3 m away
    target_m: tuple[float, ...] = (0.55, 0.05, 0.1)  # [m] the point at the image centre
    rate_hz: float = 30.0  # [Hz]
    width: int = 640  # [px]
    height: int = 480  # [px]
    focal_px: float = 525.0  # [px] fx = fy
    min_range_m: float = 0.5  # [m]
    max_range_m: float = 4.5  # [m]
    noise: bool = True  # axial noise, 1 mm quantisation, shadows (Nguyen et al. 2012)
    baseline_m: float = 0.075  # [m] projector-camera baseline (shadow width)

    def __post_init__(self) -> None:
        require(
            len(self.position_m) == 3 and len(self.target_m) == 3, "camera points need x, y, z [m]"
        )
        require(0 < self.rate_hz <= 120, "camera rate_hz must be in (0, 120] [Hz]")
        require(self.width >= 8 and self.height >= 8, "camera image must be at least 8 x 8 px")
        require(
            self.width * self.height <= MAX_CAMERA_PIXELS,
            f"camera image must be at most {MAX_CAMERA_PIXELS} px (e.g. 1920 x 1080)",
        )
        view = [t - p for t, p in zip(self.target_m, self.position_m, strict=True)]
        require(math.hypot(*view) > 0, "camera target_m must differ from position_m")
        require(
            math.hypot(view[0], view[1]) > 1e-6 * max(1.0, math.hypot(*view)),
            "camera target_m must not be straight above or below position_m (the image's up is z)",
        )
        require(self.focal_px > 0, "camera focal_px must be > 0 [px]")
        require(0 < self.min_range_m < self.max_range_m, "camera range needs 0 < min < max [m]")


@dataclass(frozen=True, kw_only=True)
class MotionConfig:
    """One step of a procedural motion (see collab/sim/motions.py for the kinds)."""

    kind: str  # stand | walk | turn | reach | retract | sway | gesture
    duration_s: float = 0.0  # [s] stand, sway; reach/retract/gesture: hold for this long
    to_m: tuple[float, ...] = ()  # [m] walk: (x, y) on the floor; reach, point: (x, y, z) in W
    yaw_deg: float = 0.0  # [deg] turn: the heading to turn to (0: facing +x of W)
    speed_m_s: float = 0.0  # [m/s] walk, reach, retract; 0 means the kind's default
    hand: str = "right"  # reach, retract: "left" or "right"
    amplitude_m: float = 0.02  # [m] sway
    gesture: str = (
        ""  # gesture: start | stop | point | handover | wave (collab/sim/gesture_motions.py)
    )

    def __post_init__(self) -> None:
        kinds = ("stand", "walk", "turn", "reach", "retract", "sway", "gesture")
        require(self.kind in kinds, f"motion kind {self.kind!r}: valid: {', '.join(kinds)}")
        require(self.duration_s >= 0 and self.speed_m_s >= 0, f"{self.kind}: times and speeds >= 0")
        require(self.hand in ("left", "right"), f"{self.kind}: hand must be 'left' or 'right'")
        if self.kind == "walk":
            require(len(self.to_m) == 2, "walk needs to_m = [x, y] [m] on the floor")
        if self.kind == "reach":
            require(len(self.to_m) == 3, "reach needs to_m = [x, y, z] [m] in W")
        if self.kind == "gesture":
            gestures = ("start", "stop", "point", "handover", "wave")
            require(
                self.gesture in gestures, f"gesture {self.gesture!r}: valid: {', '.join(gestures)}"
            )
            if self.gesture == "point":
                require(len(self.to_m) == 3, "a point gesture needs to_m = [x, y, z] [m] in W")


@dataclass(frozen=True, kw_only=True)
class HumanConfig:
    """The person: a body hung on a Kinect skeleton, moved by a track or by procedural motions."""

    enabled: bool = False
    height_m: float = 1.75  # [m] body height (procedural motions; a track brings its own)
    start_m: tuple[float, ...] = (2.5, 1.2)  # [m] x, y on the floor where the person starts
    start_yaw_deg: float = 180.0  # [deg] heading at the start (180: facing -x, the robot)
    motions: tuple[MotionConfig, ...] = ()
    track: str = ""  # a skeleton CSV (Kinect or the recording format); replaces motions
    track_position_m: tuple[float, ...] = (0.0, 0.0, 0.0)  # [m] where the track's origin goes in W
    track_yaw_deg: float = 0.0  # [deg] turn of the track about z of W
    track_time_offset_s: float = 0.0  # [s] track time shown at session time 0
    track_loop: bool = True

    def __post_init__(self) -> None:
        require(1.0 <= self.height_m <= 2.2, "human height_m must be in [1.0, 2.2] [m]")
        require(len(self.start_m) == 2, "human start_m needs x, y [m]")
        require(len(self.track_position_m) == 3, "human track_position_m needs x, y, z [m]")
        require(math.isfinite(self.start_yaw_deg), "human start_yaw_deg must be finite")


@dataclass(frozen=True, kw_only=True)
class TrackerConfig:
    """The simulated skeleton tracker (Kinect-like)."""

    rate_hz: float = 30.0  # [Hz]
    noise_m: float = 0.015  # [m] joint position noise, standard deviation
    dropout_rate_hz: float = 0.05  # [1/s] how often tracking is lost for a moment
    dropout_s: float = 0.3  # [s] how long it stays lost

    def __post_init__(self) -> None:
        require(0 < self.rate_hz <= 120, "tracker rate_hz must be in (0, 120] [Hz]")
        require(
            self.noise_m >= 0 and self.dropout_rate_hz >= 0 and self.dropout_s >= 0,
            "tracker values >= 0",
        )


@dataclass(frozen=True, kw_only=True)
class ContactConfig:
    """Penalty contact between the person's body and the robot's capsules."""

    stiffness_n_m: float = 3000.0  # [N/m] a soft hand (2-5 kN/m)
    damping_n_s_m: float = 30.0  # [N s/m]
    body_rate_hz: float = (
        100.0  # [Hz] the person's pose is sampled at this rate, interpolated between
    )

    def __post_init__(self) -> None:
        require(
            self.stiffness_n_m > 0 and self.damping_n_s_m >= 0,
            "contact stiffness > 0, damping >= 0",
        )
        require(10 <= self.body_rate_hz <= 1000, "contact body_rate_hz must be in [10, 1000] [Hz]")


@dataclass(frozen=True, kw_only=True)
class UtteranceConfig:
    """Something the person says: a WAV file played into the cell's microphone at a time."""

    at_s: float  # [s] when the recording starts
    wav: str  # a WAV file (any rate or channels; converted); relative: beside the scenario file
    gain_db: float = 0.0  # [dB]

    def __post_init__(self) -> None:
        require(self.at_s >= 0, f"utterance {self.wav}: at_s must be >= 0 [s]")
        require(bool(self.wav), "an utterance needs a wav file")
        require(math.isfinite(self.gain_db), "utterance gain_db must be finite [dB]")


@dataclass(frozen=True, kw_only=True)
class MicrophoneConfig:
    """The cell's simulated microphone: what the person says, over a steady background noise."""

    noise_dbfs: float = -55.0  # [dBFS] RMS of the background noise (fans, the robot's drives)

    def __post_init__(self) -> None:
        require(-120.0 <= self.noise_dbfs <= -10.0, "microphone noise_dbfs must be in [-120, -10]")
