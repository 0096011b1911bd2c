"""Calibrating the contact residual from free motion, and reading and writing its file.

The procedure behind `collab calibrate contact`:
1. Run free motion (RandomJointMotion, no contact) on several simulated arms, each with its
   own "true" dynamics: link masses off by up to the scenario's mass_error and friction
   coefficients off by up to friction_spread from the scenario's, seeded.
2. Identify one joint friction model from all the runs: least squares of what the
   friction-free residual leaves unexplained (its one-step estimate) on the friction model's
   regressors (perception.friction.identify_friction).
3. Recompute the residual with that friction model and set each joint's threshold to
   margin x the largest |r_i| seen (at least floor_nm).
The arms are other than the ones evaluated (other seeds), so thresholds must cover model error
they did not see; the margin is for that.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numba
import numpy as np

from collab.config import RobotConfig, SimConfig
from collab.sim.arm import Friction, SimulatedArm
from collab.sim.cell import SimulatedCell, true_arm_model
from collab.sim.controller import ComputedTorqueController
from collab.sim.motion import RandomJointMotion
from perception.contact_calibration import ContactCalibration
from perception.errors import CollabError
from perception.files import read_text
from perception.friction import FrictionModel, identify_friction
from perception.models import MODELS_DIR
from perception.residual import MomentumResidual
from perception.robot import RobotModel

FloatArray = np.ndarray
Progress = Callable[[float], None]


@dataclass(frozen=True, kw_only=True)
class CalibrationSettings:
    seeds: tuple[int, ...] = tuple(range(1000, 1008))  # one simulated arm per seed
    duration_s: float = 60.0  # [s] of free motion per arm
    gain_1_s: float = 300.0  # [1/s] residual gain K_I (time constant 3.3 ms)
    margin: float = 2.0  # [-] threshold = margin x largest |r_i| in free motion
    floor_nm: float = 0.05  # [Nm] smallest threshold
    friction_spread: float = 0.2  # [-] each arm's friction within +-spread of the scenario's
    speed_fraction: float = 0.4  # [-] of the velocity limits, for the free motion
    control_rate_hz: float = 1000.0  # [Hz]

    def __post_init__(self) -> None:
        if not self.seeds:
            raise CollabError("calibration needs at least one arm (seed)")
        if not self.duration_s > 0:
            raise CollabError(f"calibration duration_s must be > 0 [s], got {self.duration_s}")
        if not self.margin >= 1.0:
            raise CollabError(f"calibration margin must be >= 1, got {self.margin}")
        if not 0 <= self.friction_spread < 1:
            raise CollabError(f"friction_spread must be in [0, 1), got {self.friction_spread}")

    @property
    def period_s(self) -> float:
        return 1.0 / self.control_rate_hz


def default_calibration_path(model: str = "lwr4") -> Path:
    """The calibration beside a robot model: perception/models/<model>_contact.toml for a shipped
    one, <stem>_contact.toml beside a body description file (`mine.toml`: `mine_contact.toml`)."""
    path = Path(model)
    if path.suffix == ".toml":
        return path.with_name(f"{path.stem}_contact.toml")
    return MODELS_DIR / f"{model}_contact.toml"


def load_contact_calibration(path: Path | str) -> ContactCalibration:
    """A calibration file (UTF-8 TOML, format 1); CollabError naming the file and what is wrong."""
    path = Path(path)
    text = read_text(path, "contact calibration")
    return ContactCalibration.from_toml(text, where=str(path))


def save_contact_calibration(path: Path | str, calibration: ContactCalibration) -> None:
    """Write atomically: a crash leaves the old file or the new one, never half of one."""
    path = Path(path)
    if not path.parent.is_dir():
        raise CollabError(f"cannot write {path}: folder {path.parent} does not exist")
    partial = path.with_name(path.name + ".partial")
    partial.write_text(calibration.to_toml())
    partial.replace(path)


def simulated_cell(
    nominal: RobotModel,
    *,
    seed: int,
    sim: SimConfig,
    friction_spread: float,
    q0: FloatArray,  # [rad]
    period_s: float,  # [s]
) -> SimulatedCell:
    """One simulated arm with its own true dynamics, drawn from the seed."""
    rng = np.random.default_rng(seed)
    true_model = true_arm_model(nominal, mass_error=sim.mass_error, rng=rng)
    spread = 1.0 + rng.uniform(-friction_spread, friction_spread, size=(2, nominal.nq))
    friction = Friction(
        viscous_nm_s_rad=tuple(np.asarray(sim.viscous_friction_nm_s_rad) * spread[0]),
        coulomb_nm=tuple(np.asarray(sim.coulomb_friction_nm) * spread[1]),
    )
    arm = SimulatedArm(model=true_model, friction=friction, q0=q0, period_s=period_s)
    controller = ComputedTorqueController(
        model=nominal, stiffness_1_s2=sim.stiffness_1_s2, damping_1_s=sim.damping_1_s
    )
    return SimulatedCell(arm=arm, controller=controller)


def moving_arm(
    nominal: RobotModel,
    *,
    seed: int,
    sim: SimConfig,
    friction_spread: float,
    speed_fraction: float,
    period_s: float,  # [s]
) -> tuple[SimulatedCell, RandomJointMotion, np.random.Generator]:
    """An arm of its own true dynamics (from `seed`) at the rest posture, and random joint
    motion for it (from `seed + 1`; the generator is returned for what else the caller draws)."""
    q0 = rest_posture()
    cell = simulated_cell(
        nominal, seed=seed, sim=sim, friction_spread=friction_spread, q0=q0, period_s=period_s
    )
    rng = np.random.default_rng(seed + 1)
    motion = RandomJointMotion(
        robot=nominal, q0=q0, period_s=period_s, rng=rng, speed_fraction=speed_fraction
    )
    return cell, motion, rng


def rest_posture() -> FloatArray:
    """[rad] the scenarios' default start posture."""
    posture: FloatArray = np.radians(np.array(RobotConfig().q0_deg))
    return posture


