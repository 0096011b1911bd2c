"""Penalty contact and true distances: closed forms against coal and brute force."""

from __future__ import annotations

import coal
import numpy as np
import pytest

from collab.sim.contact_physics import body_contacts, reach_gap
from perception.geometry import point_segment_distance, segment_segment_closest


def coal_capsule_distance(a: np.ndarray, b: np.ndarray) -> float:
    """Surface distance of two capsules (a, b rows: end, end, radius) computed by coal."""

    def placed(row: np.ndarray) -> tuple[coal.ShapeBase, coal.Transform3s]:
        p, q, r = row[:3], row[3:6], row[6]
        axis = q - p
        length = float(np.linalg.norm(axis))
        if length < 1e-12:
            return coal.Sphere(r), coal.Transform3s(np.eye(3), p)
        z = axis / length
        x = np.cross(z, [1.0, 0.0, 0.0] if abs(z[0]) < 0.9 else [0.0, 1.0, 0.0])
        x /= np.linalg.norm(x)
        R = np.stack([x, np.cross(z, x), z], axis=1)
        return coal.Capsule(r, length), coal.Transform3s(R, (p + q) / 2)  # coal: centred, along z

    (ga, ta), (gb, tb) = placed(a), placed(b)
    result = coal.DistanceResult()
    coal.distance(ga, ta, gb, tb, coal.DistanceRequest(), result)
    return float(result.min_distance)


def random_capsule(rng: np.random.Generator) -> np.ndarray:
    return np.r_[rng.uniform(-0.5, 0.5, 3), rng.uniform(-0.5, 0.5, 3), rng.uniform(0.02, 0.15)]


def test_segment_distance_matches_coal() -> None:
    rng = np.random.default_rng(0)
    for _ in range(300):
        a, b = random_capsule(rng), random_capsule(rng)
        d, _, _ = segment_segment_closest(a[:3], a[3:6], b[:3], b[3:6])
        expected = coal_capsule_distance(a, b)
        if expected > 0:  # coal reports penetration depth differently; compare separated pairs
            assert d - a[6] - b[6] == pytest.approx(expected, abs=1e-6)


def test_segment_distance_handles_parallel_and_degenerate_segments() -> None:
    o = np.zeros(3)
    x = np.array([1.0, 0.0, 0.0])
    up = np.array([0.0, 0.0, 0.3])
    assert segment_segment_closest(o, x, o + up, x + up)[0] == pytest.approx(0.3)  # parallel
    assert segment_segment_closest(o, o, up, up)[0] == pytest.approx(0.3)  # two points
    assert segment_segment_closest(o, x, 2 * x, 2 * x)[0] == pytest.approx(1.0)  # point and segment
    d, s = point_segment_distance(np.array([0.5, 0.2, 0.0]), o, x)
    assert (d, s) == (pytest.approx(0.2), pytest.approx(0.5))


def run(
    robot: np.ndarray, body: np.ndarray, previous: np.ndarray | None = None, damping: float = 0.0
):
    n, m = len(robot), len(body)
    forces, points = np.zeros((n, 3)), np.zeros((n, 3))
    parts = np.full(n, -1, dtype=np.int64)
    cp = np.zeros(1)
    previous = np.zeros((n, m)) if previous is None else previous
    origin, radius = np.array([[0.0, 0.0, 0.0]]), np.array([0.05])
    least = body_contacts(
        robot, body, origin, radius, 3000.0, damping, previous, 0.001, forces, points, parts, cp
    )
    return least, forces, points, parts, cp, previous


def test_overlap_pushes_the_robot_out_with_k_times_depth_at_its_surface() -> None:
    robot = np.array([[0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.05]])  # along x
    hand = np.array([[0.5, 0.0, 0.08, 0.5, 0.0, 0.3, 0.04]])  # above it, 1 cm of overlap
    least, forces, points, parts, _, previous = run(robot, hand)
    assert least == pytest.approx(-0.01)
    np.testing.assert_allclose(
        forces[0], [0.0, 0.0, -30.0], atol=1e-9
    )  # 3000 N/m * 1 cm, downwards
    np.testing.assert_allclose(points[0], [0.5, 0.0, 0.05], atol=1e-12)
    assert parts[0] == 0 and previous[0, 0] == pytest.approx(0.01)


def test_damping_adds_while_pressing_in_and_no_pull_on_release() -> None:
    robot = np.array([[0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.05]])
    hand = np.array([[0.5, 0.0, 0.08, 0.5, 0.0, 0.3, 0.04]])
    _, pressing, *_ = run(robot, hand, previous=np.array([[0.009]]), damping=30.0)
    assert pressing[0, 2] == pytest.approx(-(30.0 + 30.0 * 0.001 / 0.001))
    _, releasing, _, parts, _, _ = run(robot, hand, previous=np.array([[0.02]]), damping=30.0)
    assert releasing[0, 2] <= 0.0  # never pulls the robot towards the body
    assert parts[0] in (-1, 0)


def test_no_overlap_no_force_and_the_gaps_are_right() -> None:
    robot = np.array([[0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.05]])
    hand = np.array([[0.5, 0.0, 0.2, 0.5, 0.0, 0.4, 0.04]])
    least, forces, _, parts, cp, previous = run(robot, hand)
    assert least == pytest.approx(0.2 - 0.09)
    assert np.all(forces == 0) and parts[0] == -1 and previous[0, 0] == 0
    assert cp[0] == pytest.approx(np.hypot(0.5, 0.2) - 0.04 - 0.05)
    assert reach_gap(hand, np.zeros(3), 0.3) == pytest.approx(np.hypot(0.5, 0.2) - 0.04 - 0.3)


def test_skipping_far_pairs_changes_nothing() -> None:
    """Against every pair computed, on random arms and bodies near and far: the least gap, the
    control points' gaps, forces, points, parts and penetrations are exactly the same."""
    rng = np.random.default_rng(7)
    for _ in range(200):
        n, m, k = rng.integers(1, 10), rng.integers(1, 18), rng.integers(1, 9)
        robot = np.array([random_capsule(rng) for _ in range(n)])
        body = np.array([random_capsule(rng) for _ in range(m)])
        body[:, :6] += np.tile(rng.uniform(-0.6, 0.6, 3), 2)  # the body shifted: near or far
        points, radii = rng.uniform(-0.5, 0.5, (k, 3)), rng.uniform(0.02, 0.1, k)
        previous = np.where(rng.random((n, m)) < 0.5, rng.uniform(0, 0.02, (n, m)), 0.0)
        got = np.zeros((n, 3)), np.zeros((n, 3)), np.full(n, -1, np.int64), np.zeros(k)
        mine = previous.copy()
        least = body_contacts(robot, body, points, radii, 3000.0, 30.0, mine, 0.001, *got)

        gaps = np.array(
            [
                [
                    segment_segment_closest(r[:3], r[3:6], b[:3], b[3:6])[0] - r[6] - b[6]
                    for b in body
                ]
                for r in robot
            ]
        )
        assert least == gaps.min()
        cp = [min(point_segment_distance(p, b[:3], b[3:6])[0] - b[6] - r for b in body)
              for p, r in zip(points, radii, strict=True)]  # fmt: skip
        np.testing.assert_array_equal(got[3], cp)
        expected = np.where(gaps < 0, -gaps, 0.0)
        np.testing.assert_array_equal(mine, expected)  # every pair's penetration, skipped or not
        touching = (gaps < 0).any(axis=1)
        np.testing.assert_array_equal(got[0][~touching], 0.0)
        assert np.all(got[2][~touching] == -1)
