"""The pivot method: it turns the repulsive vector towards its change, never changing its size."""

from __future__ import annotations

import math

import numpy as np
import pytest

from perception.obstacle_velocity import PivotFilter, pivot, pivot_all


def angle(a: np.ndarray, b: np.ndarray) -> float:
    return math.acos(float(np.clip(a @ b / np.linalg.norm(a) / np.linalg.norm(b), -1, 1)))


def test_pivot_keeps_the_size_and_turns_towards_the_change_within_the_bounds() -> None:
    rng = np.random.default_rng(0)
    for _ in range(500):
        V, dV = rng.normal(size=3), rng.normal(size=3) * rng.uniform(0.01, 5.0)
        out = pivot(V, dV, dV_R_max=1.0, c=6.0)
        assert np.linalg.norm(out) == pytest.approx(np.linalg.norm(V))
        beta = angle(dV, V)
        if beta >= math.pi / 2:
            np.testing.assert_allclose(out, V)
            continue
        # out = |V| (cos(gamma) a + sin(gamma) v): in the plane of the change and V, at the
        # signed angle gamma from the change, gamma in [2 beta - pi/2, beta]
        a = dV / np.linalg.norm(dV)
        v = V - (V @ a) * a
        v /= np.linalg.norm(v)
        gamma = math.atan2(float(out @ v), float(out @ a))
        assert 2 * beta - math.pi / 2 - 1e-9 <= gamma <= beta + 1e-9
        assert abs(np.linalg.det(np.stack([a, V, out]))) < 1e-9


def test_a_fast_change_turns_more_than_a_slow_one() -> None:
    V = np.array([1.0, 0.0, 0.0])
    slow = pivot(V, np.array([0.3, 0.3, 0.0]), dV_R_max=1.0, c=6.0)
    fast = pivot(V, np.array([3.0, 3.0, 0.0]), dV_R_max=1.0, c=6.0)
    direction = np.array([1.0, 1.0, 0.0])
    assert angle(direction, fast) < angle(direction, slow) < angle(direction, V) + 1e-12


def test_no_change_no_turn() -> None:
    V = np.array([0.1, 0.2, -0.1])
    np.testing.assert_allclose(pivot(V, np.zeros(3), dV_R_max=1.0, c=6.0), V)
    np.testing.assert_allclose(pivot(V, 2 * V, dV_R_max=1.0, c=6.0), V)  # along itself


def test_the_filter_smooths_the_rate_and_forgets_it_when_the_obstacle_goes() -> None:
    f = PivotFilter(1, smoothing_s=0.1)
    f.update(0.0, np.array([[0.1, 0.0, 0.0]]))
    f.update(1 / 30, np.array([[0.1, 0.05, 0.0]]))
    rate = f.rate[0]
    raw = 0.05 * 30
    assert 0 < rate[1] < raw  # smoothed, not the raw difference
    f.update(2 / 30, np.zeros((1, 3)))
    np.testing.assert_allclose(f.rate[0], 0.0)


def test_the_compiled_pivot_equals_the_plain_one() -> None:
    rng = np.random.default_rng(1)
    V, dV = rng.normal(size=(400, 3)), rng.normal(size=(400, 3)) * rng.uniform(0.0, 4.0, (400, 1))
    V[::7] = 0.0
    dV[::5] = 0.0
    expected = np.array([pivot(v, d, dV_R_max=1.0, c=6.0) for v, d in zip(V, dV, strict=True)])
    np.testing.assert_allclose(pivot_all(V, dV, 1.0, 6.0), expected, atol=1e-12)
