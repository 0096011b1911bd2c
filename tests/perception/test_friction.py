"""The friction model: its law, its identification from data, its checks."""

from __future__ import annotations

import numpy as np
import pytest

from perception.errors import CollabError
from perception.friction import FrictionModel, identify_friction


def test_friction_opposes_the_motion() -> None:
    model = FrictionModel(viscous_nm_s_rad=(1.0, 0.5), coulomb_nm=(2.0, 0.3))
    tau = model.torque(np.array([0.5, -1.0]))
    np.testing.assert_allclose(
        tau, [-(0.5 + 2.0 * np.tanh(25.0)), -(-0.5 - 0.3 * np.tanh(50.0))], rtol=1e-12
    )
    np.testing.assert_allclose(model.torque(np.zeros(2)), 0.0)


def test_identification_recovers_the_coefficients_from_noisy_data() -> None:
    rng = np.random.default_rng(0)
    truth = FrictionModel(viscous_nm_s_rad=(1.0, 0.2, 0.0), coulomb_nm=(1.5, 0.3, 0.8))
    dq = rng.uniform(-1.5, 1.5, size=(5000, 3))
    tau = truth.torque(dq) + rng.normal(scale=0.05, size=dq.shape)
    found = identify_friction(dq, tau)
    np.testing.assert_allclose(found.viscous_nm_s_rad, truth.viscous_nm_s_rad, atol=0.01)
    np.testing.assert_allclose(found.coulomb_nm, truth.coulomb_nm, atol=0.01)


def test_negative_coefficients_are_refused_and_never_identified() -> None:
    with pytest.raises(CollabError, match=r"coulomb_nm: expected finite numbers >= 0"):
        FrictionModel(viscous_nm_s_rad=(1.0,), coulomb_nm=(-1.0,))
    with pytest.raises(CollabError, match="2 viscous but 1 Coulomb coefficients"):
        FrictionModel(viscous_nm_s_rad=(1.0, 1.0), coulomb_nm=(1.0,))
    dq = np.linspace(-1, 1, 100)[:, None]
    pushing = 0.5 * dq  # a "friction" that helps the motion
    assert identify_friction(dq, pushing).viscous_nm_s_rad == (0.0,)
