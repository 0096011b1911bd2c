"""The safety filter, always on in every mode: task command -> safe, jerk-limited reference.

The motion control of ICRA 2012 (Flacco, Kroeger, De Luca, Khatib), one stage at a time:
1. the end effector: x_dot_c = x_dot_d + V_R(P_ee), the task's tool velocity plus the tool control
   point's repulsive velocity (pivoted for moving obstacles, if asked), mapped to joint velocities
   with a damped pseudo-inverse, the redundancy serving a posture task in the null space;
2. the joint velocities are scaled as one vector into the velocity limits (the tool keeps its
   direction), then clipped into bounds: room to brake before every position limit, and, for
   every other control point c near an obstacle, s = J_c^# D_hat f(||D||) (D from c to its nearest
   obstacle point, f = |V_R| / V_max in [0, 1]): a joint with s_i > 0 may move up at no more than
   Q_dot_max_i (1 - f), one with s_i < 0 down at no more than Q_dot_max_i (1 - f); the most
   restrictive bound over all points wins;
3. a guard: if a control point within `guard_m` of its nearest obstacle would still move towards
   it (the bounds of 2 are per joint, so they limit that motion but do not rule it out), the
   target velocity is zero for this cycle;
4. Ruckig's velocity interface makes the result a jerk-limited reference.

Two other methods run through the same pipeline for comparison: `none` (no avoidance) and
`speed_scaling`, MoveIt Servo's collision monitor: the commanded velocity scaled by
exp(k (d - d_thr)) below d_thr (1 above it, and 0 at contact), k = -ln(0.001) / d_thr, d the
least depth-space distance over the control points.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np

from behaviours.command import JointReference, TaskCommand
from behaviours.differential_ik import joint_velocity_for_twist_fast
from behaviours.jerk_limiter import JerkLimiter
from behaviours.joint_limits import BRAKE_FRACTION, velocity_bounds_fast
from perception.depth_perception import DepthPercept
from perception.robot import RobotModel

FloatArray = np.ndarray

METHODS = ("depth_space", "none", "speed_scaling")
RESTRICTIONS_EVERY = 10  # [cycles] the joint restrictions follow the arm's motion this often


@dataclass(frozen=True, kw_only=True)
class AvoidanceConfig:
    method: str = "depth_space"  # one of METHODS
    # the pivot method for moving obstacles at the end effector: off, as it turns the retreat from
    # a hand coming straight at the tool sideways (docs/avoidance.md, "The pivot")
    use_pivot: bool = False
    restrict_joints: bool = True  # the other control points' joint bounds
    speed_scaling_threshold_m: float = 0.4  # [m] d_thr of speed_scaling
    percept_timeout_s: float = 0.2  # [s] an older depth percept is not used
    guard_m: float = 0.05  # [m] no control point this near an obstacle may move towards it

    def __post_init__(self) -> None:
        if self.method not in METHODS:
            raise ValueError(f"avoidance method {self.method!r}: valid: {', '.join(METHODS)}")
        if not (self.speed_scaling_threshold_m > 0 and self.percept_timeout_s > 0):
            raise ValueError("speed_scaling_threshold_m and percept_timeout_s must be > 0")


def scale_to_limits(dq: FloatArray, dq_max: FloatArray) -> FloatArray:
    """dq scaled by one factor so that no joint exceeds its velocity limit."""
    ratio = float((np.abs(dq) / dq_max).max())
    return dq / ratio if ratio > 1.0 else dq


def speed_scale(distance_m: float, threshold_m: float) -> float:
    """MoveIt Servo's factor: 1 beyond the threshold, exp(k (d - d_thr)) below, 0 at contact."""
    if distance_m >= threshold_m:
        return 1.0
    if distance_m <= 0.0:
        return 0.0
    k = -math.log(0.001) / threshold_m
    return math.exp(k * (distance_m - threshold_m))


