"""`collab eval depth` on a small sweep: it finds cases, and the distances are conservative."""

from __future__ import annotations

import numpy as np

from collab.evals.depth import nearest_body_point, summarise, sweep_cases


def test_the_nearest_body_point_is_on_the_surface() -> None:
    capsules = np.array([[0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.1]])
    point = nearest_body_point(np.array([0.5, 0.5, 0.0]), capsules)
    np.testing.assert_allclose(point, [0.5, 0.1, 0.0])


def test_a_small_sweep_is_conservative() -> None:
    result = summarise(sweep_cases(25, seed=3))
    assert result["cases"] > 20
    assert result["missed"] == 0
    assert result["conservative_fraction"] == 1.0
