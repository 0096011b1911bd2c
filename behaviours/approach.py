"""Going to a point: the saturated proportional law every positioning behaviour shares."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

FloatArray = np.ndarray

#: The tool pointing straight down (z along -z of W, x along -x of W: the pose at the home q0).
TOOL_DOWN = np.diag([-1.0, 1.0, -1.0])


def approach_velocity(
    error: FloatArray,  # [m] (3,) from the tool to the goal, in W
    *,
    speed_m_s: float,  # [m/s] the cruise speed
    slow_radius_m: float,  # [m] where the tool starts slowing down
) -> FloatArray:
    """[m/s] v = e min(k, speed / |e|), k = speed / slow_radius: cruise, then slow down
    linearly within slow_radius of the goal; never faster than speed."""
    distance = math.sqrt(float(error @ error))
    gain = speed_m_s / slow_radius_m
    if distance > 0:
        gain = min(gain, speed_m_s / distance)
    velocity: FloatArray = np.asarray(error, dtype=float) * gain
    return velocity


def hold_orientation(
    desired: FloatArray,  # (3, 3) the orientation to hold, in W
    rotation: FloatArray,  # (3, 3) the tool's orientation now
    *,
    gain_1_s: float,  # [1/s]
) -> FloatArray:
    """[rad/s] w = k_R log(R_d R^T), the angular velocity that turns the tool to `desired`."""
    angular: FloatArray = gain_1_s * pin.log3(desired @ rotation.T)
    return angular
