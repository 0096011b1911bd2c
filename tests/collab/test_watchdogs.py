"""The watchdogs: what is refused before perception sees it, when a watch turns faulty and back."""

from __future__ import annotations

import numpy as np
import pytest

from collab.config import WatchdogConfig
from collab.recording_files import depth_to_mm
from collab.sources import Observation, StreamError
from collab.watchdogs import Change, InputWatch, Watchdogs
from perception.camera import Camera, DepthFrame, Intrinsics, look_at
from perception.robot import JointState
from perception.skeleton import Skeleton

INTRINSICS = Intrinsics(width=32, height=24, fx=26.25, fy=26.25, cx=15.5, cy=11.5)
CAMERA = Camera(
    intrinsics=INTRINSICS,
    T_world_camera=look_at(np.array([2.0, 0.5, 1.5]), np.array([0.5, 0.0, 0.5])),
)
CONFIG = WatchdogConfig()


def joints(value: float = 0.1) -> JointState:
    return JointState(q=np.full(7, value), dq=np.zeros(7), tau=np.zeros(7))


def image(seed: int) -> np.ndarray:
    """[m] a noisy view of a wall 2-3 m away, a tenth of the pixels without a reading."""
    rng = np.random.default_rng(seed)
    depth = rng.uniform(2.0, 3.0, size=(24, 32)).astype(np.float32)
    depth[rng.random((24, 32)) < 0.1] = np.nan
    return depth


def frame(t: float, depth: np.ndarray | None = None) -> DepthFrame:
    return DepthFrame(t=t, depth=image(round(t * 1000)) if depth is None else depth, camera=CAMERA)


def skeleton(t: float, *, tracked: bool = True, value: float = 1.0) -> Skeleton:
    return Skeleton(
        t=t,
        positions=np.full((20, 3), value),
        confidence=np.ones(20),
        tracked=tracked,
        frame="camera",
    )


def watchdogs(**config: float | bool) -> Watchdogs:
    return Watchdogs(
        WatchdogConfig(**config),  # type: ignore[arg-type]
        nq=7,
        initial_joints=joints(0.0),
        camera=INTRINSICS,
        skeletons=True,
        audio=True,
    )


def observe(dogs: Watchdogs, t: float, **streams: object) -> Observation:
    tick = round(t * 1000)
    raw = Observation(t=t, tick=tick, joints=streams.pop("joints", joints()), **streams)  # type: ignore[arg-type]
    return dogs.screen(raw, tick=tick, t=t).observation


def test_a_silent_stream_is_faulty_past_its_timeout_and_good_at_its_next_delivery() -> None:
    watch = InputWatch("depth", timeout_s=0.1)
    assert watch.check(0.0) is None and watch.good(0.0) is None
    assert watch.check(0.1) is None  # not longer than the timeout
    change = watch.check(0.101)
    assert change is not None and change.change is Change.FAULT and watch.faulty
    assert "nothing good for 0.101 s (last at 0.000 s)" in change.cause
    assert watch.check(0.5) is None  # faulty once, not again every tick
    back = watch.good(0.6)
    assert back is not None and back.change is Change.OK and not watch.faulty


def test_a_flapping_camera_is_good_again_only_after_recover_s_of_good_frames() -> None:
    """One bad frame in three: every good frame between is let through, but the watch stays
    faulty (sensors_ok fails) until the camera has worked for recover_s without a problem."""
    dogs = watchdogs(recover_s=0.5)
    nan = np.full((24, 32), np.nan, np.float32)
    for k in range(30):  # 1 s at 30 Hz
        t = k / 30
        observe(dogs, t, depth=frame(t, nan if k % 3 == 1 else None))
        assert ("depth" in dogs.faulty) is (k > 0)
    for k in range(30, 45):  # then only good frames: good again 0.5 s after the last bad one
        t = k / 30
        observe(dogs, t, depth=frame(t))
        assert ("depth" in dogs.faulty) is (t - 29 / 30 < 0.5 - 1e-9), t
    [*_, back] = dogs.take()
    assert back.change is Change.OK and back.cause == "depth: good again for 0.5 s"