@numba.njit(cache=True)
def _low_pass(u: FloatArray, pole: float) -> FloatArray:  # pragma: no cover - compiled
    r = np.zeros_like(u)
    state = np.zeros(u.shape[1])
    for k in range(u.shape[0]):
        state = pole * state + (1.0 - pole) * u[k]
        r[k] = state
    return r


def residual_with_friction(
    step_estimates: FloatArray,  # [Nm] (samples, n) u_k of a friction-free residual
    step_velocities: FloatArray,  # [rad/s] (samples, n) dq_{k-1}
    friction: FrictionModel,
    pole: float,  # [-] exp(-K_I T)
) -> FloatArray:
    """The residual [Nm] (samples, n) that the same run gives with a friction model.

    u_k is linear in tau_f(dq_{k-1}), so adding friction to the model only subtracts it from
    u_k; the same first-order filter then gives r_k, as MomentumResidual would online.
    """
    u = step_estimates - friction.torque(step_velocities)
    return np.asarray(_low_pass(np.ascontiguousarray(u), pole))


def free_motion(
    nominal: RobotModel,
    *,
    seed: int,
    settings: CalibrationSettings,
    sim: SimConfig,
    progress: Progress | None = None,
) -> tuple[FloatArray, FloatArray]:
    """One arm's free motion: (u_k, dq_{k-1}) of the friction-free residual, (samples, n) each."""
    period = settings.period_s
    cell, motion, _ = moving_arm(
        nominal,
        seed=seed,
        sim=sim,
        friction_spread=settings.friction_spread,
        speed_fraction=settings.speed_fraction,
        period_s=period,
    )
    residual = MomentumResidual(robot=nominal, gain_1_s=settings.gain_1_s, period_s=period)
    n_ticks = round(settings.duration_s / period)
    estimates = np.zeros((n_ticks, nominal.nq))
    velocities = np.zeros((n_ticks, nominal.nq))
    residual.reset(cell.read(0, 0.0).joints)
    every = max(1, n_ticks // 100)
    for tick in range(n_ticks):
        cell.command(motion.step())
        residual.update(cell.read(tick + 1, (tick + 1) * period).joints)
        estimates[tick] = residual.step_estimate
        velocities[tick] = residual.step_velocity
        if progress is not None and tick % every == 0:
            progress(tick / n_ticks)
    return estimates, velocities


def calibrate_contact(
    nominal: RobotModel,
    *,
    robot_name: str,
    settings: CalibrationSettings,
    sim: SimConfig,
    progress: Progress | None = None,
) -> ContactCalibration:
    """Identify friction and set thresholds from free motion (see the module docstring)."""
    runs = []
    for i, seed in enumerate(settings.seeds):

        def arm_progress(fraction: float, i: int = i) -> None:
            if progress is not None:
                progress((i + fraction) / len(settings.seeds))

        runs.append(
            free_motion(nominal, seed=seed, settings=settings, sim=sim, progress=arm_progress)
        )
    estimates = np.concatenate([u for u, _ in runs])
    velocities = np.concatenate([dq for _, dq in runs])
    friction = identify_friction(velocities, estimates)
    friction = FrictionModel(
        viscous_nm_s_rad=_rounded(friction.viscous_nm_s_rad),
        coulomb_nm=_rounded(friction.coulomb_nm),
        smoothing_rad_s=friction.smoothing_rad_s,
    )
    pole = float(np.exp(-settings.gain_1_s * settings.period_s))
    largest = np.zeros(nominal.nq)
    for u, dq in runs:
        r = residual_with_friction(u, dq, friction, pole)
        largest = np.maximum(largest, np.abs(r).max(axis=0))
    thresholds = np.maximum(settings.margin * largest, settings.floor_nm)
    if progress is not None:
        progress(1.0)
    seeds = settings.seeds
    return ContactCalibration(
        robot=robot_name,
        gain_1_s=settings.gain_1_s,
        thresholds_nm=_rounded(tuple(thresholds), up=True),
        free_motion_max_nm=_rounded(tuple(largest)),
        friction=friction,
        source=(
            f"collab calibrate contact: {len(seeds)} simulated arms (seeds {seeds[0]}-"
            f"{seeds[-1]}, mass error {sim.mass_error:g}, friction spread "
            f"{settings.friction_spread:g}) x {settings.duration_s:g} s of random joint motion "
            f"at {settings.speed_fraction:g} of the velocity limits; thresholds = "
            f"{settings.margin:g} x largest |r|, at least {settings.floor_nm:g} Nm"
        ),
    )


def _rounded(values: tuple[float, ...], *, up: bool = False) -> tuple[float, ...]:
    """Three significant digits (rounded up for thresholds, so they never shrink)."""
    out = []
    for value in values:
        if value == 0:
            out.append(0.0)
            continue
        scale = 10.0 ** (np.floor(np.log10(abs(value))) - 2)
        out.append(float((np.ceil if up else np.round)(value / scale) * scale))
    return tuple(float(f"{v:.3g}") for v in out)
