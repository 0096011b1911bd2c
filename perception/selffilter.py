"""The robot self-filter: the robot's own depth image, so that it is not its own obstacle.

The robot's collision capsules at the measured joint state are rendered into the camera, each
grown by `margin_m` plus `margin_px` pixels' worth at its depth (the dilation in metres and in
pixels). A pixel whose reading is at or behind that grown surface is the robot or hidden by it.
The image buffers are kept between frames and only the window the robot covered is reset.
"""

from __future__ import annotations

import numpy as np

from perception.camera import Camera
from perception.render import render_capsules_into
from perception.robot import RobotModel

FloatArray = np.ndarray
BoolArray = np.ndarray

ROBOT_LABEL = 1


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
        u0, u1, v0, v1 = self._window
        self._depth[v0:v1, u0:u1] = np.inf
        self._window = self.draw_into(self._depth, q)
        return self._depth

    @property
    def window(self) -> tuple[int, int, int, int]:
        """[u0, u1) x [v0, v1): the last `robot_depth` is inf outside it."""
        return self._window

    def draw_into(self, depth: FloatArray, q: FloatArray) -> tuple[int, int, int, int]:
        """Draw the grown robot into a depth buffer (z-buffered: each pixel keeps the nearer);
        returns the window [u0, u1) x [v0, v1) it may have changed."""
        return render_capsules_into(depth, None, self.camera, self.grown_capsules(q), ROBOT_LABEL)

    def mask(self, depth: FloatArray, q: FloatArray) -> BoolArray:
        """Pixels that are the robot or lie behind it."""
        with np.errstate(invalid="ignore"):
            return np.asarray(depth >= self.robot_depth(q))
