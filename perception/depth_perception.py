"""One depth frame to a depth percept: self-filter, background, obstacles, distances, repulsion.

Per frame: the robot's grown depth image at the measured joint state, the obstacle image
(foreground, not the robot, no specks), the obstacle rows, then for every control point the
depth-space distance, nearest obstacle point, count within rho and repulsive vector (camera frame,
turned into the world frame), and the pivoted repulsive vector for moving obstacles.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from perception.background import BackgroundModel
from perception.camera import Camera, DepthFrame
from perception.depth_space import DepthSpaceParams, ObstacleRows, distances_fast
from perception.obstacle_velocity import PivotFilter
from perception.obstacles import ObstacleFinder
from perception.robot import RobotModel
from perception.selffilter import RobotSelfFilter, load_self_filter

FloatArray = np.ndarray
IntArray = np.ndarray


@dataclass(frozen=True, kw_only=True)
class DepthPerceptionConfig:
    space: DepthSpaceParams = field(default_factory=DepthSpaceParams)
    margin_m: float = 0.04  # [m] self-filter growth
    margin_px: float = 2.0  # [px] self-filter growth
    min_blob_px: int = 30  # [px] smaller obstacle specks are noise
    no_reading: str = "ignore"  # or "occupied"
    dV_R_max: float = 1.0  # [m/s^2] pivot method
    pivot_c: float = 6.0  # [-] pivot method
    pivot_smoothing_s: float = 0.1  # [s]


@dataclass(frozen=True, kw_only=True)
class DepthPercept:
    """What one depth frame says about the obstacles around each control point (rows), in W."""

    t: float  # [s] of the frame
    distance: FloatArray  # [m] (n,) depth-space distance less the point's radius; inf: none near
    nearest: FloatArray  # [m] (n, 3) nearest obstacle point in W (NaN when none)
    count: IntArray  # (n,) obstacle points within rho
    repulsive: FloatArray  # [m/s] (n, 3) repulsive vector in W
    repulsive_pivot: FloatArray  # [m/s] (n, 3) the same, turned by the pivot method
    # The obstacle pixels (`.to_image()` to draw them): with a hand left out (`update`'s
    # `allowed`), those that count for the points it is left out for (the tool links' ones)
    obstacle_pixels: int  # how many
    obstacles: ObstacleRows = field(repr=False)
    camera: Camera = field(repr=False)
    space: DepthSpaceParams = field(repr=False)

    def distance_of(self, points_world: FloatArray, radii: FloatArray) -> FloatArray:
        """[m] depth-space distances of other points (W) to this frame's obstacles, less radii.

        For a behaviour's own points of interest, e.g. a goal it is about to move to; with a hand
        left out, to the obstacles as the tool links' points see them.
        """
        k = self.camera.intrinsics
        result = distances_fast(
            self.obstacles, (k.width, k.height), self.camera.to_camera(np.atleast_2d(points_world)),
            np.asarray(radii, dtype=float), fx=k.fx, fy=k.fy, cx=k.cx, cy=k.cy, params=self.space,
        )  # fmt: skip
        return result.distance


def load_kernels() -> None:
    """Load the compiled kernels a depth frame runs through, on a one-row image with one
    obstacle pixel, so that the first frame's tick is not the slow one."""
    finder = ObstacleFinder(width=8, height=1, min_blob_px=1)
    depth = np.full((1, 8), 1.0, dtype=np.float32)
    background = np.full((1, 8), 2.0, dtype=np.float32)
    robot = np.full((1, 8), np.inf)
    rows = finder.find(depth, background_threshold=background, robot_depth=robot)
    point, radius = np.array([[0.0, 0.0, 1.0]]), np.array([0.1])
    distances_fast(
        rows, (8, 1), point, radius, fx=1.0, fy=1.0, cx=0.0, cy=0.0, params=DepthSpaceParams()
    )
    rows.without_spheres(point, radius, fx=1.0, fy=1.0, cx=0.0, cy=0.0)
    PivotFilter(1).update(0.0, np.zeros((1, 3)))
    load_self_filter()


