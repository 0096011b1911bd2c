"""Joint position limits as velocity bounds that leave room to brake.

Two layers. The smooth bound lets a joint approach a limit no faster than it could brake at half
its acceleration limit, so motion near a limit stays gentle. The guard looks at the reference's
whole state (position, velocity, acceleration): where the time-optimal, jerk-limited stop from
this instant would end; if that is past the guard line, the joint's target velocity becomes
zero, and Ruckig (per-joint time-optimal) makes exactly that stop.
"""

from __future__ import annotations

import numba
import numpy as np

FloatArray = np.ndarray

BRAKE_FRACTION = 0.5  # [-] share of the acceleration limit the smooth bound counts on


def braking_velocity(
    distance: FloatArray,  # [rad] room left before the limit
    *,
    acceleration: FloatArray,  # [rad/s^2] deceleration the brake may use
    jerk: FloatArray,  # [rad/s^3]
) -> FloatArray:
    """The largest speed [rad/s] from which a jerk-limited brake stops within `distance`.

    The brake first needs t_r = 2 a / j to turn a full acceleration into a full deceleration,
    moving about v t_r meanwhile, then v^2 / (2 a) to stop: v t_r + v^2 / (2 a) <= distance
    gives v = a (sqrt(t_r^2 + 2 distance / a) - t_r).
    """
    room = np.maximum(distance, 0.0)
    t_ramp = 2.0 * acceleration / jerk
    return np.asarray(acceleration * (np.sqrt(t_ramp**2 + 2.0 * room / acceleration) - t_ramp))


@numba.njit(cache=True)
def stopping_displacement(
    v: float, a: float, a_max: float, j_max: float
) -> float:  # pragma: no cover
    """[rad] travelled by the time-optimal stop from velocity v, acceleration a to rest.

    The profile: jerk -j until the deceleration peaks at a_p, hold a_p = a_max if reached, jerk +j
    back to zero acceleration; a_p^2 = j v + a^2 / 2 when a_max is not reached. Mirrored when the
    joint, with its acceleration cut as soon as possible, would be moving the other way.
    """
    v_hat = v + a * abs(a) / (2.0 * j_max)
    sign = 1.0
    if v_hat < 0.0:
        v, a, sign = -v, -a, -1.0
    peak2 = j_max * v + 0.5 * a * a
    if peak2 <= 0.0:
        return 0.0
    a_p = min(np.sqrt(peak2), a_max)
    t1 = (a + a_p) / j_max
    x = v * t1 + a * t1 * t1 / 2.0 - j_max * t1**3 / 6.0
    v1 = v + a * t1 - j_max * t1 * t1 / 2.0
    t2 = max((v1 - a_p * a_p / (2.0 * j_max)) / a_p, 0.0) if a_p > 0.0 else 0.0
    x += v1 * t2 - a_p * t2 * t2 / 2.0
    v2 = v1 - a_p * t2
    t3 = a_p / j_max
    x += v2 * t3 - a_p * t3 * t3 / 2.0 + j_max * t3**3 / 6.0
    return float(sign * x)


def velocity_bounds(
    q: FloatArray,  # [rad]
    *,
    q_min: FloatArray,
    q_max: FloatArray,
    dq_max: FloatArray,  # [rad/s]
    ddq_max: FloatArray,  # [rad/s^2]
    dddq_max: FloatArray,  # [rad/s^3]
    margin: float = 0.02,  # [rad] kept free before every position limit
    brake_fraction: float = BRAKE_FRACTION,
) -> tuple[FloatArray, FloatArray]:
    """The smooth (lower, upper) joint velocity bounds [rad/s] at position q."""
    a = brake_fraction * ddq_max
    upper = np.minimum(dq_max, braking_velocity(q_max - margin - q, acceleration=a, jerk=dddq_max))
    lower = np.maximum(
        -dq_max, -braking_velocity(q - q_min - margin, acceleration=a, jerk=dddq_max)
    )
    return lower, upper


@numba.njit(cache=True)
def velocity_bounds_fast(
    q: FloatArray,
    dq: FloatArray,
    ddq: FloatArray,
    q_min: FloatArray,
    q_max: FloatArray,
    dq_max: FloatArray,
    ddq_max: FloatArray,
    dddq_max: FloatArray,
    margin: float,
    brake_fraction: float,
) -> tuple[FloatArray, FloatArray]:  # pragma: no cover - compiled
    """The smooth bounds of `velocity_bounds`, then the guard at half the margin (see module)."""
    n = q.shape[0]
    lower = np.empty(n)
    upper = np.empty(n)
    for i in range(n):
        a = brake_fraction * ddq_max[i]
        t_ramp = 2.0 * a / dddq_max[i]
        room = max(q_max[i] - margin - q[i], 0.0)
        upper[i] = min(dq_max[i], a * (np.sqrt(t_ramp * t_ramp + 2.0 * room / a) - t_ramp))
        room = max(q[i] - q_min[i] - margin, 0.0)
        lower[i] = max(-dq_max[i], -a * (np.sqrt(t_ramp * t_ramp + 2.0 * room / a) - t_ramp))
        stop = q[i] + stopping_displacement(dq[i], ddq[i], ddq_max[i], dddq_max[i])
        if stop > q_max[i] - 0.5 * margin:
            upper[i] = min(upper[i], 0.0)
            lower[i] = min(lower[i], 0.0)
        elif stop < q_min[i] + 0.5 * margin:
            lower[i] = max(lower[i], 0.0)
            upper[i] = max(upper[i], 0.0)
    return lower, upper
