"""The depth renderer: equal to the brute-force caster, hits on the surfaces, closed-form cases."""

from __future__ import annotations

import numpy as np
import pytest

from perception.camera import Camera, Intrinsics, look_at
from perception.geometry import Primitives
from perception.render import NO_HIT, render_depth, render_depth_reference

SMALL = Intrinsics().scaled(10)  # 64 x 48


def rotation(rng: np.random.Generator) -> np.ndarray:
    q = rng.normal(size=4)
    w, x, y, z = q / np.linalg.norm(q)
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])  # fmt: skip


def random_scene(rng: np.random.Generator) -> Primitives:
    def point() -> np.ndarray:
        return rng.uniform(-0.6, 0.6, 3)

    return Primitives.build(
        spheres=[(point(), rng.uniform(0.05, 0.3), 1) for _ in range(2)],
        capsules=[(point(), point(), rng.uniform(0.03, 0.2), 2) for _ in range(3)]
        + [(p := point(), p, 0.1, 2)],  # a capsule of zero length is a ball
        cylinders=[(point(), point(), rng.uniform(0.03, 0.2), 3) for _ in range(2)],
        boxes=[(point(), rotation(rng), rng.uniform(0.05, 0.3, 3), 4) for _ in range(2)],
        planes=[(np.array([0.0, 0.0, -0.7]), rng.normal(size=3) * 0.1 + [0, 0, 1], 5)],
    )


def random_camera(rng: np.random.Generator) -> Camera:
    eye = rng.normal(size=3)
    eye = eye / np.linalg.norm(eye) * rng.uniform(0.9, 3.0)  # sometimes among the primitives
    return Camera(intrinsics=SMALL, T_world_camera=look_at(eye, rng.uniform(-0.2, 0.2, 3)))


@pytest.mark.parametrize("seed", range(25))
def test_fast_renderer_equals_brute_force(seed: int) -> None:
    rng = np.random.default_rng(seed)
    scene, camera = random_scene(rng), random_camera(rng)
    depth, labels = render_depth(camera, scene)
    ref_depth, ref_labels = render_depth_reference(camera, scene)
    hit = np.isfinite(ref_depth)
    assert np.array_equal(np.isfinite(depth), hit)
    np.testing.assert_allclose(depth[hit], ref_depth[hit], atol=1e-6, rtol=0)
    assert np.array_equal(labels, ref_labels)
    assert hit.mean() > 0.2  # the scene is in view


def sdf(point: np.ndarray, scene: Primitives) -> float:
    """Signed distance from a point to the union of the scene's primitives (all types)."""
    best = np.inf
    for c in scene.spheres:
        best = min(best, np.linalg.norm(point - c[:3]) - c[3])
    for row in scene.capsules:
        a, b, r = row[:3], row[3:6], row[6]
        ab = b - a
        s = np.clip((point - a) @ ab / max(ab @ ab, 1e-18), 0, 1)
        best = min(best, np.linalg.norm(point - (a + s * ab)) - r)
    for row in scene.cylinders:
        a, b, r = row[:3], row[3:6], row[6]
        axis = (b - a) / np.linalg.norm(b - a)
        h = np.linalg.norm(b - a) / 2
        rel = point - (a + b) / 2
        along = rel @ axis
        radial = np.linalg.norm(rel - along * axis)
        d = np.array([radial - r, abs(along) - h])
        best = min(best, min(d.max(), 0.0) + np.linalg.norm(np.maximum(d, 0.0)))
    for row in scene.boxes:
        R, half = row[3:12].reshape(3, 3), row[12:15]
        q = np.abs(R.T @ (point - row[:3])) - half
        best = min(best, np.linalg.norm(np.maximum(q, 0.0)) + min(q.max(), 0.0))
    for row in scene.planes:
        best = min(best, (point - row[:3]) @ row[3:6])
    return float(best)


