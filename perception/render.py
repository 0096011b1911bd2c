"""An analytic depth renderer: ray casting of primitives over their projected windows, z-buffered.

For every primitive the kernel visits only the pixels of the image window its bounding box
projects to (the whole image for planes, or for a box reaching behind the camera), intersects
the pixel's ray with the primitive in closed form and keeps the nearest hit. Rays are
d = ((u - c_x) / f_x, (v - c_y) / f_y, 1) from the camera centre, so the ray parameter of a hit is
its depth. `render_depth_reference` is the obviously correct, slow version (every pixel against
every primitive, plain Python); tests hold the two equal.

Used by the simulated depth camera and by the robot self-filter (the robot's own depth image).
"""

from __future__ import annotations

import math
from typing import Any

import numba
import numpy as np

from perception.camera import Camera
from perception.geometry import Primitives

FloatArray = np.ndarray
IntArray = np.ndarray

NO_HIT = np.inf
_NEAR = 1e-6  # [m] hits nearer than this to the camera centre do not count
_NO_LABELS = np.full((1, 1), -1, dtype=np.int32)  # the labels buffer when only depth is drawn


# --- ray-primitive intersections (ray from the origin along d; return the entry depth or inf) ---


@numba.njit(cache=True)
def _ray_sphere(
    dx: float, dy: float, dz: float, cx: float, cy: float, cz: float, r: float
) -> float:  # pragma: no cover - compiled
    a = dx * dx + dy * dy + dz * dz
    b = dx * cx + dy * cy + dz * cz
    c = cx * cx + cy * cy + cz * cz - r * r
    disc = b * b - a * c
    if disc < 0.0:
        return np.inf
    t = (b - math.sqrt(disc)) / a
    return t if t > _NEAR else np.inf


@numba.njit(cache=True)
def _ray_cylinder_side(
    dx: float, dy: float, dz: float, row: FloatArray
) -> float:  # pragma: no cover - compiled
    """Entry into the lateral surface of a finite cylinder (axis a-b, radius r), or inf."""
    ax, ay, az = row[0], row[1], row[2]
    wx, wy, wz = row[3] - ax, row[4] - ay, row[5] - az
    r = row[6]
    ww = wx * wx + wy * wy + wz * wz
    if ww <= 0.0:
        return np.inf
    # The ray point t d relative to a: t d - a; remove the axial part of both terms.
    dw = dx * wx + dy * wy + dz * wz
    aw = -(ax * wx + ay * wy + az * wz)  # (0 - a) . w
    px, py, pz = dx - dw / ww * wx, dy - dw / ww * wy, dz - dw / ww * wz
    qx, qy, qz = -ax - aw / ww * wx, -ay - aw / ww * wy, -az - aw / ww * wz
    A = px * px + py * py + pz * pz
    if A <= 1e-18:
        return np.inf  # the ray is parallel to the axis: only caps can be hit
    B = px * qx + py * qy + pz * qz
    C = qx * qx + qy * qy + qz * qz - r * r
    disc = B * B - A * C
    if disc < 0.0:
        return np.inf
    t = (-B - math.sqrt(disc)) / A
    if t <= _NEAR:
        return np.inf
    s = (t * dw + aw) / ww  # axial parameter of the hit, 0 at a and 1 at b
    return t if 0.0 <= s <= 1.0 else np.inf


