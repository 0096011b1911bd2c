"""`collab eval contact`: detection, isolation and force estimation against simulated truth.

Three parts, all seeded (docs/contact.md defines every number):
1. contacts: pushes of 5-40 N on random points of links 3-7 of a moving arm, each on its own
   simulated arm whose masses and friction differ from the nominal model;
2. free motion: minutes of motion with no contact, counting false detections;
3. the Orocos KDL external-wrench estimator test's setup (collab.evals.kdl_wrench).
"""

from __future__ import annotations

import argparse
import json
import math
import time
from dataclasses import asdict
from pathlib import Path
from typing import Any

from collab.arguments import non_negative_int, seconds

NAME = "contact"
HELP = "contact detection, isolation and force estimation against simulated ground truth"

TARGETS = {
    "detection_delay_ms_p95": 10.0,  # [ms] for contacts of 10 N and more
    "force_error_rel_median": 0.10,
    "force_error_rel_p95": 0.20,
    "false_positives": 0,
    "kdl_setup_max_force_error_n": 0.5,  # [N]
}
FREE_MOTION_ARMS = 5
KDL_REPEATS = 5


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--json", action="store_true", help="print the results as JSON")
    parser.add_argument(
        "--seed", type=non_negative_int, default=0, metavar="N", help="base seed (default 0)"
    )
    parser.add_argument(
        "--contacts",
        type=non_negative_int,
        default=30,
        metavar="N",
        help="number of seeded contacts (default 30)",
    )
    parser.add_argument(
        "--free-motion",
        type=seconds,
        default=600.0,
        metavar="S",
        help=f"simulated seconds of free motion, over {FREE_MOTION_ARMS} arms (default 600)",
    )
    parser.add_argument(
        "--calibration",
        type=Path,
        metavar="FILE.toml",
        help="contact calibration to evaluate (default: the one shipped for lwr4)",
    )
    parser.add_argument("--quiet", action="store_true", help="no progress bars")


def run(args: argparse.Namespace) -> int:
    import numpy as np

    from collab.config import SimConfig
    from collab.contact_calibration import (
        default_calibration_path,
        load_contact_calibration,
        rest_posture,
        simulated_cell,
    )
    from collab.evals.contact_trials import TrialSettings, run_contact_trial, run_free_motion
    from collab.evals.kdl_wrench import DURATION_S as KDL_DURATION_S
    from collab.evals.kdl_wrench import run_kdl_setup
    from collab.progress import ProgressBar
    from perception.robot import RobotModel

    path = args.calibration or default_calibration_path("lwr4")
    calibration = load_contact_calibration(path)
    nominal = RobotModel.default()
    sim = SimConfig()
    settings = TrialSettings()
    base = 10_000 * (args.seed + 1)  # the calibration's arms are seeds 1000-1007
    wall_start = time.perf_counter()

    def bar(label: str) -> ProgressBar | None:
        return None if args.quiet else ProgressBar(f"contact eval: {label}")

    progress = bar(f"{args.contacts} contacts")
    trials = []
    for i in range(args.contacts):
        if progress is not None:
            progress(i / max(args.contacts, 1))
        trials.append(
            run_contact_trial(nominal, calibration, seed=base + i, sim=sim, settings=settings)
        )
    if progress is not None:
        progress(1.0)

    progress = bar(f"{args.free_motion:g} s of free motion")
    runs = []
    for j in range(FREE_MOTION_ARMS):

        def arm_progress(fraction: float, j: int = j) -> None:
            if progress is not None:
                progress((j + fraction) / FREE_MOTION_ARMS)

        runs.append(
            run_free_motion(
                nominal,
                calibration,
                seed=base + 5000 + j,
                duration_s=args.free_motion / FREE_MOTION_ARMS,
                sim=sim,
                settings=settings,
                progress=arm_progress,
            )
        )
    if progress is not None:
        progress(1.0)

    kdl = run_kdl_setup(nominal, calibration, seed=base, repeats=KDL_REPEATS)
    cell = simulated_cell(
        nominal,
        seed=base + 9000,
        sim=sim,
        friction_spread=settings.friction_spread,
        q0=rest_posture(),
        period_s=settings.period_s,
    )
    kdl_model_error = run_kdl_setup(
        nominal,
        calibration,
        seed=base,
        repeats=KDL_REPEATS,
        true=cell.arm.model,
        true_friction=cell.arm.friction,
    )
    wall = time.perf_counter() - wall_start

    def stat(values: list[float], q: float) -> float:
        finite = [v for v in values if math.isfinite(v)]
        return float(np.percentile(finite, q)) if finite else math.nan

    strong = [t for t in trials if t.force_n >= 10.0]
    weak = [t for t in trials if t.force_n < 10.0]
    observable = [t.settled for t in trials if t.settled.force_observable]
    observable_end = [t.hold_end for t in trials if t.hold_end.force_observable]
    located = [t.settled for t in trials if t.settled.located_observable]
    sim_time = (
        sum(t.duration_s for t in trials)
        + sum(r.duration_s for r in runs)
        + (len(kdl) + len(kdl_model_error)) * KDL_DURATION_S
    )
    results: dict[str, Any] = {
        "seed": args.seed,
        "calibration": str(path),
        "gain_1_s": calibration.gain_1_s,
        "thresholds_nm": list(calibration.thresholds_nm),
        "contacts": len(trials),
        "contacts_10n_or_more": len(strong),
        "detection_delay_ms_p95": stat([t.delay_ms for t in strong], 95),
        "detection_delay_ms_max": stat([t.delay_ms for t in strong], 100),
        "detection_delay_ms_median": stat([t.delay_ms for t in strong], 50),
        "detection_delay_ms_p95_below_10n": stat([t.delay_ms for t in weak], 95),
        "detected_within_10_ms_10n_or_more": _fraction(
            t.detected and not t.early and t.delay_ms <= 10.0 for t in strong
        ),
        "missed_contacts": sum(not t.detected for t in trials),
        "missed_contacts_10n_or_more": sum(not t.detected for t in strong),
        # Contacts whose true joint torques never reach a threshold: no threshold test sees them.
        "contacts_below_thresholds": sum(t.torque_ratio < 1.0 for t in trials),
        "early_detections": sum(t.early for t in trials),
        "isolation_accuracy": _fraction(t.settled.isolated_link == t.link for t in trials),
        # The isolated link is the contact's or one before it: the bound holds.
        "isolation_bound_holds": _fraction(
            t.settled.isolated_link is not None
            and nominal.link_joint(t.settled.isolated_link) <= nominal.link_joint(t.link)
            for t in trials
        ),
        "force_observable_fraction": len(observable) / len(trials) if trials else math.nan,
        "force_error_rel_median": stat([e.force_error_rel for e in observable], 50),
        "force_error_rel_p95": stat([e.force_error_rel for e in observable], 95),
        "force_error_rel_median_hold_end": stat([e.force_error_rel for e in observable_end], 50),
        "force_error_rel_p95_hold_end": stat([e.force_error_rel for e in observable_end], 95),
        "located_point_error_m_median": stat([t.settled.located_point_error_m for t in trials], 50),
        "located_observable_fraction": len(located) / len(trials) if trials else math.nan,
        "located_observable_point_error_m_median": stat(
            [e.located_point_error_m for e in located], 50
        ),
        "located_observable_force_error_rel_median": stat(
            [e.located_force_error_rel for e in located], 50
        ),
        "false_positives": sum(r.false_positives for r in runs),
        "free_motion_s": sum(r.duration_s for r in runs),
        "free_motion_largest_ratio": max((r.largest_ratio for r in runs), default=math.nan),
        "kdl_setup_max_force_error_n": max(t.force_error_n for t in kdl),
        "kdl_setup_max_moment_error_nm": max(t.moment_error_nm for t in kdl),
        "kdl_setup_trials": len(kdl),
        "kdl_setup_model_error_max_force_error_n": max(t.force_error_n for t in kdl_model_error),
        "kdl_setup_model_error_max_moment_error_nm": max(
            t.moment_error_nm for t in kdl_model_error
        ),
        "sim_time_s": sim_time,
        "wall_time_s": wall,
        "real_time_factor": sim_time / wall,
    }
    results["targets"] = TARGETS
    results["targets_met"] = {key: _met(results[key], target) for key, target in TARGETS.items()}
    results["per_contact"] = [asdict(t) for t in trials]
    if args.json:
        print(json.dumps(_finite(results), indent=2))
    else:
        print(_table(results))
    return 0


