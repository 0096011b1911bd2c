"""Geometry primitives (planes, boxes, spheres, capsules, cylinders) and closed-form distances.

A scene is kept as one array per primitive type, a row per primitive, so that compiled kernels
(the depth renderer, contact and distance checks) take it as it is. Rows, all in one frame:
  spheres   (n, 4): centre (3), radius
  capsules  (n, 7): end a (3), end b (3), radius        (the segment a-b swept by a ball)
  cylinders (n, 7): end a (3), end b (3), radius        (solid, flat caps at a and b)
  boxes     (n, 15): centre (3), rotation (9, row-major; columns are the box axes), half sizes (3)
  planes    (n, 6): a point (3), the unit normal (3)    (infinite)
Each row has an integer label (which object it belongs to).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numba
import numpy as np

FloatArray = np.ndarray
IntArray = np.ndarray


@dataclass(frozen=True, kw_only=True)
class Primitives:
    """Primitives of a scene, one array per type (see the module docstring for the layout)."""

    spheres: FloatArray
    sphere_labels: IntArray
    capsules: FloatArray
    capsule_labels: IntArray
    cylinders: FloatArray
    cylinder_labels: IntArray
    boxes: FloatArray
    box_labels: IntArray
    planes: FloatArray
    plane_labels: IntArray

    @staticmethod
    def empty() -> Primitives:
        return Primitives.build()

    @staticmethod
    def build(
        *,
        spheres: list[tuple[FloatArray, float, int]] | None = None,
        capsules: list[tuple[FloatArray, FloatArray, float, int]] | None = None,
        cylinders: list[tuple[FloatArray, FloatArray, float, int]] | None = None,
        boxes: list[tuple[FloatArray, FloatArray, FloatArray, int]] | None = None,
        planes: list[tuple[FloatArray, FloatArray, int]] | None = None,
    ) -> Primitives:
        """From lists of (geometry..., label): sphere (centre, radius), capsule/cylinder (a, b,
        radius), box (centre, rotation 3x3, half sizes), plane (point, normal)."""
        spheres, capsules, cylinders = spheres or [], capsules or [], cylinders or []
        boxes, planes = boxes or [], planes or []

        def rows(items: list[FloatArray], width: int) -> FloatArray:
            return np.array(items, dtype=float).reshape(len(items), width)

        def labels(items: Sequence[tuple[object, ...]]) -> IntArray:
            return np.array([item[-1] for item in items], dtype=np.int32)

        return Primitives(
            spheres=rows([np.r_[c, r] for c, r, _ in spheres], 4),
            sphere_labels=labels(spheres),
            capsules=rows([np.r_[a, b, r] for a, b, r, _ in capsules], 7),
            capsule_labels=labels(capsules),
            cylinders=rows([np.r_[a, b, r] for a, b, r, _ in cylinders], 7),
            cylinder_labels=labels(cylinders),
            boxes=rows([np.r_[c, np.asarray(R).ravel(), h] for c, R, h, _ in boxes], 15),
            box_labels=labels(boxes),
            planes=rows([np.r_[p, np.asarray(n) / np.linalg.norm(n)] for p, n, _ in planes], 6),
            plane_labels=labels(planes),
        )

    def __add__(self, other: Primitives) -> Primitives:
        return Primitives(
            spheres=np.concatenate([self.spheres, other.spheres]),
            sphere_labels=np.concatenate([self.sphere_labels, other.sphere_labels]),
            capsules=np.concatenate([self.capsules, other.capsules]),
            capsule_labels=np.concatenate([self.capsule_labels, other.capsule_labels]),
            cylinders=np.concatenate([self.cylinders, other.cylinders]),
            cylinder_labels=np.concatenate([self.cylinder_labels, other.cylinder_labels]),
            boxes=np.concatenate([self.boxes, other.boxes]),
            box_labels=np.concatenate([self.box_labels, other.box_labels]),
            planes=np.concatenate([self.planes, other.planes]),
            plane_labels=np.concatenate([self.plane_labels, other.plane_labels]),
        )

    def transformed(self, T_target_source: FloatArray) -> Primitives:
        """The same primitives with every point and axis mapped by a rigid 4x4 transform."""
        R, p = T_target_source[:3, :3], T_target_source[:3, 3]

        def points(x: FloatArray) -> FloatArray:
            return np.asarray(x @ R.T + p)

        spheres = self.spheres.copy()
        spheres[:, :3] = points(self.spheres[:, :3])
        capsules = self.capsules.copy()
        capsules[:, 0:3], capsules[:, 3:6] = points(capsules[:, 0:3]), points(capsules[:, 3:6])
        cylinders = self.cylinders.copy()
        cylinders[:, 0:3], cylinders[:, 3:6] = points(cylinders[:, 0:3]), points(cylinders[:, 3:6])
        boxes = self.boxes.copy()
        boxes[:, :3] = points(boxes[:, :3])
        rotations = boxes[:, 3:12].reshape(-1, 3, 3)
        boxes[:, 3:12] = np.einsum("ij,njk->nik", R, rotations).reshape(-1, 9)
        planes = self.planes.copy()
        planes[:, :3] = points(planes[:, :3])
        planes[:, 3:6] = planes[:, 3:6] @ R.T
        return Primitives(
            spheres=spheres,
            sphere_labels=self.sphere_labels,
            capsules=capsules,
            capsule_labels=self.capsule_labels,
            cylinders=cylinders,
            cylinder_labels=self.cylinder_labels,
            boxes=boxes,
            box_labels=self.box_labels,
            planes=planes,
            plane_labels=self.plane_labels,
        )


# --- closed-form distances (compiled; the contact and ground-truth kernels call them) ----------


@numba.njit(cache=True)
def point_segment_distance(
    p: FloatArray, a: FloatArray, b: FloatArray
) -> tuple[float, float]:  # pragma: no cover - compiled
    """(distance [m], parameter s in [0, 1] of the closest point a + s (b - a))."""
    ab0, ab1, ab2 = b[0] - a[0], b[1] - a[1], b[2] - a[2]
    denom = ab0 * ab0 + ab1 * ab1 + ab2 * ab2
    s = 0.0
    if denom > 0.0:
        s = ((p[0] - a[0]) * ab0 + (p[1] - a[1]) * ab1 + (p[2] - a[2]) * ab2) / denom
        s = min(max(s, 0.0), 1.0)
    d0 = p[0] - (a[0] + s * ab0)
    d1 = p[1] - (a[1] + s * ab1)
    d2 = p[2] - (a[2] + s * ab2)
    return np.sqrt(d0 * d0 + d1 * d1 + d2 * d2), s


@numba.njit(cache=True)
def segment_segment_closest(
    p1: FloatArray, q1: FloatArray, p2: FloatArray, q2: FloatArray
) -> tuple[float, float, float]:  # pragma: no cover - compiled
    """(distance [m], s, t): closest points p1 + s (q1 - p1) and p2 + t (q2 - p2), s, t in [0, 1].

    The classic clamped solution (Ericson, Real-Time Collision Detection, 5.1.9), with the
    degenerate cases (a segment of zero length, parallel segments) handled.
    """
    d1 = q1 - p1
    d2 = q2 - p2
    r = p1 - p2
    a = d1[0] * d1[0] + d1[1] * d1[1] + d1[2] * d1[2]
    e = d2[0] * d2[0] + d2[1] * d2[1] + d2[2] * d2[2]
    f = d2[0] * r[0] + d2[1] * r[1] + d2[2] * r[2]
    eps = 1e-15
    if a <= eps and e <= eps:
        s = 0.0
        t = 0.0
    elif a <= eps:
        s = 0.0
        t = min(max(f / e, 0.0), 1.0)
    else:
        c = d1[0] * r[0] + d1[1] * r[1] + d1[2] * r[2]
        if e <= eps:
            t = 0.0
            s = min(max(-c / a, 0.0), 1.0)
        else:
            b = d1[0] * d2[0] + d1[1] * d2[1] + d1[2] * d2[2]
            denom = a * e - b * b
            s = min(max((b * f - c * e) / denom, 0.0), 1.0) if denom > eps else 0.0
            t = (b * s + f) / e
            if t < 0.0:
                t = 0.0
                s = min(max(-c / a, 0.0), 1.0)
            elif t > 1.0:
                t = 1.0
                s = min(max((b - c) / a, 0.0), 1.0)
    x0 = p1[0] + s * d1[0] - (p2[0] + t * d2[0])
    x1 = p1[1] + s * d1[1] - (p2[1] + t * d2[1])
    x2 = p1[2] + s * d1[2] - (p2[2] + t * d2[2])
    return np.sqrt(x0 * x0 + x1 * x1 + x2 * x2), s, t