@numba.njit(cache=True)
def _ray_capsule(dx: float, dy: float, dz: float, row: FloatArray) -> float:  # pragma: no cover
    """Entry into the capsule (segment a-b swept by a ball of radius r), or inf.

    The capsule lies inside the infinite cylinder about its axis. Entering that cylinder within
    the segment's span is entering the capsule; entering it beyond end a (or b), the ray can only
    meet the capsule in the ball at that end, since going on to the span means crossing the
    ball's equatorial disk. A ray that misses the infinite cylinder misses everything.
    """
    ax, ay, az = row[0], row[1], row[2]
    wx, wy, wz = row[3] - ax, row[4] - ay, row[5] - az
    r = row[6]
    ww = wx * wx + wy * wy + wz * wz
    if ww <= 0.0:
        return _ray_sphere(dx, dy, dz, ax, ay, az, r)
    dw = dx * wx + dy * wy + dz * wz
    aw = -(ax * wx + ay * wy + az * wz)
    px, py, pz = dx - dw / ww * wx, dy - dw / ww * wy, dz - dw / ww * wz
    qx, qy, qz = -ax - aw / ww * wx, -ay - aw / ww * wy, -az - aw / ww * wz
    A = px * px + py * py + pz * pz
    B = px * qx + py * qy + pz * qz
    C = qx * qx + qy * qy + qz * qz - r * r
    if A <= 1e-18:  # along the axis: the nearer ball, if the ray is within the radius
        if C > 0.0:
            return np.inf
        return min(
            _ray_sphere(dx, dy, dz, ax, ay, az, r),
            _ray_sphere(dx, dy, dz, row[3], row[4], row[5], r),
        )
    disc = B * B - A * C
    if disc < 0.0:
        return np.inf
    t = (-B - math.sqrt(disc)) / A
    s = (t * dw + aw) / ww
    if s < 0.0:
        return _ray_sphere(dx, dy, dz, ax, ay, az, r)
    if s > 1.0:
        return _ray_sphere(dx, dy, dz, row[3], row[4], row[5], r)
    return t if t > _NEAR else np.inf


@numba.njit(cache=True)
def _ray_disk(
    dx: float,
    dy: float,
    dz: float,
    cx: float,
    cy: float,
    cz: float,
    nx: float,
    ny: float,
    nz: float,
    r: float,
) -> float:  # pragma: no cover - compiled
    denom = dx * nx + dy * ny + dz * nz
    if abs(denom) < 1e-15:
        return np.inf
    t = (cx * nx + cy * ny + cz * nz) / denom
    if t <= _NEAR:
        return np.inf
    ex, ey, ez = t * dx - cx, t * dy - cy, t * dz - cz
    return t if ex * ex + ey * ey + ez * ez <= r * r else np.inf


@numba.njit(cache=True)
def _ray_cylinder(dx: float, dy: float, dz: float, row: FloatArray) -> float:  # pragma: no cover
    t = _ray_cylinder_side(dx, dy, dz, row)
    wx, wy, wz = row[3] - row[0], row[4] - row[1], row[5] - row[2]
    n = math.sqrt(wx * wx + wy * wy + wz * wz)
    if n > 0.0:
        wx, wy, wz = wx / n, wy / n, wz / n
        t = min(t, _ray_disk(dx, dy, dz, row[0], row[1], row[2], wx, wy, wz, row[6]))
        t = min(t, _ray_disk(dx, dy, dz, row[3], row[4], row[5], wx, wy, wz, row[6]))
    return t


@numba.njit(cache=True)
def _ray_box(dx: float, dy: float, dz: float, row: FloatArray) -> float:  # pragma: no cover
    # Slabs in the box frame: origin o' = R^T (0 - c), direction d' = R^T d.
    t_near = -np.inf
    t_far = np.inf
    for k in range(3):
        ax, ay, az = row[3 + k], row[6 + k], row[9 + k]  # column k of R: the box's k-th axis
        o = -(row[0] * ax + row[1] * ay + row[2] * az)
        d = dx * ax + dy * ay + dz * az
        h = row[12 + k]
        if abs(d) < 1e-15:
            if o < -h or o > h:
                return np.inf
            continue
        t1 = (-h - o) / d
        t2 = (h - o) / d
        if t1 > t2:
            t1, t2 = t2, t1
        t_near = max(t_near, t1)
        t_far = min(t_far, t2)
        if t_near > t_far:
            return np.inf
    return t_near if t_near > _NEAR else np.inf


@numba.njit(cache=True)
def _ray_plane(dx: float, dy: float, dz: float, row: FloatArray) -> float:  # pragma: no cover
    denom = dx * row[3] + dy * row[4] + dz * row[5]
    if abs(denom) < 1e-15:
        return np.inf
    t = (row[0] * row[3] + row[1] * row[4] + row[2] * row[5]) / denom
    return t if t > _NEAR else np.inf


# --- windows -------------------------------------------------------------------------------------


