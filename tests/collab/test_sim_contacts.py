"""Scripted contacts: the force profile, the ground truth, and what the arm feels."""

from __future__ import annotations

import numpy as np
import pytest

from behaviours.command import JointReference
from collab.config import SimConfig
from collab.contact_calibration import rest_posture, simulated_cell
from collab.sim.contacts import ScriptedContact, ScriptedContacts
from perception.errors import CollabError
from perception.robot import RobotModel

CONTACT = ScriptedContact(
    link="link_5",
    point_link_m=(0.065, 0.0, 0.3),
    force_world_n=(0.0, 10.0, -20.0),
    onset_s=0.1,
    rise_s=0.01,
    hold_s=0.2,
    fall_s=0.02,
)


@pytest.fixture(scope="module")
def robot() -> RobotModel:
    return RobotModel.default()


def test_the_profile_rises_holds_and_falls_smoothly() -> None:
    t = np.arange(0.0, 0.45, 0.0005)
    scale = np.array([CONTACT.scale(ti) for ti in t])
    assert np.all(scale[t < 0.1] == 0.0) and np.all(scale[t >= CONTACT.end_s] == 0.0)
    assert np.all(scale[(t >= 0.11) & (t < 0.31)] == 1.0)
    assert np.abs(np.diff(scale)).max() < 0.1  # no jump anywhere
    assert CONTACT.scale(0.105) == pytest.approx(0.5)
    assert CONTACT.end_s == pytest.approx(0.33)


def test_the_truth_is_the_force_at_the_point_in_the_world(robot: RobotModel) -> None:
    contacts = ScriptedContacts(robot=robot, contacts=(CONTACT,))
    q = rest_posture()
    assert contacts.at(0.05, q) == ()
    (truth,) = contacts.at(0.2, q)
    T = robot.link_pose(q, "link_5")
    np.testing.assert_allclose(truth.point_world_m, T[:3, :3] @ [0.065, 0.0, 0.3] + T[:3, 3])
    np.testing.assert_allclose(truth.force_world_n, [0.0, 10.0, -20.0])
    assert truth.point_force().link == "link_5"


def test_the_arm_feels_the_scripted_force_through_its_jacobian(robot: RobotModel) -> None:
    q0 = rest_posture()
    cell = simulated_cell(
        robot, seed=0, sim=SimConfig(), friction_spread=0.0, q0=q0, period_s=0.001
    )
    contacts = ScriptedContacts(robot=robot, contacts=(CONTACT,))
    hold = JointReference(q=q0, dq=np.zeros(7), ddq=np.zeros(7))
    truths = contacts.apply(cell, 0.2)
    cell.command(hold)
    J = robot.point_jacobian(q0, "link_5", np.array(CONTACT.point_link_m))
    np.testing.assert_allclose(cell.arm.tau_external, J.T @ truths[0].force_world_n, atol=1e-9)
    contacts.apply(cell, 0.5)
    assert cell.scripted_forces == () and cell.scripted_truth == ()


def test_a_negative_duration_is_refused() -> None:
    with pytest.raises(CollabError, match=r"rise_s must be >= 0 \[s\], got -0.1"):
        ScriptedContact(
            link="link_5", point_link_m=(0, 0, 0), force_world_n=(0, 0, 1), onset_s=0, rise_s=-0.1
        )
