"""The contact calibration: residual gain, per-joint thresholds and identified friction (TOML).

The file `collab calibrate contact` writes, and the session reads (format 1):

    format = 1
    robot = "lwr4"                      # the robot model it was made for
    gain_1_s = 100.0                    # [1/s] residual gain K_I the thresholds hold for
    thresholds_nm = [0.6, 2.0, ...]     # [Nm] one per joint: contact when |r_i| exceeds it
    free_motion_max_nm = [0.4, 1.3, ...]  # [Nm] the largest |r_i| seen in free motion
    source = "..."                      # how it was made, in words

    [friction]                          # identified joint friction the residual subtracts
    viscous_nm_s_rad = [...]            # [Nm s/rad] F_v per joint
    coulomb_nm = [...]                  # [Nm] F_c per joint
    smoothing_rad_s = 0.02              # [rad/s] tanh width of Coulomb's sign change

Parsing and formatting live here; reading and writing the file is the application's job.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from perception.errors import CollabError
from perception.files import parse_toml
from perception.friction import FrictionModel

FloatArray = np.ndarray

FORMAT = 1
_KEYS = {"format", "robot", "gain_1_s", "thresholds_nm", "free_motion_max_nm", "source", "friction"}
_FRICTION_KEYS = {"viscous_nm_s_rad", "coulomb_nm", "smoothing_rad_s"}


@dataclass(frozen=True, kw_only=True)
class ContactCalibration:
    """What the contact estimator needs to know about its robot beyond the nominal model."""

    robot: str  # the robot model's name
    gain_1_s: float  # [1/s] K_I
    thresholds_nm: tuple[float, ...]  # [Nm] per joint
    friction: FrictionModel
    free_motion_max_nm: tuple[float, ...]  # [Nm] per joint, informative
    source: str = ""

    def __post_init__(self) -> None:
        n = len(self.thresholds_nm)
        if not (self.robot and self.robot.isprintable()):
            raise CollabError(f"robot: expected a robot model's name, got {self.robot!r}")
        if not (math.isfinite(self.gain_1_s) and self.gain_1_s > 0):
            raise CollabError(f"gain_1_s: expected a number > 0 [1/s], got {self.gain_1_s}")
        if n == 0 or not all(math.isfinite(v) and v > 0 for v in self.thresholds_nm):
            raise CollabError(
                f"thresholds_nm: expected one number > 0 [Nm] per joint, got {self.thresholds_nm}"
            )
        if not all(math.isfinite(v) and v >= 0 for v in self.free_motion_max_nm):
            raise CollabError(
                f"free_motion_max_nm: expected numbers >= 0 [Nm], got {self.free_motion_max_nm}"
            )
        if len(self.friction.coulomb_nm) != n or len(self.free_motion_max_nm) != n:
            raise CollabError(
                f"thresholds_nm has {n} joints but friction has "
                f"{len(self.friction.coulomb_nm)} and free_motion_max_nm "
                f"{len(self.free_motion_max_nm)}: give one value per joint everywhere"
            )

    @property
    def thresholds(self) -> FloatArray:
        """thresholds_nm as an array [Nm]."""
        return np.array(self.thresholds_nm)

    def to_toml(self) -> str:
        """The file's text (format 1), with its comments."""
        friction = self.friction
        return "\n".join(
            [
                f"# Contact residual calibration for {self.robot} (collab, format {FORMAT}).",
                "# Written by `collab calibrate contact`; docs/contact.md explains every key.",
                f"format = {FORMAT}",
                f"robot = {_string(self.robot)}",
                f"gain_1_s = {self.gain_1_s!r}  # [1/s] residual gain K_I",
                f"thresholds_nm = {_floats(self.thresholds_nm)}  # [Nm] detection, per joint",
                f"free_motion_max_nm = {_floats(self.free_motion_max_nm)}  # [Nm] largest |r|",
                f"source = {_string(self.source)}",
                "",
                "[friction]  # identified joint friction, subtracted by the residual",
                f"viscous_nm_s_rad = {_floats(friction.viscous_nm_s_rad)}  # [Nm s/rad]",
                f"coulomb_nm = {_floats(friction.coulomb_nm)}  # [Nm]",
                f"smoothing_rad_s = {friction.smoothing_rad_s!r}  # [rad/s]",
                "",
            ]
        )

    @classmethod
    def from_toml(cls, text: str, *, where: str) -> ContactCalibration:
        """Parse the file's text; `where` names it in error messages."""
        data = parse_toml(text, where)
        unknown = sorted(set(data) - _KEYS)
        if unknown:
            raise CollabError(f"{where}: unknown key(s) {unknown}; valid keys: {sorted(_KEYS)}")
        if type(data.get("format")) is not int or data["format"] != FORMAT:
            raise CollabError(
                f"{where}: format = {data.get('format')!r} is not supported; this collab reads "
                f"format = {FORMAT} (run `collab calibrate contact` to write a new file)"
            )
        friction = data.get("friction")
        if not isinstance(friction, dict):
            raise CollabError(f"{where}: needs a [friction] table with {sorted(_FRICTION_KEYS)}")
        unknown = sorted(set(friction) - _FRICTION_KEYS)
        if unknown:
            raise CollabError(
                f"{where}: [friction] unknown key(s) {unknown}; valid: {sorted(_FRICTION_KEYS)}"
            )
        try:
            return cls(
                robot=_get(data, "robot", str, where),
                gain_1_s=_number(_get(data, "gain_1_s", (int, float), where), "gain_1_s", where),
                thresholds_nm=_numbers(data, "thresholds_nm", where),
                free_motion_max_nm=_numbers(data, "free_motion_max_nm", where),
                source=_get(data, "source", str, where) if "source" in data else "",
                friction=FrictionModel(
                    viscous_nm_s_rad=_numbers(friction, "viscous_nm_s_rad", f"{where} [friction]"),
                    coulomb_nm=_numbers(friction, "coulomb_nm", f"{where} [friction]"),
                    smoothing_rad_s=_number(
                        _get(friction, "smoothing_rad_s", (int, float), f"{where} [friction]"),
                        "smoothing_rad_s",
                        where,
                    ),
                ),
            )
        except CollabError as exc:
            message = str(exc)
            raise CollabError(
                message if message.startswith(where) else f"{where}: {message}"
            ) from exc


