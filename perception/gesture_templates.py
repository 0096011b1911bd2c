"""Custom gestures: enrolment from a few examples, the template file, and the streaming matcher.

A template gesture is its examples as sequences of body features (each hand relative to its
shoulder in the person's frame, divided by the body size, and each arm's extension; see
`TEMPLATE_FEATURES`), at a fixed rate. A stream matches when the subsequence DTW cost of its
best match with any example (`gesture_dtw`), per template frame, falls below the threshold; the
event is at the minimum of that cost. The threshold comes from the examples themselves: how far
each one is from its nearest other example, times a margin. File format: docs/gestures.md.
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from perception.errors import CollabError
from perception.files import read_text
from perception.gesture_dtw import dtw_distance, dtw_gap_step, dtw_step, start_column
from perception.gesture_features import BodyConfig, BodyFeatures, BodyTracker
from perception.gesture_hold import Detection, margin_confidence
from perception.skeleton import SkeletonTrack

FloatArray = np.ndarray

FORMAT = "collab-gesture-templates"
VERSION = 1
TEMPLATE_FEATURES = tuple(
    f"{side}_{name}"
    for side in ("left", "right")
    for name in ("forward", "outward", "above_shoulder", "extension")
)


@dataclass(frozen=True, kw_only=True)
class GestureTemplate:
    """An enrolled gesture."""

    name: str
    examples: tuple[FloatArray, ...]  # each (frames, len(TEMPLATE_FEATURES)) at rate_hz
    threshold: float  # [-] mean feature distance per template frame that counts as a match
    rate_hz: float = 30.0  # [Hz] of the examples; the stream should come at about this rate
    refractory_s: float = 1.0  # [s]
    max_gap_s: float = 0.5  # [s] a longer dropout restarts the matching; a shorter is bridged

    def __post_init__(self) -> None:
        width = len(TEMPLATE_FEATURES)
        if not self.name or not self.examples:
            raise ValueError("a template needs a name and at least one example")
        if any(e.ndim != 2 or e.shape[1] != width or len(e) < 2 for e in self.examples):
            raise ValueError(f"template examples are (frames >= 2, {width}) arrays")
        if not all(np.all(np.isfinite(e)) for e in self.examples):
            raise ValueError("template examples must hold finite numbers")
        if not (0 < self.threshold < math.inf and 0 < self.rate_hz < math.inf):
            raise ValueError("threshold and rate_hz must be finite and > 0")
        if not (0 <= self.refractory_s < math.inf and 0 <= self.max_gap_s < math.inf):
            raise ValueError("refractory_s and max_gap_s must be finite and >= 0 [s]")


def template_features(body: BodyFeatures) -> FloatArray | None:
    """The template feature vector of one frame, or None where the body or an arm is not seen."""
    left, right = body.left, body.right
    if not (body.valid and left.valid and right.valid):
        return None
    return np.array(
        [
            left.forward,
            left.outward,
            left.above_shoulder,
            left.extension,
            right.forward,
            right.outward,
            right.above_shoulder,
            right.extension,
        ]
    )


def track_features(track: SkeletonTrack, body: BodyConfig | None = None) -> FloatArray:
    """(n, features) for a z-up track; NaN rows where the body is not seen."""
    tracker = BodyTracker(body)
    rows = np.full((len(track), len(TEMPLATE_FEATURES)), np.nan)
    for i in range(len(track)):
        x = template_features(tracker.update(track[i]))
        if x is not None:
            rows[i] = x
    return rows


#: [s] an example shorter than this, once its still ends are trimmed, is no performance
MIN_EXAMPLE_S = 0.3
#: [-] an example this many times farther from its nearest other than the rest are is refused
OUTLIER = 3.0


def example_from_track(
    track: SkeletonTrack,
    *,
    rate_hz: float = 30.0,  # [Hz]
    still: float = 0.15,  # [-] feature distance from the first/last pose that counts as moving
) -> FloatArray:
    """One example: the track's features, still lead-in and tail trimmed, resampled at rate_hz."""
    rows = track_features(track)
    seen = ~np.isnan(rows).any(axis=1)
    t, rows = track.t[seen], rows[seen]
    if len(rows) < 2:
        raise ValueError("fewer than two frames with the body and both arms seen")
    moving_from_start = np.linalg.norm(rows - rows[0], axis=1) > still
    moving_from_end = np.linalg.norm(rows - rows[-1], axis=1) > still
    if not moving_from_start.any():
        raise ValueError(
            f"no motion: the arms never move more than {still} (body sizes) from their first "
            "pose; an example is one performance of the gesture"
        )
    first = max(int(np.argmax(moving_from_start)) - 2, 0)
    last = min(len(rows) - int(np.argmax(moving_from_end[::-1])) + 2, len(rows))
    t, rows = t[first:last], rows[first:last]
    if t[-1] - t[0] < MIN_EXAMPLE_S:
        raise ValueError(
            f"{t[-1] - t[0]:.2f} s of motion; an example is one performance of at least "
            f"{MIN_EXAMPLE_S} s"
        )
    grid = np.arange(t[0], t[-1] + 1e-9, 1.0 / rate_hz)
    return np.stack([np.interp(grid, t, column) for column in rows.T], axis=1)


