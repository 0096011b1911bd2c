"""Velocity bounds from position limits: a jerk-limited brake from the bound stops in time."""

from __future__ import annotations

import numpy as np
import pytest
from ruckig import ControlInterface, InputParameter, OutputParameter, Result, Ruckig

from behaviours.joint_limits import (
    braking_velocity,
    stopping_displacement,
    velocity_bounds,
    velocity_bounds_fast,
)
from perception.robot import RobotModel


def stopping_distance(v: float, *, a0: float, a_max: float, j_max: float) -> float:
    """How far Ruckig's velocity interface travels from (v, a0) until at rest."""
    otg = Ruckig(1, 0.001)
    inp, out = InputParameter(1), OutputParameter(1)
    inp.control_interface = ControlInterface.Velocity
    inp.current_position, inp.current_velocity, inp.current_acceleration = [0.0], [v], [a0]
    inp.target_velocity, inp.target_acceleration = [0.0], [0.0]
    inp.max_velocity, inp.max_acceleration, inp.max_jerk = [10.0], [a_max], [j_max]
    while otg.update(inp, out) == Result.Working:
        out.pass_to_input(inp)
    return float(out.new_position[0])


def test_stopping_displacement_is_where_ruckig_stops() -> None:
    rng = np.random.default_rng(9)
    for _ in range(300):
        a_max, j_max = rng.uniform(2.0, 10.0), rng.uniform(20.0, 100.0)
        v, a = rng.uniform(-2.0, 2.0), rng.uniform(-a_max, a_max)
        expected = stopping_distance(v, a0=a, a_max=a_max, j_max=j_max)
        # Ruckig's 1 ms discretisation moves the end by up to about v * 1 ms.
        assert stopping_displacement(v, a, a_max, j_max) == pytest.approx(expected, abs=2.5e-3)


def test_a_brake_from_the_smooth_bound_at_rest_acceleration_stops_within_the_room() -> None:
    a_max, j_max = 4.0, 40.0
    for room in (0.001, 0.01, 0.05, 0.2, 0.5, 1.0):
        v = float(
            braking_velocity(
                np.array([room]), acceleration=np.array([0.5 * a_max]), jerk=np.array([j_max])
            )[0]
        )
        assert stopping_distance(v, a0=0.0, a_max=a_max, j_max=j_max) <= room + 1e-9


def test_bounds_are_zero_at_the_limit_and_the_speed_limit_far_from_it() -> None:
    robot = RobotModel.default()
    kwargs = dict(
        q_min=robot.q_min,
        q_max=robot.q_max,
        dq_max=robot.dq_max,
        ddq_max=robot.ddq_max,
        dddq_max=robot.dddq_max,
        margin=0.02,
    )
    lower, upper = velocity_bounds(robot.q_max - 0.02, **kwargs)
    np.testing.assert_allclose(upper, 0.0)
    assert np.all(lower < 0)
    lower, upper = velocity_bounds(np.zeros(7), **kwargs)
    np.testing.assert_allclose(upper, robot.dq_max)
    np.testing.assert_allclose(lower, -robot.dq_max)


def test_fast_bounds_equal_the_reference() -> None:
    robot = RobotModel.default()
    rng = np.random.default_rng(8)
    for _ in range(200):
        q = rng.uniform(robot.q_min - 0.1, robot.q_max + 0.1)
        reference = velocity_bounds(
            q,
            q_min=robot.q_min,
            q_max=robot.q_max,
            dq_max=robot.dq_max,
            ddq_max=robot.ddq_max,
            dddq_max=robot.dddq_max,
            margin=0.02,
            brake_fraction=0.5,
        )
        zeros = np.zeros(7)
        fast = velocity_bounds_fast(
            q,
            zeros,
            zeros,
            robot.q_min,
            robot.q_max,
            robot.dq_max,
            robot.ddq_max,
            robot.dddq_max,
            0.02,
            0.5,
        )
        np.testing.assert_allclose(fast[0], reference[0], atol=1e-12)
        np.testing.assert_allclose(fast[1], reference[1], atol=1e-12)