def _fraction(flags: Any) -> float:
    values = list(flags)
    return sum(values) / len(values) if values else math.nan


def _met(value: float, target: float) -> bool:
    return bool(math.isfinite(value) and value <= target)


def _finite(value: Any) -> Any:
    """JSON has no NaN: it becomes null."""
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: _finite(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_finite(v) for v in value]
    return value


def _table(results: dict[str, Any]) -> str:
    rows = [
        ("detection delay p95, contacts >= 10 N", "detection_delay_ms_p95", "{:.1f} ms"),
        ("detection delay max, contacts >= 10 N", "detection_delay_ms_max", "{:.1f} ms"),
        (
            "detected within 10 ms, contacts >= 10 N",
            "detected_within_10_ms_10n_or_more",
            "{:.0%}",
        ),
        ("missed contacts (all forces)", "missed_contacts", "{}"),
        ("contacts below every threshold", "contacts_below_thresholds", "{}"),
        ("isolation accuracy (link)", "isolation_accuracy", "{:.0%}"),
        ("isolation: link bound holds", "isolation_bound_holds", "{:.0%}"),
        ("force observable (rank check)", "force_observable_fraction", "{:.0%}"),
        ("force error median, 50 ms after the peak", "force_error_rel_median", "{:.1%}"),
        ("force error p95, 50 ms after the peak", "force_error_rel_p95", "{:.1%}"),
        ("force error median, end of 0.3 s hold", "force_error_rel_median_hold_end", "{:.1%}"),
        ("force error p95, end of 0.3 s hold", "force_error_rel_p95_hold_end", "{:.1%}"),
        ("point from the residual: error median", "located_point_error_m_median", "{:.3f} m"),
        ("false positives in free motion", "false_positives", "{}"),
        ("free motion: largest |r| / threshold", "free_motion_largest_ratio", "{:.2f}"),
        ("KDL setup: max force error", "kdl_setup_max_force_error_n", "{:.3f} N"),
        ("KDL setup: max moment error", "kdl_setup_max_moment_error_nm", "{:.3f} Nm"),
        (
            "KDL setup with model error: max force error",
            "kdl_setup_model_error_max_force_error_n",
            "{:.3f} N",
        ),
    ]
    width = max(len(label) for label, _, _ in rows)
    lines = [
        f"contact eval, seed {results['seed']}: {results['contacts']} contacts, "
        f"{results['free_motion_s']:g} s of free motion, {results['kdl_setup_trials']} KDL "
        f"trials, {results['wall_time_s']:.0f} s wall"
    ]
    for label, key, fmt in rows:
        value = results[key]
        text = "n/a" if isinstance(value, float) and not math.isfinite(value) else fmt.format(value)
        target = ""
        if key in TARGETS:
            met = results["targets_met"][key]
            target = f"  target <= {fmt.format(TARGETS[key])}: {'met' if met else 'NOT MET'}"
        lines.append(f"  {label:<{width}}  {text}{target}")
    return "\n".join(lines)
