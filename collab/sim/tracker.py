"""The simulated skeleton tracker: the person's joints as a Kinect-like tracker reports them.

Skeletons come in the camera's optical frame, with Gaussian noise on every joint (correlated in
time, as the Kinect's own smoothing leaves it: a first-order process with a 0.2 s time constant,
so a still person's joints drift rather than jump), per-joint
confidence (1 seen, 0.5 inferred: outside the image or hidden behind something nearer, as the
Kinect SDK's "inferred" state), and moments of lost tracking: a Poisson process of dropouts, and
whenever the person's hips are outside the image or the depth range.
"""

from __future__ import annotations

import numpy as np

from collab.sim.scene import PERSON
from collab.sim.settings import TrackerConfig
from perception.camera import Camera
from perception.skeleton import N_JOINTS, Joint, Skeleton

FloatArray = np.ndarray
IntArray = np.ndarray

INFERRED = 0.5  # [-] confidence of a joint the tracker cannot see
NOISE_TIME_CONSTANT_S = 0.2  # [s] of the joints' noise
OCCLUSION_MARGIN_M = 0.1  # [m] a surface this much nearer than a joint hides it


class SimulatedSkeletonTracker:
    def __init__(self, *, camera: Camera, config: TrackerConfig, rng: np.random.Generator) -> None:
        self.camera = camera
        self.config = config
        self._rng = rng
        self._lost_until = -np.inf
        self._noise = rng.normal(0.0, config.noise_m, size=(N_JOINTS, 3))

    def observe(
        self,
        t: float,  # [s]
        joints_world: FloatArray | None,  # (20, 3) true joints, None when nobody is there
        depth: FloatArray | None = None,  # the scene's ideal depth at t (for occlusion)
        labels: IntArray | None = None,
    ) -> Skeleton:
        config = self.config
        period = 1.0 / config.rate_hz
        if self._rng.random() < config.dropout_rate_hz * period:
            self._lost_until = t + config.dropout_s
        nobody = Skeleton(
            t=t,
            positions=np.zeros((N_JOINTS, 3)),
            confidence=np.zeros(N_JOINTS),
            tracked=False,
            frame="camera",
        )
        if joints_world is None or t < self._lost_until:
            return nobody
        k = self.camera.intrinsics
        u, v, z = self.camera.project(joints_world)
        inside = (
            (u >= 0) & (u <= k.width - 1) & (v >= 0) & (v <= k.height - 1) & (z > k.min_range_m)
        )
        hip = Joint.HIP_CENTER
        if not inside[hip] or z[hip] > k.max_range_m:
            return nobody
        confidence = np.where(inside, 1.0, INFERRED)
        if depth is not None and labels is not None:
            ui = np.clip(np.round(u).astype(int), 0, k.width - 1)
            vi = np.clip(np.round(v).astype(int), 0, k.height - 1)
            hidden = (depth[vi, ui] < z - OCCLUSION_MARGIN_M) & (labels[vi, ui] != PERSON)
            confidence = np.where(inside & hidden, INFERRED, confidence)
        a = float(np.exp(-period / NOISE_TIME_CONSTANT_S))
        self._noise = a * self._noise + np.sqrt(1 - a * a) * self._rng.normal(
            0.0, config.noise_m, size=(N_JOINTS, 3)
        )
        # reported to 0.1 mm, as k / 1e4 m: a recording's text round-trips these exactly
        positions = np.round((self.camera.to_camera(joints_world) + self._noise) * 1e4) / 1e4
        return Skeleton(
            t=t, positions=positions, confidence=confidence, tracked=True, frame="camera"
        )