def enrol(
    name: str,
    tracks: Sequence[SkeletonTrack],
    *,
    rate_hz: float = 30.0,  # [Hz]
    margin: float = 1.5,  # [-] threshold = margin x the largest nearest-example distance
    floor: float = 0.1,  # [-] the threshold is at least this
) -> GestureTemplate:
    """A template from three or more example tracks (z-up), one gesture instance each."""
    examples = [example_from_track(track, rate_hz=rate_hz) for track in tracks]
    return template_from_examples(name, examples, rate_hz=rate_hz, margin=margin, floor=floor)


def template_from_examples(
    name: str,
    examples: Sequence[FloatArray],
    *,
    rate_hz: float = 30.0,  # [Hz]
    margin: float = 1.5,  # [-]
    floor: float = 0.1,  # [-]
) -> GestureTemplate:
    """A template from three or more examples (from `example_from_track`)."""
    if len(examples) < 3:
        raise ValueError(f"enrolling {name!r} needs at least 3 examples, got {len(examples)}")
    nearest = []
    for i, a in enumerate(examples):
        distances = [
            0.5 * (dtw_distance(a, b) + dtw_distance(b, a))
            for j, b in enumerate(examples)
            if j != i
        ]
        nearest.append(min(distances))
    for i, distance in enumerate(nearest):  # one example of another gesture spoils the threshold
        others = float(np.median([d for j, d in enumerate(nearest) if j != i]))
        if distance > OUTLIER * max(others, floor):
            raise ValueError(
                f"example {i + 1} is far from the others ({distance:.3g} against {others:.3g} "
                "between them): is it a performance of another gesture?"
            )
    threshold = max(margin * max(nearest), floor)
    return GestureTemplate(
        name=name, examples=tuple(examples), threshold=threshold, rate_hz=rate_hz
    )


# --- the file -------------------------------------------------------------------------------------


def templates_to_json(templates: Sequence[GestureTemplate]) -> dict[str, Any]:
    return {
        "format": FORMAT,
        "version": VERSION,
        "features": list(TEMPLATE_FEATURES),
        "gestures": [
            {
                "name": g.name,
                "threshold": round(g.threshold, 6),
                "rate_hz": g.rate_hz,
                "refractory_s": g.refractory_s,
                "max_gap_s": g.max_gap_s,
                "examples": [np.round(e, 5).tolist() for e in g.examples],
            }
            for g in templates
        ],
    }


def write_templates(path: Path | str, templates: Sequence[GestureTemplate]) -> None:
    """Write the template file (JSON, see docs/gestures.md), replacing it atomically."""
    path = Path(path)
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(json.dumps(templates_to_json(templates), indent=1) + "\n")
    tmp.replace(path)


_FILE_KEYS = {"format", "version", "features", "gestures"}
_GESTURE_KEYS = {"name", "threshold", "rate_hz", "refractory_s", "max_gap_s", "examples"}


def _refuse_constant(name: str) -> float:
    raise ValueError(f"{name} is not a number JSON allows")


def read_templates(path: Path | str) -> tuple[GestureTemplate, ...]:
    """The templates of a file written by `write_templates`; CollabError naming what is wrong.

    Strict JSON: NaN and Infinity are refused, as is a number beyond the range of a float.
    """
    path = Path(path)
    text = read_text(path, "gesture template file")
    try:
        data = json.loads(text, parse_constant=_refuse_constant)
    except RecursionError as exc:
        raise CollabError(f"{path}: not a JSON gesture template file (nested too deep)") from exc
    except ValueError as exc:  # json.JSONDecodeError, an integer of too many digits, NaN
        raise CollabError(f"{path}: not a JSON gesture template file ({exc})") from exc
    if not isinstance(data, dict) or data.get("format") != FORMAT:
        raise CollabError(f'{path}: not a gesture template file (needs "format": "{FORMAT}")')
    version = data.get("version")
    if type(version) is not int or version != VERSION:
        raise CollabError(f"{path}: template file version {version!r}; valid: {VERSION}")
    if data.get("features") != list(TEMPLATE_FEATURES):
        raise CollabError(f'{path}: "features" must be {list(TEMPLATE_FEATURES)}')
    unknown = sorted(set(data) - _FILE_KEYS)
    if unknown:
        raise CollabError(f"{path}: unknown key(s) {unknown}; valid: {sorted(_FILE_KEYS)}")
    gestures = data.get("gestures", [])
    if not isinstance(gestures, list):
        raise CollabError(f'{path}: "gestures" must be a list of gesture objects')
    templates = [_template(g, f"{path}: gesture {i + 1}") for i, g in enumerate(gestures)]
    names = [g.name for g in templates]
    if len(set(names)) != len(names):
        raise CollabError(f"{path}: a gesture name appears twice ({', '.join(names)})")
    return tuple(templates)


