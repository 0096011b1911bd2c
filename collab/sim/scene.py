"""The static cell: the table the robot stands on, its legs, the floor and the back wall."""

from __future__ import annotations

import numpy as np

from collab.sim.settings import CameraConfig, SceneConfig
from perception.camera import Camera, Intrinsics, look_at
from perception.geometry import Primitives

#: Labels of the objects in rendered images and ground truth.
ROBOT, PERSON, TABLE, FLOOR, WALL = 1, 2, 3, 4, 5
LABEL_NAMES = {ROBOT: "robot", PERSON: "person", TABLE: "table", FLOOR: "floor", WALL: "wall"}

TABLE_TOP_THICKNESS_M = 0.04  # [m]
TABLE_LEG_RADIUS_M = 0.03  # [m]


def static_scene(config: SceneConfig) -> Primitives:
    """The cell without the robot and the person, in W (robot base at the origin, z up)."""
    (x0, y0), (x1, y1) = config.table_min_m, config.table_max_m
    floor_z = -config.table_height_m
    top = np.array([(x0 + x1) / 2, (y0 + y1) / 2, -TABLE_TOP_THICKNESS_M / 2])
    half = np.array([(x1 - x0) / 2, (y1 - y0) / 2, TABLE_TOP_THICKNESS_M / 2])
    inset = 0.06  # [m] legs in from the corners
    legs = [
        (
            np.array([x, y, -TABLE_TOP_THICKNESS_M]),
            np.array([x, y, floor_z]),
            TABLE_LEG_RADIUS_M,
            TABLE,
        )
        for x in (x0 + inset, x1 - inset)
        for y in (y0 + inset, y1 - inset)
    ]
    return Primitives.build(
        boxes=[(top, np.eye(3), half, TABLE)],
        cylinders=legs,
        planes=[
            (np.array([0.0, 0.0, floor_z]), np.array([0.0, 0.0, 1.0]), FLOOR),
            (np.array([config.wall_x_m, 0.0, 0.0]), np.array([1.0, 0.0, 0.0]), WALL),
        ],
    )


def scene_camera(config: CameraConfig) -> Camera:
    intrinsics = Intrinsics(
        width=config.width,
        height=config.height,
        fx=config.focal_px,
        fy=config.focal_px,
        cx=(config.width - 1) / 2,
        cy=(config.height - 1) / 2,
        min_range_m=config.min_range_m,
        max_range_m=config.max_range_m,
    )
    T = look_at(np.array(config.position_m), np.array(config.target_m))
    return Camera(intrinsics=intrinsics, T_world_camera=T)
