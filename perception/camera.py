"""The depth camera: pinhole intrinsics, pose, projection and back-projection, depth frames.

The camera frame C is the optical frame: z forward, x right, y down. A pixel (u, v) is the
ray through its centre, ((u - c_x) / f_x, (v - c_y) / f_y, 1) in C, so a depth is the point's z
in C. Depth images in memory are float32 metres with NaN for "no reading".
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

FloatArray = np.ndarray


@dataclass(frozen=True, kw_only=True)
class Intrinsics:
    """Pinhole intrinsics; the default is the Kinect v1 depth camera."""

    width: int = 640  # [px]
    height: int = 480  # [px]
    fx: float = 525.0  # [px]
    fy: float = 525.0  # [px]
    cx: float = 319.5  # [px] the centre of a 640-pixel row
    cy: float = 239.5  # [px]
    min_range_m: float = 0.5  # [m] nearer than this: no reading
    max_range_m: float = 4.5  # [m] farther than this: no reading

    def __post_init__(self) -> None:
        if self.width <= 0 or self.height <= 0 or self.fx <= 0 or self.fy <= 0:
            raise ValueError("camera width, height, fx and fy must be positive")
        if not 0 < self.min_range_m < self.max_range_m:
            raise ValueError("camera range needs 0 < min_range_m < max_range_m [m]")

    @property
    def K(self) -> FloatArray:
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])

    def scaled(self, factor: int) -> Intrinsics:
        """The intrinsics of the image subsampled by an integer factor (every factor-th pixel)."""
        return Intrinsics(
            width=self.width // factor,
            height=self.height // factor,
            fx=self.fx / factor,
            fy=self.fy / factor,
            cx=self.cx / factor,
            cy=self.cy / factor,
            min_range_m=self.min_range_m,
            max_range_m=self.max_range_m,
        )


@dataclass(frozen=True, kw_only=True)
class Camera:
    """Intrinsics and the pose `T_world_camera` (maps camera coordinates to world coordinates)."""

    intrinsics: Intrinsics
    T_world_camera: FloatArray  # 4x4

    def __post_init__(self) -> None:
        T_world_camera = np.array(self.T_world_camera, dtype=float)
        T_world_camera.setflags(write=False)
        R, p = T_world_camera[:3, :3], T_world_camera[:3, 3]
        T = np.eye(4)
        T[:3, :3] = R.T
        T[:3, 3] = -R.T @ p
        T.setflags(write=False)
        object.__setattr__(self, "T_world_camera", T_world_camera)
        object.__setattr__(self, "_T_camera_world", T)

    @property
    def T_camera_world(self) -> FloatArray:
        return self._T_camera_world  # type: ignore[no-any-return, attr-defined]

    def to_camera(self, points_world: FloatArray) -> FloatArray:
        """(n, 3) world points in the camera frame."""
        T = self.T_camera_world
        return np.asarray(points_world @ T[:3, :3].T + T[:3, 3])

    def project(self, points_world: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        """(u, v, depth) of (n, 3) world points; u, v in pixels (not rounded), depth in metres."""
        pc = self.to_camera(np.atleast_2d(points_world))
        k = self.intrinsics
        z = pc[:, 2]
        with np.errstate(divide="ignore", invalid="ignore"):
            u = k.fx * pc[:, 0] / z + k.cx
            v = k.fy * pc[:, 1] / z + k.cy
        return u, v, z

    def back_project(self, u: FloatArray, v: FloatArray, depth: FloatArray) -> FloatArray:
        """(n, 3) world points of pixels (u, v) at the given depths [m]."""
        k = self.intrinsics
        z = np.asarray(depth, dtype=float)
        pc = np.stack(
            [(np.asarray(u) - k.cx) / k.fx * z, (np.asarray(v) - k.cy) / k.fy * z, z], axis=-1
        )
        T = self.T_world_camera
        return np.asarray(pc @ T[:3, :3].T + T[:3, 3])

    def point_cloud(self, depth: FloatArray) -> FloatArray:
        """(n, 3) world points of every pixel with a reading (NaN pixels are left out)."""
        v, u = np.nonzero(np.isfinite(depth))
        return self.back_project(u.astype(float), v.astype(float), depth[v, u])

    def in_range(self, depth: FloatArray) -> FloatArray:
        """Where a depth is a reading the camera could give (finite and within range)."""
        k = self.intrinsics
        with np.errstate(invalid="ignore"):
            return np.asarray(
                np.isfinite(depth) & (depth >= k.min_range_m) & (depth <= k.max_range_m)
            )


def look_at(
    eye: FloatArray, target: FloatArray, up: tuple[float, float, float] = (0.0, 0.0, 1.0)
) -> FloatArray:
    """T_world_camera of an optical-frame camera at `eye` looking at `target`, `up` upwards."""
    eye, target = np.asarray(eye, dtype=float), np.asarray(target, dtype=float)
    z = target - eye
    z /= np.linalg.norm(z)
    x = np.cross(z, np.asarray(up, dtype=float))
    if np.linalg.norm(x) < 1e-9:
        raise ValueError("look_at: the viewing direction is parallel to up")
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    T = np.eye(4)
    T[:3, :3] = np.stack([x, y, z], axis=1)
    T[:3, 3] = eye
    return T


@dataclass(frozen=True, kw_only=True)
class DepthFrame:
    """One depth image from the camera, with when it was taken."""

    t: float  # [s]
    depth: FloatArray  # [m] (height, width) float32, NaN for no reading
    camera: Camera
