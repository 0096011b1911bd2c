"""`collab eval depth`: depth-space distances against the simulator's true distances.

Cases: every control point whose true distance to the person is below rho (less the noise
allowance, so that the region's edge does not count), on (a) every depth
frame of the default scenario and (b) a sweep of hand positions around the tool. A case counts
when the person's nearest point to the control point is visible to the camera (the ideal image
shows the person there, at that depth). The depth-space distance must be conservative: never
larger than the true distance by more than the sensor allows, 3 sigma(z) + 2 pixels at depth z.
A visible point inside the self-filter's grown robot (the person touching a link) is the robot's
by design: such cases are counted apart, with their violations.
"""

from __future__ import annotations

import argparse
import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from collab.arguments import non_negative_int, positive_int
from perception.errors import CollabError

NAME = "depth"
HELP = "depth-space distances against the true distances (conservative?)"

FloatArray = np.ndarray


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--sweep",
        type=positive_int,
        default=300,
        metavar="N",
        help="hand positions around the tool",
    )
    parser.add_argument("--seed", type=non_negative_int, default=0)
    parser.add_argument("--plot", type=Path, metavar="FILE.svg", help="write the error histogram")
    parser.add_argument("--json", action="store_true", help="print JSON instead of a table")


@dataclass
class Cases:
    error: list[float] = field(default_factory=list)  # [m] depth space - true, visible cases
    tolerance: list[float] = field(default_factory=list)  # [m] what the noise allows
    hidden: int = 0  # cases whose nearest point the camera cannot see
    # [m] (error, tolerance) of the cases inside the self-filter's grown robot (touching a link)
    self_filtered: list[tuple[float, float]] = field(default_factory=list)


def signed_distance(point: FloatArray, capsules: FloatArray) -> float:
    """[m] from `point` to the nearest capsule's surface (negative inside), capsules (n, 7)."""
    from perception.geometry import point_segment_distance

    p = np.ascontiguousarray(point, dtype=np.float64)
    rows = np.ascontiguousarray(capsules, dtype=np.float64)
    return float(
        min(point_segment_distance(p, c[0:3].copy(), c[3:6].copy())[0] - c[6] for c in rows)
    )


def nearest_body_point(point: FloatArray, capsules: FloatArray) -> FloatArray:
    """[m] the point of the body's surface nearest to `point` (W)."""
    a, b, r = capsules[:, 0:3], capsules[:, 3:6], capsules[:, 6]
    ab = b - a
    s = np.clip(
        np.einsum("ij,ij->i", point - a, ab) / np.maximum(np.einsum("ij,ij->i", ab, ab), 1e-18),
        0,
        1,
    )
    axis = a + s[:, None] * ab
    d = np.linalg.norm(point - axis, axis=1)
    i = int(np.argmin(d - r))
    return np.asarray(axis[i] + (point - axis[i]) / max(d[i], 1e-12) * r[i])


def collect(
    cases: Cases,
    *,
    percept: object,
    truth_cp: FloatArray,
    points: FloatArray,
    capsules: FloatArray,
    camera: object,
    ideal: FloatArray,
    labels: np.ndarray,
    rho: float,
    robot_grown: FloatArray,
) -> None:
    """Add the cases of one frame; `robot_grown` (n, 7) the self-filter's grown capsules: a
    person's point inside them is the robot's by design (touching it, or within the margin)."""
    from collab.sim.scene import PERSON
    from perception.background import kinect_sigma
    from perception.camera import Camera
    from perception.depth_perception import DepthPercept

    assert isinstance(percept, DepthPercept) and isinstance(camera, Camera)
    k = camera.intrinsics
    for i, (true, point) in enumerate(zip(truth_cp, points, strict=True)):
        nearest = nearest_body_point(point, capsules)
        u, v, z = camera.project(nearest[None])
        tolerance = float(3 * kinect_sigma(np.array(z[0])) + 2 * z[0] / k.fx)
        if not true + tolerance < rho:  # at the edge of the region: seen or not, no repulsion
            continue
        ui, vi = round(float(u[0])), round(float(v[0]))
        visible = (
            0 <= ui < k.width
            and 0 <= vi < k.height
            and labels[vi, ui] == PERSON
            and abs(ideal[vi, ui] - z[0]) < 0.03
        )
        if not visible:
            cases.hidden += 1
            continue
        if signed_distance(nearest, robot_grown) < 0:
            cases.self_filtered.append((float(percept.distance[i] - true), tolerance))
            continue
        cases.error.append(float(percept.distance[i] - true))
        cases.tolerance.append(tolerance)


def scenario_cases(seed: int) -> Cases:
    from collab.config import load_session_config
    from collab.session import NullLogger, Session, TickRecord, build_simulated_session

    cases = Cases()

    class Collector(NullLogger):
        def begin(self, session: Session) -> None:
            self.session = session

        def log_tick(self, record: TickRecord) -> None:
            truth, percept, cell = record.truth, record.depth, self.session.cell
            if percept is None or truth is None or truth.person_capsules is None or cell is None:
                return
            assert cell.camera is not None
            q = record.observation.joints.q
            depth = self.session.perception.depth_perception
            assert depth is not None
            collect(
                cases,
                percept=percept,
                truth_cp=truth.cp_distance_m,
                points=self.session.robot.control_point_positions(q),
                capsules=truth.person_capsules,
                camera=cell.camera.camera,
                ideal=cell.camera.ideal,
                labels=cell.camera.labels,
                rho=self.session.config.perception.rho_m,
                robot_grown=depth.self_filter.grown_capsules(q),
            )

    config = load_session_config("coexistence").with_overrides(seed=seed)
    build_simulated_session(config, logger=Collector()).run()
    return cases