def restriction_bounds_reference(
    jacobians: FloatArray,  # (n, 3, nq) control point Jacobians
    directions: FloatArray,  # (n, 3) unit vectors from each point to its nearest obstacle point
    f: FloatArray,  # (n,) in [0, 1]; 0 where a point has no obstacle near
    dq_max: FloatArray,  # (nq,) [rad/s]
    damping: float = 0.01,
) -> tuple[FloatArray, FloatArray]:
    """(lower, upper) joint velocity bounds from the control points, the obvious way."""
    lower, upper = -np.array(dq_max, dtype=float), np.array(dq_max, dtype=float)
    for J, d, fk in zip(jacobians, directions, f, strict=True):
        if fk <= 0.0:
            continue
        s = J.T @ np.linalg.solve(J @ J.T + damping**2 * np.eye(3), d) * fk
        big = np.abs(s) > 1e-3 * np.max(np.abs(s))
        upper = np.where(big & (s > 0), np.minimum(upper, dq_max * (1 - fk)), upper)
        lower = np.where(big & (s < 0), np.maximum(lower, -dq_max * (1 - fk)), lower)
    return lower, upper


@numba.njit(cache=True)
def restriction_inputs(
    points: FloatArray,  # (n, 3) [m] control points in W
    nearest: FloatArray,  # (n, 3) [m] their nearest obstacle points (NaN: none)
    distance: FloatArray,  # (n,) [m]
    count: np.ndarray,  # (n,) obstacle points within rho
    repulsive: FloatArray,  # (n, 3) [m/s]
    others: np.ndarray,  # (n,) bool: not the tool's point
    v_max: float,  # [m/s]
) -> tuple[FloatArray, FloatArray]:  # pragma: no cover - compiled
    """(directions, f) for `restriction_bounds`: per point other than the tool's with an
    obstacle near, the unit vector to the nearest obstacle point and |V_R| / V_max in [0, 1];
    zeros elsewhere."""
    n = points.shape[0]
    directions = np.zeros((n, 3))
    f = np.zeros(n)
    for k in range(n):
        ox = nearest[k, 0] - points[k, 0]
        oy = nearest[k, 1] - points[k, 1]
        oz = nearest[k, 2] - points[k, 2]
        norm = math.sqrt(ox * ox + oy * oy + oz * oz)
        if not (others[k] and math.isfinite(distance[k]) and count[k] > 0 and norm > 1e-9):
            continue
        if v_max > 0:
            rx, ry, rz = repulsive[k, 0], repulsive[k, 1], repulsive[k, 2]
            f[k] = min(max(math.sqrt(rx * rx + ry * ry + rz * rz) / v_max, 0.0), 1.0)
        directions[k, 0], directions[k, 1], directions[k, 2] = ox / norm, oy / norm, oz / norm
    return directions, f


