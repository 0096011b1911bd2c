"""The simulated Kinect-like depth camera: the rendered scene with the sensor's errors.

Errors, all seeded:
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
from perception.render import render_depth

FloatArray = np.ndarray
IntArray = np.ndarray

_NOISE_TABLE_SIZE = 1 << 22  # standard normal samples drawn once; each frame reads a random slice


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
        lowest = np.inf
        for u in range(w - 1, -1, -1):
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
        if self._size > _NOISE_TABLE_SIZE:
            raise ValueError("camera image larger than the noise table")
        self.ideal: FloatArray = self.background[0]  # the last frame without sensor errors (truth)
        self.labels: IntArray = self.background[1]  # which object each pixel sees (truth)

    def capture(self, t: float, moving: Primitives) -> DepthFrame:
        """A frame at time t [s] of the scene with the moving primitives (world frame) added."""
        k = self.camera.intrinsics
        self.ideal, self.labels = render_depth(self.camera, moving, background=self.background)
        if not self.noise:
            out = self.ideal.astype(np.float32)
            out[~self.camera.in_range(out)] = np.nan
            return DepthFrame(t=t, depth=out, camera=self.camera)
        out = np.empty((k.height, k.width), dtype=np.float32)
        start = int(self._rng.integers(0, _NOISE_TABLE_SIZE - self._size))
        if start == self._last_start:  # a real camera's noise never repeats a frame exactly
            start = (start + 1) % (_NOISE_TABLE_SIZE - self._size)
        self._last_start = start
        noise = self._table[start : start + self._size].reshape(k.height, k.width)
        sense(self.ideal, noise, k.fx, self.baseline_m, k.min_range_m, k.max_range_m, out)
        return DepthFrame(t=t, depth=out, camera=self.camera)
