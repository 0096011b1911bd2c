"""Standard scenes for benchmarks and accuracy checks."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from collab.config import SessionConfig, load_session_config
from collab.sim.body import body_capsules
from collab.sim.cell import SimulatedCell, build_cell
from collab.sim.motions import Pose, skeleton_of
from collab.sim.scene import static_scene
from perception.background import BackgroundModel
from perception.camera import DepthFrame
from perception.render import render_depth
from perception.robot import RobotModel

FloatArray = np.ndarray


@dataclass(frozen=True, kw_only=True)
class HandNearTool:
    """The default cell, the robot at its home pose, the person's right hand near the tool."""

    config: SessionConfig
    robot: RobotModel
    cell: SimulatedCell
    q: FloatArray  # [rad]
    background: BackgroundModel

    def frame(self, hand_m: FloatArray, *, t: float = 0.0) -> tuple[DepthFrame, FloatArray]:
        """A noisy frame with the right hand at `hand_m` (W), and the body's capsules."""
        pose = Pose(
            xy=(1.15, 0.05),
            yaw=math.pi,
            right=(float(hand_m[0]), float(hand_m[1]), float(hand_m[2])),
        )
        joints = skeleton_of(pose, height_m=1.75, floor_z=-self.config.scene.table_height_m)
        capsules = body_capsules(joints, 1.75)
        assert self.cell.camera is not None
        frame = self.cell.camera.capture(t, self.cell.moving_primitives((joints, capsules)))
        return frame, capsules

    def tool(self) -> FloatArray:
        return self.robot.tool_pose(self.q)[:3, 3]


def hand_near_tool(seed: int = 0) -> HandNearTool:
    config = load_session_config("coexistence")
    robot = RobotModel.default()
    q = np.radians(np.array(config.robot.q0_deg))
    cell = build_cell(config, nominal=robot, q0=q, rng=np.random.default_rng(seed))
    assert cell.camera is not None
    camera = cell.camera.camera
    ideal, _ = render_depth(camera, static_scene(config.scene))
    background = BackgroundModel.rendered(
        ideal, min_range_m=camera.intrinsics.min_range_m, max_range_m=camera.intrinsics.max_range_m
    )
    return HandNearTool(config=config, robot=robot, cell=cell, q=q, background=background)


def hand_positions(
    scene: HandNearTool, *, n: int, rng: np.random.Generator, reach_m: float = 0.35
) -> list[FloatArray]:
    """Hand positions around the tool, on its person side, within `reach_m` of it."""
    tool = scene.tool()
    out: list[FloatArray] = []
    while len(out) < n:
        offset = rng.uniform(-reach_m, reach_m, 3)
        offset[0] = abs(offset[0])  # the person is at +x
        if 0.06 < np.linalg.norm(offset) < reach_m:
            out.append(tool + offset)
    return out
