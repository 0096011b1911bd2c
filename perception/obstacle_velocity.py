"""Obstacle velocity in the repulsion: the "pivot" method of the seed.

With a = dV_R/dt / ||dV_R/dt|| and r = V_R / ||V_R||, beta = arccos(a . r). If beta < pi/2 (the
repulsive vector is turning towards where it is going), with n = a x r and v = (n x a) / ||n x a||,

    gamma = beta + (beta - pi/2) / (1 + exp(-(||dV_R/dt|| (2 / dV_R_max) - 1) c)),
    V_R_pivot = ||V_R|| (cos(gamma) a + sin(gamma) v),

else V_R_pivot = V_R. gamma lies between beta and 2 beta - pi/2, the angle from a: the faster the
repulsive vector changes, the further it is turned towards its change and, for beta < pi/4, past
it. When an obstacle comes straight at the point, V_R grows along itself (beta near 0) and the
pivoted vector ends up across its change, not along it: a sideways dodge instead of a retreat,
on a side the noise in the rate picks. The avoidance measured that and leaves the pivot off by
default (docs/avoidance.md, "The pivot").

The depth frames are noisy and come at 30 Hz, so dV_R/dt is a finite difference smoothed by a
first-order filter (time constant `smoothing_s`) and restarted whenever a point loses its obstacle.
"""

from __future__ import annotations

import math

import numba
import numpy as np

FloatArray = np.ndarray


def pivot(V_R: FloatArray, dV_R: FloatArray, *, dV_R_max: float, c: float) -> FloatArray:
    """V_R_pivot for one control point (3-vectors, [m/s] and [m/s^2])."""
    speed = float(np.linalg.norm(V_R))
    rate = float(np.linalg.norm(dV_R))
    if speed == 0.0 or rate == 0.0:
        return np.array(V_R, dtype=float)
    a = dV_R / rate
    r = V_R / speed
    beta = math.acos(min(max(float(a @ r), -1.0), 1.0))
    if beta >= math.pi / 2:
        return np.array(V_R, dtype=float)
    n = np.cross(a, r)
    nxa = np.cross(n, a)
    norm = float(np.linalg.norm(nxa))
    if norm < 1e-12:  # V_R already along its change: nothing to turn
        return np.array(V_R, dtype=float)
    v = nxa / norm
    gamma = beta + (beta - math.pi / 2) / (1.0 + math.exp(-(rate * (2.0 / dV_R_max) - 1.0) * c))
    return np.asarray(speed * (math.cos(gamma) * a + math.sin(gamma) * v))


@numba.njit(cache=True)
def pivot_all(
    V_R: FloatArray, dV_R: FloatArray, dV_R_max: float, c: float
) -> FloatArray:  # pragma: no cover
    """`pivot` for every row (compiled: it runs on every depth frame for every control point)."""
    out = V_R.copy()
    half_pi = 0.5 * math.pi
    for i in range(V_R.shape[0]):
        vx, vy, vz = V_R[i, 0], V_R[i, 1], V_R[i, 2]
        ax, ay, az = dV_R[i, 0], dV_R[i, 1], dV_R[i, 2]
        speed = math.sqrt(vx * vx + vy * vy + vz * vz)
        rate = math.sqrt(ax * ax + ay * ay + az * az)
        if speed == 0.0 or rate == 0.0:
            continue
        ax, ay, az = ax / rate, ay / rate, az / rate
        cos_beta = (ax * vx + ay * vy + az * vz) / speed
        beta = math.acos(min(max(cos_beta, -1.0), 1.0))
        if beta >= half_pi:
            continue
        # v = (n x a) / |n x a| with n = a x r: the part of r across a, normalised
        px, py, pz = (
            vx / speed - cos_beta * ax,
            vy / speed - cos_beta * ay,
            vz / speed - cos_beta * az,
        )
        norm = math.sqrt(px * px + py * py + pz * pz)
        if norm < 1e-12:
            continue
        px, py, pz = px / norm, py / norm, pz / norm
        gamma = beta + (beta - half_pi) / (1.0 + math.exp(-(rate * (2.0 / dV_R_max) - 1.0) * c))
        cg, sg = math.cos(gamma), math.sin(gamma)
        out[i, 0] = speed * (cg * ax + sg * px)
        out[i, 1] = speed * (cg * ay + sg * py)
        out[i, 2] = speed * (cg * az + sg * pz)
    return out


class PivotFilter:
    """Per control point: the smoothed rate of its repulsive vector, and the pivoted vector."""

    def __init__(
        self,
        n: int,
        *,
        dV_R_max: float = 1.0,  # [m/s^2] the turn is half its largest at dV_R_max / 2 (and
        # 1 - 1 / (1 + e^c) of it, nearly all, at dV_R_max)
        c: float = 6.0,  # [-] steepness of that sigmoid
        smoothing_s: float = 0.1,  # [s] time constant of the rate's filter
    ) -> None:
        self.dV_R_max = dV_R_max
        self.c = c
        self.smoothing_s = smoothing_s
        self._last = np.zeros((n, 3))
        self._rate = np.zeros((n, 3))
        self._t: float | None = None

    @property
    def rate(self) -> FloatArray:
        """[m/s^2] (n, 3) the smoothed dV_R/dt."""
        return self._rate.copy()

    def update(self, t: float, V_R: FloatArray) -> FloatArray:
        """(n, 3) pivoted repulsive vectors for the repulsive vectors V_R at time t [s]."""
        V_R = np.ascontiguousarray(V_R, dtype=float)
        dt, blend = 0.0, -1.0  # no rate update for the first frame or one out of order
        if self._t is not None and t > self._t:
            dt = t - self._t
            blend = 1.0 - math.exp(-dt / self.smoothing_s)
        _filter_rate(V_R, self._last, self._rate, dt, blend)
        self._t = t
        return np.asarray(pivot_all(V_R, self._rate, self.dV_R_max, self.c))


@numba.njit(cache=True)
def _filter_rate(
    V_R: FloatArray, last: FloatArray, rate: FloatArray, dt: float, blend: float
) -> None:  # pragma: no cover - compiled
    """In place: rate <- rate + blend ((V_R - last) / dt - rate) (when blend >= 0), zero for a
    point without an obstacle now or at the last frame; last <- V_R."""
    for i in range(V_R.shape[0]):
        if blend >= 0.0:
            for j in range(3):
                raw = (V_R[i, j] - last[i, j]) / dt
                rate[i, j] = rate[i, j] + blend * (raw - rate[i, j])
        now = V_R[i, 0] != 0.0 or V_R[i, 1] != 0.0 or V_R[i, 2] != 0.0
        before = last[i, 0] != 0.0 or last[i, 1] != 0.0 or last[i, 2] != 0.0
        if not (now and before):
            rate[i, 0] = rate[i, 1] = rate[i, 2] = 0.0
        for j in range(3):
            last[i, j] = V_R[i, j]
