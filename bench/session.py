"""The session loop's speed: scenarios with and without Rerun logging, in one run.

    taskset -c 0 python bench/session.py [--duration S] [SCENARIO ...]

For each scenario (default: the arm alone without the camera, `pick_and_place` with it,
`coexistence`, `demo`) the session runs twice, without a logger and with the Rerun logger
writing a temporary `.rrd` at the default rates. The table gives the real-time factor by the
wall clock (what `collab run --summary` reports) and by the process's CPU time (every thread,
Rerun's included), which on a shared machine is the one that measures this program alone, and
the CPU time per 1 kHz tick against its 1 ms budget.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from collab.arguments import seconds  # noqa: E402
from collab.config import SessionConfig, load_session_config  # noqa: E402
from collab.session import build_simulated_session  # noqa: E402
from collab.sim.settings import CameraConfig  # noqa: E402
from collab.viz import RerunLogger  # noqa: E402

ARM_ONLY = "arm only (pick_and_place, no camera)"


def config_of(name: str, duration_s: float | None) -> SessionConfig:
    if name == ARM_ONLY:
        config = load_session_config("pick_and_place")
        config = dataclasses.replace(config, camera=CameraConfig(enabled=False))
    else:
        config = load_session_config(name)
    return config.with_overrides(duration_s=duration_s) if duration_s else config


def measure(config: SessionConfig, *, log: bool, folder: Path) -> tuple[float, float]:
    """(wall, cpu) seconds of the loop alone, startup excluded."""
    logger = None
    if log:
        logger = RerunLogger(
            config=config.viz,
            control_period_s=config.period_s,
            save=folder / "bench.rrd",
            recording_name=config.name,
        )
    session = build_simulated_session(config, logger=logger)
    wall, cpu = time.perf_counter(), time.process_time()
    session.run()
    return time.perf_counter() - wall, time.process_time() - cpu


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("scenarios", nargs="*", default=None)
    parser.add_argument("--duration", type=seconds, default=None, help="simulated seconds each")
    args = parser.parse_args()
    names = args.scenarios or [ARM_ONLY, "pick_and_place", "coexistence", "demo"]
    print(f"{'scenario':<40}{'logging':>8}{'sim s':>7}{'RTF wall':>10}{'RTF cpu':>9}{'us/tick':>9}")
    with tempfile.TemporaryDirectory() as folder:
        for name in names:
            config = config_of(name, args.duration)
            for log in (False, True):
                wall, cpu = measure(config, log=log, folder=Path(folder))
                sim = config.duration_s
                ticks = round(sim / config.period_s)
                print(
                    f"{name:<40}{'on' if log else 'off':>8}{sim:7.0f}{sim / wall:10.2f}"
                    f"{sim / cpu:9.2f}{cpu / ticks * 1e6:9.0f}",
                    flush=True,
                )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