@pytest.mark.parametrize("seed", range(6))
def test_hits_lie_on_the_surfaces_and_nothing_is_hit_before(seed: int) -> None:
    """An independent check of the closed forms: the exact signed distance function."""
    rng = np.random.default_rng(100 + seed)
    scene, camera = random_scene(rng), random_camera(rng)
    depth, _ = render_depth(camera, scene)
    v, u = np.nonzero(np.isfinite(depth))
    chosen = rng.choice(len(u), size=min(150, len(u)), replace=False)
    k = camera.intrinsics
    origin, R = camera.T_world_camera[:3, 3], camera.T_world_camera[:3, :3]
    outside = sdf(origin, scene) > 0  # a camera inside a solid sees out of it: no "before" check
    for i in chosen:
        ray_c = np.array([(u[i] - k.cx) / k.fx, (v[i] - k.cy) / k.fy, 1.0])
        z = depth[v[i], u[i]]
        assert abs(sdf(origin + R @ (ray_c * z), scene)) < 1e-6
        if not outside:
            continue
        for f in np.linspace(0.05, 0.98, 24):
            assert sdf(origin + R @ (ray_c * z * f), scene) > -1e-9


def test_a_ball_straight_ahead_is_at_its_near_depth() -> None:
    camera = Camera(intrinsics=Intrinsics(), T_world_camera=np.eye(4))
    depth, labels = render_depth(
        camera, Primitives.build(spheres=[(np.array([0, 0, 2.0]), 0.5, 7)])
    )
    centre = depth[239:241, 319:321]
    np.testing.assert_allclose(centre, 1.5, atol=1e-5)
    assert labels[240, 320] == 7 and labels[0, 0] == -1 and depth[0, 0] == NO_HIT


def test_a_plane_facing_the_camera_has_one_depth() -> None:
    camera = Camera(intrinsics=SMALL, T_world_camera=np.eye(4))
    plane = Primitives.build(planes=[(np.array([0, 0, 3.0]), np.array([0, 0, -1.0]), 1)])
    depth, _ = render_depth(camera, plane)
    np.testing.assert_allclose(depth, 3.0)


def test_the_nearer_primitive_wins_and_drawing_over_a_background_is_the_same() -> None:
    camera = Camera(intrinsics=SMALL, T_world_camera=np.eye(4))
    wall = Primitives.build(planes=[(np.array([0, 0, 3.0]), np.array([0, 0, -1.0]), 1)])
    ball = Primitives.build(capsules=[(np.array([-0.2, 0, 2.0]), np.array([0.2, 0, 2.0]), 0.3, 2)])
    once = render_depth(camera, wall + ball)
    over = render_depth(camera, ball, background=render_depth(camera, wall))
    assert np.array_equal(once[0], over[0]) and np.array_equal(once[1], over[1])
    assert once[1][24, 32] == 2 and once[1][0, 0] == 1


@pytest.mark.parametrize(
    ("pixel", "z_a", "z_b"),
    [
        ((32, 24), 1.5, 2.5),
        ((0, 0), 1.5, 2.5),
        ((25, 41), 1.3070682647451461, 0.5503783629581965),
        ((3, 4), 2.557354698219912, 1.7489662214800967),
    ],
)
def test_a_capsule_seen_end_on_equals_brute_force(
    pixel: tuple[int, int], z_a: float, z_b: float
) -> None:
    """A capsule whose axis is the ray of one pixel: that ray runs along it (the renderer's rare
    case, taken after the row), its neighbours nearly so; either end nearer the camera. In the
    last two, the row's formula alone would divide 0 by 0 on that ray and miss the capsule."""
    camera = Camera(intrinsics=SMALL, T_world_camera=np.eye(4))
    u, v = pixel
    ray = np.array([(u - SMALL.cx) / SMALL.fx, (v - SMALL.cy) / SMALL.fy, 1.0])
    scene = Primitives.build(
        capsules=[(z_a * ray, z_b * ray, 0.1, 1), (2.0 * ray, 2.0 * ray + [0.3, 0, 0], 0.1, 2)]
    )
    depth, labels = render_depth(camera, scene)
    ref_depth, ref_labels = render_depth_reference(camera, scene)
    hit = np.isfinite(ref_depth)
    assert np.array_equal(np.isfinite(depth), hit) and np.array_equal(labels, ref_labels)
    np.testing.assert_allclose(depth[hit], ref_depth[hit], atol=1e-9, rtol=0)
    # along the axis, the ray enters the near end's ball, 0.1 m before it
    assert depth[v, u] == pytest.approx(min(z_a, z_b) - 0.1 / np.linalg.norm(ray), abs=1e-9)
    assert labels[v, u] == 1
