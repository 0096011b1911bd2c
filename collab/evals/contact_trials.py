"""Seeded contact trials and free-motion runs on simulated arms, for `collab eval contact`."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from collab.config import SimConfig
from collab.contact_calibration import moving_arm
from collab.sim.contacts import ScriptedContact, ScriptedContacts
from collab.sim.truth import ContactTruth
from perception.contact import ContactEstimator, ContactLocation, ContactPercept
from perception.contact_calibration import ContactCalibration
from perception.robot import RobotModel

FloatArray = np.ndarray
Progress = Callable[[float], None]

CONTACT_LINKS = ("link_3", "link_4", "link_5", "link_6", "link_7")


@dataclass(frozen=True, kw_only=True)
class TrialSettings:
    period_s: float = 0.001  # [s]
    force_min_n: float = 5.0  # [N]
    force_max_n: float = 40.0  # [N]
    cone_deg: float = 60.0  # [deg] largest angle between the force and the inward normal
    onset_s: tuple[float, float] = (1.0, 1.5)  # [s] the arm is moving by then
    rise_s: tuple[float, float] = (0.002, 0.01)  # [s] an impact's rise time
    hold_s: float = 0.3  # [s]
    fall_s: float = 0.02  # [s]
    after_s: float = 0.2  # [s] of motion after the contact
    settle_s: float = 0.05  # [s] after the peak: when the reaction-time estimates are read
    friction_spread: float = 0.2  # [-] as in the calibration
    speed_fraction: float = 0.4  # [-] of the velocity limits


@dataclass(frozen=True, kw_only=True)
class Estimates:
    """What the estimators said at one instant of a contact, against the truth."""

    isolated_link: str | None
    force_observable: bool  # with the contact point given
    force_error_rel: float  # [-] |F - F_true| / |F_true| with the point given (nan if none)
    located_point_error_m: float  # [m] of the residual-only point (nan if none)
    located_observable: bool
    located_force_error_rel: float  # [-] with the residual-only point (nan if none)


@dataclass(frozen=True, kw_only=True)
class ContactTrial:
    """One seeded contact and what the estimators made of it."""

    seed: int
    link: str
    force_n: float  # [N] peak magnitude
    rise_ms: float  # [ms]
    tool_speed_m_s: float  # [m/s] at the onset: the arm was moving
    torque_ratio: float  # [-] max_i |tau_ext,i| / threshold_i at the peak: < 1 is undetectable
    detected: bool
    early: bool  # a detection before the onset (a false positive)
    delay_ms: float  # [ms] from the onset to the detection (nan if none)
    duration_s: float  # [s] simulated
    settled: Estimates  # settle_s after the force reached its peak
    hold_end: Estimates  # at the end of the hold


@dataclass(frozen=True, kw_only=True)
class ContactDraw:
    """A random push, its force drawn in the link's frame (fixed in W once the trial starts)."""

    link: str
    point_link_m: tuple[float, float, float]  # [m]
    force_link_n: FloatArray  # [N] (3,) the peak force, in the link's frame
    onset_s: float  # [s]
    rise_s: float  # [s]

    def scripted(self, R_world_link: FloatArray, settings: TrialSettings) -> ScriptedContact:
        """The contact with its force fixed in W as the link is oriented now."""
        fx, fy, fz = (float(v) for v in R_world_link @ self.force_link_n)
        return ScriptedContact(
            link=self.link,
            point_link_m=self.point_link_m,
            force_world_n=(fx, fy, fz),
            onset_s=self.onset_s,
            rise_s=self.rise_s,
            hold_s=settings.hold_s,
            fall_s=settings.fall_s,
        )


def random_contact(
    robot: RobotModel, rng: np.random.Generator, settings: TrialSettings
) -> ContactDraw:
    """A push on a random point of the side of a capsule of links 3-7, into the surface."""
    link = str(rng.choice(CONTACT_LINKS))
    capsules = [c for c in robot.capsules if c.link == link]
    areas = np.array(
        [2 * np.pi * c.radius_m * np.linalg.norm(np.subtract(c.b_m, c.a_m)) for c in capsules]
    )
    capsule = capsules[int(rng.choice(len(capsules), p=areas / areas.sum()))]
    a, b = np.array(capsule.a_m), np.array(capsule.b_m)
    z = (b - a) / np.linalg.norm(b - a)
    x = np.cross(z, [1.0, 0.0, 0.0] if abs(z[0]) < 0.9 else [0.0, 1.0, 0.0])
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    phi = rng.uniform(0.0, 2 * np.pi)
    normal = np.cos(phi) * x + np.sin(phi) * y  # outward, link frame
    point = a + rng.uniform(0.0, 1.0) * (b - a) + capsule.radius_m * normal
    tangent = np.cross(normal, rng.normal(size=3))
    tangent /= np.linalg.norm(tangent)
    # Uniform over the cone's solid angle: cos(theta) uniform in [cos(cone), 1].
    cos_theta = rng.uniform(np.cos(np.radians(settings.cone_deg)), 1.0)
    direction = -normal * cos_theta + tangent * np.sqrt(1.0 - cos_theta**2)
    px, py, pz = (float(v) for v in point)
    return ContactDraw(
        link=link,
        point_link_m=(px, py, pz),
        force_link_n=rng.uniform(settings.force_min_n, settings.force_max_n) * direction,
        onset_s=float(rng.uniform(*settings.onset_s)),
        rise_s=float(rng.uniform(*settings.rise_s)),
    )