def _template(g: Any, where: str) -> GestureTemplate:
    if not isinstance(g, dict):
        raise CollabError(f"{where}: expected an object with {sorted(_GESTURE_KEYS)}")
    unknown = sorted(set(g) - _GESTURE_KEYS)
    if unknown:
        raise CollabError(f"{where}: unknown key(s) {unknown}; valid: {sorted(_GESTURE_KEYS)}")
    for key in ("name", "threshold", "examples"):
        if key not in g:
            raise CollabError(f"{where}: missing key {key!r}")
    if not isinstance(g["name"], str):
        raise CollabError(f"{where}: name must be a string, got {g['name']!r}")
    examples = g["examples"]
    if not isinstance(examples, list):
        raise CollabError(f"{where}: examples must be a list of examples (lists of frames)")
    try:
        return GestureTemplate(
            name=g["name"],
            examples=tuple(_example(e, f"{where} example {k + 1}") for k, e in enumerate(examples)),
            threshold=_json_number(g["threshold"], f"{where}: threshold"),
            rate_hz=_json_number(g.get("rate_hz", 30.0), f"{where}: rate_hz"),
            refractory_s=_json_number(g.get("refractory_s", 1.0), f"{where}: refractory_s"),
            max_gap_s=_json_number(g.get("max_gap_s", 0.5), f"{where}: max_gap_s"),
        )
    except ValueError as exc:
        raise CollabError(f"{where}: {exc}") from exc


def _json_number(value: Any, where: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise CollabError(f"{where}: expected a number, got {value!r}")
    try:
        number = float(value)
    except OverflowError:
        number = math.inf
    if not math.isfinite(number):
        raise CollabError(f"{where}: expected a finite number, got {value!r}")
    return number


def _example(value: Any, where: str) -> FloatArray:
    """(frames, features) from a list of frames, each a list of finite numbers."""
    width = len(TEMPLATE_FEATURES)
    if not (
        isinstance(value, list)
        and all(isinstance(frame, list) and len(frame) == width for frame in value)
    ):
        raise CollabError(f"{where}: expected a list of frames of {width} numbers each")
    return np.array([[_json_number(v, where) for v in frame] for frame in value]).reshape(
        len(value), width
    )


# --- the matcher ----------------------------------------------------------------------------------


class TemplateDetector:
    """Matches one template gesture in the stream; fires at the minimum of each match's cost."""

    def __init__(self, template: GestureTemplate) -> None:
        self.template = template
        self._templates = [np.ascontiguousarray(e, dtype=float) for e in template.examples]
        self.reset()

    def reset(self) -> None:
        self._columns = [start_column(len(e)) for e in self._templates]
        self._spare = [np.empty(len(e) + 1) for e in self._templates]
        self._last_seen_t = -math.inf  # [s]
        self._armed = True  # the cost has been above the threshold since the last event
        self._best = math.inf  # [-] lowest cost in the current run below the threshold
        self._best_t = math.nan  # [s]
        self._last_event_t = -math.inf  # [s]
        self.score = math.inf  # [-] the current best cost per template frame

    def update(self, body: BodyFeatures) -> Detection | None:
        tpl = self.template
        x = template_features(body)
        if x is None:
            if body.t - self._last_seen_t > tpl.max_gap_s:
                self.reset()
            return None
        if body.t - self._last_seen_t > tpl.max_gap_s:  # a longer gap (even with no frames in
            self.reset()  # it at all: a stream that stopped) restarts the matching
        missed = 0  # frames the tracker lost since the last one seen, at the template's rate
        if math.isfinite(self._last_seen_t):
            missed = round((body.t - self._last_seen_t) * tpl.rate_hz) - 1
        for _ in range(missed):
            for k in range(len(self._templates)):
                dtw_gap_step(self._columns[k], self._spare[k])
                self._columns[k], self._spare[k] = self._spare[k], self._columns[k]
        self._last_seen_t = body.t
        score = math.inf
        for k, example in enumerate(self._templates):
            dtw_step(self._columns[k], x, example, self._spare[k])
            self._columns[k], self._spare[k] = self._spare[k], self._columns[k]
            score = min(score, float(self._columns[k][-1]) / len(example))
        self.score = score
        found = None
        if score >= tpl.threshold:
            self._armed, self._best = True, math.inf
        elif self._armed:
            if score < self._best:
                self._best, self._best_t = score, body.t
            else:  # past the bottom of this match: fire at it, once
                self._armed = False
                if self._best_t - self._last_event_t >= tpl.refractory_s:
                    margin = (tpl.threshold - self._best) / (0.25 * tpl.threshold)
                    found = Detection(self._best_t, margin_confidence(margin), {"cost": self._best})
                    self._last_event_t = self._best_t
        return found