@numba.njit(cache=True)
def _window(
    lo: FloatArray, hi: FloatArray, fx: float, fy: float, cx: float, cy: float, w: int, h: int
) -> tuple[int, int, int, int]:  # pragma: no cover - compiled
    """Pixel window [u0, u1) x [v0, v1) covering the projection of the box [lo, hi] (camera frame).

    The projection of a convex set lies in the hull of its bounding box's projected corners when
    every corner is in front of the camera; otherwise the whole image is the window.
    """
    if lo[2] <= _NEAR:
        return 0, w, 0, h
    umin, umax, vmin, vmax = np.inf, -np.inf, np.inf, -np.inf
    for i in range(8):
        x = lo[0] if i & 1 == 0 else hi[0]
        y = lo[1] if i & 2 == 0 else hi[1]
        z = lo[2] if i & 4 == 0 else hi[2]
        u = fx * x / z + cx
        v = fy * y / z + cy
        umin, umax = min(umin, u), max(umax, u)
        vmin, vmax = min(vmin, v), max(vmax, v)
    u0 = max(math.floor(umin), 0)
    u1 = min(math.ceil(umax) + 1, w)
    v0 = max(math.floor(vmin), 0)
    v1 = min(math.ceil(vmax) + 1, h)
    return u0, u1, v0, v1


@numba.njit(cache=True)
def _sphere_window(
    X: float,
    Y: float,
    Z: float,
    r: float,
    fx: float,
    fy: float,
    cx: float,
    cy: float,
    w: int,
    h: int,
) -> tuple[int, int, int, int]:  # pragma: no cover - compiled
    """The exact pixel window of a ball's projection (camera frame), the whole image if the ball
    reaches behind the camera.

    Image column u is the plane x = k z, k = (u - c_x) / f_x; it touches the ball where
    (X - k Z)^2 = r^2 (1 + k^2), so k = (X Z +- r sqrt(X^2 + Z^2 - r^2)) / (Z^2 - r^2); rows alike.
    """
    if Z - r <= _NEAR:
        return 0, w, 0, h
    denom = Z * Z - r * r
    ru = r * math.sqrt(X * X + Z * Z - r * r)
    rv = r * math.sqrt(Y * Y + Z * Z - r * r)
    u0 = max(math.floor(fx * (X * Z - ru) / denom + cx), 0)
    u1 = min(math.ceil(fx * (X * Z + ru) / denom + cx) + 1, w)
    v0 = max(math.floor(fy * (Y * Z - rv) / denom + cy), 0)
    v1 = min(math.ceil(fy * (Y * Z + rv) / denom + cy) + 1, h)
    return u0, u1, v0, v1


@numba.njit(cache=True)
def _capsule_window(
    row: FloatArray, fx: float, fy: float, cx: float, cy: float, w: int, h: int
) -> tuple[int, int, int, int]:  # pragma: no cover - compiled
    """A capsule is the convex hull of its end balls: its window is the union of theirs."""
    a0, a1, a2, a3 = _sphere_window(row[0], row[1], row[2], row[6], fx, fy, cx, cy, w, h)
    b0, b1, b2, b3 = _sphere_window(row[3], row[4], row[5], row[6], fx, fy, cx, cy, w, h)
    return min(a0, b0), max(a1, b1), min(a2, b2), max(a3, b3)


@numba.njit(cache=True)
def _bounds(kind: int, row: FloatArray, lo: FloatArray, hi: FloatArray) -> None:  # pragma: no cover
    """Axis-aligned bounds (camera frame) of a sphere (0), capsule or cylinder (1), box (3)."""
    if kind == 0:
        for k in range(3):
            lo[k] = row[k] - row[3]
            hi[k] = row[k] + row[3]
    elif kind == 1:
        for k in range(3):
            lo[k] = min(row[k], row[3 + k]) - row[6]
            hi[k] = max(row[k], row[3 + k]) + row[6]
    else:
        for k in range(3):  # half extent of the oriented box along camera axis k
            e = (
                abs(row[3 + 3 * k]) * row[12]
                + abs(row[4 + 3 * k]) * row[13]
                + abs(row[5 + 3 * k]) * row[14]
            )
            lo[k] = row[k] - e
            hi[k] = row[k] + e


