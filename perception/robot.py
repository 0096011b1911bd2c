"""The robot's model of its own body: kinematics, dynamics, control points and collision capsules.

Perception reads it to render the robot's own depth image and to run the contact residual,
behaviours for Jacobians, the simulator for dynamics. Everything is in the world frame W, whose
origin is the robot base, z up; Jacobians are "local world aligned": the linear rows are the
velocity of the point in W, the angular rows the angular velocity in W.
"""

from __future__ import annotations

import itertools
from collections.abc import Collection, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numba
import numpy as np
import pinocchio as pin

from perception.errors import CollabError
from perception.files import is_file, read_text, read_toml, shown
from perception.models import LWR4
from perception.robot_files import (
    check_model,
    check_urdf_numbers,
    entries,
    floats,
    number,
    table,
    vec3,
)

FloatArray = np.ndarray
IntArray = np.ndarray
_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


@dataclass(frozen=True, kw_only=True)
class ControlPoint:
    """A point on a link where distances to obstacles are evaluated."""

    name: str
    link: str
    offset_m: tuple[float, float, float]  # [m] in the link frame
    radius_m: float  # [m] of the robot's body around the point


@dataclass(frozen=True, kw_only=True)
class Capsule:
    """A collision capsule: the segment a-b (link frame) swept by a ball of radius radius_m."""

    name: str
    link: str
    a_m: tuple[float, float, float]  # [m]
    b_m: tuple[float, float, float]  # [m]
    radius_m: float  # [m]


@dataclass(frozen=True, kw_only=True)
class JointState:
    """What the robot measures of itself at one instant."""

    q: FloatArray  # [rad] joint positions
    dq: FloatArray  # [rad/s] joint velocities
    tau: FloatArray  # [Nm] motor torques (commanded, as the LWR's FRI reports them)


@dataclass(frozen=True, kw_only=True)
class CapsulesWorld:
    """The collision capsules at one configuration, as arrays (one row per capsule)."""

    a: FloatArray  # [m] (n, 3) first end of each segment in W
    b: FloatArray  # [m] (n, 3) second end
    radius: FloatArray  # [m] (n,)


def _readonly(values: Any) -> FloatArray:
    array = np.array(values, dtype=float)
    array.setflags(write=False)
    return array


_AXES = {
    "JointModelRX": (1.0, 0.0, 0.0),
    "JointModelRY": (0.0, 1.0, 0.0),
    "JointModelRZ": (0.0, 0.0, 1.0),
}


@numba.njit(cache=True)
def _joint_poses(
    q: FloatArray, parents: np.ndarray, placements: FloatArray, axes: FloatArray, out: FloatArray
) -> None:  # pragma: no cover - compiled
    """out[i] = pose of joint i in W for a tree of revolute joints (out[0], the universe, is I).

    T_i = T_parent(i) X_i R(axis_i, q_i), with X_i the joint's fixed placement (Rodrigues).
    """
    for i in range(1, parents.shape[0]):
        theta = q[i - 1]
        c, s = np.cos(theta), np.sin(theta)
        x, y, z = axes[i, 0], axes[i, 1], axes[i, 2]
        C = 1.0 - c
        R = np.array(
            [
                [c + x * x * C, x * y * C - z * s, x * z * C + y * s],
                [y * x * C + z * s, c + y * y * C, y * z * C - x * s],
                [z * x * C - y * s, z * y * C + x * s, c + z * z * C],
            ]
        )
        P = out[parents[i]]
        X = placements[i]
        for r in range(3):
            for k in range(3):
                out[i, r, k] = (
                    (P[r, 0] * X[0, 0] + P[r, 1] * X[1, 0] + P[r, 2] * X[2, 0]) * R[0, k]
                    + (P[r, 0] * X[0, 1] + P[r, 1] * X[1, 1] + P[r, 2] * X[2, 1]) * R[1, k]
                    + (P[r, 0] * X[0, 2] + P[r, 1] * X[1, 2] + P[r, 2] * X[2, 2]) * R[2, k]
                )
            out[i, r, 3] = P[r, 0] * X[0, 3] + P[r, 1] * X[1, 3] + P[r, 2] * X[2, 3] + P[r, 3]


