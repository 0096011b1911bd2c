"""What a sensor's data must be before perception may see it: the checks at the boundary.

Each check returns what is wrong, for the log, or None. A depth image is float32 metres of the
camera's shape, NaN for no reading, every reading positive and within reach of the camera's range
(noise can carry a far reading past it, never by half), with enough readings to see anything; a
skeleton has 20 finite joints when tracked and confidences in [0, 1]; a joint state has one finite
value per joint. Whatever fails is refused here, in one place, and the depth-space kernels never
see it.
"""

from __future__ import annotations

import numba
import numpy as np

from perception.camera import Intrinsics
from perception.robot import JointState
from perception.skeleton import N_JOINTS, Skeleton

FloatArray = np.ndarray

FAR_FACTOR = 1.5  # [-] a reading beyond this times the camera's maximum range is no reading
FINGERPRINT_STEP = 97  # [px] the pixels of an image that tell it from an overwritten one


@numba.njit(cache=True)
def _depth_counts(depth: FloatArray, far_m: float) -> tuple[int, int, int, int]:  # pragma: no cover
    """One pass: (readings, inf, <= 0, beyond far_m)."""
    h, w = depth.shape
    readings = infinite = not_positive = far = 0
    for v in range(h):
        for u in range(w):  # without branches, so that it vectorises (NaN counts nowhere)
            z = depth[v, u]
            inf = abs(z) == np.inf
            infinite += inf
            not_positive += (z <= 0.0) and not inf
            far += (z > far_m) and not inf
            readings += (z > 0.0) and (z <= far_m)
    return readings, infinite, not_positive, far


@numba.njit(cache=True)
def _identical(bits: np.ndarray, previous: np.ndarray) -> bool:  # pragma: no cover - compiled
    """Whether two images hold the same bits; a camera's noise tells them apart at once."""
    h, w = bits.shape
    for v in range(h):
        for u in range(w):
            if bits[v, u] != previous[v, u]:
                return False
    return True


class DepthCheck:
    """Checks each depth image against the camera; remembers the last one to see a stuck camera.

    The last image is kept by reference, not copied: a source hands out a new array a frame. A
    source that writes each frame into the array it handed out before is seen (the new image
    shares the old one's memory): that frame is compared by a fingerprint of the last one (every
    97th pixel: a camera's noise changes most of them), and from then on the last image is
    copied.
    """

    def __init__(
        self, intrinsics: Intrinsics, *, min_readings: float, accept_identical: bool
    ) -> None:
        self.shape = (intrinsics.height, intrinsics.width)
        self.far_m = FAR_FACTOR * intrinsics.max_range_m
        self.min_readings = min_readings
        self.accept_identical = accept_identical
        self._previous: np.ndarray | None = None  # the last image's bits (uint32)
        # Load the compiled kernels now, so the first frame's tick is not the slow one.
        pixel = np.zeros((1, 1), dtype=np.float32)
        _depth_counts(pixel, self.far_m)
        _identical(pixel.view(np.uint32), pixel.view(np.uint32))
        self._fingerprint: np.ndarray | None = None  # every FINGERPRINT_STEP-th of them
        self._copy = False  # the source reuses its buffers: keep a copy

    def problem(self, depth: object) -> str | None:
        if not isinstance(depth, np.ndarray):
            return f"not an image but a {type(depth).__name__}"
        if depth.shape != self.shape:
            return f"an image of shape {depth.shape}; the camera's is {self.shape}"
        if depth.dtype != np.float32:
            return f"an image of {depth.dtype}; depth is float32 metres (NaN: no reading)"
        image = np.ascontiguousarray(depth)
        readings, infinite, not_positive, far = _depth_counts(image, self.far_m)
        bits, previous = image.view(np.uint32), self._previous
        fingerprint = bits.reshape(-1)[::FINGERPRINT_STEP].copy()
        repeated = False
        if previous is not None:
            if np.may_share_memory(bits, previous):  # the last image is this one, or overwritten
                last = self._fingerprint
                repeated = last is not None and bool(np.array_equal(fingerprint, last))
                self._copy = True
            else:
                repeated = _identical(bits, previous)
        self._previous = bits.copy() if self._copy else bits
        self._fingerprint = fingerprint
        if infinite:
            return f"{infinite} pixels are inf (no reading is NaN)"
        if not_positive:
            return f"{not_positive} pixels are 0 m or less (a reading is positive; none is NaN)"
        if far:
            return f"{far} pixels beyond {self.far_m:g} m ({FAR_FACTOR:g} x the camera's range)"
        if readings < self.min_readings * depth.size:
            return (
                f"readings in {100.0 * readings / depth.size:.1f} % of the pixels (fewer than "
                f"{100.0 * self.min_readings:g} %): the camera sees nothing"
            )
        if repeated and not self.accept_identical:
            return "the very image of the frame before (a stuck camera)"
        return None


def skeleton_problem(skeleton: Skeleton) -> str | None:
    positions = np.asarray(skeleton.positions)
    confidence = np.asarray(skeleton.confidence)
    if positions.shape != (N_JOINTS, 3) or confidence.shape != (N_JOINTS,):
        return (
            f"positions {positions.shape} and confidence {confidence.shape}; a skeleton has "
            f"({N_JOINTS}, 3) [m] and ({N_JOINTS},)"
        )
    if not np.issubdtype(positions.dtype, np.floating) or not np.issubdtype(
        confidence.dtype, np.floating
    ):
        return f"positions of {positions.dtype}, confidence of {confidence.dtype}; both are floats"
    if skeleton.tracked and not np.all(np.isfinite(positions)):
        return "a tracked frame with joint positions that are not finite"
    if not np.all((confidence >= 0.0) & (confidence <= 1.0)):
        return "confidences outside [0, 1]"
    return None


@numba.njit(cache=True)
def _finite(q: FloatArray, dq: FloatArray, tau: FloatArray) -> bool:  # pragma: no cover
    for i in range(len(q)):
        if not (np.isfinite(q[i]) and np.isfinite(dq[i]) and np.isfinite(tau[i])):
            return False
    return True


def load_joint_state_check(nq: int) -> None:
    """Load `joint_state_problem`'s compiled kernel for the joint states an arm hands out
    (read-only q and dq; tau read-only, or not yet, before the first step), so that the first
    control cycle is not the slow one."""
    fixed = np.zeros(nq)
    fixed.setflags(write=False)
    for tau in (np.zeros(nq), fixed):
        _finite(fixed, fixed, tau)


def joint_state_problem(joints: JointState, nq: int) -> str | None:
    q, dq, tau = (np.asarray(a) for a in (joints.q, joints.dq, joints.tau))
    if q.shape != (nq,) or dq.shape != (nq,) or tau.shape != (nq,):
        return f"q, dq, tau of shapes {q.shape}, {dq.shape}, {tau.shape}; the robot has {nq} joints"
    if q.dtype != np.float64 or dq.dtype != np.float64 or tau.dtype != np.float64:
        try:
            q, dq, tau = (a.astype(np.float64) for a in (q, dq, tau))
        except (TypeError, ValueError):
            return f"a joint state of {q.dtype}, {dq.dtype}, {tau.dtype}, not numbers"
    if not _finite(q, dq, tau):
        return "a joint state that is not finite (NaN or inf)"
    return None
