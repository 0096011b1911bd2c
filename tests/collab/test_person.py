"""The simulated person: body proportions, procedural motions, recorded tracks, the tracker."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from collab.sim.body import BODY_PARTS, body_capsules, estimate_height, neutral_pose
from collab.sim.gesture_motions import GESTURE_NAMES
from collab.sim.motions import MotionTimeline, Pose, skeleton_of, travel_time
from collab.sim.person import TrackMotion
from collab.sim.settings import MotionConfig, TrackerConfig
from collab.sim.tracker import NOISE_TIME_CONSTANT_S, SimulatedSkeletonTracker
from perception.camera import Camera, Intrinsics, look_at
from perception.gestures import GestureRecognizer
from perception.skeleton import Joint, SkeletonTrack, format_skeleton_rows, read_skeleton_csv

FLOOR_Z = -0.75


@pytest.mark.parametrize("height", [1.5, 1.75, 1.95])
def test_the_body_scales_with_height(height: float) -> None:
    joints = neutral_pose(height)
    assert estimate_height(joints) == pytest.approx(height)
    assert joints[Joint.HEAD, 2] == pytest.approx(0.935 * height)
    upper_arm = np.linalg.norm(joints[Joint.SHOULDER_LEFT] - joints[Joint.ELBOW_LEFT])
    assert upper_arm == pytest.approx(0.186 * height)
    capsules = body_capsules(joints, height)
    assert capsules.shape == (len(BODY_PARTS), 7)
    hand = [p.name for p in BODY_PARTS].index("right_hand")
    assert capsules[hand, 6] == pytest.approx(0.023 * height)


def timeline(
    *motions: MotionConfig, start: tuple[float, float] = (2.0, 0.0), yaw: float = math.pi
) -> MotionTimeline:
    return MotionTimeline(
        motions=motions, start=Pose(xy=start, yaw=yaw), height_m=1.75, floor_z=FLOOR_Z
    )


def test_a_walk_arrives_on_time_facing_where_it_went() -> None:
    walk = timeline(MotionConfig(kind="walk", to_m=(1.0, 1.0), speed_m_s=1.0))
    length = math.dist((2.0, 0.0), (1.0, 1.0))
    assert walk.duration_s == pytest.approx(travel_time(length, 1.0))
    end = walk.skeleton(walk.duration_s + 1.0)
    np.testing.assert_allclose(end[Joint.HIP_CENTER, :2], (1.0, 1.0), atol=1e-9)
    assert walk.pose(walk.duration_s).yaw == pytest.approx(math.atan2(1.0, -1.0))
    middle = walk.skeleton(walk.duration_s / 2)
    assert (
        abs(middle[Joint.KNEE_LEFT, 2] - middle[Joint.KNEE_RIGHT, 2]) < 0.1
    )  # legs swing, feet stay low
    assert min(middle[Joint.FOOT_LEFT, 2], middle[Joint.FOOT_RIGHT, 2]) < FLOOR_Z + 0.1


def test_a_reach_gets_the_hand_to_the_target_at_the_given_speed() -> None:
    target = (1.2, 0.1, 0.2)
    reach = timeline(
        MotionConfig(kind="reach", hand="right", to_m=target, speed_m_s=0.6, duration_s=1.0),
        start=(1.7, 0.0),
    )
    t_end = reach.duration_s - 1.0
    np.testing.assert_allclose(reach.skeleton(t_end)[Joint.HAND_RIGHT], target, atol=1e-6)
    mid, dt = t_end / 2, 0.01
    speed = (
        np.linalg.norm(
            reach.skeleton(mid + dt)[Joint.HAND_RIGHT] - reach.skeleton(mid)[Joint.HAND_RIGHT]
        )
        / dt
    )
    assert speed == pytest.approx(0.6, rel=0.02)
    arm = reach.skeleton(t_end)
    for a, b, length in (
        (Joint.SHOULDER_RIGHT, Joint.ELBOW_RIGHT, 0.186),
        (Joint.ELBOW_RIGHT, Joint.WRIST_RIGHT, 0.146),
    ):
        assert np.linalg.norm(arm[a] - arm[b]) == pytest.approx(length * 1.75, rel=1e-6)


def test_a_far_reach_leans_the_body_forward() -> None:
    near = timeline(MotionConfig(kind="reach", to_m=(1.6, -0.1, 0.3)), start=(1.9, 0.0))
    far = timeline(MotionConfig(kind="reach", to_m=(1.15, -0.1, 0.2)), start=(1.9, 0.0))
    head_near = near.skeleton(near.duration_s)[Joint.HEAD]
    head_far = far.skeleton(far.duration_s)[Joint.HEAD]
    assert head_far[0] < head_near[0] - 0.1  # towards the target (facing -x)
    np.testing.assert_allclose(
        far.skeleton(far.duration_s)[Joint.HAND_RIGHT], (1.15, -0.1, 0.2), atol=1e-6
    )
    rest = timeline(MotionConfig(kind="stand", duration_s=1.0), start=(1.9, 0.0)).skeleton(0.5)
    assert rest[Joint.HEAD, 0] == pytest.approx(1.9)  # upright when not reaching


def test_retract_brings_the_arm_back_to_rest() -> None:
    steps = timeline(
        MotionConfig(kind="reach", to_m=(1.3, 0.0, 0.2)),
        MotionConfig(kind="retract"),
        start=(1.8, 0.0),
    )
    rest = skeleton_of(Pose(xy=(1.8, 0.0), yaw=math.pi), height_m=1.75, floor_z=FLOOR_Z)
    np.testing.assert_allclose(steps.skeleton(steps.duration_s + 0.1), rest, atol=1e-9)


def test_turn_ends_at_the_heading() -> None:
    turn = timeline(MotionConfig(kind="turn", yaw_deg=90.0), yaw=0.0)
    assert turn.pose(turn.duration_s + 0.1).yaw == pytest.approx(math.pi / 2)
    assert turn.duration_s == pytest.approx(0.75)  # 90 deg at 120 deg/s


def write_track(path: Path, n: int = 60) -> None:
    """A Kinect-frame track: a person standing 2.5 m in front of the sensor, untracked at first."""
    pose = neutral_pose(1.7)  # person frame: x forward, y left, z up; they face the sensor
    # person frame -> Kinect (x sensor's left, y up, z away): facing the sensor means facing -z
    kinect = np.stack([-pose[:, 1], pose[:, 2] - 0.8, 2.5 - pose[:, 0]], axis=1)
    positions = np.repeat(kinect[None], n, axis=0)
    tracked = np.array([i >= 5 for i in range(n)])
    path.write_text(format_skeleton_rows(np.arange(n) / 30.0, positions, np.ones((n, 20)), tracked))


def test_a_track_is_placed_on_the_floor_where_asked_facing_the_robot(tmp_path: Path) -> None:
    path = tmp_path / "skeleton.csv"
    write_track(path)
    track: SkeletonTrack = read_skeleton_csv(path)
    motion = TrackMotion(
        track,
        position_m=(1.4, 0.2, 0.0),
        yaw_rad=0.0,
        floor_z=FLOOR_Z,
        time_offset_s=0.0,
        loop=False,
    )
    assert motion.joints(0.05) is None  # not tracked yet
    joints = motion.joints(1.0)
    assert joints is not None
    np.testing.assert_allclose(joints[Joint.HIP_CENTER, :2], (1.4, 0.2), atol=1e-6)
    assert min(joints[Joint.FOOT_LEFT, 2], joints[Joint.FOOT_RIGHT, 2]) == pytest.approx(FLOOR_Z)
    assert joints[Joint.HEAD, 2] > joints[Joint.HIP_CENTER, 2] + 0.5
    # facing the sensor in the recording is facing -x in the cell: the nose side is -x
    left_to_right = joints[Joint.SHOULDER_RIGHT] - joints[Joint.SHOULDER_LEFT]
    facing = np.cross([0.0, 0.0, 1.0], left_to_right)  # forward = left x up
    assert facing[0] < 0
    assert motion.height_m == pytest.approx(1.7, rel=0.01)
    assert motion.joints(100.0) is None  # past the end, no loop


def test_the_tracker_reports_noisy_joints_in_the_camera_frame() -> None:
    camera = Camera(
        intrinsics=Intrinsics(),
        T_world_camera=look_at(np.array([3.5, -1.0, 0.5]), np.array([1.5, 0.0, 0.0])),
    )
    tracker = SimulatedSkeletonTracker(
        camera=camera,
        config=TrackerConfig(noise_m=0.015, dropout_rate_hz=0.0),
        rng=np.random.default_rng(0),
    )
    truth = skeleton_of(Pose(xy=(1.5, 0.0), yaw=math.pi), height_m=1.75, floor_z=FLOOR_Z)
    errors = []
    for i in range(200):
        skeleton = tracker.observe(i / 30, truth)
        assert skeleton.tracked and skeleton.frame == "camera"
        errors.append(skeleton.positions - camera.to_camera(truth))
    errors_ = np.array(errors)
    assert np.std(errors_) == pytest.approx(0.015, rel=0.1)
    # correlated in time with a 0.2 s constant: successive frames 1/30 s apart correlate by ~0.85
    lag1 = np.mean(errors_[1:] * errors_[:-1]) / np.mean(errors_**2)
    assert lag1 == pytest.approx(math.exp(-1 / 30 / NOISE_TIME_CONSTANT_S), abs=0.05)
    assert not tracker.observe(10.0, None).tracked


@pytest.mark.parametrize("gesture", GESTURE_NAMES)
def test_a_gesture_step_through_the_tracker_is_recognised_as_that_gesture(gesture: str) -> None:
    camera = Camera(
        intrinsics=Intrinsics(),
        T_world_camera=look_at(np.array([0.0, -0.5, 1.0]), np.array([1.5, 0.0, 0.0])),
    )
    tracker = SimulatedSkeletonTracker(
        camera=camera,
        config=TrackerConfig(noise_m=0.01, dropout_rate_hz=0.0),
        rng=np.random.default_rng(3),
    )
    motion = timeline(
        MotionConfig(kind="stand", duration_s=1.0),
        MotionConfig(kind="gesture", gesture=gesture, to_m=(0.6, 0.3, 0.0)),
        MotionConfig(kind="stand", duration_s=1.5),
        start=(1.5, 0.0),
    )
    recognizer = GestureRecognizer()
    T_world_camera = camera.T_world_camera
    found = []
    for i in range(int(motion.duration_s * 30)):
        t = i / 30
        seen = tracker.observe(t, motion.skeleton(t)).transformed(T_world_camera, "world")
        found += [event.gesture for event in recognizer.update(seen)]
    assert found == [gesture]


def test_a_person_out_of_view_is_not_tracked_and_dropouts_happen() -> None:
    camera = Camera(
        intrinsics=Intrinsics(),
        T_world_camera=look_at(np.array([3.5, 0.0, 0.5]), np.array([1.5, 0.0, 0.0])),
    )
    tracker = SimulatedSkeletonTracker(
        camera=camera,
        config=TrackerConfig(dropout_rate_hz=1.0, dropout_s=0.3),
        rng=np.random.default_rng(1),
    )
    behind = skeleton_of(Pose(xy=(5.0, 0.0), yaw=math.pi), height_m=1.75, floor_z=FLOOR_Z)
    assert not tracker.observe(0.0, behind).tracked
    truth = skeleton_of(Pose(xy=(1.5, 0.0), yaw=math.pi), height_m=1.75, floor_z=FLOOR_Z)
    lost = np.mean([not tracker.observe(t / 30, truth).tracked for t in range(1, 3000)])
    assert 0.15 < lost < 0.35  # about one 0.3 s dropout a second
