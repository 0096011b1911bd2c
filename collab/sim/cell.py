"""The simulated cell as a source of observations and a sink of joint references.

Each control tick: `read` reports the arm's joint state and, when due, a depth frame and a
skeleton; `command` applies the joint controller's torque and the person's contact forces and
integrates the arm one step. The ground truth (true distances, contacts) is kept in `truth`
for logging and evaluation; perception and control never see it.
"""

from __future__ import annotations

import math
from typing import Protocol

import numpy as np

from behaviours.command import JointReference
from collab.config import SessionConfig
from collab.sim.arm import Friction, PointForce, SimulatedArm
from collab.sim.body import PART_NAMES
from collab.sim.contact_physics import body_contacts, reach_gap
from collab.sim.controller import ComputedTorqueController
from collab.sim.depth_camera import SimulatedDepthCamera
from collab.sim.microphone import SimulatedMicrophone
from collab.sim.person import Person, build_person
from collab.sim.scene import PERSON, ROBOT, scene_camera, static_scene
from collab.sim.tracker import SimulatedSkeletonTracker
from collab.sim.truth import ContactTruth, GroundTruth
from collab.sources import Observation, StreamError
from perception.camera import DepthFrame
from perception.geometry import Primitives
from perception.robot import JointState, RobotModel
from perception.skeleton import Skeleton
from speech.audio import AudioChunk

FloatArray = np.ndarray

REACH_CENTRE = np.array([0.0, 0.0, 0.31])  # [m] the shoulder: every part of the arm is within
REACH_M = 1.2  # [m] of it (0.4 + 0.39 + 0.178 m of links and tool, plus the capsule radii)
FINE_GAP_M = 0.3  # [m] closer than this to the reach sphere, contact is checked every tick
#: [m] and nearer than this to the arm at the last check: between two checks at the body rate
#: (10 ms) the robot and a hand close at most ~3.5 cm (1.5 m/s and 2 m/s), so no contact is missed
FINE_DISTANCE_M = 0.05


class Microphone(Protocol):
    def read(self, t: float) -> tuple[AudioChunk, ...]:
        """The 20 ms chunks that ended by t [s]; OSError on a device error."""
        ...