@numba.njit(cache=True)
def _render_kind(
    kind: int,
    rows: FloatArray,
    row_labels: IntArray,
    depth: FloatArray,
    labels: IntArray,
    fx: float,
    fy: float,
    cx: float,
    cy: float,
) -> None:  # pragma: no cover - compiled
    """Cast every pixel of each primitive's window (kinds: 0 sphere, 1 capsule, 2 cylinder,
    3 box, 4 plane) and keep the nearest hits."""
    h, w = depth.shape
    lo = np.empty(3)
    hi = np.empty(3)
    for i in range(rows.shape[0]):
        row = rows[i]
        if kind == 4:
            u0, u1, v0, v1 = 0, w, 0, h
        elif kind == 0:
            u0, u1, v0, v1 = _sphere_window(row[0], row[1], row[2], row[3], fx, fy, cx, cy, w, h)
        else:
            _bounds(1 if kind == 2 else kind, row, lo, hi)
            u0, u1, v0, v1 = _window(lo, hi, fx, fy, cx, cy, w, h)
        label = row_labels[i]
        for v in range(v0, v1):
            dy = (v - cy) / fy
            for u in range(u0, u1):
                dx = (u - cx) / fx
                if kind == 0:
                    t = _ray_sphere(dx, dy, 1.0, row[0], row[1], row[2], row[3])
                elif kind == 1:
                    t = _ray_capsule(dx, dy, 1.0, row)
                elif kind == 2:
                    t = _ray_cylinder(dx, dy, 1.0, row)
                elif kind == 3:
                    t = _ray_box(dx, dy, 1.0, row)
                else:
                    t = _ray_plane(dx, dy, 1.0, row)
                if t < depth[v, u]:
                    depth[v, u] = t
                    labels[v, u] = label


@numba.njit(cache=True, error_model="numpy")
def _render_capsules(
    rows: FloatArray,
    row_labels: IntArray,
    depth: FloatArray,
    labels: IntArray,
    fx: float,
    fy: float,
    cx: float,
    cy: float,
    with_labels: bool,
) -> None:  # pragma: no cover - compiled
    """`_render_kind` for capsules (the labels untouched without `with_labels`): the maths of
    `_ray_capsule` with every per-capsule constant taken out of the pixel loop, and without
    branches in it. Each row's hits are computed into a buffer, several pixels at a time in the
    processor's vector registers, then merged into the image. (The "numpy" error model lets the
    divisions vectorise: a division by zero gives inf or NaN instead of raising. dd >= 1; A is
    zero only for a ray along the axis, and such rays are redone by the general routine after
    the row.)"""
    h, w = depth.shape
    inv_fx, inv_fy = 1.0 / fx, 1.0 / fy
    hits = np.empty(w)
    for i in range(rows.shape[0]):
        row = rows[i]
        u0, u1, v0, v1 = _capsule_window(row, fx, fy, cx, cy, w, h)
        ax, ay, az, bx, by, bz, r = row[0], row[1], row[2], row[3], row[4], row[5], row[6]
        wx, wy, wz = bx - ax, by - ay, bz - az
        ww = wx * wx + wy * wy + wz * wz
        label = row_labels[i]
        if ww <= 1e-18:  # a ball
            for v in range(v0, v1):
                dy = (v - cy) * inv_fy
                for u in range(u0, u1):
                    t = _ray_sphere((u - cx) * inv_fx, dy, 1.0, ax, ay, az, r)
                    if t < depth[v, u]:
                        depth[v, u] = t
                        if with_labels:
                            labels[v, u] = label
            continue
        inv_ww = 1.0 / ww
        aw = ax * wx + ay * wy + az * wz
        qx, qy, qz = -ax + aw * inv_ww * wx, -ay + aw * inv_ww * wy, -az + aw * inv_ww * wz
        C = qx * qx + qy * qy + qz * qz - r * r
        ca = ax * ax + ay * ay + az * az - r * r
        cb = bx * bx + by * by + bz * bz - r * r
        for v in range(v0, v1):
            dy = (v - cy) * inv_fy
            axial = False
            for u in range(u0, u1):
                dx = (u - cx) * inv_fx
                dd = dx * dx + dy * dy + 1.0
                dw = dx * wx + dy * wy + wz
                A = dd - dw * dw * inv_ww
                B = dx * qx + dy * qy + qz
                disc = B * B - A * C  # < 0: the ray misses the infinite cylinder
                t = (-B - math.sqrt(max(disc, 0.0))) / A
                s = (t * dw - aw) * inv_ww  # outside [0, 1]: only the ball at that end
                beyond_a = s < 0.0
                bs = (dx * ax + dy * ay + az) if beyond_a else (dx * bx + dy * by + bz)
                ds = bs * bs - dd * (ca if beyond_a else cb)
                ts = (bs - math.sqrt(max(ds, 0.0))) / dd
                t = t if (s >= 0.0) & (s <= 1.0) else (ts if ds >= 0.0 else np.inf)
                hits[u] = t if (disc >= 0.0) & (t > _NEAR) else np.inf
                axial |= A <= 1e-18
            if axial:  # rare: the general routine for the rays along the axis
                for u in range(u0, u1):
                    dx = (u - cx) * inv_fx
                    dw = dx * wx + dy * wy + wz
                    if dx * dx + dy * dy + 1.0 - dw * dw * inv_ww <= 1e-18:
                        hits[u] = _ray_capsule(dx, dy, 1.0, row)
            if with_labels:
                for u in range(u0, u1):
                    t = hits[u]
                    if t < depth[v, u]:
                        depth[v, u] = t
                        labels[v, u] = label
            else:
                for u in range(u0, u1):
                    depth[v, u] = min(depth[v, u], hits[u])


