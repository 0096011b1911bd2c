"""The Orocos KDL external-wrench estimator test's setup, reproduced with collab's residual.

The published test (orocos_kdl/tests/solvertest.cpp, ExternalWrenchEstimatorTest) simulates a
KUKA LWR chain at 1 kHz under Cartesian PD control, F = -K_p e - K_d e_dot with K_p = 1500 N/m
and K_d = 300 N s/m towards a goal 2 cm off the start in x, y and z, plus gravity
compensation, from random joint velocities in +-0.5 rad/s; after 0.2 s a random end-effector
wrench acts (three cases: a force of up to 15 N per axis; a moment of up to 0.9 Nm about x and
y; both), and at 0.4 s the estimated wrench must be within 0.5 (N or Nm) of the true one, per
component, in the end effector's frame. The simulated and the estimating model are the same,
without friction; integration is semi-implicit Euler.

Here the chain is collab's LWR IV-like model (not KDL's test parameters), the estimator is
MomentumResidual with the calibration's gain followed by the wrench pinv(J_tool^T) r; the three
published postures are wrapped into (-pi, pi] and kept 0.05 rad inside the joint limits.
A second run faces model error: the true arm with its mass error and friction, the residual
with the nominal model and the identified friction.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from collab.sim.arm import Friction
from perception.contact_calibration import ContactCalibration
from perception.contact_force import force_from_residual
from perception.friction import FrictionModel
from perception.residual import MomentumResidual
from perception.robot import JointState, RobotModel

FloatArray = np.ndarray

#: [rad] the test's three postures, as published (KDL's chain has no joint limits).
POSTURES = (
    (1.0, 0.0, 0.0, 4.71, 0.0, 1.57, 5.48),
    (2.96, 1.02, 6.15, 1.61, 0.22, 0.17, 0.01),
    (1.12, 0.66, 6.15, 4.09, 1.64, 0.12, 0.01),
)
FORCE_MAX_N = 15.0  # [N] per axis
MOMENT_MAX_NM = 0.9  # [Nm] per axis
STIFFNESS_N_M = 1500.0  # [N/m] K_p
DAMPING_N_S_M = 300.0  # [N s/m] K_d
OFFSET_M = 0.02  # [m] in x, y and z
JOINT_SPEED_RAD_S = 0.5  # [rad/s] initial joint velocities within +-this
WRENCH_AFTER_S = 0.2  # [s]
DURATION_S = 0.4  # [s]
TOLERANCE = 0.5  # [N] or [Nm] per component, the test's


@dataclass(frozen=True, kw_only=True)
class WrenchTrial:
    case: int  # 0: force, 1: moment, 2: both
    force_error_n: float  # [N] the largest error of a force component (tool frame)
    moment_error_nm: float  # [Nm] the largest error of a moment component


def posture(case: int, robot: RobotModel) -> FloatArray:
    """[rad] a published posture wrapped into (-pi, pi] and 0.05 rad inside the limits."""
    q = np.angle(np.exp(1j * np.array(POSTURES[case])))
    clipped: FloatArray = np.clip(q, robot.q_min + 0.05, robot.q_max - 0.05)
    return clipped


def random_wrench(case: int, rng: np.random.Generator) -> FloatArray:
    """[N, Nm] (6,) the case's random wrench in the tool frame, as the test draws it."""
    force = rng.uniform(-FORCE_MAX_N, FORCE_MAX_N, size=3)
    moment = rng.uniform(-MOMENT_MAX_NM, MOMENT_MAX_NM, size=3)
    if case == 0:
        return np.concatenate([force, np.zeros(3)])
    if case == 1:
        return np.array([0.0, 0.0, 0.0, moment[0], moment[1], 0.0])
    return np.array([*force, moment[0], 0.0, moment[2]])


def run_wrench_trial(
    estimating: RobotModel,  # the residual's model
    *,
    case: int,
    rng: np.random.Generator,
    gain_1_s: float,  # [1/s]
    period_s: float = 0.001,  # [s]
    true: RobotModel | None = None,  # the simulated arm; None: the estimating model
    true_friction: Friction | None = None,
    friction_model: FrictionModel | None = None,  # the residual's
) -> WrenchTrial:
    """One trial of the test's closed loop; errors at its end, in the tool frame."""
    true = true or estimating
    q = posture(case, estimating)
    dq = rng.uniform(-JOINT_SPEED_RAD_S, JOINT_SPEED_RAD_S, size=estimating.nq)
    wrench_tool = random_wrench(case, rng)
    goal = estimating.tool_pose(q)[:3, 3] + OFFSET_M
    residual = MomentumResidual(
        robot=estimating, gain_1_s=gain_1_s, period_s=period_s, friction=friction_model
    )
    residual.reset(JointState(q=q.copy(), dq=dq.copy(), tau=np.zeros(estimating.nq)))
    wrench_world = np.zeros(6)
    n_ticks = round(DURATION_S / period_s) + 1
    for tick in range(n_ticks):
        t = tick * period_s
        J = estimating.tool_jacobian(q)
        T = estimating.tool_pose(q)
        force = -STIFFNESS_N_M * (T[:3, 3] - goal) - DAMPING_N_S_M * (J[:3] @ dq)
        tau = J[:3].T @ force + estimating.gravity(q)
        if t > WRENCH_AFTER_S:
            R = T[:3, :3]
            wrench_world = np.concatenate([R @ wrench_tool[:3], R @ wrench_tool[3:]])
        tau_ext = true.tool_jacobian(q).T @ wrench_world
        tau_friction = true_friction.torque(dq) if true_friction is not None else 0.0
        ddq = true.forward_dynamics(q, dq, tau + tau_ext + tau_friction)
        dq = dq + ddq * period_s
        q = q + dq * period_s
        residual.update(JointState(q=q, dq=dq, tau=tau))
    J = estimating.tool_jacobian(q)
    R = estimating.tool_pose(q)[:3, :3]
    estimate = force_from_residual(J, residual.residual, min_singular=1e-6).force
    estimate_tool = np.concatenate([R.T @ estimate[:3], R.T @ estimate[3:]])
    error = np.abs(estimate_tool - wrench_tool)
    return WrenchTrial(
        case=case,
        force_error_n=float(error[:3].max()),
        moment_error_nm=float(error[3:].max()),
    )


def run_kdl_setup(
    nominal: RobotModel,
    calibration: ContactCalibration,
    *,
    seed: int,
    repeats: int,
    true: RobotModel | None = None,
    true_friction: Friction | None = None,
) -> list[WrenchTrial]:
    """repeats x the three cases, seeded; with `true`, against model error."""
    rng = np.random.default_rng(seed)
    return [
        run_wrench_trial(
            nominal,
            case=case,
            rng=rng,
            gain_1_s=calibration.gain_1_s,
            true=true,
            true_friction=true_friction,
            friction_model=calibration.friction if true is not None else None,
        )
        for _ in range(repeats)
        for case in range(len(POSTURES))
    ]
