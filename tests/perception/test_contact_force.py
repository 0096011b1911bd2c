"""Isolation and the contact force from the residual, with the rank check."""

from __future__ import annotations

import numpy as np
import pytest

from perception.contact_force import force_from_residual, isolate
from perception.robot import RobotModel

Q = np.radians([10.0, -30.0, 20.0, 80.0, -20.0, -70.0, 30.0])
#: A point on the surface of each link (link frame) with a force whose torque on the link's own
#: joint is well above zero (a push off the joint's axis).
POINTS = {
    "link_1": (0.07, 0.0, 0.2),
    "link_2": (0.07, 0.1, 0.0),
    "link_3": (0.07, 0.0, 0.3),
    "link_4": (0.07, -0.1, 0.0),
    "link_5": (0.065, 0.0, 0.3),
    "link_6": (0.07, 0.0, 0.0),
    "link_7": (0.04, 0.0, 0.12),
}
FORCE = np.array([8.0, -15.0, 10.0])  # [N] in W


@pytest.mark.parametrize("k", range(1, 8))
def test_a_contact_is_isolated_on_its_own_link(robot: RobotModel, k: int) -> None:
    link = f"link_{k}"
    J = robot.point_jacobian(Q, link, np.array(POINTS[link]))
    tau = J.T @ FORCE
    assert abs(tau[k - 1]) > 0.1  # [Nm] the choice of point and force is fair
    assert isolate(tau, np.full(7, 0.05)) == k
    assert isolate(np.zeros(7), np.full(7, 0.05)) == 0


def test_the_force_is_recovered_on_a_well_conditioned_contact(robot: RobotModel) -> None:
    J = robot.point_jacobian(Q, "link_7", np.array(POINTS["link_7"]))
    estimate = force_from_residual(J, J.T @ FORCE, min_singular=0.03)
    assert estimate.observable
    assert estimate.singular_min > 0.05  # [m]
    np.testing.assert_allclose(estimate.force, FORCE, atol=1e-9)
    assert estimate.misfit_nm < 1e-9
    # A residual error e becomes at most e / s_min of force error.
    error = np.random.default_rng(0).normal(scale=0.05, size=7)
    noisy = force_from_residual(J, J.T @ FORCE + error, min_singular=0.03)
    assert np.linalg.norm(noisy.force - FORCE) <= np.linalg.norm(error) / estimate.singular_min


def test_the_rank_check_flags_what_the_joints_cannot_see(robot: RobotModel) -> None:
    # Two joints behind link 2: a 3D force has a direction no joint feels.
    J = robot.point_jacobian(Q, "link_2", np.array(POINTS["link_2"]))
    estimate = force_from_residual(J, J.T @ FORCE, min_singular=0.03)
    assert not estimate.observable
    assert estimate.singular_min < 1e-9
    # Link 3: the LWR's three shoulder axes meet in one point, so a push along the line to
    # that point gives no torque at all: rank 2 whatever the posture.
    J3 = robot.point_jacobian(Q, "link_3", np.array(POINTS["link_3"]))
    shoulder = robot.link_pose(Q, "link_3")[:3, 3]
    point = robot.link_pose(Q, "link_3") @ np.array([*POINTS["link_3"], 1.0])
    along = (point[:3] - shoulder) / np.linalg.norm(point[:3] - shoulder)
    np.testing.assert_allclose(J3.T @ along, 0.0, atol=1e-12)
    estimate = force_from_residual(J3, J3.T @ (10.0 * along + FORCE), min_singular=0.03)
    assert not estimate.observable
    # What is observable is still right: the force less its unobservable part.
    np.testing.assert_allclose(estimate.force, FORCE - (FORCE @ along) * along, atol=1e-9)


def test_a_tool_wrench_is_recovered_through_the_tool_jacobian(robot: RobotModel) -> None:
    J = robot.tool_jacobian(Q)
    wrench = np.array([5.0, -3.0, 12.0, 0.4, -0.2, 0.6])  # [N, Nm]
    estimate = force_from_residual(J, J.T @ wrench, min_singular=1e-6)
    assert estimate.observable
    np.testing.assert_allclose(estimate.force, wrench, atol=1e-9)