def render_depth(
    camera: Camera,
    primitives: Primitives,
    *,
    background: tuple[FloatArray, IntArray] | None = None,
) -> tuple[FloatArray, IntArray]:
    """(depth [m], labels) of the primitives (world frame) seen by the camera.

    depth is float64 with inf where no primitive is hit; labels holds the hit primitive's label
    (-1 where none). `background` is an earlier (depth, labels) to draw over, e.g. the static
    part of a scene rendered once.
    """
    k = camera.intrinsics
    if background is None:
        depth = np.full((k.height, k.width), NO_HIT)
        labels = np.full((k.height, k.width), -1, dtype=np.int32)
    else:
        depth, labels = background[0].copy(), background[1].copy()
    render_depth_into(depth, labels, camera, primitives)
    return depth, labels


def render_depth_into(
    depth: FloatArray, labels: IntArray, camera: Camera, primitives: Primitives
) -> tuple[int, int, int, int]:
    """Draw the primitives (world frame) into existing buffers, z-buffered; returns the window
    [u0, u1) x [v0, v1) they can have touched (empty when none), so that a caller reusing the
    buffers over a background resets just that."""
    k = camera.intrinsics
    p = primitives.transformed(camera.T_camera_world)
    window = (k.width, 0, k.height, 0)
    for kind, rows, row_labels in (
        (0, p.spheres, p.sphere_labels),
        (1, p.capsules, p.capsule_labels),
        (2, p.cylinders, p.cylinder_labels),
        (3, p.boxes, p.box_labels),
        (4, p.planes, p.plane_labels),
    ):
        if not len(rows):
            continue
        if kind == 1:
            _render_capsules(rows, row_labels, depth, labels, k.fx, k.fy, k.cx, k.cy, True)
        else:
            _render_kind(kind, rows, row_labels, depth, labels, k.fx, k.fy, k.cx, k.cy)
        u0, u1, v0, v1 = _kind_window(kind, rows, k.fx, k.fy, k.cx, k.cy, k.width, k.height)
        window = (min(window[0], u0), max(window[1], u1), min(window[2], v0), max(window[3], v1))
    return window


@numba.njit(cache=True)
def _kind_window(
    kind: int, rows: FloatArray, fx: float, fy: float, cx: float, cy: float, w: int, h: int
) -> tuple[int, int, int, int]:  # pragma: no cover - compiled
    """The union of the windows `_render_kind` and `_render_capsules` cast for these rows."""
    lo = np.empty(3)
    hi = np.empty(3)
    u0, u1, v0, v1 = w, 0, h, 0
    for i in range(rows.shape[0]):
        row = rows[i]
        if kind == 4:
            a0, a1, a2, a3 = 0, w, 0, h
        elif kind == 0:
            a0, a1, a2, a3 = _sphere_window(row[0], row[1], row[2], row[3], fx, fy, cx, cy, w, h)
        elif kind == 1:
            a0, a1, a2, a3 = _capsule_window(row, fx, fy, cx, cy, w, h)
        else:
            _bounds(1 if kind == 2 else kind, row, lo, hi)
            a0, a1, a2, a3 = _window(lo, hi, fx, fy, cx, cy, w, h)
        u0, u1, v0, v1 = min(u0, a0), max(u1, a1), min(v0, a2), max(v1, a3)
    return u0, u1, v0, v1


