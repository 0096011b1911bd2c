"""Pictures of a session's cell at a given time: the depth camera's image and a shaded 3D view.

`collab snapshot [SCENARIO] --at S --out DIR` runs the scenario to the given time and writes
`depth.png` (the simulated Kinect's reading, colour-mapped, black where there is no reading) and
`cell.png` (the scene from an oblique virtual camera, rendered by the project's own renderer and
shaded by surface orientation, coloured by object).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import cv2
import numpy as np

from collab.config import load_session_config, scenario_names
from collab.sim.scene import FLOOR, PERSON, ROBOT, TABLE, WALL, static_scene
from perception.camera import Camera, Intrinsics, look_at
from perception.errors import CollabError
from perception.render import render_depth

FloatArray = np.ndarray

COLORS_BGR = {
    ROBOT: (0, 140, 255),
    PERSON: (230, 160, 80),
    TABLE: (60, 110, 160),
    FLOOR: (170, 170, 170),
    WALL: (205, 205, 200),
}
VIEW_EYE_M = (2.6, -2.4, 1.9)  # [m] the oblique virtual camera of cell.png
VIEW_TARGET_M = (0.6, 0.1, -0.1)


def colour_depth(depth: FloatArray, *, max_m: float = 4.5) -> np.ndarray:
    """A depth image [m] as a BGR picture: near red, far blue, no reading black."""
    finite = np.isfinite(depth)
    scaled = np.zeros(depth.shape, dtype=np.uint8)
    scaled[finite] = (255 * (1.0 - np.clip(depth[finite] / max_m, 0.0, 1.0))).astype(np.uint8)
    picture = cv2.applyColorMap(scaled, cv2.COLORMAP_JET)
    picture[~finite] = 0
    return picture


def shaded_view(camera: Camera, depth: FloatArray, labels: np.ndarray) -> np.ndarray:
    """Lambert shading from the depth image's surface normals, coloured by object label."""
    k = camera.intrinsics
    v, u = np.mgrid[0 : k.height, 0 : k.width].astype(float)
    z = np.where(np.isfinite(depth), depth, np.nan)
    points = np.stack([(u - k.cx) / k.fx * z, (v - k.cy) / k.fy * z, z], axis=-1)
    du = np.gradient(points, axis=1)
    dv = np.gradient(points, axis=0)
    normals = np.cross(du, dv)
    normals /= np.linalg.norm(normals, axis=-1, keepdims=True) + 1e-12
    light = np.array([-0.4, -0.6, -0.7])
    light /= np.linalg.norm(light)
    shade = np.clip(np.nan_to_num(np.abs(normals @ light), nan=0.0), 0.0, 1.0) * 0.75 + 0.25
    picture = np.full((k.height, k.width, 3), 255, dtype=np.uint8)
    for label, colour in COLORS_BGR.items():
        mask = labels == label
        picture[mask] = (np.array(colour)[None, :] * shade[mask][:, None]).astype(np.uint8)
    return picture


def snapshot(scenario: str | None, at_s: float, out: Path) -> tuple[Path, Path]:
    from collab.session import build_simulated_session

    config = load_session_config(scenario)
    if at_s > config.duration_s:
        raise CollabError(
            f"--at {at_s:g} s is past the end of {config.name} ({config.duration_s:g} s): "
            f"give a time within it"
        )
    config = config.with_overrides(duration_s=at_s)
    session = build_simulated_session(config)
    session.run()
    cell = session.cell
    if cell is None or cell.camera is None:
        raise CollabError("snapshot needs a scenario with the depth camera enabled")
    person = cell._person_at(at_s)
    frame = cell.camera.capture(at_s, cell.moving_primitives(person))
    view = Camera(
        intrinsics=Intrinsics(),
        T_world_camera=look_at(np.array(VIEW_EYE_M), np.array(VIEW_TARGET_M)),
    )
    depth, labels = render_depth(view, static_scene(config.scene) + cell.moving_primitives(person))
    out.mkdir(parents=True, exist_ok=True)
    depth_path, cell_path = out / "depth.png", out / "cell.png"
    cv2.imwrite(str(depth_path), colour_depth(frame.depth))
    cv2.imwrite(str(cell_path), shaded_view(view, depth, labels))
    return depth_path, cell_path


def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    parser = subparsers.add_parser(
        "snapshot",
        help="write pictures of the cell (depth image, 3D view) at a time of a scenario",
        description=__doc__.split("\n\n")[1] if __doc__ else None,
    )
    parser.add_argument(
        "scenario",
        nargs="?",
        metavar="SCENARIO",
        help=f"shipped ({', '.join(scenario_names())}) or a .toml path",
    )
    parser.add_argument(
        "--at",
        type=float,
        default=8.0,
        metavar="S",
        help="simulated time of the pictures [s] (default 8)",
    )
    parser.add_argument(
        "--out",
        type=Path,
        default=Path("."),
        metavar="DIR",
        help="folder for depth.png and cell.png",
    )
    parser.set_defaults(handler=_run)


def _run(args: argparse.Namespace) -> int:
    if not args.at > 0:
        raise CollabError(f"--at must be a positive time [s], got {args.at}")
    if args.out.exists() and not args.out.is_dir():
        raise CollabError(f"--out {args.out}: a file; give a folder for depth.png and cell.png")
    for path in snapshot(args.scenario, args.at, args.out):
        print(path)
    return 0
