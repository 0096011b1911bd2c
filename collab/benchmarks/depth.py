"""`collab bench depth`: the depth-space pipeline against its reference and a k-d tree pipeline.

The standard scene: the default cell at 640x480, the robot at its home pose with its 8 control
points, the person's right hand within rho of the tool (a new hand position and a new noisy frame
each round). On one core (run it under `taskset -c 0`), in one run, on the same frames:

- `control_points_per_s`: the fast depth-space distances (whole region of surveillance, every
  pixel, exact) for all control points, per second;
- `reference_control_points_per_s`: the plain reference, one pixel at a time;
- `frame_ms_median`: a whole frame: self-filter, background, specks, obstacle rows, all control
  points, repulsive vectors and the pivot velocity;
- `kdtree_frame_ms_median`: the Cartesian alternative on the same obstacle pixels: back-project to a
  point cloud, build a scipy cKDTree, query every control point's nearest point and the points
  within rho, and sum the repulsive vectors (the same self-filter and background included);
- `kdtree_fast_build_frame_ms_median`: the same with the tree built by midpoint splits and without
  shrinking its cells (`balanced_tree=False, compact_nodes=False`: scipy's options for a faster
  build and slower queries, which pay when a tree serves one frame);
- `frame_hand_left_out_ms_median`: a whole frame in contactless collaboration: the collaborating
  hand (a 15 cm ball at it) left out of the obstacles of the tool links' control points, the
  other points' distances computed again with it;
- `max_abs_diff_m`: the largest difference between fast and reference distances.
"""

from __future__ import annotations

import argparse
import json
import time
from collections.abc import Callable
from functools import partial

import numpy as np

from collab.arguments import non_negative_int, positive_int

NAME = "depth"
HELP = "benchmark depth-space distances: fast, reference and a k-d tree pipeline"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--frames", type=positive_int, default=60, metavar="N", help="frames timed (default 60)"
    )
    parser.add_argument(
        "--reference-frames",
        type=positive_int,
        default=3,
        metavar="N",
        help="frames for the slow reference",
    )
    parser.add_argument("--seed", type=non_negative_int, default=0)
    parser.add_argument("--json", action="store_true", help="print JSON instead of a table")


def _timed(work: Callable[[], object]) -> float:
    start = time.perf_counter()
    work()
    return time.perf_counter() - start


def kdtree_pipeline(
    perception: object, frame: object, q: np.ndarray, *, fast_build: bool = False
) -> np.ndarray:
    """Nearest distances and repulsive vectors from a point cloud and a cKDTree (camera frame);
    `fast_build`: built with midpoint splits, its cells not shrunk to the points."""
    from scipy.spatial import cKDTree

    from perception.depth_perception import DepthPerception

    assert isinstance(perception, DepthPerception)
    rows = perception.obstacles(frame, q)  # type: ignore[arg-type]
    camera, space = perception.camera, perception.config.space
    k = camera.intrinsics
    v = np.repeat(np.arange(k.height), np.diff(rows.row_start))
    u, z = rows.columns, rows.depths
    cloud = np.stack([(u - k.cx) / k.fx * z, (v - k.cy) / k.fy * z, z], axis=1)
    points = camera.to_camera(perception.robot.control_point_positions(q))
    out = np.zeros((len(points), 4))
    if len(cloud) == 0:
        out[:, 0] = np.inf
        return out
    tree = cKDTree(cloud, balanced_tree=not fast_build, compact_nodes=not fast_build)
    nearest, _ = tree.query(points)
    for i, (p, r) in enumerate(zip(points, perception.radii, strict=True)):
        near = tree.query_ball_point(p, space.rho_m + r)
        gap = nearest[i] - r
        out[i, 0] = gap
        if near:
            diff = p - cloud[near]
            D = np.linalg.norm(diff, axis=1)
            keep = D > 0
            weights = space.v_max_m_s / (
                1 + np.exp((np.maximum(D[keep] - r, 0) * (2 / space.rho_m) - 1) * space.alpha)
            )
            direction = (weights[:, None] * diff[keep] / D[keep, None]).sum(axis=0)
            magnitude = space.v_max_m_s / (
                1 + np.exp((max(gap, 0) * (2 / space.rho_m) - 1) * space.alpha)
            )
            out[i, 1:] = magnitude * direction / max(np.linalg.norm(direction), 1e-12)
    return out