class SimulatedCell:
    """The true arm under its joint controller, the person, the camera and the tracker."""

    def __init__(
        self,
        *,
        arm: SimulatedArm,
        controller: ComputedTorqueController,
        person: Person | None = None,
        camera: SimulatedDepthCamera | None = None,
        tracker: SimulatedSkeletonTracker | None = None,
        microphone: Microphone | None = None,
        config: SessionConfig | None = None,
    ) -> None:
        self.arm = arm
        self.controller = controller
        self.person = person
        self.camera = camera
        self.tracker = tracker
        self.microphone = microphone
        config = config or SessionConfig()
        self.period_s = arm.period_s
        self.camera_period_s = 1.0 / config.camera.rate_hz
        self.tracker_period_s = 1.0 / config.tracker.rate_hz
        self.body_period_s = 1.0 / config.contact.body_rate_hz
        self.stiffness = config.contact.stiffness_n_m
        self.damping = config.contact.damping_n_s_m
        self.scripted_forces: tuple[PointForce, ...] = ()  # added to the person's contact forces
        self.scripted_truth: tuple[ContactTruth, ...] = ()  # and their truth
        self.external_forces: tuple[PointForce, ...] = ()  # what the arm got at the last step
        self.truth = GroundTruth()
        self.max_tracking_error_rad = 0.0
        robot = arm.model
        n, m, k = len(robot.capsules), len(PART_NAMES), len(robot.control_points)
        self._previous = np.zeros((n, m))
        self._forces = np.zeros((n, 3))
        self._points = np.zeros((n, 3))
        self._parts = np.full(n, -1, dtype=np.int64)
        self._cp_distance = np.full(k, math.inf)
        self._cp_radius = np.array(robot.control_point_radius)
        self._samples: dict[int, tuple[FloatArray, FloatArray] | None] = {}
        self._person_cache: tuple[float, tuple[FloatArray, FloatArray] | None] = (-1.0, None)
        self._next_frame_t = 0.0
        self._next_skeleton_t = 0.0
        self._t = 0.0  # [s] of the last observation: the step `command` makes starts there
        self._steps = 0
        self._body_every = max(1, round(self.body_period_s / self.period_s))
        # Load the contact physics' compiled kernels now (against nobody: no output changes),
        # so that the first tick is not the slow one.
        nobody = np.zeros((0, 7))
        reach_gap(nobody, REACH_CENTRE, REACH_M)
        body_contacts(
            np.zeros((n, 7)), nobody, np.zeros((k, 3)), self._cp_radius, 1.0, 0.0,
            self._previous, self.period_s, self._forces, self._points, self._parts,
            self._cp_distance,
        )  # fmt: skip

    # --- the person, sampled at the body rate and interpolated --------------------------------

    def _sample(self, index: int) -> tuple[FloatArray, FloatArray] | None:
        if index not in self._samples:
            assert self.person is not None
            self._samples = {i: c for i, c in self._samples.items() if i >= index - 1}
            joints = self.person.joints(index * self.body_period_s)
            self._samples[index] = (
                None if joints is None else (joints, self.person.capsules(joints))
            )
        return self._samples[index]

    def _person_at(self, t: float) -> tuple[FloatArray, FloatArray] | None:
        """(joints, capsules) of the person at t, or None when nobody is there."""
        if self.person is None:
            return None
        if self._person_cache[0] == t:
            return self._person_cache[1]
        index = math.floor(t / self.body_period_s + 1e-9)
        a, b = self._sample(index), self._sample(index + 1)
        value = None
        if a is not None and b is not None:
            # Capsules are linear in the joints, so they interpolate like the joints.
            f = t / self.body_period_s - index
            value = (a[0] + f * (b[0] - a[0]), a[1] + f * (b[1] - a[1]))
        self._person_cache = (t, value)
        return value

    def _person_now(self, t: float) -> tuple[FloatArray, FloatArray] | None:
        """The person at t, which the ground truth then shows."""
        person = self._person_at(t)
        truth = self.truth
        truth.person_joints, truth.person_capsules = (None, None) if person is None else person
        return person

    # --- source --------------------------------------------------------------------------------

    def read(self, tick: int, t: float) -> Observation:
        self._t = t
        joints = JointState(
            q=self.arm.q, dq=self.arm.dq, tau=self.arm.tau_motor
        )  # read-only snapshots
        depth: DepthFrame | None = None
        skeleton: Skeleton | None = None
        frame_due = self.camera is not None and t >= self._next_frame_t - 1e-9
        skeleton_due = self.tracker is not None and t >= self._next_skeleton_t - 1e-9
        # the person only where a sensor sees them now (contact physics asks for them itself)
        person = self._person_now(t) if frame_due or skeleton_due else None
        if self.camera is not None and frame_due:
            self._next_frame_t += self.camera_period_s
            depth = self.camera.capture(t, self.moving_primitives(person))
            self.truth.depth_frames += 1
        if self.tracker is not None and skeleton_due:
            self._next_skeleton_t += self.tracker_period_s
            ideal, labels = (self.camera.ideal, self.camera.labels) if self.camera else (None, None)
            skeleton = self.tracker.observe(t, None if person is None else person[0], ideal, labels)
        audio: tuple[AudioChunk, ...] = ()
        errors: tuple[StreamError, ...] = ()
        if self.microphone is not None:
            try:
                audio = self.microphone.read(t)
            except OSError as exc:  # a device error: the other streams still arrive
                errors = (StreamError(sensor="audio", message=f"{type(exc).__name__}: {exc}"),)
        return Observation(
            t=t, tick=tick, joints=joints, depth=depth, skeleton=skeleton, audio=audio,
            errors=errors,
        )  # fmt: skip

    def moving_primitives(self, person: tuple[FloatArray, FloatArray] | None) -> Primitives:
        caps = self.arm.model.capsules_world(self.arm.q)
        robot = np.concatenate([caps.a, caps.b, caps.radius[:, None]], axis=1)
        labels = [np.full(len(robot), ROBOT, dtype=np.int32)]
        capsules = [robot]
        if person is not None:
            capsules.append(person[1])
            labels.append(np.full(len(person[1]), PERSON, dtype=np.int32))
        empty = Primitives.empty()
        return Primitives(
            spheres=empty.spheres, sphere_labels=empty.sphere_labels,
            capsules=np.concatenate(capsules), capsule_labels=np.concatenate(labels),
            cylinders=empty.cylinders, cylinder_labels=empty.cylinder_labels,
            boxes=empty.boxes, box_labels=empty.box_labels,
            planes=empty.planes, plane_labels=empty.plane_labels,
        )  # fmt: skip

    # --- sink ----------------------------------------------------------------------------------

    def command(self, reference: JointReference) -> None:
        q, dq = self.arm.q, self.arm.dq
        self.max_tracking_error_rad = max(
            self.max_tracking_error_rad, float(np.abs(reference.q - q).max())
        )
        forces = self._contact_forces(self._t, refresh=self._steps % self._body_every == 0)
        self._steps += 1
        self.external_forces = (*forces, *self.scripted_forces)
        tau = self.controller.torque(reference, q, dq)
        self.arm.step(tau, self.external_forces)

    def _contact_forces(self, t: float, *, refresh: bool) -> tuple[PointForce, ...]:
        truth = self.truth
        truth.contacts = self.scripted_truth
        if not refresh and truth.distance_m > FINE_DISTANCE_M:
            return ()  # far from the arm: the person and distances are refreshed at the body rate
        person = self._person_now(t)
        if person is None:
            truth.distance_m = math.inf
            truth.cp_distance_m = np.full(len(self._cp_distance), math.inf)
            self._previous[:] = 0.0
            return ()
        _, body = person
        if not refresh and reach_gap(body, REACH_CENTRE, REACH_M) > FINE_GAP_M:
            return ()  # far from where the arm can reach: the same
        robot = self.arm.model
        q = self.arm.q
        caps = robot.capsules_world(q)
        capsules = np.concatenate([caps.a, caps.b, caps.radius[:, None]], axis=1)
        least = body_contacts(
            capsules, body, robot.control_point_positions(q), self._cp_radius,
            self.stiffness, self.damping, self._previous, self.period_s,
            self._forces, self._points, self._parts, self._cp_distance,
        )  # fmt: skip
        truth.distance_m = least
        truth.cp_distance_m = self._cp_distance.copy()
        truth.min_distance_m = min(truth.min_distance_m, max(least, 0.0))
        active = np.nonzero(self._parts >= 0)[0]
        if len(active) == 0:
            return ()
        truth.collision_ticks += 1
        contacts, forces = [], []
        for i in active:
            link = robot.capsules[i].link
            point, force = self._points[i].copy(), self._forces[i].copy()
            T = robot.link_pose(q, link)
            local = T[:3, :3].T @ (point - T[:3, 3])
            contact = ContactTruth(
                link=link,
                point_link_m=(float(local[0]), float(local[1]), float(local[2])),
                point_world_m=point,
                force_world_n=force,
                part=PART_NAMES[self._parts[i]],
            )
            contacts.append(contact)
            forces.append(contact.point_force())
        truth.contacts = (*contacts, *self.scripted_truth)
        return tuple(forces)


