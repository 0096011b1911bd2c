"""`collab eval avoidance`: every scenario with every method, in one run.

Methods: `depth_space` (the safety filter of the seed), `depth_space_pivot` (the same with the
pivot method at the tool), `none` (no avoidance) and `speed_scaling` (MoveIt Servo's collision
monitor on the same depth-space distances). Per scenario and method:
the least true robot-person distance, whether they touched (`collision`), for how long, the task
cycles done (fractions for the cycle under way) and the largest joint jerk of the reference.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from behaviours.avoidance import AvoidanceConfig

NAME = "avoidance"
HELP = "avoidance scenarios with depth_space (with and without the pivot), none, speed_scaling"
METHODS = ("depth_space", "depth_space_pivot", "none", "speed_scaling")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--tracks",
        nargs="+",
        type=Path,
        metavar="FILE",
        default=(),
        help="add scenarios from skeleton tracks (Kinect CSV)",
    )
    parser.add_argument("--only", nargs="+", metavar="NAME", help="run only these scenarios")
    parser.add_argument("--methods", nargs="+", choices=METHODS, default=METHODS)
    parser.add_argument("--json", action="store_true", help="print JSON instead of a table")


def with_method(avoidance: AvoidanceConfig, method: str) -> AvoidanceConfig:
    """The avoidance config of one of METHODS: depth_space_pivot is depth_space with the pivot."""
    if method == "depth_space_pivot":
        return dataclasses.replace(avoidance, method="depth_space", use_pivot=True)
    return dataclasses.replace(avoidance, method=method)


def run_one(config: Any) -> dict[str, Any]:
    """One session; the numbers of the eval."""
    from collab.session import NullLogger, TickRecord, build_simulated_session

    class Jerk(NullLogger):
        def __init__(self) -> None:
            self.previous: np.ndarray | None = None
            self.largest = 0.0

        def log_tick(self, record: TickRecord) -> None:
            ddq = record.reference.ddq
            if self.previous is not None:
                self.largest = max(
                    self.largest, float(np.max(np.abs(ddq - self.previous))) / config.period_s
                )
            self.previous = ddq

    jerk = Jerk()
    summary = build_simulated_session(config, logger=jerk).run()
    return {
        "min_true_distance_m": summary.min_true_distance_m,
        "collision": bool(summary.collisions),
        "contact_time_s": summary.contact_time_s,
        "task_cycles": round(summary.task_progress, 3),
        "max_joint_jerk": round(jerk.largest, 2),  # [rad/s^3]
        "real_time_factor": summary.real_time_factor,
    }


def evaluate(
    names: list[str] | None, methods: tuple[str, ...], tracks: tuple[Path, ...], progress: bool
) -> dict[str, Any]:
    from collab.evals.avoidance_scenarios import (
        base_config,
        scenarios,
        tool_trajectory,
        track_scenario,
    )
    from perception.skeleton import read_skeleton_csv

    for path in tracks:  # read now: a bad file is an error before minutes of other scenarios
        read_skeleton_csv(path)
    base = base_config()
    suite = scenarios(tool_trajectory(base), base) + [
        track_scenario(path, base, name=f"user_{path.name}") for path in tracks
    ]
    if names:
        unknown = set(names) - {s.name for s in suite}
        if unknown:
            from perception.errors import CollabError

            raise CollabError(
                f"no scenario {sorted(unknown)}; scenarios: {', '.join(s.name for s in suite)}"
            )
        suite = [s for s in suite if s.name in names]
    rows = []
    total = len(suite) * len(methods)
    for i, scenario in enumerate(suite):
        for j, method in enumerate(methods):
            if progress:
                print(
                    f"[{i * len(methods) + j + 1}/{total}] {scenario.name} {method}",
                    file=sys.stderr,
                    flush=True,
                )
            config = dataclasses.replace(
                scenario.config, avoidance=with_method(scenario.config.avoidance, method)
            )
            rows.append({"name": scenario.name, "method": method, **run_one(config)})
    summary = {}
    for method in methods:
        mine = [r for r in rows if r["method"] == method]
        distances = [r["min_true_distance_m"] for r in mine if r["min_true_distance_m"] is not None]
        summary[method] = {
            "collisions": sum(r["collision"] for r in mine),
            "task_cycles": round(sum(r["task_cycles"] for r in mine), 3),
            "min_true_distance_m": min(distances) if distances else None,
        }
    return {"scenarios": rows, "summary": summary}


def run(args: argparse.Namespace) -> int:
    result = evaluate(args.only, tuple(args.methods), tuple(args.tracks), progress=True)
    if args.json:
        print(json.dumps(result, indent=2))
        return 0
    print(
        f"{'scenario':26} {'method':14} {'min d [m]':>9} {'contact':>8} {'cycles':>7} "
        f"{'max jerk':>9}"
    )
    for r in result["scenarios"]:
        d = r["min_true_distance_m"]
        print(
            f"{r['name']:26} {r['method']:14} {d if d is not None else float('nan'):9.3f} "
            f"{r['contact_time_s'] or 0.0:7.3f}s {r['task_cycles']:7.2f} "
            f"{r['max_joint_jerk']:9.1f}"
        )
    print()
    for method, s in result["summary"].items():
        print(
            f"{method:14} collisions in {s['collisions']} scenarios, "
            f"{s['task_cycles']} task cycles, least distance {s['min_true_distance_m']:.3f} m"
        )
    return 0
