"""The safety filter with obstacles: repulsion, joint restrictions, the guard, the baselines."""

from __future__ import annotations

import math

import numpy as np
import pytest

from behaviours.avoidance import (
    AvoidanceConfig,
    SafetyFilter,
    restriction_bounds,
    restriction_bounds_reference,
    restriction_inputs,
    speed_scale,
)
from behaviours.command import TaskCommand
from perception.camera import Camera, Intrinsics
from perception.depth_perception import DepthPercept
from perception.depth_space import DepthSpaceParams, ObstacleRows, repulsive_magnitude
from perception.robot import RobotModel

PERIOD_S = 0.001
Q0 = np.radians([0.0, -30.0, 0.0, 80.0, 0.0, -70.0, 0.0])
SPACE = DepthSpaceParams(v_max_m_s=0.5)


@pytest.fixture(scope="module")
def robot() -> RobotModel:
    return RobotModel.default()


def percept(
    robot: RobotModel, q: np.ndarray, obstacles: dict[int, np.ndarray], t: float = 0.0
) -> DepthPercept:
    """A depth percept with one obstacle point (W) near some control points."""
    n = len(robot.control_points)
    points = robot.control_point_positions(q)
    radii = np.array(robot.control_point_radius)
    distance = np.full(n, np.inf)
    nearest = np.full((n, 3), np.nan)
    count = np.zeros(n, dtype=np.int64)
    repulsive = np.zeros((n, 3))
    for k, obstacle in obstacles.items():
        offset = obstacle - points[k]
        distance[k] = float(np.linalg.norm(offset)) - radii[k]
        nearest[k] = obstacle
        count[k] = 100
        repulsive[k] = -offset / np.linalg.norm(offset) * repulsive_magnitude(distance[k], SPACE)
    empty = ObstacleRows(
        row_start=np.zeros(481, dtype=np.int64),
        columns=np.zeros(0, dtype=np.int64),
        depths=np.zeros(0),
    )
    return DepthPercept(
        t=t,
        distance=distance,
        nearest=nearest,
        count=count,
        repulsive=repulsive,
        repulsive_pivot=repulsive,
        obstacle_pixels=100,
        obstacles=empty,
        camera=Camera(intrinsics=Intrinsics(), T_world_camera=np.eye(4)),
        space=SPACE,
    )


def test_fast_restriction_bounds_equal_the_reference(robot: RobotModel) -> None:
    rng = np.random.default_rng(0)
    for _ in range(100):
        q = rng.uniform(robot.q_min, robot.q_max)
        J = robot.control_point_jacobians(q)
        d = rng.normal(size=(len(J), 3))
        d /= np.linalg.norm(d, axis=1, keepdims=True)
        f = np.where(rng.random(len(J)) < 0.5, rng.uniform(0, 1, len(J)), 0.0)
        fast = restriction_bounds(J, d, f, np.array(robot.dq_max), 0.01)
        reference = restriction_bounds_reference(J, d, f, np.array(robot.dq_max), 0.01)
        np.testing.assert_allclose(fast[0], reference[0], atol=1e-12)
        np.testing.assert_allclose(fast[1], reference[1], atol=1e-12)


def test_the_tool_is_pushed_away_from_a_near_obstacle(robot: RobotModel) -> None:
    tool = robot.tool_pose(Q0)[:3, 3]
    obstacle = tool + np.array([0.15, 0.0, 0.0])  # in front of the tool, towards the person
    safety = SafetyFilter(robot=robot, q0=Q0, period_s=PERIOD_S)
    depth = percept(robot, Q0, {len(robot.control_points) - 1: obstacle})
    for _ in range(300):
        reference = safety.update(TaskCommand(tool_twist=np.zeros(6), posture=Q0), depth=depth)
    moved = robot.tool_pose(reference.q)[:3, 3] - tool
    assert moved[0] < -0.02  # away from the obstacle, along -x
    np.testing.assert_allclose(safety.last_repulsion, depth.repulsive[-1])


def test_a_near_elbow_bounds_the_joints_that_move_it_towards_the_obstacle(
    robot: RobotModel,
) -> None:
    elbow = [cp.name for cp in robot.control_points].index("elbow")
    point = robot.control_point_positions(Q0)[elbow]
    depth = percept(robot, Q0, {elbow: point + np.array([0.0, 0.0, 0.1])})  # just above it
    safety = SafetyFilter(robot=robot, q0=Q0, period_s=PERIOD_S)
    safety.update(TaskCommand(tool_twist=np.zeros(6)), depth=depth)
    free = SafetyFilter(robot=robot, q0=Q0, period_s=PERIOD_S)  # the position limits' bounds alone
    free.update(TaskCommand(tool_twist=np.zeros(6)))
    f = np.linalg.norm(depth.repulsive[elbow]) / SPACE.v_max_m_s
    J = robot.control_point_jacobians(Q0)[elbow]
    s = J.T @ np.linalg.solve(J @ J.T + 1e-4 * np.eye(3), np.array([0.0, 0.0, 1.0]))
    for i in range(robot.nq):
        if s[i] > 1e-3 * np.abs(s).max():
            assert safety.last_upper[i] == pytest.approx(
                min(free.last_upper[i], robot.dq_max[i] * (1 - f))
            )
            assert safety.last_lower[i] == pytest.approx(free.last_lower[i])
        elif s[i] < -1e-3 * np.abs(s).max():
            assert safety.last_lower[i] == pytest.approx(
                max(free.last_lower[i], -robot.dq_max[i] * (1 - f))
            )
            assert safety.last_upper[i] == pytest.approx(free.last_upper[i])
        else:  # joints beyond the elbow do not move it
            assert safety.last_upper[i] == pytest.approx(free.last_upper[i])
            assert safety.last_lower[i] == pytest.approx(free.last_lower[i])
    assert np.any(safety.last_upper < free.last_upper - 1e-6) or np.any(
        safety.last_lower > free.last_lower + 1e-6
    )