@numba.njit(cache=True)
def restriction_bounds(
    jacobians: FloatArray, directions: FloatArray, f: FloatArray, dq_max: FloatArray, damping: float
) -> tuple[FloatArray, FloatArray]:  # pragma: no cover - compiled
    """`restriction_bounds_reference` compiled (3x3 solves by Cramer's rule)."""
    nq = dq_max.shape[0]
    lower = -dq_max.copy()
    upper = dq_max.copy()
    s = np.empty(nq)
    for k in range(jacobians.shape[0]):
        fk = f[k]
        if fk <= 0.0:
            continue
        J = jacobians[k]
        A = np.zeros((3, 3))
        for i in range(3):
            for j in range(3):
                acc = 0.0
                for c in range(nq):
                    acc += J[i, c] * J[j, c]
                A[i, j] = acc
            A[i, i] += damping * damping
        det = (
            A[0, 0] * (A[1, 1] * A[2, 2] - A[1, 2] * A[2, 1])
            - A[0, 1] * (A[1, 0] * A[2, 2] - A[1, 2] * A[2, 0])
            + A[0, 2] * (A[1, 0] * A[2, 1] - A[1, 1] * A[2, 0])
        )
        d0, d1, d2 = directions[k, 0], directions[k, 1], directions[k, 2]
        y0 = (
            d0 * (A[1, 1] * A[2, 2] - A[1, 2] * A[2, 1])
            - A[0, 1] * (d1 * A[2, 2] - A[1, 2] * d2)
            + A[0, 2] * (d1 * A[2, 1] - A[1, 1] * d2)
        ) / det
        y1 = (
            A[0, 0] * (d1 * A[2, 2] - A[1, 2] * d2)
            - d0 * (A[1, 0] * A[2, 2] - A[1, 2] * A[2, 0])
            + A[0, 2] * (A[1, 0] * d2 - d1 * A[2, 0])
        ) / det
        y2 = (
            A[0, 0] * (A[1, 1] * d2 - d1 * A[2, 1])
            - A[0, 1] * (A[1, 0] * d2 - d1 * A[2, 0])
            + d0 * (A[1, 0] * A[2, 1] - A[1, 1] * A[2, 0])
        ) / det
        biggest = 0.0
        for c in range(nq):
            s[c] = (J[0, c] * y0 + J[1, c] * y1 + J[2, c] * y2) * fk
            biggest = max(biggest, abs(s[c]))
        for c in range(nq):
            if abs(s[c]) <= 1e-3 * biggest:
                continue
            if s[c] > 0.0:
                upper[c] = min(upper[c], dq_max[c] * (1.0 - fk))
            else:
                lower[c] = max(lower[c], -dq_max[c] * (1.0 - fk))
    return lower, upper