@numba.njit(cache=True)
def capsules_window(
    rows: FloatArray, fx: float, fy: float, cx: float, cy: float, w: int, h: int
) -> tuple[int, int, int, int]:  # pragma: no cover - compiled
    """The union of the capsules' windows (camera frame): [u0, u1) x [v0, v1), empty if none."""
    u0, u1, v0, v1 = w, 0, h, 0
    for i in range(rows.shape[0]):
        a0, a1, a2, a3 = _capsule_window(rows[i], fx, fy, cx, cy, w, h)
        u0, u1, v0, v1 = min(u0, a0), max(u1, a1), min(v0, a2), max(v1, a3)
    return u0, u1, v0, v1


@numba.njit(cache=True)
def draw_capsules_depth(
    rows: FloatArray, depth: FloatArray, fx: float, fy: float, cx: float, cy: float
) -> tuple[int, int, int, int]:  # pragma: no cover - compiled
    """Compiled callers' `render_capsules_into` for depth alone: capsules in the camera frame
    (rows a, b, radius) drawn into `depth`, z-buffered; returns the window they can have
    touched."""
    h, w = depth.shape
    no_labels = np.empty((1, 1), dtype=np.int32)
    row_labels = np.zeros(rows.shape[0], dtype=np.int32)
    _render_capsules(rows, row_labels, depth, no_labels, fx, fy, cx, cy, False)
    return capsules_window(rows, fx, fy, cx, cy, w, h)


def render_capsules_into(
    depth: FloatArray,
    labels: IntArray | None,
    camera: Camera,
    capsules_world: FloatArray,
    label: int,
) -> tuple[int, int, int, int]:
    """Draw capsules (world frame, rows a, b, radius) into existing buffers, z-buffered (the
    depth alone when `labels` is None); returns the window they can have touched, so a caller
    reusing the buffers can reset just that."""
    k = camera.intrinsics
    T = camera.T_camera_world
    rows = np.empty_like(capsules_world, dtype=np.float64)
    rows[:, 0:3] = capsules_world[:, 0:3] @ T[:3, :3].T + T[:3, 3]
    rows[:, 3:6] = capsules_world[:, 3:6] @ T[:3, :3].T + T[:3, 3]
    rows[:, 6] = capsules_world[:, 6]
    _render_capsules(
        rows, np.full(len(rows), label, dtype=np.int32), depth,
        _NO_LABELS if labels is None else labels, k.fx, k.fy, k.cx, k.cy, labels is not None,
    )  # fmt: skip
    return capsules_window(rows, k.fx, k.fy, k.cx, k.cy, k.width, k.height)


def _reference_hit(kind: int, d: tuple[float, float, float], r: FloatArray) -> float:
    """One ray against one primitive, for the reference renderer (the compiled routines, called
    as plain Python; capsules as the union of the finite cylinder's side and the two end balls,
    not the fast path's shortcut)."""
    sphere: Any = _ray_sphere
    if kind == 0:
        return float(sphere(*d, r[0], r[1], r[2], r[3]))
    if kind == 1:
        side: Any = _ray_cylinder_side
        return float(
            min(side(*d, r), sphere(*d, r[0], r[1], r[2], r[6]), sphere(*d, r[3], r[4], r[5], r[6]))
        )
    routine: Any = (_ray_cylinder, _ray_box, _ray_plane)[kind - 2]
    return float(routine(*d, r))


def render_depth_reference(camera: Camera, primitives: Primitives) -> tuple[FloatArray, IntArray]:
    """`render_depth` the slow, obvious way: every pixel against every primitive, no windows."""
    k = camera.intrinsics
    p = primitives.transformed(camera.T_camera_world)
    kinds = [
        (0, p.spheres, p.sphere_labels),
        (1, p.capsules, p.capsule_labels),
        (2, p.cylinders, p.cylinder_labels),
        (3, p.boxes, p.box_labels),
        (4, p.planes, p.plane_labels),
    ]
    depth = np.full((k.height, k.width), NO_HIT)
    labels = np.full((k.height, k.width), -1, dtype=np.int32)
    for v in range(k.height):
        for u in range(k.width):
            d = ((u - k.cx) / k.fx, (v - k.cy) / k.fy, 1.0)
            for kind, rows, row_labels in kinds:
                for row, label in zip(rows, row_labels, strict=True):
                    t = _reference_hit(kind, d, row)
                    if t < depth[v, u]:
                        depth[v, u] = t
                        labels[v, u] = label
    return depth, labels