def sweep_cases(n: int, seed: int) -> Cases:
    from collab.benchmarks.scenes import hand_near_tool, hand_positions
    from collab.sim.contact_physics import body_contacts
    from perception.depth_perception import DepthPerception

    scene = hand_near_tool(seed)
    assert scene.cell.camera is not None
    sensor = scene.cell.camera
    perception = DepthPerception(
        camera=sensor.camera, robot=scene.robot, background=scene.background
    )
    robot_caps = scene.robot.capsules_world(scene.q)
    robot_rows = np.concatenate([robot_caps.a, robot_caps.b, robot_caps.radius[:, None]], axis=1)
    points = scene.robot.control_point_positions(scene.q)
    radii = np.array(scene.robot.control_point_radius)
    cases = Cases()
    rng = np.random.default_rng(seed)
    for i, hand in enumerate(hand_positions(scene, n=n, rng=rng)):
        frame, capsules = scene.frame(hand, t=i / 30)
        percept = perception.update(frame, scene.q)
        cp = np.empty(len(points))
        body_contacts(
            robot_rows,
            capsules,
            points,
            radii,
            3000.0,
            0.0,
            np.zeros((len(robot_rows), len(capsules))),
            0.001,
            np.zeros((len(robot_rows), 3)),
            np.zeros((len(robot_rows), 3)),
            np.zeros(len(robot_rows), dtype=np.int64),
            cp,
        )
        collect(
            cases,
            percept=percept,
            truth_cp=cp,
            points=points,
            capsules=capsules,
            camera=sensor.camera,
            ideal=sensor.ideal,
            labels=sensor.labels,
            rho=perception.config.space.rho_m,
            robot_grown=perception.self_filter.grown_capsules(scene.q),
        )
    return cases


def summarise(cases: Cases) -> dict[str, object]:
    error, tolerance = np.array(cases.error), np.array(cases.tolerance)
    finite = np.isfinite(error)
    over = error > tolerance
    return {
        "cases": len(error),
        "hidden_cases": cases.hidden,
        # visible, but inside the self-filter's grown robot (touching a link): masked by design
        "self_filtered_cases": len(cases.self_filtered),
        "self_filtered_violations": sum(e > t for e, t in cases.self_filtered),
        "self_filtered_max_error_m": max((e for e, _ in cases.self_filtered), default=None),
        "conservative_fraction": float(np.mean(~over)) if len(error) else math.nan,
        "violations": int(over.sum()),
        "missed": int((~finite).sum()),  # visible person within rho, nothing seen
        "error_m": {
            f"p{p}": float(np.percentile(error[finite], p)) if finite.any() else math.nan
            for p in (5, 25, 50, 75, 95)
        },
        "max_excess_over_tolerance_m": float(
            np.max(error[finite] - tolerance[finite], initial=-math.inf)
        ),
    }


def run(args: argparse.Namespace) -> int:
    from collab.svg import histogram_svg, write_svg

    if args.plot is not None and not args.plot.parent.is_dir():
        raise CollabError(f"--plot {args.plot}: folder {args.plot.parent} does not exist")
    scenario = scenario_cases(args.seed)
    sweep = sweep_cases(args.sweep, args.seed)
    result = {"default_scenario": summarise(scenario), "hand_sweep": summarise(sweep)}
    if args.plot is not None:
        errors = np.array(scenario.error + sweep.error)
        write_svg(
            args.plot,
            histogram_svg(
                errors[np.isfinite(errors)],
                title="depth-space distance - true distance (visible cases within rho)",
                x_label="error [m] (negative: conservative)",
                markers=[
                    (0.0, "0"),
                    (float(np.median(scenario.tolerance + sweep.tolerance)), "noise allowance"),
                ],
            ),
        )
    if args.json:
        print(json.dumps(result, indent=2))
        return 0
    print(
        f"{'':22} {'cases':>6} {'hidden':>7} {'in robot':>9} {'conservative':>13} {'missed':>7} "
        f"{'p5':>8} {'p50':>8} {'p95':>8}  [m]"
    )
    for name, r in result.items():
        e = r["error_m"]
        assert isinstance(e, dict)
        print(
            f"{name:22} {r['cases']:6d} {r['hidden_cases']:7d} {r['self_filtered_cases']:9d} "
            f"{r['conservative_fraction']:13.1%} {r['missed']:7d} "
            f"{e['p5']:8.3f} {e['p50']:8.3f} {e['p95']:8.3f}"
        )
    print(
        "in robot: the person's nearest point inside the self-filter's grown robot (touching a "
        "link): the robot's pixels by design, not counted"
    )
    return 0
