"""A plain arm loop for the contact tests: the nominal model integrated as the simulator does."""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass

import numpy as np
import pytest

from perception.friction import FrictionModel
from perception.robot import JointState, RobotModel

PERIOD_S = 0.001
Q_HOLD = np.radians([10.0, -30.0, 20.0, 80.0, -20.0, -70.0, 30.0])


@dataclass(frozen=True, kw_only=True)
class Sample:
    t: float  # [s]
    joints: JointState  # what the joints measure after the step
    tau_ext: np.ndarray  # [Nm] the external torque that acted over the step


ExternalTorque = Callable[[float, np.ndarray], np.ndarray]  # (t, q) -> tau_ext [Nm]


def arm_loop(
    robot: RobotModel,
    *,
    seconds: float,
    external: ExternalTorque | None = None,
    friction: FrictionModel | None = None,
    motion_rad: float = 0.0,
    q0: np.ndarray = Q_HOLD,
) -> Iterator[Sample]:
    """PD + gravity on a reference q0 + motion_rad (1 - cos(w_i t)), w_i = 2 pi (0.3 + 0.1 i) Hz.

    The reference starts at rest. Semi-implicit Euler at 1 kHz on the same model that computes
    the torques (no model error); friction and external torques act as in the simulator.
    """
    q, dq = q0.copy(), np.zeros(robot.nq)
    w = 2 * np.pi * (0.3 + 0.1 * np.arange(robot.nq))
    yield Sample(
        t=0.0,
        joints=JointState(q=q.copy(), dq=dq.copy(), tau=np.zeros(robot.nq)),
        tau_ext=np.zeros(robot.nq),
    )
    for tick in range(round(seconds / PERIOD_S)):
        t = tick * PERIOD_S
        q_ref = q0 + motion_rad * (1.0 - np.cos(w * t))
        dq_ref = motion_rad * w * np.sin(w * t)
        ddq_ref = motion_rad * w**2 * np.cos(w * t)
        tau = robot.inverse_dynamics(q, dq, ddq_ref + 2500.0 * (q_ref - q) + 100.0 * (dq_ref - dq))
        tau_ext = np.zeros(robot.nq) if external is None else external(t, q)
        tau_f = np.zeros(robot.nq) if friction is None else friction.torque(dq)
        ddq = robot.forward_dynamics(q, dq, tau + tau_ext + tau_f)
        dq = dq + ddq * PERIOD_S
        q = q + dq * PERIOD_S
        yield Sample(
            t=t + PERIOD_S, joints=JointState(q=q.copy(), dq=dq.copy(), tau=tau), tau_ext=tau_ext
        )


@pytest.fixture(scope="session")
def robot() -> RobotModel:
    return RobotModel.default()


@pytest.fixture(scope="session")
def loop() -> Callable[..., Iterator[Sample]]:
    """arm_loop, for the tests of this folder."""
    return arm_loop
