"""The perception the session runs on each observation: depth space so far."""

from __future__ import annotations

import numpy as np

from collab.config import PerceptionConfig
from collab.sources import Observation
from perception.background import BackgroundModel
from perception.camera import Camera, DepthFrame
from perception.depth_perception import DepthPercept, DepthPerception, DepthPerceptionConfig
from perception.depth_space import DepthSpaceParams
from perception.robot import RobotModel
from perception.selffilter import RobotSelfFilter

FloatArray = np.ndarray


def depth_perception_config(config: PerceptionConfig) -> DepthPerceptionConfig:
    return DepthPerceptionConfig(
        space=DepthSpaceParams(
            rho_m=config.rho_m,
            alpha=config.alpha,
            v_max_m_s=config.v_max_m_s,
            frustum=config.frustum,
        ),
        margin_m=config.margin_m,
        margin_px=config.margin_px,
        min_blob_px=config.min_blob_px,
        no_reading=config.no_reading,
        dV_R_max=config.dV_R_max,
        pivot_c=config.pivot_c,
    )


class PerceptionStack:
    """Holds the latest percepts; `update` once a tick with the tick's observation.

    The depth pipeline starts with the first frame: with a given background at once, or, with
    `background = "learned"`, after `learn_s` of frames (the robot's own pixels left out).
    """

    def __init__(
        self,
        *,
        robot: RobotModel,
        config: PerceptionConfig,
        background: BackgroundModel | None = None,
    ) -> None:
        self.robot = robot
        self.config = config
        self.background = background
        self.depth_perception: DepthPerception | None = None
        self.depth: DepthPercept | None = None
        self._learning: list[tuple[FloatArray, FloatArray]] = []
        self._learn_start: float | None = None
        self._learning_filter: RobotSelfFilter | None = None

    def update(self, observation: Observation) -> None:
        frame = observation.depth
        if frame is None:
            return
        if self.depth_perception is None and not self._start(frame, observation.joints.q):
            return
        assert self.depth_perception is not None
        self.depth = self.depth_perception.update(frame, observation.joints.q)

    def _start(self, frame: DepthFrame, q: FloatArray) -> bool:
        if self.background is None:
            self._learn(frame, q)
            if self.background is None:
                return False
        self.depth_perception = self._pipeline(frame.camera, self.background)
        return True

    def _pipeline(self, camera: Camera, background: BackgroundModel) -> DepthPerception:
        return DepthPerception(
            camera=camera,
            robot=self.robot,
            background=background,
            config=depth_perception_config(self.config),
        )

    def _learn(self, frame: DepthFrame, q: FloatArray) -> None:
        if self._learn_start is None or self._learning_filter is None:
            self._learn_start = frame.t
            self._learning_filter = RobotSelfFilter(
                camera=frame.camera,
                robot=self.robot,
                margin_m=self.config.margin_m,
                margin_px=self.config.margin_px,
            )
        robot = self._learning_filter.mask(frame.depth, q)
        self._learning.append((frame.depth, robot))
        if frame.t - self._learn_start >= self.config.learn_s:
            frames, masks = zip(*self._learning, strict=True)
            self.background = BackgroundModel.learned(
                frames, exclude=masks, k_sigma=self.config.k_sigma
            )
            self._learning = []