def test_a_silence_while_recovering_starts_the_recovery_again() -> None:
    """Two good frames 0.6 s apart with nothing between are no 0.5 s of working."""
    watch = InputWatch("depth", timeout_s=0.067, recover_s=0.5)
    assert watch.check(0.0) is None and watch.good(0.0) is None
    assert watch.check(0.2) is not None and watch.faulty  # silent: faulty
    assert watch.good(1.0) is None  # one frame
    for t in (1.1, 1.3, 1.5):
        assert watch.check(t) is None  # silent again, past the timeout
    assert watch.good(1.6) is None and watch.faulty  # not good for 0.5 s: silent in between
    for k in range(1, 16):  # then frames at 30 Hz
        watch.check(1.6 + k / 30)
        watch.good(1.6 + k / 30)
    assert not watch.faulty


def test_a_latched_watch_stays_faulty() -> None:
    watch = InputWatch("logger")
    assert watch.bad(1.0, "logger: full", latched=True) is not None
    assert watch.good(2.0) is None and watch.faulty


@pytest.mark.parametrize(
    ("corrupt", "reason"),
    [
        (lambda d: np.full_like(d, np.nan), "readings in 0.0 % of the pixels"),
        (lambda d: np.full_like(d, np.inf), "768 pixels are inf"),
        (lambda d: -d, "pixels are 0 m or less"),
        (lambda d: np.zeros_like(d), "768 pixels are 0 m or less"),
        (lambda d: np.full_like(d, 7.0), "768 pixels beyond 6.75 m"),
        (lambda d: np.ascontiguousarray(d[::2, ::2]), "shape (12, 16); the camera's is (24, 32)"),
        (lambda d: depth_to_mm(d), "an image of uint16; depth is float32 metres"),
        (lambda d: d.astype(np.float64), "an image of float64"),
    ],
)
def test_a_corrupt_depth_image_is_refused_with_its_reason(corrupt, reason: str) -> None:  # type: ignore[no-untyped-def]
    dogs = watchdogs(recover_s=0.0)  # good again at once (the wait: test_a_flapping_...)
    assert observe(dogs, 0.0, depth=frame(0.0)).depth is not None and dogs.faulty == ()
    bad = frame(0.034, corrupt(image(34)))
    assert observe(dogs, 0.034, depth=bad).depth is None
    [change] = dogs.take()
    assert change.sensor == "depth" and change.change is Change.FAULT
    assert reason in change.cause and "a frame taken at 0.034 s refused" in change.cause
    assert dogs.faulty == ("depth",)
    good = observe(dogs, 0.067, depth=frame(0.067))
    assert good.depth is not None and dogs.faulty == ()  # good again at the next good frame


def test_a_repeated_a_frozen_an_old_and_a_future_frame_are_refused() -> None:
    first = frame(0.0)
    for refused, reason in [
        (first, "its time stamp does not increase"),
        (DepthFrame(t=0.034, depth=first.depth.copy(), camera=CAMERA), "the very image"),
        (frame(0.02), "0.080 s old when it arrived"),
        (frame(0.2), "a frame from the future"),
    ]:
        dogs = watchdogs()
        observe(dogs, 0.0, depth=first)
        assert observe(dogs, 0.1, depth=refused).depth is None
        [change] = dogs.take()
        assert reason in change.cause, change.cause


def test_identical_images_are_accepted_when_the_camera_has_no_noise() -> None:
    dogs = watchdogs(depth_accept_identical=True)
    first = frame(0.0)
    observe(dogs, 0.0, depth=first)
    same = DepthFrame(t=0.034, depth=first.depth.copy(), camera=CAMERA)
    assert observe(dogs, 0.034, depth=same).depth is not None and dogs.faulty == ()


def test_a_tracked_skeleton_must_be_finite_an_untracked_one_need_not() -> None:
    dogs = watchdogs()
    untracked = skeleton(0.0, tracked=False, value=np.nan)
    assert observe(dogs, 0.0, skeleton=untracked).skeleton is untracked
    assert observe(dogs, 0.034, skeleton=skeleton(0.034, value=np.nan)).skeleton is None
    [change] = dogs.take()
    assert change.sensor == "skeleton" and "not finite" in change.cause