class SafetyFilter:
    """Owns the jerk-limited reference; one `update()` per control cycle."""

    def __init__(
        self,
        *,
        robot: RobotModel,
        q0: FloatArray,  # [rad] where the reference starts, at rest
        period_s: float,  # [s]
        config: AvoidanceConfig | None = None,
        posture_gain: float = 1.0,  # [1/s]
        limit_margin_rad: float = 0.02,  # [rad]
    ) -> None:
        self.robot = robot
        self.config = config or AvoidanceConfig()
        self.posture_gain = posture_gain
        self.limit_margin_rad = limit_margin_rad
        self.limiter = JerkLimiter(
            q0=q0,
            dq_max=robot.dq_max,
            ddq_max=robot.ddq_max,
            dddq_max=robot.dddq_max,
            period_s=period_s,
        )
        n = len(robot.control_points)
        self.tool_index = n - 1  # the last control point is at the tool
        self._others = np.arange(n) != self.tool_index
        self._dq_max = np.array(robot.dq_max, dtype=float)
        # What the last update did, for logging.
        self.last_target_velocity = np.zeros(robot.nq)  # [rad/s]
        self.last_task_twist = np.zeros(6)  # [m/s, rad/s]
        self.last_repulsion = np.zeros(3)  # [m/s] added at the tool
        self.last_lower = -np.array(robot.dq_max)  # [rad/s]
        self.last_upper = np.array(robot.dq_max)
        self.last_speed_scale = 1.0
        self.last_guarded = False
        self._restricted_for: DepthPercept | None = None
        self._since_restrictions = 0
        self._restrictions_cache = (-np.array(robot.dq_max), np.array(robot.dq_max))
        # Compile the kernels now, so the first control cycle is not the slow one.
        joint_velocity_for_twist_fast(robot.tool_jacobian(q0), np.zeros(6), q=q0, posture=q0)
        zeros = np.zeros(robot.nq)
        velocity_bounds_fast(
            q0,
            zeros,
            zeros,
            robot.q_min,
            robot.q_max,
            robot.dq_max,
            robot.ddq_max,
            robot.dddq_max,
            0.0,
            0.5,
        )
        restriction_bounds(
            np.zeros((1, 3, robot.nq)), np.zeros((1, 3)), np.zeros(1), self._dq_max, 0.01
        )
        restriction_inputs(
            np.zeros((n, 3)), np.zeros((n, 3)), np.zeros(n), np.zeros(n, dtype=np.int64),
            np.zeros((n, 3)), self._others, 1.0,
        )  # fmt: skip

    @property
    def reference(self) -> JointReference:
        return self.limiter.reference

    def usable(self, depth: DepthPercept | None, t: float) -> DepthPercept | None:
        """The percept if the method uses one and it is fresh enough."""
        if (
            self.config.method == "none"
            or depth is None
            or t - depth.t > self.config.percept_timeout_s
        ):
            return None
        return depth

    def update(
        self, command: TaskCommand, *, depth: DepthPercept | None = None, t: float = 0.0
    ) -> JointReference:
        robot, config = self.robot, self.config
        reference = self.limiter.reference
        q = reference.q
        depth = self.usable(depth, t)
        twist = np.array(command.tool_twist, dtype=float)
        self.last_task_twist = twist.copy()
        repulsion = np.zeros(3)
        if depth is not None and config.method == "depth_space":
            repulsion = (depth.repulsive_pivot if config.use_pivot else depth.repulsive)[
                self.tool_index
            ]
            twist[:3] += repulsion
        self.last_repulsion = repulsion
        dq = joint_velocity_for_twist_fast(
            robot.tool_jacobian(q),
            twist,
            q=q,
            posture=command.posture,
            posture_gain=self.posture_gain,
        )
        scale = 1.0
        if depth is not None and config.method == "speed_scaling":
            scale = speed_scale(float(np.min(depth.distance)), config.speed_scaling_threshold_m)
            dq = dq * scale
        self.last_speed_scale = scale
        dq = scale_to_limits(dq, robot.dq_max)
        lower, upper = velocity_bounds_fast(
            q, reference.dq, reference.ddq, robot.q_min, robot.q_max, robot.dq_max, robot.ddq_max,
            robot.dddq_max, self.limit_margin_rad, BRAKE_FRACTION,
        )  # fmt: skip
        if depth is not None and config.method == "depth_space" and config.restrict_joints:
            # recomputed for each new percept, and every few cycles for the arm's motion
            self._since_restrictions += 1
            if depth is not self._restricted_for or self._since_restrictions >= RESTRICTIONS_EVERY:
                self._restrictions_cache = self._restrictions(q, depth)
                self._restricted_for, self._since_restrictions = depth, 0
            near_lower, near_upper = self._restrictions_cache
            lower, upper = np.maximum(lower, near_lower), np.minimum(upper, near_upper)
        self.last_lower, self.last_upper = lower, upper
        target = np.minimum(np.maximum(dq, lower), upper)  # np.clip, without its overhead
        self.last_guarded = False
        if (
            depth is not None
            and config.method == "depth_space"
            and self._approaches(q, target, depth)
        ):
            target = np.zeros_like(target)
            self.last_guarded = True
        self.last_target_velocity = target
        return self.limiter.step(target)

    def _approaches(self, q: FloatArray, dq: FloatArray, depth: DepthPercept) -> bool:
        """Whether dq moves a control point within guard_m of its nearest obstacle towards it."""
        near = depth.distance < self.config.guard_m  # inf and NaN are not
        if not near.any():
            return False
        near &= np.isfinite(depth.distance)
        points = self.robot.control_point_positions(q)
        towards = depth.nearest[near] - points[near]
        velocity = np.einsum("nij,j->ni", self.robot.control_point_jacobians(q)[near], dq)
        return bool((np.einsum("ni,ni->n", velocity, towards) > 1e-9).any())

    def _restrictions(self, q: FloatArray, depth: DepthPercept) -> tuple[FloatArray, FloatArray]:
        directions, f = restriction_inputs(
            self.robot.control_point_positions(q), depth.nearest, depth.distance, depth.count,
            depth.repulsive, self._others, depth.space.v_max_m_s,
        )  # fmt: skip
        lower, upper = restriction_bounds(
            self.robot.control_point_jacobians(q), directions, f, self._dq_max, 0.01
        )
        return np.asarray(lower), np.asarray(upper)
