"""Contact isolation and the contact force (or wrench) from the residual, with a rank check."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

FloatArray = np.ndarray


@dataclass(frozen=True, kw_only=True)
class ForceEstimate:
    """F = pinv(J_c^T) r, and whether the contact's Jacobian lets r determine it."""

    force: FloatArray  # [N] (3,) point force in W (or (6,): force [N] then moment [Nm])
    observable: bool  # every singular value of J_c is at least min_singular
    singular_min: float  # [m] for a point force: the smallest lever the joints have on it
    misfit_nm: float  # [Nm] |r - J_c^T F|: what a force at this point cannot explain


def isolate(residual: FloatArray, thresholds: FloatArray) -> int:
    """The number k of the last joint whose |r_k| exceeds its threshold (0 if none does).

    A force on the link that joint k moves gives no torque on joints k+1..n (their Jacobian
    columns are zero), so the contact lies on link k or beyond: on link k itself unless its
    force happens to give joint k no torque (a line of action through joint k's axis).
    """
    significant = np.flatnonzero(np.abs(residual) > thresholds)
    return int(significant[-1]) + 1 if significant.size else 0


def force_from_residual(
    J_c: FloatArray,  # (m, n) the contact's Jacobian in W (m = 3: point, 6: wrench)
    residual: FloatArray,  # [Nm] (n,)
    *,
    min_singular: float,  # [m] (for m = 3) below which a direction counts as unobservable
) -> ForceEstimate:
    """The least-squares contact force F = pinv(J_c^T) r, from the SVD J_c^T = U S V^T.

    tau_ext = J_c^T F for a point contact, so r = J_c^T F once the residual has converged.
    A singular value s_i of J_c is the joints' lever [m] on the force component along V_i: a
    component whose lever is below min_singular is not observable (a residual error e [Nm]
    becomes a force error e / s_i [N]); it is left out of the force (truncated pseudo-inverse)
    and the estimate is flagged unobservable. Fewer than m moving joints means rank < m.
    """
    J_t = np.asarray(J_c, dtype=float).T
    U, s, Vt = np.linalg.svd(J_t, full_matrices=False)
    singular_min = float(s[-1])  # the SVD sorts them, largest first
    observable = singular_min >= min_singular
    if observable:
        coefficients = (U.T @ residual) / s
    else:
        kept = s >= min_singular
        coefficients = np.where(kept, (U.T @ residual) / np.where(kept, s, 1.0), 0.0)
    force = Vt.T @ coefficients
    misfit = float(np.linalg.norm(residual - J_t @ force))
    return ForceEstimate(
        force=force, observable=observable, singular_min=singular_min, misfit_nm=misfit
    )