def true_arm_model(
    nominal: RobotModel, *, mass_error: float, rng: np.random.Generator
) -> RobotModel:
    """The simulator's "true" arm: every link mass (and its inertia) off by up to +-mass_error."""
    scales = 1.0 + rng.uniform(-mass_error, mass_error, size=nominal.nq)
    return nominal.with_dynamics(mass_scale=scales.tolist())


def build_cell(
    config: SessionConfig,
    *,
    nominal: RobotModel,
    q0: FloatArray,
    rng: np.random.Generator,
) -> SimulatedCell:
    """The scenario's cell: the arm, and the person, the camera and the tracker when enabled."""
    true_model = true_arm_model(nominal, mass_error=config.sim.mass_error, rng=rng)
    friction = Friction(
        viscous_nm_s_rad=config.sim.viscous_friction_nm_s_rad,
        coulomb_nm=config.sim.coulomb_friction_nm,
    )
    arm = SimulatedArm(model=true_model, friction=friction, q0=q0, period_s=config.period_s)
    controller = ComputedTorqueController(
        model=nominal, stiffness_1_s2=config.sim.stiffness_1_s2, damping_1_s=config.sim.damping_1_s
    )
    floor_z = -config.scene.table_height_m
    person = build_person(config.human, floor_z=floor_z)
    camera = tracker = None
    if config.camera.enabled:
        view = scene_camera(config.camera)
        camera = SimulatedDepthCamera(
            camera=view, static_scene=static_scene(config.scene),
            rng=np.random.default_rng(rng.integers(2**63)),
            noise=config.camera.noise, baseline_m=config.camera.baseline_m,
        )  # fmt: skip
        if person is not None:
            tracker = SimulatedSkeletonTracker(
                camera=view, config=config.tracker, rng=np.random.default_rng(rng.integers(2**63))
            )
    microphone = None
    if config.speech:
        microphone = SimulatedMicrophone(
            utterances=config.speech,
            duration_s=config.duration_s,
            config=config.microphone,
            rng=np.random.default_rng(rng.integers(2**63)),
        )
    return SimulatedCell(
        arm=arm, controller=controller, person=person, camera=camera, tracker=tracker,
        microphone=microphone, config=config,
    )  # fmt: skip
