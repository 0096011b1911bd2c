"""The pinhole camera: projection and back-projection, look_at, point clouds, ranges."""

from __future__ import annotations

import numpy as np
import pytest

from perception.camera import Camera, Intrinsics, look_at
from perception.geometry import Primitives
from perception.render import render_depth


def test_kinect_defaults() -> None:
    k = Intrinsics()
    assert (k.width, k.height, k.fx, k.fy, k.cx, k.cy) == (640, 480, 525.0, 525.0, 319.5, 239.5)
    assert (k.min_range_m, k.max_range_m) == (0.5, 4.5)


def test_projection_and_back_projection_are_inverse() -> None:
    rng = np.random.default_rng(0)
    camera = Camera(
        intrinsics=Intrinsics(), T_world_camera=look_at(np.array([2.0, -1.5, 1.2]), np.zeros(3))
    )
    points = rng.uniform(-0.5, 0.5, size=(100, 3))
    u, v, z = camera.project(points)
    np.testing.assert_allclose(camera.back_project(u, v, z), points, atol=1e-12)


def test_look_at_points_the_optical_axis_at_the_target_with_y_down() -> None:
    eye, target = np.array([2.0, -2.0, 1.5]), np.array([0.5, 0.0, 0.0])
    T = look_at(eye, target)
    np.testing.assert_allclose(T[:3, :3] @ T[:3, :3].T, np.eye(3), atol=1e-12)
    assert np.linalg.det(T[:3, :3]) == pytest.approx(1.0)
    z = T[:3, 2]
    np.testing.assert_allclose(z, (target - eye) / np.linalg.norm(target - eye))
    assert T[:3, 1] @ np.array([0.0, 0.0, 1.0]) < 0  # image y points down in the world
    u, v, _ = Camera(intrinsics=Intrinsics(), T_world_camera=T).project(target[None])
    np.testing.assert_allclose([u[0], v[0]], [319.5, 239.5])


def test_a_rendered_plane_back_projects_onto_the_plane() -> None:
    camera = Camera(
        intrinsics=Intrinsics().scaled(4),
        T_world_camera=look_at(np.array([1.5, -1.0, 1.0]), np.zeros(3)),
    )
    floor = Primitives.build(planes=[(np.array([0.0, 0.0, -0.2]), np.array([0.0, 0.0, 1.0]), 1)])
    depth, _ = render_depth(camera, floor)
    depth[~np.isfinite(depth)] = np.nan
    cloud = camera.point_cloud(depth)
    assert len(cloud) > 1000
    np.testing.assert_allclose(cloud[:, 2], -0.2, atol=1e-9)


def test_in_range_drops_near_far_and_missing() -> None:
    camera = Camera(intrinsics=Intrinsics(), T_world_camera=np.eye(4))
    depth = np.array([0.3, 0.5, 2.0, 4.5, 5.0, np.nan, np.inf])
    assert camera.in_range(depth).tolist() == [False, True, True, True, False, False, False]


def test_scaled_intrinsics_keep_the_field_of_view() -> None:
    k, half = Intrinsics(), Intrinsics().scaled(2)
    assert (half.width, half.height) == (320, 240)
    assert half.width / half.fx == pytest.approx(k.width / k.fx)


def test_bad_intrinsics_are_refused() -> None:
    with pytest.raises(ValueError, match="range"):
        Intrinsics(min_range_m=3.0, max_range_m=2.0)