class DepthPerception:
    def __init__(
        self,
        *,
        camera: Camera,
        robot: RobotModel,
        background: BackgroundModel,
        config: DepthPerceptionConfig | None = None,
    ) -> None:
        self.camera = camera
        self.robot = robot
        self.background = background
        self.config = config or DepthPerceptionConfig()
        self.self_filter = RobotSelfFilter(
            camera=camera,
            robot=robot,
            margin_m=self.config.margin_m,
            margin_px=self.config.margin_px,
        )
        self.pivot = PivotFilter(
            len(robot.control_points),
            dV_R_max=self.config.dV_R_max,
            c=self.config.pivot_c,
            smoothing_s=self.config.pivot_smoothing_s,
        )
        self.radii = np.array(robot.control_point_radius)
        k = camera.intrinsics
        self.finder = ObstacleFinder(
            width=k.width, height=k.height, min_blob_px=self.config.min_blob_px,
            no_reading=self.config.no_reading, near_range_m=k.min_range_m,
        )  # fmt: skip

    def obstacles(self, frame: DepthFrame, q: FloatArray) -> ObstacleRows:
        """The frame's obstacle pixels for the robot at joint state q."""
        robot = self.self_filter.robot_depth(q)
        return self.finder.find(
            frame.depth,
            background_threshold=self.background.threshold,
            robot_depth=robot,
            robot_window=self.self_filter.window,
        )

    def update(
        self,
        frame: DepthFrame,
        q: FloatArray,
        *,
        allowed: tuple[FloatArray, float] | None = None,  # ([m] (k, 3) centres in W, [m] radius)
        allowed_points: IntArray | None = None,
    ) -> DepthPercept:
        """The percept of a frame for the robot at joint state q. The obstacle pixels inside the
        `allowed` balls (the collaborating hand and forearm, when contact is allowed) do not
        count for the control points `allowed_points` (indices; all when None): the rest of the
        robot still keeps away from that hand and forearm. The percept's `obstacles` are the
        pixels that count for those points."""
        k = self.camera.intrinsics
        rows = self.obstacles(frame, q)
        points = self.camera.to_camera(self.robot.control_point_positions(q))
        size, space = (k.width, k.height), self.config.space
        everything = rows
        if allowed is not None:
            centres = self.camera.to_camera(np.atleast_2d(np.asarray(allowed[0], dtype=float)))
            radii = np.full(len(centres), allowed[1])
            rows = rows.without_spheres(centres, radii, fx=k.fx, fy=k.fy, cx=k.cx, cy=k.cy)
        result = distances_fast(
            rows, size, points, self.radii, fx=k.fx, fy=k.fy, cx=k.cx, cy=k.cy, params=space
        )
        if allowed is not None and allowed_points is not None:
            others = np.setdiff1d(np.arange(len(points)), allowed_points)
            if len(others):
                seen = distances_fast(
                    everything, size, points[others], self.radii[others],
                    fx=k.fx, fy=k.fy, cx=k.cx, cy=k.cy, params=space,
                )  # fmt: skip
                result.distance[others] = seen.distance
                result.nearest[others] = seen.nearest
                result.count[others] = seen.count
                result.repulsive[others] = seen.repulsive
        R = self.camera.T_world_camera[:3, :3]
        nearest = result.nearest @ R.T + self.camera.T_world_camera[:3, 3]
        repulsive = result.repulsive @ R.T
        return DepthPercept(
            t=frame.t,
            distance=result.distance,
            nearest=nearest,
            count=result.count,
            repulsive=repulsive,
            repulsive_pivot=self.pivot.update(frame.t, repulsive),
            obstacle_pixels=len(rows.columns),
            obstacles=rows,
            camera=self.camera,
            space=self.config.space,
        )
