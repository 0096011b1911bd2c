"""The simulated Kinect-like depth camera: the rendered scene with the sensor's errors.

Errors, all seeded (the static scene's reading is made once in BACKGROUND_VARIANTS noise
variants; each frame senses anew only where the moving bodies and their shadows are):
- axial noise sigma(z) = 0.0012 + 0.0019 (z - 0.4)^2 m (Nguyen, Izadi and Lovell, 3DIMPVT 2012,
  Kinect v1, surfaces facing the camera);
- depth quantised to 1 mm;
- no reading (NaN) nearer than the minimum or beyond the maximum range;
- shadows: the projector sits `baseline_m` to the right of the camera (+x of the optical frame),
  so the background just left of a nearer object is lit by no projector ray and has no reading.
  A pixel is in shadow when a pixel to its right has a smaller projector coordinate
  u - f b / z (it hides the projector's ray): a band f b (1/z_near - 1/z_far) pixels wide.
"""

from __future__ import annotations

import numba
import numpy as np

from perception.camera import Camera, DepthFrame
from perception.geometry import Primitives
from perception.render import render_capsules_into, render_depth, render_depth_into

FloatArray = np.ndarray
IntArray = np.ndarray

_NOISE_TABLE_SIZE = 1 << 22  # standard normal samples drawn once; each frame reads a random slice
#: Readings of the static scene alone, each with its own noise, made once: a frame takes one of
#: them and senses only the rows' spans that the moving bodies (and their shadows) change. The
#: frames go through them in a new random order each round, so any 32 frames in a row (a second
#: at 30 Hz, what a learned background is made of by default) have independent noise.
BACKGROUND_VARIANTS = 32


def axial_sigma(z: FloatArray) -> FloatArray:
    """[m] standard deviation of the Kinect v1's depth noise at depth z [m]."""
    return np.asarray(0.0012 + 0.0019 * (z - 0.4) ** 2)


@numba.njit(cache=True)
def shadow_mask(
    depth: FloatArray, focal_px: float, baseline_m: float
) -> np.ndarray:  # pragma: no cover
    """Pixels the projector cannot light (see the module docstring); inf depth casts nothing."""
    h, w = depth.shape
    mask = np.zeros((h, w), dtype=np.bool_)
    fb = focal_px * baseline_m
    for v in range(h):
        lowest = np.inf
        for u in range(w - 1, -1, -1):
            z = depth[v, u]
            if z == np.inf:
                continue
            xp = u - fb / z
            if xp > lowest + 0.5:
                mask[v, u] = True
            elif xp < lowest:
                lowest = xp
    return mask


@numba.njit(cache=True)
def sense(
    ideal: FloatArray,
    noise: FloatArray,
    focal_px: float,
    baseline_m: float,
    z_min: float,
    z_max: float,
    out: FloatArray,
) -> None:  # pragma: no cover - compiled
    """The sensor's reading of the ideal depth: shadows, range, axial noise, 1 mm steps.

    One pass per row, right to left, so the shadow test of `shadow_mask` comes for free.
    """
    h, w = ideal.shape
    fb = focal_px * baseline_m
    for v in range(h):
        _sense_span(ideal, noise, v, w - 1, 0, np.inf, fb, z_min, z_max, out)


@numba.njit(cache=True)
def _sense_span(
    ideal: FloatArray,
    noise: FloatArray,
    v: int,
    u_from: int,
    u_to: int,
    lowest: float,
    fb: float,
    z_min: float,
    z_max: float,
    out: FloatArray,
) -> None:  # pragma: no cover - compiled
    """Row v from column u_from down to u_to, right to left: a pixel whose projector coordinate
    u - f b / z exceeds the least one right of it (`lowest`, at the start the scan state right of
    u_from) is in shadow; the others get the range limits, axial noise and 1 mm steps."""
    for u in range(u_from, u_to - 1, -1):
        z = ideal[v, u]
        if z == np.inf:
            out[v, u] = np.nan
            continue
        xp = u - fb / z
        if xp > lowest + 0.5 or z < z_min or z > z_max:
            out[v, u] = np.nan
        else:
            sigma = 0.0012 + 0.0019 * (z - 0.4) * (z - 0.4)
            out[v, u] = np.float32(np.round((z + sigma * noise[v, u]) * 1000.0) / 1000.0)
        if xp < lowest:
            lowest = xp


@numba.njit(cache=True)
def lowest_to_the_right(depth: FloatArray, focal_px: float, baseline_m: float) -> FloatArray:
    """[px] per pixel, the least projector coordinate u - f b / z at or right of it (the state
    of `sense`'s right-to-left scan); inf where nothing finite is there."""  # pragma: no cover
    h, w = depth.shape
    out = np.empty((h, w + 1))
    fb = focal_px * baseline_m
    for v in range(h):
        lowest = np.inf
        out[v, w] = lowest
        for u in range(w - 1, -1, -1):
            z = depth[v, u]
            if z != np.inf:
                lowest = min(lowest, u - fb / z)
            out[v, u] = lowest
    return out


