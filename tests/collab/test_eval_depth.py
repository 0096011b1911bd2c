"""`collab eval depth` on a small sweep: it finds cases, and the distances are conservative."""

from __future__ import annotations

import numpy as np

from collab.evals.depth import nearest_body_point, signed_distance, summarise, sweep_cases


def test_the_nearest_body_point_is_on_the_surface() -> None:
    capsules = np.array([[0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.1]])
    point = nearest_body_point(np.array([0.5, 0.5, 0.0]), capsules)
    np.testing.assert_allclose(point, [0.5, 0.1, 0.0])


def test_a_small_sweep_is_conservative() -> None:
    result = summarise(sweep_cases(25, seed=3))
    assert result["cases"] > 20
    assert result["missed"] == 0
    assert result["conservative_fraction"] == 1.0


def test_a_point_inside_a_capsule_has_a_negative_distance() -> None:
    capsules = np.array([[0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.1], [0.0, 1.0, 0.0, 1.0, 1.0, 0.0, 0.2]])
    assert signed_distance(np.array([0.5, 0.05, 0.0]), capsules) == np.float64(-0.05)
    assert abs(signed_distance(np.array([2.0, 1.0, 0.0]), capsules) - 0.8) < 1e-12
