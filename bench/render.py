"""Benchmark the depth renderer on the default cell at 640x480: fast against brute force.

Prints a table (`--json`: the numbers as JSON). The brute-force caster runs on a 1/8-size image
(its per-pixel cost does not depend on the size) and is scaled to 640x480.

    python bench/render.py [--frames N] [--json]
"""

from __future__ import annotations

import argparse
import json
import time
from collections.abc import Callable

import numpy as np

from collab.arguments import positive_int
from collab.config import load_session_config
from collab.sim.cell import build_cell
from collab.sim.scene import static_scene
from perception.camera import Camera
from perception.render import render_depth, render_depth_reference
from perception.robot import RobotModel

T_S = 8.0  # [s] into the default scenario: the person at the table, reaching towards the robot


def median_ms(work: Callable[[], object], repeat: int) -> float:
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        work()
        times.append(time.perf_counter() - start)
    return float(np.median(times) * 1e3)


def main() -> None:
    parser = argparse.ArgumentParser(description="Benchmark the depth renderer.")
    parser.add_argument("--frames", type=positive_int, default=50, help="frames timed per row")
    parser.add_argument("--json", action="store_true", help="print JSON instead of a table")
    args = parser.parse_args()

    config = load_session_config("coexistence")
    robot = RobotModel.default()
    cell = build_cell(
        config, nominal=robot, q0=np.radians(config.robot.q0_deg), rng=np.random.default_rng(0)
    )
    assert cell.camera is not None
    sensor, camera = cell.camera, cell.camera.camera
    moving = cell.moving_primitives(cell._person_at(T_S))
    scene = static_scene(config.scene) + moving
    small = Camera(intrinsics=camera.intrinsics.scaled(8), T_world_camera=camera.T_world_camera)
    rows = {
        "fast: whole scene": median_ms(lambda: render_depth(camera, scene), args.frames),
        "fast: moving bodies over the cached static scene": median_ms(
            lambda: render_depth(camera, moving, background=sensor.background), args.frames
        ),
        "simulated Kinect frame (render, noise, shadows)": median_ms(
            lambda: sensor.capture(T_S, moving), args.frames
        ),
        "brute force: whole scene (scaled from 80x60)": median_ms(
            lambda: render_depth_reference(small, scene), 1
        )
        * 64,
    }
    k = camera.intrinsics
    pixels = k.width * k.height
    if args.json:
        print(json.dumps({"pixels": pixels, "ms_per_frame": rows}, indent=2))
        return
    print(f"depth rendering {k.width}x{k.height}, default cell at {T_S} s, median of {args.frames}")
    print(f"{'':52} {'ms/frame':>10} {'Mpixel/s':>9}")
    for name, ms in rows.items():
        print(f"{name:52} {ms:10.2f} {pixels / ms / 1e3:9.1f}")
    whole, brute = rows["fast: whole scene"], rows["brute force: whole scene (scaled from 80x60)"]
    print(f"the fast renderer is {brute / whole:,.0f}x the brute-force caster on the whole scene")


if __name__ == "__main__":
    main()
