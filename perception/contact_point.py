"""The contact point from the residual alone: where on the link's surface a push explains it."""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np

from perception.robot import RobotModel

FloatArray = np.ndarray


@dataclass(frozen=True, kw_only=True)
class PointEstimate:
    """The surface point whose push best explains the residual, and the force there."""

    link: str  # the link the point is on (the isolated one or one after it)
    point: FloatArray  # [m] (3,) in W
    point_link: FloatArray  # [m] (3,) in the link's frame
    force: FloatArray  # [N] (3,) in W, pushing into the surface
    misfit_nm: float  # [Nm] |r - J_c^T F| at that point, over every joint
    observable: bool  # no other surface point farther than ambiguity_m explains r as well


def capsule_surface(
    a: FloatArray,  # [m] (3,) one end of the axis
    b: FloatArray,  # [m] (3,) the other end
    radius: float,  # [m]
    spacing: float,  # [m] about this far between samples
) -> tuple[FloatArray, FloatArray]:
    """Points (m, 3) [m] on a capsule's surface and their outward unit normals (m, 3)."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    axis = b - a
    length = float(np.linalg.norm(axis))
    z = axis / length if length > 1e-9 else np.array([0.0, 0.0, 1.0])
    x = np.cross(z, [1.0, 0.0, 0.0] if abs(z[0]) < 0.9 else [0.0, 1.0, 0.0])
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    around = max(8, int(np.ceil(2 * np.pi * radius / spacing)))
    phi = np.linspace(0.0, 2 * np.pi, around, endpoint=False)
    ring = np.outer(np.cos(phi), x) + np.outer(np.sin(phi), y)  # (around, 3) unit radial
    normals = []
    centres = []
    for s in np.linspace(0.0, length, max(2, int(np.ceil(length / spacing)) + 1)):
        normals.append(ring)
        centres.append(np.broadcast_to(a + s * z, ring.shape))
    # The hemispherical caps, ring by ring from the rim to the pole.
    rings = max(2, int(np.ceil(0.5 * np.pi * radius / spacing)))
    for end, sign in ((a, -1.0), (b, 1.0)):
        for theta in np.linspace(0.0, 0.5 * np.pi, rings + 1)[1:]:
            if theta >= 0.5 * np.pi - 1e-9:
                cap = np.array([sign * z])
            else:
                cap = np.cos(theta) * ring + sign * np.sin(theta) * z
            normals.append(cap)
            centres.append(np.broadcast_to(end, cap.shape))
    n = np.concatenate(normals)
    return np.concatenate(centres) + radius * n, n


def ray_capsule_entry(
    origin: FloatArray,  # [m] (3,) a point of the line
    direction: FloatArray,  # [-] (3,) unit
    a: FloatArray,  # [m] (3,) one end of the capsule's axis
    b: FloatArray,  # [m] (3,) the other end
    radius: float,  # [m]
) -> float | None:
    """[m] the least s at which origin + s direction enters the capsule; None if it misses.

    A capsule is convex and the union of its two end balls and its cylinder, so the line
    enters it where it first enters any of the three.
    """
    entries = []
    for centre in (a, b):
        w = origin - centre
        half_b = float(direction @ w)
        disc = half_b**2 - (float(w @ w) - radius**2)
        if disc >= 0:
            entries.append(-half_b - np.sqrt(disc))
    axis = b - a
    length = float(np.linalg.norm(axis))
    if length > 1e-12:
        u = axis / length
        w = origin - a
        d_perp = direction - (direction @ u) * u
        w_perp = w - (w @ u) * u
        A = float(d_perp @ d_perp)
        B = 2.0 * float(d_perp @ w_perp)
        C = float(w_perp @ w_perp) - radius**2
        disc = B**2 - 4 * A * C
        if A > 1e-12 and disc >= 0:
            s = (-B - np.sqrt(disc)) / (2 * A)
            if 0.0 <= float((w + s * direction) @ u) <= length:
                entries.append(s)
    return float(min(entries)) if entries else None


def capsule_normal(point: FloatArray, a: FloatArray, b: FloatArray) -> FloatArray:
    """[-] (3,) the outward unit normal of a capsule (axis a-b) at a point of its surface."""
    axis = b - a
    s = float(np.clip((point - a) @ axis / max(float(axis @ axis), 1e-12), 0.0, 1.0))
    out = point - (a + s * axis)
    normal: FloatArray = out / np.linalg.norm(out)
    return normal


@dataclass(frozen=True, kw_only=True)
class _LinkFit:
    """The samples of one link, each with its least-squares force and misfit."""

    link: str
    r: FloatArray  # [Nm] (j,) the residual of the joints behind the link
    points: FloatArray  # [m] (m, 3) in W
    points_link: FloatArray  # [m] (m, 3) in the link's frame
    forces: FloatArray  # [N] (m, 3) in W
    misfits: FloatArray  # [Nm] (m,) |r_1..j - J_c^T F|; inf where F would pull
    unexplained_nm: float  # [Nm] |r_j+1..n|: what no push on this link can explain


class ContactLocator:
    """Finds the contact point on the isolated link from the residual's line of action.

    For a push F at a point c of link k, r_1..k = J_c(q)_1..k^T F.
    - With six or more joints behind the link, r fixes a wrench (F, M) at the link's origin o,
      M = (c - o) x F, hence the line of action c = o + F x M / |F|^2 + s F: the point is where
      that line, followed along F, enters the link's collision capsules (a push enters the
      body).
    - Every sample c of the link's collision surface (and that entry point) gets its
      least-squares force F(c) and misfit |r - J_c^T F(c)|; the point is the candidate with
      the least misfit among those where F(c) pushes into the surface (F . n < 0). With five
      joints the line is still generically determined and the samples find it to their
      spacing; with fewer a whole family of points explains r.
    - The point is observable when no candidate farther than ambiguity_m fits within
      tolerance |r| of the best.
    """

    def __init__(
        self,
        *,
        robot: RobotModel,
        spacing_m: float = 0.01,  # [m] between surface samples
        ambiguity_m: float = 0.05,  # [m]
        tolerance: float = 0.01,  # [-] of |r|: misfits this close to the best count as equal
    ) -> None:
        self.robot = robot
        self.ambiguity_m = ambiguity_m
        self.tolerance = tolerance
        # Samples of the capsules a joint carries, in the frame of the link that joint moves
        # (capsules on its fixed children, such as a tool, are moved there once).
        q0 = np.zeros(robot.nq)
        self._samples: dict[str, tuple[FloatArray, FloatArray]] = {}
        self._capsules: dict[str, list[tuple[FloatArray, FloatArray, float]]] = {}
        for capsule in robot.capsules:
            joint = robot.link_joint(capsule.link)
            if joint == 0:
                continue
            link = robot.links[joint - 1]
            T = np.linalg.inv(robot.link_pose(q0, link)) @ robot.link_pose(q0, capsule.link)
            points, normals = capsule_surface(
                np.array(capsule.a_m), np.array(capsule.b_m), capsule.radius_m, spacing_m
            )
            points = points @ T[:3, :3].T + T[:3, 3]
            normals = normals @ T[:3, :3].T
            ends = [T[:3, :3] @ np.array(end) + T[:3, 3] for end in (capsule.a_m, capsule.b_m)]
            self._capsules.setdefault(link, []).append((ends[0], ends[1], capsule.radius_m))
            previous = self._samples.get(link)
            if previous is not None:
                points = np.concatenate([previous[0], points])
                normals = np.concatenate([previous[1], normals])
            self._samples[link] = (points, normals)
        # compiled now, not in the control tick of the first contact
        forces, misfits = np.empty((1, 3)), np.empty(1)
        _fit_samples(np.zeros((1, 3)), np.ones((1, 3)), np.eye(6, 3), np.ones(3), forces, misfits)

    def locate(self, q: FloatArray, residual: FloatArray, link: str) -> PointEstimate | None:
        """The point on `link`, or on a link after it, that best explains r [Nm]; None if no
        sample can (or k < 3). A push through a later joint's axis puts no torque on it and
        isolates to the link before (a hand on the tool across joint 7's axis reads as link 6),
        so the links after the isolated one are searched too: a point on link j leaves
        r_j+1..n unexplained, which its misfit counts."""
        k = self.robot.link_joint(link)
        if k < 3:
            return None
        r = np.asarray(residual, dtype=float)
        fits = [
            fit
            for j in range(k, len(r) + 1)
            if (fit := self._fit(q, r, self.robot.links[j - 1])) is not None
        ]
        if not fits:
            return None
        # the link whose best sample leaves the least of all of r unexplained
        fit = min(fits, key=lambda f: float(np.hypot(f.misfits.min(), f.unexplained_nm)))
        best = int(np.argmin(fit.misfits))
        if not np.isfinite(fit.misfits[best]):
            return None
        close = fit.misfits <= fit.misfits[best] + self.tolerance * float(np.linalg.norm(fit.r))
        spread = np.linalg.norm(fit.points[close] - fit.points[best], axis=1).max()
        return PointEstimate(
            link=fit.link,
            point=fit.points[best],
            point_link=fit.points_link[best].copy(),
            force=fit.forces[best],
            misfit_nm=float(np.hypot(fit.misfits[best], fit.unexplained_nm)),
            observable=bool(spread <= self.ambiguity_m),
        )

    def _fit(self, q: FloatArray, r: FloatArray, link: str) -> _LinkFit | None:
        """Every sample of `link` fitted to r; None for a link without samples."""
        samples = self._samples.get(link)
        if samples is None:
            return None
        j = self.robot.link_joint(link)
        points_link, normals_link = samples
        T = self.robot.link_pose(q, link)
        J = self.robot.link_jacobian(q, link)[:, :j]
        R, origin = T[:3, :3], T[:3, 3]
        rj = r[:j]
        if j >= 6:
            entry = self._line_entry(J, rj, R, link)
            if entry is not None:
                points_link = np.vstack([points_link, entry[0]])
                normals_link = np.vstack([normals_link, entry[1]])
        offsets = points_link @ R.T  # (m, 3) from the link origin, in W
        normals = normals_link @ R.T
        forces = np.empty_like(offsets)
        misfits = np.empty(len(offsets))
        _fit_samples(offsets, normals, np.ascontiguousarray(J), np.array(rj), forces, misfits)
        return _LinkFit(
            link=link,
            r=rj,
            points=origin + offsets,
            points_link=points_link,
            forces=forces,
            misfits=misfits,
            unexplained_nm=float(np.linalg.norm(r[j:])),
        )

    def _line_entry(
        self, J: FloatArray, r: FloatArray, R: FloatArray, link: str
    ) -> tuple[FloatArray, FloatArray] | None:
        """(point, outward normal) in the link's frame where the line of action enters it."""
        wrench, *_ = np.linalg.lstsq(J.T, r, rcond=None)  # (F, M) at the origin, in W
        force, moment = wrench[:3], wrench[3:]
        magnitude = float(np.linalg.norm(force))
        if magnitude < 1e-9:
            return None
        closest = R.T @ (np.cross(force, moment) / magnitude**2)  # link frame, from the origin
        direction = R.T @ (force / magnitude)
        entries = [
            (s, a, b)
            for a, b, radius in self._capsules[link]
            if (s := ray_capsule_entry(closest, direction, a, b, radius)) is not None
        ]
        if not entries:
            return None
        s, a, b = min(entries, key=lambda entry: entry[0])
        point = closest + s * direction
        return point, capsule_normal(point, a, b)


@numba.njit(cache=True)
def _fit_samples(
    offsets: FloatArray,  # [m] (m, 3) each sample from the link origin, in W
    normals: FloatArray,  # (m, 3) their outward normals, in W
    J: FloatArray,  # (6, j) the link origin's Jacobian, linear rows first
    r: FloatArray,  # [Nm] (j,) the residual of joints 1..j
    forces: FloatArray,  # [N] (m, 3) out: the least-squares force at each sample
    misfits: FloatArray,  # [Nm] (m,) out: |J_c^T F - r|, inf where F pulls out of the surface
) -> None:  # pragma: no cover - compiled
    """Per sample c: J_c^T (j, 3), row i = J_lin,i + J_ang,i x offset (v_c = v_o + w x
    offset); F = (A^T A + 1e-12 I)^-1 A^T r by Gaussian elimination with partial pivoting (as
    LAPACK's gesv would); the misfit; a force that does not push into the surface is no fit."""
    j = r.shape[0]
    A = np.empty((j, 3))
    G = np.empty((3, 4))  # [A^T A + 1e-12 I | A^T r]
    for m in range(offsets.shape[0]):
        ox, oy, oz = offsets[m, 0], offsets[m, 1], offsets[m, 2]
        for i in range(j):
            wx, wy, wz = J[3, i], J[4, i], J[5, i]
            A[i, 0] = J[0, i] + wy * oz - wz * oy
            A[i, 1] = J[1, i] + wz * ox - wx * oz
            A[i, 2] = J[2, i] + wx * oy - wy * ox
        for a in range(3):
            for b in range(3):
                total = 0.0
                for i in range(j):
                    total += A[i, a] * A[i, b]
                G[a, b] = total + (1e-12 if a == b else 0.0)
            total = 0.0
            for i in range(j):
                total += A[i, a] * r[i]
            G[a, 3] = total
        singular = False
        for col in range(3):  # forward elimination, the largest pivot first
            pivot = col
            for row in range(col + 1, 3):
                if abs(G[row, col]) > abs(G[pivot, col]):
                    pivot = row
            if G[pivot, col] == 0.0:  # no force fits here (numpy: LinAlgError)
                singular = True
                break
            if pivot != col:
                for k in range(4):
                    G[col, k], G[pivot, k] = G[pivot, k], G[col, k]
            for row in range(col + 1, 3):
                factor = G[row, col] / G[col, col]
                for k in range(col, 4):
                    G[row, k] -= factor * G[col, k]
        if singular:
            forces[m, 0] = forces[m, 1] = forces[m, 2] = np.nan
            misfits[m] = np.inf
            continue
        for col in range(2, -1, -1):  # back substitution
            total = G[col, 3]
            for k in range(col + 1, 3):
                total -= G[col, k] * forces[m, k]
            forces[m, col] = total / G[col, col]
        fx, fy, fz = forces[m, 0], forces[m, 1], forces[m, 2]
        misfit = 0.0
        for i in range(j):
            e = A[i, 0] * fx + A[i, 1] * fy + A[i, 2] * fz - r[i]
            misfit += e * e
        pushing = fx * normals[m, 0] + fy * normals[m, 1] + fz * normals[m, 2] < 0.0
        misfits[m] = np.sqrt(misfit) if pushing else np.inf
