"""The contact point from the depth image: the person's pixels touching the robot near a link.

Once the residual has isolated the contact link, the depth frame can say where on it the contact
is: the foreground pixels (nearer than the background) whose points lie just outside the link's
collision capsules, within `touch_m` of their surface, and that are not the robot's own surface
(the robot rendered at the measured joint state, grown by only `own_margin_m`). Their centroid,
put back on the capsule's surface, is the contact point. None when too few pixels touch (the
contact is hidden from the camera): the residual's line of action is then the fallback.
"""

from __future__ import annotations

import numpy as np

from perception.background import BackgroundModel
from perception.camera import DepthFrame
from perception.contact import ContactLocation
from perception.robot import RobotModel
from perception.selffilter import RobotSelfFilter

FloatArray = np.ndarray


class DepthContactLocator:
    def __init__(
        self,
        *,
        robot: RobotModel,
        background: BackgroundModel,
        camera_frame: DepthFrame,  # any frame of the camera (its intrinsics and pose)
        touch_m: float = 0.05,  # [m] a point this near a capsule's surface touches it
        own_margin_m: float = 0.01,  # [m] the robot's own surface, grown this little
        min_pixels: int = 15,
    ) -> None:
        self.robot = robot
        self.background = background
        self.touch_m = touch_m
        self.min_pixels = min_pixels
        self.camera = camera_frame.camera
        self.own = RobotSelfFilter(
            camera=self.camera, robot=robot, margin_m=own_margin_m, margin_px=0.0
        )

    def locate(self, frame: DepthFrame, q: FloatArray, link: str) -> ContactLocation | None:
        capsules = [i for i, c in enumerate(self.robot.capsules) if c.link == link]
        if not capsules:
            return None
        world = self.robot.capsules_world(q)
        a, b, r = world.a[capsules], world.b[capsules], world.radius[capsules]
        # only the pixels around the link's capsules in the image are looked at
        k = self.camera.intrinsics
        u, v, _ = self.camera.project(np.concatenate([a, b]))
        pad = (
            (float(r.max()) + self.touch_m)
            * k.fx
            / max(float(np.min(self.camera.to_camera(np.concatenate([a, b]))[:, 2])), 0.1)
        )
        u0, u1 = max(int(u.min() - pad), 0), min(int(u.max() + pad) + 1, k.width)
        v0, v1 = max(int(v.min() - pad), 0), min(int(v.max() + pad) + 1, k.height)
        if u0 >= u1 or v0 >= v1:
            return None
        depth = frame.depth[v0:v1, u0:u1]
        robot = self.own.robot_depth(q)[v0:v1, u0:u1]
        with np.errstate(invalid="ignore"):
            candidate = (depth < self.background.threshold[v0:v1, u0:u1]) & (depth < robot)
        vv, uu = np.nonzero(candidate)
        if len(uu) < self.min_pixels:
            return None
        points = self.camera.back_project(uu + u0, vv + v0, depth[vv, uu].astype(float))
        gap = np.full(len(points), np.inf)
        closest = np.zeros_like(points)
        for ai, bi, ri in zip(a, b, r, strict=True):
            ab = bi - ai
            s = np.clip((points - ai) @ ab / max(float(ab @ ab), 1e-18), 0.0, 1.0)
            axis = ai + s[:, None] * ab
            d = np.linalg.norm(points - axis, axis=1) - ri
            better = d < gap
            gap[better], closest[better] = d[better], axis[better]
        touching = gap < self.touch_m
        if touching.sum() < self.min_pixels:
            return None
        centroid = points[touching].mean(axis=0)
        axis_point = closest[touching].mean(axis=0)
        out = centroid - axis_point
        norm = float(np.linalg.norm(out))
        radius = float(r.max())
        point = axis_point + (out / norm * radius if norm > 1e-9 else np.zeros(3))
        return ContactLocation(link=link, point=point)
