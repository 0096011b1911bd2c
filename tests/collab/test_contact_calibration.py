"""Calibrating the residual: offline equals online, and the thresholds cover free motion."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from collab.config import SimConfig
from collab.contact_calibration import (
    CalibrationSettings,
    default_calibration_path,
    free_motion,
    load_contact_calibration,
    residual_with_friction,
    rest_posture,
    save_contact_calibration,
    simulated_cell,
)
from collab.evals.contact_trials import TrialSettings, run_free_motion
from collab.sim.motion import RandomJointMotion
from perception.errors import CollabError
from perception.friction import FrictionModel
from perception.residual import MomentumResidual
from perception.robot import RobotModel


@pytest.fixture(scope="module")
def robot() -> RobotModel:
    return RobotModel.default()


def test_the_offline_residual_with_friction_is_the_online_one(robot: RobotModel) -> None:
    settings = CalibrationSettings(seeds=(7,), duration_s=0.5)
    u, dq = free_motion(robot, seed=7, settings=settings, sim=SimConfig())
    friction = FrictionModel(viscous_nm_s_rad=(0.5,) * 7, coulomb_nm=(0.8,) * 7)
    offline = residual_with_friction(u, dq, friction, np.exp(-settings.gain_1_s * 0.001))
    # The same run, online, with the friction model in the residual.
    q0 = rest_posture()
    cell = simulated_cell(
        robot,
        seed=7,
        sim=SimConfig(),
        friction_spread=settings.friction_spread,
        q0=q0,
        period_s=0.001,
    )
    motion = RandomJointMotion(
        robot=robot, q0=q0, period_s=0.001, rng=np.random.default_rng(8), speed_fraction=0.4
    )
    online = MomentumResidual(
        robot=robot, gain_1_s=settings.gain_1_s, period_s=0.001, friction=friction
    )
    online.reset(cell.read(0, 0.0).joints)
    rows = []
    for tick in range(len(u)):
        cell.command(motion.step())
        rows.append(np.array(online.update(cell.read(tick + 1, 0.0).joints)))
    np.testing.assert_allclose(offline, np.array(rows), atol=1e-9)


def test_the_shipped_thresholds_cover_free_motion_of_an_arm_they_never_saw(
    robot: RobotModel,
) -> None:
    calibration = load_contact_calibration(default_calibration_path("lwr4"))
    assert calibration.gain_1_s == 300.0
    assert all(
        t > m
        for t, m in zip(calibration.thresholds_nm, calibration.free_motion_max_nm, strict=True)
    )
    run = run_free_motion(
        robot, calibration, seed=424242, duration_s=10.0, sim=SimConfig(), settings=TrialSettings()
    )
    assert run.false_positives == 0
    assert run.largest_ratio < 1.0


def test_the_file_is_written_whole_and_read_back(tmp_path: Path) -> None:
    calibration = load_contact_calibration(default_calibration_path())
    path = tmp_path / "mine.toml"
    save_contact_calibration(path, calibration)
    assert load_contact_calibration(path) == calibration
    assert [p.name for p in tmp_path.iterdir()] == ["mine.toml"]
    with pytest.raises(CollabError, match=r"folder .*nowhere does not exist"):
        save_contact_calibration(tmp_path / "nowhere" / "x.toml", calibration)
    with pytest.raises(CollabError, match="cannot read contact calibration"):
        load_contact_calibration(tmp_path / "missing.toml")


def test_bad_settings_are_refused() -> None:
    with pytest.raises(CollabError, match="margin must be >= 1"):
        CalibrationSettings(margin=0.5)
    with pytest.raises(CollabError, match="at least one arm"):
        CalibrationSettings(seeds=())


def test_a_robot_of_its_own_takes_the_calibration_beside_its_body_file(tmp_path: Path) -> None:
    assert default_calibration_path("lwr4").name == "lwr4_contact.toml"
    assert load_contact_calibration(default_calibration_path("lwr4")).robot == "lwr4"
    assert default_calibration_path(str(tmp_path / "mine.toml")) == tmp_path / "mine_contact.toml"