def test_an_observation_off_the_clock_is_refused_whole() -> None:
    dogs = watchdogs()
    observe(dogs, 0.0, joints=joints(0.1))
    raw = Observation(t=0.75, tick=1000, joints=joints(0.5), depth=frame(0.75))
    screened = dogs.screen(raw, tick=1000, t=1.0)
    assert not screened.robot_fresh and screened.observation.depth is None
    assert screened.observation.t == 1.0 and np.all(screened.observation.joints.q == 0.1)
    changes = {c.sensor: c for c in dogs.take()}  # the streams' timeouts ran out too, by 1 s
    assert "(-0.2500 s;" in changes["clock"].cause


def test_a_joint_state_not_finite_is_replaced_by_the_last_good_one() -> None:
    dogs = watchdogs(recover_s=0.0)
    observe(dogs, 0.0, joints=joints(0.1))
    nan = JointState(q=np.full(7, np.nan), dq=np.zeros(7), tau=np.zeros(7))
    raw = Observation(t=0.001, tick=1, joints=nan, depth=frame(0.001))
    screened = dogs.screen(raw, tick=1, t=0.001)
    assert not screened.robot_fresh and np.all(screened.observation.joints.q == 0.1)
    assert screened.observation.depth is None  # the robot cannot be told from its image
    assert dogs.faulty == ("robot",)
    assert dogs.screen(None, tick=2, t=0.002).observation.joints.q[0] == 0.1  # a failed read
    observe(dogs, 0.003, joints=joints(0.2))
    assert dogs.faulty == ()


def test_a_device_error_of_the_audio_stream_drops_its_chunks_and_is_a_fault() -> None:
    from speech.audio import AudioChunk

    dogs = watchdogs(recover_s=0.0)
    chunk = AudioChunk(t=0.0, samples=np.zeros(320, np.int16))
    error = StreamError(sensor="audio", message="OSError: device unplugged")
    assert observe(dogs, 0.02, audio=(chunk,), errors=(error,)).audio == ()
    [change] = dogs.take()
    assert change.cause == "audio: OSError: device unplugged"
    assert observe(dogs, 0.04, audio=(chunk,)).audio == (chunk,) and dogs.faulty == ()


def test_an_error_of_a_stream_not_watched_is_a_fault_all_the_same() -> None:
    dogs = Watchdogs(CONFIG, nq=7, initial_joints=joints())  # no camera, no tracker, no audio
    error = StreamError(sensor="depth", message="USB: device not accepting address")
    observe(dogs, 0.0, errors=(error,))
    assert dogs.faulty == ("depth",)


def test_a_source_that_reuses_its_buffer_is_checked_as_well() -> None:
    """A driver that writes every frame into the same array: new images pass, the same image
    handed out again (a stuck camera) is refused, whether or not it was copied first."""
    dogs = watchdogs()
    buffer = image(0)
    assert (
        observe(dogs, 0.0, depth=DepthFrame(t=0.0, depth=buffer, camera=CAMERA)).depth is not None
    )
    for i, t in enumerate((0.034, 0.067, 0.1), start=1):
        buffer[:] = image(i)  # the next frame, in place
        assert (
            observe(dogs, t, depth=DepthFrame(t=t, depth=buffer, camera=CAMERA)).depth is not None
        )
    assert dogs.faulty == ()
    stuck = observe(dogs, 0.134, depth=DepthFrame(t=0.134, depth=buffer, camera=CAMERA))
    assert stuck.depth is None and "the very image" in dogs.take()[0].cause
    fresh = watchdogs()  # stuck from the first reuse on: the fingerprint sees it
    same = image(5)
    observe(fresh, 0.0, depth=DepthFrame(t=0.0, depth=same, camera=CAMERA))
    assert observe(fresh, 0.034, depth=DepthFrame(t=0.034, depth=same, camera=CAMERA)).depth is None
    assert "the very image" in fresh.take()[0].cause
