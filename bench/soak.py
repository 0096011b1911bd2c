"""A long simulated session: memory stays flat and the 1 kHz tick within its budget.

The default cell (the arm on its pick-and-place task, the depth camera at 640x480 and 30 Hz, the
tracker) with a person who comes to the table, reaches into the robot's workspace, leaves and
stays away a while, over and over, for `--minutes` of simulated time (30 by default; the
simulator runs faster than real time). Prints a line every simulated minute, then:

- memory: the process's resident size after the first simulated minute and at the end, and the
  growth between them (the target: under 50 MB);
- per-tick compute (CPU time: on a shared machine wall time measures the other processes too)
  after the first simulated minute (the first has the start-up: compiled
  kernels loaded, caches filled): mean, p99 and max of the whole tick, of the ticks without a
  depth frame, and of the phases (the sensors: the simulator rendering the camera and tracking
  the person; the session's own work; the arm: the simulator integrating it), and the share of
  ticks over the 1 ms budget.

    python bench/soak.py [--minutes 30] [--record DIR] [--json]
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))  # this checkout's collab, whatever is installed

from collab.arguments import positive_float  # noqa: E402
from collab.config import SessionConfig  # noqa: E402
from collab.session import Logger, Session, build_simulated_session  # noqa: E402
from collab.sim.settings import HumanConfig, MotionConfig  # noqa: E402
from collab.tick_times import PHASES, TickTimes  # noqa: E402

BUDGET_S = 0.001  # [s] one control period at 1 kHz
GROWTH_LIMIT_MB = 50.0

#: One visit of the person: about 38 s, of which about 19 s near the robot.
VISIT = (
    MotionConfig(kind="walk", to_m=(1.15, 0.1), speed_m_s=1.0),
    MotionConfig(kind="turn", yaw_deg=180.0),
    MotionConfig(kind="stand", duration_s=2.0),
    MotionConfig(kind="reach", hand="right", to_m=(0.55, 0.0, 0.3), speed_m_s=0.5, duration_s=3.0),
    MotionConfig(kind="retract", hand="right", speed_m_s=0.5),
    MotionConfig(kind="sway", duration_s=6.0),
    MotionConfig(kind="walk", to_m=(2.9, 1.9), speed_m_s=1.0),
    MotionConfig(kind="stand", duration_s=15.0),  # away, out of the camera's view
)


def soak_config(minutes: float) -> SessionConfig:
    visits = int(minutes * 60 / 30) + 1  # more visits than fit: the person never runs out
    return SessionConfig(
        name="soak",
        duration_s=minutes * 60.0,
        human=HumanConfig(
            enabled=True, start_m=(2.9, 1.9), start_yaw_deg=200.0, motions=VISIT * visits
        ),
    )


def rss_mb() -> float:
    """[MB] the process's resident set size now."""
    with open("/proc/self/statm") as statm:
        pages = int(statm.read().split()[1])
    return pages * os.sysconf("SC_PAGE_SIZE") / 1e6


class Progress:
    """A line a simulated minute: time, wall time, resident size; after the first minute the
    session's tick times are taken (`session.times`)."""

    def __init__(self, duration_s: float, session: Session) -> None:
        self.duration_s = duration_s
        self.session = session
        self.times = TickTimes()
        self.start = time.perf_counter()
        self.next_minute = 1
        self.rss: dict[int, float] = {}  # [MB] at each simulated minute

    def __call__(self, fraction: float) -> None:
        t = fraction * self.duration_s
        while t >= 60.0 * self.next_minute - 1e-9:
            self.rss[self.next_minute] = rss_mb()
            if self.next_minute == 1:
                self.session.times = self.times
            wall = time.perf_counter() - self.start
            print(
                f"  {self.next_minute:3d} min simulated in {wall:7.1f} s: "
                f"resident {self.rss[self.next_minute]:.1f} MB",
                file=sys.stderr,
                flush=True,
            )
            self.next_minute += 1


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument(
        "--minutes", type=positive_float, default=30.0, help="simulated minutes (30)"
    )
    parser.add_argument("--record", type=Path, metavar="DIR", help="record the session here")
    parser.add_argument("--json", action="store_true", help="print the results as JSON")
    args = parser.parse_args()
    if not args.minutes >= 2:
        parser.error("--minutes must be at least 2 (growth is measured after the first)")
    config = soak_config(args.minutes)
    logger: Logger | None = None
    if args.record is not None:
        from collab.recorder import SessionRecorder

        logger = SessionRecorder(args.record, config=config)
    session = build_simulated_session(config, logger=logger)
    progress = Progress(config.duration_s, session)
    print(f"soak: {args.minutes:g} simulated minutes", file=sys.stderr, flush=True)
    summary = session.run(progress=progress)
    times = progress.times
    progress(1.0)
    end_mb = rss_mb()
    first_mb = progress.rss[1]
    result: dict[str, Any] = {
        "minutes": args.minutes,
        "wall_s": round(summary.wall_time_s, 1),
        "real_time_factor": round(summary.real_time_factor, 2),
        "ticks": summary.ticks,
        "modes": [m["mode"] for m in summary.modes],
        "task_cycles": summary.task_cycles,
        "collisions": summary.collisions,
        "faults": len(summary.faults),
        "rss_after_1_min_mb": round(first_mb, 1),
        "rss_end_mb": round(end_mb, 1),
        "rss_max_mb": round(max([*progress.rss.values(), end_mb]), 1),
        "growth_mb": round(end_mb - first_mb, 1),
        "ticks_ms": {},
    }
    for phase in PHASES:
        stats = times.stats(phase, budget_s=BUDGET_S)
        result["ticks_ms"][phase] = {
            "mean": round(1e3 * stats.mean_s, 4),
            "p99": round(1e3 * stats.p99_s, 3),
            "max": round(1e3 * stats.max_s, 2),
            "over_budget": round(stats.over_s, 4),
        }
    if args.json:
        print(json.dumps(result, indent=2))
    else:
        _table(result)
    return 0 if result["growth_mb"] < GROWTH_LIMIT_MB else 1


def _table(result: dict[str, Any]) -> None:
    print(
        f"soak: {result['minutes']:g} min simulated in {result['wall_s']:.0f} s "
        f"(real-time factor {result['real_time_factor']:.2f}), {result['ticks']} ticks, "
        f"{result['task_cycles']} task cycles, {result['collisions']} collision ticks, "
        f"{result['faults']} watchdog changes; modes {' -> '.join(result['modes'])}"
    )
    print(
        f"memory: {result['rss_after_1_min_mb']:.1f} MB after the first minute, "
        f"{result['rss_end_mb']:.1f} MB at the end (max {result['rss_max_mb']:.1f} MB): "
        f"growth {result['growth_mb']:+.1f} MB (limit {GROWTH_LIMIT_MB:g} MB)"
    )
    print(f"{'per tick [ms]':<19} {'mean':>8} {'p99':>8} {'max':>8} {'> 1 ms':>8}")
    for phase, stats in result["ticks_ms"].items():
        print(
            f"{phase:<19} {stats['mean']:8.4f} {stats['p99']:8.3f} {stats['max']:8.2f} "
            f"{stats['over_budget']:8.2%}"
        )


if __name__ == "__main__":
    sys.exit(main())
