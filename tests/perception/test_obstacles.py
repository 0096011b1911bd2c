"""Background, robot self-filter and obstacle extraction on real rendered, noisy Kinect frames."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from collab.benchmarks.scenes import hand_near_tool
from collab.sim.scene import PERSON, ROBOT
from perception.background import BackgroundModel, kinect_sigma
from perception.depth_perception import DepthPerception
from perception.geometry import Primitives
from perception.obstacles import ObstacleFinder, obstacle_image, obstacle_rows
from perception.render import render_capsules_into
from perception.selffilter import RobotSelfFilter


@pytest.fixture(scope="module")
def scene():  # type: ignore[no-untyped-def]
    return hand_near_tool(0)


def test_noise_alone_is_not_foreground(scene) -> None:  # type: ignore[no-untyped-def]
    sensor = scene.cell.camera
    empty = sensor.capture(0.0, Primitives.empty())
    assert scene.background.foreground(empty.depth).mean() < 1e-4


def test_a_learned_background_matches_the_rendered_one(scene) -> None:  # type: ignore[no-untyped-def]
    sensor = scene.cell.camera
    frames = [sensor.capture(i / 30, Primitives.empty()).depth for i in range(15)]
    learned = BackgroundModel.learned(frames)
    known = np.isfinite(learned.depth) & np.isfinite(scene.background.depth)
    assert known.sum() / np.isfinite(scene.background.depth).sum() > 0.95  # all but the shadows
    error = np.abs(learned.depth[known] - scene.background.depth[known])
    # the median of 15 readings: about 1.25 sigma / sqrt(15) of error
    assert np.percentile(error / kinect_sigma(scene.background.depth[known]), 99) < 1.2
    assert learned.foreground(frames[0]).mean() < 1e-3


def test_the_robot_is_not_its_own_obstacle(scene) -> None:  # type: ignore[no-untyped-def]
    """A frame of the robot alone: every robot pixel is filtered, nothing is left."""
    perception = DepthPerception(
        camera=scene.cell.camera.camera, robot=scene.robot, background=scene.background
    )
    frame = scene.cell.camera.capture(0.0, scene.cell.moving_primitives(None))
    assert np.count_nonzero(scene.cell.camera.labels == ROBOT) > 3000
    assert scene.background.foreground(frame.depth).sum() > 3000  # the robot is foreground...
    assert len(perception.obstacles(frame, scene.q).columns) == 0  # ...but not an obstacle


def test_the_self_filter_draws_the_grown_capsules_afresh_each_frame(scene) -> None:  # type: ignore[no-untyped-def]
    """The one compiled call equals the capsules grown in Python and drawn by the renderer, frame
    after frame with the arm moving (the last frame's robot is cleared)."""
    camera = scene.cell.camera.camera
    own = RobotSelfFilter(camera=camera, robot=scene.robot)
    rng = np.random.default_rng(3)
    for _ in range(12):
        q = scene.q + rng.normal(0.0, 0.6, scene.robot.nq)  # [rad]
        drawn = own.robot_depth(q)
        expected = np.full_like(drawn, np.inf)
        window = render_capsules_into(expected, None, camera, own.grown_capsules(q), 1)
        assert own.window == window
        assert np.array_equal(np.isfinite(drawn), np.isfinite(expected))
        robot = np.isfinite(expected)
        assert robot.sum() > 1000
        np.testing.assert_allclose(drawn[robot], expected[robot], rtol=0.0, atol=1e-9)


@pytest.mark.parametrize("near", ["elbow", "tool"])
def test_the_allowed_hand_is_left_out_only_for_the_tool_links(scene, near: str) -> None:  # type: ignore[no-untyped-def]
    """Contact with the collaborating hand is intended on the tool links: their control points do
    not see it; the rest of the arm does, and keeps away from it."""
    robot = scene.robot
    names = [point.name for point in robot.control_points]
    tool = np.array(
        [i for i, p in enumerate(robot.control_points) if p.link in ("link_6", "link_7")]
    )
    others = np.setdiff1d(np.arange(len(names)), tool)
    hand = robot.control_point_positions(scene.q)[names.index(near)] + np.array([0.2, 0.0, 0.0])
    frame, _ = scene.frame(hand)
    perception = DepthPerception(
        camera=scene.cell.camera.camera, robot=robot, background=scene.background
    )
    seen = perception.update(frame, scene.q)
    allowed = (hand[None], 0.15)  # ([m], [m])
    for_tool = perception.update(frame, scene.q, allowed=allowed, allowed_points=tool)
    for_all = perception.update(frame, scene.q, allowed=allowed)
    np.testing.assert_array_equal(for_tool.distance[others], seen.distance[others])
    np.testing.assert_array_equal(for_tool.repulsive[others], seen.repulsive[others])
    np.testing.assert_array_equal(for_tool.distance[tool], for_all.distance[tool])
    np.testing.assert_array_equal(for_tool.repulsive[tool], for_all.repulsive[tool])
    if near == "elbow":  # the elbow sees the hand 13 cm away; left out, it would read 24 cm
        assert seen.distance[names.index("elbow")] < 0.2
        assert for_all.distance[names.index("elbow")] > seen.distance[names.index("elbow")] + 0.05
    else:  # the tool does not flee the hand it works with
        assert for_tool.distance[names.index("tool")] > seen.distance[names.index("tool")] + 0.05


def test_the_person_is_the_obstacle(scene) -> None:  # type: ignore[no-untyped-def]
    perception = DepthPerception(
        camera=scene.cell.camera.camera, robot=scene.robot, background=scene.background
    )
    frame, _ = scene.frame(scene.tool() + np.array([0.25, 0.0, 0.05]))
    labels = scene.cell.camera.labels
    obstacles = np.isfinite(perception.obstacles(frame, scene.q).to_image(640, 480))
    person = labels == PERSON
    assert obstacles.sum() > 5000
    assert (obstacles & person).sum() / obstacles.sum() > 0.99  # what is found is the person
    assert (obstacles & person).sum() / person.sum() > 0.85  # most of the person is found


@pytest.mark.parametrize(("density", "width"), [(0.25, 160), (0.6, 163), (0.9, 160), (0.97, 171)])
def test_specks_are_dropped_like_opencv_components(density: float, width: int) -> None:
    """Sparse pixels, and dense ones whose runs cross the eight-pixel words the rows are
    scanned by (whole words of obstacle skipped, a run ending one pixel into a word)."""
    rng = np.random.default_rng(0)
    depth = np.where(rng.random((120, width)) < density, 1.0, np.nan).astype(np.float32)
    depth[40:70, 50:90] = 1.2  # one big blob
    threshold = np.full((120, width), 2.0, dtype=np.float32)
    robot = np.full((120, width), np.inf)
    mine = np.isfinite(
        obstacle_image(depth, background_threshold=threshold, robot_depth=robot, min_blob_px=12)
    )
    _, labels, stats, _ = cv2.connectedComponentsWithStats(
        np.isfinite(depth).astype(np.uint8), connectivity=8
    )
    keep = stats[:, cv2.CC_STAT_AREA] >= 12
    keep[0] = False
    assert np.array_equal(mine, keep[labels])
    assert mine[55, 70]
    assert density > 0.5 or mine.sum() < np.isfinite(depth).sum()  # sparse: some specks dropped


def test_no_reading_pixels_are_ignored_or_taken_as_near_obstacles() -> None:
    depth = np.full((20, 20), 3.0, dtype=np.float32)
    depth[5:10, 5:10] = np.nan  # something too near the lens, or a shadow
    threshold = np.full((20, 20), 2.9, dtype=np.float32)
    robot = np.full((20, 20), np.inf)
    robot[5:7, 5:10] = 1.0  # the robot covers part of it
    ignored = obstacle_rows(depth, background_threshold=threshold, robot_depth=robot, min_blob_px=1)
    assert len(ignored.columns) == 0
    occupied = obstacle_rows(
        depth,
        background_threshold=threshold,
        robot_depth=robot,
        min_blob_px=1,
        no_reading="occupied",
        near_range_m=0.5,
    )
    assert len(occupied.columns) == 15 and np.all(occupied.depths == 0.5)
    with pytest.raises(ValueError, match="no_reading must be one of"):
        obstacle_rows(depth, background_threshold=threshold, robot_depth=robot, no_reading="guess")


@pytest.mark.parametrize("width", [1, 7, 9, 161])
def test_a_checkerboard_of_single_pixels_is_every_pixel(width: int) -> None:
    """The most runs a frame can have (one every other pixel, odd widths included), and rows
    whose length is no multiple of the eight pixels scanned at a time."""
    v, u = np.mgrid[0:33, 0:width]
    depth = np.where((u + v) % 2 == 0, 1.0, 3.0).astype(np.float32)
    threshold = np.full(depth.shape, 2.0)
    robot = np.full(depth.shape, np.inf)
    image = obstacle_image(depth, background_threshold=threshold, robot_depth=robot, min_blob_px=1)
    np.testing.assert_array_equal(np.isfinite(image), depth < 2.0)
    np.testing.assert_array_equal(image[depth < 2.0], 1.0)
    # 8-connected through their corners: one blob, kept whatever the speck size below its own
    kept = obstacle_image(
        depth, background_threshold=threshold, robot_depth=robot, min_blob_px=int((depth < 2).sum())
    )
    np.testing.assert_array_equal(np.isfinite(kept), depth < 2.0 if width > 1 else False)


@pytest.mark.parametrize("no_reading", ["ignore", "occupied"])
def test_obstacle_pixels_are_nearer_than_background_and_robot(no_reading: str) -> None:
    """Against the plain expression on random images: float32 readings and background, the
    robot's float64 surface inside its window (inf outside), readings missing here and there;
    the finder told the window finds what the whole image gives."""
    rng = np.random.default_rng(3)
    h, w = 60, 84
    depth = rng.uniform(1.0, 3.0, (h, w)).astype(np.float32)
    depth[rng.random((h, w)) < 0.1] = np.nan
    background = rng.uniform(1.0, 3.0, (h, w)).astype(np.float32)
    background[rng.random((h, w)) < 0.05] = np.inf  # unknown background
    robot = np.full((h, w), np.inf)
    window = (13, 50, 7, 41)
    robot[7:41, 13:50] = rng.uniform(1.0, 3.0, (34, 37))
    robot[7:41, 13:50][rng.random((34, 37)) < 0.3] = np.inf  # the window is not all robot
    ties = rng.random((h, w)) < 0.05
    robot[ties] = background[ties]  # the robot exactly at the background threshold
    with np.errstate(invalid="ignore"):
        expected = depth < np.minimum(background.astype(np.float64), robot)
        if no_reading == "occupied":
            expected |= np.isnan(depth) & np.isfinite(background) & (robot >= background)
    whole = obstacle_image(
        depth, background_threshold=background, robot_depth=robot, min_blob_px=1,
        no_reading=no_reading,
    )  # fmt: skip
    np.testing.assert_array_equal(np.isfinite(whole), expected)
    finder = ObstacleFinder(width=w, height=h, min_blob_px=1, no_reading=no_reading)
    rows = finder.find(
        depth, background_threshold=background, robot_depth=robot, robot_window=window
    )
    np.testing.assert_array_equal(rows.to_image(w, h), whole)
