"""A joint friction model the residual can subtract, and its identification from free motion."""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from perception.errors import CollabError

FloatArray = np.ndarray


@dataclass(frozen=True, kw_only=True)
class FrictionModel:
    """Viscous and Coulomb joint friction: tau_f = -(F_v dq + F_c tanh(dq / smoothing)) [Nm].

    tau_f is the torque friction exerts on the joint (it opposes the motion). The tanh smooths
    Coulomb friction's sign change over a few hundredths of a rad/s, as identified models do.
    """

    viscous_nm_s_rad: tuple[float, ...]  # [Nm s/rad] F_v per joint
    coulomb_nm: tuple[float, ...]  # [Nm] F_c per joint
    smoothing_rad_s: float = 0.02  # [rad/s]

    def __post_init__(self) -> None:
        if len(self.viscous_nm_s_rad) != len(self.coulomb_nm):
            raise CollabError(
                f"friction: {len(self.viscous_nm_s_rad)} viscous but {len(self.coulomb_nm)} "
                "Coulomb coefficients; give one of each per joint"
            )
        for name, values in (
            ("viscous_nm_s_rad", self.viscous_nm_s_rad),
            ("coulomb_nm", self.coulomb_nm),
        ):
            if not all(math.isfinite(v) and v >= 0 for v in values):
                raise CollabError(f"friction {name}: expected finite numbers >= 0, got {values}")
        if not (math.isfinite(self.smoothing_rad_s) and self.smoothing_rad_s > 0):
            raise CollabError(
                f"friction smoothing_rad_s: expected a number > 0 [rad/s], "
                f"got {self.smoothing_rad_s}"
            )

    @classmethod
    def none(cls, n: int) -> FrictionModel:
        """No friction on n joints."""
        return cls(viscous_nm_s_rad=(0.0,) * n, coulomb_nm=(0.0,) * n)

    @cached_property
    def _coefficients(self) -> tuple[FloatArray, FloatArray]:
        """(F_v, F_c) as arrays, made once: torque runs every control cycle."""
        return np.asarray(self.viscous_nm_s_rad), np.asarray(self.coulomb_nm)

    def torque(self, dq: FloatArray) -> FloatArray:
        """tau_f(dq) [Nm] for joint velocities dq [rad/s]."""
        viscous_nm_s_rad, coulomb_nm = self._coefficients
        viscous = viscous_nm_s_rad * dq
        coulomb = coulomb_nm * np.tanh(dq / self.smoothing_rad_s)
        return np.asarray(-(viscous + coulomb))


def identify_friction(
    dq: FloatArray,  # [rad/s] (samples, n) joint velocities
    tau_f: FloatArray,  # [Nm] (samples, n) friction torque seen by the joints
    *,
    smoothing_rad_s: float = 0.02,  # [rad/s]
) -> FrictionModel:
    """Least squares, joint by joint: tau_f_i ~ -(F_v dq_i + F_c tanh(dq_i / smoothing)).

    `tau_f` is what a friction-free model leaves unexplained in free motion (the one-step
    estimate of the residual, see MomentumResidual.step_estimate); model errors other than
    friction end up in the fit as well, which is the identification error a real system has too.
    Negative coefficients (which no friction has) are clipped to zero.
    """
    dq = np.asarray(dq, dtype=float)
    tau_f = np.asarray(tau_f, dtype=float)
    if dq.shape != tau_f.shape or dq.ndim != 2 or len(dq) < 2:
        raise CollabError(
            f"identify_friction needs equal (samples, joints) arrays with >= 2 samples, "
            f"got {dq.shape} and {tau_f.shape}"
        )
    viscous, coulomb = [], []
    for i in range(dq.shape[1]):
        regressor = -np.stack([dq[:, i], np.tanh(dq[:, i] / smoothing_rad_s)], axis=1)
        (f_v, f_c), *_ = np.linalg.lstsq(regressor, tau_f[:, i], rcond=None)
        viscous.append(max(float(f_v), 0.0))
        coulomb.append(max(float(f_c), 0.0))
    return FrictionModel(
        viscous_nm_s_rad=tuple(viscous),
        coulomb_nm=tuple(coulomb),
        smoothing_rad_s=smoothing_rad_s,
    )
