"""What one 1 kHz tick of the contact eval costs, stage by stage (prints a table)."""

from __future__ import annotations

import argparse
import time

import numpy as np

from collab.config import SimConfig
from collab.contact_calibration import (
    default_calibration_path,
    load_contact_calibration,
    rest_posture,
    simulated_cell,
)
from collab.sim.motion import RandomJointMotion
from perception.contact import ContactEstimator
from perception.residual import MomentumResidual
from perception.robot import RobotModel

TICKS = 5000
PERIOD_S = 0.001


def main() -> None:
    argparse.ArgumentParser(description=__doc__).parse_args()  # --help, and no stray arguments
    robot = RobotModel.default()
    calibration = load_contact_calibration(default_calibration_path())
    q0 = rest_posture()
    cell = simulated_cell(
        robot, seed=1, sim=SimConfig(), friction_spread=0.2, q0=q0, period_s=PERIOD_S
    )
    motion = RandomJointMotion(robot=robot, q0=q0, period_s=PERIOD_S, rng=np.random.default_rng(2))
    residual = MomentumResidual(
        robot=robot,
        gain_1_s=calibration.gain_1_s,
        period_s=PERIOD_S,
        friction=calibration.friction,
    )
    estimator = ContactEstimator(robot=robot, calibration=calibration, period_s=PERIOD_S)
    stages = {
        "motion (Ruckig)": 0.0,
        "controller + arm step": 0.0,
        "read": 0.0,
        "residual alone": 0.0,
        "contact estimator (free motion)": 0.0,
    }
    for _ in range(TICKS):
        t0 = time.perf_counter()
        reference = motion.step()
        t1 = time.perf_counter()
        cell.command(reference)
        t2 = time.perf_counter()
        joints = cell.read(0, 0.0).joints
        t3 = time.perf_counter()
        residual.update(joints)
        t4 = time.perf_counter()
        estimator.update(joints)
        t5 = time.perf_counter()
        for name, dt in zip(stages, (t1 - t0, t2 - t1, t3 - t2, t4 - t3, t5 - t4), strict=True):
            stages[name] += dt
    loop = sum(v for k, v in stages.items() if k != "residual alone")
    print(f"{'stage':<34}{'us / tick':>10}")
    for name, total in stages.items():
        print(f"{name:<34}{total / TICKS * 1e6:>10.1f}")
    print(f"{'tick (all but the lone residual)':<34}{loop / TICKS * 1e6:>10.1f}")
    print(f"real-time factor at 1 kHz: {TICKS * PERIOD_S / loop:.1f}")


if __name__ == "__main__":
    main()