@pytest.mark.parametrize("seed", range(8))
def test_no_control_point_moves_towards_an_obstacle_within_the_guard(
    robot: RobotModel, seed: int
) -> None:
    rng = np.random.default_rng(seed)
    for _ in range(40):
        q = rng.uniform(robot.q_min * 0.7, robot.q_max * 0.7)
        safety = SafetyFilter(robot=robot, q0=q, period_s=PERIOD_S)
        points = robot.control_point_positions(q)
        k = int(rng.integers(len(points)))
        direction = rng.normal(size=3)
        direction /= np.linalg.norm(direction)
        gap = rng.uniform(0.0, 0.05)  # within the guard
        obstacle = points[k] + direction * (robot.control_point_radius[k] + gap)
        depth = percept(robot, q, {k: obstacle})
        twist = rng.normal(size=6) * 0.5
        safety.update(
            TaskCommand(tool_twist=twist, posture=rng.uniform(robot.q_min, robot.q_max)),
            depth=depth,
        )
        velocity = robot.control_point_jacobians(q)[k] @ safety.last_target_velocity
        assert velocity @ direction <= 1e-9


@pytest.mark.parametrize("method", ["depth_space", "none", "speed_scaling"])
def test_every_limit_holds_with_obstacles_around(robot: RobotModel, method: str) -> None:
    rng = np.random.default_rng(1)
    safety = SafetyFilter(
        robot=robot, q0=Q0, period_s=PERIOD_S, config=AvoidanceConfig(method=method)
    )
    previous = np.zeros(robot.nq)
    depth = None
    for tick in range(3000):
        if tick % 33 == 0:
            q = safety.reference.q
            points = robot.control_point_positions(q)
            chosen = rng.choice(len(points), size=3, replace=False)
            depth = percept(
                robot,
                q,
                {int(k): points[k] + rng.normal(size=3) * 0.15 for k in chosen},
                t=tick * PERIOD_S,
            )
        if tick % 200 == 0:
            command = TaskCommand(
                tool_twist=rng.normal(scale=0.6, size=6),
                posture=rng.uniform(robot.q_min, robot.q_max),
            )
        ref = safety.update(command, depth=depth, t=tick * PERIOD_S)
        assert np.all(ref.q >= robot.q_min) and np.all(ref.q <= robot.q_max)
        assert np.all(np.abs(ref.dq) <= robot.dq_max * (1 + 1e-9))
        assert np.all(np.abs(ref.ddq) <= robot.ddq_max * (1 + 1e-9))
        assert np.all(np.abs(ref.ddq - previous) / PERIOD_S <= robot.dddq_max * (1 + 1e-6))
        previous = ref.ddq


def test_speed_scaling_is_moveit_servos_law() -> None:
    assert speed_scale(0.5, 0.4) == 1.0 and speed_scale(0.4, 0.4) == 1.0
    assert speed_scale(1e-9, 0.4) == pytest.approx(0.001, rel=1e-6)
    assert speed_scale(0.2, 0.4) == pytest.approx(math.sqrt(0.001))
    assert speed_scale(0.0, 0.4) == 0.0 and speed_scale(-0.1, 0.4) == 0.0


def test_an_old_percept_is_not_used(robot: RobotModel) -> None:
    safety = SafetyFilter(robot=robot, q0=Q0, period_s=PERIOD_S)
    depth = percept(robot, Q0, {7: robot.tool_pose(Q0)[:3, 3] + np.array([0.1, 0.0, 0.0])}, t=0.0)
    assert safety.usable(depth, t=0.1) is depth
    assert safety.usable(depth, t=0.5) is None


def test_an_unknown_method_is_refused() -> None:
    with pytest.raises(ValueError, match="valid: depth_space, none, speed_scaling"):
        AvoidanceConfig(method="magic")


def test_the_restrictions_take_each_near_point_s_direction_and_strength() -> None:
    """The compiled inputs of `restriction_bounds` against the obvious array arithmetic, on
    random percepts with points without obstacles, the tool's point and repulsions past V_max."""
    rng = np.random.default_rng(5)
    for _ in range(300):
        n = int(rng.integers(1, 10))
        points = rng.normal(size=(n, 3))
        nearest = points + rng.normal(0.0, 0.3, (n, 3))
        distance = rng.uniform(0.0, 0.5, n)
        count = rng.integers(0, 3, n)
        none = rng.random(n) < 0.3
        nearest[none], distance[none], count[none] = np.nan, np.inf, 0
        repulsive = rng.normal(0.0, 0.4, (n, 3))
        others = np.arange(n) != n - 1
        v_max = float(rng.choice([0.0, 0.5]))

        directions, f = restriction_inputs(
            points, nearest, distance, count, repulsive, others, v_max
        )

        offsets = nearest - points
        norms = np.linalg.norm(offsets, axis=1)
        near = others & np.isfinite(distance) & (count > 0) & (norms > 1e-9)
        expected_f = np.zeros(n)
        if v_max > 0:
            expected_f[near] = np.linalg.norm(repulsive[near], axis=1) / v_max
        expected = np.zeros((n, 3))
        expected[near] = offsets[near] / norms[near, None]
        np.testing.assert_array_equal(directions, expected)
        np.testing.assert_array_equal(f, np.clip(expected_f, 0.0, 1.0))
