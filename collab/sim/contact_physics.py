"""Penalty contact between the person's capsules and the robot's, and the true distances.

Where a robot capsule i and a body capsule j overlap by delta = r_i + r_j - |p_i - p_j| (p_i, p_j
the closest points of their axes), the body pushes the robot along n = (p_i - p_j) / |p_i - p_j|
with F = max(0, k delta + c d(delta)/dt), at the robot's surface point p_i - r_i n: a spring-damper
on the penetration depth, soft like a hand (k of 2-5 kN/m). The person is kinematic: their motion
is given, the robot cannot push them away. The forces of all pairs on one robot capsule are added
and applied at their force-weighted mean point.
"""

from __future__ import annotations

import numba
import numpy as np

from perception.geometry import point_segment_distance, segment_segment_closest

FloatArray = np.ndarray
IntArray = np.ndarray

BALL_SLACK_M = 1e-9  # [m] bounding balls grow by this against rounding


@numba.njit(cache=True)
def body_contacts(
    robot: FloatArray,  # (n, 7) robot capsules in W
    body: FloatArray,  # (m, 7) body capsules in W
    control_points: FloatArray,  # (k, 3) in W
    control_radius: FloatArray,  # (k,) [m]
    stiffness: float,  # [N/m]
    damping: float,  # [N s/m]
    previous: FloatArray,  # (n, m) penetration of the last step [m]; updated in place
    period_s: float,  # [s]
    forces: FloatArray,  # (n, 3) out: force on each robot capsule [N]
    points: FloatArray,  # (n, 3) out: where it acts [m]
    parts: IntArray,  # (n,) out: the body capsule pushing hardest on it, -1 for none
    cp_distance: FloatArray,  # (k,) out: control point to body, less both radii [m]
) -> float:  # pragma: no cover - compiled
    """Fills the outputs; returns the least robot-body surface distance [m] (< 0: overlap).

    A pair whose bounding balls are apart by more than the least gap found so far, and by more
    than nothing, can neither touch nor be the least: it is skipped (the same results)."""
    n, m = robot.shape[0], body.shape[0]
    bounds = _bounding_balls(body)
    least = np.inf
    for i in range(n):
        fx = fy = fz = 0.0
        px = py = pz = 0.0
        total = 0.0
        strongest = 0.0
        parts[i] = -1
        cx, cy, cz, reach = _bounding_ball(robot, i)
        for j in range(m):
            lower = _ball_gap(cx, cy, cz, reach, bounds, j)
            if lower >= 0.0 and lower >= least:
                previous[i, j] = 0.0  # no overlap: lower <= the true gap
                continue
            d, s, t = segment_segment_closest(
                robot[i, 0:3], robot[i, 3:6], body[j, 0:3], body[j, 3:6]
            )
            gap = d - robot[i, 6] - body[j, 6]
            least = min(least, gap)
            if gap >= 0.0:
                previous[i, j] = 0.0
                continue
            depth = -gap
            rate = (depth - previous[i, j]) / period_s
            previous[i, j] = depth
            magnitude = stiffness * depth + damping * rate
            if magnitude <= 0.0:
                continue
            ri = robot[i, 0:3] + s * (robot[i, 3:6] - robot[i, 0:3])
            rj = body[j, 0:3] + t * (body[j, 3:6] - body[j, 0:3])
            normal = ri - rj
            norm = np.sqrt(normal[0] ** 2 + normal[1] ** 2 + normal[2] ** 2)
            if norm < 1e-9:
                continue  # axes crossing: no direction to push along
            normal /= norm
            fx += magnitude * normal[0]
            fy += magnitude * normal[1]
            fz += magnitude * normal[2]
            surface = ri - robot[i, 6] * normal
            px += magnitude * surface[0]
            py += magnitude * surface[1]
            pz += magnitude * surface[2]
            total += magnitude
            if magnitude > strongest:
                strongest = magnitude
                parts[i] = j
        forces[i, 0], forces[i, 1], forces[i, 2] = fx, fy, fz
        if total > 0.0:
            points[i, 0], points[i, 1], points[i, 2] = px / total, py / total, pz / total
    for k in range(control_points.shape[0]):
        best = np.inf
        x, y, z = control_points[k, 0], control_points[k, 1], control_points[k, 2]
        for j in range(m):
            if _ball_gap(x, y, z, control_radius[k], bounds, j) >= best:
                continue
            d, _ = point_segment_distance(control_points[k], body[j, 0:3], body[j, 3:6])
            best = min(best, d - body[j, 6] - control_radius[k])
        cp_distance[k] = best
    return least


@numba.njit(cache=True)
def _bounding_ball(
    capsules: FloatArray, i: int
) -> tuple[float, float, float, float]:  # pragma: no cover - compiled
    """(centre, radius) [m] of a ball holding capsule i, a little larger than needed: rounding
    never makes a skipped pair's bound exceed its true gap."""
    ax, ay, az = capsules[i, 0], capsules[i, 1], capsules[i, 2]
    bx, by, bz = capsules[i, 3], capsules[i, 4], capsules[i, 5]
    half = 0.5 * np.sqrt((bx - ax) ** 2 + (by - ay) ** 2 + (bz - az) ** 2)
    return 0.5 * (ax + bx), 0.5 * (ay + by), 0.5 * (az + bz), half + capsules[i, 6] + BALL_SLACK_M


@numba.njit(cache=True)
def _bounding_balls(capsules: FloatArray) -> FloatArray:  # pragma: no cover - compiled
    out = np.empty((capsules.shape[0], 4))
    for j in range(capsules.shape[0]):
        out[j, 0], out[j, 1], out[j, 2], out[j, 3] = _bounding_ball(capsules, j)
    return out


@numba.njit(cache=True)
def _ball_gap(
    x: float, y: float, z: float, radius: float, balls: FloatArray, j: int
) -> float:  # pragma: no cover - compiled
    """[m] a lower bound of the gap between a ball (x, y, z, radius) and capsule j's."""
    dx, dy, dz = x - balls[j, 0], y - balls[j, 1], z - balls[j, 2]
    return float(np.sqrt(dx * dx + dy * dy + dz * dz) - radius - balls[j, 3])


@numba.njit(cache=True)
def reach_gap(body: FloatArray, centre: FloatArray, reach_m: float) -> float:  # pragma: no cover
    """[m] from the sphere (centre, reach_m) holding the whole robot to the body (< 0: inside)."""
    least = np.inf
    for j in range(body.shape[0]):
        d, _ = point_segment_distance(centre, body[j, 0:3], body[j, 3:6])
        least = min(least, d - body[j, 6] - reach_m)
    return least
