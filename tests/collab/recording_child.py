"""The data of every tick of a test recording; run as a script, a writer that is then killed.

`python tests/collab/recording_child.py DIR` writes 2.9 s of session time into DIR, prints
"written" and waits to be killed (test_recording.py's crash test); the tests import the same
functions to know what the recording must hold.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

from collab.recording import RecordingWriter
from perception.camera import Camera, Intrinsics, look_at
from perception.skeleton import Skeleton

FloatArray = np.ndarray
IntArray = np.ndarray

CAMERA = Camera(
    intrinsics=Intrinsics(width=32, height=24, fx=26.25, fy=26.25, cx=15.5, cy=11.5),
    T_world_camera=look_at(np.array([2.0, 0.5, 1.5]), np.array([0.5, 0.0, 0.5])),
)
PERIOD_S = 0.001  # [s] control tick


def skeleton_at(tick: int) -> Skeleton:
    rng = np.random.default_rng(tick)
    tracked = tick % 7 != 3
    noisy = rng.normal(0.0, 1.5, size=(20, 3))  # [m]
    # the simulated tracker's 0.1 mm steps, k / 1e4 m
    positions = np.round(noisy * 1e4) / 1e4 if tracked else np.zeros((20, 3))
    confidence = np.where(rng.random(20) < 0.8, 1.0, 0.5) if tracked else np.zeros(20)
    return Skeleton(
        t=tick * PERIOD_S,
        positions=positions,
        confidence=confidence,
        tracked=tracked,
        frame="camera",
    )


def audio_at(tick: int) -> IntArray:
    """A 20 ms chunk (320 samples at 16 kHz)."""
    return np.random.default_rng(10_000 + tick).integers(-32768, 32768, 320).astype(np.int16)


def depth_at(tick: int) -> FloatArray:
    """[m] on the 1 mm grid of the simulated camera, a fifth of the pixels without a reading."""
    rng = np.random.default_rng(20_000 + tick)
    depth = (rng.integers(500, 4500, size=(24, 32)) / 1000.0).astype(np.float32)
    depth[rng.random((24, 32)) < 0.2] = np.nan
    return depth


def write_tick(writer: RecordingWriter, tick: int) -> None:
    """Skeletons at 30 Hz, audio every 20 ms, depth at 10 Hz, a timeline entry every 0.25 s."""
    t = tick * PERIOD_S
    if tick % 33 == 0:
        writer.skeleton(tick, skeleton_at(tick))
    if tick % 20 == 0:
        writer.audio(t, audio_at(tick))
    if tick % 100 == 0:
        writer.depth(tick, t, depth_at(tick))
    if tick % 250 == 0:
        writer.timeline(t, tick, "mode", f"tick {tick}", {"tick": tick, "t": t})
        writer.truth_event(t, "scripted", "mark", {"n": tick})


if __name__ == "__main__":
    writer = RecordingWriter(
        Path(sys.argv[1]), config={"name": "crash"}, robot="lwr4", camera=CAMERA, calibration=""
    )
    for tick in range(2900):
        write_tick(writer, tick)
    print("written", flush=True)
    time.sleep(60)  # never closed: killed here