def run_contact_trial(
    nominal: RobotModel,
    calibration: ContactCalibration,
    *,
    seed: int,
    sim: SimConfig,
    settings: TrialSettings,
) -> ContactTrial:
    period = settings.period_s
    cell, motion, rng = moving_arm(
        nominal,
        seed=seed,
        sim=sim,
        friction_spread=settings.friction_spread,
        speed_fraction=settings.speed_fraction,
        period_s=period,
    )
    drawn = random_contact(nominal, rng, settings)
    given = ContactEstimator(robot=nominal, calibration=calibration, period_s=period)
    alone = ContactEstimator(robot=nominal, calibration=calibration, period_s=period)
    joints = cell.read(0, 0.0).joints
    given.reset(joints)
    alone.reset(joints)

    contacts: ScriptedContacts | None = None
    onset_tick = math.ceil(drawn.onset_s / period)
    peak_s = drawn.onset_s + drawn.rise_s
    settled_tick = math.ceil((peak_s + settings.settle_s) / period) - 1
    hold_end_tick = math.floor((peak_s + settings.hold_s) / period) - 1
    n_ticks = round((peak_s + settings.hold_s + settings.fall_s + settings.after_s) / period)
    detected_tick: int | None = None
    early = False
    tool_speed = 0.0
    torque_ratio = 0.0
    snapshots: dict[int, Estimates] = {}
    for tick in range(n_ticks):
        t = tick * period
        if tick == onset_tick:
            R = nominal.link_pose(cell.arm.q, drawn.link)[:3, :3]
            contacts = ScriptedContacts(robot=nominal, contacts=(drawn.scripted(R, settings),))
            J = nominal.tool_jacobian(cell.arm.q)
            tool_speed = float(np.linalg.norm(J[:3] @ cell.arm.dq))
        truths = contacts.apply(cell, t) if contacts is not None else ()
        cell.command(motion.step())
        joints = cell.read(tick + 1, t + period).joints
        location = (
            ContactLocation(link=truths[0].link, point=truths[0].point_world_m) if truths else None
        )
        seen = given.update(joints, location)
        seen_alone = alone.update(joints)
        if seen.detected and detected_tick is None:
            early = tick < onset_tick
            detected_tick = tick
        if tick in (settled_tick, hold_end_tick):
            snapshots[tick] = _estimates(seen, seen_alone, truths[0])
        if tick == hold_end_tick:
            torque_ratio = float(np.max(np.abs(cell.arm.tau_external) / calibration.thresholds))

    delay = math.nan
    if detected_tick is not None and not early:
        # The sample at the end of tick k's step is the first to see its force.
        delay = ((detected_tick + 1) * period - drawn.onset_s) * 1e3
    return ContactTrial(
        seed=seed,
        link=drawn.link,
        force_n=float(np.linalg.norm(drawn.force_link_n)),
        rise_ms=drawn.rise_s * 1e3,
        tool_speed_m_s=tool_speed,
        torque_ratio=torque_ratio,
        detected=detected_tick is not None,
        early=early,
        delay_ms=delay,
        duration_s=n_ticks * period,
        settled=snapshots[settled_tick],
        hold_end=snapshots[hold_end_tick],
    )


def _estimates(seen: ContactPercept, alone: ContactPercept, truth: ContactTruth) -> Estimates:
    magnitude = float(np.linalg.norm(truth.force_world_n))

    def relative(force: FloatArray | None) -> float:
        if force is None:
            return math.nan
        return float(np.linalg.norm(force - truth.force_world_n)) / magnitude

    return Estimates(
        isolated_link=seen.link,
        force_observable=seen.observable,
        force_error_rel=relative(seen.force),
        located_point_error_m=(
            math.nan
            if alone.point is None
            else float(np.linalg.norm(alone.point - truth.point_world_m))
        ),
        located_observable=alone.observable,
        located_force_error_rel=relative(alone.force),
    )


@dataclass(frozen=True, kw_only=True)
class FreeMotionRun:
    seed: int
    duration_s: float  # [s]
    false_positives: int  # detections (rising edges) with no contact
    largest_ratio: float  # [-] the largest |r_i| / threshold_i seen


def run_free_motion(
    nominal: RobotModel,
    calibration: ContactCalibration,
    *,
    seed: int,
    duration_s: float,
    sim: SimConfig,
    settings: TrialSettings,
    progress: Progress | None = None,
) -> FreeMotionRun:
    period = settings.period_s
    cell, motion, _ = moving_arm(
        nominal,
        seed=seed,
        sim=sim,
        friction_spread=settings.friction_spread,
        speed_fraction=settings.speed_fraction,
        period_s=period,
    )
    estimator = ContactEstimator(robot=nominal, calibration=calibration, period_s=period)
    estimator.reset(cell.read(0, 0.0).joints)
    thresholds = calibration.thresholds
    n_ticks = round(duration_s / period)
    every = max(1, n_ticks // 100)
    false_positives = 0
    largest = 0.0
    was_detected = False
    for tick in range(n_ticks):
        cell.command(motion.step())
        seen = estimator.update(cell.read(tick + 1, (tick + 1) * period).joints)
        largest = max(largest, float(np.max(np.abs(seen.residual) / thresholds)))
        if seen.detected and not was_detected:
            false_positives += 1
        was_detected = seen.detected
        if progress is not None and tick % every == 0:
            progress(tick / n_ticks)
    return FreeMotionRun(
        seed=seed, duration_s=duration_s, false_positives=false_positives, largest_ratio=largest
    )
