"""The robot model: kinematics against DH and finite differences, dynamics identities, errors."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from perception.errors import CollabError
from perception.models import LWR4
from perception.robot import RobotModel

D = (0.3105, 0.0, 0.4, 0.0, 0.39, 0.0, 0.078)
ALPHA = (np.pi / 2, -np.pi / 2, -np.pi / 2, np.pi / 2, np.pi / 2, -np.pi / 2, 0.0)


@pytest.fixture(scope="module")
def robot() -> RobotModel:
    return RobotModel.default()


def random_q(robot: RobotModel, rng: np.random.Generator) -> np.ndarray:
    return rng.uniform(robot.q_min, robot.q_max)


def dh_flange(q: np.ndarray) -> np.ndarray:
    """The flange pose from the issue's standard DH table, a_i = 0."""
    T = np.eye(4)
    for qi, d, alpha in zip(q, D, ALPHA, strict=True):
        c, s, ca, sa = np.cos(qi), np.sin(qi), np.cos(alpha), np.sin(alpha)
        T = T @ np.array(
            [[c, -s * ca, s * sa, 0], [s, c * ca, -c * sa, 0], [0, sa, ca, d], [0, 0, 0, 1]]
        )
    return T


def test_flange_matches_the_dh_table(robot: RobotModel) -> None:
    rng = np.random.default_rng(0)
    for _ in range(50):
        q = random_q(robot, rng)
        np.testing.assert_allclose(robot.link_pose(q, "flange"), dh_flange(q), atol=1e-12)


def test_limits_are_the_lwr4_data_sheet(robot: RobotModel) -> None:
    np.testing.assert_allclose(
        np.degrees(robot.q_max), [170, 120, 170, 120, 170, 120, 170], atol=1e-4
    )
    np.testing.assert_allclose(robot.q_min, -robot.q_max)
    np.testing.assert_allclose(
        np.degrees(robot.dq_max), [110, 110, 128, 128, 204, 184, 184], atol=1e-4
    )
    np.testing.assert_allclose(robot.tau_max, [176, 176, 100, 100, 100, 38, 38])


def test_total_mass_is_about_16_kg(robot: RobotModel) -> None:
    assert robot.total_mass() == pytest.approx(16.0, abs=0.5)


def test_public_arrays_are_read_only(robot: RobotModel) -> None:
    with pytest.raises(ValueError):
        robot.q_max[0] = 0.0
    with pytest.raises(ValueError):
        robot.control_point_radius[0] = 1.0


def test_tool_jacobian_matches_finite_differences(robot: RobotModel) -> None:
    rng = np.random.default_rng(1)
    eps = 1e-6
    for _ in range(10):
        q = random_q(robot, rng)
        J = robot.tool_jacobian(q)
        T = robot.tool_pose(q)
        for i in range(robot.nq):
            dq = np.zeros(robot.nq)
            dq[i] = eps
            T2 = robot.tool_pose(q + dq)
            v = (T2[:3, 3] - T[:3, 3]) / eps
            w = pin.log3(T2[:3, :3] @ T[:3, :3].T) / eps
            np.testing.assert_allclose(J[:3, i], v, atol=1e-5)
            np.testing.assert_allclose(J[3:, i], w, atol=1e-5)


def test_control_point_jacobians_match_finite_differences(robot: RobotModel) -> None:
    rng = np.random.default_rng(2)
    eps = 1e-6
    q = random_q(robot, rng)
    J = robot.control_point_jacobians(q)
    assert J.shape == (len(robot.control_points), 3, robot.nq)
    p = robot.control_point_positions(q)
    for i in range(robot.nq):
        dq = np.zeros(robot.nq)
        dq[i] = eps
        np.testing.assert_allclose(
            J[:, :, i], (robot.control_point_positions(q + dq) - p) / eps, atol=1e-5
        )


def test_point_jacobian_matches_finite_differences(robot: RobotModel) -> None:
    rng = np.random.default_rng(3)
    q = random_q(robot, rng)
    point = np.array([0.03, -0.02, 0.15])

    def position(q: np.ndarray) -> np.ndarray:
        T = robot.link_pose(q, "link_5")
        return T[:3, :3] @ point + T[:3, 3]

    J = robot.point_jacobian(q, "link_5", point)
    eps = 1e-6
    for i in range(robot.nq):
        dq = np.zeros(robot.nq)
        dq[i] = eps
        np.testing.assert_allclose(J[:, i], (position(q + dq) - position(q)) / eps, atol=1e-5)


def test_control_points_sit_where_the_body_file_puts_them(robot: RobotModel) -> None:
    q = np.zeros(robot.nq)  # straight up: the points are on the z axis
    p = robot.control_point_positions(q)
    names = [cp.name for cp in robot.control_points]
    assert names[-1] == "tool"
    np.testing.assert_allclose(p[:, :2], 0.0, atol=1e-12)
    np.testing.assert_allclose(p[names.index("elbow"), 2], 0.3105 + 0.4)
    np.testing.assert_allclose(p[-1], robot.tool_pose(q)[:3, 3], atol=1e-12)
    assert len(names) == 8


def test_capsules_cover_the_arm_when_straight(robot: RobotModel) -> None:
    capsules = robot.capsules_world(np.zeros(robot.nq))
    np.testing.assert_allclose(capsules.a[:, :2], 0.0, atol=1e-12)
    np.testing.assert_allclose(capsules.b[:, :2], 0.0, atol=1e-12)
    tops = np.maximum(capsules.a[:, 2], capsules.b[:, 2])
    assert tops.max() == pytest.approx(robot.tool_pose(np.zeros(robot.nq))[2, 3])


