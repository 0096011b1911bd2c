"""Differential inverse kinematics: a damped pseudo-inverse and a null-space posture task.

Two implementations of the same maths: the numpy one says what is computed and is the
reference; `joint_velocity_for_twist_fast` (numba) runs every control cycle. Tests hold them equal.
"""

from __future__ import annotations

import numba
import numpy as np

FloatArray = np.ndarray

SIGMA_THRESHOLD = 0.04  # [-] smallest singular value of J below which damping starts
MAX_DAMPING = 0.04  # [-] damping factor lambda at a singularity


def damping_squared(
    sigma_min2: float,
    *,
    sigma_threshold: float = SIGMA_THRESHOLD,
    max_damping: float = MAX_DAMPING,
) -> float:
    """lambda^2 = (1 - (sigma_min / sigma_threshold)^2) max_damping^2 below the threshold, else 0.

    Maciejewski and Klein's numerical filtering, the usual choice for redundant arms: exact
    away from singularities, bounded joint velocities near them.
    """
    if sigma_min2 >= sigma_threshold**2:
        return 0.0
    return (1.0 - sigma_min2 / sigma_threshold**2) * max_damping**2


def damped_pseudo_inverse(J: FloatArray) -> FloatArray:
    """J^# = J^T (J J^T + lambda^2 I)^-1, lambda from J's smallest singular value."""
    JJt = J @ J.T
    sigma_min2 = max(float(np.linalg.eigvalsh(JJt)[0]), 0.0)
    JJt = JJt + damping_squared(sigma_min2) * np.eye(J.shape[0])
    return np.linalg.solve(JJt, J).T


def joint_velocity_for_twist(
    J: FloatArray,
    twist: FloatArray,
    *,
    q: FloatArray,
    posture: FloatArray | None,
    posture_gain: float = 1.0,  # [1/s]
) -> FloatArray:
    """q_dot = J^# twist + (I - J^# J) K_p (posture - q): the task first, then the posture."""
    J_pinv = damped_pseudo_inverse(J)
    dq = J_pinv @ twist
    if posture is not None:
        null_space = np.eye(J.shape[1]) - J_pinv @ J
        dq = dq + null_space @ (posture_gain * (posture - q))
    return np.asarray(dq)


def joint_velocity_for_twist_fast(
    J: FloatArray,
    twist: FloatArray,
    *,
    q: FloatArray,
    posture: FloatArray | None,
    posture_gain: float = 1.0,  # [1/s]
) -> FloatArray:
    """`joint_velocity_for_twist` in one compiled call (a few microseconds instead of tens)."""
    z = np.zeros(J.shape[1]) if posture is None else posture_gain * (posture - q)
    return _velocity_for_twist(
        np.ascontiguousarray(J, dtype=np.float64),
        np.ascontiguousarray(twist, dtype=np.float64),
        z,
        SIGMA_THRESHOLD,
        MAX_DAMPING,
    )


@numba.njit(cache=True)
def _smallest_eigenvalue(A: FloatArray) -> float:  # pragma: no cover - compiled
    """Cyclic Jacobi rotations on a small symmetric matrix; returns its smallest eigenvalue."""
    n = A.shape[0]
    a = A.copy()
    scale = 0.0
    for i in range(n):
        for j in range(n):
            scale += a[i, j] * a[i, j]
    for _ in range(60):
        off = 0.0
        for p in range(n):
            for r in range(p + 1, n):
                off += a[p, r] * a[p, r]
        if off <= 1e-30 * scale:
            break
        for p in range(n - 1):
            for r in range(p + 1, n):
                apr = a[p, r]
                if apr == 0.0:
                    continue
                theta = (a[r, r] - a[p, p]) / (2.0 * apr)
                t = 1.0 / (abs(theta) + np.sqrt(theta * theta + 1.0))
                if theta < 0.0:
                    t = -t
                c = 1.0 / np.sqrt(t * t + 1.0)
                s = t * c
                for k in range(n):
                    akp = a[k, p]
                    akr = a[k, r]
                    a[k, p] = c * akp - s * akr
                    a[k, r] = s * akp + c * akr
                for k in range(n):
                    apk = a[p, k]
                    ark = a[r, k]
                    a[p, k] = c * apk - s * ark
                    a[r, k] = s * apk + c * ark
    smallest = a[0, 0]
    for i in range(1, n):
        smallest = min(smallest, a[i, i])
    return float(smallest)


@numba.njit(cache=True)
def _velocity_for_twist(
    J: FloatArray, twist: FloatArray, z: FloatArray, sigma_threshold: float, max_damping: float
) -> FloatArray:  # pragma: no cover - compiled
    # dq = J^# (twist - J z) + z with J^# = J^T A^-1, A = J J^T + lambda^2 I: one solve.
    m, n = J.shape
    A = np.zeros((m, m))
    for i in range(m):
        for k in range(i + 1):
            s = 0.0
            for j in range(n):
                s += J[i, j] * J[k, j]
            A[i, k] = s
            A[k, i] = s
    sigma_min2 = max(_smallest_eigenvalue(A), 0.0)
    if sigma_min2 < sigma_threshold * sigma_threshold:
        damping2 = (
            (1.0 - sigma_min2 / (sigma_threshold * sigma_threshold)) * max_damping * max_damping
        )
        for i in range(m):
            A[i, i] += damping2
    w = twist.copy()
    for i in range(m):
        for j in range(n):
            w[i] -= J[i, j] * z[j]
    # Cholesky A = L L^T, then two triangular solves.
    L = np.zeros((m, m))
    for i in range(m):
        for j in range(i + 1):
            s = A[i, j]
            for k in range(j):
                s -= L[i, k] * L[j, k]
            if i == j:
                L[i, i] = np.sqrt(max(s, 1e-300))
            else:
                L[i, j] = s / L[j, j]
    y = np.zeros(m)
    for i in range(m):
        s = w[i]
        for k in range(i):
            s -= L[i, k] * y[k]
        y[i] = s / L[i, i]
    x = np.zeros(m)
    for i in range(m - 1, -1, -1):
        s = y[i]
        for k in range(i + 1, m):
            s -= L[k, i] * x[k]
        x[i] = s / L[i, i]
    dq = z.copy()
    for j in range(n):
        for i in range(m):
            dq[j] += J[i, j] * x[i]
    return dq
