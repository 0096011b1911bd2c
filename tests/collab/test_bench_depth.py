"""`collab bench depth --json`: the keys the issue asks for, on a short run of the real scene."""

from __future__ import annotations

import json

import pytest

from collab.cli import main

KEYS = (
    "control_points_per_s",
    "reference_control_points_per_s",
    "frame_ms_median",
    "kdtree_frame_ms_median",
    "kdtree_fast_build_frame_ms_median",
    "frame_hand_left_out_ms_median",
    "max_abs_diff_m",
)


def test_the_bench_reports_every_key_and_fast_equals_reference(
    capsys: pytest.CaptureFixture[str],
) -> None:
    assert main(["bench", "depth", "--json", "--frames", "3", "--reference-frames", "1"]) == 0
    result = json.loads(capsys.readouterr().out)
    for key in KEYS:
        assert result[key] > 0 or key == "max_abs_diff_m", key
    assert result["max_abs_diff_m"] <= 1e-6  # [m]
    assert result["frames"] == 3 and result["control_points"] == 8
    assert result["obstacle_points_within_rho_median"] > 100  # the hand is near the tool
