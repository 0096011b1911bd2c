"""The static background of the cell: what the camera sees with nobody in it.

Learned from frames without people (per pixel: the median of its readings and how often it had
one), or given as a depth image rendered from the known scene. A reading is foreground when it
is nearer than the background by more than the sensor's noise allows:

    background - depth > k sigma(background) + 1 mm,  sigma(z) = 0.0012 + 0.0019 (z - 0.4)^2 m,

(Nguyen, Izadi, Lovell 2012; k = 4 by default), or when the background has no reading there.
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence

import numba
import numpy as np

FloatArray = np.ndarray
BoolArray = np.ndarray

QUANTISATION_M = 0.001  # [m] the sensor's depth step


def kinect_sigma(z: FloatArray) -> FloatArray:
    """[m] axial noise of a Kinect v1 at depth z [m] (Nguyen, Izadi and Lovell 2012)."""
    return np.asarray(0.0012 + 0.0019 * (z - 0.4) ** 2)


class BackgroundModel:
    """Per-pixel background depth and the tolerance a reading must beat to be foreground."""

    def __init__(self, depth: FloatArray, *, k_sigma: float = 4.0) -> None:
        self.depth = np.asarray(depth, dtype=np.float32)  # [m] NaN where the background is unknown
        self.k_sigma = k_sigma
        with np.errstate(invalid="ignore"):
            tolerance = k_sigma * kinect_sigma(self.depth) + QUANTISATION_M
        # A reading must be nearer than this to be foreground; unknown background: any reading.
        self.threshold = np.where(np.isfinite(self.depth), self.depth - tolerance, np.inf).astype(
            np.float32
        )

    @staticmethod
    def rendered(
        depth: FloatArray,
        *,
        min_range_m: float,  # [m] the camera's range: outside it the background is unknown
        max_range_m: float,
        k_sigma: float = 4.0,
    ) -> BackgroundModel:
        """From the ideal depth of the known empty scene (inf where nothing is hit)."""
        seen = np.isfinite(depth) & (depth >= min_range_m) & (depth <= max_range_m)
        return BackgroundModel(np.where(seen, depth, np.nan), k_sigma=k_sigma)

    @staticmethod
    def learned(
        frames: Sequence[FloatArray],
        *,
        exclude: Sequence[BoolArray] | None = None,
        min_fraction: float = 0.5,
        k_sigma: float = 4.0,
    ) -> BackgroundModel:
        """From frames of the empty cell: per pixel the median of its readings, where it had a
        reading in at least `min_fraction` of the frames it was not excluded from (e.g. the robot's
        own pixels, `exclude`)."""
        if not frames:
            raise ValueError("a learned background needs at least one frame")
        stack = np.stack([np.asarray(f, dtype=np.float32) for f in frames])
        excluded = np.zeros(stack.shape, dtype=bool) if exclude is None else np.stack(exclude)
        valid = np.isfinite(stack) & ~excluded
        considered = np.maximum((~excluded).sum(axis=0), 1)
        fraction = valid.sum(axis=0) / considered
        with np.errstate(invalid="ignore"), warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)  # all-NaN pixels: NaN, as wanted
            median = np.nanmedian(np.where(valid, stack, np.nan), axis=0)
        return BackgroundModel(np.where(fraction >= min_fraction, median, np.nan), k_sigma=k_sigma)

    def foreground(self, depth: FloatArray) -> BoolArray:
        """Readings nearer than the background by more than the noise allows."""
        return _nearer(np.asarray(depth, dtype=np.float32), self.threshold)


@numba.njit(cache=True)
def _nearer(depth: FloatArray, threshold: FloatArray) -> BoolArray:  # pragma: no cover - compiled
    h, w = depth.shape
    out = np.zeros((h, w), dtype=np.bool_)
    for v in range(h):
        for u in range(w):
            out[v, u] = depth[v, u] < threshold[v, u]  # False for NaN readings
    return out