@numba.njit(cache=True)
def sense_over_background(
    ideal: FloatArray,
    background: FloatArray,
    background_reading: FloatArray,
    background_lowest: FloatArray,
    noise: FloatArray,
    focal_px: float,
    baseline_m: float,
    z_min: float,
    z_max: float,
    out: FloatArray,
    window: tuple[int, int, int, int],
) -> None:  # pragma: no cover - compiled
    """`sense` where the ideal depth differs from the static background's, and the background's
    own reading elsewhere. `window` [u0, u1) x [v0, v1) holds every pixel where they differ.

    In a row where moving bodies are seen (columns lo..hi), a pixel left of them is shadowed
    by them only if its projector coordinate exceeds theirs, which no pixel more than f b / z
    (z their nearest depth) left of lo can: the row is sensed from hi down to there, starting
    from the background's scan state right of hi; the rest of the row is the background's
    reading. Shadows that static objects cast stay as the background reading has them.
    """
    h, w = ideal.shape
    fb = focal_px * baseline_m
    u0, u1, v0, v1 = window
    for v in range(h):
        lo, hi, nearest = w, -1, np.inf
        if v < v0 or v >= v1:
            out[v, :] = background_reading[v, :]
            continue
        for u in range(u0, u1):
            z = ideal[v, u]
            if z != background[v, u]:
                lo = min(lo, u)
                hi = u
                nearest = min(nearest, z)
        if hi < 0:
            out[v, :] = background_reading[v, :]
            continue
        start = max(0, lo - int(fb / nearest) - 2)
        out[v, :start] = background_reading[v, :start]
        out[v, hi + 1 :] = background_reading[v, hi + 1 :]
        lowest = background_lowest[v, hi + 1]
        _sense_span(ideal, noise, v, hi, start, lowest, fb, z_min, z_max, out)


class SimulatedDepthCamera:
    """Renders the static scene once, then each frame the moving bodies over it, with errors."""

    def __init__(
        self,
        *,
        camera: Camera,
        static_scene: Primitives,
        rng: np.random.Generator,
        noise: bool = True,
        baseline_m: float = 0.075,  # [m]
    ) -> None:
        self.camera = camera
        self.noise = noise
        self.baseline_m = baseline_m
        self.background = render_depth(camera, static_scene)
        self._rng = rng
        self._table = rng.standard_normal(_NOISE_TABLE_SIZE).astype(np.float32)
        k = camera.intrinsics
        self._size = k.width * k.height
        self._last_start = -1  # the noise table offset of the last frame
        self._last_variant = -1  # the background reading of the last frame
        if self._size > _NOISE_TABLE_SIZE:
            raise ValueError("camera image larger than the noise table")
        # The last frame without sensor errors (truth) and which object each pixel sees: buffers
        # the next capture overwrites (copy them to keep them).
        self.ideal: FloatArray = self.background[0].copy()
        self.labels: IntArray = self.background[1].copy()
        self._window = (0, 0, 0, 0)  # [px] where the last capture drew over the background
        ideal = self.background[0]
        self._background_readings = np.empty((BACKGROUND_VARIANTS, k.height, k.width), np.float32)
        for i in range(BACKGROUND_VARIANTS if noise else 0):
            sense(ideal, self._noise(), k.fx, baseline_m, k.min_range_m, k.max_range_m,
                  self._background_readings[i])  # fmt: skip
        self._background_lowest = lowest_to_the_right(ideal, k.fx, baseline_m)
        self._variant_order: list[int] = []  # the variants this round has still to use
        # Load the compiled kernels of a capture now, so the first frame's tick is not the slow
        # one: no capsule drawn, nothing sensed (the noise table read, not drawn from).
        render_capsules_into(self.ideal, self.labels, camera, np.zeros((0, 7)), 0)
        if noise:
            sense_over_background(
                self.ideal, self.background[0], self._background_readings[0],
                self._background_lowest, self._table[: self._size].reshape(k.height, k.width),
                k.fx, baseline_m, k.min_range_m, k.max_range_m,
                np.empty((k.height, k.width), dtype=np.float32), (0, 0, 0, 0),
            )  # fmt: skip

    def _noise(self) -> FloatArray:
        k = self.camera.intrinsics
        start = int(self._rng.integers(0, _NOISE_TABLE_SIZE - self._size))
        if start == self._last_start:  # a real camera's noise never repeats a frame exactly
            start = (start + 1) % (_NOISE_TABLE_SIZE - self._size)
        self._last_start = start
        return self._table[start : start + self._size].reshape(k.height, k.width)

    def capture(self, t: float, moving: Primitives) -> DepthFrame:
        """A frame at time t [s] of the scene with the moving primitives (world frame) added."""
        k = self.camera.intrinsics
        u0, u1, v0, v1 = self._window
        self.ideal[v0:v1, u0:u1] = self.background[0][v0:v1, u0:u1]
        self.labels[v0:v1, u0:u1] = self.background[1][v0:v1, u0:u1]
        self._window = render_depth_into(self.ideal, self.labels, self.camera, moving)
        if not self.noise:
            out = self.ideal.astype(np.float32)
            out[~self.camera.in_range(out)] = np.nan
            return DepthFrame(t=t, depth=out, camera=self.camera)
        out = np.empty((k.height, k.width), dtype=np.float32)
        noise = self._noise()
        if not self._variant_order:
            order = [int(i) for i in self._rng.permutation(BACKGROUND_VARIANTS)]
            if order[-1] == self._last_variant:  # nor twice the same reading of the scene
                order[0], order[-1] = order[-1], order[0]
            self._variant_order = order
        self._last_variant = self._variant_order.pop()
        reading = self._background_readings[self._last_variant]
        sense_over_background(
            self.ideal, self.background[0], reading, self._background_lowest, noise,
            k.fx, self.baseline_m, k.min_range_m, k.max_range_m, out, self._window,
        )  # fmt: skip
        return DepthFrame(t=t, depth=out, camera=self.camera)
