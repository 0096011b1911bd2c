"""The depth images Rerun gets: a simulated Kinect frame as a 16-bit PNG, decoded back."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from collab.sim.depth_camera import SimulatedDepthCamera
from collab.viz import depth_png
from perception.camera import Camera, Intrinsics
from perception.geometry import Primitives


@pytest.mark.parametrize("downsample", [1, 2, 3])
def test_a_depth_frame_decodes_to_its_millimetres(downsample: int) -> None:
    scene = Primitives.build(
        planes=[(np.array([0.0, 0.0, 3.0]), np.array([0.0, 0.0, -1.0]), 5)],
        spheres=[(np.array([0.1, 0.0, 1.2]), 0.2, 1)],
        boxes=[(np.array([-0.5, 0.2, 0.3]), np.eye(3), np.array([0.2, 0.2, 0.2]), 2)],
    )
    camera = Camera(intrinsics=Intrinsics(), T_world_camera=np.eye(4))
    sim = SimulatedDepthCamera(camera=camera, static_scene=scene, rng=np.random.default_rng(4))
    depth = sim.capture(0.0, Primitives.empty()).depth
    assert np.isnan(depth).any() and np.isfinite(depth).any()  # readings, shadows, a too-near box

    png = np.frombuffer(depth_png(depth, downsample), np.uint8)
    image = cv2.imdecode(png, cv2.IMREAD_UNCHANGED)
    assert image is not None, "not a PNG OpenCV can read"

    small = depth[::downsample, ::downsample]
    assert image.dtype == np.uint16 and image.shape == small.shape
    finite = np.isfinite(small)
    np.testing.assert_array_equal(image[~finite], 0)  # no reading is 0, as in TUM RGB-D
    np.testing.assert_array_equal(image[finite], np.round(small[finite] * 1000.0))
