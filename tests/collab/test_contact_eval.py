"""`collab calibrate contact` and `collab eval contact` end to end, small."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np

from collab.contact_calibration import default_calibration_path, load_contact_calibration
from collab.evals.kdl_wrench import TOLERANCE, run_kdl_setup
from perception.robot import RobotModel

KEYS = (
    "detection_delay_ms_p95",
    "isolation_accuracy",
    "force_error_rel_median",
    "force_error_rel_p95",
    "false_positives",
    "kdl_setup_max_force_error_n",
)


def collab(*args: str, cwd: Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "collab", *args],
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=300,
    )


def test_calibrate_writes_a_file_the_estimator_reads(tmp_path: Path) -> None:
    result = collab(
        "calibrate",
        "contact",
        "--arms",
        "1",
        "--duration",
        "1",
        "--out",
        "c.toml",
        "--quiet",
        cwd=tmp_path,
    )
    assert result.returncode == 0, result.stderr
    assert "thresholds [Nm]" in result.stdout
    calibration = load_contact_calibration(tmp_path / "c.toml")
    assert calibration.gain_1_s == 300.0
    assert "1 simulated arms" in calibration.source


def test_eval_prints_every_documented_key(tmp_path: Path) -> None:
    result = collab(
        "eval",
        "contact",
        "--json",
        "--contacts",
        "2",
        "--free-motion",
        "2",
        "--quiet",
        cwd=tmp_path,
    )
    assert result.returncode == 0, result.stderr
    results = json.loads(result.stdout)
    for key in KEYS:
        assert key in results
    assert len(results["per_contact"]) == 2
    assert results["free_motion_s"] == 2.0
    assert results["kdl_setup_trials"] == 15


def test_eval_refuses_a_missing_calibration(tmp_path: Path) -> None:
    result = collab("eval", "contact", "--calibration", "nope.toml", "--quiet", cwd=tmp_path)
    assert result.returncode == 2
    assert "cannot read contact calibration nope.toml" in result.stderr


def test_the_kdl_setup_is_met_on_the_exact_model() -> None:
    calibration = load_contact_calibration(default_calibration_path())
    trials = run_kdl_setup(RobotModel.default(), calibration, seed=3, repeats=1)
    assert [t.case for t in trials] == [0, 1, 2]
    assert max(t.force_error_n for t in trials) < TOLERANCE
    assert np.isfinite([t.moment_error_nm for t in trials]).all()
