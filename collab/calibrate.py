"""`collab calibrate contact`: identify friction and set the residual's thresholds."""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from collab.arguments import non_negative_int, positive_float, positive_int


def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    calibrate = subparsers.add_parser(
        "calibrate",
        help="calibrate the robot's estimators from free-motion runs",
        description="Calibrations written to small TOML files the session reads.",
    )
    kinds = calibrate.add_subparsers(dest="calibration", metavar="KIND", required=True)
    contact = kinds.add_parser(
        "contact",
        help="contact residual: identified friction and per-joint thresholds",
        description=(
            "Run free motion on several simulated arms (each with its own mass and friction "
            "error), identify the joint friction the residual subtracts, and set each joint's "
            "detection threshold to a margin times the largest residual seen. "
            "docs/contact.md describes the procedure and the file."
        ),
    )
    contact.add_argument(
        "--out",
        type=Path,
        default=Path("contact_calibration.toml"),
        metavar="FILE.toml",
        help="where to write the calibration (default: contact_calibration.toml)",
    )
    contact.add_argument(
        "--scenario",
        metavar="SCENARIO",
        help="take the robot and the simulated arm's errors from this scenario (default: demo)",
    )
    contact.add_argument(
        "--arms", type=positive_int, default=8, metavar="N", help="simulated arms (default 8)"
    )
    contact.add_argument(
        "--duration",
        type=positive_float,
        default=60.0,
        metavar="S",
        help="simulated seconds of free motion per arm (default 60)",
    )
    contact.add_argument(
        "--gain", type=positive_float, default=300.0, metavar="K", help="K_I [1/s] (default 300)"
    )
    contact.add_argument(
        "--margin",
        type=positive_float,
        default=2.0,
        metavar="M",
        help="threshold = M x the largest |r| seen, M >= 1 (default 2)",
    )
    contact.add_argument(
        "--first-seed",
        type=non_negative_int,
        default=1000,
        metavar="N",
        help="seed of the first arm (1000)",
    )
    contact.add_argument("--quiet", action="store_true", help="no progress bar")
    contact.set_defaults(handler=_calibrate_contact)


def _calibrate_contact(args: argparse.Namespace) -> int:
    from collab.config import load_session_config
    from collab.contact_calibration import (
        CalibrationSettings,
        calibrate_contact,
        save_contact_calibration,
    )
    from collab.progress import ProgressBar
    from collab.session import load_robot

    config = load_session_config(args.scenario)
    robot = load_robot(config.robot.model)
    settings = CalibrationSettings(
        seeds=tuple(range(args.first_seed, args.first_seed + args.arms)),
        duration_s=args.duration,
        gain_1_s=args.gain,
        margin=args.margin,
        control_rate_hz=config.control_rate_hz,
    )
    progress = (
        None
        if args.quiet
        else ProgressBar(f"calibrate contact: {args.arms} arms x {args.duration:g} s")
    )
    start = time.perf_counter()
    calibration = calibrate_contact(
        robot,
        robot_name=Path(config.robot.model).stem,
        settings=settings,
        sim=config.sim,
        progress=progress,
    )
    save_contact_calibration(args.out, calibration)
    wall = time.perf_counter() - start
    simulated = args.arms * args.duration
    print(f"contact calibration: {args.out} ({simulated:g} s simulated in {wall:.0f} s)")
    print(f"  thresholds [Nm]        {list(calibration.thresholds_nm)}")
    print(f"  free-motion max |r|    {list(calibration.free_motion_max_nm)}")
    print(f"  viscous [Nm s/rad]     {list(calibration.friction.viscous_nm_s_rad)}")
    print(f"  Coulomb [Nm]           {list(calibration.friction.coulomb_nm)}")
    return 0