def _get(data: dict[str, Any], key: str, kind: type | tuple[type, ...], where: str) -> Any:
    if key not in data:
        raise CollabError(f"{where}: missing key {key!r}")
    value = data[key]
    if isinstance(value, bool) or not isinstance(value, kind):
        raise CollabError(f"{where}: {key} has the wrong type ({value!r})")
    return value


def _number(value: Any, key: str, where: str) -> float:
    try:
        number = float(value)
    except OverflowError:  # an integer beyond the range of a float
        number = math.inf
    if not math.isfinite(number):
        raise CollabError(f"{where}: {key} must be finite, got {value!r}")
    return number


def _numbers(data: dict[str, Any], key: str, where: str) -> tuple[float, ...]:
    values = _get(data, key, list, where)
    if not all(isinstance(v, int | float) and not isinstance(v, bool) for v in values):
        raise CollabError(f"{where}: {key} must be a list of numbers, got {values!r}")
    return tuple(_number(v, key, where) for v in values)


def _floats(values: tuple[float, ...]) -> str:
    return "[" + ", ".join(repr(float(f"{v:.6g}")) for v in values) + "]"


def _string(text: str) -> str:
    """A TOML basic string: quotes, backslashes and control characters escaped."""
    escaped = (
        f"\\u{ord(c):04x}" if ord(c) < 0x20 or ord(c) == 0x7F else "\\" + c if c in '"\\' else c
        for c in text
    )
    return '"' + "".join(escaped) + '"'