def run(args: argparse.Namespace) -> int:
    from collab.benchmarks.scenes import hand_near_tool, hand_positions
    from collab.config import CollaborationConfig
    from perception.depth_perception import DepthPerception
    from perception.depth_space import (
        DepthSpaceResult,
        ObstacleRows,
        distances_fast,
        distances_reference,
    )

    try:
        import scipy  # noqa: F401
    except ImportError:
        print(
            "collab bench depth needs scipy for the k-d tree pipeline: "
            "pip install 'collab[bench]' (or pip install scipy)"
        )
        return 2
    rng = np.random.default_rng(args.seed)
    scene = hand_near_tool(args.seed)
    assert scene.cell.camera is not None
    camera = scene.cell.camera.camera
    perception = DepthPerception(camera=camera, robot=scene.robot, background=scene.background)
    k = camera.intrinsics
    space = perception.config.space
    hands = hand_positions(scene, n=args.frames + 1, rng=rng)
    frames = [scene.frame(h, t=i / 30)[0] for i, h in enumerate(hands)]
    q = scene.q
    points = camera.to_camera(scene.robot.control_point_positions(q))
    n_points = len(points)

    # warm up every compiled kernel on one frame
    perception.update(frames[0], q)
    kdtree_pipeline(perception, frames[0], q)

    size = (k.width, k.height)
    intrinsics = {"fx": k.fx, "fy": k.fy, "cx": k.cx, "cy": k.cy}

    def fast(rows: ObstacleRows) -> DepthSpaceResult:
        return distances_fast(rows, size, points, perception.radii, **intrinsics, params=space)

    fast_build = partial(kdtree_pipeline, fast_build=True)
    fast_build(perception, frames[0], q)
    collaboration = CollaborationConfig()
    tool_points = scene.robot.control_points_on(collaboration.tool_links)
    # Each frame through every pipeline in turn, so that a slower spell of the machine slows
    # them alike; each finds the frame in the cache as warm as the others (the frame's obstacles
    # found once before each k-d tree pass, as before the depth-space frame).
    distance_s, frame_s, kdtree_s, kdtree_fast_build_s, in_rho = [], [], [], [], []
    hand_left_out_s = []
    for frame, hand in zip(frames[1:], hands[1:], strict=True):
        rows = perception.obstacles(frame, q)
        distance_s.append(_timed(partial(fast, rows)))
        frame_s.append(_timed(partial(perception.update, frame, q)))
        left_out = partial(
            perception.update, frame, q, allowed=(hand[None], collaboration.allowed_radius_m),
            allowed_points=tool_points,
        )  # fmt: skip
        hand_left_out_s.append(_timed(left_out))
        perception.obstacles(frame, q)
        kdtree_s.append(_timed(partial(kdtree_pipeline, perception, frame, q)))
        perception.obstacles(frame, q)
        kdtree_fast_build_s.append(_timed(partial(fast_build, perception, frame, q)))
        in_rho.append(int(fast(rows).count.sum()))
    reference_s, diffs = [], []
    for frame in frames[1 : 1 + args.reference_frames]:
        rows = perception.obstacles(frame, q)
        obstacles = rows.to_image(k.width, k.height)
        start = time.perf_counter()
        reference = distances_reference(
            obstacles, points, perception.radii, **intrinsics, params=space
        )
        reference_s.append(time.perf_counter() - start)
        result_fast = fast(rows)
        finite = np.isfinite(reference.distance)
        diffs.append(
            float(
                np.max(
                    np.abs(reference.distance[finite] - result_fast.distance[finite]), initial=0.0
                )
            )
        )
        diffs.append(
            float(np.max(np.abs(reference.repulsive - result_fast.repulsive), initial=0.0))
        )

    result: dict[str, object] = {
        "control_points_per_s": n_points / float(np.median(distance_s)),
        "reference_control_points_per_s": n_points / float(np.median(reference_s)),
        "frame_ms_median": float(np.median(frame_s) * 1e3),
        "kdtree_frame_ms_median": float(np.median(kdtree_s) * 1e3),
        "kdtree_fast_build_frame_ms_median": float(np.median(kdtree_fast_build_s) * 1e3),
        "frame_hand_left_out_ms_median": float(np.median(hand_left_out_s) * 1e3),
        "max_abs_diff_m": max(diffs),
        "control_points": n_points,
        "frames": len(frames) - 1,
        "obstacle_points_within_rho_median": float(np.median(in_rho)),
        "image": [k.width, k.height],
    }
    result["speedup_vs_kdtree"] = float(np.median(kdtree_s)) / float(np.median(frame_s))
    result["speedup_vs_kdtree_fast_build"] = float(np.median(kdtree_fast_build_s)) / float(
        np.median(frame_s)
    )
    if args.json:
        print(json.dumps(result, indent=2))
        return 0
    print(f"depth space, {k.width}x{k.height}, {n_points} control points, hand near the tool")
    print(f"{result['frames']} frames, medians")
    rows_out = [
        ("fast distances (all control points)", f"{result['control_points_per_s']:9,.0f} cp/s"),
        (
            "reference distances (pixel by pixel)",
            f"{result['reference_control_points_per_s']:9,.0f} cp/s",
        ),
    ]
    for name, value in rows_out:
        print(f"{name:44} {value}")
    print(f"{'whole frame, depth space':44} {result['frame_ms_median']:9.2f} ms")
    print(f"{'whole frame, point cloud + cKDTree':44} {result['kdtree_frame_ms_median']:9.2f} ms")
    print(
        f"{'whole frame, the same, fast tree build':44} "
        f"{result['kdtree_fast_build_frame_ms_median']:9.2f} ms"
    )
    print(
        f"{'whole frame, depth space, hand left out':44} "
        f"{result['frame_hand_left_out_ms_median']:9.2f} ms"
    )
    print(f"{'depth space vs k-d tree':44} {result['speedup_vs_kdtree']:9.1f} x")
    print(
        f"{'depth space vs k-d tree, fast build':44} "
        f"{result['speedup_vs_kdtree_fast_build']:9.1f} x"
    )
    print(f"{'max |fast - reference|':44} {result['max_abs_diff_m']:9.1e} m")
    return 0
