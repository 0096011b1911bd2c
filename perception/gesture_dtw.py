"""Streaming subsequence DTW: one column of the cost matrix per frame (after Sakurai's SPRING).

For a template Y (m frames x d features) and a stream x_1, x_2, ..., column t holds D[j], the
least summed cost of aligning Y[:j] with a stretch of the stream that ends at frame t and starts
anywhere (D[0] = 0: a match may begin at any frame):

    D_t[j] = |x_t - Y[j-1]| + min(D_t[j-1], D_{t-1}[j], D_{t-1}[j-1])

D_t[m] / m is then the mean cost per template frame of the best match ending now. Work per frame
is O(m d). `dtw_step` is the numba kernel the recognizer runs; `dtw_step_reference` the plain
version the tests hold it equal to.

A frame the tracker missed is no evidence either way: `dtw_gap_step` lets the alignment stay or
advance one template frame at no cost, D_t[j] = min(D_{t-1}[j], D_{t-1}[j-1]), so that a short
dropout in the middle of a gesture neither breaks its match nor is charged for it.
"""

from __future__ import annotations

import math

import numba
import numpy as np

FloatArray = np.ndarray


@numba.njit(cache=True)
def dtw_step(previous: FloatArray, x: FloatArray, template: FloatArray, out: FloatArray) -> None:
    """One column: `out` (m + 1,) from `previous` (m + 1,), frame x (d,), template (m, d)."""
    m, d = template.shape
    out[0] = 0.0
    for j in range(1, m + 1):
        cost = 0.0
        for k in range(d):
            diff = x[k] - template[j - 1, k]
            cost += diff * diff
        best = out[j - 1]
        if previous[j] < best:
            best = previous[j]
        if previous[j - 1] < best:
            best = previous[j - 1]
        out[j] = math.sqrt(cost) + best


def dtw_step_reference(previous: FloatArray, x: FloatArray, template: FloatArray) -> FloatArray:
    """The same column, written for clarity."""
    cost = np.linalg.norm(template - x, axis=1)
    out = np.empty(len(template) + 1)
    out[0] = 0.0
    for j in range(1, len(template) + 1):
        out[j] = cost[j - 1] + min(out[j - 1], previous[j], previous[j - 1])
    return out


def dtw_gap_step(previous: FloatArray, out: FloatArray) -> None:
    """The column of a missed frame: `out` (m + 1,) from `previous`, at no cost."""
    out[0] = 0.0
    np.minimum(previous[1:], previous[:-1], out=out[1:])


def start_column(m: int) -> FloatArray:
    """The column before the first frame: nothing aligned yet."""
    column = np.full(m + 1, np.inf)
    column[0] = 0.0
    return column


def dtw_distance(a: FloatArray, b: FloatArray) -> float:
    """Whole-sequence DTW between a (n x d) and b (m x d), both ends pinned, divided by m."""
    cost = np.linalg.norm(a[:, None, :] - b[None, :, :], axis=2)
    D = np.full((len(a) + 1, len(b) + 1), np.inf)
    D[0, 0] = 0.0
    for i in range(1, len(a) + 1):
        for j in range(1, len(b) + 1):
            D[i, j] = cost[i - 1, j - 1] + min(D[i - 1, j], D[i, j - 1], D[i - 1, j - 1])
    return float(D[-1, -1] / len(b))
