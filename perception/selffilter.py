"""The robot self-filter: the robot's own depth image, so that it is not its own obstacle.

The robot's collision capsules at the measured joint state are rendered into the camera, each
grown by `margin_m` plus `margin_px` pixels' worth at its depth (the dilation in metres and in
pixels). A pixel whose reading is at or behind that grown surface is the robot or hidden by it.
The image buffers are kept between frames and only the window the robot covered is reset; one
compiled call grows, transforms and draws the capsules (`_draw_grown`).
"""

from __future__ import annotations

import numba
import numpy as np

from perception.camera import Camera
from perception.render import draw_capsules_depth
from perception.robot import RobotModel

FloatArray = np.ndarray
BoolArray = np.ndarray


class RobotSelfFilter:
    def __init__(
        self,
        *,
        camera: Camera,
        robot: RobotModel,
        margin_m: float = 0.04,  # [m] the capsules grow by this
        margin_px: float = 2.0,  # [px] and by this many pixels at their depth
    ) -> None:
        self.camera = camera
        self.robot = robot
        self.margin_m = margin_m
        self.margin_px = margin_px
        k = camera.intrinsics
        self._depth = np.full((k.height, k.width), np.inf)
        self._window = (0, 0, 0, 0)
        self._rows = np.empty((len(robot.capsule_radius), 7))  # the grown capsules in C

    def grown_capsules(self, q: FloatArray) -> FloatArray:
        """(n, 7) the robot's capsules in W at joint state q, radii grown by the margins."""
        caps = self.robot.capsules_world(q)
        depth_of = self.camera.to_camera((caps.a + caps.b) / 2)[:, 2]
        grow = (
            self.margin_m + self.margin_px * np.maximum(depth_of, 0.0) / self.camera.intrinsics.fx
        )
        return np.concatenate([caps.a, caps.b, (caps.radius + grow)[:, None]], axis=1)

    def robot_depth(self, q: FloatArray) -> FloatArray:
        """[m] depth of the grown robot surface at joint state q, inf where the robot is not.

        The array is the filter's own buffer: valid until the next call.
        """
        caps = self.robot.capsules_world(q)
        k = self.camera.intrinsics
        self._window = _draw_grown(
            caps.a, caps.b, np.asarray(caps.radius, dtype=np.float64),
            self.camera.T_camera_world, self.margin_m, self.margin_px,
            k.fx, k.fy, k.cx, k.cy, self._depth, self._window, self._rows,
        )  # fmt: skip
        return self._depth

    @property
    def window(self) -> tuple[int, int, int, int]:
        """[u0, u1) x [v0, v1): the last `robot_depth` is inf outside it."""
        return self._window

    def mask(self, depth: FloatArray, q: FloatArray) -> BoolArray:
        """Pixels that are the robot or lie behind it."""
        with np.errstate(invalid="ignore"):
            return np.asarray(depth >= self.robot_depth(q))


def load_self_filter() -> None:
    """Compile `_draw_grown` for the arrays a frame passes it: the capsules' ends as
    RobotModel.capsules_world gives them (views into one array) and the camera's pose as Camera
    keeps it (read-only); numba compiles one version per layout."""
    ends = np.zeros((2, 2, 3))
    pose = np.eye(4)
    pose.setflags(write=False)
    _draw_grown(
        ends[:, 0], ends[:, 1], np.zeros(2), pose, 0.0, 0.0, 1.0, 1.0, 0.0, 0.0,
        np.full((1, 8), np.inf), (0, 0, 0, 0), np.empty((2, 7)),
    )  # fmt: skip


@numba.njit(cache=True)
def _draw_grown(
    a: FloatArray,
    b: FloatArray,
    radius: FloatArray,
    T_camera_world: FloatArray,
    margin_m: float,
    margin_px: float,
    fx: float,
    fy: float,
    cx: float,
    cy: float,
    depth: FloatArray,
    window: tuple[int, int, int, int],
    rows: FloatArray,
) -> tuple[int, int, int, int]:  # pragma: no cover - compiled
    """`RobotSelfFilter.robot_depth` in one call: the last window reset to inf, the capsules
    (ends a, b in W, radii) in the camera frame, grown as `grown_capsules` grows them, drawn;
    returns the window drawn."""
    u0, u1, v0, v1 = window
    depth[v0:v1, u0:u1] = np.inf
    R, t = T_camera_world[:3, :3], T_camera_world[:3, 3]
    for i in range(a.shape[0]):
        for k in range(3):
            rows[i, k] = R[k, 0] * a[i, 0] + R[k, 1] * a[i, 1] + R[k, 2] * a[i, 2] + t[k]
            rows[i, 3 + k] = R[k, 0] * b[i, 0] + R[k, 1] * b[i, 1] + R[k, 2] * b[i, 2] + t[k]
        middle_z = 0.5 * (rows[i, 2] + rows[i, 5])
        rows[i, 6] = radius[i] + margin_m + margin_px * max(middle_z, 0.0) / fx
    return draw_capsules_depth(rows, depth, fx, fy, cx, cy)