def test_mass_matrix_is_symmetric_positive_definite(robot: RobotModel) -> None:
    rng = np.random.default_rng(4)
    for _ in range(20):
        M = robot.mass_matrix(random_q(robot, rng))
        np.testing.assert_allclose(M, M.T, atol=1e-12)
        assert np.linalg.eigvalsh(M).min() > 0


def test_mdot_minus_2c_is_skew_symmetric(robot: RobotModel) -> None:
    rng = np.random.default_rng(5)
    eps = 1e-7
    for _ in range(10):
        q = random_q(robot, rng)
        dq = rng.normal(size=robot.nq)
        M_dot = (robot.mass_matrix(q + eps * dq) - robot.mass_matrix(q - eps * dq)) / (2 * eps)
        N = M_dot - 2 * robot.coriolis_matrix(q, dq)
        np.testing.assert_allclose(N + N.T, 0.0, atol=1e-6)


def test_inverse_and_forward_dynamics_agree(robot: RobotModel) -> None:
    rng = np.random.default_rng(6)
    for _ in range(20):
        q, dq, ddq = random_q(robot, rng), rng.normal(size=7), rng.normal(size=7)
        tau = robot.inverse_dynamics(q, dq, ddq)
        np.testing.assert_allclose(robot.forward_dynamics(q, dq, tau), ddq, atol=1e-8)
        M, nle = robot.mass_matrix(q), robot.nonlinear_effects(q, dq)
        np.testing.assert_allclose(tau, M @ ddq + nle, atol=1e-9)
        C = robot.coriolis_matrix(q, dq)
        np.testing.assert_allclose(nle, C @ dq + robot.gravity(q), atol=1e-9)


def test_gravity_vanishes_when_straight_up(robot: RobotModel) -> None:
    np.testing.assert_allclose(robot.gravity(np.zeros(robot.nq)), 0.0, atol=1e-9)


def test_with_dynamics_scales_masses_not_kinematics(robot: RobotModel) -> None:
    heavier = robot.with_dynamics(mass_scale=[1.1] * robot.nq)
    q = np.array([0.1, 0.5, -0.2, 1.0, 0.3, -0.4, 0.2])
    np.testing.assert_allclose(heavier.tool_pose(q), robot.tool_pose(q))
    np.testing.assert_allclose(heavier.gravity(q), 1.1 * robot.gravity(q), rtol=1e-9, atol=1e-9)
    assert heavier.total_mass() == pytest.approx(2.0 + 1.1 * (robot.total_mass() - 2.0))


def test_a_missing_urdf_is_a_clear_error(tmp_path: Path) -> None:
    body = tmp_path / "arm.toml"
    body.write_text('urdf = "nowhere.urdf"\n')
    with pytest.raises(CollabError, match=r"cannot read robot URDF .*nowhere.urdf"):
        RobotModel.load(body)


def test_an_unknown_link_names_the_valid_ones(tmp_path: Path) -> None:
    text = LWR4.read_text().replace('link = "link_5"', 'link = "link_55"', 1)
    body = tmp_path / "lwr4.toml"
    body.write_text(text.replace('urdf = "lwr4.urdf"', f'urdf = "{LWR4.parent / "lwr4.urdf"}"'))
    with pytest.raises(
        CollabError, match=r"link 'link_55' is not in the URDF lwr4.urdf; links: .*link_5"
    ):
        RobotModel.load(body)


def test_bad_toml_names_the_file(tmp_path: Path) -> None:
    body = tmp_path / "broken.toml"
    body.write_text("urdf = \n")
    with pytest.raises(CollabError, match=r"broken.toml: not valid TOML"):
        RobotModel.load(body)


def test_each_joint_moves_its_own_link(robot: RobotModel) -> None:
    assert robot.links == tuple(f"link_{i}" for i in range(1, 8))
    assert [robot.link_joint(link) for link in robot.links] == list(range(1, 8))
    assert robot.link_joint("tool") == 7
    assert robot.link_joint("base_link") == 0


def test_link_jacobian_agrees_with_the_point_jacobian_at_the_origin(robot: RobotModel) -> None:
    q = random_q(robot, np.random.default_rng(5))
    J = robot.link_jacobian(q, "link_4")
    np.testing.assert_allclose(J[:3], robot.point_jacobian(q, "link_4", np.zeros(3)), atol=1e-12)
    np.testing.assert_allclose(J[:, 4:], 0.0, atol=1e-12)  # joints 5-7 do not move link 4
    np.testing.assert_allclose(robot.link_jacobian(q, "tool"), robot.tool_jacobian(q), atol=1e-12)


def test_the_reach_bounds_every_posture_and_the_stretched_arm_meets_it(robot: RobotModel) -> None:
    origin, reach = robot.reach()
    rng = np.random.default_rng(0)
    far = [
        float(
            np.linalg.norm(robot.tool_pose(rng.uniform(robot.q_min, robot.q_max))[:3, 3] - origin)
        )
        for _ in range(500)
    ]
    assert max(far) <= reach
    stretched = float(np.linalg.norm(robot.tool_pose(np.zeros(robot.nq))[:3, 3] - origin))
    assert stretched == pytest.approx(reach, abs=1e-9)  # the LWR stands straight up at q = 0


def test_a_urdf_name_too_long_for_the_system_is_no_such_file(tmp_path: Path) -> None:
    """Found by the body fuzz test: the name reached os.stat and raised OSError."""
    body = tmp_path / "arm.toml"
    body.write_text('urdf = "lwr' + "9" * 400 + '.urdf"\n')
    with pytest.raises(CollabError, match=r"cannot read robot URDF .*: no such file"):
        RobotModel.load(body)