@numba.njit(cache=True)
def _points_world(
    poses: FloatArray, joints: np.ndarray, local: FloatArray, out: FloatArray
) -> None:  # pragma: no cover - compiled
    """out[n] = poses[joints[n]] applied to local[n] (points given in their joint's frame)."""
    for n in range(joints.shape[0]):
        T = poses[joints[n]]
        for r in range(3):
            out[n, r] = (
                T[r, 0] * local[n, 0] + T[r, 1] * local[n, 1] + T[r, 2] * local[n, 2] + T[r, 3]
            )


def _around_ends(ends: FloatArray, radius: FloatArray) -> FloatArray:
    """(n, 2, 3) capsule ends -> (10 n, 3): each end, then four points at the radius around it,
    across the capsule's axis (any two directions across it for a sphere)."""
    out = []
    for (a, b), r in zip(ends, radius, strict=True):
        axis = b - a
        if float(np.linalg.norm(axis)) < 1e-9:
            axis = np.array([0.0, 0.0, 1.0])
        axis = axis / np.linalg.norm(axis)
        helper = np.array([1.0, 0.0, 0.0]) if abs(axis[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
        u = np.cross(axis, helper)
        u /= np.linalg.norm(u)
        v = np.cross(axis, u)
        for end in (a, b):
            out += [end, end + r * u, end - r * u, end + r * v, end - r * v]
    return np.array(out, dtype=float).reshape(-1, 3)


class RobotModel:
    """A serial arm loaded from a URDF and its body description (a TOML file beside it).

    The body file names the URDF, the tool frame, acceleration and jerk limits, the reflected
    rotor inertias, the control points and the collision capsules (see models/lwr4.toml). The
    public arrays are read-only; the pinocchio workspace is private, so results are copies.

    Both files are checked as they are read (perception/robot_files.py): every number of the URDF
    finite, every joint one dof with finite limits, lower < upper, velocity and effort > 0; in
    the body file, numbers are TOML numbers (not strings or booleans), unknown keys are refused,
    every control point and capsule has a unique name, a radius > 0 and points within
    MAX_BODY_M of its link; and the mass matrix must be positive definite.
    """

    def __init__(self, *, urdf: Path, body: Path) -> None:
        self.urdf_path = Path(urdf)
        self.body_path = Path(body)
        urdf_text = read_text(self.urdf_path, "robot URDF")
        check_urdf_numbers(urdf_text, str(self.urdf_path))
        try:
            self._model: pin.Model = pin.buildModelFromXML(urdf_text)
        except Exception as exc:  # the C++ parser's errors arrive as several Python types
            raise CollabError(f"{self.urdf_path}: not a valid URDF ({exc})") from exc
        check_model(self._model, str(self.urdf_path))
        body_data = read_toml(self.body_path, "robot body description")
        self.nq: int = int(self._model.nq)
        self.joint_names: tuple[str, ...] = tuple(self._model.names[1:])
        self._parse_body(body_data)
        self._data = self._model.createData()
        # Load the compiled kernels now, so the first control cycle is not the slow one: for a
        # joint vector of its own and a read-only one (what an arm's state hands out).
        q0 = np.zeros(self.nq)
        for q in (q0, _readonly(q0)):
            self.control_point_positions(q)
            self.capsules_world(q)

    @classmethod
    def load(cls, body: Path | str) -> RobotModel:
        """Load from a body description whose `urdf` key names the URDF (relative to it)."""
        body = Path(body)
        data = read_toml(body, "robot body description")
        urdf = data.get("urdf")
        if not (isinstance(urdf, str) and urdf.strip()):
            raise CollabError(f'{body}: needs a key urdf = "<file>.urdf" naming the robot\'s URDF')
        urdf_path = body.parent / urdf
        if not is_file(urdf_path):
            raise CollabError(
                f"{body}: urdf = {urdf!r}: cannot read robot URDF {shown(urdf_path)}: no such file"
            )
        return cls(urdf=urdf_path, body=body)

    @classmethod
    def default(cls) -> RobotModel:
        """The shipped KUKA LWR IV-like arm."""
        return cls.load(LWR4)

    # --- construction -------------------------------------------------------------------------

    def _parse_body(self, data: dict[str, Any]) -> None:
        where = str(self.body_path)
        known = {"urdf", "tool_frame", "limits", "dynamics", "control_points", "capsules"}
        unknown = set(data) - known
        if unknown:
            raise CollabError(f"{where}: unknown keys {sorted(unknown)}; valid: {sorted(known)}")
        model = self._model
        self.q_min = _readonly(model.lowerPositionLimit)
        self.q_max = _readonly(model.upperPositionLimit)
        self.dq_max = _readonly(model.velocityLimit)
        self.tau_max = _readonly(model.effortLimit)
        limits = table(data, "limits", {"acceleration_rad_s2", "jerk_rad_s3"}, where)
        self.ddq_max = _readonly(
            floats(
                limits.get("acceleration_rad_s2"),
                self.nq,
                f"{where} [limits] acceleration_rad_s2",
                urdf=self.urdf_path.name,
            )
        )
        self.dddq_max = _readonly(
            floats(
                limits.get("jerk_rad_s3"),
                self.nq,
                f"{where} [limits] jerk_rad_s3",
                urdf=self.urdf_path.name,
            )
        )
        if np.any(self.ddq_max <= 0) or np.any(self.dddq_max <= 0):
            raise CollabError(f"{where}: acceleration and jerk limits must be positive")
        dynamics = table(data, "dynamics", {"armature_kg_m2"}, where)
        if "armature_kg_m2" in dynamics:
            model.armature = floats(
                dynamics["armature_kg_m2"],
                self.nq,
                f"{where} [dynamics] armature_kg_m2",
                urdf=self.urdf_path.name,
            )

        tool = data.get("tool_frame")
        if not isinstance(tool, str) or not model.existFrame(tool):
            raise CollabError(
                f"{where}: tool_frame {tool!r} is not a frame of {self.urdf_path.name}; "
                f"frames: {[f.name for f in model.frames]}"
            )
        self.tool_frame = tool
        self._tool_id = model.getFrameId(tool)
        # The link each joint moves: the first body the joint carries (the URDF's child link).
        bodies = [f for f in model.frames if f.type == pin.FrameType.BODY]
        self.links: tuple[str, ...] = tuple(
            next(f.name for f in bodies if f.parentJoint == joint)
            for joint in range(1, self.nq + 1)
        )

        self.control_points = tuple(
            ControlPoint(
                name=entry["name"],
                link=self._link_name(entry.get("link"), f"{where} control point {entry['name']}"),
                offset_m=vec3(
                    entry.get("offset_m"), f"{where} control point {entry['name']} offset_m"
                ),
                radius_m=number(
                    entry.get("radius_m"), f"{where} control point {entry['name']} radius_m"
                ),
            )
            for entry in entries(
                data, "control_points", {"name", "link", "offset_m", "radius_m"}, where
            )
        )
        if not self.control_points:
            raise CollabError(f"{where}: needs at least one [[control_points]] entry")
        self.capsules = tuple(
            Capsule(
                name=entry["name"],
                link=self._link_name(entry.get("link"), f"{where} capsule {entry['name']}"),
                a_m=vec3(entry.get("a_m"), f"{where} capsule {entry['name']} a_m"),
                b_m=vec3(entry.get("b_m"), f"{where} capsule {entry['name']} b_m"),
                radius_m=number(entry.get("radius_m"), f"{where} capsule {entry['name']} radius_m"),
            )
            for entry in entries(
                data, "capsules", {"name", "link", "a_m", "b_m", "radius_m"}, where
            )
        )
        items: tuple[ControlPoint | Capsule, ...] = (*self.control_points, *self.capsules)
        for item in items:
            if not item.radius_m > 0:
                raise CollabError(f"{where}: {item.name}: radius_m must be > 0 [m]")

        # Control points become operational frames, so pinocchio gives their Jacobians directly.
        self._cp_ids: list[int] = []
        for cp in self.control_points:
            link_id = model.getFrameId(cp.link)
            link = model.frames[link_id]
            placement = link.placement * pin.SE3(np.eye(3), np.array(cp.offset_m))
            frame = pin.Frame(
                f"cp_{cp.name}", link.parentJoint, link_id, placement, pin.FrameType.OP_FRAME
            )
            self._cp_ids.append(model.addFrame(frame, False))  # a point, with no inertia
        self.control_point_radius = _readonly([cp.radius_m for cp in self.control_points])

        # Capsule ends in the frame of the joint that moves them, for one matrix product a link.
        self._capsule_joint = [
            int(model.frames[model.getFrameId(c.link)].parentJoint) for c in self.capsules
        ]
        ends = []
        for capsule in self.capsules:
            placement = model.frames[model.getFrameId(capsule.link)].placement
            ends.append(
                [placement.act(np.array(capsule.a_m)), placement.act(np.array(capsule.b_m))]
            )
        self._capsule_ends_joint = np.array(ends).reshape(len(self.capsules), 2, 3)
        self.capsule_radius = _readonly([c.radius_m for c in self.capsules])

        # Compiled kinematics for what runs every control tick (capsules, control points), for
        # chains of revolute joints about x, y or z (pinocchio does everything else).
        shortnames = [model.joints[i].shortname() for i in range(1, model.njoints)]
        self._fast = all(name in _AXES for name in shortnames) and model.nq == model.njoints - 1
        self._parents = np.array(model.parents, dtype=np.int64)
        self._placements = np.array(
            [model.jointPlacements[i].homogeneous for i in range(model.njoints)]
        )
        self._axes = np.array(
            [(0.0, 0.0, 1.0)] + [_AXES.get(n, (0.0, 0.0, 1.0)) for n in shortnames]
        )
        self._poses = np.zeros((model.njoints, 4, 4))
        self._poses[0] = np.eye(4)
        self._ends_joints = np.repeat(np.array(self._capsule_joint, dtype=np.int64), 2)
        self._ends_local = self._capsule_ends_joint.reshape(-1, 3).copy()
        self._cp_joints = np.array(
            [model.frames[i].parentJoint for i in self._cp_ids], dtype=np.int64
        )
        self._cp_local = np.array([model.frames[i].placement.translation for i in self._cp_ids])
        self._surface_joints = np.repeat(self._ends_joints, 5)
        self._surface_local = _around_ends(self._capsule_ends_joint, self.capsule_radius)

        # An arm whose mass matrix is singular (massless links, no armature) has no dynamics.
        q_mid = 0.5 * (self.q_min + self.q_max)
        M = pin.crba(model, model.createData(), q_mid)
        try:
            if not np.all(np.isfinite(M)):
                raise np.linalg.LinAlgError
            np.linalg.cholesky(np.triu(M) + np.triu(M, 1).T)
        except np.linalg.LinAlgError:
            raise CollabError(
                f"{where}: the mass matrix of {self.urdf_path.name} is not positive definite "
                "(give every moving link a mass and an inertia, or the joints an armature)"
            ) from None

    def _link_name(self, name: Any, where: str) -> str:
        if not isinstance(name, str) or not self._model.existFrame(name):
            links = [f.name for f in self._model.frames if f.type == pin.FrameType.BODY]
            raise CollabError(
                f"{where}: link {name!r} is not in the URDF {self.urdf_path.name}; links: {links}"
            )
        return name

    def with_dynamics(
        self,
        *,
        mass_scale: Sequence[float],
        armature_scale: float = 1.0,
    ) -> RobotModel:
        """A copy whose link masses (and inertias with them) are scaled link by link.

        The simulator's "true" arm is made this way, so the nominal model faces real model error.
        """
        if len(mass_scale) != self.nq:
            raise CollabError(f"mass_scale needs {self.nq} factors, got {len(mass_scale)}")
        other = RobotModel(urdf=self.urdf_path, body=self.body_path)
        for joint, scale in enumerate(mass_scale, start=1):
            inertia = other._model.inertias[joint]
            other._model.inertias[joint] = pin.Inertia(
                inertia.mass * scale, inertia.lever, inertia.inertia * scale
            )
        other._model.armature = other._model.armature * armature_scale
        other._data = other._model.createData()
        return other

    # --- kinematics ---------------------------------------------------------------------------

    def _check_q(self, q: FloatArray) -> None:
        if q.shape != (self.nq,):
            raise CollabError(f"q must have shape ({self.nq},), got {q.shape}")

    def tool_pose(self, q: FloatArray) -> FloatArray:
        """The tool frame's pose in W as a 4x4 homogeneous matrix."""
        self._check_q(q)
        pin.forwardKinematics(self._model, self._data, q)  # the joints, then this frame alone
        placement = pin.updateFramePlacement(self._model, self._data, self._tool_id)
        return np.array(placement.homogeneous)

    def tool_jacobian(self, q: FloatArray) -> FloatArray:
        """6 x nq Jacobian of the tool frame: rows (v_x, v_y, v_z, w_x, w_y, w_z) in W."""
        self._check_q(q)
        return np.array(pin.computeFrameJacobian(self._model, self._data, q, self._tool_id, _LWA))

    def control_points_on(self, links: Collection[str]) -> IntArray:
        """The indices of the control points on these links, in order."""
        return np.array(
            [i for i, point in enumerate(self.control_points) if point.link in links],
            dtype=np.int64,
        )

    def control_point_positions(self, q: FloatArray) -> FloatArray:
        """(n, 3) positions of the control points in W [m]."""
        self._check_q(q)
        if self._fast:
            _joint_poses(
                np.asarray(q, dtype=float), self._parents, self._placements, self._axes, self._poses
            )
            out = np.empty((len(self._cp_ids), 3))
            _points_world(self._poses, self._cp_joints, self._cp_local, out)
            return out
        pin.framesForwardKinematics(self._model, self._data, q)
        return np.array([self._data.oMf[i].translation for i in self._cp_ids])

    def surface_points(self, q: FloatArray) -> FloatArray:
        """(10 n, 3) points of the n capsules in W [m]: each end, and four around it at the
        capsule's radius across its axis, so that a turn about the axis moves some of them."""
        self._check_q(q)
        out = np.empty((len(self._surface_joints), 3))
        if self._fast:
            _joint_poses(
                np.asarray(q, dtype=float), self._parents, self._placements, self._axes, self._poses
            )
        else:
            pin.forwardKinematics(self._model, self._data, q)
            for j in range(1, self._model.njoints):
                self._poses[j] = self._data.oMi[j].homogeneous
        _points_world(self._poses, self._surface_joints, self._surface_local, out)
        return out

    def control_point_jacobians(self, q: FloatArray) -> FloatArray:
        """(n, 3, nq) linear Jacobians of the control points in W."""
        self._check_q(q)
        pin.computeJointJacobians(self._model, self._data, q)
        pin.updateFramePlacements(self._model, self._data)
        return np.array(
            [pin.getFrameJacobian(self._model, self._data, i, _LWA)[:3] for i in self._cp_ids]
        )

    def point_jacobian(self, q: FloatArray, link: str, point_link: FloatArray) -> FloatArray:
        """3 x nq linear Jacobian of a point given in a link's frame."""
        self._check_q(q)
        frame_id = self._model.getFrameId(self._link_name(link, "point_jacobian"))
        pin.computeJointJacobians(self._model, self._data, q)
        pin.updateFramePlacements(self._model, self._data)
        J = pin.getFrameJacobian(self._model, self._data, frame_id, _LWA)
        oMf = self._data.oMf[frame_id]
        r = oMf.rotation @ np.asarray(point_link, dtype=float)
        # v_point = v_frame + w x r = v_frame - [r]x w
        return np.array(J[:3] - pin.skew(r) @ J[3:])

    def link_jacobian(self, q: FloatArray, link: str) -> FloatArray:
        """6 x nq Jacobian of a link frame's origin: rows (v, w) in W, as tool_jacobian."""
        self._check_q(q)
        frame_id = self._model.getFrameId(self._link_name(link, "link_jacobian"))
        return np.array(pin.computeFrameJacobian(self._model, self._data, q, frame_id, _LWA))

    def link_joint(self, link: str) -> int:
        """The joint that moves a link: k (1-based) for a link joint k carries, 0 for the base."""
        frame_id = self._model.getFrameId(self._link_name(link, "link_joint"))
        return int(self._model.frames[frame_id].parentJoint)

    def link_pose(self, q: FloatArray, link: str) -> FloatArray:
        """A link frame's pose in W as a 4x4 homogeneous matrix."""
        self._check_q(q)
        frame_id = self._model.getFrameId(self._link_name(link, "link_pose"))
        pin.framesForwardKinematics(self._model, self._data, q)
        return np.array(self._data.oMf[frame_id].homogeneous)

    def capsules_world(self, q: FloatArray) -> CapsulesWorld:
        """The collision capsules at configuration q, in W."""
        self._check_q(q)
        if self._fast:
            _joint_poses(
                np.asarray(q, dtype=float), self._parents, self._placements, self._axes, self._poses
            )
            flat = np.empty((len(self._ends_joints), 3))
            _points_world(self._poses, self._ends_joints, self._ends_local, flat)
            ends = flat.reshape(-1, 2, 3)
        else:
            pin.forwardKinematics(self._model, self._data, q)
            oMi = self._data.oMi
            R = np.array([oMi[j].rotation for j in self._capsule_joint])
            p = np.array([oMi[j].translation for j in self._capsule_joint])
            ends = np.einsum("nij,nkj->nki", R, self._capsule_ends_joint) + p[:, None, :]
        return CapsulesWorld(a=ends[:, 0], b=ends[:, 1], radius=np.array(self.capsule_radius))

    # --- dynamics -----------------------------------------------------------------------------

    def mass_matrix(self, q: FloatArray) -> FloatArray:
        """M(q) [kg m^2], symmetric positive definite, armature included."""
        self._check_q(q)
        M = pin.crba(self._model, self._data, q)
        return np.asarray(np.triu(M) + np.triu(M, 1).T)

    def coriolis_matrix(self, q: FloatArray, dq: FloatArray) -> FloatArray:
        """C(q, dq) with the Christoffel factorisation: dM/dt - 2C is skew-symmetric."""
        self._check_q(q)
        return np.array(pin.computeCoriolisMatrix(self._model, self._data, q, dq))

    def gravity(self, q: FloatArray) -> FloatArray:
        """g(q) [Nm], the joint torques that hold the arm still against gravity."""
        self._check_q(q)
        return np.array(pin.computeGeneralizedGravity(self._model, self._data, q))

    def nonlinear_effects(self, q: FloatArray, dq: FloatArray) -> FloatArray:
        """C(q, dq) dq + g(q) [Nm]."""
        self._check_q(q)
        return np.array(pin.nonLinearEffects(self._model, self._data, q, dq))

    def inverse_dynamics(self, q: FloatArray, dq: FloatArray, ddq: FloatArray) -> FloatArray:
        """tau = M(q) ddq + C(q, dq) dq + g(q) [Nm] (recursive Newton-Euler)."""
        self._check_q(q)
        return np.array(pin.rnea(self._model, self._data, q, dq, ddq))

    def forward_dynamics(self, q: FloatArray, dq: FloatArray, tau: FloatArray) -> FloatArray:
        """ddq = M(q)^-1 (tau - C(q, dq) dq - g(q)) [rad/s^2] (articulated body algorithm)."""
        self._check_q(q)
        return np.array(pin.aba(self._model, self._data, q, dq, tau))

    def reach(self) -> tuple[FloatArray, float]:
        """The first joint's origin in W [m] and how far from it the tool can be at most [m]:
        the chain's joint-to-joint and last-joint-to-tool lengths, summed (an upper bound for
        revolute joints: each length is the same at every posture)."""
        q = np.zeros(self.nq)
        pin.forwardKinematics(self._model, self._data, q)
        pin.updateFramePlacement(self._model, self._data, self._tool_id)
        origins = [np.array(self._data.oMi[j].translation) for j in range(1, self.nq + 1)]
        origins.append(np.array(self._data.oMf[self._tool_id].translation))
        lengths = [float(np.linalg.norm(b - a)) for a, b in itertools.pairwise(origins)]
        return origins[0], sum(lengths)

    def total_mass(self) -> float:
        """[kg] of every body of the URDF, the fixed base included."""
        return float(sum(inertia.mass for inertia in self._model.inertias))
