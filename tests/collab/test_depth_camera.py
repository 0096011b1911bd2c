"""The simulated Kinect: its noise, quantisation, range and shadows, seeded."""

from __future__ import annotations

import numpy as np
import pytest

from collab.sim.depth_camera import SimulatedDepthCamera, axial_sigma
from perception.camera import Camera, Intrinsics
from perception.geometry import Primitives


def wall_at(z: float) -> Primitives:
    return Primitives.build(planes=[(np.array([0.0, 0.0, z]), np.array([0.0, 0.0, -1.0]), 5)])


def camera(**kwargs: float) -> Camera:
    return Camera(intrinsics=Intrinsics(**kwargs), T_world_camera=np.eye(4))  # type: ignore[arg-type]


@pytest.mark.parametrize("z", [1.0, 2.0, 3.5])
def test_axial_noise_follows_nguyen_et_al(z: float) -> None:
    sim = SimulatedDepthCamera(
        camera=camera(), static_scene=wall_at(z), rng=np.random.default_rng(0)
    )
    frame = sim.capture(0.0, Primitives.empty())
    error = frame.depth.astype(float) - z
    # 1 mm quantisation adds (1 mm)^2 / 12 of variance on top of the sensor's
    expected = np.sqrt(axial_sigma(np.array(z)) ** 2 + 0.001**2 / 12)
    assert np.std(error) == pytest.approx(expected, rel=0.05)
    assert abs(np.mean(error)) < 0.1 * expected


def test_depth_comes_in_millimetre_steps() -> None:
    sim = SimulatedDepthCamera(
        camera=camera(), static_scene=wall_at(2.0), rng=np.random.default_rng(1)
    )
    mm = sim.capture(0.0, Primitives.empty()).depth.astype(float) * 1000.0
    np.testing.assert_allclose(mm, np.round(mm), atol=1e-3)


def test_out_of_range_is_no_reading() -> None:
    far = SimulatedDepthCamera(
        camera=camera(), static_scene=wall_at(5.0), rng=np.random.default_rng(2)
    )
    assert np.all(np.isnan(far.capture(0.0, Primitives.empty()).depth))
    near = SimulatedDepthCamera(
        camera=camera(), static_scene=wall_at(0.3), rng=np.random.default_rng(2)
    )
    assert np.all(np.isnan(near.capture(0.0, Primitives.empty()).depth))


def test_a_nearer_object_casts_a_shadow_band_on_its_left() -> None:
    k = Intrinsics()
    sim = SimulatedDepthCamera(
        camera=camera(), static_scene=wall_at(3.0), rng=np.random.default_rng(3)
    )
    box = Primitives.build(
        boxes=[(np.array([0.0, 0.0, 1.5]), np.eye(3), np.array([0.2, 0.2, 0.05]), 1)]
    )
    depth = sim.capture(0.0, box).depth
    row = depth[240]
    box_cols = np.nonzero(sim.labels[240] == 1)[0]
    left_edge = box_cols.min()
    shadow = np.nonzero(np.isnan(row[:left_edge]))[0]
    expected = k.fx * 0.075 * (1 / 1.45 - 1 / 3.0)  # the box's front face is at 1.45 m
    assert len(shadow) == pytest.approx(expected, abs=2)
    assert shadow.max() == left_edge - 1  # the band touches the box
    assert not np.any(np.isnan(row[box_cols.max() + 1 :]))  # nothing on the right


def test_the_same_seed_gives_the_same_frames() -> None:
    sims = [
        SimulatedDepthCamera(
            camera=camera(), static_scene=wall_at(2.0), rng=np.random.default_rng(9)
        )
        for _ in range(2)
    ]
    frames = [sim.capture(0.0, Primitives.empty()).depth for sim in sims]
    assert np.array_equal(frames[0], frames[1], equal_nan=True)


def test_without_noise_the_frame_is_the_ideal_depth_in_range() -> None:
    sim = SimulatedDepthCamera(
        camera=camera(), static_scene=wall_at(2.0), rng=np.random.default_rng(4), noise=False
    )
    np.testing.assert_allclose(sim.capture(0.0, Primitives.empty()).depth, 2.0, atol=1e-6)


def test_sensing_over_the_background_reading_is_sensing_the_whole_frame() -> None:
    """The fast path (the static scene's reading reused, the moving bodies' spans sensed anew)
    gives the full pass's frame, pixel for pixel, on the default cell with the robot and a box."""
    from collab.config import load_session_config
    from collab.sim.depth_camera import lowest_to_the_right, sense, sense_over_background
    from collab.sim.scene import scene_camera, static_scene
    from perception.render import render_depth, render_depth_into

    config = load_session_config("coexistence")
    view = scene_camera(config.camera)
    k = view.intrinsics
    background = render_depth(view, static_scene(config.scene))
    moving = Primitives.build(
        boxes=[(np.array([1.0, 0.2, 0.3]), np.eye(3), np.array([0.15, 0.3, 0.4]), 1)],
        capsules=[(np.array([0.0, 0.0, 0.1]), np.array([0.4, 0.1, 0.5]), 0.07, 2)],
    )
    ideal, labels = background[0].copy(), background[1].copy()
    window = render_depth_into(ideal, labels, view, moving)
    np.testing.assert_array_equal(ideal, render_depth(view, moving, background=background)[0])
    u0, u1, v0, v1 = window
    outside = np.ones(ideal.shape, bool)
    outside[v0:v1, u0:u1] = False
    assert np.array_equal(ideal[outside], background[0][outside])  # the window holds the bodies
    noise = np.random.default_rng(5).standard_normal((k.height, k.width)).astype(np.float32)
    args = (noise, k.fx, 0.075, k.min_range_m, k.max_range_m)
    full = np.empty((k.height, k.width), np.float32)
    sense(ideal, *args, full)
    reading = np.empty_like(full)
    sense(background[0], *args, reading)
    fast = np.empty_like(full)
    lowest = lowest_to_the_right(background[0], k.fx, 0.075)
    sense_over_background(ideal, background[0], reading, lowest, *args, fast, window)
    assert np.sum(ideal != background[0]) > 1000  # the bodies are in view
    assert np.array_equal(fast, full, equal_nan=True)
