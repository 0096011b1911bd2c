"""`collab eval avoidance` on one scenario: a hand coming straight at the tool at 1 m/s, with the
default safety filter and with the pivot (docs/avoidance.md, "The pivot")."""

from __future__ import annotations

from collab.evals.avoidance import evaluate


def test_without_the_pivot_the_tool_backs_away_from_a_hand_coming_head_on() -> None:
    result = evaluate(
        ["approach_front_1.0"], ("depth_space", "depth_space_pivot"), (), progress=False
    )
    rows = {row["method"]: row for row in result["scenarios"]}
    plain, pivot = rows["depth_space"], rows["depth_space_pivot"]
    assert not plain["collision"] and not pivot["collision"]
    # the pivot turns the retreat sideways: the hand comes closer with it (measured 78 vs 38 mm)
    assert plain["min_true_distance_m"] > pivot["min_true_distance_m"] + 0.02  # [m]
    assert plain["task_cycles"] == pivot["task_cycles"] == 1.0
