"""The contact point from the residual alone: found on the wrist, flagged ambiguous higher up."""

from __future__ import annotations

import numpy as np
import pytest

from perception.contact_point import (
    ContactLocator,
    _fit_samples,
    capsule_surface,
    ray_capsule_entry,
)
from perception.robot import RobotModel

Q = np.radians([10.0, -30.0, 20.0, 80.0, -20.0, -70.0, 30.0])


@pytest.fixture(scope="module")
def locator(robot: RobotModel) -> ContactLocator:
    return ContactLocator(robot=robot)


def push(robot: RobotModel, link: str, point_link: np.ndarray, normal_link: np.ndarray) -> tuple:
    """tau = J^T F for a 20 N push 30 deg off the inward normal, and the point in W."""
    T = robot.link_pose(Q, link)
    normal = T[:3, :3] @ normal_link
    side = np.cross(normal, [0.0, 0.0, 1.0])
    side /= np.linalg.norm(side)
    force = 20.0 * (-np.cos(np.radians(30)) * normal + np.sin(np.radians(30)) * side)
    tau = robot.point_jacobian(Q, link, point_link).T @ force
    return tau, T[:3, :3] @ point_link + T[:3, 3], force


@pytest.mark.parametrize("joints", [3, 5, 7])
def test_each_sample_gets_the_least_squares_force_of_its_point(joints: int) -> None:
    """The compiled loop against numpy's lstsq on J_c^T for each sample: v_c = v_o + w x c."""
    rng = np.random.default_rng(joints)
    J = rng.normal(0.0, 0.5, (6, joints))
    r = rng.normal(0.0, 5.0, joints)  # [Nm]
    offsets = rng.normal(0.0, 0.2, (40, 3))  # [m]
    normals = rng.normal(0.0, 1.0, (40, 3))
    forces, misfits = np.empty((40, 3)), np.empty(40)
    _fit_samples(offsets, normals, J, r, forces, misfits)
    for c, force, misfit, normal in zip(offsets, forces, misfits, normals, strict=True):
        A = np.array([J[:3, i] + np.cross(J[3:, i], c) for i in range(joints)])  # J_c^T (j, 3)
        expected, *_ = np.linalg.lstsq(A, r, rcond=None)
        np.testing.assert_allclose(force, expected, rtol=1e-6, atol=1e-9)
        if expected @ normal < 0:  # pushes into the surface
            assert misfit == pytest.approx(np.linalg.norm(A @ expected - r), rel=1e-6, abs=1e-6)
        else:
            assert misfit == np.inf


def test_a_sample_where_no_force_fits_is_no_candidate() -> None:
    """A rank-1 J_c^T with entries of 1e3: the 1e-12 regularisation is lost in A^T A and the
    second pivot is exactly zero (numpy's solve raised LinAlgError there)."""
    J = np.zeros((6, 3))
    J[:3, :] = 1e3
    forces, misfits = np.empty((1, 3)), np.empty(1)
    _fit_samples(np.zeros((1, 3)), np.array([[0.0, 0.0, -1.0]]), J, np.ones(3), forces, misfits)
    assert misfits[0] == np.inf


def test_capsule_samples_lie_on_the_surface_with_outward_normals() -> None:
    a, b = np.array([0.0, 0.0, 0.1]), np.array([0.0, 0.2, 0.1])
    points, normals = capsule_surface(a, b, 0.05, 0.01)
    # Distance from the segment is the radius everywhere, and the normal points away from it.
    s = np.clip((points - a) @ (b - a) / ((b - a) @ (b - a)), 0.0, 1.0)
    nearest = a + s[:, None] * (b - a)
    np.testing.assert_allclose(np.linalg.norm(points - nearest, axis=1), 0.05, atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(normals, axis=1), 1.0, atol=1e-12)
    assert np.all(np.einsum("ij,ij->i", points - nearest, normals) > 0)


@pytest.mark.parametrize(
    ("link", "point", "normal"),
    [
        ("link_7", (0.04, 0.0, 0.12), (1.0, 0.0, 0.0)),
        ("link_6", (0.0, 0.02, 0.07), (0.0, 0.0, 1.0)),
        ("link_5", (0.0, -0.065, 0.3), (0.0, -1.0, 0.0)),
    ],
)
def test_the_point_is_found_where_six_or_five_joints_fix_the_line_of_action(
    robot: RobotModel,
    locator: ContactLocator,
    link: str,
    point: tuple[float, float, float],
    normal: tuple[float, float, float],
) -> None:
    tau, point_world, force = push(robot, link, np.array(point), np.array(normal))
    estimate = locator.locate(Q, tau, link)
    assert estimate is not None
    assert estimate.observable
    assert np.linalg.norm(estimate.point - point_world) < 0.015  # [m], about the sample spacing
    assert np.linalg.norm(estimate.force - force) < 0.1 * np.linalg.norm(force)


def test_a_push_through_the_last_axis_is_found_on_the_link_after_the_isolated_one(
    robot: RobotModel, locator: ContactLocator
) -> None:
    """A radial push on the flange (link 7) puts no torque on joint 7, so isolation says link 6;
    the search goes on to link 7 and finds the point there."""
    T = robot.link_pose(Q, "link_7")
    point_link = np.array([0.04, 0.0, 0.12])
    force = T[:3, :3] @ np.array([-20.0, 0.0, 0.0])  # [N] along the inward normal, to the axis
    tau = robot.point_jacobian(Q, "link_7", point_link).T @ force
    assert abs(tau[6]) < 1e-9 and np.abs(tau[:6]).max() > 1.0  # [Nm]
    estimate = locator.locate(Q, tau, "link_6")
    assert estimate is not None and estimate.link == "link_7"
    assert np.linalg.norm(estimate.point - (T[:3, :3] @ point_link + T[:3, 3])) < 0.015  # [m]
    assert np.linalg.norm(estimate.force - force) < 0.1 * np.linalg.norm(force)


def test_with_four_joints_behind_the_link_the_point_is_ambiguous(
    robot: RobotModel, locator: ContactLocator
) -> None:
    tau, _, _ = push(robot, "link_4", np.array([0.07, -0.1, 0.0]), np.array([1.0, 0.0, 0.0]))
    estimate = locator.locate(Q, tau, "link_4")
    assert estimate is not None
    assert not estimate.observable
    assert locator.locate(Q, tau, "link_2") is None  # fewer than three joints: no force at all


def test_a_line_enters_a_capsule_at_its_first_surface() -> None:
    a, b = np.array([0.0, 0.0, 0.0]), np.array([0.0, 0.0, 0.2])
    x = np.array([1.0, 0.0, 0.0])
    assert ray_capsule_entry(np.array([-1.0, 0.0, 0.1]), x, a, b, 0.05) == pytest.approx(0.95)
    # Through the end ball, below the cylinder.
    assert ray_capsule_entry(np.array([-1.0, 0.0, -0.03]), x, a, b, 0.05) == pytest.approx(
        1.0 - np.sqrt(0.05**2 - 0.03**2)
    )
    assert ray_capsule_entry(np.array([-1.0, 0.0, 0.3]), x, a, b, 0.05) is None
